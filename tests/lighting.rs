//! Lit frames (book chapter 6): golden images of every shading model, noon and night, inside a
//! tunnel with both area-light evaluations and from the driver's seat; light assignment that
//! builds only the code paths a scene needs; determinism and HDR overflow.
//!
//! Update the references with `NVMC_UPDATE_GOLDEN=1 cargo test --release -p nvmc-tests --test lighting`.

use nvmc_core::offscreen::Image;
use nvmc_core::plan::{Draw, MeshHandle, PipelineId};
use nvmc_core::race_view::{self, Shot};
use nvmc_core::{AreaMode, Gpu, Lighting, RenderSettings, Renderer};
use nvmc_scene::Race;
use nvmc_scene::camera::CameraKind;
use nvmc_scene::lights::{LightKinds, TimeOfDay};
use nvmc_scene::material::ShadingModel;
use nvmc_scene::race::Lamp;
use nvmc_tests::{Tolerance, assert_golden};

const WIDTH: u32 = 480;
const HEIGHT: u32 = 270;
const TIME: f32 = 3.0;
/// Lit frames are smooth gradients with few hard edges; lavapipe is deterministic and the margin
/// absorbs rasteriser and LLVM changes across Mesa versions.
const LIT_VIEW: Tolerance = Tolerance { mean: 0.01, visible_share: 0.005 };

fn lit(model: ShadingModel, time_of_day: TimeOfDay, area: AreaMode) -> RenderSettings {
    let mut lighting = Lighting { model, area, ..Lighting::default() };
    lighting.lights.time_of_day = time_of_day;
    RenderSettings { width: WIDTH, height: HEIGHT, edges: false, lighting: Some(lighting), ..RenderSettings::default() }
}

fn render(
    gpu: &Gpu,
    renderer: &mut Renderer,
    race: &Race,
    camera: CameraKind,
    time: f32,
    settings: &RenderSettings,
) -> Image {
    Shot::new(renderer, race, camera, time, settings).render(gpu, renderer).expect("render")
}

fn mean_luminance(image: &Image) -> f64 {
    let sum: f64 =
        image.rgba.chunks_exact(4).map(|p| 0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64).sum();
    sum / (image.width * image.height) as f64
}

#[test]
fn every_shading_model_at_noon() {
    let gpu = Gpu::headless().expect("a GPU (lavapipe in CI)");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let mut images: Vec<Image> = Vec::new();
    for model in ShadingModel::ALL {
        let image =
            render(&gpu, &mut renderer, &race, CameraKind::Chase, TIME, &lit(model, TimeOfDay::NOON, AreaMode::Book));
        assert_golden(&format!("lit-{}-noon", model.name()), &image, LIT_VIEW);
        images.push(image);
    }
    // Each model is its own function: no two give the same picture.
    for i in 0..images.len() {
        for j in i + 1..images.len() {
            assert!(images[i] != images[j], "{} and {} render alike", ShadingModel::ALL[i], ShadingModel::ALL[j]);
        }
    }
}

#[test]
fn noon_dusk_and_night() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let mut brightness = Vec::new();
    for (name, time) in [("noon", TimeOfDay::NOON), ("dusk", TimeOfDay::DUSK), ("night", TimeOfDay::NIGHT)] {
        let settings = lit(ShadingModel::Phong, time, AreaMode::Book);
        let image = render(&gpu, &mut renderer, &race, CameraKind::Chase, TIME, &settings);
        assert_golden(&format!("lit-phong-{name}"), &image, LIT_VIEW);
        brightness.push(mean_luminance(&image));
    }
    assert!(brightness[0] > brightness[1] && brightness[1] > brightness[2], "noon > dusk > night: {brightness:?}");
    // The night is lit by the lamps and the headlights: switching the headlights off darkens it.
    let mut dark = lit(ShadingModel::Phong, TimeOfDay::NIGHT, AreaMode::Book);
    dark.lighting.as_mut().unwrap().lights.headlights = false;
    let image = render(&gpu, &mut renderer, &race, CameraKind::Chase, TIME, &dark);
    assert!(mean_luminance(&image) < brightness[2], "headlights off must be darker");
}

#[test]
fn inside_the_tunnel_at_night() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let seconds = nvmc_scene::sim::scripted_seconds_in_tunnel(&race, 120).expect("the drive enters the tunnel");
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let mut images = Vec::new();
    for area in [AreaMode::Book, AreaMode::Exact] {
        let settings = lit(ShadingModel::Phong, TimeOfDay::NIGHT, area);
        let shot = Shot::new(&renderer, &race, CameraKind::Chase, seconds as f32, &settings);
        let lights = shot.plan.lighting.as_ref().expect("a lit plan");
        // The car's own draws are reached by the tunnel's area lights.
        let reached = shot.plan.passes[0].draws.iter().any(|d| match *d {
            Draw::Mesh { mesh, .. } => !lights.reaching[&mesh].rects.is_empty(),
            _ => false,
        });
        assert!(reached, "no draw inside the tunnel evaluates an area light");
        let image = shot.render(&gpu, &mut renderer).expect("render");
        assert_golden(&format!("lit-tunnel-{}", area.name()), &image, LIT_VIEW);
        images.push(image);
    }
    assert!(images[0] != images[1], "the book's samples and the exact integral give the same picture");
}

#[test]
fn the_driver_sees_a_lit_frame_through_the_cockpit() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let settings = lit(ShadingModel::BlinnPhong, TimeOfDay::NIGHT, AreaMode::Book);
    let shot = Shot::new(&renderer, &race, CameraKind::Driver, TIME, &settings);
    // One sample per pixel and no reader of the HDR image: the lit pass writes display colours,
    // so the cabin is drawn in its own colour first and masks the lit draws.
    let pipelines = shot.plan.pipelines();
    assert!(pipelines.contains(&PipelineId::CockpitMask) && pipelines.contains(&PipelineId::Windshield));
    assert!(!pipelines.iter().any(|p| matches!(p, PipelineId::Tonemap(_) | PipelineId::CabinStencil)));
    let image = shot.render(&gpu, &mut renderer).expect("render");
    assert_golden("lit-driver-night", &image, LIT_VIEW);
}

/// A race with no lamps and no tunnels, headlights off, at noon: only the sun. The plan's lit
/// pipelines carry no point, spot or area-light code, and every draw evaluates one light.
#[test]
fn a_sunlit_scene_builds_only_the_sun() {
    let gpu = Gpu::headless().expect("a GPU");
    let mut race = nvmc_scene::format::default_race();
    race.lamps.clear();
    race.area_lights.clear();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let mut settings = lit(ShadingModel::Ggx, TimeOfDay::NOON, AreaMode::Exact);
    settings.lighting.as_mut().unwrap().lights.headlights = false;
    let shot = Shot::new(&renderer, &race, CameraKind::Chase, TIME, &settings);
    assert_eq!(shot.plan.light_kinds(), LightKinds { sun: true, ..Default::default() });
    for id in shot.plan.pipelines() {
        if let PipelineId::Lit(variant) = id {
            assert_eq!(variant.lights.kinds(), LightKinds { sun: true, ..Default::default() });
            assert_eq!(variant.area, AreaMode::Book, "no area-light mode without area lights");
            let source = variant.source().text().to_string();
            for call in ["point_light(", "spot_light(", "rect_light("] {
                assert!(!source.contains(&format!("+= {call}")), "{call} is called");
            }
        }
    }
    let lists = &shot.plan.lighting.as_ref().unwrap().reaching;
    assert!(lists.values().all(|l| l.sun && l.len() == 1));
    let text = shot.plan.to_string();
    assert!(text.contains("evaluates 1 light(s)"), "{text}");
    shot.render(&gpu, &mut renderer).expect("render");
    assert_eq!(renderer.created_pipelines(), shot.plan.pipelines());
    // At night the same scene has no light but the ambient term.
    let night = Shot::new(&renderer, &race, CameraKind::Chase, TIME, &{
        let mut s = settings;
        s.lighting.as_mut().unwrap().lights.time_of_day = TimeOfDay::NIGHT;
        s
    });
    assert_eq!(night.plan.light_kinds(), LightKinds::default());
}

/// Light assignment: in the lamp-lit default race at night no draw evaluates every lamp, and
/// the far side of the track does not evaluate the headlights.
#[test]
fn draws_evaluate_only_the_lights_that_reach_them() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let shot =
        Shot::new(&renderer, &race, CameraKind::Top, TIME, &lit(ShadingModel::Phong, TimeOfDay::NIGHT, AreaMode::Book));
    let lighting = shot.plan.lighting.as_ref().unwrap();
    let lamps = lighting.lights.points.len();
    assert!(lamps >= 4);
    let drawn: Vec<MeshHandle> = shot.plan.passes[0]
        .draws
        .iter()
        .filter_map(|d| if let Draw::Mesh { mesh, .. } = *d { Some(mesh) } else { None })
        .collect();
    assert!(drawn.iter().all(|&m| lighting.reaching[&m].points.len() < lamps), "some draw evaluates every lamp");
    assert!(drawn.iter().any(|&m| lighting.reaching[&m].spots.is_empty()), "every draw evaluates the headlights");
    let total: usize = drawn.iter().map(|&m| lighting.reaching[&m].len()).sum();
    let everything = drawn.len() * (lamps + lighting.lights.spots.len() + lighting.lights.rects.len());
    assert!(total * 3 < everything, "assignment keeps {total} of {everything} light evaluations");
}

#[test]
fn the_same_lit_inputs_give_identical_pixels() {
    let race = nvmc_scene::format::default_race();
    let settings = lit(ShadingModel::CookTorrance, TimeOfDay::DUSK, AreaMode::Exact);
    let shots: Vec<Image> = (0..2)
        .map(|_| {
            let gpu = Gpu::headless().expect("a GPU");
            let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
            render(&gpu, &mut renderer, &race, CameraKind::Chase, TIME, &settings)
        })
        .collect();
    assert!(shots[0] == shots[1], "two lit renders of the same inputs differ");
}

/// Lamps a billion times too bright: the HDR target saturates at the 16-bit float maximum instead
/// of storing infinity, and tone mapping turns that into white, not black or garbage.
#[test]
fn light_beyond_the_half_float_range_saturates_to_white() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let mut settings = lit(ShadingModel::Phong, TimeOfDay::NIGHT, AreaMode::Exact);
    let lighting = settings.lighting.as_mut().unwrap();
    lighting.lights.lamp_color = glam::Vec3::splat(1e9);
    let image = render(&gpu, &mut renderer, &race, CameraKind::Top, TIME, &settings);
    let white = image.rgba.chunks_exact(4).filter(|p| p[..3] == [255, 255, 255]).count();
    assert!(white > 1000, "only {white} white pixels under blinding lamps");
    let normal = render(
        &gpu,
        &mut renderer,
        &race,
        CameraKind::Top,
        TIME,
        &lit(ShadingModel::Phong, TimeOfDay::NIGHT, AreaMode::Exact),
    );
    assert!(mean_luminance(&image) > 2.0 * mean_luminance(&normal));
}

/// More lamps on one spot than a draw's light window holds: the frame still renders, each draw
/// keeps its nearest lamps, and the plan says how many it left out.
#[test]
fn a_crowd_of_lamps_renders_with_the_nearest_kept() {
    let gpu = Gpu::headless().expect("a GPU");
    let mut race = nvmc_scene::format::default_race();
    let start = race.lamps[0].position;
    let crowd = nvmc_core::lit_variant::MAX_POINT_SPOTS_PER_DRAW + 100;
    race.lamps.extend((0..crowd).map(|i| Lamp { position: start + glam::Vec3::X * (0.01 * i as f32), height: 5.0 }));
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let settings = lit(ShadingModel::Phong, TimeOfDay::NIGHT, AreaMode::Book);
    let shot = Shot::new(&renderer, &race, CameraKind::Top, TIME, &settings);
    let left_out = shot.plan.lighting.as_ref().expect("a lit plan").left_out;
    assert!(left_out >= 100, "left out {left_out}");
    let image = shot.render(&gpu, &mut renderer).expect("the crowded frame renders");
    let plain = nvmc_scene::format::default_race();
    let mut plain_renderer = race_view::renderer_for(&gpu, &plain, &nvmc_tests::default_car());
    let normal = render(&gpu, &mut plain_renderer, &plain, CameraKind::Top, TIME, &settings);
    assert!(mean_luminance(&image) > mean_luminance(&normal), "a thousand more lamps light the frame");
}

/// Tone-mapping in the lit pass's fragment shader, where nothing else reads the HDR image, gives
/// the picture of the 16-bit image and its tone-mapping pass to within one 8-bit step: only the
/// half-float rounding of the HDR image differs.
#[test]
fn tone_mapping_in_the_lit_pass_matches_the_separate_pass() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    for (camera, model, time_of_day) in [
        (CameraKind::Chase, ShadingModel::Phong, TimeOfDay::NOON),
        (CameraKind::Chase, ShadingModel::Gouraud, TimeOfDay::NOON),
        (CameraKind::Top, ShadingModel::Ggx, TimeOfDay::DUSK),
        (CameraKind::Driver, ShadingModel::BlinnPhong, TimeOfDay::NIGHT),
    ] {
        let fused = lit(model, time_of_day, AreaMode::Exact);
        let mut separate = fused;
        separate.lighting.as_mut().unwrap().separate_tonemap = true;
        let fused_shot = Shot::new(&renderer, &race, camera, TIME, &fused);
        let separate_shot = Shot::new(&renderer, &race, camera, TIME, &separate);
        assert_eq!((fused_shot.plan.passes.len(), separate_shot.plan.passes.len()), (1, 2));
        let a = fused_shot.render(&gpu, &mut renderer).expect("render");
        let b = separate_shot.render(&gpu, &mut renderer).expect("render");
        let steps = a.rgba.iter().zip(&b.rgba).map(|(x, y)| x.abs_diff(*y)).max().unwrap_or(0);
        assert!(steps <= 1, "{camera:?} {model} {time_of_day:?}: the two paths differ by {steps} steps");
    }
}

/// Flat shading (book §6.8) lights each face once: under a lamp right beside it, a ground quad
/// of two triangles shows exactly two colours, where Phong shading shows a gradient.
#[test]
fn flat_shading_gives_each_face_one_colour() {
    use glam::{Mat4, Vec3};
    use nvmc_scene::lights::{PointLight, SceneLights};
    use nvmc_scene::mesh::Mesh;
    use nvmc_scene::world::{Drawable, Part};
    let gpu = Gpu::headless().expect("a GPU");
    let mut quad = Mesh::default();
    let corners = [
        Vec3::new(-10.0, 0.0, 10.0),
        Vec3::new(10.0, 0.0, 10.0),
        Vec3::new(10.0, 0.0, -10.0),
        Vec3::new(-10.0, 0.0, -10.0),
    ];
    quad.push_quad(corners, Vec3::Y);
    let mut renderer = Renderer::new(&gpu, &[Drawable::new(Part::Ground, quad)], &[]);
    let projection = glam::camera::rh::proj::directx::perspective(50f32.to_radians(), 1.0, 0.1, 100.0);
    let eye = Vec3::new(0.0, 40.0, 0.1);
    let view = nvmc_core::View {
        view_proj: projection * glam::camera::rh::view::look_at_mat4(eye, Vec3::ZERO, Vec3::Y),
        car_frame: Mat4::IDENTITY,
        eye,
    };
    let lamp = PointLight { position: Vec3::new(8.0, 1.0, 8.0), color: Vec3::splat(3.0), range: 60.0 };
    let mut colours = |model| {
        let lighting = Lighting { model, ..Lighting::default() };
        let settings =
            RenderSettings { width: 64, height: 64, msaa: 1, lighting: Some(lighting), ..RenderSettings::default() };
        let lights = SceneLights { points: vec![lamp], ambient: Vec3::splat(0.05), ..Default::default() };
        let plan =
            renderer.plan_lit(CameraKind::Chase, &view, &settings, &lighting, nvmc_core::offscreen::FORMAT, lights);
        let target = nvmc_core::offscreen::OffscreenTarget::new(&gpu, 64, 64);
        let image = target.render(&gpu, &mut renderer, &plan).expect("render");
        let sky = image.rgba[..4].to_vec();
        let mut distinct: Vec<&[u8]> = image.rgba.chunks_exact(4).filter(|p| *p != &sky[..]).collect();
        distinct.sort();
        distinct.dedup();
        distinct.len()
    };
    assert_eq!(colours(ShadingModel::Flat), 2, "one colour per face");
    assert!(colours(ShadingModel::Phong) > 50, "Phong shading varies across a face");
}

/// Book §7.7.5's projected headlights: on a wall 10 m ahead of the car at night, the lens
/// pattern leaves the wall dark above its cut-off line, where the smooth cone lights it, lights
/// it below, and cuts off within a few pixel rows; a night race frame renders with it.
#[test]
fn the_headlight_pattern_cuts_off_sharply() {
    use glam::{Mat4, Vec2, Vec3};
    use nvmc_core::offscreen::{self, OffscreenTarget};
    use nvmc_core::plan::View;
    use nvmc_scene::lights::{LightSettings, SceneLights};
    use nvmc_scene::material::Material;
    use nvmc_scene::world::{Drawable, Part};
    let gpu = Gpu::headless().expect("a GPU");
    let size = 128;
    // The wall faces the car (+z), 10 m ahead of its headlights.
    let (centre, half) = (Vec3::new(0.0, 2.0, -12.15), 8.0);
    let mesh = nvmc_scene::mesh::Mesh {
        positions: [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .map(|(x, y)| centre + Vec3::new(x, y, 0.0) * half)
            .to_vec(),
        normals: vec![Vec3::Z; 4],
        uvs: vec![Vec2::ZERO; 4],
        indices: vec![0, 1, 2, 0, 2, 3],
        uvs1: Vec::new(),
        tangents: Vec::new(),
    };
    let mut wall = Drawable::new(Part::Buildings, mesh);
    (wall.material, wall.surface) = (Material { ambient: 0.0, ..Material::from_pbr([0.8; 3], 0.0, 0.9) }, None);
    let mut renderer = Renderer::new(&gpu, &[wall], &[]);
    let lights = SceneLights {
        sun: None,
        ambient: Vec3::ZERO,
        spots: nvmc_scene::lights::headlights(Mat4::IDENTITY, &LightSettings::default()),
        ..SceneLights::default()
    };
    let eye = Vec3::new(0.0, 1.0, 1.0);
    let projection = nvmc_scene::camera::Projection::Perspective { fov_y: 0.9, near: 0.1, far: 100.0 };
    let look = glam::camera::rh::view::look_to_mat4(eye, -Vec3::Z, Vec3::Y);
    let view = View { view_proj: projection.matrix(1.0, true) * look, car_frame: Mat4::IDENTITY, eye };
    let shoot = |renderer: &mut Renderer, headlight_pattern: bool| {
        let lighting = Lighting {
            model: ShadingModel::Lambert,
            headlight_pattern,
            tone_mapper: nvmc_core::settings::ToneMapper::Clamp,
            ..Lighting::default()
        };
        let settings =
            RenderSettings { width: size, height: size, lighting: Some(lighting), ..RenderSettings::default() };
        let plan = renderer.plan_lit(CameraKind::Chase, &view, &settings, &lighting, offscreen::FORMAT, lights.clone());
        let patterned = plan.pipelines().iter().any(|p| matches!(p, PipelineId::Lit(v) if v.headlight_pattern));
        assert_eq!(patterned, headlight_pattern, "{plan}");
        OffscreenTarget::new(&gpu, size, size).render(&gpu, renderer, &plan).expect("render")
    };
    // The red channel of the wall's point (x, y) on screen.
    let at = |image: &Image, x: f32, y: f32| {
        let ndc = view.view_proj.project_point3(Vec3::new(x, y, centre.z));
        let (column, row) = (((ndc.x + 1.0) / 2.0 * size as f32) as u32, ((1.0 - ndc.y) / 2.0 * size as f32) as u32);
        image.rgba[4 * (row * size + column) as usize]
    };
    let smooth = shoot(&mut renderer, false);
    let pattern = shoot(&mut renderer, true);
    // Left of the axis, 1 m up: inside the cone, above the cut-off line.
    assert!(at(&smooth, -1.0, 1.0) > 40, "the cone lights the wall: {}", at(&smooth, -1.0, 1.0));
    assert!(at(&pattern, -1.0, 1.0) < 3, "above the cut-off: {}", at(&pattern, -1.0, 1.0));
    assert!(at(&pattern, -1.0, 0.2) > 40, "below the cut-off: {}", at(&pattern, -1.0, 0.2));
    // Up the wall at x = −1, the light falls from most of its brightest to nothing within three
    // rows of pixels (4.5 cm each here).
    let column: Vec<u8> = (0..60).map(|i| at(&pattern, -1.0, 0.2 + i as f32 * 0.01)).collect();
    let brightest = *column.iter().max().unwrap();
    let last_bright = column.iter().rposition(|&v| v as u32 * 2 > brightest as u32).unwrap();
    let first_dark = column.iter().position(|&v| v < 3).expect("a dark part");
    assert!(first_dark > last_bright && first_dark - last_bright <= 14, "{column:?}");
    gpu.check_errors().expect("no validation error");

    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let mut settings = lit(ShadingModel::Phong, TimeOfDay::NIGHT, AreaMode::Book);
    settings.lighting.as_mut().unwrap().headlight_pattern = true;
    let image = render(&gpu, &mut renderer, &race, CameraKind::Chase, TIME, &settings);
    assert!(mean_luminance(&image) > 0.0);
    gpu.check_errors().expect("no validation error");
}
