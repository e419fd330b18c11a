//! The sky (book §7.7.3) on the GPU: the baked cube drawn at infinity against the CPU's
//! Preetham sky along every pixel's direction, the book's photographs in the cube-map face
//! convention, the bake kept while the sun stands still, and goldens through the day.
//!
//! Regenerate the goldens with `NVMC_UPDATE_GOLDEN=1 cargo test --release -p nvmc-tests --test sky`.

use glam::{Mat4, Vec2, Vec3};
use nvmc_core::offscreen::{self, Image, OffscreenTarget};
use nvmc_core::plan::{Draw, FramePlan, View};
use nvmc_core::race_view::{self, Shot};
use nvmc_core::settings::{Look, SkySource, ToneMapper};
use nvmc_core::{Gpu, Lighting, RenderSettings, Renderer};
use nvmc_scene::camera::{CameraKind, Projection};
use nvmc_scene::lights::{SceneLights, TimeOfDay};
use nvmc_scene::sky::{SUN_ANGULAR_RADIUS, Sky};
use nvmc_scene::surface::TextureSet;
use nvmc_scene::texture::TexelImage;
use nvmc_tests::{Tolerance, assert_golden};

const SIZE: u32 = 64;

/// A far eye: the sky's directions must not lose precision to the eye's position.
const EYE: Vec3 = Vec3::new(1500.0, 7.0, -2500.0);

/// A square 90° view from `EYE` along `forward`.
fn view_along(forward: Vec3, up: Vec3, reversed_z: bool) -> View {
    let projection = Projection::Perspective { fov_y: std::f32::consts::FRAC_PI_2, near: 0.1, far: 300.0 };
    let view = glam::camera::rh::view::look_to_mat4(EYE, forward, up);
    View { view_proj: projection.matrix(1.0, reversed_z) * view, car_frame: Mat4::IDENTITY, eye: EYE }
}

/// The six axis views, each with an up vector that is not along it.
fn axis_views(reversed_z: bool) -> Vec<(Vec3, View)> {
    [
        (Vec3::X, Vec3::Y),
        (-Vec3::X, Vec3::Y),
        (Vec3::Y, Vec3::Z),
        (-Vec3::Y, -Vec3::Z),
        (Vec3::Z, Vec3::Y),
        (-Vec3::Z, Vec3::Y),
    ]
    .map(|(forward, up)| (forward, view_along(forward, up, reversed_z)))
    .to_vec()
}

/// The world direction through the centre of pixel (x, y).
fn pixel_direction(view: &View, x: u32, y: u32) -> Vec3 {
    let ndc = Vec2::new((x as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0, 1.0 - (y as f32 + 0.5) / SIZE as f32 * 2.0);
    let to_world = (view.view_proj * Mat4::from_translation(view.eye)).inverse();
    to_world.project_point3(ndc.extend(0.5)).normalize()
}

fn settings(sky: SkySource, reversed_z: bool) -> (RenderSettings, Lighting) {
    // Clamp: a pixel is the sky's radiance, display-encoded, with no tone curve in the way.
    let lighting = Lighting { sky, tone_mapper: ToneMapper::Clamp, ..Lighting::default() };
    let settings = RenderSettings {
        width: SIZE,
        height: SIZE,
        edges: false,
        reversed_z,
        lighting: Some(lighting),
        ..RenderSettings::default()
    };
    (settings, lighting)
}

fn lights_with(sky: Sky) -> SceneLights {
    SceneLights { sky, ..SceneLights::default() }
}

fn render(gpu: &Gpu, renderer: &mut Renderer, plan: &FramePlan) -> Image {
    let target = OffscreenTarget::new(gpu, plan.output.width, plan.output.height);
    target.render(gpu, renderer, plan).expect("render")
}

fn sky_with_sun(elevation_degrees: f32, azimuth_degrees: f32) -> Sky {
    let (e, a) = (elevation_degrees.to_radians(), azimuth_degrees.to_radians());
    let sun_direction = Vec3::new(e.cos() * a.cos(), e.sin(), e.cos() * a.sin());
    let sun_color = if e > 0.0 { Vec3::splat(0.9) } else { Vec3::ZERO };
    Sky { sun_direction, sun_color, cloud_density: 0.0 }
}

/// Every pixel of the six axis views against the CPU's sky along its direction, display-encoded:
/// a face baked upside down or mirrored, or a direction rebuilt wrongly, would put the bright
/// side of the sky where the reference has the dark one. The sun's disc lands where the CPU's
/// is: its centre pixel is white.
#[test]
fn the_drawn_sky_is_the_cpu_sky_along_every_pixel() {
    let gpu = Gpu::headless().expect("a GPU");
    let mut renderer = Renderer::new(&gpu, &[], &[]);
    for (sky, reversed_z) in [
        (sky_with_sun(35.0, 30.0), true),
        (sky_with_sun(35.0, 30.0), false),
        // Exactly overhead and exactly on the horizon: the model's edges.
        (Sky { sun_direction: Vec3::Y, ..sky_with_sun(90.0, 0.0) }, true),
        (sky_with_sun(0.0, 200.0), true),
        (sky_with_sun(-4.0, 100.0), true),
    ] {
        let (settings, lighting) = settings(SkySource::Analytic, reversed_z);
        let params = sky.params();
        let (mut worst, mut sum, mut count) = (0.0f32, 0.0f32, 0);
        for (forward, view) in axis_views(reversed_z) {
            let plan =
                renderer.plan_lit(CameraKind::Chase, &view, &settings, &lighting, offscreen::FORMAT, lights_with(sky));
            let image = render(&gpu, &mut renderer, &plan);
            for y in 0..SIZE {
                for x in 0..SIZE {
                    let d = pixel_direction(&view, x, y);
                    // The disc's rim is a pixel's rounding away from either side.
                    if d.angle_between(params.sun_direction) < 3.0 * SUN_ANGULAR_RADIUS + 0.03 {
                        continue;
                    }
                    let expected = ToneMapper::Clamp.display(params.radiance(d), 1.0) * 255.0;
                    let i = 4 * (y * SIZE + x) as usize;
                    let actual = Vec3::new(image.rgba[i] as f32, image.rgba[i + 1] as f32, image.rgba[i + 2] as f32);
                    let error = (actual - expected).abs().max_element();
                    worst = worst.max(error);
                    sum += error;
                    count += 1;
                    assert!(
                        error <= 5.0,
                        "sun {:?}, looking {forward}: pixel ({x}, {y}) is {actual}, the CPU's sky {expected}",
                        sky.sun_direction
                    );
                }
            }
        }
        let mean = sum / count as f32;
        assert!(mean < 0.6, "sun {:?}: mean error {mean} of 255", sky.sun_direction);
        println!("sun {:?}, reversed Z {reversed_z}: worst {worst}, mean {mean:.3} of 255", sky.sun_direction);
    }
    gpu.check_errors().expect("no validation error");
}

#[test]
fn the_suns_disc_is_drawn_where_the_sun_is() {
    let gpu = Gpu::headless().expect("a GPU");
    let mut renderer = Renderer::new(&gpu, &[], &[]);
    let sky = sky_with_sun(20.0, 60.0);
    let (settings, lighting) = settings(SkySource::Analytic, true);
    let sun = sky.sun_direction;
    let up = sun.cross(Vec3::Y).cross(sun).normalize();
    let toward_sun = view_along(sun, up, true);
    let plan =
        renderer.plan_lit(CameraKind::Chase, &toward_sun, &settings, &lighting, offscreen::FORMAT, lights_with(sky));
    let image = render(&gpu, &mut renderer, &plan);
    let centre = 4 * ((SIZE / 2) * SIZE + SIZE / 2) as usize;
    assert_eq!(image.rgba[centre..centre + 3], [255, 255, 255], "the disc is white at the centre");
    let corner = &image.rgba[..3];
    assert!(corner.iter().all(|&c| c < 250), "the sky around it is not: {corner:?}");
}

/// A face painted in one colour with its top-left quadrant white.
fn marked_face(color: [u8; 3]) -> TexelImage {
    let size = 16;
    let rgba = (0..size * size)
        .flat_map(|i| {
            let (x, y) = (i % size, i / size);
            let c = if x < size / 2 && y < size / 2 { [255, 255, 255] } else { color };
            [c[0], c[1], c[2], 255]
        })
        .collect();
    TexelImage { width: size, height: size, rgba }
}

/// The book's photographs are cube faces as GL (and Vulkan and WebGPU) define them: looking down
/// +X with +Y up, the screen's centre shows posx.jpg, and posx's top-left corner (its +Y, +Z
/// corner) is at the screen's top right, since +Z is to the right of a right-handed +X view.
/// Each face's first row is its top.
#[test]
fn the_photographed_faces_follow_the_cube_map_convention() {
    let gpu = Gpu::headless().expect("a GPU");
    let mut renderer = Renderer::new(&gpu, &[], &[]);
    let colors = [[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 0], [255, 0, 255], [0, 255, 255]];
    renderer.set_textures(TextureSet::ours().with_sky(colors.map(marked_face)));
    let (settings, lighting) = settings(SkySource::Textures, true);
    // Each face's view; in every one the face's first texel (s = t = 0, its +Y corner for the
    // side faces) lands in the screen's top right (the face table's sc and tc at s = t = 0).
    let views = [
        (Vec3::X, Vec3::Y),
        (-Vec3::X, Vec3::Y),
        (Vec3::Y, -Vec3::Z),
        (-Vec3::Y, Vec3::Z),
        (Vec3::Z, Vec3::Y),
        (-Vec3::Z, Vec3::Y),
    ];
    for (face, ((forward, up), color)) in views.into_iter().zip(colors).enumerate() {
        let view = view_along(forward, up, true);
        let plan = renderer.plan_lit(
            CameraKind::Chase,
            &view,
            &settings,
            &lighting,
            offscreen::FORMAT,
            SceneLights::default(),
        );
        assert!(plan.passes[0].draws.iter().any(|d| matches!(d, Draw::Sky { cube: None, .. })), "the photographs");
        let image = render(&gpu, &mut renderer, &plan);
        let at = |x: u32, y: u32| {
            let i = 4 * (y * SIZE + x) as usize;
            [image.rgba[i], image.rgba[i + 1], image.rgba[i + 2]]
        };
        let (near, far) = (SIZE / 4, 3 * SIZE / 4);
        assert_eq!(at(far, far), color, "face {face} looking {forward}: its colour");
        assert_eq!(at(far, near), [255, 255, 255], "face {face} looking {forward}: the marked corner, top right");
        assert_eq!(at(near, near), color, "face {face} looking {forward}: top left");
    }
    gpu.check_errors().expect("no validation error");
}

/// The bake runs once for a sun and is kept: the next frame bakes nothing and shows the same
/// pixels, even after a frame without a sky; a moved sun bakes again.
#[test]
fn the_baked_sky_is_kept_until_the_sun_moves() {
    let gpu = Gpu::headless().expect("a GPU");
    let mut renderer = Renderer::new(&gpu, &[], &[]);
    let (settings, lighting) = settings(SkySource::Analytic, true);
    let (_, view) = axis_views(true).remove(0);
    let sky = sky_with_sun(40.0, 10.0);
    let plan = |renderer: &Renderer, lighting: &Lighting, sky: Sky| {
        renderer.plan_lit(CameraKind::Chase, &view, &settings, lighting, offscreen::FORMAT, lights_with(sky))
    };
    let first_plan = plan(&renderer, &lighting, sky);
    let bake = 6 * nvmc_core::planner::SKY_CUBE_LEVELS as usize;
    assert_eq!(first_plan.passes.len(), bake + 1, "six faces baked with their mip levels, then the frame");
    let first = render(&gpu, &mut renderer, &first_plan);
    assert_eq!(renderer.baked_sky(), Some(sky));
    let off = Lighting { sky: SkySource::Off, ..lighting };
    let without_sky = plan(&renderer, &off, sky);
    render(&gpu, &mut renderer, &without_sky);
    let second_plan = plan(&renderer, &lighting, sky);
    assert_eq!(second_plan.passes.len(), 1, "nothing baked");
    let second = render(&gpu, &mut renderer, &second_plan);
    assert_eq!(second.rgba, first.rgba, "the kept cube shows the same sky");
    let moved = sky_with_sun(10.0, 10.0);
    assert_eq!(plan(&renderer, &lighting, moved).passes.len(), bake + 1);
}

/// A frame of one pixel draws the sky along its centre.
#[test]
fn a_one_pixel_sky_draws() {
    let gpu = Gpu::headless().expect("a GPU");
    let mut renderer = Renderer::new(&gpu, &[], &[]);
    let (settings, lighting) = settings(SkySource::Analytic, true);
    let settings = RenderSettings { width: 1, height: 1, ..settings };
    let (forward, view) = axis_views(true).remove(0);
    let sky = sky_with_sun(35.0, 30.0);
    let plan = renderer.plan_lit(CameraKind::Chase, &view, &settings, &lighting, offscreen::FORMAT, lights_with(sky));
    let image = render(&gpu, &mut renderer, &plan);
    let expected = ToneMapper::Clamp.display(sky.params().radiance(forward), 1.0) * 255.0;
    let actual = Vec3::new(image.rgba[0] as f32, image.rgba[1] as f32, image.rgba[2] as f32);
    assert!((actual - expected).abs().max_element() <= 5.0, "{actual} against {expected}");
    gpu.check_errors().expect("no validation error");
}

const SKY_VIEW: Tolerance = Tolerance { mean: 0.02, visible_share: 0.003 };

/// The default race in the full look through the day, from the photographer beside the road.
#[test]
fn goldens_through_the_day() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    for time in ["07:00", "12:00", "18:30", "23:00"] {
        let mut settings = Look::Full.settings();
        (settings.width, settings.height) = (320, 180);
        let lighting = settings.lighting.as_mut().expect("lit");
        lighting.lights.time_of_day = TimeOfDay::parse(time).unwrap();
        let shot = Shot::new(&renderer, &race, CameraKind::Photographer, 3.0, &settings);
        let image = shot.render(&gpu, &mut renderer).expect("render");
        assert_golden(&format!("sky-{}", time.replace(':', "")), &image, SKY_VIEW);
    }
}

/// A 20 m square facing `normal` with its centre at `centre`, counter-clockwise seen from its front.
fn square(centre: Vec3, normal: Vec3) -> nvmc_scene::mesh::Mesh {
    let across = if normal.y.abs() > 0.9 { Vec3::X } else { Vec3::Y };
    let t = across.cross(normal).normalize() * 10.0;
    let b = normal.cross(t);
    nvmc_scene::mesh::Mesh {
        positions: vec![centre - t - b, centre + t - b, centre + t + b, centre - t + b],
        normals: vec![normal; 4],
        uvs: vec![Vec2::ZERO; 4],
        indices: vec![0, 1, 2, 0, 2, 3],
        uvs1: Vec::new(),
        tangents: Vec::new(),
    }
}

/// `--ambient sky`: a white Lambert square lit by nothing but the sky shows the CPU's harmonics
/// along its normal, for a normal along each axis (the WGSL's basis in the CPU's order), and
/// more from above than from below.
#[test]
fn the_sky_ambient_is_the_cpu_irradiance_along_the_normal() {
    use nvmc_core::settings::AmbientSource;
    use nvmc_scene::material::{Material, ShadingModel};
    use nvmc_scene::world::{Drawable, Part};
    let gpu = Gpu::headless().expect("a GPU");
    let sky = sky_with_sun(35.0, 30.0);
    let irradiance = sky.params().irradiance();
    let lights = SceneLights { sun: None, ambient: Vec3::ZERO, sky, ..SceneLights::default() };
    let lighting = Lighting {
        model: ShadingModel::Lambert,
        ambient: AmbientSource::Sky,
        tone_mapper: ToneMapper::Clamp,
        ..Lighting::default()
    };
    let (settings, _) = settings(SkySource::Off, true);
    let white = Material { ambient: 0.5, diffuse: 0.0, ..Material::from_pbr([1.0; 3], 0.0, 0.5) };
    let mut seen = Vec::new();
    for normal in [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z] {
        let mut drawable = Drawable::new(Part::Buildings, square(EYE - 2.0 * normal, normal));
        (drawable.material, drawable.surface) = (white, None);
        let mut renderer = Renderer::new(&gpu, &[drawable], &[]);
        let up = if normal.y.abs() > 0.9 { Vec3::Z } else { Vec3::Y };
        let view = view_along(-normal, up, true);
        let plan = renderer.plan_lit(CameraKind::Chase, &view, &settings, &lighting, offscreen::FORMAT, lights.clone());
        let image = render(&gpu, &mut renderer, &plan);
        let centre = 4 * ((SIZE / 2) * SIZE + SIZE / 2) as usize;
        let actual = Vec3::new(image.rgba[centre] as f32, image.rgba[centre + 1] as f32, image.rgba[centre + 2] as f32);
        let expected = ToneMapper::Clamp.display(0.5 * irradiance.ambient(normal), 1.0) * 255.0;
        assert!((actual - expected).abs().max_element() <= 2.0, "facing {normal}: {actual} against {expected}");
        seen.push(actual);
    }
    assert!(seen[2].element_sum() > seen[3].element_sum() + 30.0, "above {} below {}", seen[2], seen[3]);
}

/// `--reflections static`: a chrome square on the car (a white metal, as smooth as a material
/// gets) lit by nothing shows the sky along the reflected view direction, the direction taken in
/// world space: looking straight down it shows the zenith, looking down at 45° the sky 45° up
/// on the far side. The world's squares reflect nothing.
#[test]
fn a_chrome_square_reflects_the_sky_along_the_reflected_view() {
    use nvmc_core::settings::Reflections;
    use nvmc_scene::material::{Material, ShadingModel};
    use nvmc_scene::world::{Drawable, Part};
    let gpu = Gpu::headless().expect("a GPU");
    let sky = sky_with_sun(35.0, 30.0);
    let params = sky.params();
    let lights = SceneLights { sun: None, ambient: Vec3::ZERO, sky, ..SceneLights::default() };
    let lighting = Lighting {
        model: ShadingModel::Ggx,
        sky: SkySource::Off,
        reflections: Reflections::Static,
        tone_mapper: ToneMapper::Clamp,
        ..Lighting::default()
    };
    let (settings, _) = settings(SkySource::Off, true);
    let chrome = Material { ambient: 0.0, ..Material::from_pbr([1.0; 3], 1.0, 0.0) };
    let square_at = |part| {
        let mut drawable = Drawable::new(part, square(EYE - 2.0 * Vec3::Y, Vec3::Y));
        (drawable.material, drawable.surface) = (chrome, None);
        drawable
    };
    for (forward, up) in [(-Vec3::Y, Vec3::Z), (Vec3::new(1.0, -1.0, 0.0).normalize(), Vec3::Y)] {
        let reflected = forward - 2.0 * forward.dot(Vec3::Y) * Vec3::Y;
        let view = view_along(forward, up, true);
        let centre = 4 * ((SIZE / 2) * SIZE + SIZE / 2) as usize;
        let pixel = |image: &Image| {
            Vec3::new(image.rgba[centre] as f32, image.rgba[centre + 1] as f32, image.rgba[centre + 2] as f32)
        };
        // On the car (its frame the identity here), the square reflects.
        let mut renderer = Renderer::new(&gpu, &[], &[square_at(Part::CarBody)]);
        let plan = renderer.plan_lit(CameraKind::Chase, &view, &settings, &lighting, offscreen::FORMAT, lights.clone());
        assert!(plan.pipelines().iter().any(|p| matches!(p, nvmc_core::plan::PipelineId::Lit(v) if v.reflects)));
        let actual = pixel(&render(&gpu, &mut renderer, &plan));
        let expected = ToneMapper::Clamp.display(params.radiance(reflected), 1.0) * 255.0;
        assert!(
            (actual - expected).abs().max_element() <= 6.0,
            "looking {forward}: {actual} against the sky's {expected}"
        );
        // In the world it does not.
        let mut renderer = Renderer::new(&gpu, &[square_at(Part::Buildings)], &[]);
        let plan = renderer.plan_lit(CameraKind::Chase, &view, &settings, &lighting, offscreen::FORMAT, lights.clone());
        assert_eq!(
            pixel(&render(&gpu, &mut renderer, &plan)),
            Vec3::ZERO,
            "looking {forward}: black without reflections"
        );
    }
    gpu.check_errors().expect("no validation error");
}

/// A square of `half` metres on a side's half at `centre`, facing `normal`, its sides along `a`
/// and `b` (with a × b = normal), counter-clockwise seen from its front.
fn patch(centre: Vec3, a: Vec3, b: Vec3, half: f32) -> nvmc_scene::mesh::Mesh {
    let (a, b) = (a * half, b * half);
    nvmc_scene::mesh::Mesh {
        positions: vec![centre - a - b, centre + a - b, centre + a + b, centre - a + b],
        normals: vec![a.cross(b).normalize(); 4],
        uvs: vec![Vec2::ZERO; 4],
        indices: vec![0, 1, 2, 0, 2, 3],
        uvs1: Vec::new(),
        tangents: Vec::new(),
    }
}

/// Book §7.7.4's on-the-fly cube, face by face: six walls around the probe (1.5 m above the
/// car's origin), each in four quadrants of their own colours, and a chrome square on the car.
/// Looking at the chrome so that the reflected view leans into each quadrant of each wall, the
/// pixel is that quadrant's colour: a face rendered upside down, mirrored or turned would show
/// a neighbour's.
#[test]
fn the_dynamic_cube_shows_every_wall_the_right_way_round() {
    use nvmc_core::settings::{ReflectionCube, Reflections};
    use nvmc_scene::material::{Material, ShadingModel};
    use nvmc_scene::world::{Drawable, Part};
    let gpu = Gpu::headless().expect("a GPU");
    let probe = Vec3::new(0.0, 1.5, 0.0);
    let axes = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
    // Two directions across each wall, and a colour per quadrant.
    let across = |n: Vec3| if n.y.abs() > 0.5 { (Vec3::X, Vec3::Z) } else { (Vec3::Y, n.cross(Vec3::Y).normalize()) };
    let color = |wall: usize, sa: f32, sb: f32| {
        [(wall as f32 + 1.0) / 7.0, if sa > 0.0 { 0.8 } else { 0.2 }, if sb > 0.0 { 0.7 } else { 0.1 }]
    };
    let signs = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)];
    let mut walls = Vec::new();
    for (wall, &n) in axes.iter().enumerate() {
        let (a, b) = across(n);
        for &(sa, sb) in &signs {
            // Facing the probe: its front is towards −n.
            let centre = probe + 5.0 * n + 2.5 * (sa * a + sb * b);
            let (front_a, front_b) = if a.cross(b).dot(-n) > 0.0 { (a, b) } else { (b, a) };
            let mut drawable = Drawable::new(Part::Buildings, patch(centre, front_a, front_b, 2.5));
            let unlit =
                Material { model: Some(ShadingModel::Unlit), ..Material::from_pbr(color(wall, sa, sb), 0.0, 0.5) };
            (drawable.material, drawable.surface) = (unlit, None);
            walls.push(drawable);
        }
    }
    let lighting = Lighting {
        model: ShadingModel::Ggx,
        sky: SkySource::Off,
        reflections: Reflections::Dynamic,
        reflection_cube: ReflectionCube { size: 64, faces_per_frame: 1, ..ReflectionCube::default() },
        tone_mapper: ToneMapper::Clamp,
        ..Lighting::default()
    };
    let lights = SceneLights { sun: None, ambient: Vec3::ZERO, ..SceneLights::default() };
    let (settings, _) = settings(SkySource::Off, true);
    let settings = RenderSettings { width: 16, height: 16, ..settings };
    let chrome = Material { ambient: 0.0, ..Material::from_pbr([1.0; 3], 1.0, 0.0) };
    for (wall, &n) in axes.iter().enumerate() {
        let (a, b) = across(n);
        let mut square = Drawable::new(Part::CarBody, square(probe, n));
        (square.material, square.surface) = (chrome, None);
        let mut renderer = Renderer::new(&gpu, &walls, &[square]);
        for &(sa, sb) in &signs {
            // Reflected about n, the view leans 0.4 into quadrant (sa, sb) of wall n.
            let forward = (-n + 0.4 * (sa * a + sb * b)).normalize();
            let up = if forward.cross(Vec3::Y).length() > 0.1 { Vec3::Y } else { Vec3::Z };
            let eye = probe - 2.0 * forward;
            let projection = Projection::Perspective { fov_y: 0.2, near: 0.05, far: 300.0 };
            let look = glam::camera::rh::view::look_to_mat4(eye, forward, up);
            let view = View { view_proj: projection.matrix(1.0, true) * look, car_frame: Mat4::IDENTITY, eye };
            let plan =
                renderer.plan_lit(CameraKind::Chase, &view, &settings, &lighting, offscreen::FORMAT, lights.clone());
            let image = render(&gpu, &mut renderer, &plan);
            let centre = 4 * (8 * 16 + 8) as usize;
            let actual =
                Vec3::new(image.rgba[centre] as f32, image.rgba[centre + 1] as f32, image.rgba[centre + 2] as f32);
            let expected = ToneMapper::Clamp.display(Vec3::from(color(wall, sa, sb)), 1.0) * 255.0;
            assert!(
                (actual - expected).abs().max_element() <= 3.0,
                "wall {n}, quadrant ({sa}, {sb}): {actual}, expected {expected}"
            );
        }
    }
    gpu.check_errors().expect("no validation error");
}

/// Car reflections (book §7.7.4) on the chase view of the default race at noon: the sky's cube,
/// and the cube rendered around the car (128², a face a frame, after a frame that renders all six).
#[test]
fn reflection_goldens_on_the_chase_view() {
    use nvmc_core::settings::Reflections;
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    for (name, reflections) in [("static", Reflections::Static), ("dynamic", Reflections::Dynamic)] {
        let mut settings = Look::Full.settings();
        (settings.width, settings.height) = (480, 270);
        settings.lighting.as_mut().expect("lit").reflections = reflections;
        let mut image = None;
        for _ in 0..2 {
            let shot = Shot::new(&renderer, &race, CameraKind::Chase, 3.0, &settings);
            image = Some(shot.render(&gpu, &mut renderer).expect("render"));
        }
        assert_golden(&format!("reflections-{name}-chase"), &image.unwrap(), SKY_VIEW);
    }
}

/// The load's warm-up draws (`Renderer::precompile`, which on a software rasteriser draws each
/// variant once) give reflecting variants the environment cube they read.
#[test]
fn reflecting_variants_warm_up_cleanly() {
    use nvmc_core::settings::Reflections;
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let mut settings = Look::Full.settings();
    (settings.width, settings.height) = (64, 36);
    settings.lighting.as_mut().expect("lit").reflections = Reflections::Dynamic;
    let shot = Shot::new(&renderer, &race, CameraKind::Chase, 3.0, &settings);
    let keys = shot.plan.pipeline_keys();
    assert!(keys.iter().any(|(id, _)| matches!(id, nvmc_core::plan::PipelineId::Lit(v) if v.reflects)));
    renderer.precompile(&gpu, &keys, settings.texturing.as_ref(), |_, _| {});
    gpu.check_errors().expect("no validation error");
}
