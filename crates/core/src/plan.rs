//! The frame plan: which passes, targets, pipelines and draws a frame needs, derived from the
//! scene, the camera, the lights and the settings before anything executes. The renderer creates
//! only what a plan names.

use std::fmt;

use glam::{Mat4, Vec3};
use nvmc_scene::camera::CameraKind;
use nvmc_scene::lights::{LightKinds, LightList, SceneLights};
use nvmc_scene::material::ShadingModel;
use nvmc_scene::race::Aabb;
use nvmc_scene::world::Part;

use crate::lit::{self, LitVariant};
use crate::settings::{DepthPrecision, Lighting, RenderSettings, ToneMapper};

/// A render pipeline the renderer may need. Each maps to one WGSL entry-point pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PipelineId {
    /// Flat-coloured triangles pushed back by a depth bias so edges win (book §2.5.3).
    /// `masked`: only where the cockpit stencil is 0 (book §5.3.4).
    Fill { masked: bool },
    /// The book's edge list drawn as lines over the solids.
    Edges { masked: bool },
    /// The cabin drawn in screen space, writing its colour and stencil 1 (book §5.3.4).
    CockpitMask,
    /// The cabin writing stencil 1 only: the lit pass shades nothing behind it.
    CabinStencil,
    /// The cabin's colour over the tone-mapped frame, where display colours belong.
    CabinOverlay,
    /// The windshield band, alpha-blended over everything (book §5.3.4).
    Windshield,
    /// Depth only, no colour: the floor the benchmark compares against.
    DepthOnly,
    /// Lit solids in linear HDR (book chapter 6).
    Lit(LitVariant),
    /// HDR to display colours.
    Tonemap(ToneMapper),
}

impl fmt::Display for PipelineId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PipelineId::Lit(v) => {
                let c = v.lights;
                let sun = c.sun.then(|| "sun".to_owned());
                let counted = [(c.points, "point"), (c.spots, "spot"), (c.rects, "area")]
                    .into_iter()
                    .filter(|&(n, _)| n > 0)
                    .map(|(n, name)| format!("{n} {name}"));
                let kinds: Vec<String> = sun.into_iter().chain(counted).collect();
                let kinds = if kinds.is_empty() { "ambient only".to_owned() } else { kinds.join(" + ") };
                let area = if c.rects > 0 { format!(", area {}", v.area.name()) } else { String::new() };
                let masked = if v.masked { ", masked" } else { "" };
                write!(f, "Lit({}, {kinds}{area}{masked})", v.model)
            }
            PipelineId::Tonemap(operator) => write!(f, "Tonemap({})", operator.name()),
            other => write!(f, "{other:?}"),
        }
    }
}

/// Where a draw's model matrix comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Placement {
    /// Already in world space.
    World,
    /// In car space, moved by the car's frame.
    Car,
}

/// One mesh of the scene as the planner sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshSummary {
    pub part: Part,
    pub placement: Placement,
    pub triangles: u32,
    /// In the mesh's own space; None for an empty mesh.
    pub bounds: Option<Aabb>,
    /// The material's own reflection model, if it names one.
    pub model: Option<ShadingModel>,
}

/// What a frame will draw with which pipeline. `mesh` indexes the scene's meshes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Draw {
    Mesh {
        pipeline: PipelineId,
        mesh: usize,
    },
    /// The cockpit's cabin: `CockpitMask`, `CabinStencil` or `CabinOverlay`.
    Cabin {
        pipeline: PipelineId,
    },
    Windshield,
    /// A full-screen triangle that reads the HDR target.
    Tonemap(ToneMapper),
}

impl Draw {
    pub fn pipeline(&self) -> PipelineId {
        match *self {
            Draw::Mesh { pipeline, .. } | Draw::Cabin { pipeline } => pipeline,
            Draw::Windshield => PipelineId::Windshield,
            Draw::Tonemap(operator) => PipelineId::Tonemap(operator),
        }
    }
}

/// The attachments of one pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TargetPlan {
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    /// None for a depth-only pass.
    pub color: Option<wgpu::TextureFormat>,
    /// None for a pass that only draws in screen space.
    pub depth: Option<wgpu::TextureFormat>,
    /// A multisampled colour target resolved into the pass's output.
    pub resolve: bool,
    pub reversed_z: bool,
}

impl TargetPlan {
    /// The one colour target of a pipeline drawn into these targets (none for a depth-only pass).
    pub fn color_targets(
        &self,
        blend: Option<wgpu::BlendState>,
        write_mask: wgpu::ColorWrites,
    ) -> [Option<wgpu::ColorTargetState>; 1] {
        [self.color.map(|format| wgpu::ColorTargetState { format, blend, write_mask })]
    }
}

/// Where a pass's colour ends up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PassOutput {
    /// The caller's target: the offscreen image or the window.
    Frame,
    /// The renderer's 16-bit float target, read by the tone-mapping pass.
    Hdr,
}

/// The colour format lit passes shade into (linear, beyond 1).
pub const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// One render pass and its draws, in order.
#[derive(Clone, Debug, PartialEq)]
pub struct PassPlan {
    pub name: &'static str,
    pub targets: TargetPlan,
    pub output: PassOutput,
    pub clear_color: Option<[f64; 4]>,
    pub draws: Vec<Draw>,
}

/// What a lit frame uploads besides meshes: the lights, which of them reach each mesh, and the
/// tone-mapping parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct LightingPlan {
    pub settings: Lighting,
    pub lights: SceneLights,
    /// Per scene mesh (same index as `FramePlan::meshes`).
    pub reaching: Vec<LightList>,
    /// Lights that reach a draw but did not fit its light window: the farthest ones.
    pub left_out: usize,
}

#[derive(Clone, Debug, PartialEq)]
pub struct FramePlan {
    pub camera: CameraKind,
    pub passes: Vec<PassPlan>,
    /// A copy of the scene summary, so `--explain` can name what each draw is.
    pub meshes: Vec<MeshSummary>,
    /// None for the chapters 2–5 look.
    pub lighting: Option<LightingPlan>,
}

/// What the device can do that changes a plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capabilities {
    pub depth32_stencil8: bool,
}

/// The sky colour of the chapters 2–5 clients (display values).
pub const CLEAR_COLOR: [f64; 4] = [0.4, 0.6, 0.8, 1.0];

/// The sky of a lit frame (linear): the book's blue by day, fading to a dark blue at night.
pub fn sky_color(lights: &SceneLights) -> [f64; 4] {
    let day = nvmc_scene::material::srgb_to_linear;
    let blue = Vec3::new(day(CLEAR_COLOR[0] as f32), day(CLEAR_COLOR[1] as f32), day(CLEAR_COLOR[2] as f32));
    let night = Vec3::new(0.004, 0.006, 0.015);
    let daylight = lights.sun.map_or(0.0, |sun| (sun.color.max_element() / 0.9).clamp(0.0, 1.0));
    let sky = night.lerp(blue, daylight);
    [sky.x as f64, sky.y as f64, sky.z as f64, 1.0]
}

/// Where a frame is seen from: draws wholly outside its view are not planned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// World to clip space.
    pub view_proj: Mat4,
    /// Car space to world space.
    pub car_frame: Mat4,
}

impl View {
    /// Whether some of `mesh` may lie inside the view volume's four sides and in front of the
    /// eye. Each side is a plane in clip space (x = ±w, y = ±w, w = 0); a box is culled only when
    /// all eight corners lie beyond the same one, so the test never drops a visible mesh.
    pub fn may_see(&self, mesh: &MeshSummary) -> bool {
        let Some(bounds) = mesh.bounds else { return true };
        let to_clip = match mesh.placement {
            Placement::World => self.view_proj,
            Placement::Car => self.view_proj * self.car_frame,
        };
        let mut outside = [true; 5];
        for p in bounds.corners() {
            let c = to_clip * p.extend(1.0);
            let beyond = [c.x > c.w, c.x < -c.w, c.y > c.w, c.y < -c.w, c.w <= 0.0];
            for (side, b) in outside.iter_mut().zip(beyond) {
                *side &= b;
            }
        }
        !outside.contains(&true)
    }
}

impl FramePlan {
    /// Plans the chapters 2–5 look: flat solids, their edges, and for the driver camera the
    /// stencil-masked cockpit.
    pub fn flat(
        scene: &[MeshSummary],
        camera: CameraKind,
        view: &View,
        settings: &RenderSettings,
        caps: Capabilities,
        color_format: wgpu::TextureFormat,
    ) -> FramePlan {
        let cockpit = camera == CameraKind::Driver;
        let mut draws = Vec::new();
        if cockpit {
            draws.push(Draw::Cabin { pipeline: PipelineId::CockpitMask });
        }
        let order = visible_front_to_back(scene, cockpit, view);
        for &index in &order {
            draws.push(Draw::Mesh { pipeline: PipelineId::Fill { masked: cockpit }, mesh: index });
        }
        if settings.edges {
            for &index in &order {
                draws.push(Draw::Mesh { pipeline: PipelineId::Edges { masked: cockpit }, mesh: index });
            }
        }
        if cockpit {
            draws.push(Draw::Windshield);
        }
        FramePlan {
            camera,
            passes: vec![PassPlan {
                name: "main",
                targets: TargetPlan {
                    width: settings.width,
                    height: settings.height,
                    samples: settings.msaa,
                    color: Some(color_format),
                    depth: Some(depth_format(settings.depth, cockpit, caps)),
                    resolve: settings.msaa > 1,
                    reversed_z: settings.reversed_z,
                },
                output: PassOutput::Frame,
                clear_color: Some(CLEAR_COLOR),
                draws,
            }],
            meshes: scene.to_vec(),
            lighting: None,
        }
    }

    /// Plans a lit frame (book chapter 6): every visible mesh shaded in linear HDR by the lights
    /// that reach it, then tone-mapped into `color_format`. A draw's pipeline carries only the
    /// light kinds that reach that draw; the cockpit's cabin masks the lit pass and is drawn over
    /// the result.
    #[allow(clippy::too_many_arguments)]
    pub fn lit(
        scene: &[MeshSummary],
        camera: CameraKind,
        view: &View,
        settings: &RenderSettings,
        lighting: &Lighting,
        caps: Capabilities,
        color_format: wgpu::TextureFormat,
        lights: SceneLights,
    ) -> FramePlan {
        let cockpit = camera == CameraKind::Driver;
        let mut left_out = 0;
        let reaching: Vec<LightList> = scene
            .iter()
            .map(|mesh| {
                let Some(bounds) = mesh.bounds else { return LightList::default() };
                let mut list = match mesh.placement {
                    Placement::World => lights.reaching(&bounds),
                    Placement::Car => lights.reaching_placed(&bounds, view.car_frame),
                };
                // Each draw's lights must fit its uniform window (see `lit::LIGHT_WORDS`).
                left_out +=
                    list.keep_nearest(&lights, bounds.center(), lit::MAX_POINT_SPOTS_PER_DRAW, lit::MAX_RECTS_PER_DRAW);
                list
            })
            .collect();
        let mut draws = Vec::new();
        if cockpit {
            draws.push(Draw::Cabin { pipeline: PipelineId::CabinStencil });
        }
        for index in visible_front_to_back(scene, cockpit, view) {
            let model = scene[index].model.unwrap_or(lighting.model);
            // Each draw's pipeline has the code of the light kinds that reach it and no other:
            // llvmpipe runs both sides of a divergent branch, so unused light code still costs.
            let variant = LitVariant::new(model, reaching[index].counts(), lighting.area, cockpit);
            draws.push(Draw::Mesh { pipeline: PipelineId::Lit(variant), mesh: index });
        }
        let size = |samples, color, depth, resolve| TargetPlan {
            width: settings.width,
            height: settings.height,
            samples,
            color: Some(color),
            depth,
            resolve,
            reversed_z: settings.reversed_z,
        };
        let mut overlay = vec![Draw::Tonemap(lighting.tone_mapper)];
        if cockpit {
            overlay.extend([Draw::Cabin { pipeline: PipelineId::CabinOverlay }, Draw::Windshield]);
        }
        FramePlan {
            camera,
            passes: vec![
                PassPlan {
                    name: "lit",
                    targets: size(
                        settings.msaa,
                        HDR_FORMAT,
                        Some(depth_format(settings.depth, cockpit, caps)),
                        settings.msaa > 1,
                    ),
                    output: PassOutput::Hdr,
                    clear_color: Some(sky_color(&lights)),
                    draws,
                },
                PassPlan {
                    name: "tonemap",
                    targets: size(1, color_format, None, false),
                    output: PassOutput::Frame,
                    clear_color: None,
                    draws: overlay,
                },
            ],
            meshes: scene.to_vec(),
            lighting: Some(LightingPlan { settings: *lighting, lights, reaching, left_out }),
        }
    }

    /// The benchmark floor: the same geometry as `flat` for this camera, depth only.
    pub fn depth_only(
        scene: &[MeshSummary],
        camera: CameraKind,
        view: &View,
        settings: &RenderSettings,
        caps: Capabilities,
    ) -> FramePlan {
        let mut plan = FramePlan::flat(scene, camera, view, settings, caps, wgpu::TextureFormat::Rgba8UnormSrgb);
        let pass = &mut plan.passes[0];
        pass.draws = pass
            .draws
            .iter()
            .filter_map(|draw| match *draw {
                Draw::Mesh { pipeline: PipelineId::Fill { .. }, mesh } => {
                    Some(Draw::Mesh { pipeline: PipelineId::DepthOnly, mesh })
                }
                _ => None,
            })
            .collect();
        pass.name = "depth-only";
        pass.clear_color = None;
        pass.targets.color = None;
        pass.targets.resolve = false;
        pass.targets.depth = Some(depth_format(settings.depth, false, caps));
        plan
    }

    /// The first pass's targets: the size and sample count of the frame.
    pub fn main_targets(&self) -> &TargetPlan {
        &self.passes[0].targets
    }

    /// Every pipeline the plan uses, sorted, without repeats.
    pub fn pipelines(&self) -> Vec<PipelineId> {
        let mut ids: Vec<PipelineId> = self.passes.iter().flat_map(|p| p.draws.iter().map(Draw::pipeline)).collect();
        ids.sort();
        ids.dedup();
        ids
    }

    pub fn uses_stencil(&self) -> bool {
        self.passes.iter().any(|p| p.targets.depth.is_some_and(|d| d.has_stencil_aspect()))
    }

    pub fn uses_cockpit(&self) -> bool {
        self.passes.iter().flat_map(|p| &p.draws).any(|d| matches!(d, Draw::Cabin { .. } | Draw::Windshield))
    }

    pub fn uses_hdr(&self) -> bool {
        self.passes.iter().any(|p| p.output == PassOutput::Hdr)
    }

    /// Triangles rasterised by fill, lit and depth draws.
    pub fn triangles(&self) -> u64 {
        self.passes
            .iter()
            .flat_map(|p| &p.draws)
            .filter_map(|d| match *d {
                Draw::Mesh { pipeline: PipelineId::Fill { .. } | PipelineId::DepthOnly | PipelineId::Lit(_), mesh } => {
                    Some(self.meshes[mesh].triangles as u64)
                }
                _ => None,
            })
            .sum()
    }

    /// The light kinds the lit pipelines were built for (none for the chapters 2–5 look).
    pub fn light_kinds(&self) -> LightKinds {
        self.lighting.as_ref().map_or_else(LightKinds::default, |l| l.lights.kinds())
    }
}

/// The scene's meshes a camera sees, front to back. The driver sits inside the car: drawing its
/// own body would cover the view.
fn visible_front_to_back(scene: &[MeshSummary], cockpit: bool, view: &View) -> Vec<usize> {
    let visible = |m: &MeshSummary| !(cockpit && m.placement == Placement::Car) && m.triangles > 0 && view.may_see(m);
    let mut order: Vec<usize> = (0..scene.len()).filter(|&i| visible(&scene[i])).collect();
    order.sort_by_key(|&i| front_to_back_rank(scene[i].part));
    order
}

/// Opaque draws go roughly front to back: the car and small things beside the road first, the
/// road and then the ground that spans the whole view last, so the depth test rejects hidden
/// fragments before they are shaded (book §5.2: the z-buffer needs no order, but it pays for one).
fn front_to_back_rank(part: Part) -> u8 {
    match part {
        Part::CarBody | Part::CarWheels => 0,
        Part::Lamps | Part::TreeTrunks | Part::TreeCrowns => 1,
        Part::Buildings | Part::Tunnels => 2,
        Part::Road => 3,
        Part::Ground => 4,
    }
}

fn depth_format(precision: DepthPrecision, stencil: bool, caps: Capabilities) -> wgpu::TextureFormat {
    use wgpu::TextureFormat as F;
    match (precision, stencil) {
        (DepthPrecision::Fixed24, false) => F::Depth24Plus,
        (DepthPrecision::Fixed24, true) => F::Depth24PlusStencil8,
        (DepthPrecision::Float32, false) => F::Depth32Float,
        (DepthPrecision::Float32, true) if caps.depth32_stencil8 => F::Depth32FloatStencil8,
        // Without the feature, keep the stencil the cockpit needs and lose float depth.
        (DepthPrecision::Float32, true) => F::Depth24PlusStencil8,
    }
}

impl fmt::Display for FramePlan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let t = self.main_targets();
        writeln!(f, "frame plan: camera {:?}, {}x{}, {} sample(s)", self.camera, t.width, t.height, t.samples)?;
        if let Some(lighting) = &self.lighting {
            let l = &lighting.lights;
            writeln!(
                f,
                "  lights: sun {}, {} point, {} spot, {} area ({}); shading {}; tone mapping {}, exposure {}",
                if l.sun.is_some() { "on" } else { "off" },
                l.points.len(),
                l.spots.len(),
                l.rects.len(),
                lighting.settings.area.name(),
                lighting.settings.model,
                lighting.settings.tone_mapper.name(),
                lighting.settings.exposure,
            )?;
            if lighting.left_out > 0 {
                writeln!(
                    f,
                    "  {} light(s) left out where a draw is reached by more than {} point and spot lights or {} area lights",
                    lighting.left_out,
                    lit::MAX_POINT_SPOTS_PER_DRAW,
                    lit::MAX_RECTS_PER_DRAW
                )?;
            }
        }
        let pipelines: Vec<String> = self.pipelines().iter().map(PipelineId::to_string).collect();
        writeln!(f, "  pipelines: {}", pipelines.join(", "))?;
        for pass in &self.passes {
            let t = &pass.targets;
            write!(f, "  pass {:?} into {:?}: ", pass.name, pass.output)?;
            match t.color {
                Some(c) => write!(f, "colour {c:?}{}", if t.resolve { " (multisampled, resolved)" } else { "" })?,
                None => write!(f, "no colour")?,
            }
            match t.depth {
                Some(d) => {
                    let z = if t.reversed_z { "reversed-Z" } else { "standard Z" };
                    let stencil = if d.has_stencil_aspect() { ", stencil for the cockpit" } else { "" };
                    writeln!(f, ", depth {d:?} ({z}{stencil}), {} draw(s)", pass.draws.len())?
                }
                None => writeln!(f, ", no depth, {} draw(s)", pass.draws.len())?,
            }
            for draw in &pass.draws {
                match *draw {
                    Draw::Mesh { pipeline, mesh } => {
                        let m = &self.meshes[mesh];
                        write!(f, "    {pipeline} {:?} ({:?} space, {} triangles", m.part, m.placement, m.triangles)?;
                        match self.lighting.as_ref().map(|l| &l.reaching[mesh]) {
                            Some(list) => writeln!(
                                f,
                                ", evaluates {} light(s): sun {}, {} point, {} spot, {} area)",
                                list.len(),
                                if list.sun { 1 } else { 0 },
                                list.points.len(),
                                list.spots.len(),
                                list.rects.len()
                            )?,
                            None => writeln!(f, ")")?,
                        }
                    }
                    Draw::Cabin { pipeline } => writeln!(f, "    {pipeline} cabin (screen space)")?,
                    Draw::Windshield => writeln!(f, "    Windshield (screen space, alpha-blended)")?,
                    Draw::Tonemap(operator) => writeln!(f, "    Tonemap {} (full screen)", operator.name())?,
                }
            }
        }
        write!(f, "  total: {} triangles", self.triangles())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CAPS: Capabilities = Capabilities { depth32_stencil8: true };
    const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

    fn scene() -> Vec<MeshSummary> {
        vec![
            summary(Part::Ground, Placement::World, 2),
            summary(Part::Road, Placement::World, 160),
            summary(Part::CarBody, Placement::Car, 12),
        ]
    }

    fn summary(part: Part, placement: Placement, triangles: u32) -> MeshSummary {
        let bounds = Some(Aabb { min: Vec3::splat(-1.0), max: Vec3::splat(1.0) });
        MeshSummary { part, placement, triangles, bounds, model: None }
    }

    /// A view that takes in every test mesh: the whole scene shrunk into the middle of clip space.
    fn everything() -> View {
        View { view_proj: Mat4::from_scale(Vec3::splat(1e-3)), car_frame: Mat4::IDENTITY }
    }

    fn plan(camera: CameraKind, settings: RenderSettings) -> FramePlan {
        FramePlan::flat(&scene(), camera, &everything(), &settings, CAPS, FORMAT)
    }

    #[test]
    fn no_stencil_or_cockpit_without_the_driver_camera() {
        for camera in [CameraKind::Top, CameraKind::Chase, CameraKind::Photographer, CameraKind::Observer] {
            let p = plan(camera, RenderSettings::default());
            assert!(!p.uses_stencil(), "{camera:?}: {:?}", p.main_targets().depth);
            assert!(!p.uses_cockpit(), "{camera:?}");
            assert!(
                p.pipelines()
                    .iter()
                    .all(|id| matches!(id, PipelineId::Fill { masked: false } | PipelineId::Edges { masked: false }))
            );
        }
    }

    #[test]
    fn the_driver_camera_masks_the_scene_with_the_cabin() {
        let p = plan(CameraKind::Driver, RenderSettings::default());
        assert!(p.uses_stencil());
        assert_eq!(p.main_targets().depth, Some(wgpu::TextureFormat::Depth32FloatStencil8));
        let draws = &p.passes[0].draws;
        assert_eq!(
            draws.first(),
            Some(&Draw::Cabin { pipeline: PipelineId::CockpitMask }),
            "the cabin writes the stencil before anything else"
        );
        assert_eq!(draws.last(), Some(&Draw::Windshield), "the windshield blends over everything");
        assert!(
            draws[1..draws.len() - 1].iter().all(|d| matches!(
                d.pipeline(),
                PipelineId::Fill { masked: true } | PipelineId::Edges { masked: true }
            ))
        );
        // The player's own car is not drawn from inside it.
        assert!(!draws.iter().any(|d| matches!(d, Draw::Mesh { mesh: 2, .. })));
        // Without the float-stencil feature the stencil survives and the depth falls back.
        let fallback = FramePlan::flat(
            &scene(),
            CameraKind::Driver,
            &everything(),
            &RenderSettings::default(),
            Capabilities { depth32_stencil8: false },
            FORMAT,
        );
        assert_eq!(fallback.main_targets().depth, Some(wgpu::TextureFormat::Depth24PlusStencil8));
    }

    #[test]
    fn settings_pick_depth_format_samples_and_edges() {
        let p = plan(
            CameraKind::Chase,
            RenderSettings { depth: DepthPrecision::Fixed24, msaa: 4, edges: false, ..Default::default() },
        );
        assert_eq!(p.main_targets().depth, Some(wgpu::TextureFormat::Depth24Plus));
        assert_eq!((p.main_targets().samples, p.main_targets().resolve), (4, true));
        assert_eq!(p.pipelines(), vec![PipelineId::Fill { masked: false }]);
        let single = plan(CameraKind::Chase, RenderSettings::default());
        assert!(!single.main_targets().resolve);
        assert_eq!(single.main_targets().depth, Some(wgpu::TextureFormat::Depth32Float));
        assert_eq!(single.passes[0].draws.len(), 6, "a fill and an edge draw per mesh");
    }

    #[test]
    fn only_meshes_the_scene_has_are_drawn() {
        let mut meshes = scene();
        meshes[1].triangles = 0;
        let p = FramePlan::flat(&meshes, CameraKind::Chase, &everything(), &RenderSettings::default(), CAPS, FORMAT);
        assert!(!p.passes[0].draws.iter().any(|d| matches!(d, Draw::Mesh { mesh: 1, .. })));
        assert_eq!(p.triangles(), 14);
        assert!(
            FramePlan::flat(&[], CameraKind::Chase, &everything(), &RenderSettings::default(), CAPS, FORMAT).passes[0]
                .draws
                .is_empty()
        );
    }

    #[test]
    fn the_depth_only_floor_draws_the_same_triangles_without_colour() {
        for camera in CameraKind::ALL {
            let full = plan(camera, RenderSettings::default());
            let floor = FramePlan::depth_only(&scene(), camera, &everything(), &RenderSettings::default(), CAPS);
            assert_eq!(floor.main_targets().color, None);
            assert_eq!(floor.pipelines(), vec![PipelineId::DepthOnly]);
            assert_eq!(floor.triangles(), full.triangles(), "{camera:?}");
            assert!(!floor.uses_stencil());
        }
    }

    #[test]
    fn explain_names_every_draw() {
        let text = plan(CameraKind::Driver, RenderSettings::default()).to_string();
        for needle in
            ["camera Driver", "Depth32FloatStencil8", "CockpitMask", "Windshield", "Road", "total: 162 triangles"]
        {
            assert!(text.contains(needle), "missing {needle:?} in:\n{text}");
        }
    }

    fn lit_plan(camera: CameraKind, lights: SceneLights, car_frame: Mat4) -> FramePlan {
        let settings = RenderSettings::default();
        let view = View { car_frame, ..everything() };
        FramePlan::lit(&scene(), camera, &view, &settings, &Lighting::default(), CAPS, FORMAT, lights)
    }

    fn lamp_at(position: Vec3) -> nvmc_scene::lights::PointLight {
        nvmc_scene::lights::PointLight { position, color: Vec3::ONE, range: 5.0 }
    }

    #[test]
    fn a_lit_frame_shades_into_hdr_then_tone_maps() {
        let lights = SceneLights { points: vec![lamp_at(Vec3::ZERO)], ..Default::default() };
        let p = lit_plan(CameraKind::Chase, lights, Mat4::IDENTITY);
        assert_eq!(p.passes.len(), 2);
        let (lit, tonemap) = (&p.passes[0], &p.passes[1]);
        assert_eq!((lit.output, lit.targets.color), (PassOutput::Hdr, Some(HDR_FORMAT)));
        assert!(lit.targets.depth.is_some());
        assert_eq!((tonemap.output, tonemap.targets.depth, tonemap.targets.samples), (PassOutput::Frame, None, 1));
        assert_eq!(tonemap.draws, vec![Draw::Tonemap(Lighting::default().tone_mapper)]);
        // One lamp and no sun: the pipelines carry the point-light path only.
        let only_points = LightKinds { point: true, ..Default::default() };
        assert_eq!(p.light_kinds(), only_points);
        assert!(p.pipelines().iter().all(|id| match id {
            PipelineId::Lit(v) => v.lights.kinds() == only_points,
            PipelineId::Tonemap(_) => true,
            _ => false,
        }));
        assert!(p.to_string().contains("Lit(phong, 1 point)"), "{p}");
    }

    #[test]
    fn the_lit_driver_view_masks_the_hdr_pass_and_draws_the_cabin_after_tone_mapping() {
        let p = lit_plan(CameraKind::Driver, SceneLights::default(), Mat4::IDENTITY);
        assert_eq!(p.passes[0].draws.first(), Some(&Draw::Cabin { pipeline: PipelineId::CabinStencil }));
        assert!(p.passes[0].targets.depth.is_some_and(|d| d.has_stencil_aspect()));
        let overlay = &p.passes[1].draws;
        assert_eq!(overlay[1..], [Draw::Cabin { pipeline: PipelineId::CabinOverlay }, Draw::Windshield]);
        assert!(!p.pipelines().contains(&PipelineId::CockpitMask));
    }

    /// Car meshes are in car space: a lamp reaches the car only where the car's frame puts it.
    #[test]
    fn car_meshes_are_assigned_lights_where_the_car_is() {
        let lights = SceneLights { points: vec![lamp_at(Vec3::new(100.0, 0.0, 0.0))], ..Default::default() };
        let car = 2;
        let at_origin = lit_plan(CameraKind::Chase, lights.clone(), Mat4::IDENTITY);
        assert!(at_origin.lighting.as_ref().unwrap().reaching[car].points.is_empty());
        let moved = lit_plan(CameraKind::Chase, lights, Mat4::from_translation(Vec3::new(98.0, 0.0, 0.0)));
        let lighting = moved.lighting.as_ref().unwrap();
        assert_eq!(lighting.reaching[car].points, vec![0]);
        assert!(lighting.reaching[0].points.is_empty(), "the world's ground near the origin stays unlit");
    }

    /// A draw's pipeline holds only the light kinds that reach that draw.
    #[test]
    fn each_draw_compiles_only_the_lights_that_reach_it() {
        let lights = SceneLights { points: vec![lamp_at(Vec3::new(100.0, 0.0, 0.0))], ..Default::default() };
        let moved = Mat4::from_translation(Vec3::new(98.0, 0.0, 0.0));
        let p = lit_plan(CameraKind::Chase, lights, moved);
        let kinds_of = |mesh: usize| {
            p.passes[0].draws.iter().find_map(|d| match *d {
                Draw::Mesh { pipeline: PipelineId::Lit(v), mesh: m } if m == mesh => Some(v.lights.kinds()),
                _ => None,
            })
        };
        assert_eq!(kinds_of(2), Some(LightKinds { point: true, ..Default::default() }), "the car is near the lamp");
        assert_eq!(kinds_of(0), Some(LightKinds::default()), "the ground at the origin has no light code");
        assert_eq!(p.light_kinds(), LightKinds { point: true, ..Default::default() });
    }

    /// A draw's lights fit its uniform window: beyond the limit the farthest are left out, and
    /// `--explain` says so.
    #[test]
    fn a_draw_reached_by_too_many_lamps_keeps_the_nearest() {
        let extra = 5;
        let lamps = (0..lit::MAX_POINT_SPOTS_PER_DRAW + extra).map(|i| lamp_at(Vec3::new(0.001 * i as f32, 0.0, 0.0)));
        let lights = SceneLights { points: lamps.collect(), ..Default::default() };
        let p = lit_plan(CameraKind::Chase, lights, Mat4::IDENTITY);
        let lighting = p.lighting.as_ref().unwrap();
        assert!(lighting.reaching.iter().all(|list| list.points.len() <= lit::MAX_POINT_SPOTS_PER_DRAW));
        let kept = &lighting.reaching[0].points;
        assert_eq!(kept.len(), lit::MAX_POINT_SPOTS_PER_DRAW);
        assert_eq!(*kept, (0..lit::MAX_POINT_SPOTS_PER_DRAW as u32).collect::<Vec<_>>(), "the nearest, in order");
        assert_eq!(lighting.left_out, extra * lighting.reaching.len());
        assert!(p.to_string().contains(&format!("{} light(s) left out", lighting.left_out)), "{p}");
        let within = lit_plan(
            CameraKind::Chase,
            SceneLights { points: vec![lamp_at(Vec3::ZERO)], ..Default::default() },
            Mat4::IDENTITY,
        );
        assert_eq!(within.lighting.as_ref().unwrap().left_out, 0);
        assert!(!within.to_string().contains("left out"));
    }

    /// Draws wholly behind the eye or beside the view are not planned; anything that reaches
    /// into the view is, even when all its corners lie outside it.
    #[test]
    fn draws_outside_the_view_are_culled() {
        let projection = glam::camera::rh::proj::directx::perspective(60f32.to_radians(), 16.0 / 9.0, 0.1, 1000.0);
        let look = glam::camera::rh::view::look_at_mat4(Vec3::ZERO, Vec3::NEG_Z, Vec3::Y);
        let view = View { view_proj: projection * look, car_frame: Mat4::from_translation(Vec3::new(0.0, 0.0, 20.0)) };
        let at = |centre: Vec3, half: Vec3, placement| MeshSummary {
            part: Part::Buildings,
            placement,
            triangles: 12,
            bounds: Some(Aabb { min: centre - half, max: centre + half }),
            model: None,
        };
        let cube = Vec3::ONE;
        assert!(view.may_see(&at(Vec3::new(0.0, 0.0, -10.0), cube, Placement::World)), "ahead");
        assert!(!view.may_see(&at(Vec3::new(0.0, 0.0, 10.0), cube, Placement::World)), "behind the eye");
        assert!(!view.may_see(&at(Vec3::new(50.0, 0.0, -10.0), cube, Placement::World)), "far to the right");
        assert!(!view.may_see(&at(Vec3::new(0.0, 40.0, -10.0), cube, Placement::World)), "far above");
        // A wall across the whole view, its corners all outside it.
        assert!(view.may_see(&at(Vec3::new(0.0, 0.0, -5.0), Vec3::new(100.0, 100.0, 0.1), Placement::World)));
        // A ground plane under the eye reaching far ahead and behind.
        assert!(view.may_see(&at(Vec3::new(0.0, -1.5, 0.0), Vec3::new(500.0, 0.0, 500.0), Placement::World)));
        // The car's frame puts its box 20 m behind the eye.
        assert!(!view.may_see(&at(Vec3::ZERO, cube, Placement::Car)));
        assert!(view.may_see(&at(Vec3::new(0.0, 0.0, -30.0), cube, Placement::Car)));
        let scene = [
            at(Vec3::new(0.0, 0.0, -10.0), cube, Placement::World),
            at(Vec3::new(0.0, 0.0, 10.0), cube, Placement::World),
        ];
        let p = FramePlan::flat(&scene, CameraKind::Chase, &view, &RenderSettings::default(), CAPS, FORMAT);
        assert!(p.passes[0].draws.iter().all(|d| matches!(d, Draw::Mesh { mesh: 0, .. })), "{p}");
    }
}
