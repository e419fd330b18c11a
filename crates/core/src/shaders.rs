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
        "fs_faceted_display"
    ]
);

/// Every file of `shaders/`; a test checks that the folder holds no other.
pub const ALL: &[ShaderFile] = &[FLAT, COCKPIT, LIGHTING, TONE_CURVES, TONEMAP, LIT_LIGHTS, DRAW_LIGHTS, LIT];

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
}
