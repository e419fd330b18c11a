// Local lights' shadows looked up in their maps (book §8.3 with a perspective light camera), in
// local_shadow.wgsl's place: a headlight's one map, or the face of a lamp's cube that the
// direction from the lamp falls in (`shadow::cube_face`), each a layer of one 2D array. A
// light without maps (layer −1) is lit; the tap runs either way and is selected, since lavapipe
// miscompiles a depth comparison inside a branch on a uniform value.

struct LocalShadow {
    // World to clip space of each layer (`LocalShadowPlan::layers`).
    to_clip: array<mat4x4<f32>, 26>,
};

@group(3) @binding(3) var local_maps: texture_depth_2d_array;
@group(3) @binding(4) var local_sampler: sampler_comparison;
@group(3) @binding(5) var<uniform> local_shadow: LocalShadow;

// The face of a lamp's cube that direction d falls in: +X, −X, +Y, −Y, +Z, −Z.
fn cube_face(d: vec3<f32>) -> i32 {
    let a = abs(d);
    let x = select(1, 0, d.x >= 0.0);
    let y = select(3, 2, d.y >= 0.0);
    let z = select(5, 4, d.z >= 0.0);
    return select(select(z, y, a.y >= a.z), x, a.x >= a.y && a.x >= a.z);
}

// `shadow`: the light's shadow word; `light` its position. p moved off the surface along n by
// the normal offset, which grows with the distance as the map's texels do.
fn moved_off(shadow: vec4<f32>, light: vec3<f32>, p: vec3<f32>, n: vec3<f32>) -> vec4<f32> {
    return vec4<f32>(p + n * (shadow.z * distance(p, light)), 1.0);
}

// A headlight's shadow through `layer`, its first (`shadow.x`): a constant at every call
// (draw_lights.wgsl's k-th spot that casts has layer k), since indexing the block by a value
// read from the window makes llvmpipe gather each lane's matrix apart.
fn spot_visibility(shadow: vec4<f32>, light: vec3<f32>, p: vec3<f32>, n: vec3<f32>, layer: i32) -> f32 {
    return layer_visibility(local_shadow.to_clip[layer] * moved_off(shadow, light, p, n), layer, shadow.x >= 0.0);
}

// A lamp's shadow, through the face of its cube that the direction from it falls in.
fn lamp_visibility(shadow: vec4<f32>, light: vec3<f32>, p: vec3<f32>, n: vec3<f32>) -> f32 {
    let layer = clamp(i32(shadow.x) + cube_face(p - light), 0, 25);
    return layer_visibility(local_shadow.to_clip[layer] * moved_off(shadow, light, p, n), layer, shadow.x >= 0.0);
}

// The 2 × 2 bilinear comparison (hardware PCF) at `clip`, the point's clip position in `layer`;
// lit where the light casts no shadow (`casts` false).
fn layer_visibility(clip: vec4<f32>, layer: i32, casts: bool) -> f32 {
    let ndc = clip.xyz / max(clip.w, 1e-6);
    let uv = vec2<f32>(0.5 * ndc.x + 0.5, 0.5 - 0.5 * ndc.y);
    let lit = textureSampleCompareLevel(local_maps, local_sampler, uv, layer, clamp(ndc.z, 0.0, 1.0));
    // Beyond the map's square (a wide cone's cut edge) or behind the light: lit.
    let inside = clip.w > 0.0 && all(abs(ndc.xy) <= vec2<f32>(1.0));
    return select(1.0, lit, casts && inside);
}
