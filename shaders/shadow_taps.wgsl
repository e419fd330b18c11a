// Shadow-map taps of a `Depth32Float` map (book §8.3, the port: wgpu samples depth directly).

@group(3) @binding(0) var shadow_map: texture_depth_2d_array;
// LessEqual, bilinear: the 2×2 tests around uv, weighted (hardware PCF).
@group(3) @binding(1) var shadow_sampler: sampler_comparison;

fn shadow_tap(uv: vec2<f32>, layer: i32, reference: f32) -> f32 {
    return textureSampleCompareLevel(shadow_map, shadow_sampler, uv, layer, reference);
}

// The depth of the texel under uv.
fn shadow_depth(uv: vec2<f32>, layer: i32) -> f32 {
    let size = vec2<i32>(textureDimensions(shadow_map));
    let texel = clamp(vec2<i32>(floor(uv * vec2<f32>(size))), vec2<i32>(0), size - 1);
    return textureLoad(shadow_map, texel, layer, 0);
}
