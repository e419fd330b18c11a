// The lit pass's uniforms and one function per kind of light (book chapter 6): the street
// lamps, the headlights and the tunnel area lights, through the reflection model the pipeline is
// compiled for. Lighting is done in world space (the book's clients move every light into view
// space on the CPU; the result is the same).

#import lighting.wgsl
#import spot_cone.wgsl
#import local_shadow.wgsl

const MODEL_FLAT: u32 = 0u;
const MODEL_GOURAUD: u32 = 1u;
const MODEL_PHONG: u32 = 2u;
const MODEL_BLINN_PHONG: u32 = 3u;
const MODEL_COOK_TORRANCE: u32 = 4u;
const MODEL_GGX: u32 = 5u;
const MODEL_OREN_NAYAR: u32 = 6u;
const MODEL_MINNAERT: u32 = 7u;
const MODEL_LAMBERT: u32 = 8u;
// Unlit draws evaluate no light; `lit.wgsl` returns their albedo.
const MODEL_UNLIT: u32 = 9u;

const AREA_BOOK: u32 = 0u;
const AREA_EXACT: u32 = 1u;

// Set per pipeline (`LitVariant::constants`): the reflection model (`ShadingModel::index`) and
// the area-light evaluation (`AreaMode::index`): the book's 3 × 2 points, the exact polygon
// integral, or otherwise AREA_SAMPLES² reference samples.
override SHADING_MODEL: u32 = MODEL_PHONG;
override AREA_MODE: u32 = AREA_BOOK;
override AREA_SAMPLES: u32 = 1u;

// The vec4s of a draw's light window (`lit_variant::LIGHT_WORDS`): a constant, since it sizes a
// uniform array.
const LIGHT_WORDS: u32 = 4096u;

// book §6.7.7: each book sample adds N·L / (0.01·3.14²·r²), i.e. an intensity of 1/0.098596 per
// unit colour; the exact and reference evaluations give the rectangle that intensity along its
// normal (radiance × area), so the three agree straight below a light.
const BOOK_AREA_FACTOR: f32 = 0.098596;

struct Frame {
    view_proj: mat4x4<f32>,
    camera_position: vec4<f32>,
    // xyz towards the sun.
    sun_direction: vec4<f32>,
    sun_color: vec4<f32>,
    ambient: vec4<f32>,
    // constant, linear, quadratic (book §6.7.4 lamps), unused.
    attenuation: vec4<f32>,
    // The exposure of the `_display` entry points, the mip bias of textured draws, unused ×2.
    display: vec4<f32>,
    // The sky's light as nine spherical-harmonic coefficients (rgb), convolved for irradiance
    // and divided by π: `sky::SkyIrradiance`.
    sky_ambient: array<vec4<f32>, 9>,
};

struct Object {
    model: mat4x4<f32>,
    // The inverse transpose of the model's 3 × 3 (book §6.6.2), one column per vec4.
    normal_matrix: mat3x3<f32>,
    material0: vec4<f32>,
    material1: vec4<f32>,
    material2: vec4<f32>,
    // How many points, spots and rectangles the draw's window holds, for looped light kinds.
    light_counts: vec4<u32>,
    // Textured draws: texture repeats per unit of the mesh's uvs; model draws: in z the uv set
    // of each map (`MAP_*` bits) and whether the roughness and metalness come from a map.
    surface: vec4<f32>,
    // Model draws: the light the material gives off (linear rgb) and the normal map's scale.
    emissive: vec4<f32>,
    // Model draws: what the base colour map's texels are multiplied by, the inverse of its
    // mean (`MaterialMaps::base_color_mean`), unused w.
    base_color_scale: vec4<f32>,
};

// A lamp (its direction is unused) or a headlight: 4 words of `draw_lights`.
struct PointSpot {
    // xyz, 1 / range².
    position: vec4<f32>,
    // xyz unit axis, cosine of the cutoff half-angle.
    direction: vec4<f32>,
    // rgb, fall-off exponent (book eq. 6.41).
    color: vec4<f32>,
    // Its shadow maps (`LocalShadowPlan::word`): x the first layer (−1 for none), y 1 for a
    // lamp's cube of six, z the normal offset per metre from the light.
    shadow: vec4<f32>,
};

// A tunnel's area light: 5 words of `draw_lights`.
struct Rect {
    // xyz, 1 / range².
    center: vec4<f32>,
    half_u: vec4<f32>,
    half_v: vec4<f32>,
    // The lit side: a point p is lit where dot(p − center, normal) > 0.
    normal: vec4<f32>,
    color: vec4<f32>,
};

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<uniform> object: Object;
// Each draw's own copy of the lights that reach it, bound at a dynamic offset. A uniform, not a
// storage array: llvmpipe reads storage at a per-lane index one lane at a time behind a bounds
// check and a branch, uniforms with one gather.
@group(0) @binding(2) var<uniform> draw_lights: array<vec4<f32>, LIGHT_WORDS>;
// The draw's point, spot and rectangle counts for looped light kinds, set by each entry point:
// from a flat varying in fragment shaders, where llvmpipe would read the uniform per fragment
// and per loop test.
var<private> draw_light_counts: vec4<u32>;

fn point_spot_at(word: u32) -> PointSpot {
    return PointSpot(draw_lights[word], draw_lights[word + 1u], draw_lights[word + 2u], draw_lights[word + 3u]);
}

fn rect_at(word: u32) -> Rect {
    return Rect(draw_lights[word], draw_lights[word + 1u], draw_lights[word + 2u], draw_lights[word + 3u], draw_lights[word + 4u]);
}

fn reflect_model(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, m: Material) -> vec3<f32> {
    switch SHADING_MODEL {
        case MODEL_BLINN_PHONG: { return reflect_blinn_phong(n, l, v, m); }
        case MODEL_COOK_TORRANCE: { return reflect_cook_torrance(n, l, v, m); }
        case MODEL_GGX: { return reflect_ggx(n, l, v, m); }
        case MODEL_OREN_NAYAR: { return reflect_oren_nayar(n, l, v, m); }
        case MODEL_MINNAERT: { return reflect_minnaert(n, l, v, m); }
        case MODEL_LAMBERT: { return reflect_lambert(n, l, m); }
        case MODEL_UNLIT: { return vec3<f32>(0.0); }
        // Flat and Gouraud are shading techniques (book §6.8) over the Phong model.
        default: { return reflect_phong(n, l, v, m); }
    }
}

// Smoothly reaches 0 at the light's range (Karis 2013), so a light culled beyond its range is
// exact. From squared distances: no square root or division per light.
fn range_window(distance_squared: f32, inverse_range_squared: f32) -> f32 {
    let x2 = distance_squared * inverse_range_squared;
    let w = clamp(1.0 - x2 * x2, 0.0, 1.0);
    return w * w;
}

// The unit direction towards a lamp or headlight and its attenuation 1/(c + l·d + q·d²) (book
// §6.7.4) with the range window, from one inverse square root and one division.
struct Incidence {
    l: vec3<f32>,
    attenuation: f32,
};

fn incidence(light: PointSpot, p: vec3<f32>, n: vec3<f32>) -> Incidence {
    let to_light = light.position.xyz - p;
    let distance_squared = dot(to_light, to_light);
    let inverse_distance = inverseSqrt(max(distance_squared, EPSILON * EPSILON));
    // A light at the shaded point shines along the normal.
    let l = select(n, to_light * inverse_distance, distance_squared > EPSILON * EPSILON);
    let distance = distance_squared * inverse_distance;
    let a = frame.attenuation.xyz;
    let falloff = max(a.x + a.y * distance + a.z * distance_squared, EPSILON);
    return Incidence(l, range_window(distance_squared, light.position.w) / falloff);
}

// `_shadowed`: times the share of the light its own maps let through (local_shadow.wgsl), which
// a variant calls for the lights of its window that have maps.
fn point_light(light: PointSpot, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, m: Material) -> vec3<f32> {
    let i = incidence(light, p, n);
    return reflect_model(n, i.l, v, m) * light.color.rgb * i.attenuation;
}

fn point_light_shadowed(light: PointSpot, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, m: Material) -> vec3<f32> {
    return point_light(light, p, n, v, m) * lamp_visibility(light.shadow, light.position.xyz, p, n);
}

// `layer`: the spot's first shadow layer, a constant (`spot_visibility`).
fn spot_light_shadowed(light: PointSpot, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, m: Material, layer: i32) -> vec3<f32> {
    // Looked up before the cone's branch: lavapipe miscompiles a depth comparison in a branch.
    let shadow = spot_visibility(light.shadow, light.position.xyz, p, n, layer);
    return spot_light(light, p, n, v, m) * shadow;
}

fn spot_light(light: PointSpot, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, m: Material) -> vec3<f32> {
    let i = incidence(light, p, n);
    let cone = spot_cone(light.direction.xyz, light.direction.w, light.color.w, -i.l);
    if cone <= 0.0 {
        return vec3<f32>(0.0);
    }
    return reflect_model(n, i.l, v, m) * light.color.rgb * (cone * i.attenuation);
}

// The book's approximation: the corners and long-edge midpoints of the rectangle as 6 point
// lights, each counted only on the lit side (book §6.7.7).
fn rect_book(light: Rect, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, m: Material) -> vec3<f32> {
    var sum = vec3<f32>(0.0);
    for (var iy = 0; iy < 3; iy++) {
        for (var ix = 0; ix < 2; ix++) {
            let sample = light.center.xyz + light.half_u.xyz * f32(2 * ix - 1) + light.half_v.xyz * f32(iy - 1);
            let to_sample = sample - p;
            if dot(-to_sample, light.normal.xyz) > 0.0 {
                let distance_squared = max(dot(to_sample, to_sample), EPSILON);
                let l = safe_normalize(to_sample, n);
                sum += reflect_model(n, l, v, m) / (BOOK_AREA_FACTOR * distance_squared);
            }
        }
    }
    return sum / 6.0;
}

// Lambert's vector form factor of a polygon seen from the origin, F = Σ θᵢ · unit(vᵢ × vᵢ₊₁) / 2π,
// of the rectangle clipped to the half-space above the tangent plane. Each edge adds its part
// above the plane, and the plane closes the polygon from where it leaves the half-space (exit)
// to where it comes back (entry): the edges a Sutherland-Hodgman clip would emit, chosen with
// selects. llvmpipe runs both sides of every branch, so this costs 5 edges where clipping with
// branches cost 9; and no arrays, whose per-lane indexing made this path 3x slower than 16
// point samples on llvmpipe.
struct Clip {
    form_factor: vec3<f32>,
    exit: vec3<f32>,
    entry: vec3<f32>,
    crossed: bool,
};

// One edge's term over 2π, between unit directions u and w: (u × w) · θ / (2π sin θ), with
// θ / sin θ from Hill and Heitz's rational fit (the LTC area-light code, 2016), where atan2, a
// square root and a division cost llvmpipe about twice as much. For an edge wider than a right
// angle the fit is taken on the supplement.
fn edge_form_factor(u: vec3<f32>, w: vec3<f32>) -> vec3<f32> {
    let x = dot(u, w);
    let y = abs(x);
    let fit = (0.8543985 + (0.4965155 + 0.0145206 * y) * y) / (3.4175940 + (4.1616724 + y) * y);
    let theta_over_sine = select(0.5 * inverseSqrt(max(1.0 - x * x, 1e-7)) - fit, fit, x > 0.0);
    return cross(u, w) * theta_over_sine;
}

// The edge a → b (corners relative to the shaded point; ua, ub their unit directions): its
// part above the plane, and where it crosses the plane.
fn clip_edge(clip: Clip, a: vec3<f32>, b: vec3<f32>, ua: vec3<f32>, ub: vec3<f32>, n: vec3<f32>) -> Clip {
    let da = dot(a, n);
    let db = dot(b, n);
    let a_above = da >= 0.0;
    let b_above = db >= 0.0;
    let crosses = a_above != b_above;
    let crossing = safe_normalize(mix(a, b, da / select(1.0, da - db, crosses)), n);
    let start = select(crossing, ua, a_above);
    let end = select(crossing, ub, b_above);
    var next = clip;
    next.form_factor += select(vec3<f32>(0.0), edge_form_factor(start, end), a_above || b_above);
    next.exit = select(clip.exit, crossing, a_above && !b_above);
    next.entry = select(clip.entry, crossing, b_above && !a_above);
    next.crossed = clip.crossed || crosses;
    return next;
}

// The exact diffuse integral of a uniformly emitting rectangle: irradiance = π · radiance ·
// |n · F|. Other models take the BRDF along F's direction, the light's centre of mass as p sees it.
fn rect_exact(light: Rect, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, m: Material, radiance: vec3<f32>) -> vec3<f32> {
    let c = light.center.xyz - p;
    let u = light.half_u.xyz;
    let w = light.half_v.xyz;
    let c0 = c - u - w;
    let c1 = c + u - w;
    let c2 = c + u + w;
    let c3 = c - u + w;
    let u0 = safe_normalize(c0, n);
    let u1 = safe_normalize(c1, n);
    let u2 = safe_normalize(c2, n);
    let u3 = safe_normalize(c3, n);
    var clip = Clip(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0), false);
    clip = clip_edge(clip, c0, c1, u0, u1, n);
    clip = clip_edge(clip, c1, c2, u1, u2, n);
    clip = clip_edge(clip, c2, c3, u2, u3, n);
    clip = clip_edge(clip, c3, c0, u3, u0, n);
    let closing = select(vec3<f32>(0.0), edge_form_factor(clip.exit, clip.entry), clip.crossed);
    // Wholly below the plane, every term is zero and so is the light.
    let form_factor = clip.form_factor + closing;
    let cosine = abs(dot(n, form_factor));
    let l = safe_normalize(form_factor * sign(dot(n, form_factor)), n);
    let n_dot_l = max(dot(n, l), EPSILON);
    // E/π in the lights' units, which are the book's (intensity/π): see `rect_light`.
    return reflect_model(n, l, v, m) / n_dot_l * radiance * (PI * cosine);
}

// Many samples at cell centres, each weighted by both cosines: the reference the accuracy
// table compares the book's approximation and the exact integral against.
fn rect_reference(light: Rect, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, m: Material, radiance: vec3<f32>) -> vec3<f32> {
    let cells = f32(AREA_SAMPLES);
    let cell_area = 4.0 * length(cross(light.half_u.xyz, light.half_v.xyz)) / (cells * cells);
    var sum = vec3<f32>(0.0);
    for (var iy = 0u; iy < AREA_SAMPLES; iy++) {
        for (var ix = 0u; ix < AREA_SAMPLES; ix++) {
            let s = (vec2<f32>(f32(ix), f32(iy)) + 0.5) / cells * 2.0 - 1.0;
            let to_sample = light.center.xyz + light.half_u.xyz * s.x + light.half_v.xyz * s.y - p;
            let distance_squared = max(dot(to_sample, to_sample), EPSILON);
            let l = safe_normalize(to_sample, n);
            let emitter_cosine = max(dot(-l, light.normal.xyz), 0.0);
            sum += reflect_model(n, l, v, m) * (emitter_cosine / distance_squared);
        }
    }
    return sum * radiance * cell_area;
}

fn rect_light(light: Rect, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, m: Material) -> vec3<f32> {
    let from_center = p - light.center.xyz;
    if dot(from_center, light.normal.xyz) <= 0.0 {
        return vec3<f32>(0.0);
    }
    let window = range_window(dot(from_center, from_center), light.center.w);
    if AREA_MODE == AREA_BOOK {
        return rect_book(light, p, n, v, m) * light.color.rgb * window;
    }
    let area = 4.0 * length(cross(light.half_u.xyz, light.half_v.xyz));
    if area <= EPSILON {
        return vec3<f32>(0.0);
    }
    // Light colours are in the book's units: a point light of colour c adds reflect · c / r²,
    // i.e. its intensity over π. A rectangle of this "radiance" has intensity radiance · area
    // along its normal, the book's 1/0.098596 per unit colour.
    let radiance = light.color.rgb / (BOOK_AREA_FACTOR * area);
    if AREA_MODE == AREA_EXACT {
        return rect_exact(light, p, n, v, m, radiance) * window;
    }
    return rect_reference(light, p, n, v, m, radiance) * window;
}
