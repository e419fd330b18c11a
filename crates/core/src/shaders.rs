//! The WGSL files of the workspace's `shaders/` folder, embedded by name; `wgsl` composes them
//! through their `#import` lines.

/// A file of `shaders/` and the entry points the renderer uses from it, if it is compiled.
pub struct ShaderFile {
    pub name: &'static str,
    pub text: &'static str,
    pub entry_points: &'static [&'static str],
}

macro_rules! shader_file {
    ($name:literal, [$($entry:literal),*]) => {
        ShaderFile {
            name: $name,
            text: include_str!(concat!("../../../shaders/", $name)),
            entry_points: &[$($entry),*],
        }
    };
}

pub const FLAT: ShaderFile = shader_file!("flat.wgsl", ["vs_fill", "vs_position", "fs_fill", "fs_edge"]);
pub const COCKPIT: ShaderFile = shader_file!("cockpit.wgsl", ["vs_main", "fs_main"]);
/// The reflection models, one function each (book chapter 6).
pub const LIGHTING: ShaderFile = shader_file!("lighting.wgsl", []);
/// The tone curves and display encoding, of the tone-mapping pass and the lit pass.
pub const TONE_CURVES: ShaderFile = shader_file!("tone_curves.wgsl", []);
pub const TONEMAP: ShaderFile = shader_file!("tonemap.wgsl", ["vs_fullscreen", "fs_tonemap"]);
/// The lit pass's uniforms and light functions.
pub const LIT_LIGHTS: ShaderFile = shader_file!("lit_lights.wgsl", []);
/// The sum over a draw's lights, which each `lit_variant::LitVariant` replaces with its own.
pub const DRAW_LIGHTS: ShaderFile = shader_file!("draw_lights.wgsl", []);
/// The lit pass; its entry points are those of `LitVariant::entry_points`.
pub const LIT: ShaderFile = shader_file!(
    "lit.wgsl",
    [
        "vs_lit",
        "fs_lit",
        "fs_lit_display",
        "vs_gouraud",
        "fs_gouraud",
        "fs_gouraud_display",
        "vs_faceted",
        "fs_faceted",
        "fs_faceted_display",
        "vs_textured",
        "fs_textured",
        "fs_textured_display"
    ]
);

/// The vertex stage of full-screen passes.
pub const FULLSCREEN: ShaderFile = shader_file!("fullscreen.wgsl", []);
/// The 8-bit encoding of normal maps, shared by the lit pass and the mip levels.
pub const NORMAL_MAPS: ShaderFile = shader_file!("normal_maps.wgsl", []);
/// Mip levels on the GPU (book §7.3.2).
pub const MIPMAP: ShaderFile = shader_file!("mipmap.wgsl", ["vs_fullscreen", "fs_downsample"]);

/// The environment's reflection (book §7.7.4), which non-reflecting lit variants replace.
pub const REFLECTIONS: ShaderFile = shader_file!("reflections.wgsl", []);
/// The analytic sky's bake and the sky drawn at infinity (book §7.7.3).
pub const SKY: ShaderFile =
    shader_file!("sky.wgsl", ["fs_bake", "fs_mip", "vs_fullscreen", "vs_sky", "fs_sky", "fs_sky_display"]);

/// A spot's cone (book eq. 6.42), which headlight-pattern variants replace.
pub const SPOT_CONE: ShaderFile = shader_file!("spot_cone.wgsl", []);
/// The headlights' projected pattern (book §7.7.5), in `SPOT_CONE`'s place.
pub const HEADLIGHT_PATTERN: ShaderFile = shader_file!("headlight_pattern.wgsl", []);
/// The sun's shadow (book chapter 8): none, which shadowed variants replace with the lookup.
pub const SUN_SHADOW: ShaderFile = shader_file!("sun_shadow.wgsl", []);
/// The lookup in the sun's maps, in `SUN_SHADOW`'s place, with the taps of a depth map or, in
/// `SHADOW_TAPS`'s place, of the RGBA8 map.
pub const SHADOW_LOOKUP: ShaderFile = shader_file!("shadow_lookup.wgsl", []);
pub const SHADOW_TAPS: ShaderFile = shader_file!("shadow_taps.wgsl", []);
pub const SHADOW_TAPS_PACKED: ShaderFile = shader_file!("shadow_taps_packed.wgsl", []);
/// RGBA8 depth digits (book §8.3.1, base 255).
pub const SHADOW_PACKING: ShaderFile = shader_file!("shadow_packing.wgsl", []);
/// The shadow pass: casters from the sun's light camera.
pub const SHADOW: ShaderFile =
    shader_file!("shadow.wgsl", ["vs_caster", "fs_packed", "vs_corner_clear", "fs_corner_clear_packed"]);
/// A lamp's or headlight's shadow, which local-shadow variants replace with `LOCAL_SHADOW_LOOKUP`.
pub const LOCAL_SHADOW: ShaderFile = shader_file!("local_shadow.wgsl", []);
pub const LOCAL_SHADOW_LOOKUP: ShaderFile = shader_file!("local_shadow_lookup.wgsl", []);
/// The Shadows panel's view of the sun's maps.
pub const SHADOW_MAP_VIEW: ShaderFile =
    shader_file!("shadow_map_view.wgsl", ["vs_fullscreen", "fs_depth", "fs_packed"]);
/// The sun's shadow volumes and the depth they are counted against (book §8.5).
pub const SHADOW_VOLUME: ShaderFile = shader_file!("shadow_volume.wgsl", ["vs_volume", "vs_depth"]);
/// The car's mirror drawn in the main view (book §7.6).
pub const MIRROR: ShaderFile = shader_file!("mirror.wgsl", ["vs_mirror", "fs_mirror", "fs_mirror_display"]);

/// Every file of `shaders/`; a test checks that the folder holds no other.
pub const ALL: &[ShaderFile] = &[
    FLAT,
    COCKPIT,
    LIGHTING,
    TONE_CURVES,
    TONEMAP,
    LIT_LIGHTS,
    DRAW_LIGHTS,
    LIT,
    FULLSCREEN,
    NORMAL_MAPS,
    MIPMAP,
    SKY,
    REFLECTIONS,
    MIRROR,
    SPOT_CONE,
    HEADLIGHT_PATTERN,
    SUN_SHADOW,
    SHADOW_LOOKUP,
    SHADOW_TAPS,
    SHADOW_TAPS_PACKED,
    SHADOW_PACKING,
    SHADOW,
    SHADOW_VOLUME,
    LOCAL_SHADOW,
    LOCAL_SHADOW_LOOKUP,
    SHADOW_MAP_VIEW,
];

/// The file `#import name` names.
pub fn file(name: &str) -> Option<&'static ShaderFile> {
    ALL.iter().find(|file| file.name == name)
}

#[cfg(test)]
pub mod tests {
    use super::*;
    use crate::wgsl;

    /// The module and info of `source` once `constants` are applied, as wgpu does per pipeline.
    pub fn validate_with(source: &wgsl::Composed, constants: &[(&str, f64)], entries: &[&str]) -> naga::Module {
        let (module, info) = source.validate().unwrap_or_else(|e| panic!("{e}"));
        let constants: naga::back::PipelineConstants =
            constants.iter().map(|(name, value)| (name.to_string(), *value)).collect();
        naga::back::pipeline_constants::process_overrides(&module, &info, None, &constants)
            .unwrap_or_else(|e| panic!("{}: {e:?}", source.origin(1).0));
        for entry in entries {
            let root = source.origin(1).0;
            assert!(module.entry_points.iter().any(|e| e.name == *entry), "{root}: entry point {entry} is missing");
        }
        module
    }

    /// Every file of `shaders/` is embedded, and none is listed that is not there.
    #[test]
    fn every_file_of_the_folder_is_embedded() {
        let folder = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shaders");
        let mut on_disk: Vec<String> = std::fs::read_dir(folder)
            .expect("shaders/ is readable")
            .map(|entry| entry.expect("a directory entry").file_name().to_string_lossy().into_owned())
            .collect();
        on_disk.sort();
        let mut listed: Vec<String> = ALL.iter().map(|file| file.name.to_string()).collect();
        listed.sort();
        assert_eq!(on_disk, listed);
    }

    /// Each file parses and validates on its own once its imports are in, with its defaults for
    /// the pipeline constants, and has its entry points.
    #[test]
    fn every_file_validates_after_its_imports() {
        for file in ALL {
            let source = wgsl::compose(file.name).unwrap_or_else(|e| panic!("{e}"));
            assert!(!source.text().contains("#import"), "{}", file.name);
            validate_with(&source, &[], file.entry_points);
        }
    }

    #[test]
    fn every_tone_mapper_validates() {
        let source = wgsl::compose(TONEMAP.name).unwrap();
        for operator in crate::settings::ToneMapper::ALL {
            validate_with(&source, &[("OPERATOR", operator.index() as f64)], TONEMAP.entry_points);
        }
    }

    /// The `u32` constants of `module` whose names start with `prefix`.
    fn u32_constants(module: &naga::Module, prefix: &str) -> Vec<(String, u32)> {
        module
            .constants
            .iter()
            .filter_map(|(_, constant)| {
                let name = constant.name.as_deref()?.strip_prefix(prefix)?;
                match module.global_expressions[constant.init] {
                    naga::Expression::Literal(naga::Literal::U32(value)) => Some((name.to_string(), value)),
                    ref other => panic!("{prefix}{name} is {other:?}"),
                }
            })
            .collect()
    }

    /// `BlinnPhong` as a WGSL constant's name: `BLINN_PHONG`.
    fn screaming_snake(name: &str) -> String {
        let mut snake = String::new();
        for (i, c) in name.chars().enumerate() {
            if c.is_uppercase() && i > 0 {
                snake.push('_');
            }
            snake.push(c.to_ascii_uppercase());
        }
        snake
    }

    /// The constants that name Rust enums' values in WGSL have the values of those enums' `index`.
    #[test]
    fn shader_constants_follow_the_rust_enums() {
        use crate::settings::{AreaMode, ToneMapper};
        use nvmc_scene::material::ShadingModel;
        let lit = wgsl::compose(LIT.name).unwrap().validate().unwrap().0;
        let mut models = u32_constants(&lit, "MODEL_");
        models.sort_by_key(|(_, value)| *value);
        let expected: Vec<(String, u32)> =
            ShadingModel::ALL.iter().map(|m| (screaming_snake(&format!("{m:?}")), m.index())).collect();
        assert_eq!(models, expected, "lit_lights.wgsl's MODEL_* against ShadingModel::index");

        let mut areas = u32_constants(&lit, "AREA_");
        areas.sort_by_key(|(_, value)| *value);
        let expected = [("BOOK".to_string(), AreaMode::Book.index()), ("EXACT".to_string(), AreaMode::Exact.index())];
        assert_eq!(areas, expected, "lit_lights.wgsl's AREA_* against AreaMode::index");
        assert!(
            areas.iter().all(|(_, value)| *value != AreaMode::Reference(4).index()),
            "reference samples are lit_lights.wgsl's remaining AREA_MODE"
        );

        let curves = wgsl::compose(TONE_CURVES.name).unwrap().validate().unwrap().0;
        let mut operators = u32_constants(&curves, "OPERATOR_");
        operators.sort_by_key(|(_, value)| *value);
        let expected: Vec<(String, u32)> =
            ToneMapper::ALL.iter().map(|t| (screaming_snake(&format!("{t:?}")), t.index())).collect();
        assert_eq!(operators, expected, "tone_curves.wgsl's OPERATOR_* against ToneMapper::index");

        let mut map_bits = u32_constants(&lit, "MAP_");
        map_bits.sort_by_key(|(_, value)| *value);
        let expected: Vec<(String, u32)> =
            crate::model_textures::MAP_BITS.iter().map(|&(name, bit)| (name.to_owned(), bit)).collect();
        assert_eq!(map_bits, expected, "lit.wgsl's MAP_* against model_textures::MAP_BITS");

        let lookup = wgsl::compose(SHADOW_LOOKUP.name).unwrap().validate().unwrap().0;
        let mut filters = u32_constants(&lookup, "FILTER_");
        filters.sort_by_key(|(_, value)| *value);
        let expected: Vec<(String, u32)> =
            crate::settings::ShadowFilter::ALL.iter().map(|f| (f.name().to_ascii_uppercase(), f.index())).collect();
        assert_eq!(filters, expected, "shadow_lookup.wgsl's FILTER_* against ShadowFilter::index");

        let light_words = u32_constants(&lit, "LIGHT_WORDS");
        assert_eq!(light_words, [(String::new(), crate::lit_variant::LIGHT_WORDS as u32)]);
    }

    /// The size and member offsets of a WGSL struct of `module`.
    fn wgsl_layout(module: &naga::Module, name: &str) -> (usize, Vec<(String, usize)>) {
        let (_, ty) = module
            .types
            .iter()
            .find(|(_, ty)| ty.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no struct {name}"));
        let naga::TypeInner::Struct { members, span } = &ty.inner else { panic!("{name} is not a struct") };
        let offsets = members.iter().map(|m| (m.name.clone().unwrap_or_default(), m.offset as usize)).collect();
        (*span as usize, offsets)
    }

    /// The size and the offsets of the named fields of a Rust struct.
    macro_rules! rust_layout {
        ($ty:ty { $($field:ident),* }) => {
            (
                std::mem::size_of::<$ty>(),
                vec![$((stringify!($field).to_string(), std::mem::offset_of!($ty, $field))),*],
            )
        };
    }

    /// Each uniform block the renderer writes has the layout naga gives its WGSL struct. Uniform
    /// blocks are bound in whole 16-byte rows, so a Rust block may end in padding.
    #[test]
    fn uniform_blocks_have_the_layout_of_their_wgsl_structs() {
        use crate::passes::{flat, lit, mirror, shadow, shadow_volume, sky, tonemap};
        let module_of = |file: &ShaderFile| wgsl::compose(file.name).unwrap().validate().unwrap().0;
        let sky_module = module_of(&SKY);
        let (lit_module, flat_module, tonemap_module) = (module_of(&LIT), module_of(&FLAT), module_of(&TONEMAP));
        let cases = [
            (
                &lit_module,
                "Frame",
                rust_layout!(lit::FrameUniforms {
                    view_proj,
                    camera_position,
                    sun_direction,
                    sun_color,
                    ambient,
                    attenuation,
                    display,
                    sky_ambient
                }),
            ),
            (
                &lit_module,
                "Object",
                rust_layout!(lit::ObjectUniforms {
                    model,
                    normal_matrix,
                    material0,
                    material1,
                    material2,
                    light_counts,
                    surface,
                    emissive,
                    base_color_scale
                }),
            ),
            (&lit_module, "PointSpot", rust_layout!(lit::PointSpotRecord { position, direction, color, shadow })),
            (&lit_module, "Rect", rust_layout!(lit::RectRecord { center, half_u, half_v, normal, color })),
            (&flat_module, "Frame", rust_layout!(flat::FrameUniforms { view_proj })),
            (&flat_module, "Object", rust_layout!(flat::ObjectUniforms { model, fill_color })),
            (&tonemap_module, "Params", rust_layout!(tonemap::Params { exposure })),
            (
                &sky_module,
                "SkyParams",
                rust_layout!(sky::ParamsBlock {
                    perez_a,
                    perez_b,
                    perez_c,
                    perez_d,
                    perez_e,
                    zenith,
                    model_sun,
                    night
                }),
            ),
            (&sky_module, "Bake", rust_layout!(sky::BakeBlock { sky, face })),
            (&sky_module, "SkyView", rust_layout!(sky::ViewBlock { clip_to_direction, sun, disc })),
            (&module_of(&MIRROR), "MirrorDraw", rust_layout!(mirror::MirrorBlock { clip, projective, rim })),
            (
                &module_of(&SHADOW_LOOKUP),
                "SunShadow",
                rust_layout!(shadow::SunShadowBlock { light_frame, map_scale, map_offset, params, map, car }),
            ),
            (&module_of(&SHADOW), "CasterView", rust_layout!(shadow::CasterViewBlock { view_proj })),
            (&module_of(&SHADOW), "Caster", rust_layout!(shadow::CasterBlock { model })),
            (
                &module_of(&SHADOW_VOLUME),
                "VolumeView",
                rust_layout!(shadow_volume::VolumeViewBlock { view_proj, towards_sun }),
            ),
            (&module_of(&SHADOW_VOLUME), "Caster", rust_layout!(shadow::CasterBlock { model })),
            (&module_of(&LOCAL_SHADOW_LOOKUP), "LocalShadow", rust_layout!(shadow::LocalShadowBlock { to_clip })),
        ];
        for (module, name, (rust_size, rust_offsets)) in cases {
            let (wgsl_size, wgsl_offsets) = wgsl_layout(module, name);
            assert_eq!(rust_offsets, wgsl_offsets, "{name}: member offsets");
            assert_eq!(rust_size, wgsl_size.next_multiple_of(16), "{name}: size");
        }
    }
}
