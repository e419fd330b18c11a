// The tone-mapping pass: reads the lit frame's linear HDR image and writes display colours.

#import fullscreen.wgsl
#import tone_curves.wgsl

struct Params {
    exposure: f32,
};

@group(0) @binding(0) var hdr: texture_2d<f32>;
@group(0) @binding(1) var<uniform> params: Params;

@fragment
fn fs_tonemap(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    return display_color(textureLoad(hdr, vec2<i32>(position.xy), 0).rgb, params.exposure);
}
