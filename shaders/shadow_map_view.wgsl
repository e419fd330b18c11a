// The Shadows panel's view of the sun's maps: one layer (the draw's instance) of the map array,
// grey by depth (near black, far white), sampled at its texels without filtering.

#import shadow_packing.wgsl

@group(0) @binding(0) var depth_maps: texture_depth_2d_array;
@group(0) @binding(1) var packed_maps: texture_2d_array<f32>;

// Texels a side of the view (`planner::SHADOW_MAP_VIEW_SIZE`).
override VIEW_SIZE: f32 = 256.0;

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(flat) layer: u32,
};

@vertex
fn vs_map_view(@builtin(vertex_index) index: u32, @builtin(instance_index) layer: u32) -> Varyings {
    let corner = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    return Varyings(vec4<f32>(corner * 2.0 - 1.0, 0.0, 1.0), layer);
}

// The map's texel under the view's pixel.
fn texel_of(pixel: vec2<f32>, size: vec2<u32>) -> vec2<u32> {
    return min(vec2<u32>(pixel / VIEW_SIZE * vec2<f32>(size)), size - 1u);
}

@fragment
fn fs_depth(in: Varyings) -> @location(0) vec4<f32> {
    let texel = texel_of(in.clip.xy, textureDimensions(depth_maps));
    return vec4<f32>(vec3<f32>(textureLoad(depth_maps, texel, in.layer, 0)), 1.0);
}

@fragment
fn fs_packed(in: Varyings) -> @location(0) vec4<f32> {
    let texel = texel_of(in.clip.xy, textureDimensions(packed_maps));
    return vec4<f32>(vec3<f32>(unpack_depth(textureLoad(packed_maps, texel, in.layer, 0))), 1.0);
}
