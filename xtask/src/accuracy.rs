//! Speed against accuracy of the lighting knobs (book chapter 6), from one run: inside the
//! default race's tunnel at night, where the area lights dominate, each knob's milliseconds per
//! frame and its FLIP error against a reference render of the same frame: per-fragment shading
//! and area lights integrated with `REFERENCE_SAMPLES`² samples weighted by both cosines.

use nvmc_core::offscreen::{Image, OffscreenTarget};
use nvmc_core::race_view::Shot;
use nvmc_core::timing::FrameTimer;
use nvmc_core::{AreaMode, Gpu, Lighting, RenderSettings, Renderer};
use nvmc_scene::Race;
use nvmc_scene::camera::CameraKind;
use nvmc_scene::lights::TimeOfDay;
use nvmc_scene::material::ShadingModel;

use crate::{HEIGHT, WIDTH, median_gpu_ms};

/// Samples per side of the reference's area-light grid. 16² per light per fragment already
/// agrees with the exact integral within a few tenths of a percent for Lambert (tests/brdf.rs).
const REFERENCE_SAMPLES: u32 = 16;
const FRAMES: usize = 20;

pub struct Row {
    pub model: ShadingModel,
    /// `gouraud` is measured against the per-fragment Phong reference.
    pub area: AreaMode,
    pub reference: String,
    pub ms: f64,
    pub flip_mean: f32,
    pub flip_max: f32,
}

fn settings(model: ShadingModel, area: AreaMode) -> RenderSettings {
    let mut lighting = Lighting { model, area, ..Lighting::default() };
    lighting.lights.time_of_day = TimeOfDay::NIGHT;
    RenderSettings { width: WIDTH, height: HEIGHT, edges: false, lighting: Some(lighting), ..RenderSettings::default() }
}

pub fn measure(
    gpu: &Gpu,
    timer: &FrameTimer,
    renderer: &mut Renderer,
    race: &Race,
    target: &OffscreenTarget,
) -> Result<Vec<Row>, String> {
    let seconds = nvmc_scene::sim::scripted_seconds_in_tunnel(race, 120)
        .ok_or("the default race's scripted drive never enters a tunnel")?;
    let shot = |renderer: &Renderer, model, area| {
        Shot::new(renderer, race, CameraKind::Chase, seconds as f32, &settings(model, area))
    };
    let image = |renderer: &mut Renderer, shot: &Shot| -> Result<Image, String> {
        shot.render(gpu, renderer).map_err(|e| e.to_string())
    };
    let mut cases: Vec<(ShadingModel, AreaMode, ShadingModel)> = vec![
        (ShadingModel::Gouraud, AreaMode::Book, ShadingModel::Phong),
        (ShadingModel::Gouraud, AreaMode::Exact, ShadingModel::Phong),
    ];
    // Unlit draws evaluate no light: no area-light knob to trade.
    for model in ShadingModel::ALL.into_iter().filter(|&m| !matches!(m, ShadingModel::Gouraud | ShadingModel::Unlit)) {
        cases.extend([
            (model, AreaMode::Book, model),
            (model, AreaMode::Reference(4), model),
            (model, AreaMode::Exact, model),
        ]);
    }
    let progress = indicatif::ProgressBar::new(cases.len() as u64);
    let mut references: Vec<(ShadingModel, Image)> = Vec::new();
    let mut rows = Vec::new();
    for (model, area, reference_model) in cases {
        progress.set_message(format!("{model} {}", area.name()));
        if !references.iter().any(|(m, _)| *m == reference_model) {
            let reference = shot(renderer, reference_model, AreaMode::Reference(REFERENCE_SAMPLES));
            references.push((reference_model, image(renderer, &reference)?));
        }
        let reference = &references.iter().find(|(m, _)| *m == reference_model).expect("rendered above").1;
        let case = shot(renderer, model, area);
        let picture = image(renderer, &case)?;
        let (stats, _) = nvmc_tests::flip(reference, &picture);
        let ms = median_gpu_ms(gpu, timer, renderer, &case.plan, target, FRAMES)?;
        rows.push(Row {
            model,
            area,
            reference: format!("{reference_model} with {}", AreaMode::Reference(REFERENCE_SAMPLES).name()),
            ms,
            flip_mean: stats.mean,
            flip_max: stats.max,
        });
        progress.inc(1);
    }
    progress.finish_and_clear();
    Ok(rows)
}

pub fn print(rows: &[Row]) {
    if rows.is_empty() {
        return;
    }
    println!("\nspeed against accuracy: chase camera in the default race's tunnel at 23:00, {WIDTH}x{HEIGHT}");
    println!("{:<14} {:<16} {:>9} {:>10} {:>9}  reference", "shading", "area lights", "ms", "FLIP mean", "FLIP max");
    for r in rows {
        println!(
            "{:<14} {:<16} {:>9.2} {:>10.4} {:>9.3}  {}",
            r.model.name(),
            r.area.name(),
            r.ms,
            r.flip_mean,
            r.flip_max,
            r.reference
        );
    }
}

pub fn to_json(rows: &[Row]) -> serde_json::Value {
    serde_json::Value::Array(
        rows.iter()
            .map(|r| {
                serde_json::json!({
                    "shading": r.model.name(),
                    "area_lights": r.area.name(),
                    "ms_median": r.ms,
                    "flip_mean": r.flip_mean,
                    "flip_max": r.flip_max,
                    "reference": r.reference,
                })
            })
            .collect(),
    )
}
