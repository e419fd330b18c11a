// The sun's shadow looked up in its maps (book §8.3–8.4), in sun_shadow.wgsl's place: the first
// cascade that holds the point (the book's one map), times the car's map where it holds it.
// A layer's test is lit where the point, less the constant bias, is no deeper than the map;
// filters average tests, never depths (book §8.4.2). The taps come from shadow_taps.wgsl (a
// depth map through the comparison sampler) or shadow_taps_packed.wgsl (the book's RGBA8 digits).

#import shadow_taps.wgsl

struct SunShadow {
    // World space to the light's frame (x, y across the light, z towards the sun), which every
    // layer shares (`LightCamera::frame_to_map`).
    light_frame: mat4x4<f32>,
    // Per layer, a point of the light's frame to map coordinates (s, t, depth): times xyz of
    // `map_scale`, plus xyz of `map_offset`; `map_scale.w` the metres a texel covers,
    // `map_offset.w` the metres from depth 0 to depth 1. The cascades take the first slots, the
    // car's map slot 4 (`CAR_SLOT`) whatever its layer in the texture.
    map_scale: array<vec4<f32>, 5>,
    map_offset: array<vec4<f32>, 5>,
    // x the cascades, y the car's layer (−1 without it), z the constant bias (depth units), w the
    // normal offset (texels).
    params: vec4<f32>,
    // x texels a side, y the widest penumbra (texels), z the sun disc's penumbra per metre of
    // gap (2 tan of its half angle), w texels a filter reaches past its centre.
    map: vec4<f32>,
    // x the share of its layer's side the car's map takes, from the top-left corner
    // (`LightCamera::extent`): its pass clears only that, so the lookup reads only there.
    car: vec4<f32>,
};

@group(3) @binding(2) var<uniform> sun_shadow: SunShadow;

// `settings::ShadowFilter::index`.
override SHADOW_FILTER: u32 = 0u;

// The cascade colours' view: the tint of the map that shadows the fragment, cascades 0–3 red,
// green, blue and yellow, the car's map magenta; white where no map holds it. Selected from
// the layer rather than indexed by it: lavapipe crashes on the integer layer carried to the
// colour's code.
var<private> seen_tint: vec3<f32> = vec3<f32>(1.0);

fn layer_tint_of(layer: i32, on_car: bool) -> vec3<f32> {
    var tint = select(vec3<f32>(1.0), vec3<f32>(1.0, 0.45, 0.45), layer == 0);
    tint = select(tint, vec3<f32>(0.45, 1.0, 0.45), layer == 1);
    tint = select(tint, vec3<f32>(0.5, 0.6, 1.0), layer == 2);
    tint = select(tint, vec3<f32>(1.0, 1.0, 0.4), layer == 3);
    return select(tint, vec3<f32>(1.0, 0.4, 1.0), on_car);
}
const FILTER_SINGLE: u32 = 0u;
const FILTER_BOOK4: u32 = 1u;
const FILTER_HW2X2: u32 = 2u;
const FILTER_PCF3: u32 = 3u;
const FILTER_PCF5: u32 = 4u;
const FILTER_POISSON: u32 = 5u;
const FILTER_PCSS: u32 = 6u;

// A Poisson disc of 16 points in the unit circle.
const POISSON: array<vec2<f32>, 16> = array<vec2<f32>, 16>(
    vec2<f32>(-0.94201624, -0.39906216), vec2<f32>(0.94558609, -0.76890725),
    vec2<f32>(-0.09418410, -0.92938870), vec2<f32>(0.34495938, 0.29387760),
    vec2<f32>(-0.91588581, 0.45771432), vec2<f32>(-0.81544232, -0.87912464),
    vec2<f32>(-0.38277543, 0.27676845), vec2<f32>(0.97484398, 0.75648379),
    vec2<f32>(0.44323325, -0.97511554), vec2<f32>(0.53742981, -0.47373420),
    vec2<f32>(-0.26496911, -0.41893023), vec2<f32>(0.79197514, 0.19090188),
    vec2<f32>(-0.24188840, 0.99706507), vec2<f32>(-0.81409955, 0.91437590),
    vec2<f32>(0.19984126, 0.78641367), vec2<f32>(0.14383161, -0.14100790),
);

// One test at the texel under uv: the bilinear tap at that texel's centre weighs it alone.
fn point_test(uv: vec2<f32>, layer: i32, reference: f32) -> f32 {
    let size = sun_shadow.map.x;
    return shadow_tap((floor(uv * size) + 0.5) / size, layer, reference);
}

// `side` × `side` bilinear taps `spacing` texels apart, centred on uv: each tap weighs the 2 × 2
// texels around it, so 2 × 2 taps half a texel off the centre cover the 3 × 3 texels around the
// point (tent-weighted) and 3 × 3 taps 1.5 texels apart its 5 × 5.
fn grid_pcf(uv: vec2<f32>, layer: i32, reference: f32, side: i32, spacing: f32) -> f32 {
    let texel = 1.0 / sun_shadow.map.x;
    let first = -0.5 * f32(side - 1) * spacing;
    var sum = 0.0;
    for (var y = 0; y < side; y++) {
        for (var x = 0; x < side; x++) {
            let offset = vec2<f32>(first + f32(x) * spacing, first + f32(y) * spacing);
            sum += shadow_tap(uv + offset * texel, layer, reference);
        }
    }
    return sum / f32(side * side);
}

// The disc turned by interleaved gradient noise (Jimenez) of the map texel: per texel of the
// map, not of the screen, so a still shadow stays still while the camera moves.
fn disc_turn(uv: vec2<f32>) -> mat2x2<f32> {
    let texel = floor(uv * sun_shadow.map.x);
    let angle = 6.2831853 * fract(52.9829189 * fract(dot(texel, vec2<f32>(0.06711056, 0.00583715))));
    let c = cos(angle);
    let s = sin(angle);
    return mat2x2<f32>(c, s, -s, c);
}

// 16 bilinear taps over a disc of `radius` (map coordinates).
fn disc_pcf(uv: vec2<f32>, layer: i32, reference: f32, radius: f32) -> f32 {
    let turn = disc_turn(uv);
    var taps = POISSON;
    var sum = 0.0;
    for (var i = 0; i < 16; i++) {
        sum += shadow_tap(uv + turn * taps[i] * radius, layer, reference);
    }
    return sum / 16.0;
}

// Percentage-closer soft shadows (Fernando): the mean depth of the blockers found over the
// widest penumbra sets the penumbra the sun's disc casts across the gap to the receiver.
fn soft_pcf(uv: vec2<f32>, layer: i32, reference: f32, scale: vec2<f32>) -> f32 {
    let texel = 1.0 / sun_shadow.map.x;
    let turn = disc_turn(uv);
    var taps = POISSON;
    var blockers = 0.0;
    var blocker_depth = 0.0;
    for (var i = 0; i < 16; i++) {
        let depth = shadow_depth(uv + turn * taps[i] * (sun_shadow.map.y * texel), layer);
        if depth < reference {
            blockers += 1.0;
            blocker_depth += depth;
        }
    }
    if blockers == 0.0 {
        return 1.0;
    }
    let gap = (reference - blocker_depth / blockers) * scale.y;
    let radius = clamp(0.5 * gap * sun_shadow.map.z / scale.x, 1.0, sun_shadow.map.y);
    return disc_pcf(uv, layer, reference, radius * texel);
}

// `scale`: metres per texel and the depth range of the layer.
fn filtered(uv: vec2<f32>, layer: i32, reference: f32, scale: vec2<f32>) -> f32 {
    if SHADOW_FILTER == FILTER_SINGLE {
        return point_test(uv, layer, reference);
    }
    if SHADOW_FILTER == FILTER_BOOK4 {
        let h = 0.5 / sun_shadow.map.x;
        return 0.25 * (point_test(uv + vec2<f32>(-h, -h), layer, reference)
            + point_test(uv + vec2<f32>(h, -h), layer, reference)
            + point_test(uv + vec2<f32>(-h, h), layer, reference)
            + point_test(uv + vec2<f32>(h, h), layer, reference));
    }
    if SHADOW_FILTER == FILTER_HW2X2 {
        return shadow_tap(uv, layer, reference);
    }
    if SHADOW_FILTER == FILTER_PCF3 {
        return grid_pcf(uv, layer, reference, 2, 1.0);
    }
    if SHADOW_FILTER == FILTER_PCF5 {
        return grid_pcf(uv, layer, reference, 3, 1.5);
    }
    if SHADOW_FILTER == FILTER_POISSON {
        return disc_pcf(uv, layer, reference, 2.0 / sun_shadow.map.x);
    }
    return soft_pcf(uv, layer, reference, scale);
}

// The car's map's slot in `map_scale` and `map_offset`, after the most cascades
// (`passes::shadow::MAX_LAYERS` − 1).
const CAR_SLOT: i32 = 4;

// Slot k's map coordinates (s, t, depth) of p moved along its normal n by the normal offset
// (in the slot's texels), its depth less the constant bias; and whether every texel the filter
// reads around p itself lies inside the slot's map, which spans 0…`extent` of its layer.
struct SlotPoint {
    m: vec3<f32>,
    holds: bool,
};

// `light` and `normal`: the point and its normal in the light's frame.
fn slot_point(light: vec3<f32>, normal: vec3<f32>, k: i32, extent: f32) -> SlotPoint {
    let scale = sun_shadow.map_scale[k];
    let offset = sun_shadow.map_offset[k].xyz;
    let st = light.xy * scale.xy + offset.xy;
    let margin = sun_shadow.map.w / sun_shadow.map.x;
    let holds = all(st > vec2<f32>(margin)) && all(st < vec2<f32>(extent - margin));
    let m = (light + normal * (sun_shadow.params.w * scale.w)) * scale.xyz + offset;
    return SlotPoint(vec3<f32>(m.xy, clamp(m.z - sun_shadow.params.z, 0.0, 1.0)), holds);
}

// Every tap runs outside branches: lavapipe (Mesa 25) crashes on a depth comparison inside a
// branch on a uniform value, and llvmpipe runs both sides of a branch anyway.
fn sun_visibility(p: vec3<f32>, n: vec3<f32>) -> f32 {
    // The first cascade that holds p, its point selected from every slot's: indexing the block
    // by the fragment's cascade would make llvmpipe gather each lane's matrix apart.
    let light = (sun_shadow.light_frame * vec4<f32>(p, 1.0)).xyz;
    let normal = (sun_shadow.light_frame * vec4<f32>(n, 0.0)).xyz;
    let cascades = i32(sun_shadow.params.x);
    var layer = -1;
    var m = vec3<f32>(0.0);
    var scale = vec2<f32>(1.0);
    for (var k = CAR_SLOT - 1; k >= 0; k--) {
        let point = slot_point(light, normal, k, 1.0);
        let here = k < cascades && point.holds;
        layer = select(layer, k, here);
        m = select(m, point.m, here);
        scale = select(scale, vec2<f32>(sun_shadow.map_scale[k].w, sun_shadow.map_offset[k].w), here);
    }
    let cascade = select(1.0, filtered(m.xy, max(layer, 0), m.z, scale), layer >= 0);
    // The car's map spends its texels on the car alone (a centimetre each): one bilinear tap,
    // the cascades' default filter (`hw2x2`) too, whatever filter they take.
    let car = i32(sun_shadow.params.y);
    let on_car = slot_point(light, normal, CAR_SLOT, sun_shadow.car.x);
    let shadows_car = car >= 0 && on_car.holds;
    seen_tint = layer_tint_of(layer, shadows_car);
    return cascade * select(1.0, shadow_tap(on_car.m.xy, max(car, 0), on_car.m.z), shadows_car);
}
