// The car's mirror (book §7.6): the glass's quad, textured with what its mirrored camera saw
// through projective texture coordinates divided per fragment (T · P · V' · p, book §7.7.5's
// T), so no affine error bends the image; a dark housing round the glass.

#import tone_curves.wgsl

// The glass's corners (bottom left, bottom right, top right, top left) in the view's clip space,
// and in the mirror texture's (x, y, w: the mirrored camera's clip space); `rim` the housing's
// width over the glass's width (x) and height (y), its linear grey (z), and the exposure (w).
struct MirrorDraw {
    clip: array<vec4<f32>, 4>,
    projective: array<vec4<f32>, 4>,
    rim: vec4<f32>,
};

@group(0) @binding(0) var<uniform> mirror: MirrorDraw;
@group(0) @binding(1) var mirror_texture: texture_2d<f32>;
@group(0) @binding(2) var mirror_sampler: sampler;

struct MirrorVaryings {
    @builtin(position) clip: vec4<f32>,
    @location(0) projective: vec3<f32>,
    @location(1) quad: vec2<f32>,
};

// Two triangles over the corners 0 1 2 and 0 2 3.
@vertex
fn vs_mirror(@builtin(vertex_index) index: u32) -> MirrorVaryings {
    var corners = array<u32, 6>(0u, 1u, 2u, 0u, 2u, 3u);
    var quad = array<vec2<f32>, 4>(vec2<f32>(0.0, 0.0), vec2<f32>(1.0, 0.0), vec2<f32>(1.0, 1.0), vec2<f32>(0.0, 1.0));
    let corner = corners[index];
    var out: MirrorVaryings;
    out.clip = mirror.clip[corner];
    out.projective = mirror.projective[corner].xyw;
    out.quad = quad[corner];
    return out;
}

fn mirror_color(in: MirrorVaryings) -> vec3<f32> {
    // T: the mirrored camera's x, y over w to texture coordinates, v down the rows.
    let ndc = in.projective.xy / in.projective.z;
    let uv = vec2<f32>(0.5 + 0.5 * ndc.x, 0.5 - 0.5 * ndc.y);
    let glass = textureSampleLevel(mirror_texture, mirror_sampler, uv, 0.0).rgb;
    let rim = mirror.rim.xy;
    let on_glass = all(in.quad >= rim) && all(in.quad <= vec2<f32>(1.0) - rim);
    return select(vec3<f32>(mirror.rim.z), glass, on_glass);
}

@fragment
fn fs_mirror(in: MirrorVaryings) -> @location(0) vec4<f32> {
    return vec4<f32>(mirror_color(in), 1.0);
}

@fragment
fn fs_mirror_display(in: MirrorVaryings) -> @location(0) vec4<f32> {
    return display_color(mirror_color(in), mirror.rim.w);
}
