//! Speed against accuracy of render to texture (book §7.6–7.7.4), from one run, the car driving
//! at 60 frames a second so that images kept across frames go stale: the mirror's size × update
//! interval in the driver's view, and the dynamic cube's face size × faces per frame × face
//! content in the chase view. Each knob is driven through `WARM_UP` frames and then `WINDOW`
//! more, which complete every interval and round robin it has; its cost is the median GPU time of
//! those frames and its error the mean FLIP, over the mirror's glass or the car on screen, against
//! a reference of each same frame (the mirror 1024² every frame; the cube 1024², six faces a frame,
//! fully shaded). Also an SVG plot of each table.

use std::fmt::Write as _;
use std::path::Path;

use glam::{Mat4, Vec3};
use nvmc_core::offscreen::{Image, OffscreenTarget};
use nvmc_core::plan::{FramePlan, Placement};
use nvmc_core::race_view::Shot;
use nvmc_core::settings::{CubeContent, Look, MirrorSettings, ReflectionCube, Reflections};
use nvmc_core::timing::FrameTimer;
use nvmc_core::{Gpu, RenderSettings, Renderer};
use nvmc_scene::Race;
use nvmc_scene::camera::CameraKind;

use crate::{HEIGHT, TIME, WIDTH, percentile, plot};

const WARM_UP: usize = 6;
/// Frames measured: a multiple of every interval and faces-per-frame count below, four cycles
/// of the longest, so that a median is not one noisy frame of a 2-core machine.
const WINDOW: usize = 24;
const FRAME_SECONDS: f32 = 1.0 / 60.0;
const MIRROR_SIZES: [u32; 4] = [64, 128, 256, 512];
const MIRROR_INTERVALS: [u32; 3] = [1, 2, 6];
const CUBE_SIZES: [u32; 3] = [32, 128, 512];
const CUBE_FACES: [u32; 3] = [1, 2, 6];

pub struct Row {
    pub table: &'static str,
    pub knob: String,
    pub ms: f64,
    pub flip_mean: f32,
}

/// The settings of one knob: the full look with the mirror or the dynamic cube as given.
fn with(mirror: Option<MirrorSettings>, cube: Option<ReflectionCube>) -> RenderSettings {
    let mut settings = Look::Full.settings();
    (settings.width, settings.height) = (WIDTH, HEIGHT);
    let lighting = settings.lighting.as_mut().expect("the full look is lit");
    lighting.mirror = mirror.unwrap_or(MirrorSettings { on: false, ..lighting.mirror });
    if let Some(cube) = cube {
        (lighting.reflections, lighting.reflection_cube) = (Reflections::Dynamic, cube);
    }
    settings
}

/// Where FLIP is taken: the screen rectangle of the mirror's glass, or of the car.
#[derive(Clone, Copy)]
enum Region {
    Mirror,
    Car,
}

/// The pixel rectangle of `points` (car space) seen in `plan`'s main view, inside the frame.
fn screen_rect(plan: &FramePlan, points: &[Vec3]) -> (u32, u32, u32, u32) {
    let view = plan.views[0].view;
    let to_clip: Mat4 = view.view_proj * view.car_frame;
    let (mut low, mut high) = (glam::Vec2::splat(f32::INFINITY), glam::Vec2::splat(f32::NEG_INFINITY));
    for &p in points {
        let ndc = to_clip.project_point3(p).truncate();
        let pixel = glam::Vec2::new((ndc.x + 1.0) / 2.0 * WIDTH as f32, (1.0 - ndc.y) / 2.0 * HEIGHT as f32);
        (low, high) = (low.min(pixel), high.max(pixel));
    }
    let clamp = |v: f32, max: u32| v.clamp(0.0, max as f32) as u32;
    (clamp(low.x, WIDTH), clamp(low.y, HEIGHT), clamp(high.x.ceil(), WIDTH), clamp(high.y.ceil(), HEIGHT))
}

fn region_rect(plan: &FramePlan, region: Region) -> (u32, u32, u32, u32) {
    match region {
        Region::Mirror => {
            let mirror = plan.lighting.as_ref().and_then(|l| l.mirror).expect("the reference shows a mirror").mirror;
            screen_rect(plan, &mirror.corners)
        }
        Region::Car => {
            let corners: Vec<Vec3> = plan
                .meshes
                .iter()
                .filter(|m| m.placement == Placement::Car)
                .filter_map(|m| m.bounds)
                .flat_map(|b| b.corners())
                .collect();
            screen_rect(plan, &corners)
        }
    }
}

fn crop(image: &Image, (x0, y0, x1, y1): (u32, u32, u32, u32)) -> Image {
    let mut rgba = Vec::with_capacity((4 * (x1 - x0) * (y1 - y0)) as usize);
    for y in y0..y1 {
        let row = 4 * (y * image.width) as usize;
        rgba.extend_from_slice(&image.rgba[row + 4 * x0 as usize..row + 4 * x1 as usize]);
    }
    Image { width: x1 - x0, height: y1 - y0, rgba }
}

/// The GPU times of a knob's measured frames, and each frame's plan and picture.
type Driven = (Vec<f64>, Vec<(FramePlan, Image)>);

/// Drives `settings` through the warm-up and the window: the window's GPU times and pictures.
fn drive(
    gpu: &Gpu,
    timer: &FrameTimer,
    renderer: &mut Renderer,
    race: &Race,
    camera: CameraKind,
    settings: &RenderSettings,
    target: &OffscreenTarget,
) -> Result<Driven, String> {
    let (mut times, mut frames) = (Vec::new(), Vec::new());
    for frame in 0..WARM_UP + WINDOW {
        let shot = Shot::new(renderer, race, camera, TIME + frame as f32 * FRAME_SECONDS, settings);
        let timed = timer.time_frame(gpu, renderer, &shot.plan, Some(target.view())).map_err(|e| e.to_string())?;
        if frame >= WARM_UP {
            times.push(timed.gpu_ms);
            frames.push((shot.plan, target.read(gpu).map_err(|e| e.to_string())?));
        }
    }
    Ok((times, frames))
}

#[allow(clippy::too_many_arguments)]
fn table(
    gpu: &Gpu,
    timer: &FrameTimer,
    renderer: &mut Renderer,
    race: &Race,
    target: &OffscreenTarget,
    name: &'static str,
    camera: CameraKind,
    region: Region,
    reference: RenderSettings,
    knobs: Vec<(String, RenderSettings)>,
    progress: &indicatif::ProgressBar,
) -> Result<Vec<Row>, String> {
    progress.set_message(format!("{name} reference"));
    let (_, references) = drive(gpu, timer, renderer, race, camera, &reference, target)?;
    let crops: Vec<Image> = references.iter().map(|(plan, image)| crop(image, region_rect(plan, region))).collect();
    progress.inc(1);
    let mut rows = Vec::new();
    for (knob, settings) in knobs {
        progress.set_message(format!("{name} {knob}"));
        let (times, frames) = drive(gpu, timer, renderer, race, camera, &settings, target)?;
        let flip: f32 = frames
            .iter()
            .zip(&crops)
            .zip(&references)
            .map(|(((_, image), reference), (plan, _))| {
                nvmc_tests::flip(reference, &crop(image, region_rect(plan, region))).0.mean
            })
            .sum::<f32>()
            / WINDOW as f32;
        rows.push(Row { table: name, knob, ms: percentile(&times, 0.5), flip_mean: flip });
        progress.inc(1);
    }
    Ok(rows)
}

pub fn measure(
    gpu: &Gpu,
    timer: &FrameTimer,
    renderer: &mut Renderer,
    race: &Race,
    target: &OffscreenTarget,
) -> Result<Vec<Row>, String> {
    let mirror = |size, interval| MirrorSettings { on: true, size, interval, msaa: 1 };
    let mut mirror_knobs = vec![("off".to_owned(), with(None, None))];
    for size in MIRROR_SIZES {
        for interval in MIRROR_INTERVALS {
            mirror_knobs.push((format!("{size}² every {interval}"), with(Some(mirror(size, interval)), None)));
        }
    }
    mirror_knobs
        .push(("256² every 1, msaa 4".to_owned(), with(Some(MirrorSettings { msaa: 4, ..mirror(256, 1) }), None)));
    let cube = |size, faces_per_frame, content| ReflectionCube { size, faces_per_frame, interval: 1, content };
    let mut cube_knobs = vec![("static".to_owned(), {
        let mut s = with(None, None);
        s.lighting.as_mut().expect("lit").reflections = Reflections::Static;
        s
    })];
    for content in CubeContent::ALL {
        for size in CUBE_SIZES {
            for faces in CUBE_FACES {
                let knob = format!("{size}² {faces}/frame {}", content.name());
                cube_knobs.push((knob, with(None, Some(cube(size, faces, content)))));
            }
        }
    }
    cube_knobs.push((
        "128² 6/frame every 6".to_owned(),
        with(None, Some(ReflectionCube { interval: 6, ..cube(128, 6, CubeContent::Full) })),
    ));
    let progress = indicatif::ProgressBar::new((mirror_knobs.len() + cube_knobs.len() + 2) as u64);
    let mut rows = table(
        gpu,
        timer,
        renderer,
        race,
        target,
        "mirror",
        CameraKind::Driver,
        Region::Mirror,
        with(Some(mirror(1024, 1)), None),
        mirror_knobs,
        &progress,
    )?;
    rows.extend(table(
        gpu,
        timer,
        renderer,
        race,
        target,
        "cube",
        CameraKind::Chase,
        Region::Car,
        with(None, Some(cube(1024, 6, CubeContent::Full))),
        cube_knobs,
        &progress,
    )?);
    progress.finish_and_clear();
    Ok(rows)
}

pub fn print(rows: &[Row]) {
    if rows.is_empty() {
        return;
    }
    println!(
        "\nrender to texture, speed against accuracy: default race, full look, {WIDTH}x{HEIGHT}, the car driving; FLIP over the mirror's glass (driver view) or the car (chase view)"
    );
    println!("{:<8} {:<28} {:>9} {:>10}", "table", "knob", "ms", "FLIP mean");
    for r in rows {
        println!("{:<8} {:<28} {:>9.2} {:>10.4}", r.table, r.knob, r.ms, r.flip_mean);
    }
}

pub fn to_json(rows: &[Row]) -> serde_json::Value {
    serde_json::Value::Array(
        rows.iter()
            .map(|r| serde_json::json!({ "table": r.table, "knob": r.knob, "ms_median": r.ms, "flip_mean": r.flip_mean }))
            .collect(),
    )
}

/// Each table as a scatter plot, milliseconds across and FLIP up, side by side.
pub fn write_plot(rows: &[Row], path: &Path) -> Result<(), String> {
    if rows.is_empty() {
        return Ok(());
    }
    let (panel, h, margin) = (480.0, 440.0, 60.0);
    let mut svg = plot::page(2.0 * panel, h, 10);
    for (index, (table, title, colour)) in [
        ("mirror", "mirror: size × interval (driver view)", "#d62728"),
        ("cube", "dynamic cube: size × faces × content (chase view)", "#1f77b4"),
    ]
    .into_iter()
    .enumerate()
    {
        let left = index as f64 * panel;
        let points: Vec<&Row> = rows.iter().filter(|r| r.table == table).collect();
        let max_ms = points.iter().map(|r| r.ms).fold(0.0, f64::max) * 1.1;
        let max_flip = points.iter().map(|r| r.flip_mean as f64).fold(0.0, f64::max).max(1e-3) * 1.15;
        let x = |ms: f64| left + margin + ms / max_ms * (panel - 1.5 * margin);
        let y = |flip: f64| h - margin - flip / max_flip * (h - 2.0 * margin);
        let _ = writeln!(
            svg,
            r#"<text x="{}" y="20" text-anchor="middle" font-size="12">{title}</text>"#,
            left + panel / 2.0
        );
        plot::axes(&mut svg, left, left + panel, h, margin, "FLIP mean against the reference");
        for i in 0..=4 {
            let (ms, flip) = (max_ms * i as f64 / 4.0, max_flip * i as f64 / 4.0);
            plot::x_tick(&mut svg, x(ms), &format!("{ms:.0}"), h, margin);
            plot::y_tick(&mut svg, y(flip), &format!("{flip:.3}"), left, margin);
        }
        for r in points {
            plot::point(&mut svg, (x(r.ms), y(r.flip_mean as f64)), colour, &r.knob);
        }
    }
    plot::write(svg, path)
}
