//! Speed against accuracy of the sun's shadows (book chapter 8), from one run: the default race
//! from the chase camera in the full look, the sun fixed where it stands at 17:30 (long
//! shadows). Each technique × map size × bias × filter is timed frame by frame in its steady
//! state (its cascades kept, the car's map drawn each frame) beside the same frame without
//! shadows, and scored against shadow volumes (§8.5): of the pixels facing the sun, the share
//! it shadows that the volumes light (false shadow: acne, shadows grown by filters and biases)
//! and the share it lights that they shadow (false light: peter-panning, leaks), the FLIP mean of
//! its frame against the volumes' frame, and the mean gap between its visibility and a soft
//! reference: the volumes' visibility averaged over `SOFT_SAMPLES` suns across the sun's 0.53°
//! disc, which PCSS aims at. Also an SVG plot of milliseconds against error with the Pareto front.

use std::fmt::Write as _;
use std::path::Path;

use glam::Vec3;
use nvmc_core::offscreen::{Image, OffscreenTarget};
use nvmc_core::race_view::Shot;
use nvmc_core::settings::{Look, ShadowBias, ShadowFilter, ShadowFormat, ShadowMode, ShadowView, Shadows};
use nvmc_core::timing::FrameTimer;
use nvmc_core::{Gpu, RenderSettings, Renderer};
use nvmc_scene::Race;
use nvmc_scene::camera::CameraKind;
use nvmc_scene::lights::TimeOfDay;
use nvmc_tests::ShadowErrors;

use crate::{HEIGHT, TIME, WIDTH, percentile, plot};

const WARM_UP: usize = 3;
const FRAMES: usize = 15;
/// Suns over the sun's disc that the soft reference averages.
const SOFT_SAMPLES: usize = 32;
/// The sun's angular radius (0.53° across).
const SUN_RADIUS: f32 = 0.265 * std::f32::consts::PI / 180.0;

pub struct Row {
    pub knob: String,
    pub ms: f64,
    /// Its frame against the same frame without shadows, timed beside it.
    pub ratio: f64,
    pub errors: ShadowErrors,
    pub flip_mean: f32,
    /// Mean |visibility − soft reference| over the pixels facing the sun.
    pub soft_error: f32,
}

/// The full look with `shadows` under the sun at `sun`, showing `view`.
fn settings(shadows: Shadows, sun: Vec3, view: ShadowView) -> RenderSettings {
    let mut settings = Look::Full.settings();
    (settings.width, settings.height) = (WIDTH, HEIGHT);
    let lighting = settings.lighting.as_mut().expect("the full look is lit");
    lighting.shadows = Shadows { view, ..shadows };
    lighting.lights.fixed_sun = Some(sun);
    settings
}

/// Unit directions across the sun's disc around `sun`: a Fibonacci spiral, even in area.
fn disc_suns(sun: Vec3) -> Vec<Vec3> {
    let (u, v) = sun.any_orthonormal_pair();
    (0..SOFT_SAMPLES)
        .map(|i| {
            let r = SUN_RADIUS.tan() * ((i as f32 + 0.5) / SOFT_SAMPLES as f32).sqrt();
            let angle = i as f32 * 2.399_963;
            (sun + (u * angle.cos() + v * angle.sin()) * r).normalize()
        })
        .collect()
}

/// The red channel (the sun's visibility) of a visibility frame, 0–1 per pixel.
fn visibility(image: &Image) -> Vec<f32> {
    image.rgba.chunks_exact(4).map(|p| p[0] as f32 / 255.0).collect()
}

/// Mean |a − b| over the pixels `facing` the sun.
fn mean_gap(a: &[f32], b: &[f32], facing: &[bool]) -> f32 {
    let (sum, count) = a
        .iter()
        .zip(b)
        .zip(facing)
        .filter(|(_, f)| **f)
        .fold((0.0f64, 0usize), |(s, n), ((x, y), _)| (s + (x - y).abs() as f64, n + 1));
    (sum / count.max(1) as f64) as f32
}

/// Median GPU milliseconds of `settings` and of the frame without shadows, timed alternately,
/// each frame planned anew so that kept maps stay kept.
fn steady_ms(
    gpu: &Gpu,
    timer: &FrameTimer,
    renderer: &mut Renderer,
    race: &Race,
    settings: &RenderSettings,
    baseline: &RenderSettings,
    target: &OffscreenTarget,
) -> Result<(f64, f64), String> {
    let time = |renderer: &mut Renderer, settings: &RenderSettings| -> Result<f64, String> {
        let shot = Shot::new(renderer, race, CameraKind::Chase, TIME, settings);
        Ok(timer.time_frame(gpu, renderer, &shot.plan, Some(target.view())).map_err(|e| e.to_string())?.gpu_ms)
    };
    let (mut times, mut bases) = (Vec::new(), Vec::new());
    for frame in 0..WARM_UP + FRAMES {
        let (t, b) = (time(renderer, settings)?, time(renderer, baseline)?);
        if frame >= WARM_UP {
            times.push(t);
            bases.push(b);
        }
    }
    Ok((percentile(&times, 0.5), percentile(&bases, 0.5)))
}

fn knobs() -> Vec<(String, Shadows)> {
    let maps = Shadows::maps();
    let mut knobs = vec![
        ("book: 4096², bias 0.007, single".to_owned(), Shadows::book()),
        ("book: 4096², book4".to_owned(), Shadows { filter: ShadowFilter::Book4, ..Shadows::book() }),
        ("book: rgba8, single".to_owned(), Shadows { format: ShadowFormat::Rgba8, ..Shadows::book() }),
    ];
    for size in [1024, 2048, 4096] {
        for filter in
            [ShadowFilter::Hw2x2, ShadowFilter::Pcf3, ShadowFilter::Pcf5, ShadowFilter::Poisson, ShadowFilter::Pcss]
        {
            knobs.push((format!("maps: {size}², {}", filter.name()), Shadows { size, filter, ..maps }));
        }
    }
    let bias = |constant, slope, normal| ShadowBias { constant, slope, normal };
    for (name, b) in [
        ("no bias", bias(0.0, 0.0, 0.0)),
        ("constant 0.002 only", bias(0.002, 0.0, 0.0)),
        ("slope 1.5 only", bias(0.0, 1.5, 0.0)),
        ("normal 1 only", bias(0.0, 0.0, 1.0)),
        ("2× default", bias(0.0004, 3.0, 2.0)),
    ] {
        knobs.push((format!("maps: 2048², {}, {name}", maps.filter.name()), Shadows { bias: b, ..maps }));
    }
    for cascades in [1, 2, 4] {
        knobs.push((format!("maps: {cascades} cascade(s), {}", maps.filter.name()), Shadows { cascades, ..maps }));
    }
    knobs
        .push((format!("maps: 2048², {}, rgba8", maps.filter.name()), Shadows { format: ShadowFormat::Rgba8, ..maps }));
    knobs.push(("volumes (the reference)".to_owned(), Shadows::of(ShadowMode::Volumes)));
    knobs
}

pub fn measure(
    gpu: &Gpu,
    timer: &FrameTimer,
    renderer: &mut Renderer,
    race: &Race,
    target: &OffscreenTarget,
) -> Result<Vec<Row>, String> {
    let dusk = nvmc_scene::lights::LightSettings {
        time_of_day: TimeOfDay::parse("17:30").expect("a time"),
        ..Default::default()
    };
    let car = nvmc_scene::sim::simulate_scripted(race, TIME);
    let sun = nvmc_scene::lights::scene_lights(race, car.state.frame(), &dusk).sun.ok_or("no sun at 17:30")?.direction;
    let knobs = knobs();
    let progress = indicatif::ProgressBar::new((knobs.len() + SOFT_SAMPLES + 1) as u64);
    let render = |renderer: &mut Renderer, settings: &RenderSettings| -> Result<Image, String> {
        let shot = Shot::new(renderer, race, CameraKind::Chase, TIME, settings);
        target.render(gpu, renderer, &shot.plan).map_err(|e| e.to_string())
    };
    let volumes = Shadows::of(ShadowMode::Volumes);
    progress.set_message("shadow volumes");
    let hard = render(renderer, &settings(volumes, sun, ShadowView::Visibility))?;
    let hard_frame = render(renderer, &settings(volumes, sun, ShadowView::Shaded))?;
    let facing: Vec<bool> = hard.rgba.chunks_exact(4).map(|p| p[1] >= 128 && p[2] == 0).collect();
    progress.inc(1);
    let mut soft = vec![0.0f32; (WIDTH * HEIGHT) as usize];
    for jittered in disc_suns(sun) {
        progress.set_message("the soft reference");
        let frame = visibility(&render(renderer, &settings(volumes, jittered, ShadowView::Visibility))?);
        for (s, v) in soft.iter_mut().zip(frame) {
            *s += v / SOFT_SAMPLES as f32;
        }
        progress.inc(1);
    }
    let baseline = settings(Shadows::of(ShadowMode::Off), sun, ShadowView::Shaded);
    let mut rows = Vec::new();
    for (knob, shadows) in knobs {
        progress.set_message(knob.clone());
        let shown = render(renderer, &settings(shadows, sun, ShadowView::Visibility))?;
        let shaded = settings(shadows, sun, ShadowView::Shaded);
        let frame = render(renderer, &shaded)?;
        let (ms, base) = steady_ms(gpu, timer, renderer, race, &shaded, &baseline, target)?;
        rows.push(Row {
            knob,
            ms,
            ratio: ms / base,
            errors: nvmc_tests::shadow_errors(&hard, &shown),
            flip_mean: nvmc_tests::flip(&hard_frame, &frame).0.mean,
            soft_error: mean_gap(&visibility(&shown), &soft, &facing),
        });
        progress.inc(1);
    }
    progress.finish_and_clear();
    Ok(rows)
}

/// Pixels misclassified against the volumes, of those facing the sun.
fn misclassified(r: &Row) -> f32 {
    r.errors.false_shadow + r.errors.false_light
}

pub fn print(rows: &[Row]) {
    let Some(reference) = rows.last() else { return };
    println!(
        "\nshadows, speed against accuracy: default race, chase camera, full look, {WIDTH}x{HEIGHT}, the 17:30 sun; {:.1} % of the pixels face the sun, {:.2} % of those shadowed by the volumes",
        100.0 * reference.errors.facing,
        100.0 * reference.errors.shadowed
    );
    println!(
        "{:<36} {:>8} {:>9} {:>13} {:>12} {:>10} {:>11}",
        "knob", "ms", "vs none", "false shadow", "false light", "FLIP mean", "soft error"
    );
    for r in rows {
        println!(
            "{:<36} {:>8.2} {:>8.2}x {:>12.3}% {:>11.3}% {:>10.4} {:>11.4}",
            r.knob,
            r.ms,
            r.ratio,
            100.0 * r.errors.false_shadow,
            100.0 * r.errors.false_light,
            r.flip_mean,
            r.soft_error
        );
    }
}

pub fn to_json(rows: &[Row]) -> serde_json::Value {
    serde_json::Value::Array(
        rows.iter()
            .map(|r| {
                serde_json::json!({
                    "knob": r.knob,
                    "ms_median": r.ms,
                    "ratio_to_no_shadows": r.ratio,
                    "facing": r.errors.facing,
                    "shadowed": r.errors.shadowed,
                    "false_shadow": r.errors.false_shadow,
                    "false_light": r.errors.false_light,
                    "flip_mean": r.flip_mean,
                    "soft_error": r.soft_error,
                })
            })
            .collect(),
    )
}

/// The rows that no other row beats at once in milliseconds and misclassified pixels, by time.
fn pareto(rows: &[Row]) -> Vec<&Row> {
    let mut front: Vec<&Row> =
        rows.iter().filter(|r| !rows.iter().any(|o| o.ms < r.ms && misclassified(o) < misclassified(r))).collect();
    front.sort_by(|a, b| a.ms.total_cmp(&b.ms));
    front
}

/// Milliseconds across, misclassified pixels up (a log scale), the Pareto front joined.
pub fn write_plot(rows: &[Row], path: &Path) -> Result<(), String> {
    if rows.is_empty() {
        return Ok(());
    }
    let (w, h, margin) = (760.0, 480.0, 64.0);
    let max_ms = rows.iter().map(|r| r.ms).fold(0.0, f64::max) * 1.1;
    // Errors from 0.001 % to the largest; the reference's 0 sits on the axis.
    let (low, high) = (1e-5f64, rows.iter().map(|r| misclassified(r) as f64).fold(1e-4, f64::max) * 1.5);
    let x = |ms: f64| margin + ms / max_ms * (w - 1.5 * margin);
    let y = |e: f64| {
        let t = (e.max(low).ln() - low.ln()) / (high.ln() - low.ln());
        h - margin - t * (h - 2.0 * margin)
    };
    let mut svg = plot::page(w, h, 10);
    let _ = writeln!(
        svg,
        r#"<text x="{}" y="20" text-anchor="middle" font-size="12">sun shadows: ms per frame against pixels misclassified by shadow volumes</text>"#,
        w / 2.0
    );
    plot::axes(&mut svg, 0.0, w, h, margin, "false shadow + false light, of the pixels facing the sun");
    for i in 0..=5 {
        let ms = max_ms * i as f64 / 5.0;
        plot::x_tick(&mut svg, x(ms), &format!("{ms:.0}"), h, margin);
    }
    let mut decade = low;
    while decade <= high {
        plot::y_tick(&mut svg, y(decade), &format!("{}%", 100.0 * decade), 0.0, margin);
        decade *= 10.0;
    }
    let front: Vec<String> =
        pareto(rows).iter().map(|r| format!("{:.1},{:.1}", x(r.ms), y(misclassified(r) as f64))).collect();
    let _ =
        writeln!(svg, r##"<polyline points="{}" fill="none" stroke="#2ca02c" stroke-width="1.5"/>"##, front.join(" "));
    for r in rows {
        let colour = if r.knob.starts_with("book") {
            "#d62728"
        } else if r.knob.starts_with("volumes") {
            "#000000"
        } else {
            "#1f77b4"
        };
        plot::point(&mut svg, (x(r.ms), y(misclassified(r) as f64)), colour, &r.knob);
    }
    plot::write(svg, path)
}
