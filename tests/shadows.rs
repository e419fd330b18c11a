//! The sun's shadows (book chapter 8) on the GPU: a box on a plane under the sun shadows the
//! pixels a ray towards the sun says it does, with every filter and both depth formats; the
//! book's RGBA8 digits shadow as the float map does; the extremes give finite, mixed frames.

use glam::{Mat4, Vec2, Vec3};
use nvmc_core::offscreen::{self, Image, OffscreenTarget};
use nvmc_core::plan::{FramePlan, View};
use nvmc_core::race_view::{self, Shot};
use nvmc_core::settings::{Look, ShadowFilter, ShadowFormat, ShadowMode, ShadowView, Shadows, ToneMapper};
use nvmc_core::{Gpu, Lighting, RenderSettings, Renderer};
use nvmc_scene::camera::{CameraKind, Projection};
use nvmc_scene::lights::{SceneLights, Sun, TimeOfDay};
use nvmc_scene::material::{Material, ShadingModel};
use nvmc_scene::world::{Drawable, Part};
use nvmc_tests::{Tolerance, assert_golden, shadow_errors};

const SIZE: u32 = 96;
const EYE: Vec3 = Vec3::new(0.0, 7.0, 6.0);
/// Where the camera looks: beside the box, where its shadow falls.
const TARGET: Vec3 = Vec3::new(1.0, 0.0, 1.0);
/// The box: 2 m a side, standing on the plane at the origin.
const BOX_MIN: Vec3 = Vec3::new(-1.0, 0.0, -1.0);
const BOX_MAX: Vec3 = Vec3::new(1.0, 2.0, 1.0);

/// A one-sided square facing a × b.
fn patch(part: Part, centre: Vec3, a: Vec3, b: Vec3, half: f32) -> Drawable {
    let (a, b) = (a * half, b * half);
    let mesh = nvmc_scene::mesh::Mesh {
        positions: vec![centre - a - b, centre + a - b, centre + a + b, centre - a + b],
        normals: vec![a.cross(b).normalize(); 4],
        uvs: vec![Vec2::ZERO; 4],
        indices: vec![0, 1, 2, 0, 2, 3],
        uvs1: Vec::new(),
        tangents: Vec::new(),
    };
    let mut drawable = Drawable::new(part, mesh);
    let lambert = Material { model: Some(ShadingModel::Lambert), ..Material::from_pbr([0.6, 0.6, 0.6], 0.0, 1.0) };
    (drawable.material, drawable.surface) = (lambert, None);
    drawable
}

/// The plane (a receiver, as the road is) and the box's five visible faces (casters).
fn scene() -> Vec<Drawable> {
    let centre = (BOX_MIN + BOX_MAX) / 2.0;
    let mut drawables = vec![patch(Part::Road, Vec3::ZERO, Vec3::X, -Vec3::Z, 20.0)];
    for n in [Vec3::X, -Vec3::X, Vec3::Y, Vec3::Z, -Vec3::Z] {
        let a = if n.y.abs() > 0.5 { Vec3::X } else { Vec3::Y };
        drawables.push(patch(Part::Buildings, centre + n, a, n.cross(a), 1.0));
    }
    drawables
}

/// The camera at `eye`, looking the way it looks from `EYE` at `TARGET`.
fn view_from(eye: Vec3) -> View {
    let projection = Projection::Perspective { fov_y: 60f32.to_radians(), near: 0.1, far: 300.0 };
    let look = glam::camera::rh::view::look_at_mat4(eye, eye + TARGET - EYE, Vec3::Y);
    View { view_proj: projection.matrix(1.0, true) * look, car_frame: Mat4::IDENTITY, eye }
}

fn view() -> View {
    view_from(EYE)
}

fn lights(towards_sun: Vec3) -> SceneLights {
    let sun = Sun { direction: towards_sun.normalize(), color: Vec3::splat(1.0) };
    SceneLights { sun: Some(sun), ambient: Vec3::splat(0.15), ..SceneLights::default() }
}

/// Lambert, clamped, shadowed so, at `SIZE`².
fn lambert(shadows: Shadows) -> (Lighting, RenderSettings) {
    let lighting =
        Lighting { model: ShadingModel::Lambert, tone_mapper: ToneMapper::Clamp, shadows, ..Lighting::default() };
    let settings = RenderSettings {
        width: SIZE,
        height: SIZE,
        edges: false,
        lighting: Some(lighting),
        ..RenderSettings::default()
    };
    (lighting, settings)
}

/// The plane and box lit by Lambert, clamped, shadowed so; the frame seen from `eye`.
fn render_from(
    gpu: &Gpu,
    renderer: &mut Renderer,
    shadows: Shadows,
    towards_sun: Vec3,
    eye: Vec3,
) -> (FramePlan, Image) {
    let (lighting, settings) = lambert(shadows);
    let view = view_from(eye);
    let plan =
        renderer.plan_lit(CameraKind::Chase, &view, &settings, &lighting, offscreen::FORMAT, lights(towards_sun));
    assert!(plan.lighting.as_ref().unwrap().shadow.is_some(), "{plan}");
    let image = OffscreenTarget::new(gpu, SIZE, SIZE).render(gpu, renderer, &plan).expect("render");
    (plan, image)
}

fn render(gpu: &Gpu, renderer: &mut Renderer, shadows: Shadows, towards_sun: Vec3) -> Image {
    render_from(gpu, renderer, shadows, towards_sun, EYE).1
}

/// Where the ray from `origin` along `direction` enters the box, if it does (slabs).
fn hits_box(origin: Vec3, direction: Vec3) -> Option<f32> {
    let inverse = direction.recip();
    let (a, b) = ((BOX_MIN - origin) * inverse, (BOX_MAX - origin) * inverse);
    let (near, far) = (a.min(b).max_element(), a.max(b).min_element());
    (far >= near.max(0.0)).then_some(near.max(0.0))
}

/// Per pixel of the plane that the camera sees: Some(shadowed), by a ray from its point to the
/// sun; None where the camera sees the box or the point lies within `margin` metres of the
/// shadow's edge (where filters differ by design).
fn expected(towards_sun: Vec3, margin: f32) -> Vec<Option<bool>> {
    let inverse = view().view_proj.inverse();
    let sun = towards_sun.normalize();
    (0..SIZE * SIZE)
        .map(|i| {
            let (x, y) = (i % SIZE, i / SIZE);
            let ndc = Vec2::new((x as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0, 1.0 - (y as f32 + 0.5) / SIZE as f32 * 2.0);
            let far = inverse.project_point3(ndc.extend(0.0));
            let ray = (far - EYE).normalize();
            let t = -EYE.y / ray.y;
            if t <= 0.0 || hits_box(EYE, ray).is_some_and(|b| b < t) {
                return None;
            }
            let point = EYE + ray * t;
            let shadowed = |p: Vec3| hits_box(p + sun * 1e-3, sun).is_some();
            let here = shadowed(point);
            let across = [Vec3::X, -Vec3::X, Vec3::Z, -Vec3::Z].iter().any(|&d| shadowed(point + d * margin) != here);
            (!across).then_some(here)
        })
        .collect()
}

/// The plane's pixels whose brightness disagrees with the ray test, over those compared.
fn misclassified(image: &Image, expected: &[Option<bool>]) -> (usize, usize) {
    let (mut wrong, mut compared) = (0, 0);
    for (pixel, expected) in image.rgba.chunks_exact(4).zip(expected) {
        let Some(shadowed) = expected else { continue };
        // Lit: 0.6 × (0.15 + cos θ) through the sRGB curve, about 200; shadowed about 80.
        let dark = pixel[1] < 140;
        compared += 1;
        wrong += (dark != *shadowed) as usize;
    }
    (wrong, compared)
}

#[test]
fn a_box_shadows_the_plane_where_a_ray_to_the_sun_meets_it() {
    let gpu = Gpu::headless().expect("a GPU");
    let mut renderer = Renderer::new(&gpu, &scene(), &[]);
    // The shadow falls towards the camera.
    let sun = Vec3::new(-0.4, 1.0, -0.6);
    let truth = expected(sun, 0.15);
    let shadowed = truth.iter().filter(|e| **e == Some(true)).count();
    let compared = truth.iter().flatten().count();
    // Enough shadow that a frame without any fails the 1 % below.
    assert!(shadowed * 50 > compared, "the test's shadow covers {shadowed} of {compared} pixels");
    for filter in ShadowFilter::ALL {
        for format in [ShadowFormat::Depth32, ShadowFormat::Rgba8] {
            // The panel's view of the maps on, which must not change the frame.
            let shadows = Shadows { filter, format, show_maps: filter == ShadowFilter::Pcf3, ..Shadows::maps() };
            let (plan, image) = render_from(&gpu, &mut renderer, shadows, sun, EYE);
            let (wrong, compared) = misclassified(&image, &truth);
            assert!(
                wrong * 100 <= compared,
                "{} {}: {wrong} of {compared} plane pixels disagree with the ray test",
                filter.name(),
                format.name()
            );
            if shadows.show_maps {
                let views = renderer.shadow_map_views().expect("the panel's images of the maps");
                assert_eq!(views.len(), plan.lighting.as_ref().unwrap().shadow.as_ref().unwrap().layers.len());
            }
        }
    }
    gpu.check_errors().expect("no validation error");
}

/// Shadow volumes (book §8.5) are exact: away from a pixel's width of the shadow's edge, every
/// plane pixel is as the ray test says, with the sun high, low and to the side. The box's
/// faces are open squares, so each of its triangles casts its own prism.
#[test]
fn shadow_volumes_shadow_what_the_ray_test_does() {
    let gpu = Gpu::headless().expect("a GPU");
    let mut renderer = Renderer::new(&gpu, &scene(), &[]);
    for sun in [Vec3::new(-0.4, 1.0, -0.6), Vec3::new(0.5, 0.4, 0.3), Vec3::new(0.9, 1.0, -0.5)] {
        let truth = expected(sun, 0.04);
        let image = render(&gpu, &mut renderer, Shadows::of(ShadowMode::Volumes), sun);
        let (wrong, compared) = misclassified(&image, &truth);
        let shadowed = truth.iter().filter(|e| **e == Some(true)).count();
        assert!(shadowed * 50 > compared, "sun {sun}: {shadowed} of {compared} pixels shadowed");
        assert!(wrong * 1000 <= compared, "sun {sun}: {wrong} of {compared} plane pixels disagree with the ray test");
    }
    // The box's squares (in the lit scene's cells) cast, each open; the plane only receives.
    let casters = renderer.shadow_volume_casters();
    assert!(!casters.is_empty(), "no caster");
    assert!(casters.iter().all(|(mesh, closed)| !closed && mesh.part == Part::Buildings), "{casters:?}");
    gpu.check_errors().expect("no validation error");
}

/// The book's single map, bias and × 0.6: the shadow is there, shifted by its bias (a 0.007 of
/// the scene's diagonal, here 40 cm) but mostly where the ray test puts it.
#[test]
fn the_book_map_shadows_with_its_bias() {
    let gpu = Gpu::headless().expect("a GPU");
    let mut renderer = Renderer::new(&gpu, &scene(), &[]);
    let sun = Vec3::new(-2.4, 1.0, -1.0);
    let image = render(&gpu, &mut renderer, Shadows::book(), sun);
    let (wrong, compared) = misclassified(&image, &expected(sun, 0.6));
    assert!(wrong * 20 <= compared, "{wrong} of {compared} plane pixels disagree");
    gpu.check_errors().expect("no validation error");
}

/// At the extremes (the sun at the zenith, 0.5° above the horizon; bias 0): every pixel finite
/// and the frame neither all dark nor all lit.
#[test]
fn extreme_suns_and_no_bias_give_mixed_frames() {
    let gpu = Gpu::headless().expect("a GPU");
    let mut renderer = Renderer::new(&gpu, &scene(), &[]);
    let zero = nvmc_core::settings::ShadowBias { constant: 0.0, slope: 0.0, normal: 0.0 };
    let low = Vec3::new(1.0, 0.5f32.to_radians().tan(), 0.3);
    for (sun, shadows) in [
        (Vec3::Y, Shadows::maps()),
        (low, Shadows::maps()),
        (Vec3::new(0.4, 1.0, 0.6), Shadows { bias: zero, ..Shadows::maps() }),
        (low, Shadows::book()),
        (Vec3::Y, Shadows::of(ShadowMode::Volumes)),
        (low, Shadows::of(ShadowMode::Volumes)),
    ] {
        let image = render(&gpu, &mut renderer, shadows, sun);
        let greens: Vec<u8> = image.rgba.chunks_exact(4).map(|p| p[1]).collect();
        let (lo, hi) = (*greens.iter().min().unwrap(), *greens.iter().max().unwrap());
        assert!(hi > 60 && lo < hi, "sun {sun}: greens from {lo} to {hi}");
        assert!(greens.iter().any(|&g| g > 20), "sun {sun}: an all-dark frame");
    }
    gpu.check_errors().expect("no validation error");
}

const SHADOW_VIEW: Tolerance = Tolerance { mean: 0.02, visible_share: 0.003 };

/// The default race from the chase camera: the book's map and our cascades in the full look at
/// noon and at 17:30 (long shadows), and the book's chapter-8 client (`--look book-8.1`).
#[test]
fn goldens_of_the_book_map_and_the_cascades_at_noon_and_dusk() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let cases = [
        ("shadows-maps-1200", Look::Full, ShadowMode::Maps, "12:00"),
        ("shadows-maps-1730", Look::Full, ShadowMode::Maps, "17:30"),
        ("shadows-book-1200", Look::Full, ShadowMode::Book, "12:00"),
        ("shadows-book-1730", Look::Full, ShadowMode::Book, "17:30"),
        ("shadows-book-8.1", Look::Book8_1, ShadowMode::Book, "12:00"),
        ("shadows-volumes-1200", Look::Full, ShadowMode::Volumes, "12:00"),
        ("shadows-volumes-1730", Look::Full, ShadowMode::Volumes, "17:30"),
        // The headlights cast through their own maps at night.
        ("shadows-headlights-2300", Look::Full, ShadowMode::Maps, "23:00"),
    ];
    for (name, look, mode, time) in cases {
        let mut settings = look.settings();
        (settings.width, settings.height) = (480, 270);
        let lighting = settings.lighting.as_mut().expect("lit");
        lighting.shadows = Shadows { mode, ..Shadows::of(mode) };
        lighting.lights.time_of_day = TimeOfDay::parse(time).unwrap();
        let shot = Shot::new(&renderer, &race, CameraKind::Chase, 3.0, &settings);
        let lit = shot.plan.lighting.as_ref().unwrap();
        assert!(lit.shadow.is_some() || lit.local_shadow.is_some(), "{name}: {}", shot.plan);
        let image = shot.render(&gpu, &mut renderer).expect("render");
        assert_golden(name, &image, SHADOW_VIEW);
    }
    gpu.check_errors().expect("no validation error");
}

/// The plane and box under one local light and the ambient term, seen from `EYE`.
fn render_local(gpu: &Gpu, renderer: &mut Renderer, shadows: Shadows, lights: SceneLights) -> Image {
    let (lighting, settings) = lambert(shadows);
    let plan = renderer.plan_lit(CameraKind::Chase, &view(), &settings, &lighting, offscreen::FORMAT, lights);
    OffscreenTarget::new(gpu, SIZE, SIZE).render(gpu, renderer, &plan).expect("render")
}

/// Per plane pixel the camera sees: Some(shadowed) by a ray from its point to the light at
/// `light`; None where it sees the box or lies within `margin` of the shadow's edge.
fn expected_from(light: Vec3, margin: f32) -> Vec<Option<bool>> {
    let inverse = view().view_proj.inverse();
    (0..SIZE * SIZE)
        .map(|i| {
            let (x, y) = (i % SIZE, i / SIZE);
            let ndc = Vec2::new((x as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0, 1.0 - (y as f32 + 0.5) / SIZE as f32 * 2.0);
            let ray = (inverse.project_point3(ndc.extend(0.0)) - EYE).normalize();
            let t = -EYE.y / ray.y;
            if t <= 0.0 || hits_box(EYE, ray).is_some_and(|b| b < t) {
                return None;
            }
            let point = EYE + ray * t;
            let shadowed = |p: Vec3| {
                let to_light = light - p;
                hits_box(p + to_light.normalize() * 1e-3, to_light.normalize()).is_some_and(|h| h < to_light.length())
            };
            let here = shadowed(point);
            let across = [Vec3::X, -Vec3::X, Vec3::Z, -Vec3::Z].iter().any(|&d| shadowed(point + d * margin) != here);
            (!across).then_some(here)
        })
        .collect()
}

/// A headlight (a spot) and a lamp (a point, through its cube of maps) shadow the plane where a
/// ray to the light says, away from the shadow's edge: a pixel is shadowed where it keeps less
/// than 60 % of what the same frame without shadows gives it, among those the light reaches.
#[test]
fn spots_and_lamps_shadow_what_a_ray_to_them_says() {
    let gpu = Gpu::headless().expect("a GPU");
    let mut renderer = Renderer::new(&gpu, &scene(), &[]);
    let ambient = Vec3::splat(0.02);
    let spot_at = Vec3::new(-3.0, 3.5, -2.5);
    let spot = nvmc_scene::lights::SpotLight {
        position: spot_at,
        direction: (Vec3::new(1.5, 0.0, 1.5) - spot_at).normalize(),
        color: Vec3::splat(12.0),
        cos_cutoff: 40f32.to_radians().cos(),
        falloff: 1.0,
        range: 30.0,
    };
    let lamp =
        nvmc_scene::lights::PointLight { position: Vec3::new(-2.5, 3.0, -2.0), color: Vec3::splat(12.0), range: 30.0 };
    let cases = [
        ("headlight", spot_at, SceneLights { spots: vec![spot], ambient, ..SceneLights::default() }),
        ("lamp", lamp.position, SceneLights { points: vec![lamp], ambient, ..SceneLights::default() }),
    ];
    for (name, light, lights) in cases {
        let truth = expected_from(light, 0.15);
        let open = render_local(&gpu, &mut renderer, Shadows::of(ShadowMode::Off), lights.clone());
        let shadowed = render_local(&gpu, &mut renderer, Shadows { lamps: 1, ..Shadows::maps() }, lights);
        let (mut wrong, mut compared, mut dark) = (0, 0, 0);
        for ((truth, a), b) in truth.iter().zip(open.rgba.chunks_exact(4)).zip(shadowed.rgba.chunks_exact(4)) {
            let Some(truth) = truth else { continue };
            if a[1] < 60 {
                continue;
            }
            let here = (b[1] as f32) < 0.6 * a[1] as f32;
            compared += 1;
            dark += *truth as usize;
            wrong += (here != *truth) as usize;
        }
        assert!(compared > 2000 && dark * 20 > compared, "{name}: {dark} of {compared} compared pixels in shadow");
        assert!(wrong * 100 <= compared, "{name}: {wrong} of {compared} plane pixels disagree with the ray test");
    }
    gpu.check_errors().expect("no validation error");
}

/// A race 10 km across (the default race with a tree and a building moved 5 km out on either
/// side): every technique gives a finite frame that is neither all dark nor all lit; our maps and
/// the volumes still shadow something near the car. The book's map does not: its bias of 0.007
/// of the depth range is 100 m there, more than any caster's height.
#[test]
fn a_10_km_race_still_shadows() {
    let gpu = Gpu::headless().expect("a GPU");
    let mut race = nvmc_scene::format::default_race();
    race.bbox.min = Vec3::new(-5000.0, race.bbox.min.y, -5000.0);
    race.bbox.max = Vec3::new(5000.0, race.bbox.max.y, 5000.0);
    race.trees.push(nvmc_scene::race::Tree { position: Vec3::new(-4990.0, 0.0, -4990.0), height: 8.0 });
    let mut far = race.buildings[0].clone();
    for corner in &mut far.footprint {
        *corner += Vec3::new(4900.0, 0.0, 4900.0);
    }
    race.buildings.push(far);
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let mut frame = |shadows: Shadows| {
        let mut settings = Look::Full.settings();
        (settings.width, settings.height) = (320, 180);
        let lighting = settings.lighting.as_mut().expect("lit");
        lighting.shadows = shadows;
        lighting.lights.time_of_day = TimeOfDay::parse("16:00").unwrap();
        Shot::new(&renderer, &race, CameraKind::Chase, 3.0, &settings).render(&gpu, &mut renderer).expect("render")
    };
    let open = frame(Shadows::of(ShadowMode::Off));
    for shadows in [Shadows::book(), Shadows::maps(), Shadows::of(ShadowMode::Volumes)] {
        let image = frame(shadows);
        let greens: Vec<u8> = image.rgba.chunks_exact(4).map(|p| p[1]).collect();
        let (lo, hi) = (*greens.iter().min().unwrap(), *greens.iter().max().unwrap());
        assert!(hi > 60 && lo < hi, "{:?}: greens from {lo} to {hi}", shadows.mode);
        let darker = image.rgba.chunks_exact(4).zip(open.rgba.chunks_exact(4)).filter(|(p, q)| p[1] + 8 < q[1]).count();
        if shadows.mode == ShadowMode::Book {
            assert_eq!(darker, 0, "the book's bias swallows every shadow at 10 km");
        } else {
            assert!(darker > 50, "{:?}: only {darker} pixels shadowed", shadows.mode);
        }
    }
    gpu.check_errors().expect("no validation error");
}

/// Our default shadows against the exact ones of shadow volumes, on the default race from the
/// chase camera at noon and at 17:30: of the pixels that face the sun, at most 0.2 % shadowed
/// that the volumes light (acne) and 0.4 % lit that they shadow (peter-panning); without bias
/// the same measure finds acne on a tenth of them.
#[test]
fn the_default_maps_agree_with_the_shadow_volumes() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let mut visibility = |shadows: Shadows, time: &str| {
        let mut settings = Look::Full.settings();
        (settings.width, settings.height) = (480, 270);
        let lighting = settings.lighting.as_mut().expect("lit");
        lighting.shadows = Shadows { view: ShadowView::Visibility, ..shadows };
        lighting.lights.time_of_day = TimeOfDay::parse(time).unwrap();
        Shot::new(&renderer, &race, CameraKind::Chase, 3.0, &settings).render(&gpu, &mut renderer).expect("render")
    };
    for time in ["12:00", "17:30"] {
        let volumes = visibility(Shadows::of(ShadowMode::Volumes), time);
        let errors = shadow_errors(&volumes, &visibility(Shadows::maps(), time));
        assert!(errors.facing > 0.3 && errors.shadowed > 0.003, "{time}: {errors:?}");
        assert!(errors.false_shadow <= 0.002 && errors.false_light <= 0.004, "{time}: {errors:?}");
        if time == "12:00" {
            let zero = nvmc_core::settings::ShadowBias { constant: 0.0, slope: 0.0, normal: 0.0 };
            let unbiased = shadow_errors(&volumes, &visibility(Shadows { bias: zero, ..Shadows::maps() }, time));
            assert!(unbiased.false_shadow > 0.05, "no bias: {unbiased:?}");
        }
    }
    gpu.check_errors().expect("no validation error");
}

/// Static shadows hold still while the camera moves: a cascade fitted where the camera was
/// (kept while the view stays inside its margin) lies a whole number of texels from one fitted
/// where the camera is, so both shadow the same pixels of the same view alike.
#[test]
fn static_shadows_do_not_shimmer_while_the_camera_moves() {
    let gpu = Gpu::headless().expect("a GPU");
    let sun = Vec3::new(0.4, 1.0, 0.6);
    let shadows = Shadows { filter: ShadowFilter::Hw2x2, ..Shadows::maps() };
    let shoot = |renderer: &mut Renderer, eye: Vec3| render_from(&gpu, renderer, shadows, sun, eye);
    let mut moved = Renderer::new(&gpu, &scene(), &[]);
    let (before, _) = shoot(&mut moved, EYE + Vec3::new(1.3, 0.0, -0.9));
    let (kept_plan, kept) = shoot(&mut moved, EYE);
    let mut fresh = Renderer::new(&gpu, &scene(), &[]);
    let (fresh_plan, fitted) = shoot(&mut fresh, EYE);
    let cascade = |plan: &FramePlan| plan.lighting.as_ref().unwrap().shadow.as_ref().unwrap().layers[0];
    assert!(kept_plan.passes.iter().all(|p| !p.name.starts_with("sun cascade")), "{kept_plan}");
    assert_eq!(cascade(&kept_plan), cascade(&before), "the cascade fitted before the move is kept");
    let (a, b) = (cascade(&kept_plan), cascade(&fresh_plan));
    assert!(a.centre != b.centre, "the two fits must lie apart for the test to mean anything");
    let texels = (a.centre - b.centre) / a.texel;
    assert!((texels - texels.round()).abs().max_element() < 1e-2, "{texels} texels apart");
    let differ =
        kept.rgba.chunks_exact(4).zip(fitted.rgba.chunks_exact(4)).filter(|(p, q)| p[1].abs_diff(q[1]) > 4).count();
    assert!(differ * 1000 <= (SIZE * SIZE) as usize, "{differ} pixels differ between the two fits");
    gpu.check_errors().expect("no validation error");
}

/// A full-screen pass writing `pack_depth` of depth i / 65536 at pixel i of a 256² target, and
/// 1 at the last pixel.
const PACK_TEST: &str = "\
#import fullscreen.wgsl
#import shadow_packing.wgsl

@fragment
fn fs_pack(@builtin(position) pixel: vec4<f32>) -> @location(0) vec4<f32> {
    let i = u32(pixel.y) * 256u + u32(pixel.x);
    return pack_depth(select(f32(i) / 65536.0, 1.0, i == 65535u));
}
";

/// Book §8.3.1's depth digits, base 255 (the erratum fixed), packed on the GPU into an RGBA8
/// target across [0, 1] including 1: each reads back (`shadow::unpack_depth`) within f32
/// precision of its depth and in order; 1 is (1, 1, 1, 1).
#[test]
fn rgba8_depth_digits_round_trip_on_the_gpu() {
    let gpu = Gpu::headless().expect("a GPU");
    let source = nvmc_core::wgsl::compose_with("pack_test.wgsl", &[("pack_test.wgsl", PACK_TEST)]).expect("composes");
    let module = gpu.device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("pack test"),
        source: wgpu::ShaderSource::Wgsl(source.text().into()),
    });
    let pipeline = gpu.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("pack test"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_fullscreen"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs_pack"),
            compilation_options: Default::default(),
            targets: &[Some(offscreen::FORMAT.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    let target = OffscreenTarget::new(&gpu, 256, 256);
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("pack test"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target.view(),
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        pass.draw(0..3, 0..1);
    }
    gpu.queue.submit([encoder.finish()]);
    let image = target.read(&gpu).expect("read back");
    let (mut worst, mut previous) = (0f64, -1f64);
    for (i, texel) in image.rgba.chunks_exact(4).enumerate() {
        let depth = if i == 65535 { 1.0 } else { i as f64 / 65536.0 };
        let read = nvmc_scene::shadow::unpack_depth([0, 1, 2, 3].map(|c| texel[c] as f64 / 255.0));
        worst = worst.max((read - depth).abs());
        assert!(read >= previous, "depth {depth} reads {read}, less than the depth before it ({previous})");
        previous = read;
    }
    assert_eq!(&image.rgba[4 * 65535..], &[255, 255, 255, 255], "1 packs to (1, 1, 1, 1)");
    assert_eq!(&image.rgba[..4], &[0, 0, 0, 0]);
    assert!(worst < 2e-7, "worst round-trip error {worst}");
    gpu.check_errors().expect("no validation error");
}

/// Pixels a side of the precision test's frame.
const GAP_SIZE: u32 = 256;
/// The precision test's plates: 8 × 8 squares 3 m across, 5 m apart, facing down.
const GAP_PLATES: usize = 64;

/// A 400 m plane under the zenith sun and `heights.len()` plates above it, each facing down so
/// the camera overhead sees through it (the lit pass culls back faces; casters draw both), and a
/// plate 60 m up in a far corner that fixes the scene's box whatever the heights.
fn gap_scene(heights: &[f32]) -> Vec<Drawable> {
    let mut drawables = vec![patch(Part::Road, Vec3::ZERO, Vec3::X, -Vec3::Z, 200.0)];
    drawables.push(patch(Part::Buildings, Vec3::new(195.0, 60.0, 195.0), Vec3::X, Vec3::Z, 1.0));
    for (i, &h) in heights.iter().enumerate() {
        drawables.push(patch(Part::Buildings, plate_centre(i).with_y(h), Vec3::X, Vec3::Z, 1.5));
    }
    drawables
}

fn plate_centre(i: usize) -> Vec3 {
    Vec3::new((i % 8) as f32 * 5.0 - 17.5, 0.0, (i / 8) as f32 * 5.0 - 17.5)
}

/// The precision test's camera: 40 m straight above the plates.
fn gap_view() -> View {
    let projection = Projection::Perspective { fov_y: 60f32.to_radians(), near: 0.1, far: 60.0 };
    let eye = Vec3::new(0.0, 40.0, 0.0);
    let look = glam::camera::rh::view::look_at_mat4(eye, Vec3::ZERO, Vec3::NEG_Z);
    View { view_proj: projection.matrix(1.0, true) * look, car_frame: Mat4::IDENTITY, eye }
}

/// The frame of `gap_scene(heights)` and `car` (placed where it is modelled) under the zenith
/// sun, and the sun's light cameras.
fn gap_frame(
    gpu: &Gpu,
    heights: &[f32],
    car: &[Drawable],
    shadows: Shadows,
) -> (Image, Vec<nvmc_scene::shadow::LightCamera>) {
    let mut renderer = Renderer::new(gpu, &gap_scene(heights), car);
    let (lighting, mut settings) = lambert(shadows);
    (settings.width, settings.height) = (GAP_SIZE, GAP_SIZE);
    let plan =
        renderer.plan_lit(CameraKind::Chase, &gap_view(), &settings, &lighting, offscreen::FORMAT, lights(Vec3::Y));
    let layers = plan.lighting.as_ref().unwrap().shadow.as_ref().map_or(Vec::new(), |s| s.layers.clone());
    let image = OffscreenTarget::new(gpu, GAP_SIZE, GAP_SIZE).render(gpu, &mut renderer, &plan).expect("render");
    (image, layers)
}

/// The green of the pixels the camera sees at `points` on the plane.
fn greens_at(image: &Image, points: impl Iterator<Item = Vec3>) -> Vec<u8> {
    let view_proj = gap_view().view_proj;
    points
        .map(|p| {
            let ndc = view_proj.project_point3(p);
            let x = ((ndc.x + 1.0) / 2.0 * GAP_SIZE as f32) as u32;
            let y = ((1.0 - ndc.y) / 2.0 * GAP_SIZE as f32) as u32;
            image.rgba[((y * GAP_SIZE + x) * 4 + 1) as usize]
        })
        .collect()
}

/// The nine points of the plane under plate `i` that are tested: within a metre of its centre.
fn under_plate(i: usize) -> impl Iterator<Item = Vec3> {
    (0..9).map(move |k| plate_centre(i) + Vec3::new((k % 3) as f32 - 1.0, 0.0, (k / 3) as f32 - 1.0))
}

/// Per plate, whether the plane under it is shadowed (darker than 0.9 of the frame without
/// shadows at each of its nine points), and whether the plane between the plates is lit
/// everywhere (no acne).
fn plates_shadowing(image: &Image, open: &Image) -> (Vec<bool>, bool) {
    let points = || (0..GAP_PLATES).flat_map(under_plate);
    let dark: Vec<bool> = greens_at(image, points())
        .iter()
        .zip(greens_at(open, points()))
        .map(|(&g, o)| (g as f32) < 0.9 * o as f32)
        .collect();
    let between = || (0..GAP_PLATES).map(|i| plate_centre(i) + Vec3::new(2.5, 0.0, 2.5));
    let lit = greens_at(image, between()).iter().zip(greens_at(open, between())).all(|(&g, o)| g + 2 >= o);
    (dark.chunks(9).map(|c| c.iter().all(|&d| d)).collect(), lit)
}

/// The map layer (cascade) each plate is looked up in, as shadow_lookup.wgsl chooses it (the
/// first whose square holds the point and the filter's reach), or None where its points differ.
fn plate_layers(layers: &[nvmc_scene::shadow::LightCamera], shadows: &Shadows) -> Vec<Option<usize>> {
    let margin = shadows.filter.reach_texels() / shadows.size as f32;
    let layer_of = |p: Vec3| {
        layers.iter().position(|c| {
            let st = c.to_map().project_point3(p).truncate();
            st.cmpgt(Vec2::splat(margin)).all() && st.cmplt(Vec2::splat(1.0 - margin)).all()
        })
    };
    (0..GAP_PLATES)
        .map(|i| {
            let mut found = under_plate(i).map(layer_of);
            let first = found.next().flatten();
            found.all(|l| l == first).then_some(first).flatten()
        })
        .collect()
}

/// Per map layer that holds plates, the smallest height from which a plate shadows the plane in
/// it, and the layer's camera. Each layer's bracket, from 1 µm (not shadowing) to 30 m
/// (shadowing) at first, narrows round by round: its plates take heights spread geometrically
/// across it, and the bracket becomes the step between the highest that fails and the lowest
/// above which every one shadows, until each is within 1 %.
/// `open`: the frame without shadows.
fn smallest_gaps(gpu: &Gpu, open: &Image, shadows: Shadows) -> Vec<(f32, nvmc_scene::shadow::LightCamera)> {
    let layers = gap_frame(gpu, &[1.0; GAP_PLATES], &[], shadows).1;
    let of_plate = plate_layers(&layers, &shadows);
    let mut brackets: Vec<Option<(f32, f32)>> =
        (0..layers.len()).map(|k| of_plate.contains(&Some(k)).then_some((1e-6, 30.0))).collect();
    let what = format!("{:?} {}", shadows.mode, shadows.format.name());
    for _ in 0..16 {
        if brackets.iter().flatten().all(|(lo, hi)| hi / lo < 1.01) {
            break;
        }
        // The layers still to narrow; the others' plates stay 30 m up.
        let open_bracket = |b: &Option<(f32, f32)>| b.filter(|(lo, hi)| hi / lo >= 1.01);
        let mut heights = vec![30.0; GAP_PLATES];
        for (k, bracket) in brackets.iter().enumerate() {
            let Some((lo, hi)) = open_bracket(bracket) else { continue };
            let plates: Vec<usize> = (0..GAP_PLATES).filter(|&i| of_plate[i] == Some(k)).collect();
            for (j, &i) in plates.iter().enumerate() {
                heights[i] = lo * (hi / lo).powf((j + 1) as f32 / plates.len() as f32);
            }
        }
        let (image, _) = gap_frame(gpu, &heights, &[], shadows);
        let (shadowing, lit) = plates_shadowing(&image, open);
        assert!(lit, "{what}: acne between the plates");
        for (k, bracket) in brackets.iter_mut().enumerate() {
            if open_bracket(bracket).is_none() {
                continue;
            }
            let Some((lo, hi)) = bracket else { continue };
            let mut tried: Vec<(f32, bool)> =
                (0..GAP_PLATES).filter(|&i| of_plate[i] == Some(k)).map(|i| (heights[i], shadowing[i])).collect();
            tried.sort_by(|a, b| a.0.total_cmp(&b.0));
            assert!(tried.last().unwrap().1, "{what}, layer {k}: {} m does not shadow", tried.last().unwrap().0);
            let first = tried.iter().rposition(|t| !t.1).map_or(0, |f| f + 1);
            *hi = tried[first].0;
            if first > 0 {
                *lo = tried[first - 1].0;
            }
        }
    }
    assert!(brackets.iter().flatten().all(|(lo, hi)| hi / lo < 1.01), "{what}: {brackets:?}");
    brackets.iter().zip(&layers).filter_map(|(b, c)| b.map(|(_, hi)| (hi, *c))).collect()
}

/// The precision of the sun's maps (book §8.3.1; issue 11 item 1): the smallest gap between a
/// caster and the plane below it that still shadows the plane, the sun at the zenith over a
/// 400 m scene. Without bias it is the map's own precision, half a float's step at the plane's
/// depth for both `Depth32Float` and our base-255 RGBA8 digits (the book's base-256 digits would
/// need 0.2 % of the depth range); with a bias it is the bias: the book's 0.007 of its depth
/// range, and in each of our cascades its constant of the cascade's range and its normal offset
/// of one of the cascade's texels.
#[test]
fn the_smallest_gap_that_still_shadows() {
    let gpu = Gpu::headless().expect("a GPU");
    let zero = nvmc_core::settings::ShadowBias { constant: 0.0, slope: 0.0, normal: 0.0 };
    let open = gap_frame(&gpu, &[], &[], Shadows::of(ShadowMode::Off)).0;
    let mut measured = Vec::new();
    for format in [ShadowFormat::Depth32, ShadowFormat::Rgba8] {
        for (name, shadows) in [
            ("book's map, no bias", Shadows { bias: zero, format, ..Shadows::book() }),
            ("book's map, bias 0.007", Shadows { format, ..Shadows::book() }),
            ("our cascades, no bias", Shadows { bias: zero, format, ..Shadows::maps() }),
            ("our cascades, default bias", Shadows { format, ..Shadows::maps() }),
        ] {
            let gaps = smallest_gaps(&gpu, &open, shadows);
            let shown: Vec<String> = gaps
                .iter()
                .map(|(gap, c)| format!("{gap:.2e} m (range {:.1} m, texel {:.1e} m)", c.depth_range, c.texel))
                .collect();
            println!("{name:>26}, {:>7}: {}", format.name(), shown.join(", "));
            let bias = shadows.bias;
            for &(gap, camera) in &gaps {
                let expected = if bias.constant == 0.0 {
                    // Half a float's step between 0.5 and 1, where the plane's depth lies: a
                    // caster that much nearer is stored a step nearer.
                    f32::EPSILON / 4.0 * camera.depth_range
                } else {
                    bias.constant * camera.depth_range + bias.normal * camera.texel
                };
                let within = if bias.constant == 0.0 { 0.5..=2.5 } else { 0.97..=1.1 };
                assert!(
                    within.contains(&(gap / expected)),
                    "{name}, {}: {gap} m, expected {expected} m",
                    format.name()
                );
            }
            measured.push(gaps);
        }
    }
    assert_eq!(measured[3].len(), 3, "the plates lie in each of the three cascades");
    // The two formats agree: the digits keep the depth to a float's precision.
    for (a, b) in measured[..4].iter().flatten().zip(measured[4..].iter().flatten()) {
        assert!(b.0 / a.0 < 2.0 && a.0 / b.0 < 2.0, "Depth32Float {} m against RGBA8 {} m", a.0, b.0);
    }
    // The book's own base-256 digits lose all but about 8 bits (CPU, f64): over the book map's
    // range that error is a gap of metres, far more than either format needs.
    let book_range = measured[0][0].1.depth_range as f64;
    let worst =
        (0..=10_000).map(|i| 0.45 + 1e-5 * i as f64).map(|d| (nvmc_scene::shadow::book_round_trip(d) - d).abs());
    let book_digits = worst.fold(0.0, f64::max) * book_range;
    println!("the book's base-256 digits: a round-trip error of up to {book_digits:.2} m over its range");
    assert!(book_digits > 1e4 * measured[0][0].0 as f64, "{book_digits} m");
    gpu.check_errors().expect("no validation error");
}

/// The cascade colours' view (`--shadow-view cascades`) renders (lavapipe once crashed on it)
/// and tints the plane by the cascade that holds each point: from the camera above the
/// precision test's plates, the first (red) under it, the second (green) and the third (blue)
/// farther out.
#[test]
fn the_cascade_view_tints_each_cascade() {
    let gpu = Gpu::headless().expect("a GPU");
    let (image, layers) =
        gap_frame(&gpu, &[1.0; GAP_PLATES], &[], Shadows { view: ShadowView::Cascades, ..Shadows::maps() });
    assert_eq!(layers.len(), 3);
    let count = |tinted: fn(f32, f32, f32) -> bool| {
        image.rgba.chunks_exact(4).filter(|p| tinted(p[0] as f32, p[1] as f32, p[2] as f32)).count()
    };
    let red = count(|r, g, b| r > 1.3 * g && r > 1.3 * b);
    let green = count(|r, g, b| g > 1.3 * r && g > 1.3 * b);
    let blue = count(|r, g, b| b > 1.3 * r && b > 1.1 * g);
    let pixels = (GAP_SIZE * GAP_SIZE) as usize;
    assert!([red, green, blue].iter().all(|&n| n * 50 > pixels), "{red} red, {green} green, {blue} blue of {pixels}");
    gpu.check_errors().expect("no validation error");
}

/// The car of the car's-map tests: a plate 2 m a side, facing up, 2 m over the plane; and the
/// sun 45° up towards +x, so that the plate's shadow falls beside it (x from −3 to −1 m) where
/// the camera above sees it.
fn raised_car() -> [Drawable; 1] {
    [patch(Part::CarBody, Vec3::new(0.0, 2.0, 0.0), Vec3::X, -Vec3::Z, 1.0)]
}

const BESIDE_THE_CAR: Vec3 = Vec3::new(1.0, 1.0, 0.0);

/// `raised_car`'s frame from above, under `BESIDE_THE_CAR`, its car placed by `car_frame`.
fn raised_car_frame(gpu: &Gpu, renderer: &mut Renderer, shadows: Shadows, car_frame: Mat4) -> (Image, FramePlan) {
    let (lighting, mut settings) = lambert(shadows);
    (settings.width, settings.height) = (GAP_SIZE, GAP_SIZE);
    let view = View { car_frame, ..gap_view() };
    let lights = lights(BESIDE_THE_CAR);
    let plan = renderer.plan_lit(CameraKind::Chase, &view, &settings, &lighting, offscreen::FORMAT, lights);
    let image = OffscreenTarget::new(gpu, GAP_SIZE, GAP_SIZE).render(gpu, renderer, &plan).expect("render");
    (image, plan)
}

/// Whether the plane is dark at every point of `dark` and lit at every point of `lit`, against
/// the frame without shadows.
fn dark_and_lit(image: &Image, open: &Image, dark: &[Vec3], lit: &[Vec3]) -> (bool, bool) {
    let greens = |image, points: &[Vec3]| greens_at(image, points.iter().copied());
    let dark = greens(image, dark).iter().zip(&greens(open, dark)).all(|(&g, &o)| (g as f32) < 0.6 * o as f32);
    let lit = greens(image, lit).iter().zip(&greens(open, lit)).all(|(&g, &o)| g + 2 >= o);
    (dark, lit)
}

/// The car's own map (the 512² corner of its layer) shadows what lies under the car: the
/// plate's shadow is dark and the plane beside it lit, with a static caster far off (cascades
/// and the car's map) and without one (its map alone); the car's own top is lit.
#[test]
fn the_cars_map_shadows_what_lies_under_the_car() {
    let gpu = Gpu::headless().expect("a GPU");
    let shadow = [Vec3::new(-2.0, 0.0, 0.0), Vec3::new(-2.5, 0.0, 0.5), Vec3::new(-1.5, 0.0, -0.5)];
    let beside = [Vec3::new(1.5, 0.0, 0.0), Vec3::new(-2.0, 0.0, -2.0), Vec3::new(0.0, 0.0, 2.0)];
    let top = [Vec3::new(0.0, 2.0, 0.0), Vec3::new(0.6, 2.0, -0.6), Vec3::new(-0.6, 2.0, 0.6)];
    let plane_only = gap_scene(&[])[..1].to_vec();
    let mut renderer = Renderer::new(&gpu, &plane_only, &raised_car());
    let (open, _) = raised_car_frame(&gpu, &mut renderer, Shadows::of(ShadowMode::Off), Mat4::IDENTITY);
    for (world, layers_expected) in [(plane_only.clone(), 1), (gap_scene(&[]), 4)] {
        let mut renderer = Renderer::new(&gpu, &world, &raised_car());
        let (image, plan) = raised_car_frame(&gpu, &mut renderer, Shadows::maps(), Mat4::IDENTITY);
        let layers = &plan.lighting.as_ref().unwrap().shadow.as_ref().unwrap().layers;
        assert_eq!(layers.len(), layers_expected, "the car's map alone, or three cascades and it");
        assert!(layers.last().unwrap().texel < 0.01, "{} m texels", layers.last().unwrap().texel);
        let (dark, lit) = dark_and_lit(&image, &open, &shadow, &beside);
        let (_, top_lit) = dark_and_lit(&image, &open, &[], &top);
        assert!(
            dark && lit && top_lit,
            "{} layer(s): shadow dark {dark}, beside lit {lit}, top lit {top_lit}",
            layers.len()
        );
    }
    gpu.check_errors().expect("no validation error");
}

/// The car's pass clears its corner of the layer alone, every frame: with the car turned by
/// 45°, its map fitted around a square the turned plate does not fill, the plane in that
/// square beside the plate's shadow is lit, drawn first or after the square car (which filled
/// the corner); and the two frames are the same, with either map format.
#[test]
fn the_cars_corner_is_cleared_every_frame() {
    let gpu = Gpu::headless().expect("a GPU");
    let plane_only = gap_scene(&[])[..1].to_vec();
    let turned = Mat4::from_rotation_y(std::f32::consts::FRAC_PI_4);
    // The turned plate's shadow: |x + 2| + |z| within 1.41 m; its box's, 1.41 m each way.
    let shadow = [Vec3::new(-2.0, 0.0, 0.0), Vec3::new(-2.5, 0.0, 0.3)];
    let in_the_box = [Vec3::new(-1.0, 0.0, 1.0), Vec3::new(-3.0, 0.0, -1.0)];
    let (open, _) = raised_car_frame(
        &gpu,
        &mut Renderer::new(&gpu, &plane_only, &raised_car()),
        Shadows::of(ShadowMode::Off),
        turned,
    );
    for format in [ShadowFormat::Depth32, ShadowFormat::Rgba8] {
        let shadows = Shadows { format, ..Shadows::maps() };
        let mut fresh = Renderer::new(&gpu, &plane_only, &raised_car());
        let (first, _) = raised_car_frame(&gpu, &mut fresh, shadows, turned);
        let mut renderer = Renderer::new(&gpu, &plane_only, &raised_car());
        raised_car_frame(&gpu, &mut renderer, shadows, Mat4::IDENTITY);
        let (again, _) = raised_car_frame(&gpu, &mut renderer, shadows, turned);
        for (name, image) in [("first", &first), ("after the square car", &again)] {
            let (dark, lit) = dark_and_lit(image, &open, &shadow, &in_the_box);
            assert!(dark && lit, "{} drawn {name}: shadow dark {dark}, the rest of its box lit {lit}", format.name());
        }
        let differ = first.rgba.chunks(4).zip(again.rgba.chunks(4)).filter(|(a, b)| a != b).count();
        assert_eq!(differ, 0, "{}: pixels that differ from the frame drawn first", format.name());
    }
    gpu.check_errors().expect("no validation error");
}
