//! A race made ready to draw: its meshes on the GPU and the camera matrices of a frame. Shared
//! by the headless renderer, the window client, the tests and the benchmark.

use glam::Vec3;
use nvmc_scene::camera::{CameraKind, CameraView, Cameras};
use nvmc_scene::sim::Car;
use nvmc_scene::world::Drawable;
use nvmc_scene::{Race, lights, sim, world};

use crate::gpu::{Gpu, GpuError};
use crate::offscreen::{self, Image, OffscreenTarget};
use crate::plan::{FramePlan, PassFormat, PipelineId, View};
use crate::renderer::Renderer;
use crate::settings::RenderSettings;

/// Uploads the race's static world and the car (`world::car_choice_drawables`).
pub fn renderer_for(gpu: &Gpu, race: &Race, car: &[Drawable]) -> Renderer {
    let world = world::static_drawables(race);
    Renderer::with_lighting_cells(gpu, &world, &world::lighting_chunks(race, &world), car)
}

/// The main view of a frame seen through `camera` with the car where it is.
pub fn frame_view(camera: &CameraView, car: &Car, settings: &RenderSettings) -> View {
    View {
        view_proj: camera.projection.matrix(settings.aspect(), settings.reversed_z) * camera.view,
        car_frame: car.state.frame(),
        eye: camera.view.inverse().w_axis.truncate(),
    }
}

/// The plan of one frame: the chapters 2–5 look, or lit by the race's lights when the settings
/// ask for lighting.
pub fn plan_frame(
    renderer: &Renderer,
    race: &Race,
    camera: CameraKind,
    settings: &RenderSettings,
    color_format: wgpu::TextureFormat,
    view: &View,
) -> FramePlan {
    match &settings.lighting {
        None => renderer.plan(camera, view, settings, color_format),
        Some(lighting) => {
            let lights = lights::scene_lights(race, view.car_frame, &lighting.lights);
            renderer.plan_lit(camera, view, settings, lighting, color_format, lights)
        }
    }
}

/// The cameras of a headless shot: `camera` active, the photographer locked on the car so a
/// scripted drive stays in its picture.
pub fn headless_cameras(race: &Race, camera: CameraKind, car: &Car) -> Cameras {
    let mut cameras = Cameras::new(race);
    cameras.select(camera);
    cameras.photographer.locked = true;
    cameras.update(0.0, car.state.frame());
    cameras
}

/// One deterministic picture: the car driven by the scripted input for `time` seconds, seen
/// from `camera`.
pub struct Shot {
    pub plan: FramePlan,
    pub view: View,
    pub car: Car,
}

impl Shot {
    pub fn new(renderer: &Renderer, race: &Race, camera: CameraKind, time: f32, settings: &RenderSettings) -> Shot {
        let car = sim::simulate_scripted(race, time);
        let cameras = headless_cameras(race, camera, &car);
        let camera_view = cameras.view(car.state.frame(), race, settings.aspect());
        let view = frame_view(&camera_view, &car, settings);
        Shot { plan: plan_frame(renderer, race, camera, settings, offscreen::FORMAT, &view), view, car }
    }

    pub fn render(&self, gpu: &Gpu, renderer: &mut Renderer) -> Result<Image, GpuError> {
        let size = self.plan.output;
        let target = OffscreenTarget::new(gpu, size.width, size.height);
        target.render(gpu, renderer, &self.plan)
    }
}

/// How far apart, along the road, `lap_pipelines` plans its frames.
const LAP_SAMPLE_SPACING: f32 = 2.0;
/// Where across the road (0 the left curb, 1 the right) and at which angles to the road's
/// direction (radians) `lap_pipelines` puts the car: a driver is seldom on the centreline, and
/// the headlights sweep the cells beside the road in corners.
const LAP_ACROSS: [f32; 3] = [0.25, 0.5, 0.75];
const LAP_YAWS: [f32; 3] = [-0.15, 0.0, 0.15];

/// The pipelines a lap of `race` draws with: frames planned, not drawn, with the car on the road
/// every `LAP_SAMPLE_SPACING` metres heading about the way the race runs, seen from each of
/// `cameras`. Which lights reach a draw depends only on where the car and its headlights are, so
/// a car on the road meets these variants; `nvmc play` compiles them while the race loads.
pub fn lap_pipelines(
    renderer: &Renderer,
    race: &Race,
    cameras: &[CameraKind],
    settings: &RenderSettings,
    color_format: wgpu::TextureFormat,
) -> Vec<(PipelineId, PassFormat)> {
    let (left, right) = (&race.track.left, &race.track.right);
    let pairs = left.len().min(right.len());
    let mut keys = Vec::new();
    for index in 0..pairs {
        let next = (index + 1) % pairs;
        let centre = |i: usize| 0.5 * (left[i] + right[i]);
        let along = centre(next) - centre(index);
        let steps = (along.length() / LAP_SAMPLE_SPACING).ceil().max(1.0) as usize;
        let heading = along.x.atan2(along.z);
        for step in 0..steps {
            let t = step as f32 / steps as f32;
            let (l, r): (Vec3, Vec3) = (left[index].lerp(left[next], t), right[index].lerp(right[next], t));
            for (across, yaw) in LAP_ACROSS.iter().flat_map(|&a| LAP_YAWS.iter().map(move |&y| (a, y))) {
                let car = Car::new(race.car, l.lerp(r, across), heading + yaw);
                for &camera in cameras {
                    let views = headless_cameras(race, camera, &car);
                    let view = frame_view(&views.view(car.state.frame(), race, settings.aspect()), &car, settings);
                    for key in plan_frame(renderer, race, camera, settings, color_format, &view).pipeline_keys() {
                        if !keys.contains(&key) {
                            keys.push(key);
                        }
                    }
                }
            }
        }
    }
    keys
}
