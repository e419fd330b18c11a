//! Golden images of every camera on our default race and on the book's chapter-4 race, compared
//! with FLIP; determinism; and renders at numerical extremes.
//!
//! Update the references with `NVMC_UPDATE_GOLDEN=1 cargo test --release -p nvmc-tests --test golden`.

use nvmc_core::offscreen::{self, Image};
use nvmc_core::race_view::{self, Shot};
use nvmc_core::{Gpu, RenderSettings, Renderer};
use nvmc_scene::Race;
use nvmc_scene::camera::{CameraKind, Projection};
use nvmc_tests::{Tolerance, assert_golden, book_races_dir};

const WIDTH: u32 = 480;
const HEIGHT: u32 = 270;
/// Seconds of scripted driving before the shot: the car is well under way.
const TIME: f32 = 3.0;
/// lavapipe is deterministic; the margins absorb rasteriser changes across Mesa versions. Edges
/// are one-pixel lines, the first pixels to move, so views full of small far-away edges (the top
/// view, the book's dense tunnels) get a little more room than close views of big faces.
const CLOSE_VIEW: Tolerance = Tolerance { mean: 0.01, visible_share: 0.005 };
const BUSY_VIEW: Tolerance = Tolerance { mean: 0.015, visible_share: 0.01 };
/// Multisampled edges blend into their neighbours, so a moved line changes less per pixel.
const MULTISAMPLED: Tolerance = Tolerance { mean: 0.008, visible_share: 0.004 };

fn tolerance(camera: CameraKind) -> Tolerance {
    match camera {
        CameraKind::Top | CameraKind::Observer | CameraKind::Photographer => BUSY_VIEW,
        CameraKind::Chase | CameraKind::Driver => CLOSE_VIEW,
    }
}

fn settings(msaa: u32) -> RenderSettings {
    RenderSettings { width: WIDTH, height: HEIGHT, msaa, ..RenderSettings::default() }
}

fn render(gpu: &Gpu, renderer: &mut Renderer, race: &Race, camera: CameraKind, settings: &RenderSettings) -> Image {
    Shot::new(renderer, race, camera, TIME, settings).render(gpu, renderer).expect("render")
}

fn camera_name(camera: CameraKind) -> String {
    format!("{camera:?}").to_lowercase()
}

/// Some pixels differ from the sky: the frame is not empty.
fn drawn_pixels(image: &Image) -> usize {
    let clear = srgb8(nvmc_core::planner::CLEAR_COLOR);
    image.rgba.chunks_exact(4).filter(|p| p[..3].iter().zip(&clear).any(|(a, b)| a.abs_diff(*b) > 2)).count()
}

fn srgb8(c: [f64; 4]) -> [u8; 3] {
    [c[0], c[1], c[2]].map(|v| (v * 255.0).round() as u8)
}

#[test]
fn default_race_every_camera() {
    let gpu = Gpu::headless().expect("a GPU (lavapipe in CI)");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    for camera in CameraKind::ALL {
        let image = render(&gpu, &mut renderer, &race, camera, &settings(1));
        assert!(drawn_pixels(&image) > (WIDTH * HEIGHT / 10) as usize, "{camera:?}: nearly empty frame");
        assert_golden(&format!("default-{}", camera_name(camera)), &image, tolerance(camera));
    }
    let image = render(&gpu, &mut renderer, &race, CameraKind::Chase, &settings(4));
    assert_golden("default-chase-msaa4", &image, MULTISAMPLED);
    // The book's chapter-4 box car stays selectable.
    let box_car = nvmc_scene::world::car_choice_drawables(&nvmc_scene::world::CarChoice::Box).unwrap();
    let mut renderer = race_view::renderer_for(&gpu, &race, &box_car);
    let image = render(&gpu, &mut renderer, &race, CameraKind::Chase, &settings(1));
    assert_golden("default-chase-box-car", &image, CLOSE_VIEW);
}

#[test]
fn book_chapter4_race_every_camera() {
    let Some(dir) = book_races_dir() else { return };
    let race = nvmc_scene::format::load_race(&dir.join("race-chapter4.js")).expect("the book's chapter-4 race loads");
    let gpu = Gpu::headless().expect("a GPU (lavapipe in CI)");
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    for camera in CameraKind::ALL {
        let image = render(&gpu, &mut renderer, &race, camera, &settings(1));
        assert_golden(&format!("book-chapter4-{}", camera_name(camera)), &image, tolerance(camera));
    }
}

#[test]
fn the_same_inputs_give_identical_pixels() {
    let race = nvmc_scene::format::default_race();
    let shots: Vec<Image> = (0..2)
        .map(|_| {
            // A fresh device each time: nothing may carry over between runs.
            let gpu = Gpu::headless().expect("a GPU");
            let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
            render(&gpu, &mut renderer, &race, CameraKind::Chase, &settings(4))
        })
        .collect();
    assert!(shots[0] == shots[1], "two renders of the same inputs differ");
    // And a different time gives a different picture, so the comparison can fail.
    let gpu = Gpu::headless().expect("a GPU");
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let later =
        Shot::new(&renderer, &race, CameraKind::Chase, TIME + 1.0, &settings(4)).render(&gpu, &mut renderer).unwrap();
    assert!(later != shots[0]);
    // The golden tolerance is tight enough to see that one second of driving happened.
    let (stats, _) = nvmc_tests::flip(&shots[0], &later);
    assert!(
        stats.mean > MULTISAMPLED.mean || stats.visible_share > MULTISAMPLED.visible_share,
        "a different frame passes the golden tolerance: {stats:?}"
    );
}

/// A near plane of 1 mm with a far plane of 100 km, and extreme aspect ratios: matrices stay
/// finite and something is drawn.
#[test]
fn extreme_planes_and_aspect_ratios_draw_a_frame() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    for (width, height, near, far) in [(480, 270, 1e-3, 1e5), (2048, 1, 0.1, 500.0), (1, 2048, 0.1, 500.0)] {
        for reversed_z in [false, true] {
            let settings = RenderSettings { width, height, reversed_z, ..RenderSettings::default() };
            let mut shot = Shot::new(&renderer, &race, CameraKind::Chase, TIME, &settings);
            let cameras = race_view::headless_cameras(&race, CameraKind::Chase, &shot.car);
            let mut view = cameras.view(shot.car.state.frame(), &race, settings.aspect());
            view.projection = Projection::Perspective { fov_y: 45f32.to_radians(), near, far };
            // The plan holds its views: plan the frame again through the extreme projection.
            shot.view = race_view::frame_view(&view, &shot.car, &settings);
            shot.plan =
                race_view::plan_frame(&renderer, &race, CameraKind::Chase, &settings, offscreen::FORMAT, &shot.view);
            assert_eq!(shot.plan.views[0].view, shot.view);
            let matrix = shot.view.view_proj.to_cols_array();
            assert!(matrix.iter().all(|v| v.is_finite()), "{width}x{height} near {near}: {matrix:?}");
            let image = shot.render(&gpu, &mut renderer).expect("render");
            assert_eq!(image.rgba.len(), (width * height * 4) as usize);
            assert!(drawn_pixels(&image) > 0, "{width}x{height} near {near} far {far} reversed {reversed_z}: empty");
        }
    }
}

/// A frame of N×N pixels is the 729×729 frame point-sampled at its pixel centres (729 is an odd
/// multiple of 1, 3 and 9, so each small pixel's centre is a large pixel's centre), in the
/// chapters 2–5 look without edges and in the lit look: nothing about the picture depends on the
/// pixel count but where it samples.
#[test]
fn tiny_frames_are_the_large_frame_point_sampled() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let looks = [("flat, no edges", None), ("lit", Some(nvmc_core::Lighting::default()))];
    for (look, lighting) in looks {
        let at = |size: u32| RenderSettings {
            width: size,
            height: size,
            edges: false,
            lighting,
            ..RenderSettings::default()
        };
        let large = render(&gpu, &mut renderer, &race, CameraKind::Chase, &at(729));
        for size in [1u32, 3, 9] {
            let small = render(&gpu, &mut renderer, &race, CameraKind::Chase, &at(size));
            let step = 729 / size;
            for y in 0..size {
                for x in 0..size {
                    let (lx, ly) = (x * step + step / 2, y * step + step / 2);
                    let s = &small.rgba[((y * size + x) * 4) as usize..][..4];
                    let l = &large.rgba[((ly * 729 + lx) * 4) as usize..][..4];
                    assert_eq!(s, l, "{look} at {size}x{size}: pixel ({x}, {y}) differs from ({lx}, {ly}) of 729x729");
                }
            }
        }
    }
}

/// The README's picture is what its first command writes: `nvmc render --out nvmc.png`, the full
/// look from the chase camera at the start, 1280×720.
#[test]
fn the_readme_picture_is_the_first_command() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let settings = nvmc_core::settings::Look::Full.settings();
    let image =
        Shot::new(&renderer, &race, CameraKind::Chase, 0.0, &settings).render(&gpu, &mut renderer).expect("render");
    assert_eq!((image.width, image.height), (1280, 720));
    assert_golden("readme-full-chase", &image, Tolerance { mean: 0.01, visible_share: 0.005 });
}
