// How much of a spot's light reaches along `to_point` (unit, from the light): book eq. 6.42's
// (cos α)^f inside the cutoff and nothing outside. A variant with `--headlight-pattern on`
// compiles headlight_pattern.wgsl in this file's place.

fn spot_cone(axis: vec3<f32>, cos_cutoff: f32, falloff: f32, to_point: vec3<f32>) -> f32 {
    let cos_axis = dot(to_point, axis);
    if cos_axis < cos_cutoff {
        return 0.0;
    }
    // pow(0, 0) is undefined in WGSL: a fall-off of 0 means no fall-off at all.
    return select(pow(max(cos_axis, 0.0), falloff), 1.0, falloff <= 0.0);
}
