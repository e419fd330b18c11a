// The Shadows panel's view of the sun's maps: one layer of the map array (bound on its own),
// grey by depth (near black, far white), read at its texels without filtering.

#import fullscreen.wgsl
#import shadow_packing.wgsl

@group(0) @binding(0) var depth_map: texture_depth_2d;
@group(0) @binding(1) var packed_map: texture_2d<f32>;

// Texels a side of the view (`planner::SHADOW_MAP_VIEW_SIZE`).
override VIEW_SIZE: f32 = 256.0;
// The share of the layer's side the map takes from its top-left corner (`LightCamera::extent`),
// which the view fills.
override MAP_EXTENT: f32 = 1.0;

// The map's texel under the view's pixel.
fn texel_of(pixel: vec2<f32>, size: vec2<u32>) -> vec2<u32> {
    return min(vec2<u32>(pixel / VIEW_SIZE * MAP_EXTENT * vec2<f32>(size)), size - 1u);
}

@fragment
fn fs_depth(@builtin(position) pixel: vec4<f32>) -> @location(0) vec4<f32> {
    let texel = texel_of(pixel.xy, textureDimensions(depth_map));
    return vec4<f32>(vec3<f32>(textureLoad(depth_map, texel, 0)), 1.0);
}

@fragment
fn fs_packed(@builtin(position) pixel: vec4<f32>) -> @location(0) vec4<f32> {
    let texel = texel_of(pixel.xy, textureDimensions(packed_map));
    return vec4<f32>(vec3<f32>(unpack_depth(textureLoad(packed_map, texel, 0))), 1.0);
}
