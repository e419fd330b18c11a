//! Materials for the reflection models of book chapter 6: which model shades an object and the
//! parameters each model reads (book §6.8–§6.10).

use std::f32::consts::FRAC_PI_2;
use std::fmt;
use std::ops::RangeInclusive;

use crate::world::Part;

/// The reflection models of book chapter 6, one WGSL function each in the renderer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ShadingModel {
    /// One colour per face, so the facets show (book §6.9.1).
    Flat,
    /// Lighting per vertex, interpolated by the rasterizer (book §6.9.1).
    Gouraud,
    /// Phong illumination per fragment, highlight from R·V (book §6.8, eq. 6.57).
    Phong,
    /// Phong with the highlight from N·H (book §6.8, eqs. 6.55–6.56).
    BlinnPhong,
    /// Microfacets with the Beckmann distribution (book §6.10.1).
    CookTorrance,
    /// Cook-Torrance with the GGX (Trowbridge-Reitz) distribution: not in the book, the common
    /// modern choice, driven by the same roughness.
    Ggx,
    /// Rough diffuse with retro-reflection (book §6.10.2).
    OrenNayar,
    /// Lambert with a darkening factor, for velvet and the moon (book §6.10.3).
    Minnaert,
    /// The ideal diffuse reflector alone (book §6.7.2): what the book's chapter-7 clients light
    /// their trees and car with.
    Lambert,
    /// No lighting: the albedo alone, as the book's chapter-7 clients draw textured surfaces.
    Unlit,
}

impl ShadingModel {
    pub const ALL: [ShadingModel; 10] = [
        ShadingModel::Flat,
        ShadingModel::Gouraud,
        ShadingModel::Phong,
        ShadingModel::BlinnPhong,
        ShadingModel::CookTorrance,
        ShadingModel::Ggx,
        ShadingModel::OrenNayar,
        ShadingModel::Minnaert,
        ShadingModel::Lambert,
        ShadingModel::Unlit,
    ];

    /// The name used on the command line, in the panel and in [`ShadingModel::parse`].
    pub fn name(self) -> &'static str {
        match self {
            ShadingModel::Flat => "flat",
            ShadingModel::Gouraud => "gouraud",
            ShadingModel::Phong => "phong",
            ShadingModel::BlinnPhong => "blinn-phong",
            ShadingModel::CookTorrance => "cook-torrance",
            ShadingModel::Ggx => "ggx",
            ShadingModel::OrenNayar => "oren-nayar",
            ShadingModel::Minnaert => "minnaert",
            ShadingModel::Lambert => "lambert",
            ShadingModel::Unlit => "unlit",
        }
    }

    /// The model with this [`name`](ShadingModel::name), ignoring ASCII case and surrounding
    /// blanks; `None` for any other text.
    pub fn parse(text: &str) -> Option<ShadingModel> {
        let text = text.trim();
        ShadingModel::ALL.into_iter().find(|model| model.name().eq_ignore_ascii_case(text))
    }

    /// The position in [`ShadingModel::ALL`]: the shader's model switch uses it.
    pub fn index(self) -> u32 {
        self as u32
    }
}

impl fmt::Display for ShadingModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Per-object material. Colours are linear RGB.
///
/// Every model has usable inputs whatever the source: [`Material::for_part`] and
/// [`Material::from_gltf`] both start from a base colour, a metalness and a roughness and derive
/// the Phong, Oren-Nayar and Minnaert values from them (see [`Material::from_pbr`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// The model that shades this object; `None`: the frame's global model.
    pub model: Option<ShadingModel>,
    /// Albedo (diffuse models) or base colour (microfacet models), linear RGB in 0..=1.
    pub base_color: [f32; 3],
    /// Phong kA (book eq. 6.57), scaling the base colour. The book's Fig. 6.20 uses a grey kA; we
    /// tint it because ambient light stands for light bounced off this same surface.
    pub ambient: f32,
    /// Phong kD, scaling the base colour; also kD of Oren-Nayar (eq. 6.67) and Minnaert (eq. 6.72).
    pub diffuse: f32,
    /// Phong kS. The highlight is the light's colour for a dielectric and tinted by the base
    /// colour as metalness grows.
    pub specular: f32,
    /// Phong ns, the highlight exponent (book eq. 6.52 requires ns > 1).
    pub shininess: f32,
    /// Perceptual roughness r for Cook-Torrance and GGX: the microfacet slope is m = α = r².
    pub roughness: f32,
    /// 0 dielectric … 1 metal: a metal has no diffuse term and a base-coloured F0.
    pub metalness: f32,
    /// Fresnel reflectance at normal incidence of the dielectric part (Schlick's F0).
    pub f0: f32,
    /// Oren-Nayar σ in radians, the spread of the microfacet slope angles (book eq. 6.68).
    pub oren_nayar_sigma: f32,
    /// Minnaert's exponent K (book eq. 6.72); at 1 the classic form is Lambert.
    pub minnaert_k: f32,
}

/// Lower bound of [`Material::roughness`]: GGX and Beckmann divide by α² = r⁴, which is
/// singular at 0; this floor (Filament's) keeps α² a normal f32 and the highlight finite.
pub const MIN_ROUGHNESS: f32 = 0.045;
/// Upper bound of [`Material::shininess`]: beyond it the highlight of a point light is far below
/// a pixel at any sensible view, and `pow` stays well inside f32.
pub const MAX_SHININESS: f32 = 4096.0;
/// Reflectance at normal incidence of common dielectrics (index of refraction about 1.5).
pub const DIELECTRIC_F0: f32 = 0.04;
/// Upper bound of [`Material::minnaert_k`]: the moon and velvet sit near or below 1; above 2
/// everything but the centre of an object facing the viewer turns black.
pub const MAX_MINNAERT_K: f32 = 2.0;

impl Material {
    /// A material for the built-in world parts, in the part's display colour made linear.
    /// GAP: the book gives no material for any NVMC object; its only example is Fig. 6.20's
    /// kA = 0.2, kD = (0, 0, 0.6), kS = 0.8, ns = 1.2. The roughness and metalness here are ours,
    /// picked for what each part is made of.
    pub fn for_part(part: Part) -> Material {
        let roughness = match part {
            Part::Ground => 0.9,     // grass
            Part::Road => 0.8,       // asphalt
            Part::Tunnels => 0.9,    // concrete
            Part::Buildings => 0.75, // plaster
            Part::TreeTrunks => 0.95,
            Part::TreeCrowns => 0.6, // leaves have a faint sheen
            Part::Lamps => 0.4,      // painted metal
            Part::CarBody => 0.3,    // glossy car paint
            Part::CarWheels => 0.8,  // rubber
        };
        // Every part is a dielectric: on the lamps and the car it is the paint that reflects.
        let [r, g, b, _] = part.color();
        Material::from_pbr([r, g, b].map(srgb_to_linear), 0.0, roughness)
    }

    /// A glTF metallic-roughness material: its linear base colour (alpha dropped), metallic and
    /// roughness, with the other models' values derived from them.
    pub fn from_gltf(material: &crate::model::Material) -> Material {
        let [r, g, b, _] = material.base_color;
        Material::from_pbr([r, g, b], material.metallic, material.roughness)
    }

    /// A material from the metallic-roughness inputs, sanitized, with the other models' values
    /// derived so that they look alike:
    /// - ns = 2/α² − 2, the Blinn-Phong exponent whose lobe matches Beckmann's of slope α
    ///   (Walter et al. 2007). Phong's R·V lobe with the same ns is about four times wider.
    /// - kS = F0·(ns + 8)/8, the factor that makes Blinn-Phong's lobe carry F0 of the energy,
    ///   capped at 1; F0 grows from the dielectric's to 1 (tinted) with metalness.
    /// - kD = 1 − metalness (a metal has no diffuse term); kA = 1: ambient light stands for
    ///   interreflection, which metals reflect too.
    /// - σ = atan(α): α is a slope, σ the angle of that slope.
    /// - K = 1 − roughness/2: rougher surfaces flatten towards the moon's look.
    pub fn from_pbr(base_color: [f32; 3], metalness: f32, roughness: f32) -> Material {
        let inputs = Material { base_color, metalness, roughness, ..NEUTRAL }.sanitized();
        let (metalness, roughness) = (inputs.metalness, inputs.roughness);
        let alpha = roughness * roughness;
        let shininess = clamp_or(2.0 / (alpha * alpha) - 2.0, 1.0..=MAX_SHININESS, 1.0);
        let reflectance = DIELECTRIC_F0 + (1.0 - DIELECTRIC_F0) * metalness;
        Material {
            model: None,
            base_color: inputs.base_color,
            ambient: 1.0,
            diffuse: 1.0 - metalness,
            specular: (reflectance * (shininess + 8.0) / 8.0).min(1.0),
            shininess,
            roughness,
            metalness,
            f0: DIELECTRIC_F0,
            oren_nayar_sigma: alpha.atan(),
            minnaert_k: 1.0 - 0.5 * roughness,
        }
    }

    /// Every field clamped into its valid range (±∞ go to the nearer bound, NaN to the value of
    /// a mid-grey, fairly rough dielectric): what the egui panel and the loaders pass materials
    /// through.
    pub fn sanitized(self) -> Material {
        let fallback = NEUTRAL;
        let unit = 0.0..=1.0;
        Material {
            model: self.model,
            base_color: std::array::from_fn(|i| clamp_or(self.base_color[i], unit.clone(), fallback.base_color[i])),
            ambient: clamp_or(self.ambient, unit.clone(), fallback.ambient),
            diffuse: clamp_or(self.diffuse, unit.clone(), fallback.diffuse),
            specular: clamp_or(self.specular, unit.clone(), fallback.specular),
            shininess: clamp_or(self.shininess, 1.0..=MAX_SHININESS, fallback.shininess),
            roughness: clamp_or(self.roughness, MIN_ROUGHNESS..=1.0, fallback.roughness),
            metalness: clamp_or(self.metalness, unit.clone(), fallback.metalness),
            f0: clamp_or(self.f0, unit, fallback.f0),
            oren_nayar_sigma: clamp_or(self.oren_nayar_sigma, 0.0..=FRAC_PI_2, fallback.oren_nayar_sigma),
            minnaert_k: clamp_or(self.minnaert_k, 0.0..=MAX_MINNAERT_K, fallback.minnaert_k),
        }
    }
}

/// `Material::from_pbr([0.5; 3], 0.0, 0.5)` spelled out, so that `from_pbr` can fill its
/// unused fields before sanitizing and `sanitized` can replace NaN with it, without the two
/// calling each other in a loop; a test checks the two agree.
const NEUTRAL: Material = Material {
    model: None,
    base_color: [0.5; 3],
    ambient: 1.0,
    diffuse: 1.0,
    specular: 0.19,
    shininess: 30.0,
    roughness: 0.5,
    metalness: 0.0,
    f0: DIELECTRIC_F0,
    oren_nayar_sigma: 0.244_978_66,
    minnaert_k: 0.75,
};

/// `value` clamped into `range`, or `fallback` when it is NaN.
fn clamp_or(value: f32, range: RangeInclusive<f32>, fallback: f32) -> f32 {
    if value.is_nan() { fallback } else { value.clamp(*range.start(), *range.end()) }
}

/// The sRGB decoding curve of IEC 61966-2-1, for a channel in 0..=1.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

/// The sRGB encoding curve of IEC 61966-2-1, the inverse of [`srgb_to_linear`].
pub fn linear_to_srgb(c: f32) -> f32 {
    if c <= 0.003_130_8 { c * 12.92 } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fails unless every field is finite and in the range `sanitized` promises.
    fn assert_valid(m: &Material) {
        let within = |value: f32, low: f32, high: f32| value.is_finite() && (low..=high).contains(&value);
        assert!(m.base_color.iter().all(|&c| within(c, 0.0, 1.0)), "{m:?}");
        for coefficient in [m.ambient, m.diffuse, m.specular, m.metalness, m.f0] {
            assert!(within(coefficient, 0.0, 1.0), "{m:?}");
        }
        assert!(within(m.shininess, 1.0, MAX_SHININESS), "{m:?}");
        assert!(within(m.roughness, MIN_ROUGHNESS, 1.0), "{m:?}");
        assert!(within(m.oren_nayar_sigma, 0.0, FRAC_PI_2), "{m:?}");
        assert!(within(m.minnaert_k, 0.0, MAX_MINNAERT_K), "{m:?}");
    }

    fn filled(value: f32) -> Material {
        Material {
            model: Some(ShadingModel::Ggx),
            base_color: [value; 3],
            ambient: value,
            diffuse: value,
            specular: value,
            shininess: value,
            roughness: value,
            metalness: value,
            f0: value,
            oren_nayar_sigma: value,
            minnaert_k: value,
        }
    }

    #[test]
    fn names_round_trip_and_index_is_the_position_in_all() {
        for (position, model) in ShadingModel::ALL.into_iter().enumerate() {
            assert_eq!(ShadingModel::parse(model.name()), Some(model));
            assert_eq!(ShadingModel::parse(&format!(" {} ", model.name().to_uppercase())), Some(model));
            assert_eq!(model.to_string(), model.name());
            assert_eq!(model.index() as usize, position);
        }
        let names: std::collections::HashSet<_> = ShadingModel::ALL.iter().map(|m| m.name()).collect();
        assert_eq!(names.len(), ShadingModel::ALL.len());
    }

    #[test]
    fn unknown_model_names_are_rejected() {
        for text in ["", "toon", "blinn phong", "phong2", "cook_torrance", "unlit2", "-"] {
            assert_eq!(ShadingModel::parse(text), None, "{text:?}");
        }
    }

    #[test]
    fn part_materials_are_valid_and_linear() {
        let parts = [
            Part::Ground,
            Part::Road,
            Part::Tunnels,
            Part::Buildings,
            Part::TreeTrunks,
            Part::TreeCrowns,
            Part::Lamps,
            Part::CarBody,
            Part::CarWheels,
        ];
        for part in parts {
            let material = Material::for_part(part);
            assert_valid(&material);
            assert_eq!(material.sanitized(), material, "{part:?}");
            assert_eq!(material.model, None);
            let [r, g, b, _] = part.color();
            assert_eq!(material.base_color, [srgb_to_linear(r), srgb_to_linear(g), srgb_to_linear(b)]);
        }
        // The road is rough and dull, the car paint glossy with a tight, bright highlight.
        let (road, body) = (Material::for_part(Part::Road), Material::for_part(Part::CarBody));
        assert!(road.roughness > body.roughness);
        assert!(body.shininess > 10.0 * road.shininess);
        assert!(body.specular > road.specular);
    }

    #[test]
    fn sanitizing_replaces_nan_infinite_and_negative_values() {
        for value in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -1.0, -0.0, 1.0e30] {
            let sanitized = filled(value).sanitized();
            assert_valid(&sanitized);
            assert_eq!(sanitized.sanitized(), sanitized, "sanitizing twice changes nothing");
            assert_eq!(sanitized.model, Some(ShadingModel::Ggx));
        }
        let low = filled(f32::NEG_INFINITY).sanitized();
        assert_eq!((low.shininess, low.roughness, low.f0), (1.0, MIN_ROUGHNESS, 0.0));
        let high = filled(f32::INFINITY).sanitized();
        assert_eq!(
            (high.shininess, high.oren_nayar_sigma, high.minnaert_k),
            (MAX_SHININESS, FRAC_PI_2, MAX_MINNAERT_K)
        );
        assert_eq!(filled(f32::NAN).sanitized(), Material { model: Some(ShadingModel::Ggx), ..NEUTRAL });
    }

    #[test]
    fn neutral_is_what_its_inputs_derive() {
        let derived = Material::from_pbr([0.5; 3], 0.0, 0.5);
        let pairs = [
            (derived.specular, NEUTRAL.specular),
            (derived.shininess, NEUTRAL.shininess),
            (derived.oren_nayar_sigma, NEUTRAL.oren_nayar_sigma),
            (derived.minnaert_k, NEUTRAL.minnaert_k),
        ];
        for (got, written) in pairs {
            assert!((got - written).abs() < 1e-6, "{got} vs {written}");
        }
        assert_eq!(
            Material { specular: 0.0, oren_nayar_sigma: 0.0, ..derived },
            Material { specular: 0.0, oren_nayar_sigma: 0.0, ..NEUTRAL }
        );
    }

    #[test]
    fn gltf_metallic_and_roughness_map_across() {
        let gltf = |base_color: [f32; 4], metallic: f32, roughness: f32| {
            crate::model::Material::plain("test", base_color, metallic, roughness)
        };
        let chrome = Material::from_gltf(&gltf([0.9, 0.8, 0.7, 0.5], 1.0, 0.2));
        assert_valid(&chrome);
        assert_eq!(chrome.base_color, [0.9, 0.8, 0.7], "glTF colours are already linear");
        assert_eq!((chrome.metalness, chrome.roughness, chrome.diffuse), (1.0, 0.2, 0.0));
        assert_eq!(chrome.specular, 1.0);
        let chalk = Material::from_gltf(&gltf([1.0; 4], 0.0, 1.0));
        assert_eq!((chalk.metalness, chalk.roughness, chalk.diffuse, chalk.shininess), (0.0, 1.0, 1.0, 1.0));
        assert!(chalk.specular < 0.1 && chalk.oren_nayar_sigma > chrome.oren_nayar_sigma);
        // Out-of-range inputs arrive clamped.
        let odd = Material::from_gltf(&gltf([2.0, -1.0, f32::NAN, 1.0], -3.0, 7.0));
        assert_valid(&odd);
        assert_eq!((odd.base_color, odd.metalness, odd.roughness), ([1.0, 0.0, 0.5], 0.0, 1.0));
    }

    #[test]
    fn srgb_curves_are_inverse_and_hit_known_values() {
        for step in 0..=1000 {
            let c = step as f32 / 1000.0;
            assert!((linear_to_srgb(srgb_to_linear(c)) - c).abs() < 1e-5, "{c}");
            assert!((srgb_to_linear(linear_to_srgb(c)) - c).abs() < 1e-5, "{c}");
        }
        assert_eq!((srgb_to_linear(0.0), srgb_to_linear(1.0)), (0.0, 1.0));
        assert!((srgb_to_linear(0.5) - 0.214_041).abs() < 1e-5);
        assert!((linear_to_srgb(0.18) - 0.461_356).abs() < 1e-5);
        // The two pieces of each curve meet at its breakpoint.
        assert!((srgb_to_linear(0.040_451) - srgb_to_linear(0.040_45)).abs() < 1e-6);
        assert!((linear_to_srgb(0.003_130_9) - linear_to_srgb(0.003_130_8)).abs() < 1e-5);
    }
}
