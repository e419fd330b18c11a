// Lit solids (book chapter 6): every light that reaches a draw, through one reflection model,
// into linear HDR or, in the `_display` entry points, tone-mapped display colours.
//
// `draw_lights_sum` comes from draw_lights.wgsl, which a pipeline's variant replaces with a call
// per light of the draw up to a few of a kind and a loop beyond, so a frame with only the sun
// compiles no lamp, spot or area-light code at all.

#import lit_lights.wgsl
#import tone_curves.wgsl
#import draw_lights.wgsl

// Set per pipeline (`LitVariant::constants`): whether the sun's term is evaluated.
override HAS_SUN: bool = true;

fn unpack_material(m0: vec4<f32>, m1: vec4<f32>, m2: vec4<f32>) -> Material {
    return Material(m0.rgb, m0.a, m1.x, m1.y, m1.z, m1.w, m2.x, m2.y, m2.z, m2.w);
}

// Everything that reaches point p with normal n, seen along v, clamped to the f16 range. The
// draw's points, spots and rectangles follow one another in `draw_lights` from `first_word` on.
fn shade(p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, m: Material, first_word: u32) -> vec3<f32> {
    return shade_over(ambient_term(m), p, n, v, m, first_word);
}

// book eq. 6.58: the ambient term once, not once per light.
fn ambient_term(m: Material) -> vec3<f32> {
    return m.base_color * (m.ambient * frame.ambient.rgb);
}

// `shade` with the ambient term given: a fragment shader gets it as a flat varying.
fn shade_over(ambient: vec3<f32>, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, m: Material, first_word: u32) -> vec3<f32> {
    var color = ambient;
    if HAS_SUN {
        color += reflect_model(n, frame.sun_direction.xyz, v, m) * frame.sun_color.rgb;
    }
    color += draw_lights_sum(p, n, v, m, first_word);
    return min(color, vec3<f32>(MAX_HALF));
}

struct Vertex {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
};

struct Varyings {
    @builtin(position) clip: vec4<f32>,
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

// Per-fragment lighting (Phong shading, book §6.8).
fn lit_color(in: Varyings) -> vec3<f32> {
    draw_light_counts = in.light_counts;
    let v = safe_normalize(in.eye - in.world_position, vec3<f32>(0.0, 1.0, 0.0));
    // An interpolated normal with no length (degenerate input) faces the viewer.
    let n = safe_normalize(in.normal, v);
    let m = unpack_material(in.material0, in.material1, in.material2);
    // A draw's own window starts at word 0.
    return shade_over(in.ambient_exposure.rgb, in.world_position, n, v, m, 0u);
}

@fragment
fn fs_lit(in: Varyings) -> @location(0) vec4<f32> {
    return vec4<f32>(lit_color(in), 1.0);
}

// The same, tone-mapped and display-encoded: for frames where nothing else reads the HDR image.
@fragment
fn fs_lit_display(in: Varyings) -> @location(0) vec4<f32> {
    return display_color(lit_color(in), in.ambient_exposure.w);
}

struct GouraudVaryings {
    @builtin(position) clip: vec4<f32>,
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
    out.color = vec4<f32>(shade(world.xyz, n, v, m, 0u), frame.display.x);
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
    @builtin(position) clip: vec4<f32>,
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
    out.color = vec4<f32>(shade(centre, n, v, m, 0u), frame.display.x);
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
