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
pub mod tests {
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

    /// Parses and validates one WGSL text with naga and checks its entry points.
    pub fn validate(name: &str, source: &str, entries: &[&str]) {
        let module = naga::front::wgsl::parse_str(source)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string_with_path(source, name)));
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
            .validate(&module)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string_with_path(source, name)));
        for entry in entries {
            assert!(module.entry_points.iter().any(|e| e.name == *entry), "{name}: entry point {entry} is missing");
        }
    }

    #[test]
    fn every_tone_mapper_validates() {
        for operator in crate::settings::ToneMapper::ALL {
            validate(&format!("tonemap.wgsl {operator:?}"), &operator.source(), &["vs_fullscreen", "fs_tonemap"]);
        }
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
