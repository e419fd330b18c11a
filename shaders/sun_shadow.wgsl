// The sun's shadow (book chapter 8), which shadowed lit variants replace with shadow_depth.wgsl
// or shadow_packed.wgsl: here the sun reaches every point.

fn sun_visibility(p: vec3<f32>, n: vec3<f32>) -> f32 {
    return 1.0;
}
