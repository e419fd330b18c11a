// The shadow pass (book §8.3): casters seen from the sun's light camera. A depth map needs no
// colour; the book's RGBA8 map writes the depth as digits (shadow_packing.wgsl).

#import shadow_packing.wgsl

struct CasterView {
    view_proj: mat4x4<f32>,
};

struct Caster {
    model: mat4x4<f32>,
};

@group(0) @binding(0) var<uniform> light: CasterView;
@group(0) @binding(1) var<uniform> caster: Caster;

// The slope-scaled bias of the RGBA8 map, which a depth map gets from its pipeline's depth bias.
override SLOPE_BIAS: f32 = 0.0;

@vertex
fn vs_caster(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return light.view_proj * caster.model * vec4<f32>(position, 1.0);
}

// The share of its layer's side a corner map takes (`LightCamera::extent`).
override CORNER_EXTENT: f32 = 1.0;

// A corner map's clear: the far depth over the top-left `CORNER_EXTENT` of the layer, a strip of
// two triangles (the rest of the layer is not the map's, and a pass's clear would fill it all).
@vertex
fn vs_corner_clear(@builtin(vertex_index) vertex: u32) -> @builtin(position) vec4<f32> {
    let corner = vec2<f32>(f32(vertex & 1u), f32(vertex >> 1u)) * (2.0 * CORNER_EXTENT);
    // Map t points down, clip y up.
    return vec4<f32>(corner.x - 1.0, 1.0 - corner.y, 1.0, 1.0);
}

// The RGBA8 map's digits of the far depth (`pack_depth(1.0)`), which its clear writes.
@fragment
fn fs_corner_clear_packed() -> @location(0) vec4<f32> {
    return vec4<f32>(1.0);
}

@fragment
fn fs_packed(@builtin(position) fragment: vec4<f32>) -> @location(0) vec4<f32> {
    let slope = max(abs(dpdx(fragment.z)), abs(dpdy(fragment.z)));
    return pack_depth(min(fragment.z + SLOPE_BIAS * slope, 1.0));
}
