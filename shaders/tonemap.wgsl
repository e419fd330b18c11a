// Tone mapping and display encoding: the lit frame's linear HDR colours, scaled by the exposure,
// squeezed into 0..1 by an operator and sRGB-encoded for an 8-bit display target.
//
// The renderer prepends `const OPERATOR: u32` (see `tonemap::ToneMapper::index`).

const OPERATOR_CLAMP: u32 = 0u;
const OPERATOR_REINHARD: u32 = 1u;
const OPERATOR_ACES: u32 = 2u;

// The largest finite 16-bit float, so infinities from the HDR target map like bright values.
const MAX_HALF: f32 = 65504.0;

struct Params {
    exposure: f32,
};

@group(0) @binding(0) var hdr: texture_2d<f32>;
@group(0) @binding(1) var<uniform> params: Params;

// One triangle that covers the screen.
@vertex
fn vs_fullscreen(@builtin(vertex_index) index: u32) -> @builtin(position) vec4<f32> {
    let corner = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    return vec4<f32>(corner * 2.0 - 1.0, 0.0, 1.0);
}

// Narkowicz's fit of the ACES filmic curve.
fn aces(x: vec3<f32>) -> vec3<f32> {
    return clamp(x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14), vec3<f32>(0.0), vec3<f32>(1.0));
}

fn tone_map(x: vec3<f32>) -> vec3<f32> {
    switch OPERATOR {
        case OPERATOR_REINHARD: { return x / (1.0 + x); }
        case OPERATOR_ACES: { return aces(x); }
        default: { return clamp(x, vec3<f32>(0.0), vec3<f32>(1.0)); }
    }
}

// IEC 61966-2-1, the inverse of `material::srgb_to_linear`.
fn srgb_encode(c: vec3<f32>) -> vec3<f32> {
    let low = c * 12.92;
    let high = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(high, low, c <= vec3<f32>(0.0031308));
}

@fragment
fn fs_tonemap(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let hdr_color = textureLoad(hdr, vec2<i32>(position.xy), 0).rgb;
    let exposed = clamp(hdr_color, vec3<f32>(0.0), vec3<f32>(MAX_HALF)) * params.exposure;
    return vec4<f32>(srgb_encode(tone_map(exposed)), 1.0);
}
