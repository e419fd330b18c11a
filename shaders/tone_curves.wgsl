// Tone curves and display encoding, shared by the tone-mapping pass and lit pipelines that
// tone-map in their own fragment shader: linear HDR colours, scaled by the exposure, squeezed
// into 0..1 by an operator and sRGB-encoded for an 8-bit display target.

const OPERATOR_CLAMP: u32 = 0u;
const OPERATOR_REINHARD: u32 = 1u;
const OPERATOR_ACES: u32 = 2u;

// Set per pipeline: the operator (`ToneMapper::index`).
override OPERATOR: u32 = OPERATOR_CLAMP;

// The largest finite 16-bit float: the lit pass clamps to it so an Rgba16Float target never
// stores infinity, and infinities read from the HDR target map like it.
const MAX_HALF: f32 = 65504.0;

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

// IEC 61966-2-1, the inverse of `material::srgb_to_linear`. Above the linear toe the curve
// 1.055·c^(1/2.4) − 0.055 is fitted by 1, c, c², √c and ⁴√c (minimax over 0.0031308…1): within
// 0.035 of an 8-bit step, and on llvmpipe about twice as fast as `pow`, which is exp2 and log2.
fn srgb_encode(c: vec3<f32>) -> vec3<f32> {
    let s1 = sqrt(c);
    let s2 = sqrt(s1);
    let high = -0.0719634077 + c * (-0.0963684545 + c * 0.0136481077) + 0.8892190496 * s1 + 0.2655988368 * s2;
    return select(high, c * 12.92, c <= vec3<f32>(0.0031308));
}

// A linear HDR colour to the display value of an 8-bit target; infinities map like the
// brightest half float.
fn display_color(hdr_color: vec3<f32>, exposure: f32) -> vec4<f32> {
    let exposed = clamp(hdr_color, vec3<f32>(0.0), vec3<f32>(MAX_HALF)) * exposure;
    return vec4<f32>(srgb_encode(tone_map(exposed)), 1.0);
}
