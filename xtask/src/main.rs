//! `cargo xtask bench`: milliseconds per frame of the default race at 1280×720 for every camera
//! with MSAA 1 and 4, lit frames (book chapter 6), and the book's chapter-4 race from the chase
//! camera, each beside a depth-only floor of the same geometry measured in the same run; then
//! speed against accuracy of the lighting knobs inside a tunnel at night, each knob's FLIP error
//! against a reference render of the same frame. Writes `target/bench.json`.
//!
//! `cargo xtask car`: regenerates `assets/car.glb`, our own car model (see `car_model`).
//! `cargo xtask textures`: regenerates `assets/textures/`, our own textures (see `textures`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use nvmc_core::offscreen::OffscreenTarget;
use nvmc_core::plan::FramePlan;
use nvmc_core::race_view::{self, Shot};
use nvmc_core::settings::{
    AmbientSource, Look, MirrorSettings, Reflections, ShadowFilter, ShadowFormat, ShadowMode, Shadows, SkySource,
    Texturing,
};
use nvmc_core::timing::FrameTimer;
use nvmc_core::{AreaMode, Gpu, Lighting, RenderSettings, Renderer};
use nvmc_scene::Race;
use nvmc_scene::camera::CameraKind;
use nvmc_scene::lights::TimeOfDay;
use nvmc_scene::material::ShadingModel;
use nvmc_scene::world::{self, CarChoice};

mod accuracy;
mod car_model;
mod filtering;
mod fuzz;
mod plot;
mod render_to_texture;
mod shadow_accuracy;
mod soak;
mod textures;

const WIDTH: u32 = 1280;
const HEIGHT: u32 = 720;
const WARM_UP_FRAMES: usize = 5;
const FRAMES: usize = 120;
/// Seconds of scripted driving before the benchmarked frame.
const TIME: f32 = 3.0;
/// Where the scripted lap of the book's chapter-4 race at dusk is slowest to draw.
const LAP_SLOWEST_SECONDS: f32 = 22.85;

struct Case {
    name: String,
    race: &'static str,
    camera: CameraKind,
    msaa: u32,
    /// The book's wireframe overlay (§2.5.3): a quality knob with its own cost.
    edges: bool,
    /// None: the chapters 2–5 look.
    lighting: Option<Lighting>,
    /// None: material colours (book chapter 7's textures otherwise).
    texturing: Option<Texturing>,
    /// Seconds of scripted driving before the benchmarked frame.
    time: f32,
    /// Bake the analytic sky's cube in every frame, as if the sun moved each time (otherwise
    /// the first frame bakes it and the timed ones only read it).
    bake_every_frame: bool,
    /// The same frame with this lighting and texturing instead, timed frame by frame alongside
    /// the case's, as the floor is: the knob's cost as a ratio free of the machine's drift
    /// between cases.
    baseline: Option<Baseline>,
}

#[derive(Clone, Copy)]
struct Baseline {
    lighting: Option<Lighting>,
    texturing: Option<Texturing>,
}

/// Dusk: the sun is still up and the lamps and headlights are on, so a frame has every kind of
/// light (the book's Phong client evaluates them all).
const ALL_LIGHTS: TimeOfDay = TimeOfDay::DUSK;

fn lit(model: ShadingModel, time_of_day: TimeOfDay, area: AreaMode) -> Option<Lighting> {
    let mut lighting = Lighting { model, area, ..Lighting::default() };
    lighting.lights.time_of_day = time_of_day;
    Some(lighting)
}

/// The lit frame's own cost, every light out of reach: linear HDR, tone mapping, normals.
/// A look's lighting at dusk, when every light is on.
fn at_dusk(look: Look) -> Option<Lighting> {
    look.lighting().map(|mut lighting| {
        lighting.lights.time_of_day = ALL_LIGHTS;
        lighting
    })
}

fn unlit() -> Option<Lighting> {
    let mut unlit = lit(ShadingModel::Phong, TimeOfDay::NIGHT, AreaMode::Book);
    if let Some(lighting) = unlit.as_mut() {
        let lights = &mut lighting.lights;
        (lights.lamp_range, lights.area_range, lights.headlights) = (0.0, 0.0, false);
    }
    unlit
}

struct Measured {
    case: Case,
    median: f64,
    p95: f64,
    floor_median: f64,
    /// Encoding, submission and the wait for the GPU: what the book client's frame time counts.
    wall_median: f64,
    /// Each pass's median GPU time, by name.
    passes: Vec<(&'static str, f64)>,
    /// The median of the case's `baseline` frames.
    baseline_median: Option<f64>,
}

/// A goal from the project's issue: a case's median against a limit.
struct Goal {
    description: &'static str,
    case: &'static str,
    limit: Limit,
}

enum Limit {
    TimesFloor(f64),
    Milliseconds(f64),
    /// Within this factor of another case's median.
    TimesCase(f64, &'static str),
    /// Within this factor of the case's own baseline, timed alongside it.
    TimesBaseline(f64),
}

const GOALS: &[Goal] = &[
    Goal {
        description: "chase, MSAA 1, within 1.5x its depth-only floor",
        case: "default/chase/msaa1",
        limit: Limit::TimesFloor(1.5),
    },
    Goal {
        description: "book chapter-4 race, chase, at most 7 ms (book client: 20 ms)",
        case: "book-chapter4/chase/book-4.1",
        limit: Limit::Milliseconds(7.0),
    },
    Goal {
        description: "every light, Phong, within 2x the flat-shaded frame",
        case: "default/chase/phong/all-lights",
        limit: Limit::TimesCase(2.0, "default/chase/msaa1"),
    },
    Goal {
        description: "book chapter-4 race, Phong, every light, book area lights, at most 25 ms (book client: 196 ms)",
        case: "book-chapter4/chase/book-6.3",
        limit: Limit::Milliseconds(25.0),
    },
    Goal {
        description: "book chapter-4 race, the chapter-7 client's textured frame, at most 6 ms (book client: 36 ms)",
        case: "book-chapter4/chase/book-7.0",
        limit: Limit::Milliseconds(6.0),
    },
    Goal {
        description: "textured and unlit within 1.3x the flat frame without edges",
        case: "book-chapter4/chase/unlit/textured",
        limit: Limit::TimesBaseline(1.3),
    },
    Goal {
        description: "textured Phong within 1.25x untextured Phong",
        case: "book-chapter4/chase/book-6.3/textured",
        limit: Limit::TimesBaseline(1.25),
    },
    Goal {
        description: "trilinear with anisotropy 8 within 1.15x trilinear",
        case: "book-chapter4/chase/book-7.0/aniso8",
        limit: Limit::TimesBaseline(1.15),
    },
    Goal {
        description: "book chapter-4 race, Phong, every light, exact area lights, at most 65 ms",
        case: "book-chapter4/chase/phong/exact-area",
        limit: Limit::Milliseconds(65.0),
    },
    Goal {
        description: "the chapter-7/4 client's frame (skybox, six 512² faces a frame), at most 28 ms (book client: 85 ms)",
        case: "book-chapter4/chase/book-7.4",
        limit: Limit::Milliseconds(28.0),
    },
    Goal {
        description: "dynamic reflections, one face a frame, within 1.3x the frame without reflections",
        case: "book-chapter4/chase/full/reflections-dynamic",
        limit: Limit::TimesBaseline(1.3),
    },
    Goal {
        description: "the chapter-8/1 client's frame (a 4096² sun map and six 512² faces a frame), at most 45 ms (book client: 132 ms)",
        case: "book-chapter4/chase/book-8.1",
        limit: Limit::Milliseconds(45.0),
    },
    Goal {
        description: "our default sun shadows within 1.4x the frame without shadows",
        case: "book-chapter4/chase/full/shadows-maps",
        limit: Limit::TimesBaseline(1.4),
    },
    Goal {
        description: "the rear-view mirror at 256², within 1.25x the driver's view without it",
        case: "book-chapter4/driver/full/mirror-256",
        limit: Limit::TimesBaseline(1.25),
    },
];

#[derive(Parser)]
#[command(name = "xtask", bin_name = "cargo xtask", about = "Project tasks")]
enum Task {
    /// Milliseconds per frame of every case, then speed against accuracy; writes target/bench.json
    Bench {
        /// Only the cases whose name contains it (or one of its `|`-separated parts; a part ending
        /// in `$` matches the end of a name); "accuracy" runs
        /// only the lighting accuracy table,
        /// "filtering" only the texture filtering table (and its plot, docs/bench/texture-filtering.svg),
        /// "render-to-texture" only the mirror and cube tables (docs/bench/render-to-texture.svg),
        /// "shadow-accuracy" only the shadow table against shadow volumes (docs/bench/shadows.svg)
        filter: Option<String>,
    },
    /// Regenerates assets/car.glb, our own car model
    Car,
    /// Regenerates assets/textures/, our own tiling textures and normal maps
    Textures,
    /// Runs nvmc play --frames FRAMES --drive scripted under Xvfb and reports resident memory and
    /// frame time by tenth of the run (target/soak.csv, docs/soak.svg)
    Soak {
        #[arg(default_value_t = 10_000)]
        frames: u64,
    },
    /// Runs every libFuzzer target of fuzz/ for SECONDS each (nightly toolchain; installs
    /// cargo-fuzz when missing); writes target/fuzz.json
    Fuzz {
        seconds: u32,
        /// Stop each target after this many executions instead, if it gets there first
        #[arg(long)]
        runs: Option<u64>,
    },
}

fn main() -> ExitCode {
    let outcome = match Task::parse() {
        Task::Bench { filter } => bench(filter.as_deref()),
        Task::Car => car_model::write(&car_model::asset_path()).map(|summary| println!("{summary}")),
        Task::Textures => textures::write(&textures::folder()).map(|summary| println!("{summary}")),
        Task::Fuzz { seconds, runs } => fuzz::run(seconds, runs),
        Task::Soak { frames } => soak::run(frames),
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("xtask/ is inside the workspace").to_path_buf()
}

/// `filter`: only the cases whose name contains it or one of its `|`-separated parts, and the
/// accuracy tables only if it is
/// "accuracy" (lighting) or "filtering" (textures); everything without it.
fn bench(filter: Option<&str>) -> Result<(), String> {
    let book_race = workspace_root().join("../shared/nvmc-book/race-chapter4.js");
    let book = if book_race.is_file() {
        Some(nvmc_scene::format::load_race(&book_race).map_err(|e| e.to_string())?)
    } else {
        println!("note: {} is absent; skipping the book's chapter-4 case", book_race.display());
        None
    };
    let default = nvmc_scene::format::default_race();
    let mut cases = Vec::new();
    for camera in CameraKind::ALL {
        for msaa in [1, 4] {
            let name = format!("default/{}/msaa{msaa}", format!("{camera:?}").to_lowercase());
            let texturing = None;
            cases.push(Case {
                name,
                race: "default",
                camera,
                msaa,
                edges: true,
                lighting: None,
                texturing,
                time: TIME,
                bake_every_frame: false,
                baseline: None,
            });
        }
    }
    let chase = |name: &str, race: &'static str, edges, lighting| Case {
        name: name.into(),
        race,
        camera: CameraKind::Chase,
        msaa: 1,
        edges,
        lighting,
        texturing: None,
        time: TIME,
        bake_every_frame: false,
        baseline: None,
    };
    let textured = |case: Case, texturing: Option<Texturing>| Case { texturing, ..case };
    cases.push(chase("default/chase/msaa1/no-edges", "default", false, None));
    cases.push(chase(
        "default/chase/phong/all-lights",
        "default",
        false,
        lit(ShadingModel::Phong, ALL_LIGHTS, AreaMode::Book),
    ));
    cases.push(chase(
        "default/chase/phong/night",
        "default",
        false,
        lit(ShadingModel::Phong, TimeOfDay::NIGHT, AreaMode::Book),
    ));
    cases.push(chase("default/chase/phong/unlit", "default", false, unlit()));
    // Four samples keep the HDR image: the lit pass and the tone-mapping pass, timed apart.
    cases.push(Case {
        msaa: 4,
        ..chase(
            "default/chase/phong/all-lights/msaa4",
            "default",
            false,
            lit(ShadingModel::Phong, ALL_LIGHTS, AreaMode::Book),
        )
    });
    if book.is_some() {
        // The peer cases carry the look of the book client they are compared with (peers.md).
        cases.push(chase("book-chapter4/chase/book-4.1", "book-chapter4", true, Look::Book4_1.lighting()));
        cases.push(chase("book-chapter4/chase/book-6.3", "book-chapter4", false, at_dusk(Look::Book6_3)));
        let exact = lit(ShadingModel::Phong, ALL_LIGHTS, AreaMode::Exact);
        cases.push(chase("book-chapter4/chase/phong/exact-area", "book-chapter4", false, exact));
        // Everything nvmc draws, as `nvmc play` starts: the frame-time lap's look.
        let full = chase("book-chapter4/chase/full", "book-chapter4", false, at_dusk(Look::Full));
        cases.push(textured(full, Look::Full.texturing()));
        // The sky (book §7.7.3): the full frame without it, with the sky's ambient light, and
        // baking its cube every frame.
        let with = |sky, ambient| at_dusk(Look::Full).map(|l| Lighting { sky, ambient, ..l });
        let sky_off = chase(
            "book-chapter4/chase/full/sky-off",
            "book-chapter4",
            false,
            with(SkySource::Off, AmbientSource::Constant),
        );
        cases.push(textured(sky_off, Look::Full.texturing()));
        let sky_ambient = chase(
            "book-chapter4/chase/full/sky-ambient",
            "book-chapter4",
            false,
            with(SkySource::Analytic, AmbientSource::Sky),
        );
        cases.push(textured(sky_ambient, Look::Full.texturing()));
        let baking = chase("book-chapter4/chase/full/sky-bake", "book-chapter4", false, at_dusk(Look::Full));
        cases.push(Case { bake_every_frame: true, ..textured(baking, Look::Full.texturing()) });
        // Car reflections (book §7.7.4): the sky's cube, and the cube rendered around the car at
        // the default size and one face a frame.
        let reflecting = |reflections| at_dusk(Look::Full).map(|l| Lighting { reflections, ..l });
        for (name, reflections) in [("static", Reflections::Static), ("dynamic", Reflections::Dynamic)] {
            let case = chase(
                &format!("book-chapter4/chase/full/reflections-{name}"),
                "book-chapter4",
                false,
                reflecting(reflections),
            );
            let off = Baseline { lighting: reflecting(Reflections::Off), texturing: Look::Full.texturing() };
            cases.push(Case { baseline: Some(off), ..textured(case, Look::Full.texturing()) });
        }
        // The headlights' projected pattern (book §7.7.5), at dusk when they are on.
        let patterned = at_dusk(Look::Full).map(|l| Lighting { headlight_pattern: true, ..l });
        let case = chase("book-chapter4/chase/full/headlight-pattern", "book-chapter4", false, patterned);
        cases.push(textured(case, Look::Full.texturing()));
        // The rear-view mirror (book §7.6) at its default 256², against the driver's view without.
        let mirror = |on| at_dusk(Look::Full).map(|l| Lighting { mirror: MirrorSettings { on, ..l.mirror }, ..l });
        for (name, on) in [("mirror-off", false), ("mirror-256", true)] {
            let case = chase(&format!("book-chapter4/driver/full/{name}"), "book-chapter4", false, mirror(on));
            let off = on.then(|| Baseline { lighting: mirror(false), texturing: Look::Full.texturing() });
            cases.push(textured(Case { camera: CameraKind::Driver, baseline: off, ..case }, Look::Full.texturing()));
        }
        // The sun's shadows (book chapter 8): the full frame without them, and each knob's cost.
        let shadowing = |shadows: Shadows| at_dusk(Look::Full).map(|l| Lighting { shadows, ..l });
        let maps = Shadows::maps();
        for (name, shadows) in [
            ("shadows-off", Shadows::of(ShadowMode::Off)),
            ("shadows-maps", maps),
            ("shadows-book", Shadows::book()),
            ("shadows-1024", Shadows { size: 1024, ..maps }),
            ("shadows-4096", Shadows { size: 4096, ..maps }),
            ("shadows-1-cascade", Shadows { cascades: 1, ..maps }),
            ("shadows-4-cascades", Shadows { cascades: 4, ..maps }),
            ("shadows-pcf3", Shadows { filter: ShadowFilter::Pcf3, ..maps }),
            ("shadows-pcf5", Shadows { filter: ShadowFilter::Pcf5, ..maps }),
            ("shadows-poisson", Shadows { filter: ShadowFilter::Poisson, ..maps }),
            ("shadows-pcss", Shadows { filter: ShadowFilter::Pcss, ..maps }),
            ("shadows-rgba8", Shadows { format: ShadowFormat::Rgba8, ..maps }),
            ("shadows-volumes", Shadows::of(ShadowMode::Volumes)),
            ("shadows-maps-no-headlights", Shadows { headlights: false, ..maps }),
            ("shadows-maps-lamps-1", Shadows { lamps: 1, ..maps }),
            ("shadows-maps-lamps-4", Shadows { lamps: 4, ..maps }),
        ] {
            let case = chase(&format!("book-chapter4/chase/full/{name}"), "book-chapter4", false, shadowing(shadows));
            let baseline = (shadows.mode != ShadowMode::Off).then(|| Baseline {
                lighting: shadowing(Shadows::of(ShadowMode::Off)),
                texturing: Look::Full.texturing(),
            });
            cases.push(Case { baseline, ..textured(case, Look::Full.texturing()) });
        }
        // The book's chapter-8/1 client: the chapter-7/4 frame with a 4096² sun map every frame.
        let book_8_1 = chase("book-chapter4/chase/book-8.1", "book-chapter4", false, Look::Book8_1.lighting());
        cases.push(textured(book_8_1, Look::Book8_1.texturing()));
        // The book's chapter-7/4 client: textures, the skybox, a cube of six 512² faces every frame.
        let book_7_4 = chase("book-chapter4/chase/book-7.4", "book-chapter4", false, Look::Book7_4.lighting());
        cases.push(textured(book_7_4, Look::Book7_4.texturing()));
        // Textures (book chapter 7): the book's chapter-7 client, and each texture knob's cost.
        let book_7 = chase("book-chapter4/chase/book-7.0", "book-chapter4", false, Look::Book7_0.lighting());
        cases.push(textured(book_7, Look::Book7_0.texturing()));
        // Each texture goal's case is timed against the frame it is compared with.
        let anisotropic = Look::Book7_0.texturing().map(|t| Texturing { anisotropy: 8, ..t });
        let book_7_aniso =
            chase("book-chapter4/chase/book-7.0/aniso8", "book-chapter4", false, Look::Book7_0.lighting());
        let trilinear = Baseline { lighting: Look::Book7_0.lighting(), texturing: Look::Book7_0.texturing() };
        cases.push(Case { baseline: Some(trilinear), ..textured(book_7_aniso, anisotropic) });
        cases.push(chase("book-chapter4/chase/book-4.1/no-edges", "book-chapter4", false, Look::Book4_1.lighting()));
        let unlit_model = lit(ShadingModel::Unlit, TimeOfDay::NOON, AreaMode::Book);
        // The same lit draws without textures: what sampling costs, apart from the draws.
        cases.push(chase("book-chapter4/chase/unlit/untextured", "book-chapter4", false, unlit_model));
        let every_surface = Some(Texturing::default());
        let flat = Baseline { lighting: Look::Book4_1.lighting(), texturing: None };
        cases.push(Case {
            baseline: Some(flat),
            ..textured(chase("book-chapter4/chase/unlit/textured", "book-chapter4", false, unlit_model), every_surface)
        });
        let phong_textured =
            chase("book-chapter4/chase/book-6.3/textured", "book-chapter4", false, at_dusk(Look::Book6_3));
        let phong = Baseline { lighting: at_dusk(Look::Book6_3), texturing: None };
        cases.push(Case { baseline: Some(phong), ..textured(phong_textured, every_surface) });
        cases.push(chase("book-chapter4/chase/phong/unlit", "book-chapter4", false, unlit()));
        // The lap's slowest stretch (see the README's frame-time lap): inside the second tunnel,
        // its area lights exact under GGX.
        let full = at_dusk(Look::Full);
        cases.push(Case {
            time: LAP_SLOWEST_SECONDS,
            texturing: Look::Full.texturing(),
            ..chase("book-chapter4/tunnel/full", "book-chapter4", false, full)
        });
    }

    cases.retain(|case| filter.is_none_or(|f| case_matches(&case.name, f)));
    let car = world::car_choice_drawables(&CarChoice::Default).map_err(|e| e.to_string())?;
    let gpu = Gpu::headless().map_err(|e| e.to_string())?;
    let timer = FrameTimer::new(&gpu);
    let target = OffscreenTarget::new(&gpu, WIDTH, HEIGHT);
    let mut renderers: Vec<(&str, &Race, Renderer)> =
        vec![("default", &default, race_view::renderer_for(&gpu, &default, &car))];
    if let Some(book) = &book {
        renderers.push(("book-chapter4", book, race_view::renderer_for(&gpu, book, &car)));
    }
    println!("adapter: {}, timer: {}", gpu.adapter_name(), timer.clock().name());
    let progress = ProgressBar::new(cases.len() as u64);
    progress.set_style(ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}").expect("valid template"));
    let mut results = Vec::new();
    for case in cases {
        progress.set_message(case.name.clone());
        let (_, race, renderer) =
            renderers.iter_mut().find(|(name, _, _)| *name == case.race).expect("renderer per race");
        let settings = RenderSettings {
            width: WIDTH,
            height: HEIGHT,
            msaa: case.msaa,
            edges: case.edges,
            lighting: case.lighting,
            texturing: case.texturing,
            ..RenderSettings::default()
        };
        if case.bake_every_frame {
            renderer.forget_baked_sky();
        }
        let mut shot = Shot::new(renderer, race, case.camera, case.time, &settings);
        let fills_kept = |plan: &FramePlan| {
            let lighting = plan.lighting.as_ref();
            let bakes = lighting.and_then(|l| l.sky).is_some_and(|s| s.bakes);
            let reflection = lighting.and_then(|l| l.reflection.as_ref());
            let fills = reflection.is_some_and(|r| r.faces.len() == 6);
            (bakes && !case.bake_every_frame) || fills
        };
        if fills_kept(&shot.plan) {
            // The sky is baked once, as the sun stands still, and a new reflection cube is
            // rendered whole once; the timed frames only read the one and go round the other.
            timer.time_frame(&gpu, renderer, &shot.plan, Some(target.view())).map_err(|e| e.to_string())?;
            shot = Shot::new(renderer, race, case.camera, case.time, &settings);
        }
        // A round robin renders other faces each frame, and a mirror or cube with an interval
        // renders only some frames: each frame is planned anew from what is kept.
        let replans = case.bake_every_frame
            || shot
                .plan
                .lighting
                .as_ref()
                .is_some_and(|l| l.reflection.is_some() || l.mirror.is_some() || l.shadow.is_some());
        let floor_plan =
            FramePlan::depth_only(&renderer.scene(), case.camera, &shot.view, &settings, renderer.capabilities());
        // Floor and frame alternate frame by frame, so drifting machine load (large on a shared
        // 2-core VM) hits both alike and their ratio stays meaningful.
        let (mut floor, mut frames, mut walls, mut baselines) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let baseline_settings =
            case.baseline.map(|b| RenderSettings { lighting: b.lighting, texturing: b.texturing, ..settings });
        let mut passes: Vec<(&'static str, Vec<f64>)> = Vec::new();
        for frame in 0..WARM_UP_FRAMES + FRAMES {
            let floor_time = timer.time_frame(&gpu, renderer, &floor_plan, None).map_err(|e| e.to_string())?;
            if let Some(baseline) = &baseline_settings {
                let plan = Shot::new(renderer, race, case.camera, case.time, baseline).plan;
                let time = timer.time_frame(&gpu, renderer, &plan, Some(target.view())).map_err(|e| e.to_string())?;
                if frame >= WARM_UP_FRAMES {
                    baselines.push(time.gpu_ms);
                }
            }
            if replans {
                if case.bake_every_frame {
                    renderer.forget_baked_sky();
                }
                shot = Shot::new(renderer, race, case.camera, case.time, &settings);
            }
            let frame_time =
                timer.time_frame(&gpu, renderer, &shot.plan, Some(target.view())).map_err(|e| e.to_string())?;
            if frame >= WARM_UP_FRAMES {
                floor.push(floor_time.gpu_ms);
                frames.push(frame_time.gpu_ms);
                walls.push(frame_time.wall_ms);
                // By name: a replanned frame may leave out passes (kept shadow cascades) or repeat
                // one (cube faces), whose times add up.
                let mut by_name: Vec<(&'static str, f64)> = Vec::new();
                for &(name, ms) in &frame_time.passes {
                    match by_name.iter_mut().find(|(n, _)| *n == name) {
                        Some((_, sum)) => *sum += ms,
                        None => by_name.push((name, ms)),
                    }
                }
                for (name, ms) in by_name {
                    match passes.iter_mut().find(|(n, _)| *n == name) {
                        Some((_, times)) => times.push(ms),
                        None => passes.push((name, vec![ms])),
                    }
                }
            }
        }
        results.push(Measured {
            case,
            median: percentile(&frames, 0.5),
            p95: percentile(&frames, 0.95),
            floor_median: percentile(&floor, 0.5),
            wall_median: percentile(&walls, 0.5),
            baseline_median: (!baselines.is_empty()).then(|| percentile(&baselines, 0.5)),
            passes: passes
                .into_iter()
                .filter(|(_, times)| !times.is_empty())
                .map(|(name, times)| (name, percentile(&times, 0.5)))
                .collect(),
        });
        progress.inc(1);
    }
    progress.finish_and_clear();
    let (_, race, renderer) = renderers.iter_mut().find(|(name, _, _)| *name == "default").expect("default race");
    let accuracy = match filter {
        None | Some("accuracy") => accuracy::measure(&gpu, &timer, renderer, race, &target)?,
        Some(_) => Vec::new(),
    };
    let filtering = match filter {
        None | Some("filtering") => filtering::measure(&gpu, &timer, renderer, race, &target)?,
        Some(_) => Vec::new(),
    };
    filtering::write_plot(&filtering, &workspace_root().join("docs/bench/texture-filtering.svg"))?;
    let render_to_texture = match filter {
        None | Some("render-to-texture") => render_to_texture::measure(&gpu, &timer, renderer, race, &target)?,
        Some(_) => Vec::new(),
    };
    render_to_texture::write_plot(&render_to_texture, &workspace_root().join("docs/bench/render-to-texture.svg"))?;
    let shadow_accuracy = match filter {
        None | Some("shadow-accuracy") => shadow_accuracy::measure(&gpu, &timer, renderer, race, &target)?,
        Some(_) => Vec::new(),
    };
    shadow_accuracy::write_plot(&shadow_accuracy, &workspace_root().join("docs/bench/shadows.svg"))?;
    // The slowest pipeline to create, per race: what a frame would wait for without background
    // compiles, and what the unroll limit of the light calls bounds.
    let slowest: Vec<(String, String, f64)> = renderers
        .iter()
        .filter_map(|(name, _, renderer)| {
            let (pipeline, took) = renderer.slowest_compile()?;
            Some((name.to_string(), pipeline.to_string(), took.as_secs_f64() * 1000.0))
        })
        .collect();
    let tables = Tables { accuracy, filtering, render_to_texture, shadow_accuracy };
    report(&gpu, &timer, &results, &tables, &slowest)
}

/// Whether a case named `name` is among those `filter` picks: it contains one of the filter's
/// `|`-separated parts, or ends with one written with a trailing `$` ("full/shadows-maps$"
/// that case alone).
fn case_matches(name: &str, filter: &str) -> bool {
    filter.split('|').any(|part| match part.strip_suffix('$') {
        Some(end) => name.ends_with(end),
        None => name.contains(part),
    })
}

/// The median GPU time of `frames` frames of `plan` drawn into `target`.
fn median_gpu_ms(
    gpu: &Gpu,
    timer: &FrameTimer,
    renderer: &mut Renderer,
    plan: &FramePlan,
    target: &OffscreenTarget,
    frames: usize,
) -> Result<f64, String> {
    let mut times = Vec::with_capacity(frames);
    for _ in 0..frames {
        times.push(timer.time_frame(gpu, renderer, plan, Some(target.view())).map_err(|e| e.to_string())?.gpu_ms);
    }
    Ok(percentile(&times, 0.5))
}

fn percentile(values: &[f64], p: f64) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// The speed-against-accuracy tables of one run.
struct Tables {
    accuracy: Vec<accuracy::Row>,
    filtering: Vec<filtering::Row>,
    render_to_texture: Vec<render_to_texture::Row>,
    shadow_accuracy: Vec<shadow_accuracy::Row>,
}

fn report(
    gpu: &Gpu,
    timer: &FrameTimer,
    results: &[Measured],
    tables: &Tables,
    slowest: &[(String, String, f64)],
) -> Result<(), String> {
    let Tables { accuracy, filtering, render_to_texture, shadow_accuracy } = tables;
    println!(
        "{:<36} {:>10} {:>10} {:>10} {:>8} {:>10} {:>9}  per pass (ms)",
        "case", "median ms", "p95 ms", "floor ms", "ratio", "wall ms", "vs base"
    );
    for r in results {
        let passes: Vec<String> = r.passes.iter().map(|(name, ms)| format!("{name} {ms:.2}")).collect();
        let base = r.baseline_median.map_or(String::new(), |b| format!("{:.2}x", r.median / b));
        println!(
            "{:<36} {:>10.2} {:>10.2} {:>10.2} {:>7.2}x {:>10.2} {:>9}  {}",
            r.case.name,
            r.median,
            r.p95,
            r.floor_median,
            r.median / r.floor_median,
            r.wall_median,
            base,
            passes.join(", ")
        );
    }
    for (race, pipeline, ms) in slowest {
        println!("slowest pipeline to create on {race}: {ms:.0} ms, {pipeline}");
    }
    let mut goals = Vec::new();
    for goal in GOALS {
        let Some(r) = results.iter().find(|r| r.case.name == goal.case) else { continue };
        let (met, measured) = match goal.limit {
            Limit::TimesFloor(k) => {
                (r.median <= k * r.floor_median, format!("{:.2}x floor", r.median / r.floor_median))
            }
            Limit::Milliseconds(ms) => (r.median <= ms, format!("{:.2} ms", r.median)),
            Limit::TimesCase(k, other) => {
                let Some(base) = results.iter().find(|b| b.case.name == other) else { continue };
                (r.median <= k * base.median, format!("{:.2}x {other}", r.median / base.median))
            }
            Limit::TimesBaseline(k) => {
                let Some(base) = r.baseline_median else { continue };
                (r.median <= k * base, format!("{:.2}x its baseline, {base:.2} ms", r.median / base))
            }
        };
        println!("goal {}: {} ({measured})", goal.description, if met { "met" } else { "NOT met" });
        goals
            .push(serde_json::json!({ "goal": goal.description, "case": goal.case, "met": met, "measured": measured }));
    }
    let json = serde_json::json!({
        "adapter": gpu.adapter_name(),
        "timer": timer.clock().name(),
        "cases": results.iter().map(|r| serde_json::json!({
            "name": r.case.name,
            "size": [WIDTH, HEIGHT],
            "frames": FRAMES,
            "ms_median": r.median,
            "ms_p95": r.p95,
            "floor_ms_median": r.floor_median,
            "ratio_to_floor": r.median / r.floor_median,
            "wall_ms_median": r.wall_median,
            "baseline_ms_median": r.baseline_median,
            "passes": r.passes.iter().map(|(name, ms)| serde_json::json!({ "pass": name, "ms_median": ms })).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "goals": goals,
        "speed_against_accuracy": accuracy::to_json(accuracy),
        "texture_filtering": filtering::to_json(filtering),
        "render_to_texture": render_to_texture::to_json(render_to_texture),
        "shadow_accuracy": shadow_accuracy::to_json(shadow_accuracy),
        "slowest_pipelines": slowest.iter().map(|(race, pipeline, ms)| serde_json::json!({
            "race": race, "pipeline": pipeline, "ms": ms,
        })).collect::<Vec<_>>(),
    });
    accuracy::print(accuracy);
    filtering::print(filtering);
    render_to_texture::print(render_to_texture);
    shadow_accuracy::print(shadow_accuracy);
    let path = workspace_root().join("target/bench.json");
    std::fs::create_dir_all(path.parent().expect("target/ has a parent")).map_err(|e| e.to_string())?;
    std::fs::write(&path, serde_json::to_string_pretty(&json).expect("JSON of plain values"))
        .map_err(|e| format!("{}: {e}", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::case_matches;

    #[test]
    fn a_filter_part_matches_within_a_name_or_at_its_end() {
        let maps = "book-chapter4/chase/full/shadows-maps";
        let lamps = "book-chapter4/chase/full/shadows-maps-lamps-1";
        assert!(case_matches(maps, "shadows-maps") && case_matches(lamps, "shadows-maps"));
        assert!(case_matches(maps, "full/shadows-maps$") && !case_matches(lamps, "full/shadows-maps$"));
        assert!(case_matches(lamps, "book-8.1|lamps-1$") && !case_matches(maps, "book-8.1|lamps$"));
    }
}
