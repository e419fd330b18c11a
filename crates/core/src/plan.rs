//! The frame plan: which targets, pipelines and draws a frame needs, derived from the scene, the
//! camera and the settings before anything executes. The renderer creates only what a plan names.

use std::fmt;

use nvmc_scene::camera::CameraKind;
use nvmc_scene::world::Part;

use crate::settings::{DepthPrecision, RenderSettings};

/// A render pipeline the renderer may need. Each maps to one WGSL entry-point pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PipelineId {
    /// Flat-coloured triangles pushed back by a depth bias so edges win (book §2.5.3).
    /// `masked`: only where the cockpit stencil is 0 (book §5.3.4).
    Fill { masked: bool },
    /// The book's edge list drawn as lines over the solids.
    Edges { masked: bool },
    /// The cabin drawn in screen space, writing stencil 1 (book §5.3.4).
    CockpitMask,
    /// The windshield band, alpha-blended over everything (book §5.3.4).
    Windshield,
    /// Depth only, no colour: the floor the benchmark compares against.
    DepthOnly,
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
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeshSummary {
    pub part: Part,
    pub placement: Placement,
    pub triangles: u32,
}

/// What a frame will draw with which pipeline. `mesh` indexes the scene's meshes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Draw {
    Mesh { pipeline: PipelineId, mesh: usize },
    Cabin,
    Windshield,
}

impl Draw {
    pub fn pipeline(&self) -> PipelineId {
        match *self {
            Draw::Mesh { pipeline, .. } => pipeline,
            Draw::Cabin => PipelineId::CockpitMask,
            Draw::Windshield => PipelineId::Windshield,
        }
    }
}

/// The render targets of a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TargetPlan {
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    /// None for a depth-only frame.
    pub color: Option<wgpu::TextureFormat>,
    pub depth: wgpu::TextureFormat,
    /// A multisampled colour target resolved into the output.
    pub resolve: bool,
    pub reversed_z: bool,
}

/// One render pass and its draws, in order.
#[derive(Clone, Debug, PartialEq)]
pub struct PassPlan {
    pub name: &'static str,
    pub clear_color: Option<[f64; 4]>,
    pub draws: Vec<Draw>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct FramePlan {
    pub camera: CameraKind,
    pub targets: TargetPlan,
    pub passes: Vec<PassPlan>,
    /// A copy of the scene summary, so `--explain` can name what each draw is.
    pub meshes: Vec<MeshSummary>,
}

/// What the device can do that changes a plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capabilities {
    pub depth32_stencil8: bool,
}

/// The sky colour of the chapters 2–5 clients.
pub const CLEAR_COLOR: [f64; 4] = [0.4, 0.6, 0.8, 1.0];

impl FramePlan {
    /// Plans the chapters 2–5 look: flat solids, their edges, and for the driver camera the
    /// stencil-masked cockpit.
    pub fn flat(
        scene: &[MeshSummary],
        camera: CameraKind,
        settings: &RenderSettings,
        caps: Capabilities,
        color_format: wgpu::TextureFormat,
    ) -> FramePlan {
        let cockpit = camera == CameraKind::Driver;
        let mut draws = Vec::new();
        if cockpit {
            draws.push(Draw::Cabin);
        }
        // The driver sits inside the car: drawing its own body would cover the view.
        let visible = |m: &MeshSummary| !(cockpit && m.placement == Placement::Car) && m.triangles > 0;
        let mut order: Vec<usize> = (0..scene.len()).filter(|&i| visible(&scene[i])).collect();
        order.sort_by_key(|&i| front_to_back_rank(scene[i].part));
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
            targets: TargetPlan {
                width: settings.width,
                height: settings.height,
                samples: settings.msaa,
                color: Some(color_format),
                depth: depth_format(settings.depth, cockpit, caps),
                resolve: settings.msaa > 1,
                reversed_z: settings.reversed_z,
            },
            passes: vec![PassPlan { name: "main", clear_color: Some(CLEAR_COLOR), draws }],
            meshes: scene.to_vec(),
        }
    }

    /// The benchmark floor: the same geometry as `flat` for this camera, depth only.
    pub fn depth_only(
        scene: &[MeshSummary],
        camera: CameraKind,
        settings: &RenderSettings,
        caps: Capabilities,
    ) -> FramePlan {
        let mut plan = FramePlan::flat(scene, camera, settings, caps, wgpu::TextureFormat::Rgba8UnormSrgb);
        let mut draws = Vec::new();
        for draw in &plan.passes[0].draws {
            if let Draw::Mesh { pipeline: PipelineId::Fill { .. }, mesh } = *draw {
                draws.push(Draw::Mesh { pipeline: PipelineId::DepthOnly, mesh });
            }
        }
        plan.targets.color = None;
        plan.targets.resolve = false;
        plan.targets.depth = depth_format(settings.depth, false, caps);
        plan.passes = vec![PassPlan { name: "depth-only", clear_color: None, draws }];
        plan
    }

    /// Every pipeline the plan uses, sorted, without repeats.
    pub fn pipelines(&self) -> Vec<PipelineId> {
        let mut ids: Vec<PipelineId> = self.passes.iter().flat_map(|p| p.draws.iter().map(Draw::pipeline)).collect();
        ids.sort();
        ids.dedup();
        ids
    }

    pub fn uses_stencil(&self) -> bool {
        self.targets.depth.has_stencil_aspect()
    }

    pub fn uses_cockpit(&self) -> bool {
        self.pipelines().iter().any(|p| matches!(p, PipelineId::CockpitMask | PipelineId::Windshield))
    }

    /// Triangles rasterised by fill and depth draws.
    pub fn triangles(&self) -> u64 {
        self.passes
            .iter()
            .flat_map(|p| &p.draws)
            .filter_map(|d| match *d {
                Draw::Mesh { pipeline: PipelineId::Fill { .. } | PipelineId::DepthOnly, mesh } => {
                    Some(self.meshes[mesh].triangles as u64)
                }
                _ => None,
            })
            .sum()
    }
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
        let t = &self.targets;
        writeln!(f, "frame plan: camera {:?}, {}x{}, {} sample(s)", self.camera, t.width, t.height, t.samples)?;
        match t.color {
            Some(c) => {
                writeln!(f, "  colour target: {c:?}{}", if t.resolve { ", multisampled, resolved" } else { "" })?
            }
            None => writeln!(f, "  colour target: none")?,
        }
        let z = if t.reversed_z { "reversed-Z" } else { "standard Z" };
        writeln!(
            f,
            "  depth target: {:?} ({z}{})",
            t.depth,
            if self.uses_stencil() { ", stencil for the cockpit" } else { "" }
        )?;
        writeln!(f, "  pipelines: {:?}", self.pipelines())?;
        for pass in &self.passes {
            writeln!(f, "  pass {:?}: {} draw(s)", pass.name, pass.draws.len())?;
            for draw in &pass.draws {
                match *draw {
                    Draw::Mesh { pipeline, mesh } => {
                        let m = &self.meshes[mesh];
                        writeln!(
                            f,
                            "    {pipeline:?} {:?} ({:?} space, {} triangles)",
                            m.part, m.placement, m.triangles
                        )?
                    }
                    Draw::Cabin => writeln!(f, "    CockpitMask cabin (screen space, writes stencil 1)")?,
                    Draw::Windshield => writeln!(f, "    Windshield (screen space, alpha-blended)")?,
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
            MeshSummary { part: Part::Ground, placement: Placement::World, triangles: 2 },
            MeshSummary { part: Part::Road, placement: Placement::World, triangles: 160 },
            MeshSummary { part: Part::CarBody, placement: Placement::Car, triangles: 12 },
        ]
    }

    fn plan(camera: CameraKind, settings: RenderSettings) -> FramePlan {
        FramePlan::flat(&scene(), camera, &settings, CAPS, FORMAT)
    }

    #[test]
    fn no_stencil_or_cockpit_without_the_driver_camera() {
        for camera in [CameraKind::Top, CameraKind::Chase, CameraKind::Photographer, CameraKind::Observer] {
            let p = plan(camera, RenderSettings::default());
            assert!(!p.uses_stencil(), "{camera:?}: {:?}", p.targets.depth);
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
        assert_eq!(p.targets.depth, wgpu::TextureFormat::Depth32FloatStencil8);
        let draws = &p.passes[0].draws;
        assert_eq!(draws.first(), Some(&Draw::Cabin), "the cabin writes the stencil before anything else");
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
            &RenderSettings::default(),
            Capabilities { depth32_stencil8: false },
            FORMAT,
        );
        assert_eq!(fallback.targets.depth, wgpu::TextureFormat::Depth24PlusStencil8);
    }

    #[test]
    fn settings_pick_depth_format_samples_and_edges() {
        let p = plan(
            CameraKind::Chase,
            RenderSettings { depth: DepthPrecision::Fixed24, msaa: 4, edges: false, ..Default::default() },
        );
        assert_eq!(p.targets.depth, wgpu::TextureFormat::Depth24Plus);
        assert_eq!((p.targets.samples, p.targets.resolve), (4, true));
        assert_eq!(p.pipelines(), vec![PipelineId::Fill { masked: false }]);
        let single = plan(CameraKind::Chase, RenderSettings::default());
        assert!(!single.targets.resolve);
        assert_eq!(single.targets.depth, wgpu::TextureFormat::Depth32Float);
        assert_eq!(single.passes[0].draws.len(), 6, "a fill and an edge draw per mesh");
    }

    #[test]
    fn only_meshes_the_scene_has_are_drawn() {
        let mut meshes = scene();
        meshes[1].triangles = 0;
        let p = FramePlan::flat(&meshes, CameraKind::Chase, &RenderSettings::default(), CAPS, FORMAT);
        assert!(!p.passes[0].draws.iter().any(|d| matches!(d, Draw::Mesh { mesh: 1, .. })));
        assert_eq!(p.triangles(), 14);
        assert!(
            FramePlan::flat(&[], CameraKind::Chase, &RenderSettings::default(), CAPS, FORMAT).passes[0]
                .draws
                .is_empty()
        );
    }

    #[test]
    fn the_depth_only_floor_draws_the_same_triangles_without_colour() {
        for camera in CameraKind::ALL {
            let full = plan(camera, RenderSettings::default());
            let floor = FramePlan::depth_only(&scene(), camera, &RenderSettings::default(), CAPS);
            assert_eq!(floor.targets.color, None);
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
}
