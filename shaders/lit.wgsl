// Lit solids (book chapter 6): every light that reaches a draw, through one reflection model,
// into linear HDR or, in the `_display` entry points, tone-mapped display colours.
//
// `draw_lights_sum` comes from draw_lights.wgsl, which a pipeline's variant replaces with a call
// per light of the draw up to a few of a kind and a loop beyond, so a frame with only the sun
// compiles no lamp, spot or area-light code at all.

#import lit_lights.wgsl
#import tone_curves.wgsl
#import draw_lights.wgsl
#import reflections.wgsl
#import sun_shadow.wgsl

// Set per pipeline (`LitVariant::constants`): whether the sun's term is evaluated, and whether
// the ambient light is the sky's along the normal rather than the frame's constant.
override HAS_SUN: bool = true;
override SKY_AMBIENT: bool = false;
// The book client's shadow look (book §8.3): the whole colour × 0.6 where the sun is shadowed,
// rather than the sun's direct light alone.
override BOOK_SHADOW: bool = false;
const BOOK_SHADOW_FACTOR: f32 = 0.6;
// Set per pipeline (`ShadowView`): 0 the colour; 1 the sun's visibility (red) where the surface
// faces the sun (green), not tone-mapped, for the shadows' error measure; 2 the colour tinted by
// the map that shadows the point (the Shadows panel's cascade colours). Per-fragment models only.
override SHADOW_VIEW: u32 = 0u;
// What the fragment's sun term saw: the sun's visibility, and 1 where the surface faces the sun.
var<private> seen_sun: vec2<f32> = vec2<f32>(1.0, 0.0);

fn shown_linear(color: vec3<f32>) -> vec4<f32> {
    if SHADOW_VIEW == 1u {
        return vec4<f32>(seen_sun, 0.0, 1.0);
    }
    return vec4<f32>(color * layer_tint(), 1.0);
}

fn shown_display(color: vec3<f32>, exposure: f32) -> vec4<f32> {
    if SHADOW_VIEW == 1u {
        return vec4<f32>(seen_sun, 0.0, 1.0);
    }
    return display_color(color * layer_tint(), exposure);
}

// The tint of the map that shadows the point in the cascade colours' view (`seen_tint`); white
// in the other views.
fn layer_tint() -> vec3<f32> {
    if SHADOW_VIEW != 2u {
        return vec3<f32>(1.0);
    }
    return seen_tint;
}

// The share of the sun's direct light that reaches p: a shadowed point keeps its ambient term
// and the other lights (book §8.1); under the book's look all of it (see `book_shadowed`).
fn sun_share(p: vec3<f32>, n: vec3<f32>) -> f32 {
    if BOOK_SHADOW {
        return 1.0;
    }
    let visibility = sun_visibility(p, n);
    seen_sun.x = visibility;
    return visibility;
}

fn book_shadowed(color: vec3<f32>, p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    if BOOK_SHADOW {
        let visibility = sun_visibility(p, n);
        seen_sun.x = visibility;
        return color * mix(BOOK_SHADOW_FACTOR, 1.0, visibility);
    }
    return color;
}

fn unpack_material(m0: vec4<f32>, m1: vec4<f32>, m2: vec4<f32>) -> Material {
    return Material(m0.rgb, m0.a, m1.x, m1.y, m1.z, m1.w, m2.x, m2.y, m2.z, m2.w);
}

// Everything that reaches point p with normal n, seen along v, clamped to the f16 range. The
// draw's points, spots and rectangles follow one another in `draw_lights` from `first_word` on.
fn shade(p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, m: Material, first_word: u32) -> vec3<f32> {
    return shade_over(ambient_along(ambient_term(m), m, n), p, n, v, m, first_word);
}

// book eq. 6.58: the ambient term once, not once per light.
fn ambient_term(m: Material) -> vec3<f32> {
    return m.base_color * (m.ambient * frame.ambient.rgb);
}

// The sky's light on a surface facing unit n: its nine harmonics (Ramamoorthi and Hanrahan).
fn sky_light(n: vec3<f32>) -> vec3<f32> {
    let c = frame.sky_ambient;
    let sum = c[0].rgb * 0.282095
        + (c[1].rgb * n.y + c[2].rgb * n.z + c[3].rgb * n.x) * 0.488603
        + (c[4].rgb * (n.x * n.y) + c[5].rgb * (n.y * n.z) + c[7].rgb * (n.x * n.z)) * 1.092548
        + c[6].rgb * (0.315392 * (3.0 * n.z * n.z - 1.0))
        + c[8].rgb * (0.546274 * (n.x * n.x - n.y * n.y));
    return max(sum, vec3<f32>(0.0));
}

// The ambient term of a surface facing n: `constant` (eq. 6.58's, which a fragment shader gets
// from its vertices: llvmpipe does not hoist a uniform read per fragment), or with SKY_AMBIENT
// the sky's light along n, the environment as light (book §7.7).
fn ambient_along(constant: vec3<f32>, m: Material, n: vec3<f32>) -> vec3<f32> {
    if SKY_AMBIENT {
        return m.base_color * (m.ambient * sky_light(n));
    }
    return constant;
}

// `shade` with the ambient term given: a fragment shader gets it as a flat varying.
fn shade_over(ambient: vec3<f32>, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, m: Material, first_word: u32) -> vec3<f32> {
    var color = ambient;
    if HAS_SUN {
        color += reflect_model(n, frame.sun_direction.xyz, v, m) * (frame.sun_color.rgb * sun_share(p, n));
        seen_sun.y = select(0.0, 1.0, dot(n, frame.sun_direction.xyz) > 0.0);
    }
    color += draw_lights_sum(p, n, v, m, first_word);
    color += reflected_light(n, v, m);
    return min(color, vec3<f32>(MAX_HALF));
}

struct Vertex {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
};

struct Varyings {
    @invariant @builtin(position) clip: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    // Per-draw values as flat varyings: on llvmpipe a uniform read per fragment is not hoisted.
    @location(2) @interpolate(flat) material0: vec4<f32>,
    @location(3) @interpolate(flat) material1: vec4<f32>,
    @location(4) @interpolate(flat) material2: vec4<f32>,
    // The draw's ambient term and the exposure.
    @location(5) @interpolate(flat) ambient_exposure: vec4<f32>,
    @location(6) @interpolate(flat) light_counts: vec4<u32>,
    @location(7) @interpolate(flat) eye: vec3<f32>,
};

@vertex
fn vs_lit(vertex: Vertex) -> Varyings {
    let world = object.model * vec4<f32>(vertex.position, 1.0);
    var out: Varyings;
    out.clip = frame.view_proj * world;
    out.world_position = world.xyz;
    out.normal = object.normal_matrix * vertex.normal;
    out.material0 = object.material0;
    out.material1 = object.material1;
    out.material2 = object.material2;
    let m = unpack_material(object.material0, object.material1, object.material2);
    out.ambient_exposure = vec4<f32>(ambient_term(m), frame.display.x);
    out.light_counts = object.light_counts;
    out.eye = frame.camera_position.xyz;
    return out;
}

fn lit_color(in: Varyings) -> vec3<f32> {
    return book_shadowed(lit_unshadowed(in), in.world_position, safe_normalize(in.normal, vec3<f32>(0.0, 1.0, 0.0)));
}

// Per-fragment lighting (Phong shading, book §6.8).
fn lit_unshadowed(in: Varyings) -> vec3<f32> {
    let m = unpack_material(in.material0, in.material1, in.material2);
    if SHADING_MODEL == MODEL_UNLIT {
        return m.base_color;
    }
    draw_light_counts = in.light_counts;
    let v = safe_normalize(in.eye - in.world_position, vec3<f32>(0.0, 1.0, 0.0));
    // An interpolated normal with no length (degenerate input) faces the viewer.
    let n = safe_normalize(in.normal, v);
    // A draw's own window starts at word 0.
    return shade_over(ambient_along(in.ambient_exposure.rgb, m, n), in.world_position, n, v, m, 0u);
}

@fragment
fn fs_lit(in: Varyings) -> @location(0) vec4<f32> {
    return shown_linear(lit_color(in));
}

// The same, tone-mapped and display-encoded: for frames where nothing else reads the HDR image.
@fragment
fn fs_lit_display(in: Varyings) -> @location(0) vec4<f32> {
    return shown_display(lit_color(in), in.ambient_exposure.w);
}

struct GouraudVaryings {
    @invariant @builtin(position) clip: vec4<f32>,
    // rgb and the exposure, which is the same at every vertex.
    @location(0) color: vec4<f32>,
};

// Gouraud shading (book §6.8): the same lighting at the vertices, colours interpolated.
@vertex
fn vs_gouraud(vertex: Vertex) -> GouraudVaryings {
    draw_light_counts = object.light_counts;
    let world = object.model * vec4<f32>(vertex.position, 1.0);
    let v = safe_normalize(frame.camera_position.xyz - world.xyz, vec3<f32>(0.0, 1.0, 0.0));
    let n = safe_normalize(object.normal_matrix * vertex.normal, vec3<f32>(0.0, 1.0, 0.0));
    let m = unpack_material(object.material0, object.material1, object.material2);
    var out: GouraudVaryings;
    out.clip = frame.view_proj * world;
    out.color = vec4<f32>(book_shadowed(shade(world.xyz, n, v, m, 0u), world.xyz, n), frame.display.x);
    return out;
}

@fragment
fn fs_gouraud(in: GouraudVaryings) -> @location(0) vec4<f32> {
    return vec4<f32>(in.color.rgb, 1.0);
}

@fragment
fn fs_gouraud_display(in: GouraudVaryings) -> @location(0) vec4<f32> {
    return display_color(in.color.rgb, in.color.w);
}

struct FacetedVertex {
    @location(0) position: vec3<f32>,
    @location(1) face_normal: vec3<f32>,
    @location(2) centroid: vec3<f32>,
};

struct FacetedVaryings {
    @invariant @builtin(position) clip: vec4<f32>,
    // rgb and the exposure; flat: the first corner's, which every corner computes alike.
    @location(0) @interpolate(flat) color: vec4<f32>,
};

// Flat shading (book §6.8): one colour per face, lit once at its centroid with its own normal
// turned towards the viewer, so highlights and lamp fall-off do not move across a face.
@vertex
fn vs_faceted(vertex: FacetedVertex) -> FacetedVaryings {
    draw_light_counts = object.light_counts;
    let world = object.model * vec4<f32>(vertex.position, 1.0);
    let centre = (object.model * vec4<f32>(vertex.centroid, 1.0)).xyz;
    let v = safe_normalize(frame.camera_position.xyz - centre, vec3<f32>(0.0, 1.0, 0.0));
    // A face without area has no normal: it faces the viewer.
    let face = safe_normalize(object.normal_matrix * vertex.face_normal, v);
    let n = select(face, -face, dot(face, v) < 0.0);
    let m = unpack_material(object.material0, object.material1, object.material2);
    var out: FacetedVaryings;
    out.clip = frame.view_proj * world;
    out.color = vec4<f32>(book_shadowed(shade(centre, n, v, m, 0u), centre, n), frame.display.x);
    return out;
}

@fragment
fn fs_faceted(in: FacetedVaryings) -> @location(0) vec4<f32> {
    return vec4<f32>(in.color.rgb, 1.0);
}

@fragment
fn fs_faceted_display(in: FacetedVaryings) -> @location(0) vec4<f32> {
    return display_color(in.color.rgb, in.color.w);
}

// Textured surfaces (book chapter 7): the albedo from the draw's colour texture, in linear light
// (its sRGB format decodes it), and with a normal map the normal from it (book §7.8).

#import normal_maps.wgsl

// Set per pipeline (`LitVariant::constants`): 0 no normal map, 1 tangent space, 2 the road's
// object space.
override NORMAL_MAP: u32 = 0u;

@group(1) @binding(0) var albedo_map: texture_2d<f32>;
@group(1) @binding(1) var normal_map: texture_2d<f32>;
@group(1) @binding(2) var surface_sampler: sampler;

struct TexturedVertex {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    // xyz along +u, w the handedness of the bitangent (`normals::tangents`).
    @location(3) tangent: vec4<f32>,
};

struct TexturedVaryings {
    @invariant @builtin(position) clip: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) @interpolate(flat) material0: vec4<f32>,
    @location(3) @interpolate(flat) material1: vec4<f32>,
    @location(4) @interpolate(flat) material2: vec4<f32>,
    // The draw's ambient light times kA (the albedo comes per fragment), and the exposure.
    @location(5) @interpolate(flat) ambient_exposure: vec4<f32>,
    @location(6) @interpolate(flat) light_counts: vec4<u32>,
    // The eye, and the mip bias.
    @location(7) @interpolate(flat) eye_bias: vec4<f32>,
    // Perspective-correct, as every varying not marked `linear` (book §7.3.3).
    @location(8) uv: vec2<f32>,
    @location(9) tangent: vec4<f32>,
};

@vertex
fn vs_textured(vertex: TexturedVertex) -> TexturedVaryings {
    let world = object.model * vec4<f32>(vertex.position, 1.0);
    var out: TexturedVaryings;
    out.clip = frame.view_proj * world;
    out.world_position = world.xyz;
    out.normal = object.normal_matrix * vertex.normal;
    out.material0 = object.material0;
    out.material1 = object.material1;
    out.material2 = object.material2;
    out.ambient_exposure = vec4<f32>(object.material0.a * frame.ambient.rgb, frame.display.x);
    out.light_counts = object.light_counts;
    out.eye_bias = vec4<f32>(frame.camera_position.xyz, frame.display.y);
    out.uv = vertex.uv * object.surface.xy;
    // Tangents are directions: the model matrix itself moves them.
    out.tangent = vec4<f32>((object.model * vec4<f32>(vertex.tangent.xyz, 0.0)).xyz, vertex.tangent.w);
    return out;
}

// The normal a decoded normal-map texel stands for, in the surface's tangent frame or, for the road, in
// its object space with blue up (book §7.8.2 swizzles z into y). The road is placed in world
// space, so its object space is the world's.
fn mapped_normal(d: vec3<f32>, n: vec3<f32>, tangent: vec4<f32>) -> vec3<f32> {
    if NORMAL_MAP == 2u {
        return safe_normalize(vec3<f32>(d.x, d.z, d.y), n);
    }
    // Gram-Schmidt against the interpolated normal; without a tangent (no uv area) any
    // direction across the normal serves, and a flat texel still gives n.
    let across = select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 0.0, 1.0), abs(n.x) > 0.9);
    let t = safe_normalize(tangent.xyz - n * dot(n, tangent.xyz), safe_normalize(cross(n, across), n));
    let b = cross(n, t) * select(1.0, -1.0, tangent.w < 0.0);
    return safe_normalize(t * d.x + b * d.y + n * d.z, n);
}

fn textured_color(in: TexturedVaryings) -> vec3<f32> {
    let n = safe_normalize(in.normal, vec3<f32>(0.0, 1.0, 0.0));
    return book_shadowed(textured_unshadowed(in), in.world_position, n);
}

fn textured_unshadowed(in: TexturedVaryings) -> vec3<f32> {
    let bias = in.eye_bias.w;
    let albedo = textureSampleBias(albedo_map, surface_sampler, in.uv, bias).rgb;
    // Sampled before any branch on the model's result: derivatives need every pixel of the quad
    // (a branch on a pipeline constant is uniform).
    var texel = vec3<f32>(0.5, 0.5, 1.0);
    if NORMAL_MAP != 0u {
        texel = textureSampleBias(normal_map, surface_sampler, in.uv, bias).rgb;
    }
    var m = unpack_material(in.material0, in.material1, in.material2);
    m.base_color = albedo;
    if SHADING_MODEL == MODEL_UNLIT {
        return albedo;
    }
    draw_light_counts = in.light_counts;
    let v = safe_normalize(in.eye_bias.xyz - in.world_position, vec3<f32>(0.0, 1.0, 0.0));
    var n = safe_normalize(in.normal, v);
    if NORMAL_MAP != 0u {
        n = mapped_normal(decode_normal(texel), n, in.tangent);
    }
    return shade_over(ambient_along(albedo * in.ambient_exposure.rgb, m, n), in.world_position, n, v, m, 0u);
}

@fragment
fn fs_textured(in: TexturedVaryings) -> @location(0) vec4<f32> {
    return shown_linear(textured_color(in));
}

@fragment
fn fs_textured_display(in: TexturedVaryings) -> @location(0) vec4<f32> {
    return shown_display(textured_color(in), in.ambient_exposure.w);
}

// glTF models' materials (glTF 2.0 §3.9): each map scales its factor per fragment, from one of
// two uv sets through the file's own sampler. Images are used as stored: glTF's uv origin is the
// top-left corner. A map the material lacks is a white (or flat) texel.

@group(1) @binding(3) var base_color_map: texture_2d<f32>;
@group(1) @binding(4) var metallic_roughness_map: texture_2d<f32>;
@group(1) @binding(5) var model_normal_map: texture_2d<f32>;
@group(1) @binding(6) var emissive_map: texture_2d<f32>;
@group(1) @binding(7) var base_color_sampler: sampler;
@group(1) @binding(8) var metallic_roughness_sampler: sampler;
@group(1) @binding(9) var model_normal_sampler: sampler;
@group(1) @binding(10) var emissive_sampler: sampler;

// Bits of `Object.surface.z`: a map reads the second uv set where its bit is set.
const MAP_BASE_COLOR_SET: u32 = 1u;
const MAP_METALLIC_ROUGHNESS_SET: u32 = 2u;
const MAP_NORMAL_SET: u32 = 4u;
const MAP_EMISSIVE_SET: u32 = 8u;
// The material has a metallic-roughness map: its derived terms are made per fragment.
const MAP_METALLIC_ROUGHNESS_FROM_MAP: u32 = 16u;

// `Material::from_pbr`'s derivation, per fragment, keeping the material's kA and F0.
const MAX_SHININESS: f32 = 4096.0;
const DIELECTRIC_F0: f32 = 0.04;

fn with_pbr(m: Material, metalness_in: f32, roughness_in: f32) -> Material {
    let metalness = clamp(metalness_in, 0.0, 1.0);
    let roughness = clamp(roughness_in, MIN_ROUGHNESS, 1.0);
    let alpha = roughness * roughness;
    let shininess = clamp(2.0 / (alpha * alpha) - 2.0, 1.0, MAX_SHININESS);
    let reflectance = DIELECTRIC_F0 + (1.0 - DIELECTRIC_F0) * metalness;
    var out = m;
    out.diffuse = 1.0 - metalness;
    out.specular = min(reflectance * (shininess + 8.0) / 8.0, 1.0);
    out.shininess = shininess;
    out.roughness = roughness;
    out.metalness = metalness;
    out.sigma = atan(alpha);
    out.minnaert_k = 1.0 - 0.5 * roughness;
    return out;
}

struct ModelVertex {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    // The file's or MikkTSpace's: xyz along +u of the normal map's uvs, w the handedness.
    @location(3) tangent: vec4<f32>,
    @location(4) uv1: vec2<f32>,
};

struct ModelVaryings {
    @invariant @builtin(position) clip: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) @interpolate(flat) material0: vec4<f32>,
    @location(3) @interpolate(flat) material1: vec4<f32>,
    @location(4) @interpolate(flat) material2: vec4<f32>,
    @location(5) @interpolate(flat) ambient_exposure: vec4<f32>,
    @location(6) @interpolate(flat) light_counts: vec4<u32>,
    @location(7) @interpolate(flat) eye_bias: vec4<f32>,
    @location(8) uv: vec2<f32>,
    @location(9) tangent: vec4<f32>,
    @location(10) uv1: vec2<f32>,
    // The emissive light and the normal scale.
    @location(11) @interpolate(flat) emissive: vec4<f32>,
    @location(12) @interpolate(flat) map_bits: u32,
    @location(13) @interpolate(flat) base_color_scale: vec3<f32>,
};

@vertex
fn vs_model(vertex: ModelVertex) -> ModelVaryings {
    let world = object.model * vec4<f32>(vertex.position, 1.0);
    var out: ModelVaryings;
    out.clip = frame.view_proj * world;
    out.world_position = world.xyz;
    out.normal = object.normal_matrix * vertex.normal;
    out.material0 = object.material0;
    out.material1 = object.material1;
    out.material2 = object.material2;
    out.ambient_exposure = vec4<f32>(object.material0.a * frame.ambient.rgb, frame.display.x);
    out.light_counts = object.light_counts;
    out.eye_bias = vec4<f32>(frame.camera_position.xyz, frame.display.y);
    out.uv = vertex.uv;
    out.tangent = vec4<f32>((object.model * vec4<f32>(vertex.tangent.xyz, 0.0)).xyz, vertex.tangent.w);
    out.uv1 = vertex.uv1;
    out.emissive = object.emissive;
    out.map_bits = u32(object.surface.z);
    out.base_color_scale = object.base_color_scale.rgb;
    return out;
}

fn model_uv(in: ModelVaryings, set_bit: u32) -> vec2<f32> {
    return select(in.uv, in.uv1, (in.map_bits & set_bit) != 0u);
}

fn model_color(in: ModelVaryings) -> vec3<f32> {
    let n = safe_normalize(in.normal, vec3<f32>(0.0, 1.0, 0.0));
    return book_shadowed(model_unshadowed(in), in.world_position, n);
}

fn model_unshadowed(in: ModelVaryings) -> vec3<f32> {
    let bias = in.eye_bias.w;
    // Every map is sampled before any branch on the result: derivatives need the whole quad.
    let base = textureSampleBias(base_color_map, base_color_sampler, model_uv(in, MAP_BASE_COLOR_SET), bias);
    let metal_rough = textureSampleBias(
        metallic_roughness_map, metallic_roughness_sampler, model_uv(in, MAP_METALLIC_ROUGHNESS_SET), bias);
    let glow = textureSampleBias(emissive_map, emissive_sampler, model_uv(in, MAP_EMISSIVE_SET), bias).rgb;
    var texel = vec3<f32>(0.5, 0.5, 1.0);
    if NORMAL_MAP != 0u {
        texel = textureSampleBias(model_normal_map, model_normal_sampler, model_uv(in, MAP_NORMAL_SET), bias).rgb;
    }
    var m = unpack_material(in.material0, in.material1, in.material2);
    // The material's colour is the factor times the map's mean, so this is the factor times the texel.
    m.base_color = m.base_color * base.rgb * in.base_color_scale;
    if (in.map_bits & MAP_METALLIC_ROUGHNESS_FROM_MAP) != 0u {
        m = with_pbr(m, m.metalness * metal_rough.b, m.roughness * metal_rough.g);
    }
    let emitted = in.emissive.rgb * glow;
    if SHADING_MODEL == MODEL_UNLIT {
        return m.base_color + emitted;
    }
    draw_light_counts = in.light_counts;
    let v = safe_normalize(in.eye_bias.xyz - in.world_position, vec3<f32>(0.0, 1.0, 0.0));
    var n = safe_normalize(in.normal, v);
    if NORMAL_MAP != 0u {
        // glTF's normalTexture.scale scales the map's x and y.
        let d = decode_normal(texel) * vec3<f32>(in.emissive.w, in.emissive.w, 1.0);
        n = mapped_normal(d, n, in.tangent);
    }
    let ambient = ambient_along(m.base_color * in.ambient_exposure.rgb, m, n);
    let lit = shade_over(ambient, in.world_position, n, v, m, 0u);
    return min(lit + emitted, vec3<f32>(MAX_HALF));
}

@fragment
fn fs_model(in: ModelVaryings) -> @location(0) vec4<f32> {
    return shown_linear(model_color(in));
}

@fragment
fn fs_model_display(in: ModelVaryings) -> @location(0) vec4<f32> {
    return shown_display(model_color(in), in.ambient_exposure.w);
}
