//! What one lit pipeline is compiled for (book chapter 6), as plain data: the reflection model,
//! the lights of each kind that reach its draw, the area-light evaluation, the cockpit mask and
//! where its colour goes. Also the WGSL text of a variant; no GPU object is made here.

use nvmc_scene::lights::{LightCounts, LightKinds};
use nvmc_scene::material::ShadingModel;
use nvmc_scene::surface::NormalSpace;

use crate::settings::{AreaMode, ShadowFilter, ShadowView, ToneMapper};
use crate::{shaders, wgsl};

/// How a variant evaluates the lights of one kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum LightCode {
    /// This many calls in straight-line code: llvmpipe runs a loop at about 1.4 times the cost of
    /// the same calls unrolled, and NIR unrolls only short loops.
    Calls(u16),
    /// A loop over the count in the draw's uniforms: beyond `UNROLLED_CALLS` the straight-line
    /// code takes llvmpipe seconds to compile, and every count would be a pipeline of its own.
    Loop,
}

/// The most calls of one light kind compiled as straight-line code. At 16 the longest variant
/// (16 lamps, 16 spots and 16 exact area lights under Cook-Torrance) takes 0.65 s to create on
/// lavapipe and no draw of the book's chapter-4 race loops; at 4 its GGX frame at dusk cost 1.5
/// times as much (`cargo xtask bench book-chapter4/chase/ggx`: 78.6 against 53.1 ms).
pub const UNROLLED_CALLS: u16 = 16;

impl LightCode {
    fn of(count: u16) -> LightCode {
        if count <= UNROLLED_CALLS { LightCode::Calls(count) } else { LightCode::Loop }
    }

    pub fn is_present(self) -> bool {
        self != LightCode::Calls(0)
    }
}

/// The light code of a variant, per kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LitLights {
    pub sun: bool,
    pub points: LightCode,
    pub spots: LightCode,
    pub rects: LightCode,
}

impl Default for LightCode {
    fn default() -> Self {
        LightCode::Calls(0)
    }
}

impl LitLights {
    pub fn kinds(&self) -> LightKinds {
        LightKinds {
            sun: self.sun,
            point: self.points.is_present(),
            spot: self.spots.is_present(),
            rect: self.rects.is_present(),
        }
    }
}

/// Where a lit pipeline's colour goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum LitOutput {
    /// Linear HDR, for a tone-mapping pass or another reader of the HDR image.
    Hdr,
    /// Tone-mapped and display-encoded in the same fragment shader: when nothing but the tone
    /// map reads the HDR image, the 16-bit target and the full-screen pass are saved.
    Display(ToneMapper),
}

/// What a lit pipeline samples from its draw's surface textures (book chapter 7).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum LitTexture {
    /// Material colours only.
    #[default]
    None,
    /// The albedo from the surface's colour texture (decoded to linear by its sRGB format).
    Albedo,
    /// The albedo, and the normal from the surface's normal map (book §7.8).
    NormalMapped(NormalSpace),
    /// A glTF model material's maps (base colour, metallic-roughness, emissive and, when
    /// `normal_map`, its tangent-space normal map), each with its own uv set and sampler.
    Model { normal_map: bool },
}

impl LitTexture {
    /// lit.wgsl's `NORMAL_MAP`.
    fn normal_map_index(self) -> u32 {
        match self {
            LitTexture::None | LitTexture::Albedo | LitTexture::Model { normal_map: false } => 0,
            LitTexture::NormalMapped(NormalSpace::Tangent) | LitTexture::Model { normal_map: true } => 1,
            LitTexture::NormalMapped(NormalSpace::Object) => 2,
        }
    }
}

/// How a lit variant looks up the sun's shadow (book chapter 8).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ShadowLookup {
    /// No shadow: sun_shadow.wgsl's full sunlight.
    #[default]
    None,
    /// A `Depth32Float` map through a comparison sampler (group 3).
    Depth { filter: ShadowFilter, book: bool },
    /// The book's RGBA8 digits, read with `textureLoad` (group 3).
    Packed { filter: ShadowFilter, book: bool },
    /// Shadow volumes in the stencil (book §8.5): drawn where the count is 0 with the sun, and
    /// with `sun_blocked` where it is not, without the sun (`SUN_BLOCKED`'s visibility).
    Stencil { sun_blocked: bool },
}

impl ShadowLookup {
    /// Its filter and whether it darkens the whole colour as the book's client does (× 0.6),
    /// rather than the sun's direct light alone.
    pub fn filter_and_book(self) -> Option<(ShadowFilter, bool)> {
        match self {
            ShadowLookup::None | ShadowLookup::Stencil { .. } => None,
            ShadowLookup::Depth { filter, book } | ShadowLookup::Packed { filter, book } => Some((filter, book)),
        }
    }

    /// Whether it reads the sun's maps (group 3).
    pub fn reads_maps(self) -> bool {
        self.filter_and_book().is_some()
    }
}

/// One lit pipeline's compile-time choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LitVariant {
    pub model: ShadingModel,
    pub lights: LitLights,
    /// Only meaningful with area lights; `Book` otherwise, so no duplicate pipelines exist.
    pub area: AreaMode,
    /// Only where the cockpit stencil is 0.
    pub masked: bool,
    pub output: LitOutput,
    /// Only with a model shaded per fragment (flat and Gouraud shading are not textured).
    pub texture: LitTexture,
    /// The ambient light from the sky's spherical harmonics along each normal, in place of the
    /// frame's constant (`AmbientSource::Sky`).
    pub sky_ambient: bool,
    /// Reflects the environment's cube (group 2) along the reflected view direction, only with a
    /// model shaded per fragment.
    pub reflects: bool,
    /// Drawn into a view whose transform mirrors (determinant −1: a cube face, a mirror), where
    /// front faces wind clockwise on screen.
    pub mirrored: bool,
    /// Spots project the headlights' lens pattern (book §7.7.5) in place of the smooth cone;
    /// only with spots.
    pub headlight_pattern: bool,
    pub shadow: ShadowLookup,
    /// What the fragment shows of the shadow; `Shaded` without one.
    pub shadow_view: ShadowView,
    /// How many of its draw's lamps and spots, the first of each kind in its window, cast
    /// shadows through maps of their own (group 3's local maps): only their calls look them up.
    pub local_shadows: LocalShadowed,
}

/// The lamps and spots of a draw's window, first of each kind, that cast through their own maps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LocalShadowed {
    pub points: u16,
    pub spots: u16,
}

/// reflections.wgsl for a variant that reflects nothing.
pub const NO_REFLECTIONS: &str = "\
#import lighting.wgsl

fn reflected_light(n: vec3<f32>, v: vec3<f32>, m: Material) -> vec3<f32> {
    return vec3<f32>(0.0);
}
";

/// sun_shadow.wgsl for the draws a shadow volume covers: the sun reaches none of them.
pub const SUN_BLOCKED: &str = "\
var<private> seen_tint: vec3<f32> = vec3<f32>(1.0);

fn sun_visibility(p: vec3<f32>, n: vec3<f32>) -> f32 {
    return 0.0;
}
";

/// The words (vec4s) of one draw's light window in lit.wgsl, WebGPU's default 64 KiB uniform binding.
pub const LIGHT_WORDS: usize = 4096;
/// Words per point or spot light and per area light in a draw's window.
pub const POINT_SPOT_WORDS: usize = 4;
pub const RECT_WORDS: usize = 5;
/// The most lights one draw evaluates; the plan keeps the nearest (`LightList::keep_nearest`).
pub const MAX_POINT_SPOTS_PER_DRAW: usize = 768;
pub const MAX_RECTS_PER_DRAW: usize = 200;
const _: () = assert!(POINT_SPOT_WORDS * MAX_POINT_SPOTS_PER_DRAW + RECT_WORDS * MAX_RECTS_PER_DRAW <= LIGHT_WORDS);

impl LitVariant {
    pub fn new(
        model: ShadingModel,
        counts: LightCounts,
        area: AreaMode,
        masked: bool,
        output: LitOutput,
    ) -> LitVariant {
        let lights = LitLights {
            sun: counts.sun,
            points: LightCode::of(counts.points),
            spots: LightCode::of(counts.spots),
            rects: LightCode::of(counts.rects),
        };
        let area = if counts.rects > 0 { area } else { AreaMode::Book };
        LitVariant {
            model,
            lights,
            area,
            masked,
            output,
            texture: LitTexture::None,
            sky_ambient: false,
            reflects: false,
            mirrored: false,
            headlight_pattern: false,
            shadow: ShadowLookup::None,
            shadow_view: ShadowView::Shaded,
            local_shadows: LocalShadowed::default(),
        }
    }

    /// The same variant looking up the sun's shadow so.
    pub fn with_shadow(self, shadow: ShadowLookup) -> LitVariant {
        LitVariant { shadow, ..self }
    }

    /// The same variant with the first `points` lamps and `spots` spots of its window looking up
    /// their own maps (no more than it has).
    pub fn with_local_shadows(self, points: u16, spots: u16) -> LitVariant {
        let at_most = |code: LightCode, n: u16| match code {
            LightCode::Calls(count) => n.min(count),
            LightCode::Loop => n,
        };
        let local_shadows =
            LocalShadowed { points: at_most(self.lights.points, points), spots: at_most(self.lights.spots, spots) };
        LitVariant { local_shadows, ..self }
    }

    /// Whether it reads the local lights' maps (group 3).
    pub fn has_local_shadows(&self) -> bool {
        self.local_shadows != LocalShadowed::default()
    }

    /// The same variant showing its shadow so (only with a shadow, and a model lit per fragment).
    pub fn with_shadow_view(self, view: ShadowView) -> LitVariant {
        let shown = self.shadow != ShadowLookup::None && LitVariant::can_texture(self.model);
        LitVariant { shadow_view: if shown { view } else { ShadowView::Shaded }, ..self }
    }

    /// The same variant projecting the headlights' pattern or not (never without spots, where
    /// it would only duplicate a pipeline).
    pub fn with_headlight_pattern(self, pattern: bool) -> LitVariant {
        let spots = self.lights.spots != LightCode::Calls(0);
        LitVariant { headlight_pattern: pattern && spots, ..self }
    }

    /// The same variant for a mirroring view or not.
    pub fn with_mirrored(self, mirrored: bool) -> LitVariant {
        LitVariant { mirrored, ..self }
    }

    /// The same variant reflecting the environment or not (never for flat and Gouraud shading,
    /// which light at the vertices).
    pub fn with_reflections(self, reflects: bool) -> LitVariant {
        LitVariant { reflects: reflects && LitVariant::can_texture(self.model), ..self }
    }

    /// The same variant with the sky's ambient light, or the constant one.
    pub fn with_sky_ambient(self, sky_ambient: bool) -> LitVariant {
        LitVariant { sky_ambient, ..self }
    }

    /// Whether the model shades per fragment, where a texture can be read.
    pub fn can_texture(model: ShadingModel) -> bool {
        !matches!(model, ShadingModel::Flat | ShadingModel::Gouraud)
    }

    /// The same variant reading `texture` (none for models that cannot be textured).
    pub fn with_texture(self, texture: LitTexture) -> LitVariant {
        let texture = if LitVariant::can_texture(self.model) { texture } else { LitTexture::None };
        LitVariant { texture, ..self }
    }

    /// The variant that stands in for this one while it compiles: every light kind a loop over
    /// the draw's counts and the sun's term always there (it adds nothing when the sun is down,
    /// whose colour is then zero), so one short shader serves every light list.
    pub fn general(&self) -> LitVariant {
        let lights = LitLights { sun: true, points: LightCode::Loop, spots: LightCode::Loop, rects: LightCode::Loop };
        LitVariant { lights, ..*self }
    }

    /// The WGSL of this variant: lit.wgsl, with this variant's sum over the draw's lights in place
    /// of draw_lights.wgsl, the general one.
    /// A variant that reflects nothing has reflections.wgsl's function without its cube, so its
    /// pipeline layout needs no group 2.
    pub fn source(&self) -> wgsl::Composed {
        let light_sum = self.light_sum();
        let c = self.lights;
        let loops_every_kind = [c.points, c.spots, c.rects].iter().all(|&code| code == LightCode::Loop);
        let mut sources: Vec<(&str, &str)> = Vec::new();
        if !loops_every_kind || self.has_local_shadows() {
            sources.push((shaders::DRAW_LIGHTS.name, &light_sum));
        }
        if !self.reflects {
            sources.push((shaders::REFLECTIONS.name, NO_REFLECTIONS));
        }
        if self.headlight_pattern {
            sources.push((shaders::SPOT_CONE.name, shaders::HEADLIGHT_PATTERN.text));
        }
        if self.has_local_shadows() {
            sources.push((shaders::LOCAL_SHADOW.name, shaders::LOCAL_SHADOW_LOOKUP.text));
        }
        match self.shadow {
            ShadowLookup::None | ShadowLookup::Stencil { sun_blocked: false } => {}
            ShadowLookup::Stencil { sun_blocked: true } => sources.push((shaders::SUN_SHADOW.name, SUN_BLOCKED)),
            ShadowLookup::Depth { .. } => sources.push((shaders::SUN_SHADOW.name, shaders::SHADOW_LOOKUP.text)),
            ShadowLookup::Packed { .. } => sources.extend([
                (shaders::SUN_SHADOW.name, shaders::SHADOW_LOOKUP.text),
                (shaders::SHADOW_TAPS.name, shaders::SHADOW_TAPS_PACKED.text),
            ]),
        }
        wgsl::compose_with(shaders::LIT.name, &sources).expect("lit.wgsl imports only files of shaders/")
    }

    /// The values of lit.wgsl's pipeline-overridable constants for this variant.
    pub fn constants(&self) -> Vec<(&'static str, f64)> {
        let area_samples = match self.area {
            AreaMode::Reference(n) => n.max(1),
            AreaMode::Book | AreaMode::Exact => 1,
        };
        let operator = match self.output {
            LitOutput::Hdr => ToneMapper::Clamp,
            LitOutput::Display(operator) => operator,
        };
        let mut constants = vec![
            ("SHADING_MODEL", self.model.index() as f64),
            ("HAS_SUN", if self.lights.sun { 1.0 } else { 0.0 }),
            ("AREA_MODE", self.area.index() as f64),
            ("AREA_SAMPLES", area_samples as f64),
            ("OPERATOR", operator.index() as f64),
            ("NORMAL_MAP", self.texture.normal_map_index() as f64),
            ("SKY_AMBIENT", if self.sky_ambient { 1.0 } else { 0.0 }),
            ("BOOK_SHADOW", if self.shadow.filter_and_book().is_some_and(|(_, book)| book) { 1.0 } else { 0.0 }),
            ("SHADOW_VIEW", self.shadow_view.index() as f64),
        ];
        // Declared by the shadow lookups only.
        if let Some((filter, _)) = self.shadow.filter_and_book() {
            constants.push(("SHADOW_FILTER", filter.index() as f64));
        }
        constants
    }

    /// draw_lights.wgsl for this variant: each light kind is straight-line calls or a loop over the
    /// count in `draw_light_counts` (the object's `light_counts`).
    pub fn light_sum(&self) -> String {
        let c = self.lights;
        let shadowed = self.local_shadows;
        let mut body = String::new();
        // The last field: whether a shadowed call is given its layer (a lamp's depends on the
        // cube face the point falls in).
        for (code, count, function, accessor, words, shadowed, layer_given) in [
            (c.points, "x", "point_light", "point_spot_at", POINT_SPOT_WORDS, shadowed.points, false),
            (c.spots, "y", "spot_light", "point_spot_at", POINT_SPOT_WORDS, shadowed.spots, true),
            (c.rects, "z", "rect_light", "rect_at", RECT_WORDS, 0, false),
        ] {
            // The first `shadowed` lights of the kind look their maps up, in straight-line calls
            // (outside any loop: lavapipe miscompiles a depth comparison under a uniform branch);
            // the k-th spot through layer k, a constant index that llvmpipe reads once, where a
            // layer read from the window is a per-lane gather to llvmpipe.
            let shadowed_call = |k: u16| {
                let layer = if layer_given { format!(", {k}") } else { String::new() };
                (format!("{function}_shadowed"), layer)
            };
            let call = |k: u16| if k < shadowed { shadowed_call(k) } else { (function.to_owned(), String::new()) };
            match code {
                LightCode::Calls(0) => {}
                LightCode::Calls(n) => {
                    for k in 0..n {
                        let (function, layer) = call(k);
                        let word = k as usize * words;
                        body += &format!("    sum += {function}({accessor}(word + {word}u), p, n, v, m{layer});\n");
                    }
                    body += &format!("    word += {}u;\n", n as usize * words);
                }
                LightCode::Loop => {
                    for k in 0..shadowed {
                        let (function, layer) = shadowed_call(k);
                        body += &format!(
                            "    sum += {function}({accessor}(word), p, n, v, m{layer});\n    word += {words}u;\n"
                        );
                    }
                    body += &format!(
                        "    for (var i = {shadowed}u; i < draw_light_counts.{count}; i++) {{\n\
                         \x20       sum += {function}({accessor}(word), p, n, v, m);\n\
                         \x20       word += {words}u;\n    }}\n"
                    );
                }
            }
        }
        format!(
            "#import {}\n\n\
             fn draw_lights_sum(p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, m: Material, first_word: u32) -> vec3<f32> {{\n\
             \x20   var sum = vec3<f32>(0.0);\n    var word = first_word;\n{body}    return sum;\n}}\n",
            shaders::LIT_LIGHTS.name
        )
    }

    /// Vertex and fragment entry points: flat shading lights faces, Gouraud vertices, every other
    /// model fragments.
    pub fn entry_points(&self) -> (&'static str, &'static str) {
        if let LitTexture::Model { .. } = self.texture {
            return match self.output {
                LitOutput::Hdr => ("vs_model", "fs_model"),
                LitOutput::Display(_) => ("vs_model", "fs_model_display"),
            };
        }
        if self.texture != LitTexture::None {
            return match self.output {
                LitOutput::Hdr => ("vs_textured", "fs_textured"),
                LitOutput::Display(_) => ("vs_textured", "fs_textured_display"),
            };
        }
        match (self.model, self.output) {
            (ShadingModel::Flat, LitOutput::Hdr) => ("vs_faceted", "fs_faceted"),
            (ShadingModel::Flat, LitOutput::Display(_)) => ("vs_faceted", "fs_faceted_display"),
            (ShadingModel::Gouraud, LitOutput::Hdr) => ("vs_gouraud", "fs_gouraud"),
            (ShadingModel::Gouraud, LitOutput::Display(_)) => ("vs_gouraud", "fs_gouraud_display"),
            (_, LitOutput::Hdr) => ("vs_lit", "fs_lit"),
            (_, LitOutput::Display(_)) => ("vs_lit", "fs_lit_display"),
        }
    }

    /// Every variant a plan can ask for, with a small reference grid: the shader tests walk it.
    pub fn all() -> Vec<LitVariant> {
        let mut variants = Vec::new();
        for model in ShadingModel::ALL {
            for bits in 0..16u32 {
                // One light of each kind present, and two spots, as the headlights come.
                let counts = LightCounts {
                    sun: bits & 1 != 0,
                    points: (bits >> 1 & 1) as u16,
                    spots: 2 * (bits >> 2 & 1) as u16,
                    rects: (bits >> 3 & 1) as u16,
                };
                let areas: &[AreaMode] = if counts.rects > 0 {
                    &[AreaMode::Book, AreaMode::Exact, AreaMode::Reference(4)]
                } else {
                    &[AreaMode::Book]
                };
                variants.extend(areas.iter().map(|&area| LitVariant::new(model, counts, area, false, LitOutput::Hdr)));
            }
            // The longest straight-line code, every kind looped, and the fused tone map.
            let most = LightCounts { sun: true, points: UNROLLED_CALLS, spots: UNROLLED_CALLS, rects: UNROLLED_CALLS };
            variants.push(LitVariant::new(model, most, AreaMode::Exact, true, LitOutput::Hdr));
            let crowd = LightCounts {
                points: UNROLLED_CALLS + 1,
                spots: UNROLLED_CALLS + 1,
                rects: UNROLLED_CALLS + 1,
                ..most
            };
            variants.push(LitVariant::new(model, crowd, AreaMode::Exact, true, LitOutput::Hdr));
            for operator in ToneMapper::ALL {
                variants.push(LitVariant::new(model, crowd, AreaMode::Book, false, LitOutput::Display(operator)));
            }
            // The sky's ambient light, linear and fused.
            let sun = LightCounts { sun: true, ..Default::default() };
            for output in [LitOutput::Hdr, LitOutput::Display(ToneMapper::Aces)] {
                variants.push(LitVariant::new(model, sun, AreaMode::Book, false, output).with_sky_ambient(true));
            }
            // The sun's shadow: every filter of a depth map, the book's look, the RGBA8 digits.
            let sun_variant = LitVariant::new(model, sun, AreaMode::Book, false, LitOutput::Hdr);
            for filter in ShadowFilter::ALL {
                variants.push(sun_variant.with_shadow(ShadowLookup::Depth { filter, book: false }));
            }
            variants.push(sun_variant.with_shadow(ShadowLookup::Depth { filter: ShadowFilter::Single, book: true }));
            variants.push(sun_variant.with_shadow(ShadowLookup::Packed { filter: ShadowFilter::Book4, book: true }));
            variants.push(sun_variant.with_shadow(ShadowLookup::Packed { filter: ShadowFilter::Pcss, book: false }));
            // Shadow volumes' two draws, and the debug views over a map and over the volumes.
            for sun_blocked in [false, true] {
                let volumes = sun_variant.with_shadow(ShadowLookup::Stencil { sun_blocked });
                variants.extend([volumes, volumes.with_shadow_view(ShadowView::Visibility)]);
            }
            // The default maps' lookup, which the other permutations take.
            let maps = ShadowLookup::Depth { filter: crate::settings::Shadows::maps().filter, book: false };
            let default_maps = sun_variant.with_shadow(maps);
            variants
                .extend([ShadowView::Visibility, ShadowView::Cascades].map(|view| default_maps.with_shadow_view(view)));
            // Lamps' and headlights' maps, alone, with the sun's, and looped.
            let local = LitVariant::new(
                model,
                LightCounts { points: 1, spots: 2, ..Default::default() },
                AreaMode::Book,
                false,
                LitOutput::Hdr,
            )
            .with_local_shadows(1, 2);
            let crowd_local =
                LitVariant::new(model, crowd, AreaMode::Book, false, LitOutput::Hdr).with_local_shadows(2, 2);
            variants.extend([local, local.with_shadow(maps), crowd_local]);
            if LitVariant::can_texture(model) {
                let sun = LightCounts { sun: true, spots: 2, ..Default::default() };
                for texture in [
                    LitTexture::Albedo,
                    LitTexture::NormalMapped(NormalSpace::Tangent),
                    LitTexture::NormalMapped(NormalSpace::Object),
                    LitTexture::Model { normal_map: false },
                    LitTexture::Model { normal_map: true },
                ] {
                    for output in [LitOutput::Hdr, LitOutput::Display(ToneMapper::Aces)] {
                        let variant = LitVariant::new(model, sun, AreaMode::Book, false, output).with_texture(texture);
                        let shadowed = variant.with_shadow(maps);
                        variants.extend([
                            variant,
                            variant.with_sky_ambient(true),
                            variant.with_reflections(true),
                            shadowed,
                            shadowed.with_shadow_view(ShadowView::Visibility),
                        ]);
                    }
                }
            }
        }
        variants
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn phong(counts: LightCounts) -> LitVariant {
        LitVariant::new(ShadingModel::Phong, counts, AreaMode::Book, false, LitOutput::Hdr)
    }

    /// Up to the unroll limit each light is a call of its own; beyond it one loop serves every
    /// count, so a street of a hundred lamps compiles one short shader.
    #[test]
    fn many_lights_compile_to_one_loop() {
        let few = phong(LightCounts { points: UNROLLED_CALLS, ..Default::default() });
        assert_eq!(few.source().text().matches("+= point_light(").count(), UNROLLED_CALLS as usize);
        assert!(!few.source().text().contains("i < draw_light_counts"));
        let many = |points| phong(LightCounts { points, ..Default::default() });
        assert_eq!(many(UNROLLED_CALLS + 1), many(1000), "one pipeline for every count beyond the limit");
        let source = many(1000).source();
        let text = source.text();
        assert_eq!(text.matches("+= point_light(").count(), 1, "{text}");
        assert!(text.contains("i < draw_light_counts.x"));
        assert!(text.len() < phong(LightCounts::default()).source().text().len() + 600);
    }

    /// Every lit permutation (model × light kinds × area mode × output) is its WGSL text and
    /// pipeline constants: each one must parse and validate, and its entry points exist.
    #[test]
    fn every_lit_variant_validates() {
        let variants = LitVariant::all();
        // Per model: 16 light mixes (3 area modes where a rectangle is), the longest, the crowd,
        // the fused tone maps, the sky's ambient × 2 outputs, 7 shadow filters and 3 other
        // lookups, the volumes' 2 draws × 2 views and 2 debug views of a map; per-fragment models
        // also 3 surface textures and 2 model maps, × 2 outputs, × plain, with the sky's ambient,
        // reflecting, shadowed, showing the visibility; 3 with lamps' and headlights' maps.
        assert_eq!(variants.len(), 10 * (8 + 8 * 3 + 2 + 3 + 2 + 10 + 4 + 2 + 3) + 8 * 10 * 5);
        for variant in variants {
            let (vertex, fragment) = variant.entry_points();
            shaders::tests::validate_with(&variant.source(), &variant.constants(), &[vertex, fragment]);
        }
    }

    /// draw_lights.wgsl is what the general variant generates, after its comment.
    #[test]
    fn the_general_light_sum_is_draw_lights_wgsl() {
        // Reflecting, as lit.wgsl composed on its own does.
        let general = phong(LightCounts::default()).general().with_reflections(true);
        assert!(shaders::DRAW_LIGHTS.text.ends_with(&format!("\n\n{}", general.light_sum())));
        assert_eq!(general.source().text(), wgsl::compose(shaders::LIT.name).unwrap().text());
        let unrolled = phong(LightCounts { points: 1, ..Default::default() }).source();
        assert!(!unrolled.text().contains("i < draw_light_counts.x"), "{}", unrolled.text());
    }

    /// Only the lights with maps of their own look them up: the first of their kind, called
    /// straight, even before a loop over the rest; the k-th spot through layer k.
    #[test]
    fn only_the_lights_with_maps_look_them_up() {
        let text =
            phong(LightCounts { points: 3, spots: 2, ..Default::default() }).with_local_shadows(1, 2).light_sum();
        assert_eq!(text.matches("point_light_shadowed(").count(), 1, "{text}");
        assert_eq!(text.matches("point_light(").count(), 2, "{text}");
        assert_eq!(text.matches("spot_light_shadowed(").count(), 2, "{text}");
        assert!(text.contains("spot_light_shadowed(point_spot_at(word + 0u), p, n, v, m, 0);"), "{text}");
        assert!(text.contains("spot_light_shadowed(point_spot_at(word + 4u), p, n, v, m, 1);"), "{text}");
        assert_eq!(text.matches("spot_light(").count(), 0, "{text}");
        let crowd = LightCounts { points: UNROLLED_CALLS + 1, ..Default::default() };
        let looped = phong(crowd).with_local_shadows(2, 5).light_sum();
        assert_eq!(looped.matches("point_light_shadowed(").count(), 2, "{looped}");
        assert!(looped.contains("for (var i = 2u; i < draw_light_counts.x; i++)"), "{looped}");
        assert!(!looped.contains("spot_light"), "no spots, none shadowed: {looped}");
    }

    /// A scene lit by the sun alone compiles no lamp, spot or area-light code.
    #[test]
    fn a_variant_names_only_its_light_kinds() {
        let sun_only = LightCounts { sun: true, ..Default::default() };
        let variant = LitVariant::new(ShadingModel::Phong, sun_only, AreaMode::Exact, false, LitOutput::Hdr);
        let source = variant.source().text().to_string();
        for call in ["point_light(", "spot_light(", "rect_light("] {
            assert!(!source.contains(&format!("+= {call}")), "{call} is called");
        }
        let lamps = phong(LightCounts { points: 3, ..sun_only }).source();
        assert_eq!(lamps.text().matches("+= point_light(").count(), 3, "one call per lamp");
        assert_eq!(variant.area, AreaMode::Book, "no area mode without area lights");
    }

    #[test]
    fn a_fused_variant_tone_maps_in_its_fragment_shader() {
        let fused = LitVariant::new(
            ShadingModel::Ggx,
            LightCounts::default(),
            AreaMode::Book,
            false,
            LitOutput::Display(ToneMapper::Reinhard),
        );
        assert_eq!(fused.entry_points(), ("vs_lit", "fs_lit_display"));
        assert!(fused.constants().contains(&("OPERATOR", ToneMapper::Reinhard.index() as f64)));
    }
}
