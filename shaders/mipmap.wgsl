// One mip level from the level above it (book §7.3.2's pyramid), by a box filter that loses no
// texel at odd sizes: each texel of the smaller level averages the area of the larger one it
// covers, texels cut by its edges weighted by the part inside. Colour textures are read through
// sRGB views, so the average is taken in linear light; normal maps are averaged as vectors and
// renormalised. The chain runs in a 16-bit float scratch texture and each level is stored in 8
// bits once, so rounding does not build up down the chain.

#import fullscreen.wgsl
#import normal_maps.wgsl

// Set per pipeline: whether the texture is a normal map; whether the source holds stored texels
// (a normal map's encoded ones) or the scratch chain's vectors; whether the target stores texels;
// whether the target is half the source (a new level) or the same size (storing a level).
override NORMALS: bool = false;
override FROM_TEXELS: bool = true;
override TO_TEXELS: bool = false;
override HALVE: bool = true;

@group(0) @binding(0) var source: texture_2d<f32>;

// The weight of source texel i (covering [i, i + 1)) inside the span [start, end).
fn overlap(i: f32, start: f32, end: f32) -> f32 {
    return max(min(i + 1.0, end) - max(i, start), 0.0);
}

@fragment
fn fs_downsample(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let source_size = vec2<f32>(textureDimensions(source));
    let target_size = select(source_size, max(floor(source_size * 0.5), vec2<f32>(1.0)), HALVE);
    let ratio = source_size / target_size;
    let texel = floor(position.xy);
    let start = texel * ratio;
    let end = start + ratio;
    let first = floor(start);
    var sum = vec4<f32>(0.0);
    // A span is at most 3 texels long (3 → 1), so it touches at most 4 per axis.
    for (var y = 0; y < 4; y++) {
        let row = first.y + f32(y);
        let wy = overlap(row, start.y, end.y);
        for (var x = 0; x < 4; x++) {
            let column = first.x + f32(x);
            let w = overlap(column, start.x, end.x) * wy;
            if w > 0.0 {
                var value = textureLoad(source, vec2<i32>(i32(column), i32(row)), 0);
                if NORMALS && FROM_TEXELS {
                    value = vec4<f32>(decode_normal(value.xyz), value.w);
                }
                sum += value * w;
            }
        }
    }
    let mean = sum / (ratio.x * ratio.y);
    if !NORMALS {
        return mean;
    }
    // A level whose texels cancel out (opposite slopes) keeps facing out of the surface.
    let length_squared = dot(mean.xyz, mean.xyz);
    let n = select(vec3<f32>(0.0, 0.0, 1.0), mean.xyz * inverseSqrt(length_squared), length_squared > 1e-12);
    return vec4<f32>(select(n, encode_normal(n), TO_TEXELS), mean.w);
}
