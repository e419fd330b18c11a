//! A race made ready to draw: its meshes on the GPU and the camera matrices of a frame. Shared
//! by the headless renderer, the window client, the tests and the benchmark.

use nvmc_scene::camera::{CameraKind, CameraView, Cameras};
use nvmc_scene::sim::Car;
use nvmc_scene::world::Drawable;
use nvmc_scene::{Race, lights, sim, world};

use crate::gpu::{Gpu, GpuError};
use crate::offscreen::{self, Image, OffscreenTarget};
use crate::plan::FramePlan;
use crate::plan::View;
use crate::renderer::Renderer;
use crate::settings::RenderSettings;

/// Uploads the race's static world and the car (`world::car_choice_drawables`).
pub fn renderer_for(gpu: &Gpu, race: &Race, car: &[Drawable]) -> Renderer {
    Renderer::new(gpu, &world::static_drawables(race), car)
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
