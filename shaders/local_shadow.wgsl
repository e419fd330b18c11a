// A lamp's or headlight's shadow (book chapter 8), which variants with local shadows replace
// with local_shadow_lookup.wgsl: here every light reaches every point.

fn spot_visibility(shadow: vec4<f32>, light: vec3<f32>, p: vec3<f32>, n: vec3<f32>, layer: i32) -> f32 {
    return 1.0;
}

fn lamp_visibility(shadow: vec4<f32>, light: vec3<f32>, p: vec3<f32>, n: vec3<f32>) -> f32 {
    return 1.0;
}
