// The sky (book §7.7.3): Preetham's daylight model baked into a cube map, one face per pass
// (`fs_bake`), and the cube drawn at infinity where the opaque scene left the far depth (`vs_sky`,
// `fs_sky`), with the sun's disc added exactly. `SkyParams::radiance` in the scene crate is the
// CPU twin of `sky_radiance`.

#import fullscreen.wgsl
#import tone_curves.wgsl

// Set per pipeline: the depth of the far plane (0 with reversed Z, 1 without) and of the near.
override FAR_DEPTH: f32 = 0.0;
override NEAR_DEPTH: f32 = 1.0;

const MIN_ZENITH_COSINE: f32 = 1e-3;
const BELOW_HORIZON: f32 = 0.3;
const BELOW_HORIZON_FADE: f32 = 0.2;

// Perez's A … E for (Y, x, y) in xyz; `zenith` the zenith's (Y, x, y) over F(0, θs);
// `night.w` the clouds' desaturation.
struct SkyParams {
    perez_a: vec4<f32>,
    perez_b: vec4<f32>,
    perez_c: vec4<f32>,
    perez_d: vec4<f32>,
    perez_e: vec4<f32>,
    zenith: vec4<f32>,
    model_sun: vec4<f32>,
    night: vec4<f32>,
};

struct Bake {
    sky: SkyParams,
    // x: the face (+X, −X, +Y, −Y, +Z, −Z), y: its size in texels.
    face: vec4<f32>,
};

// The view's clip space to directions from the eye; the sun's direction (xyz) and the cosine of
// its angular radius (w); its disc's radiance (rgb) and the exposure (w).
struct SkyView {
    clip_to_direction: mat4x4<f32>,
    sun: vec4<f32>,
    disc: vec4<f32>,
};

@group(0) @binding(0) var<uniform> bake: Bake;
@group(0) @binding(1) var<uniform> view: SkyView;
@group(0) @binding(2) var sky_cube: texture_cube<f32>;
@group(0) @binding(3) var sky_sampler: sampler;
// The level above, of the face a mip pass writes.
@group(0) @binding(4) var level_above: texture_2d<f32>;

// The direction through texel `uv` (−1…1, v down the rows) of `face`, as wgpu looks cubes up.
fn face_direction(face: u32, uv: vec2<f32>) -> vec3<f32> {
    let a = uv.x;
    let b = uv.y;
    switch face {
        case 0u: { return vec3<f32>(1.0, -b, -a); }
        case 1u: { return vec3<f32>(-1.0, -b, a); }
        case 2u: { return vec3<f32>(a, 1.0, b); }
        case 3u: { return vec3<f32>(a, -1.0, -b); }
        case 4u: { return vec3<f32>(a, -b, 1.0); }
        default: { return vec3<f32>(-a, -b, -1.0); }
    }
}

fn perez(cos_theta: f32, cos_gamma: f32, gamma: f32) -> vec3<f32> {
    let p = bake.sky;
    let horizon = 1.0 + p.perez_a.xyz * exp(p.perez_b.xyz / cos_theta);
    let circumsolar = 1.0 + p.perez_c.xyz * exp(p.perez_d.xyz * gamma) + p.perez_e.xyz * (cos_gamma * cos_gamma);
    return horizon * circumsolar;
}

fn xyy_to_linear_rgb(yxy: vec3<f32>) -> vec3<f32> {
    let luminance = yxy.x;
    let y = max(yxy.z, 1e-4);
    let xyz = vec3<f32>(yxy.y / y * luminance, luminance, (1.0 - yxy.y - y) / y * luminance);
    let rgb = vec3<f32>(
        3.240454 * xyz.x - 1.537138 * xyz.y - 0.498531 * xyz.z,
        -0.969266 * xyz.x + 1.876011 * xyz.y + 0.041556 * xyz.z,
        0.055643 * xyz.x - 0.204026 * xyz.y + 1.057225 * xyz.z,
    );
    return max(rgb, vec3<f32>(0.0));
}

fn sky_radiance(direction: vec3<f32>) -> vec3<f32> {
    let p = bake.sky;
    let d = normalize(direction);
    let cos_theta = max(d.y, MIN_ZENITH_COSINE);
    let cos_gamma = clamp(dot(d, p.model_sun.xyz), -1.0, 1.0);
    let color = xyy_to_linear_rgb(p.zenith.xyz * perez(cos_theta, cos_gamma, acos(cos_gamma)));
    let grey = dot(color, vec3<f32>(0.2126, 0.7152, 0.0722));
    let washed = mix(color, vec3<f32>(grey), p.night.w);
    let below = BELOW_HORIZON + (1.0 - BELOW_HORIZON) * smoothstep(-BELOW_HORIZON_FADE, 0.0, d.y);
    return washed * below + p.night.xyz;
}

@fragment
fn fs_bake(@builtin(position) pixel: vec4<f32>) -> @location(0) vec4<f32> {
    let uv = pixel.xy / bake.face.y * 2.0 - 1.0;
    return vec4<f32>(sky_radiance(face_direction(u32(bake.face.x), uv)), 1.0);
}

// One texel of a face's next mip level: the mean of the 2 × 2 texels above it (the cube's sides
// are powers of two). A box, not the GGX lobe: rough reflections read a blur of about the
// right width, not its exact shape.
@fragment
fn fs_mip(@builtin(position) pixel: vec4<f32>) -> @location(0) vec4<f32> {
    let corner = vec2<i32>(floor(pixel.xy)) * 2;
    var sum = vec4<f32>(0.0);
    for (var i = 0; i < 4; i++) {
        sum += textureLoad(level_above, corner + vec2<i32>(i & 1, i >> 1u), 0);
    }
    return sum * 0.25;
}

struct SkyVaryings {
    @builtin(position) clip: vec4<f32>,
    @location(0) ndc: vec2<f32>,
};

// The full-screen triangle on the far plane: only pixels nothing opaque covered pass the depth test.
@vertex
fn vs_sky(@builtin(vertex_index) index: u32) -> SkyVaryings {
    let corner = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u)) * 2.0 - 1.0;
    var out: SkyVaryings;
    out.clip = vec4<f32>(corner, FAR_DEPTH, 1.0);
    out.ndc = corner;
    return out;
}

fn sky_color(in: SkyVaryings) -> vec3<f32> {
    // The point on the near plane, relative to the eye: its direction is the pixel's.
    let near = view.clip_to_direction * vec4<f32>(in.ndc, NEAR_DEPTH, 1.0);
    let direction = normalize(near.xyz / near.w);
    // The sharp level: seen from inside, a cube of 128² a face is magnified on any usual screen
    // (its mip levels are for rough reflections).
    let sky = textureSampleLevel(sky_cube, sky_sampler, direction, 0.0).rgb;
    let inside = step(view.sun.w, dot(direction, view.sun.xyz));
    return min(sky + view.disc.rgb * inside, vec3<f32>(MAX_HALF));
}

@fragment
fn fs_sky(in: SkyVaryings) -> @location(0) vec4<f32> {
    return vec4<f32>(sky_color(in), 1.0);
}

@fragment
fn fs_sky_display(in: SkyVaryings) -> @location(0) vec4<f32> {
    return display_color(sky_color(in), view.disc.w);
}
