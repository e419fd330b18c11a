// The headlights' projected pattern (book §7.7.5), in spot_cone.wgsl's place: the spot is a
// projector whose view-projection is its own cone, (s, t, q) = (to_point · right, to_point · up,
// to_point · axis) over tan(cutoff), read at (s/q, t/q) from a lens pattern with a sharp cut-off
// line (`lights::headlight_pattern`). The projector's right is level with the world (GAP: a
// spot carries no roll of its own; the car's roll is small), so the cut-off line stays flat.

@group(0) @binding(3) var headlight_pattern: texture_2d<f32>;
@group(0) @binding(4) var headlight_sampler: sampler;

fn spot_cone(axis: vec3<f32>, cos_cutoff: f32, falloff: f32, to_point: vec3<f32>) -> f32 {
    let q = dot(to_point, axis);
    if q <= 0.0 || cos_cutoff <= 0.0 {
        return 0.0;
    }
    // A vertical axis has no level right: any will do.
    let level = cross(axis, vec3<f32>(0.0, 1.0, 0.0));
    let right = select(vec3<f32>(1.0, 0.0, 0.0), normalize(level), dot(level, level) > 1e-8);
    let up = cross(right, axis);
    let tan_cutoff = sqrt(max(1.0 - cos_cutoff * cos_cutoff, 0.0)) / cos_cutoff;
    let st = vec2<f32>(dot(to_point, right), dot(to_point, up)) / (q * max(tan_cutoff, 1e-6));
    if any(abs(st) >= vec2<f32>(1.0)) {
        return 0.0;
    }
    // Row 0 of the pattern is its top.
    let uv = vec2<f32>(0.5 + 0.5 * st.x, 0.5 - 0.5 * st.y);
    return textureSampleLevel(headlight_pattern, headlight_sampler, uv, 0.0).r;
}
