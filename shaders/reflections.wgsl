// Reflections of the environment (book §7.7.4): the cube map (group 2) along the view direction
// reflected about the normal, in world space as the cube is, weighted by Schlick's Fresnel term
// with the material's F0 and metalness, and blurred by roughness through the cube's mip levels,
// in place of the book's cube(R)·specular + diffuse. A variant that reflects nothing compiles
// `lit_variant::NO_REFLECTIONS` in this file's place, which needs no group 2.

#import lighting.wgsl

@group(2) @binding(0) var environment: texture_cube<f32>;
@group(2) @binding(1) var environment_sampler: sampler;

// What the surface (unit n, seen along unit v) reflects of the environment.
fn reflected_light(n: vec3<f32>, v: vec3<f32>, m: Material) -> vec3<f32> {
    let r = reflect(-v, n);
    // Roughness 0 reads the sharp level, roughness 1 the last and most blurred.
    let lod = m.roughness * f32(textureNumLevels(environment) - 1u);
    let seen = textureSampleLevel(environment, environment_sampler, r, lod).rgb;
    let f0 = mix(vec3<f32>(m.f0), m.base_color, m.metalness);
    // Rough surfaces brighten less at grazing angles (Lagarde's Schlick with roughness).
    let grazing = max(vec3<f32>(1.0 - m.roughness), f0);
    let fresnel = f0 + (grazing - f0) * pow(1.0 - clamp(dot(n, v), 0.0, 1.0), 5.0);
    return seen * fresnel;
}
