// `draw_lights_sum`: the draw's points, spots and rectangles, which follow one another in its
// light window from `first_word` on. This file loops over the counts of every kind, as
// `LitVariant::general` compiles it; any other variant replaces it with its own text, a call per
// light of the kinds it has a few of (`LitVariant::light_sum`, whose general text this is).

#import lit_lights.wgsl

fn draw_lights_sum(p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, m: Material, first_word: u32) -> vec3<f32> {
    var sum = vec3<f32>(0.0);
    var word = first_word;
    for (var i = 0u; i < draw_light_counts.x; i++) {
        sum += point_light(point_spot_at(word), p, n, v, m);
        word += 4u;
    }
    for (var i = 0u; i < draw_light_counts.y; i++) {
        sum += spot_light(point_spot_at(word), p, n, v, m);
        word += 4u;
    }
    for (var i = 0u; i < draw_light_counts.z; i++) {
        sum += rect_light(rect_at(word), p, n, v, m);
        word += 5u;
    }
    return sum;
}
