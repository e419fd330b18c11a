// Shadow-map taps of the book's RGBA8 map (book §8.3.1), in shadow_taps.wgsl's place: digits
// read with textureLoad, since filtering them blends digits (the book's client samples them
// LINEAR), and the 2×2 tests weighted as a comparison sampler weighs them.

#import shadow_packing.wgsl

@group(3) @binding(0) var shadow_digits: texture_2d_array<f32>;

fn shadow_depth_at(texel: vec2<i32>, layer: i32) -> f32 {
    let size = vec2<i32>(textureDimensions(shadow_digits));
    return unpack_depth(textureLoad(shadow_digits, clamp(texel, vec2<i32>(0), size - 1), layer, 0));
}

fn shadow_depth(uv: vec2<f32>, layer: i32) -> f32 {
    let size = vec2<f32>(textureDimensions(shadow_digits));
    return shadow_depth_at(vec2<i32>(floor(uv * size)), layer);
}

fn texel_test(texel: vec2<i32>, layer: i32, reference: f32) -> f32 {
    return select(0.0, 1.0, reference <= shadow_depth_at(texel, layer));
}

fn shadow_tap(uv: vec2<f32>, layer: i32, reference: f32) -> f32 {
    let st = uv * vec2<f32>(textureDimensions(shadow_digits)) - 0.5;
    let base = floor(st);
    let f = st - base;
    let b = vec2<i32>(base);
    let low = mix(texel_test(b, layer, reference), texel_test(b + vec2<i32>(1, 0), layer, reference), f.x);
    let high = mix(texel_test(b + vec2<i32>(0, 1), layer, reference), texel_test(b + vec2<i32>(1, 1), layer, reference), f.x);
    return mix(low, high, f.y);
}
