// The reflection models of book chapter 6, one function each, shared by every lit pipeline.
//
// Each `reflect_*` returns π · f_r(l, v) · (n · l): the fraction of a light's colour that leaves
// towards the viewer. With that scale a Lambertian surface of albedo ρ under a light of colour c
// gives ρ · c · cos θ, the book's own convention (§6.7.2), while f_r itself stays a true BRDF:
// the white-furnace test integrates reflect_* / π over the hemisphere and must find at most 1.
//
// n, l and v are unit vectors (normal, towards the light, towards the viewer). Every function is
// finite for any unit inputs: grazing angles, light behind the surface, l = −v, roughness 0.
// The book's printed formulas have errors (spec §2.7–2.11); the corrected forms are used and
// each is named where it is used.

const PI: f32 = 3.14159265358979;
// Below this a squared length or a cosine counts as zero.
const EPSILON: f32 = 1e-6;
// Filament's perceptual-roughness floor for fp32 shading: α⁴ stays a normal float, so D is finite.
const MIN_ROUGHNESS: f32 = 0.045;
// Minnaert's (n·v)^(K−1) and Oren-Nayar's tan β diverge at grazing views (spec §2.10–2.11).
const MIN_VIEW_COSINE: f32 = 1e-3;

// Material inputs of every model; colours are linear RGB.
struct Material {
    base_color: vec3<f32>,
    ambient: f32,
    diffuse: f32,
    specular: f32,
    shininess: f32,
    roughness: f32,
    metalness: f32,
    f0: f32,
    sigma: f32,
    minnaert_k: f32,
};

// v / |v|, or `fallback` where v has (almost) no length: zero-length normals from degenerate
// triangles, a light at the shaded point, the half vector of l = −v.
fn safe_normalize(v: vec3<f32>, fallback: vec3<f32>) -> vec3<f32> {
    let length_squared = dot(v, v);
    if length_squared > EPSILON * EPSILON {
        return v * inverseSqrt(length_squared);
    }
    return fallback;
}

// Phong illumination, one light (book eq. 6.57) without the ambient term, which is added once
// per fragment (eq. 6.58; the book's listing adds it once per light).
fn reflect_phong(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, m: Material) -> vec3<f32> {
    let n_dot_l = dot(n, l);
    // book §6.9.3: with a clamped N·L the mirror vector turns into −L and lights back faces.
    if n_dot_l <= 0.0 {
        return vec3<f32>(0.0);
    }
    // eq. 6.6, R = 2(N·L)N − L (eq. 6.54 has the opposite sign); clamp before pow (errata).
    let r = 2.0 * n_dot_l * n - l;
    let highlight = pow(max(dot(r, v), 0.0), m.shininess);
    return m.base_color * (m.diffuse * n_dot_l) + vec3<f32>(m.specular * highlight);
}

// The ideal diffuse reflector (book §6.7.2): kD · albedo · cos θ, nothing towards the viewer.
fn reflect_lambert(n: vec3<f32>, l: vec3<f32>, m: Material) -> vec3<f32> {
    return m.base_color * (m.diffuse * max(dot(n, l), 0.0));
}

// Blinn-Phong: N·H instead of R·V (eq. 6.55) with H normalised (the book's (L + V)/2 is not).
fn reflect_blinn_phong(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, m: Material) -> vec3<f32> {
    let n_dot_l = dot(n, l);
    if n_dot_l <= 0.0 {
        return vec3<f32>(0.0);
    }
    let h = safe_normalize(l + v, n);
    let highlight = pow(max(dot(n, h), 0.0), m.shininess);
    return m.base_color * (m.diffuse * n_dot_l) + vec3<f32>(m.specular * highlight);
}

fn fresnel_schlick(f0: vec3<f32>, cosine: f32) -> vec3<f32> {
    // Schlick: F0 + (1 − F0)(1 − cos)⁵; the book's eq. 6.66 multiplies where it should add.
    // Three products, not pow: llvmpipe computes pow as exp2(5·log2 x), and GGX's diffuse lobe
    // takes this term twice per light.
    let x = 1.0 - clamp(cosine, 0.0, 1.0);
    let x2 = x * x;
    let k = x2 * x2 * x;
    return f0 + (vec3<f32>(1.0) - f0) * k;
}

// Metals tint their reflection with the base colour; dielectrics reflect f0 in grey.
fn specular_color(m: Material) -> vec3<f32> {
    return mix(vec3<f32>(m.f0), m.base_color, m.metalness);
}

fn slope_alpha(m: Material) -> f32 {
    let r = max(m.roughness, MIN_ROUGHNESS);
    return r * r;
}

// The diffuse lobe under a specular one: Lambert, less what Fresnel reflects on the way in and
// on the way out, so that the two lobes together never return more than they receive (the
// white-furnace test; plain Lambert + specular gives up to 1.9 at grazing views).
fn diffuse_lobe(m: Material, n_dot_l: f32, n_dot_v: f32) -> vec3<f32> {
    let f0 = specular_color(m);
    let through = (vec3<f32>(1.0) - fresnel_schlick(f0, n_dot_l)) * (vec3<f32>(1.0) - fresnel_schlick(f0, n_dot_v));
    return through * (1.0 - m.metalness) * m.base_color / PI;
}

// Cook-Torrance (eq. 6.60) with the book's choices: Beckmann distribution, Torrance-Sparrow
// V-cavity geometry and Schlick's Fresnel, each corrected (spec §2.9). The book gives no diffuse
// term; `diffuse_lobe` is ours.
fn reflect_cook_torrance(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, m: Material) -> vec3<f32> {
    let n_dot_l = dot(n, l);
    if n_dot_l <= 0.0 {
        return vec3<f32>(0.0);
    }
    let n_dot_v = max(dot(n, v), EPSILON);
    let h = safe_normalize(l + v, n);
    let n_dot_h = clamp(dot(n, h), EPSILON, 1.0);
    let v_dot_h = max(dot(v, h), EPSILON);
    let alpha_squared = slope_alpha(m) * slope_alpha(m);
    // Beckmann: exp(−tan²α / m²) / (π m² cos⁴α); the book's eq. 6.61 drops the square and π.
    // sin² from the cross product: 1 − cos² cancels in fp32 where m² is tiny.
    let cos_squared = n_dot_h * n_dot_h;
    let n_cross_h = cross(n, h);
    let tan_squared = dot(n_cross_h, n_cross_h) / cos_squared;
    let d = exp(-tan_squared / alpha_squared) / (PI * alpha_squared * cos_squared * cos_squared);
    // Masking and shadowing both carry the factor 2 (the book's shadowing term lacks it).
    let g = min(1.0, 2.0 * n_dot_h * min(n_dot_v, n_dot_l) / v_dot_h);
    let f = fresnel_schlick(specular_color(m), v_dot_h);
    let specular = f * (d * g / (4.0 * n_dot_l * n_dot_v));
    return PI * (diffuse_lobe(m, n_dot_l, n_dot_v) + specular) * n_dot_l;
}

// GGX distribution with the height-correlated Smith visibility and Schlick's Fresnel, as
// Filament documents it, over `diffuse_lobe` (Filament's plain Lambert gains energy).
fn reflect_ggx(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, m: Material) -> vec3<f32> {
    let n_dot_l = dot(n, l);
    if n_dot_l <= 0.0 {
        return vec3<f32>(0.0);
    }
    let n_dot_v = max(dot(n, v), EPSILON);
    let h = safe_normalize(l + v, n);
    let n_dot_h = clamp(dot(n, h), 0.0, 1.0);
    let l_dot_h = clamp(dot(l, h), 0.0, 1.0);
    let a = slope_alpha(m);
    let a2 = a * a;
    // Filament's form: 1 − (n·h)² from the cross product, which does not cancel in fp32.
    let n_cross_h = cross(n, h);
    let k = a / (dot(n_cross_h, n_cross_h) + n_dot_h * n_dot_h * a2);
    let d = k * k / PI;
    let visibility = 0.5 / (n_dot_l * sqrt(n_dot_v * n_dot_v * (1.0 - a2) + a2)
        + n_dot_v * sqrt(n_dot_l * n_dot_l * (1.0 - a2) + a2));
    let f = fresnel_schlick(specular_color(m), l_dot_h);
    return PI * (diffuse_lobe(m, n_dot_l, n_dot_v) + f * (d * visibility)) * n_dot_l;
}

// Oren-Nayar for rough diffuse surfaces (eq. 6.67–6.71) with the original model's choices the
// book drops: α = max(θi, θr), β = min(θi, θr), projections normalised, max(0, cos Δφ).
fn reflect_oren_nayar(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, m: Material) -> vec3<f32> {
    let n_dot_l = dot(n, l);
    if n_dot_l <= 0.0 {
        return vec3<f32>(0.0);
    }
    let n_dot_v = clamp(dot(n, v), MIN_VIEW_COSINE, 1.0);
    let s2 = m.sigma * m.sigma;
    let a = 1.0 - 0.5 * s2 / (s2 + 0.33);
    let b = 0.45 * s2 / (s2 + 0.09);
    // At the pole the azimuth is undefined and the term vanishes.
    let light_across = safe_normalize(l - n_dot_l * n, vec3<f32>(0.0));
    let view_across = safe_normalize(v - n_dot_v * n, vec3<f32>(0.0));
    let cos_azimuth = max(dot(light_across, view_across), 0.0);
    let theta_i = acos(min(n_dot_l, 1.0));
    let theta_r = acos(n_dot_v);
    let alpha = max(theta_i, theta_r);
    let beta = min(theta_i, theta_r);
    return m.base_color * (m.diffuse * n_dot_l * (a + b * cos_azimuth * sin(alpha) * tan(beta)));
}

// Minnaert's darkening for velvet and the moon: ρ (n·l)^K (n·v)^(K−1), which is Lambert at
// K = 1 (the book's eq. 6.72 multiplies by n·l once more).
fn reflect_minnaert(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, m: Material) -> vec3<f32> {
    let n_dot_l = dot(n, l);
    if n_dot_l <= 0.0 {
        return vec3<f32>(0.0);
    }
    let n_dot_v = clamp(dot(n, v), MIN_VIEW_COSINE, 1.0);
    return m.base_color * (m.diffuse * pow(n_dot_l, m.minnaert_k) * pow(n_dot_v, m.minnaert_k - 1.0));
}
