//! What the bench's SVG plots of milliseconds against error share: the page, the axes and
//! their titles, a labelled point, the file.

use std::fmt::Write as _;
use std::path::Path;

use crate::{HEIGHT, WIDTH};

/// A white page `width` × `height` in `font_size` sans-serif.
pub fn page(width: f64, height: f64, font_size: u32) -> String {
    let mut svg = String::new();
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif" font-size="{font_size}">"#
    );
    let _ = writeln!(svg, r#"<rect width="{width}" height="{height}" fill="white"/>"#);
    svg
}

/// The axes of a panel from `left` to `right` on a page `height` high with `margin` around its
/// plot, milliseconds per frame across and `error` up.
pub fn axes(svg: &mut String, left: f64, right: f64, height: f64, margin: f64, error: &str) {
    let (x0, bottom) = (left + margin, height - margin);
    let _ = writeln!(
        svg,
        r#"<line x1="{x0}" y1="{bottom}" x2="{}" y2="{bottom}" stroke="black"/><line x1="{x0}" y1="{margin}" x2="{x0}" y2="{bottom}" stroke="black"/>"#,
        right - margin / 2.0
    );
    let _ = writeln!(
        svg,
        r#"<text x="{}" y="{}" text-anchor="middle">ms per frame ({WIDTH}×{HEIGHT}, lavapipe)</text>"#,
        (left + right) / 2.0,
        height - 18.0
    );
    let (title_x, middle) = (left + 14.0, height / 2.0);
    let _ = writeln!(
        svg,
        r#"<text x="{title_x}" y="{middle}" transform="rotate(-90 {title_x} {middle})" text-anchor="middle">{error}</text>"#
    );
}

/// A tick label under the milliseconds' axis at `x`.
pub fn x_tick(svg: &mut String, x: f64, label: &str, height: f64, margin: f64) {
    let _ = writeln!(svg, r#"<text x="{x:.1}" y="{:.1}" text-anchor="middle">{label}</text>"#, height - margin + 14.0);
}

/// A tick label beside the error's axis at `y`, of the panel that starts at `left`.
pub fn y_tick(svg: &mut String, y: f64, label: &str, left: f64, margin: f64) {
    let _ =
        writeln!(svg, r#"<text x="{:.1}" y="{:.1}" text-anchor="end">{label}</text>"#, left + margin - 4.0, y + 3.0);
}

/// A dot at (x, y) in `colour`, labelled.
pub fn point(svg: &mut String, (x, y): (f64, f64), colour: &str, label: &str) {
    let _ = writeln!(svg, r#"<circle cx="{x:.1}" cy="{y:.1}" r="3" fill="{colour}"/>"#);
    let _ =
        writeln!(svg, r#"<text x="{:.1}" y="{:.1}" fill="{colour}" font-size="8">{label}</text>"#, x + 4.0, y - 3.0);
}

/// Closes the page and writes it to `path`, its folder made if need be.
pub fn write(mut svg: String, path: &Path) -> Result<(), String> {
    svg.push_str("</svg>\n");
    std::fs::create_dir_all(path.parent().expect("a folder")).map_err(|e| e.to_string())?;
    std::fs::write(path, svg).map_err(|e| format!("{}: {e}", path.display()))
}
