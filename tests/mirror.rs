//! The car's mirror (book §7.6) on the GPU: the glass shows what a camera at the mirrored eye
//! sees (one-sided walls visible both ways: the mirrored pass winds the other way round), the
//! oblique near plane clips what stands between the mirrored eye and the glass, tiny frames and
//! mirrors draw, and goldens in the driver and chase views.
//!
//! Regenerate the goldens with `NVMC_UPDATE_GOLDEN=1 cargo test --release -p nvmc-tests --test mirror`.

use glam::{Mat4, Vec2, Vec3};
use nvmc_core::offscreen::{self, Image, OffscreenTarget};
use nvmc_core::plan::{FramePlan, View};
use nvmc_core::race_view::{self, Shot};
use nvmc_core::settings::{Look, MirrorSettings, ToneMapper};
use nvmc_core::{Gpu, Lighting, RenderSettings, Renderer};
use nvmc_scene::camera::{CameraKind, Projection};
use nvmc_scene::lights::SceneLights;
use nvmc_scene::material::{Material, ShadingModel};
use nvmc_scene::mirror::Mirror;
use nvmc_scene::world::{Drawable, Part};
use nvmc_tests::{Tolerance, assert_golden};

const SIZE: u32 = 64;
/// The eye, 3 m in front of a 6 m mirror that fills its view.
const EYE: Vec3 = Vec3::new(0.0, 1.5, 3.0);

fn big_mirror() -> Mirror {
    Mirror::facing(Vec3::new(0.0, 1.5, 0.0), Vec3::Z, 3.0, 3.0, false, 0.0)
}

/// A one-sided square of `half` metres a half side at `centre`, its sides along `a` and `b`,
/// facing a × b, in an unlit colour.
fn patch(centre: Vec3, a: Vec3, b: Vec3, half: f32, color: [f32; 3]) -> Drawable {
    let (a, b) = (a * half, b * half);
    let mesh = nvmc_scene::mesh::Mesh {
        positions: vec![centre - a - b, centre + a - b, centre + a + b, centre - a + b],
        normals: vec![a.cross(b).normalize(); 4],
        uvs: vec![Vec2::ZERO; 4],
        indices: vec![0, 1, 2, 0, 2, 3],
        uvs1: Vec::new(),
        tangents: Vec::new(),
    };
    let mut drawable = Drawable::new(Part::Buildings, mesh);
    let unlit = Material { model: Some(ShadingModel::Unlit), ..Material::from_pbr(color, 0.0, 0.5) };
    (drawable.material, drawable.surface) = (unlit, None);
    drawable
}

/// Behind the eye, what the mirror shows: a back wall in four colours, a floor and a left wall,
/// each one-sided and facing the mirror's side of the room.
fn room() -> Vec<Drawable> {
    let mut walls = Vec::new();
    for (i, (sx, sy)) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)].into_iter().enumerate() {
        let centre = Vec3::new(2.0 * sx, 1.5 + 2.0 * sy, 14.0);
        walls.push(patch(centre, -Vec3::X, Vec3::Y, 2.0, [0.2 + 0.2 * i as f32, 0.8 - 0.2 * i as f32, 0.3]));
    }
    walls.push(patch(Vec3::new(0.0, 0.0, 8.0), Vec3::X, -Vec3::Z, 6.0, [0.1, 0.3, 0.9]));
    walls.push(patch(Vec3::new(-4.0, 2.0, 8.0), Vec3::Y, Vec3::Z, 6.0, [0.9, 0.6, 0.1]));
    walls
}

fn settings(size: u32, mirror_size: u32) -> (RenderSettings, Lighting) {
    let lighting = Lighting {
        tone_mapper: ToneMapper::Clamp,
        mirror: MirrorSettings { on: true, size: mirror_size, ..MirrorSettings::default() },
        ..Lighting::default()
    };
    let settings = RenderSettings {
        width: size,
        height: size,
        edges: false,
        lighting: Some(lighting),
        ..RenderSettings::default()
    };
    (settings, lighting)
}

fn projection() -> Projection {
    Projection::Perspective { fov_y: std::f32::consts::FRAC_PI_4, near: 0.1, far: 300.0 }
}

/// A square view from `eye` along `forward`.
fn view_from(eye: Vec3, forward: Vec3) -> View {
    let look = glam::camera::rh::view::look_to_mat4(eye, forward, Vec3::Y);
    View { view_proj: projection().matrix(1.0, true) * look, car_frame: Mat4::IDENTITY, eye }
}

fn render(gpu: &Gpu, renderer: &mut Renderer, plan: &FramePlan) -> Image {
    let target = OffscreenTarget::new(gpu, plan.output.width, plan.output.height);
    target.render(gpu, renderer, plan).expect("render")
}

fn plan(renderer: &Renderer, view: &View, settings: &RenderSettings, lighting: &Lighting) -> FramePlan {
    let lights = SceneLights { sun: None, ..SceneLights::default() };
    renderer.plan_lit(CameraKind::Chase, view, settings, lighting, offscreen::FORMAT, lights)
}

fn shoot(gpu: &Gpu, renderer: &mut Renderer, view: &View, settings: &RenderSettings, lighting: &Lighting) -> Image {
    let plan = plan(renderer, view, settings, lighting);
    render(gpu, renderer, &plan)
}

fn pixel(image: &Image, x: u32, y: u32) -> [u8; 3] {
    let i = 4 * (y * image.width + x) as usize;
    [image.rgba[i], image.rgba[i + 1], image.rgba[i + 2]]
}

/// The mirror, filling the view with a texture of the frame's size, shows at each pixel what a
/// camera at the mirrored eye, looking along the mirrored view, sees at the horizontally flipped
/// pixel (a real camera's image is the mirrored camera's flipped). The walls are one-sided: the
/// mirrored pass must wind the other way round to see them at all.
#[test]
fn the_mirror_shows_what_a_camera_at_the_mirrored_eye_sees() {
    let gpu = Gpu::headless().expect("a GPU");
    let mut renderer = Renderer::new(&gpu, &room(), &[]);
    renderer.set_mirrors(&[big_mirror()]);
    let (settings, lighting) = settings(SIZE, SIZE);
    let view = view_from(EYE, -Vec3::Z);
    let mirrored_plan = plan(&renderer, &view, &settings, &lighting);
    assert!(mirrored_plan.passes.iter().any(|p| p.name == "mirror"), "{mirrored_plan}");
    let in_mirror = render(&gpu, &mut renderer, &mirrored_plan);
    // The mirrored eye, 3 m behind the glass, looking back through it.
    let direct = view_from(Vec3::new(0.0, 1.5, -3.0), Vec3::Z);
    let off = Lighting { mirror: MirrorSettings { on: false, ..lighting.mirror }, ..lighting };
    let direct = shoot(&gpu, &mut renderer, &direct, &settings, &off);
    let (mut compared, mut worst) = (0, 0u8);
    for y in 1..SIZE - 1 {
        for x in 1..SIZE - 1 {
            let flipped = SIZE - 1 - x;
            let here = pixel(&direct, flipped, y);
            // Where the direct image is the same colour around the pixel, both are exact.
            let uniform = (-1i32..=1).all(|dy| {
                (-1i32..=1).all(|dx| pixel(&direct, (flipped as i32 + dx) as u32, (y as i32 + dy) as u32) == here)
            });
            if !uniform {
                continue;
            }
            compared += 1;
            let seen = pixel(&in_mirror, x, y);
            let difference = (0..3).map(|c| seen[c].abs_diff(here[c])).max().unwrap();
            worst = worst.max(difference);
        }
    }
    assert!(compared > (SIZE * SIZE) as usize / 2, "only {compared} uniform pixels");
    assert!(worst <= 2, "the mirror differs from the mirrored camera by {worst}/255");
    // Every wall shows: a colour of each appears in the mirror.
    for wall in room() {
        let expected = ToneMapper::Clamp.display(Vec3::from(wall.material.base_color), 1.0) * 255.0;
        let found = in_mirror
            .rgba
            .chunks_exact(4)
            .any(|p| (Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32) - expected).abs().max_element() <= 3.0);
        assert!(found, "a wall of {expected} is missing from the mirror");
    }
    gpu.check_errors().expect("no validation error");
}

/// A box between the mirrored eye and the glass (where a wing mirror's car nose stands) is in
/// the mirrored camera's view, yet the mirror does not show it: its near plane is the glass.
#[test]
fn the_oblique_near_plane_clips_what_stands_between_the_mirrored_eye_and_the_glass() {
    let gpu = Gpu::headless().expect("a GPU");
    let red = [0.9, 0.05, 0.05];
    let centre = Vec3::new(0.0, 1.5, -1.5);
    let box_faces: Vec<Drawable> = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z]
        .into_iter()
        .map(|n| {
            let a = if n.y.abs() > 0.5 { Vec3::X } else { Vec3::Y };
            let b = n.cross(a);
            patch(centre + 0.5 * n, a, b, 0.5, red)
        })
        .collect();
    let (settings, lighting) = settings(SIZE, SIZE);
    let view = view_from(EYE, -Vec3::Z);
    let mut with_box = Renderer::new(&gpu, &[room(), box_faces].concat(), &[]);
    with_box.set_mirrors(&[big_mirror()]);
    let mut without = Renderer::new(&gpu, &room(), &[]);
    without.set_mirrors(&[big_mirror()]);
    let shown = shoot(&gpu, &mut with_box, &view, &settings, &lighting);
    let expected = shoot(&gpu, &mut without, &view, &settings, &lighting);
    assert_eq!(shown.rgba, expected.rgba, "the box shows in the mirror");
    // A camera at the mirrored eye with an ordinary near plane sees the box in the middle.
    let direct = view_from(Vec3::new(0.0, 1.5, -3.0), Vec3::Z);
    let off = Lighting { mirror: MirrorSettings { on: false, ..lighting.mirror }, ..lighting };
    let seen = shoot(&gpu, &mut with_box, &direct, &settings, &off);
    let middle = pixel(&seen, SIZE / 2, SIZE / 2);
    assert!(middle[0] > 200 && middle[1] < 80, "the box is not in the mirrored camera's view: {middle:?}");
    gpu.check_errors().expect("no validation error");
}

/// A 2×2 frame with the smallest mirror image, and the image every third frame: plans draw and
/// keep what they should.
#[test]
fn tiny_frames_and_stale_images_draw() {
    let gpu = Gpu::headless().expect("a GPU");
    let mut renderer = Renderer::new(&gpu, &room(), &[]);
    renderer.set_mirrors(&[big_mirror()]);
    let (settings, lighting) = settings(2, 1);
    assert_eq!(lighting.mirror.clamped().size, 32);
    let view = view_from(EYE, -Vec3::Z);
    let plan_2x2 = plan(&renderer, &view, &settings, &lighting);
    assert!(plan_2x2.lighting.as_ref().unwrap().mirror.is_some(), "{plan_2x2}");
    render(&gpu, &mut renderer, &plan_2x2);
    let (settings, mut lighting) = self::settings(SIZE, SIZE);
    lighting.mirror.interval = 3;
    let mut rendered = Vec::new();
    let mut images = Vec::new();
    for _ in 0..6 {
        let p = plan(&renderer, &view, &settings, &lighting);
        rendered.push(p.passes.iter().any(|pass| pass.name == "mirror"));
        images.push(render(&gpu, &mut renderer, &p));
    }
    assert_eq!(rendered, [true, false, false, true, false, false]);
    assert!(images.iter().all(|image| image.rgba == images[0].rgba), "a kept image shows the same");
    // Four samples a texel, resolved into the same texture: the walls' edges soften (the picture
    // changes) and nothing else (no clearly visible difference).
    lighting.mirror = MirrorSettings { msaa: 4, interval: 1, ..lighting.mirror };
    let p = plan(&renderer, &view, &settings, &lighting);
    assert!(p.textures.iter().any(|t| t.name == "mirror samples" && t.desc.samples == 4), "{p}");
    let multisampled = render(&gpu, &mut renderer, &p);
    let (stats, _) = nvmc_tests::flip(&images[0], &multisampled);
    assert!(multisampled.rgba != images[0].rgba && stats.visible_share == 0.0, "{stats:?}");
    gpu.check_errors().expect("no validation error");
}

const MIRROR_VIEW: Tolerance = Tolerance { mean: 0.02, visible_share: 0.003 };

/// The default race in the full look: the rear-view mirror from the driver's seat and the wing
/// mirror from the chase camera.
#[test]
fn goldens_in_the_driver_and_chase_views() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    for camera in [CameraKind::Driver, CameraKind::Chase] {
        let mut settings = Look::Full.settings();
        (settings.width, settings.height) = (480, 270);
        let shot = Shot::new(&renderer, &race, camera, 3.0, &settings);
        let shown = shot.plan.lighting.as_ref().and_then(|l| l.mirror).expect("a mirror");
        assert_eq!(shown.mirror.inside, camera == CameraKind::Driver);
        let image = shot.render(&gpu, &mut renderer).expect("render");
        assert_golden(&format!("mirror-{}", format!("{camera:?}").to_lowercase()), &image, MIRROR_VIEW);
    }
}
