//! The WGSL sources, one file per technique in the workspace's `shaders/` folder.

/// A WGSL file and the entry points the renderer uses from it.
pub struct ShaderSource {
    pub name: &'static str,
    pub source: &'static str,
    pub vertex_entries: &'static [&'static str],
    pub fragment_entries: &'static [&'static str],
}

pub const FLAT: ShaderSource = ShaderSource {
    name: "flat.wgsl",
    source: include_str!("../../../shaders/flat.wgsl"),
    vertex_entries: &["vs_fill", "vs_position"],
    fragment_entries: &["fs_fill", "fs_edge"],
};

pub const COCKPIT: ShaderSource = ShaderSource {
    name: "cockpit.wgsl",
    source: include_str!("../../../shaders/cockpit.wgsl"),
    vertex_entries: &["vs_main"],
    fragment_entries: &["fs_main"],
};

/// Every self-contained shader of the renderer; the validation test walks this list.
pub const ALL: &[ShaderSource] = &[FLAT, COCKPIT];

/// The reflection models, one function each (book chapter 6); prepended to the lit pass.
pub const LIGHTING_LIBRARY: &str = include_str!("../../../shaders/lighting.wgsl");
/// The lit pass; compiled per `lit_variant::LitVariant`, whose constants come first.
pub const LIT: &str = include_str!("../../../shaders/lit.wgsl");
/// The tone-mapping pass; compiled per `settings::ToneMapper`.
pub const TONEMAP: &str = include_str!("../../../shaders/tonemap.wgsl");
/// The tone curves and display encoding, prepended to the tone-mapping pass and the lit pass.
pub const TONE_CURVES: &str = include_str!("../../../shaders/tone_curves.wgsl");

impl ShaderSource {
    pub fn module(&self, device: &wgpu::Device) -> wgpu::ShaderModule {
        device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(self.name),
            source: wgpu::ShaderSource::Wgsl(self.source.into()),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Parses and validates every shader with naga, as rend3 does, printing naga's own
    /// diagnostic (file, line, caret) when one fails.
    #[test]
    fn every_shader_parses_and_validates() {
        for shader in ALL {
            let module = naga::front::wgsl::parse_str(shader.source)
                .unwrap_or_else(|e| panic!("{}", e.emit_to_string_with_path(shader.source, shader.name)));
            let mut validator =
                naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all());
            validator
                .validate(&module)
                .unwrap_or_else(|e| panic!("{}", e.emit_to_string_with_path(shader.source, shader.name)));
            for entry in shader.vertex_entries.iter().chain(shader.fragment_entries) {
                assert!(
                    module.entry_points.iter().any(|e| e.name == *entry),
                    "{}: entry point {entry} is missing",
                    shader.name
                );
            }
        }
    }

    fn validate(name: &str, source: &str, entries: &[&str]) {
        let module = naga::front::wgsl::parse_str(source)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string_with_path(source, name)));
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
            .validate(&module)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string_with_path(source, name)));
        for entry in entries {
            assert!(module.entry_points.iter().any(|e| e.name == *entry), "{name}: entry point {entry} is missing");
        }
    }

    /// Every lit permutation (model × light kinds × area mode) is its own WGSL text: each one
    /// must parse and validate, and its entry points exist.
    #[test]
    fn every_lit_variant_validates() {
        let variants = crate::lit_variant::LitVariant::all();
        assert_eq!(variants.len(), 8 * (8 + 8 * 3 + 1 + 3));
        for variant in variants {
            let (vertex, fragment) = variant.entry_points();
            validate(&format!("lit.wgsl {variant:?}"), &variant.source(), &[vertex, fragment]);
        }
    }

    #[test]
    fn every_tone_mapper_validates() {
        for operator in crate::settings::ToneMapper::ALL {
            validate(&format!("tonemap.wgsl {operator:?}"), &operator.source(), &["vs_fullscreen", "fs_tonemap"]);
        }
    }

    /// A scene lit by the sun alone compiles no lamp, spot or area-light code.
    #[test]
    fn a_variant_names_only_its_light_kinds() {
        let sun_only = nvmc_scene::lights::LightCounts { sun: true, ..Default::default() };
        let variant = crate::lit_variant::LitVariant::new(
            nvmc_scene::material::ShadingModel::Phong,
            sun_only,
            crate::settings::AreaMode::Exact,
            false,
            crate::lit_variant::LitOutput::Hdr,
        );
        let source = variant.source();
        for call in ["point_light(", "spot_light(", "rect_light("] {
            assert!(!source.contains(&format!("+= {call}")), "{call} is called");
        }
        let lamps = nvmc_scene::lights::LightCounts { points: 3, ..sun_only };
        let source = crate::lit_variant::LitVariant::new(
            nvmc_scene::material::ShadingModel::Phong,
            lamps,
            crate::settings::AreaMode::Book,
            false,
            crate::lit_variant::LitOutput::Hdr,
        )
        .source();
        assert_eq!(source.matches("+= point_light(").count(), 3, "one call per lamp");
        assert_eq!(variant.area, crate::settings::AreaMode::Book, "no area mode without area lights");
    }

    /// A broken shader must give a readable message naming the file and line.
    #[test]
    fn a_broken_shader_reports_file_and_line() {
        let source = "@vertex fn vs_main() -> @builtin(position) vec4<f32> {\n  return vec4<f32>(1.0, oops);\n}\n";
        let error = naga::front::wgsl::parse_str(source).expect_err("must not parse");
        let text = error.emit_to_string_with_path(source, "broken.wgsl");
        assert!(text.contains("broken.wgsl:2"), "{text}");
        assert!(text.contains("oops"), "{text}");
    }
}
