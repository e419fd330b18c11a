// The sun's shadow (book chapter 8), which shadowed lit variants replace with shadow_depth.wgsl
// or shadow_packed.wgsl: here the sun reaches every point.

// The tint of the map that shadows the fragment (the cascade colours' view); none here.
var<private> seen_tint: vec3<f32> = vec3<f32>(1.0);

fn sun_visibility(p: vec3<f32>, n: vec3<f32>) -> f32 {
    return 1.0;
}
