//! Speed against accuracy of texture filtering (book §7.3), from one run: the chase camera looking
//! down the road and the top camera over the default race, every surface textured and unlit, for
//! each filter and anisotropy: milliseconds per frame and FLIP error against a supersampled
//! reference of the same frame (`SUPERSAMPLING`² samples a pixel, all from the base level,
//! box-filtered in linear light). Also an SVG plot of the table.

use std::fmt::Write as _;
use std::path::Path;

use nvmc_core::offscreen::{Image, OffscreenTarget};
use nvmc_core::race_view::Shot;
use nvmc_core::settings::{Filter, Texturing};
use nvmc_core::timing::FrameTimer;
use nvmc_core::{Gpu, RenderSettings, Renderer};
use nvmc_scene::Race;
use nvmc_scene::camera::CameraKind;
use nvmc_scene::material::{linear_to_srgb, srgb_to_linear};

use crate::{HEIGHT, TIME, WIDTH, median_gpu_ms, plot};

/// Samples per side of a reference pixel.
const SUPERSAMPLING: u32 = 8;
const FRAMES: usize = 20;
const CAMERAS: [CameraKind; 2] = [CameraKind::Chase, CameraKind::Top];
const KNOBS: [(Filter, u16); 7] = [
    (Filter::Nearest, 1),
    (Filter::Bilinear, 1),
    (Filter::Trilinear, 1),
    (Filter::Trilinear, 2),
    (Filter::Trilinear, 4),
    (Filter::Trilinear, 8),
    (Filter::Trilinear, 16),
];

pub struct Row {
    pub camera: CameraKind,
    pub filter: Filter,
    pub anisotropy: u16,
    pub ms: f64,
    pub flip_mean: f32,
}

impl Row {
    fn knob(&self) -> String {
        match self.anisotropy {
            1 => self.filter.name().to_owned(),
            n => format!("{} ×{n}", self.filter.name()),
        }
    }
}

/// `image` box-filtered by `factor` in each direction, in linear light.
fn downsampled(image: &Image, factor: u32) -> Image {
    let (width, height) = (image.width / factor, image.height / factor);
    let decode: Vec<f32> = (0..=255).map(|v| srgb_to_linear(v as f32 / 255.0)).collect();
    let mut rgba = Vec::with_capacity((4 * width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let mut sum = [0.0f32; 3];
            for dy in 0..factor {
                let row = ((y * factor + dy) * image.width + x * factor) as usize * 4;
                for texel in image.rgba[row..row + 4 * factor as usize].chunks_exact(4) {
                    for c in 0..3 {
                        sum[c] += decode[texel[c] as usize];
                    }
                }
            }
            let samples = (factor * factor) as f32;
            rgba.extend(sum.map(|s| (255.0 * linear_to_srgb(s / samples)).round() as u8));
            rgba.push(255);
        }
    }
    Image { width, height, rgba }
}

pub fn measure(
    gpu: &Gpu,
    timer: &FrameTimer,
    renderer: &mut Renderer,
    race: &Race,
    target: &OffscreenTarget,
) -> Result<Vec<Row>, String> {
    let progress = indicatif::ProgressBar::new((CAMERAS.len() * (KNOBS.len() + 1)) as u64);
    let mut rows = Vec::new();
    for camera in CAMERAS {
        progress.set_message(format!("{camera:?} reference"));
        // Every sample from the base level: the bias takes the level below 0, where it clamps.
        let base_level =
            Texturing { filter: Filter::Trilinear, mip_bias: -16.0, normal_maps: false, ..Texturing::default() };
        let big = RenderSettings::textures_only(WIDTH * SUPERSAMPLING, HEIGHT * SUPERSAMPLING, base_level);
        let supersampled =
            Shot::new(renderer, race, camera, TIME, &big).render(gpu, renderer).map_err(|e| e.to_string())?;
        let reference = downsampled(&supersampled, SUPERSAMPLING);
        drop(supersampled);
        progress.inc(1);
        for (filter, anisotropy) in KNOBS {
            progress.set_message(format!("{camera:?} {} x{anisotropy}", filter.name()));
            let texturing = Texturing { filter, anisotropy, normal_maps: false, ..Texturing::default() };
            let shot =
                Shot::new(renderer, race, camera, TIME, &RenderSettings::textures_only(WIDTH, HEIGHT, texturing));
            let picture = shot.render(gpu, renderer).map_err(|e| e.to_string())?;
            let (stats, _) = nvmc_tests::flip(&reference, &picture);
            let ms = median_gpu_ms(gpu, timer, renderer, &shot.plan, target, FRAMES)?;
            rows.push(Row { camera, filter, anisotropy, ms, flip_mean: stats.mean });
            progress.inc(1);
        }
    }
    progress.finish_and_clear();
    Ok(rows)
}

pub fn print(rows: &[Row]) {
    if rows.is_empty() {
        return;
    }
    println!(
        "\ntexture filtering, speed against accuracy: default race, unlit, {WIDTH}x{HEIGHT}, against {SUPERSAMPLING}x{SUPERSAMPLING} base-level samples a pixel"
    );
    println!("{:<8} {:<16} {:>9} {:>10}", "camera", "filter", "ms", "FLIP mean");
    for r in rows {
        println!(
            "{:<8} {:<16} {:>9.2} {:>10.4}",
            format!("{:?}", r.camera).to_lowercase(),
            r.knob(),
            r.ms,
            r.flip_mean
        );
    }
}

pub fn to_json(rows: &[Row]) -> serde_json::Value {
    serde_json::Value::Array(
        rows.iter()
            .map(|r| {
                serde_json::json!({
                    "camera": format!("{:?}", r.camera).to_lowercase(),
                    "filter": r.filter.name(),
                    "anisotropy": r.anisotropy,
                    "ms_median": r.ms,
                    "flip_mean": r.flip_mean,
                })
            })
            .collect(),
    )
}

/// The table as a scatter plot, milliseconds across and FLIP up, one colour per camera.
pub fn write_plot(rows: &[Row], path: &Path) -> Result<(), String> {
    if rows.is_empty() {
        return Ok(());
    }
    let (w, h, margin) = (720.0, 420.0, 60.0);
    let max_ms = rows.iter().map(|r| r.ms).fold(0.0, f64::max) * 1.1;
    let max_flip = rows.iter().map(|r| r.flip_mean as f64).fold(0.0, f64::max) * 1.15;
    let x = |ms: f64| margin + ms / max_ms * (w - 1.5 * margin);
    let y = |flip: f64| h - margin - flip / max_flip * (h - 2.0 * margin);
    let mut svg = plot::page(w, h, 11);
    let title = format!("FLIP mean against {SUPERSAMPLING}×{SUPERSAMPLING} supersampling");
    plot::axes(&mut svg, 0.0, w, h, margin, &title);
    for i in 0..=4 {
        let (ms, flip) = (max_ms * i as f64 / 4.0, max_flip * i as f64 / 4.0);
        plot::x_tick(&mut svg, x(ms), &format!("{ms:.0}"), h, margin);
        plot::y_tick(&mut svg, y(flip), &format!("{flip:.3}"), 0.0, margin);
    }
    for (camera, colour) in CAMERAS.iter().zip(["#d62728", "#1f77b4"]) {
        for r in rows.iter().filter(|r| r.camera == *camera) {
            plot::point(&mut svg, (x(r.ms), y(r.flip_mean as f64)), colour, &r.knob());
        }
        let name = format!("{camera:?}").to_lowercase();
        let legend_y = margin + 16.0 * CAMERAS.iter().position(|c| c == camera).unwrap_or(0) as f64;
        let _ =
            writeln!(svg, r#"<text x="{}" y="{legend_y}" fill="{colour}">● {name} camera</text>"#, w - margin - 110.0);
    }
    plot::write(svg, path)
}
