//! WGSL composition: a line `#import name.wgsl` stands for that file of `shaders/`, itself
//! composed, unless it is already in; every file is then valid WGSL once its imports are in. The
//! composed text keeps each line's file and line number, so naga's errors name those.

use crate::shaders;

/// A shader and everything it imports, with the file and line each of its lines came from.
#[derive(Clone, Debug)]
pub struct Composed {
    text: String,
    files: Vec<String>,
    /// Per line of `text`: the index of its file in `files` and its 1-based line there.
    origins: Vec<(usize, usize)>,
}

#[derive(Debug, thiserror::Error)]
pub enum WgslError {
    #[error("{file}:{line}: `#import {name}`: there is no such shader file")]
    UnknownImport { file: String, line: usize, name: String },
    /// naga's parse or validation error, at the original files and lines.
    #[error("{0}")]
    Invalid(String),
}

/// `root`, a file of `shaders/`, with its imports.
pub fn compose(root: &str) -> Result<Composed, WgslError> {
    compose_with(root, &[])
}

/// `root` with its imports, where `sources` holds (name, text) files that take the place of the
/// files of `shaders/` so named, or add to them.
pub fn compose_with(root: &str, sources: &[(&str, &str)]) -> Result<Composed, WgslError> {
    let mut composed = Composed { text: String::new(), files: Vec::new(), origins: Vec::new() };
    composed.include(root, sources, None)?;
    Ok(composed)
}

impl Composed {
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The file and 1-based line of the composed text's 1-based `line`.
    pub fn origin(&self, line: usize) -> (&str, usize) {
        let (file, line) = self.origins[line - 1];
        (&self.files[file], line)
    }

    fn include(
        &mut self,
        name: &str,
        sources: &[(&str, &str)],
        imported_at: Option<(usize, usize)>,
    ) -> Result<(), WgslError> {
        if self.files.iter().any(|file| file == name) {
            return Ok(());
        }
        let text = sources
            .iter()
            .find(|(source, _)| *source == name)
            .map(|(_, text)| *text)
            .or_else(|| shaders::file(name).map(|file| file.text))
            .ok_or_else(|| {
                let (file, line) = imported_at.map_or(("", 0), |(file, line)| (self.files[file].as_str(), line));
                WgslError::UnknownImport { file: file.into(), line, name: name.into() }
            })?;
        let file = self.files.len();
        // Marked as in before its imports, so a file imported again on the way is skipped.
        self.files.push(name.into());
        for (index, line) in text.lines().enumerate() {
            if let Some(import) = line.trim().strip_prefix("#import ") {
                self.include(import.trim(), sources, Some((file, index + 1)))?;
            } else {
                self.text.push_str(line);
                self.text.push('\n');
                self.origins.push((file, index + 1));
            }
        }
        Ok(())
    }

    /// Parses and validates the composed text with naga, as wgpu does before compiling it.
    pub fn validate(&self) -> Result<(naga::Module, naga::valid::ModuleInfo), WgslError> {
        let module = naga::front::wgsl::parse_str(&self.text)
            .map_err(|e| WgslError::Invalid(self.diagnostic(e.message(), e.labels(), e.notes())))?;
        let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
            .validate(&module)
            .map_err(|e| {
                let mut notes = Vec::new();
                let mut cause = std::error::Error::source(e.as_inner());
                while let Some(next) = cause {
                    notes.push(next.to_string());
                    cause = next.source();
                }
                let labels = e.spans().map(|(span, label)| (*span, label.as_str()));
                WgslError::Invalid(self.diagnostic(&e.as_inner().to_string(), labels, notes.iter().map(String::as_str)))
            })?;
        Ok((module, info))
    }

    /// An error message with each labelled span shown at its own file and line.
    fn diagnostic<'a>(
        &self,
        message: &str,
        labels: impl Iterator<Item = (naga::Span, &'a str)>,
        notes: impl Iterator<Item = &'a str>,
    ) -> String {
        let mut text = format!("error: {message}");
        for (span, label) in labels.filter(|(span, _)| span.is_defined()) {
            let location = span.location(&self.text);
            let line = location.line_number as usize;
            let (file, file_line) = self.origin(line);
            let column = location.line_position as usize;
            let code = self.text.lines().nth(line - 1).unwrap_or_default();
            let marks = "^".repeat((location.length as usize).clamp(1, code.len().saturating_sub(column - 1).max(1)));
            let indent = " ".repeat(column - 1);
            text += &format!("\n  --> {file}:{file_line}:{column}\n   | {code}\n   | {indent}{marks} {label}");
        }
        for note in notes {
            text += &format!("\n   = {note}");
        }
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROOT: &str = "// The root.\n#import broken.wgsl\n#import lighting.wgsl\n\n@fragment\nfn fs_main() -> @location(0) vec4<f32> {\n    return vec4<f32>(broken(), 1.0);\n}\n";

    /// An error in an imported file names that file and its own line, not the composed line.
    #[test]
    fn an_error_in_an_imported_file_is_reported_at_its_own_line() {
        let parse_error = "// Line 1.\n\nfn broken() -> vec3<f32> {\n    return vec3<f32>(1.0, oops;\n}\n";
        let error = compose_with("root.wgsl", &[("root.wgsl", ROOT), ("broken.wgsl", parse_error)])
            .unwrap()
            .validate()
            .expect_err("must not parse")
            .to_string();
        assert!(error.contains("--> broken.wgsl:4:"), "{error}");
        assert!(error.contains("oops"), "{error}");

        // A validation error: a mismatched return type, on line 2 of broken.wgsl.
        let type_error = "fn broken() -> vec3<f32> {\n    return vec2<f32>(1.0);\n}\n";
        let error = compose_with("root.wgsl", &[("root.wgsl", ROOT), ("broken.wgsl", type_error)])
            .unwrap()
            .validate()
            .expect_err("must not validate")
            .to_string();
        assert!(error.contains("--> broken.wgsl:2:"), "{error}");
        assert!(!error.contains("root.wgsl:2:"), "{error}");
    }

    /// A file imported twice, here lighting.wgsl directly and through lit_lights.wgsl, is in once;
    /// the line map follows each file.
    #[test]
    fn each_file_is_included_once() {
        let root = "#import lighting.wgsl\n#import lit_lights.wgsl\n#import lighting.wgsl\n";
        let composed = compose_with("root.wgsl", &[("root.wgsl", root)]).unwrap();
        assert_eq!(composed.text().matches("fn reflect_phong(").count(), 1);
        let lighting_lines = shaders::LIGHTING.text.lines().count();
        assert_eq!(composed.origin(1), ("lighting.wgsl", 1));
        assert_eq!(composed.origin(lighting_lines), ("lighting.wgsl", lighting_lines));
        // lit_lights.wgsl up to its imports, spot_cone.wgsl in place of the second (the first,
        // lighting.wgsl, is in already), local_shadow.wgsl in place of the third, then the rest
        // of lit_lights.wgsl.
        assert_eq!(composed.origin(lighting_lines + 1), ("lit_lights.wgsl", 1));
        let import = shaders::LIT_LIGHTS.text.lines().position(|l| l.starts_with("#import")).unwrap();
        let spot_lines = shaders::SPOT_CONE.text.lines().count();
        assert_eq!(composed.origin(lighting_lines + import + 1), ("spot_cone.wgsl", 1));
        let local_lines = shaders::LOCAL_SHADOW.text.lines().count();
        assert_eq!(composed.origin(lighting_lines + import + spot_lines + 1), ("local_shadow.wgsl", 1));
        let after = lighting_lines + import + spot_lines + local_lines + 1;
        assert_eq!(composed.origin(after), ("lit_lights.wgsl", import + 4));
    }

    #[test]
    fn an_unknown_import_names_the_importing_line() {
        let error = compose_with("root.wgsl", &[("root.wgsl", "\n#import missing.wgsl\n")]).unwrap_err();
        assert_eq!(error.to_string(), "root.wgsl:2: `#import missing.wgsl`: there is no such shader file");
    }
}
