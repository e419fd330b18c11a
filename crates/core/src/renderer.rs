//! Executes frame plans: owns the mesh store, the texture pool, the pipelines (keyed by what
//! they depend on, never the frame size) and each pass module's resources, and creates on first
//! use exactly what a plan names.
//!
//! Colour targets hold display values (sRGB-encoded, in a `…Unorm` format), as the book's WebGL
//! canvas does. The chapters 2–5 look has only flat colours, which are display values already, so
//! nothing is encoded per pixel: on lavapipe an `…Srgb` target's per-pixel encoding made the
//! flat frame about 1.6x slower. Blending and MSAA resolves therefore mix display values, as in
//! the book's client; passes that shade in linear light encode when they write.

use std::collections::{HashMap, HashSet};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use nvmc_scene::camera::CameraKind;
use nvmc_scene::lights::SceneLights;
use nvmc_scene::material::Material;
use nvmc_scene::world::{self, Drawable, Part};

use crate::gpu::{ErrorScopes, Gpu, GpuError};
use crate::lit_variant::{LitTexture, LitVariant};
use crate::mesh_store::MeshStore;
use crate::model_textures::ModelTextures;
use crate::passes::cockpit::CockpitPass;
use crate::passes::flat::FlatPass;
use crate::passes::lit::{DrawMaps, LitLayouts, LitPass};
use crate::passes::mirror::MirrorPass;
use crate::passes::shadow::{LocalShadowBlock, Lookups, ShadowPass, SunShadowBlock};
use crate::passes::shadow_map_view::ShadowMapViewPass;
use crate::passes::shadow_volume::ShadowVolumePass;
use crate::passes::shared::UniformArena;
use crate::passes::sky::{self, CubeImages, SkyPass};
use crate::passes::tonemap::TonemapPass;
use crate::plan::{
    Draw, FramePlan, Kept, KeptMirror, KeptReflection, KeptSunShadow, MeshHandle, MeshSummary, PassFormat, PipelineId,
    Placement, Target, VertexInput, View,
};
use crate::planner::Capabilities;
use crate::settings::{Lighting, RenderSettings, SkySource, Texturing};
use crate::surface_textures::{SamplerKey, SurfaceTextures};
use crate::texture_pool::{PoolKey, TexturePool};
use nvmc_scene::mirror::Mirror;
use nvmc_scene::sky::Sky;
use nvmc_scene::surface::{Surface, TextureSet};

/// Meshes that share a part and a material, edited together.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialGroup {
    pub label: String,
    pub part: Part,
    pub material: Material,
}

/// A pipeline by what it depends on.
type PipelineKey = (PipelineId, PassFormat);

/// Lit pipelines compiled on other threads (wgpu's `Device` is `Send + Sync`), so that a frame
/// meeting a new light list never waits for the compiler: meanwhile its draws use the variant's
/// general stand-in (`LitVariant::general`).
/// One worker thread compiles the variants in the order frames asked for them: one at a time, so
/// the frames keep the other core (on lavapipe a dozen compiles at once slowed frames 4×).
struct BackgroundCompiles {
    jobs: mpsc::Sender<CompileJob>,
    finished: mpsc::Receiver<(PipelineKey, wgpu::RenderPipeline, Duration)>,
    pending: HashSet<PipelineKey>,
}

struct CompileJob {
    variant: LitVariant,
    format: PassFormat,
    layouts: LitLayouts,
}

/// What a textured lit draw samples: group 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Maps {
    /// A world surface's textures.
    Surface(Surface),
    /// The maps of the model material drawn as this mesh.
    Model(MeshHandle),
}

/// What a lit draw samples, if it is textured.
fn draw_maps(store: &MeshStore, draw: &Draw) -> Option<Maps> {
    match *draw {
        Draw::Mesh { pipeline: PipelineId::Lit(variant), mesh } => match variant.texture {
            LitTexture::None => None,
            LitTexture::Albedo | LitTexture::NormalMapped(_) => {
                store.summary(mesh).surface.map(|s| Maps::Surface(s.surface))
            }
            LitTexture::Model { .. } => store.maps(mesh).map(|_| Maps::Model(mesh)),
        },
        _ => None,
    }
}

/// The uniform offsets one draw is bound with.
#[derive(Clone, Copy, Debug)]
enum Binding {
    None,
    Flat([u32; 2]),
    /// With what a textured draw samples.
    Lit([u32; 3], Option<Maps>),
    Tonemap(u32),
    /// A sky bake's or a sky draw's block.
    Sky(u32),
    Mirror(u32),
    /// A shadow caster's light camera and model blocks.
    Shadow([u32; 2]),
    /// A shadow volume's or its depth draw's view and model blocks.
    Volume([u32; 2]),
}

/// A texture of the frame: the view passes sample (a cube for six layers) and, for a layered
/// texture, a view of each mip level of each layer, by layer and level, to render into.
#[derive(Clone)]
struct FrameTexture {
    view: wgpu::TextureView,
    layers: Vec<Vec<wgpu::TextureView>>,
}

/// A texture whose contents outlive the frame (`TexturePlan::kept`), by name.
struct KeptTexture {
    key: PoolKey,
    texture: FrameTexture,
}

pub struct Renderer {
    store: MeshStore,
    /// The world in one piece per part, and the car: what the chapters 2–5 look draws.
    flat_scene: Vec<MeshHandle>,
    /// The world cut into cells of `world::LIGHTING_CELL`, so a lit draw evaluates only the
    /// lights near it, and the car.
    lit_scene: Vec<MeshHandle>,
    pipelines: HashMap<PipelineKey, wgpu::RenderPipeline>,
    /// Every pipeline compiled, in the order they were made.
    made: Vec<PipelineKey>,
    slowest_compile: Option<(PipelineId, Duration)>,
    background: Option<BackgroundCompiles>,
    /// The pipeline each draw of the last prepared plan is drawn with, pass by pass.
    chosen: Vec<Vec<PipelineId>>,
    stand_ins: usize,
    /// Errors wgpu reported inside a pass's or a texture's error scopes, named by it, since the
    /// last `check_errors`.
    errors: Vec<String>,
    pool: TexturePool<FrameTexture>,
    arena: Option<UniformArena>,
    flat: Option<FlatPass>,
    lit: Option<LitPass>,
    tonemap: Option<TonemapPass>,
    cockpit: Option<CockpitPass>,
    sky: Option<SkyPass>,
    mirror: Option<MirrorPass>,
    shadow: Option<ShadowPass>,
    volumes: Option<ShadowVolumePass>,
    map_view: Option<ShadowMapViewPass>,
    /// The car's mirrors (`mirror::car_mirrors` unless `set_mirrors` gives others).
    mirrors: Vec<Mirror>,
    /// Kept textures, by name; never freed while the renderer lives.
    kept: HashMap<&'static str, KeptTexture>,
    /// What the kept textures hold: the sky the "sky cube" was baked for, the faces of the
    /// "reflection cube" rendered.
    kept_contents: Kept,
    /// The surfaces' textures, ours unless `set_textures` gives others; uploaded as plans sample
    /// them.
    surface_textures: Option<SurfaceTextures>,
    /// The car's material maps, uploaded as plans draw them.
    model_textures: ModelTextures,
    caps: Capabilities,
}

impl Renderer {
    /// Keeps the static world (world space) and the car (car space), whole for the chapters 2–5
    /// look and in lighting cells for lit frames; nothing is uploaded until a plan draws it.
    pub fn new(gpu: &Gpu, world: &[Drawable], car: &[Drawable]) -> Renderer {
        Renderer::with_lighting_cells(gpu, world, &world::chunked(world, world::LIGHTING_CELL), car)
    }

    /// As `new`, with the world already cut into the cells lit draws use (`lit_world`, as
    /// `world::lighting_chunks` cuts a race's).
    pub fn with_lighting_cells(gpu: &Gpu, world: &[Drawable], lit_world: &[Drawable], car: &[Drawable]) -> Renderer {
        let mut store = MeshStore::default();
        let mut add = |world: &[Drawable]| -> Vec<MeshHandle> {
            let placed = world.iter().map(|d| (d, Placement::World)).chain(car.iter().map(|d| (d, Placement::Car)));
            placed.map(|(drawable, placement)| store.add(drawable, placement).handle).collect()
        };
        let flat_scene = add(world);
        let lit_scene = add(lit_world);
        Renderer {
            store,
            flat_scene,
            lit_scene,
            pipelines: HashMap::new(),
            made: Vec::new(),
            slowest_compile: None,
            background: None,
            chosen: Vec::new(),
            stand_ins: 0,
            errors: Vec::new(),
            pool: TexturePool::default(),
            arena: None,
            flat: None,
            lit: None,
            tonemap: None,
            cockpit: None,
            sky: None,
            mirror: None,
            shadow: None,
            volumes: None,
            map_view: None,
            mirrors: nvmc_scene::mirror::car_mirrors().to_vec(),
            kept: HashMap::new(),
            kept_contents: Kept::default(),
            surface_textures: None,
            model_textures: ModelTextures::default(),
            caps: Capabilities {
                depth32_stencil8: gpu.has(wgpu::Features::DEPTH32FLOAT_STENCIL8),
                unclipped_depth: gpu.has(wgpu::Features::DEPTH_CLIP_CONTROL),
            },
        }
    }

    /// The scene the chapters 2–5 look draws, as the planner sees it.
    pub fn scene(&self) -> Vec<MeshSummary> {
        self.flat_scene.iter().map(|&handle| self.store.summary(handle).clone()).collect()
    }

    /// The scene lit frames draw, as the planner sees it.
    pub fn lit_scene(&self) -> Vec<MeshSummary> {
        let has_normal_map = |surface: Surface| match &self.surface_textures {
            Some(textures) => textures.has_normal_map(surface),
            None => surface.normal_file_name().is_some(),
        };
        self.lit_scene
            .iter()
            .map(|&handle| {
                let mut summary = self.store.summary(handle).clone();
                if let Some(s) = &mut summary.surface {
                    s.normal_map = has_normal_map(s.surface);
                }
                summary
            })
            .collect()
    }

    /// The images textured frames put on the surfaces from now on (ours by default).
    pub fn set_textures(&mut self, set: TextureSet) {
        self.surface_textures = Some(SurfaceTextures::new(set));
        if let Some(sky) = &mut self.sky {
            sky.clear_photos();
        }
    }

    /// The surfaces' textures, ours unless `set_textures` gave others.
    fn textures_mut(&mut self) -> &mut SurfaceTextures {
        self.surface_textures.get_or_insert_with(|| SurfaceTextures::new(TextureSet::ours()))
    }

    /// The surfaces' textures, once a textured plan or `set_textures` made them.
    pub fn surface_textures(&self) -> Option<&SurfaceTextures> {
        self.surface_textures.as_ref()
    }

    /// The car's material maps as far as plans have drawn them.
    pub fn model_textures(&self) -> &ModelTextures {
        &self.model_textures
    }

    /// The casters whose shadow volumes are made, and whether each is a closed mesh (otherwise
    /// its triangles cast a prism each).
    pub fn shadow_volume_casters(&self) -> Vec<(MeshSummary, bool)> {
        self.store.volumes()
    }

    /// The Shadows panel's image of each of the sun's maps, once a frame with `show_maps` drew them.
    pub fn shadow_map_views(&self) -> Option<Vec<wgpu::TextureView>> {
        let kept = self.kept.get(crate::planner::SHADOW_MAP_VIEW)?;
        Some(kept.texture.layers.iter().map(|levels| levels[0].clone()).collect())
    }

    pub fn capabilities(&self) -> Capabilities {
        self.caps
    }

    /// Plans the chapters 2–5 look for this scene.
    pub fn plan(
        &self,
        camera: CameraKind,
        view: &View,
        settings: &RenderSettings,
        color_format: wgpu::TextureFormat,
    ) -> FramePlan {
        FramePlan::flat(&self.scene(), camera, view, settings, self.caps, color_format)
    }

    /// Plans a lit frame (book chapter 6) for this scene under `lights`.
    pub fn plan_lit(
        &self,
        camera: CameraKind,
        view: &View,
        settings: &RenderSettings,
        lighting: &Lighting,
        color_format: wgpu::TextureFormat,
        lights: SceneLights,
    ) -> FramePlan {
        let scene = self.lit_scene();
        // Without the photographs (`set_textures` of a folder that has them) the sky is ours.
        let mut lighting = *lighting;
        if lighting.sky == SkySource::Textures && !self.has_sky_photos() {
            lighting.sky = SkySource::Analytic;
        }
        let kept = &self.kept_contents;
        let mirrors = &self.mirrors;
        FramePlan::lit(&scene, camera, view, settings, &lighting, self.caps, color_format, lights, mirrors, kept)
    }

    /// The mirrors lit frames may show from now on, in car space.
    pub fn set_mirrors(&mut self, mirrors: &[Mirror]) {
        self.mirrors = mirrors.to_vec();
    }

    /// The mirror's image, once a frame has rendered it: what the Mirror panel shows.
    pub fn mirror_image(&self) -> Option<(wgpu::TextureView, u32)> {
        self.kept.get("mirror").map(|k| (k.texture.view.clone(), k.key.width))
    }

    /// The sky the analytic sky's cube holds, once a frame baked it.
    pub fn baked_sky(&self) -> Option<Sky> {
        self.kept_contents.sky
    }

    /// The faces of the cube `source` draws (+X, −X, +Y, −Y, +Z, −Z), once a frame has made or
    /// uploaded it: what the Sky panel shows.
    pub fn sky_faces(&self, source: SkySource) -> Option<Vec<wgpu::TextureView>> {
        match source {
            SkySource::Analytic => {
                self.kept.get("sky cube").map(|k| k.texture.layers.iter().map(|levels| levels[0].clone()).collect())
            }
            SkySource::Textures => self.sky.as_ref().map(|s| s.photo_faces().to_vec()).filter(|f| !f.is_empty()),
            SkySource::Off => None,
        }
    }

    /// The faces of the dynamic reflection cube, once a frame has rendered it.
    pub fn reflection_faces(&self) -> Option<Vec<wgpu::TextureView>> {
        self.kept.get("reflection cube").map(|k| k.texture.layers.iter().map(|levels| levels[0].clone()).collect())
    }

    /// Treats the sky's cube as empty, so that the next plan bakes it (the benchmark's cost of a
    /// bake).
    pub fn forget_baked_sky(&mut self) {
        self.kept_contents.sky = None;
    }

    /// Whether the texture set has the book's skybox photographs (`--sky textures`).
    pub fn has_sky_photos(&self) -> bool {
        self.surface_textures.as_ref().is_some_and(|t| t.set().sky().is_some())
    }

    /// The scene's materials, one entry per distinct (part, material) pair: what a materials
    /// panel edits. Cells of one part share an entry.
    pub fn material_groups(&self) -> Vec<MaterialGroup> {
        let mut groups: Vec<MaterialGroup> = Vec::new();
        for &handle in &self.lit_scene {
            let (summary, material) = (self.store.summary(handle), *self.store.material(handle));
            let part = summary.part;
            if !groups.iter().any(|g| g.part == part && g.material == material) {
                let label = match summary.name {
                    Some(_) => summary.label(),
                    None => match groups.iter().filter(|g| g.part == part).count() {
                        0 => format!("{part:?}"),
                        same_part => format!("{part:?} {}", same_part + 1),
                    },
                };
                groups.push(MaterialGroup { label, part, material });
            }
        }
        groups
    }

    /// Replaces the material of every lit mesh in `group` (as returned by `material_groups`)
    /// with `material`, sanitized; takes effect from the next frame. Returns false for a stale
    /// group.
    pub fn set_group_material(&mut self, group: &MaterialGroup, material: Material) -> bool {
        let material = material.sanitized();
        let mut found = false;
        for &handle in &self.lit_scene {
            if self.store.summary(handle).part == group.part && *self.store.material(handle) == group.material {
                self.store.set_material(handle, material);
                found = true;
            }
        }
        found
    }

    /// Fails with the first error wgpu reported since the last check: in a pass or a texture
    /// encoded since, as one line naming it, or else the command buffer's own (`Gpu::check_errors`).
    pub fn check_errors(&mut self, gpu: &Gpu) -> Result<(), GpuError> {
        let scoped = std::mem::take(&mut self.errors);
        let frame = gpu.check_errors();
        match scoped.into_iter().next() {
            Some(first) => Err(GpuError::Scoped(first)),
            None => frame,
        }
    }

    /// Whether the lit pass's GPU resources (layouts, light windows) exist.
    pub fn has_lit_resources(&self) -> bool {
        self.lit.is_some()
    }

    /// Pipelines created so far, for tests that check nothing beyond the plan was built.
    pub fn created_pipelines(&self) -> Vec<PipelineId> {
        let mut ids: Vec<PipelineId> = self.pipelines.keys().map(|(id, _)| *id).collect();
        ids.sort();
        ids.dedup();
        ids
    }

    /// How many pipelines were ever compiled: a resize must not add any.
    pub fn pipelines_made(&self) -> usize {
        self.made.len()
    }

    /// The pipelines compiled after the first `since`, in the order they were made: the client
    /// names those its lap's precompile did not foresee.
    pub fn pipelines_made_since(&self, since: usize) -> &[(PipelineId, PassFormat)] {
        self.made.get(since..).unwrap_or_default()
    }

    /// The pipeline that took longest to create so far, and how long.
    pub fn slowest_compile(&self) -> Option<(PipelineId, Duration)> {
        self.slowest_compile
    }

    /// From now on lit pipelines a plan lacks are compiled on other threads while their draws
    /// use a general stand-in (for the interactive client; headless renders keep compiling the
    /// exact variant before they draw).
    pub fn compile_in_background(&mut self, gpu: &Gpu) {
        if self.background.is_some() {
            return;
        }
        // A software rasteriser compiles a pipeline's shaders again at its first draw, on the
        // thread that executes draws: a device of its own takes that first draw.
        let warming = (gpu.adapter.get_info().device_type == wgpu::DeviceType::Cpu)
            .then(|| {
                let descriptor = wgpu::DeviceDescriptor {
                    label: Some("nvmc warm-up"),
                    required_features: gpu.device.features(),
                    required_limits: gpu.device.limits(),
                    ..Default::default()
                };
                pollster::block_on(gpu.adapter.request_device(&descriptor)).ok()
            })
            .flatten()
            .map(|(device, queue)| {
                // Warming is best effort: an error there must not end the compile thread.
                device.on_uncaptured_error(std::sync::Arc::new(|error| log::warn!("warm-up device: {error}")));
                std::sync::Arc::new((device, queue))
            });
        let (jobs, queued) = mpsc::channel::<CompileJob>();
        let (sender, finished) = mpsc::channel();
        let device = gpu.device.clone();
        std::thread::spawn(move || {
            let warming = warming.map(|shared| {
                let pass = LitPass::new(&shared.0);
                (shared, pass)
            });
            // Ends when the renderer, and with it the job sender, is gone.
            while let Ok(CompileJob { variant, format, layouts }) = queued.recv() {
                // A second device on a driver that compiles shaders at their first draw draws
                // each variant once first (see `passes::lit::warm_up`).
                if let Some(((device, queue), pass)) = warming.as_ref().map(|(shared, pass)| (&**shared, pass)) {
                    let pipeline = pass.pipeline(device, variant, &format);
                    crate::passes::lit::warm_up(device, queue, &pipeline, &variant, &format, &[]);
                }
                let started = Instant::now();
                let pipeline = crate::passes::lit::build_pipeline(&device, &layouts, variant, &format);
                if sender.send(((PipelineId::Lit(variant), format), pipeline, started.elapsed())).is_err() {
                    break;
                }
            }
        });
        self.background = Some(BackgroundCompiles { jobs, finished, pending: HashSet::new() });
    }

    /// Creates the resources of the pass module that draws with `id`, unless they exist.
    fn make_pass_of(&mut self, device: &wgpu::Device, id: PipelineId) {
        match id {
            PipelineId::Fill { .. } | PipelineId::Edges { .. } | PipelineId::DepthOnly => {
                self.flat.get_or_insert_with(|| FlatPass::new(device));
            }
            PipelineId::Lit(_) => {
                self.lit.get_or_insert_with(|| LitPass::new(device));
            }
            PipelineId::Tonemap(_) => {
                self.tonemap.get_or_insert_with(|| TonemapPass::new(device));
            }
            PipelineId::CockpitMask | PipelineId::CabinStencil | PipelineId::CabinOverlay | PipelineId::Windshield => {
                self.cockpit.get_or_insert_with(|| CockpitPass::new(device));
            }
            PipelineId::SkyBake | PipelineId::SkyMip | PipelineId::Sky { .. } => {
                self.sky.get_or_insert_with(|| SkyPass::new(device));
            }
            PipelineId::Mirror { .. } => {
                self.mirror.get_or_insert_with(|| MirrorPass::new(device));
            }
            PipelineId::ShadowCaster { .. } | PipelineId::CornerClear { .. } => {
                self.shadow.get_or_insert_with(|| ShadowPass::new(device));
            }
            PipelineId::VolumeDepth | PipelineId::VolumeStencil => {
                self.volumes.get_or_insert_with(|| ShadowVolumePass::new(device));
            }
            PipelineId::ShadowMapView { .. } => {
                self.map_view.get_or_insert_with(|| ShadowMapViewPass::new(device));
            }
        }
    }

    /// Compiles every pipeline of `keys` not made yet, and the general stand-in of each lit one,
    /// before a frame draws with it: what the client does while a race loads, so no frame of the
    /// race waits for, or shares the cores with, a compile it could foresee. Lit pipelines
    /// compile on one thread per core and, on a CPU adapter, are drawn once each (see
    /// `passes::lit::warm_up`); `progress(done, total)` follows each one. With `texturing`, the
    /// frames' textures are uploaded first and textured variants drawn with them and its sampler.
    pub fn precompile(
        &mut self,
        gpu: &Gpu,
        keys: &[PipelineKey],
        texturing: Option<&Texturing>,
        mut progress: impl FnMut(usize, usize),
    ) {
        let device = &gpu.device;
        // With each lit variant its general stand-in, so a light list no one foresaw costs a
        // frame no compile on the render thread.
        let stand_ins = keys.iter().filter_map(|&(id, format)| match id {
            PipelineId::Lit(variant) => Some((PipelineId::Lit(variant.general()), format)),
            _ => None,
        });
        let mut wanted: Vec<PipelineKey> = Vec::with_capacity(keys.len());
        for key in keys.iter().copied().chain(stand_ins) {
            if !wanted.contains(&key) {
                wanted.push(key);
            }
        }
        let missing: Vec<PipelineKey> = wanted
            .into_iter()
            .filter(|key| !self.pipelines.contains_key(key))
            .filter(|key| self.background.as_ref().is_none_or(|b| !b.pending.contains(key)))
            .collect();
        let total = missing.len();
        let (lit, others): (Vec<PipelineKey>, Vec<PipelineKey>) =
            missing.into_iter().partition(|(id, _)| matches!(id, PipelineId::Lit(_)));
        for (done, &key) in others.iter().enumerate() {
            self.make_pass_of(device, key.0);
            self.compile(device, key);
            progress(done + 1, total);
        }
        let Some(&(first, _)) = lit.first() else { return };
        self.make_pass_of(device, first);
        let layouts = self.lit.as_ref().expect("just made").layouts();
        let warm = gpu.adapter.get_info().device_type == wgpu::DeviceType::Cpu;
        let textured = lit.iter().any(|(id, _)| matches!(id, PipelineId::Lit(v) if v.texture != LitTexture::None));
        // Textures upload at load, not in a race's first frames; a software rasteriser also draws
        // each textured variant with them once.
        let surfaces = match texturing.filter(|_| textured) {
            Some(texturing) => {
                // The surfaces the scene wears under these settings, and no other.
                let mut worn: Vec<Surface> = self
                    .lit_scene
                    .iter()
                    .filter_map(|&handle| self.store.summary(handle).surface.map(|s| s.surface))
                    .filter(|&surface| texturing.textures(surface))
                    .collect();
                worn.sort();
                worn.dedup();
                let layout = self.lit.as_ref().expect("just made").surface_layout().clone();
                let textures = self.textures_mut();
                for surface in worn {
                    textures.prepare(device, &gpu.queue, surface);
                }
                let key = SamplerKey::of(texturing);
                let mut groups = if warm {
                    textures.warm_up_groups(device, &gpu.queue, &layout, key, texturing.normal_maps)
                } else {
                    Vec::new()
                };
                // The car's maps too, each material's under the variant it is drawn with.
                let layout = self.lit.as_ref().expect("just made").model_layout().clone();
                for &handle in self.lit_scene.iter().filter(|_| !texturing.book_surfaces_only) {
                    let (Some(maps), Some(summary)) = (self.store.maps(handle), self.store.summary(handle).maps) else {
                        continue;
                    };
                    let group = self.model_textures.bind_group(device, &gpu.queue, &layout, handle, maps, texturing);
                    let texture = LitTexture::Model { normal_map: texturing.normal_maps && summary.normal_map };
                    match groups.iter_mut().find(|(t, _)| *t == texture) {
                        Some((_, list)) => list.push(group.clone()),
                        None => groups.push((texture, vec![group.clone()])),
                    }
                }
                if !warm {
                    groups.clear();
                }
                groups
            }
            None => Vec::new(),
        };
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(lit.len());
        let next = std::sync::atomic::AtomicUsize::new(0);
        let (sender, finished) = mpsc::channel();
        std::thread::scope(|scope| {
            for _ in 0..threads {
                let (sender, next, layouts, lit, surfaces) = (sender.clone(), &next, &layouts, &lit, &surfaces);
                scope.spawn(move || {
                    while let Some(&(id, format)) = lit.get(next.fetch_add(1, std::sync::atomic::Ordering::Relaxed)) {
                        let PipelineId::Lit(variant) = id else { unreachable!("partitioned") };
                        let started = Instant::now();
                        let pipeline = crate::passes::lit::build_pipeline(device, layouts, variant, &format);
                        let took = started.elapsed();
                        if warm {
                            let groups =
                                surfaces.iter().find(|(t, _)| *t == variant.texture).map_or(&[][..], |(_, g)| g);
                            crate::passes::lit::warm_up(device, &gpu.queue, &pipeline, &variant, &format, groups);
                        }
                        if sender.send(((id, format), pipeline, took)).is_err() {
                            break;
                        }
                    }
                });
            }
            drop(sender);
            for (done, (key, pipeline, took)) in finished.iter().enumerate() {
                self.note_compile(key, took);
                self.pipelines.insert(key, pipeline);
                progress(others.len() + done + 1, total);
            }
        });
    }

    /// Pipelines still compiling in the background.
    pub fn compiles_pending(&self) -> usize {
        self.background.as_ref().map_or(0, |b| b.pending.len())
    }

    /// Draws of the last frame that used a stand-in because their own pipeline was compiling.
    pub fn stand_ins(&self) -> usize {
        self.stand_ins
    }

    /// Blocks until every background compile has finished and takes the results.
    pub fn wait_for_compiles(&mut self) {
        while let Some(background) = &mut self.background
            && !background.pending.is_empty()
        {
            match background.finished.recv() {
                Ok(done) => self.adopt(done),
                Err(_) => break,
            }
        }
    }

    fn adopt(&mut self, (key, pipeline, took): (PipelineKey, wgpu::RenderPipeline, Duration)) {
        if let Some(background) = &mut self.background {
            background.pending.remove(&key);
        }
        self.note_compile(key, took);
        self.pipelines.insert(key, pipeline);
    }

    fn note_compile(&mut self, key: PipelineKey, took: Duration) {
        self.made.push(key);
        if self.slowest_compile.is_none_or(|(_, slowest)| took > slowest) {
            self.slowest_compile = Some((key.0, took));
        }
    }

    /// Compiles one pipeline on this thread.
    fn compile(&mut self, device: &wgpu::Device, key: PipelineKey) {
        let (id, format) = key;
        let started = Instant::now();
        let pipeline = match id {
            PipelineId::Fill { .. } | PipelineId::Edges { .. } | PipelineId::DepthOnly => {
                self.flat.as_ref().expect("made before its pipelines").pipeline(device, id, &format)
            }
            PipelineId::Lit(variant) => {
                self.lit.as_ref().expect("made before its pipelines").pipeline(device, variant, &format)
            }
            PipelineId::Tonemap(operator) => {
                self.tonemap.as_ref().expect("made before its pipelines").pipeline(device, operator, &format)
            }
            PipelineId::SkyBake | PipelineId::SkyMip | PipelineId::Sky { .. } => {
                self.sky.as_ref().expect("made before its pipelines").pipeline(device, id, &format)
            }
            PipelineId::Mirror { .. } => {
                self.mirror.as_ref().expect("made before its pipelines").pipeline(device, id, &format)
            }
            PipelineId::ShadowCaster { .. } | PipelineId::CornerClear { .. } => {
                self.shadow.as_ref().expect("made before its pipelines").pipeline(device, id, &format)
            }
            PipelineId::VolumeDepth | PipelineId::VolumeStencil => {
                self.volumes.as_ref().expect("made before its pipelines").pipeline(device, id, &format)
            }
            PipelineId::ShadowMapView { .. } => {
                self.map_view.as_ref().expect("made before its pipelines").pipeline(device, id, &format)
            }
            _ => self.cockpit.as_ref().expect("made before its pipelines").pipeline(device, id, &format),
        };
        self.note_compile(key, started.elapsed());
        self.pipelines.insert(key, pipeline);
    }

    /// The pipeline a draw of `id` uses this frame: its own, or while that compiles in the
    /// background, its general stand-in.
    fn pipeline_for(&mut self, device: &wgpu::Device, id: PipelineId, format: PassFormat) -> PipelineId {
        if self.pipelines.contains_key(&(id, format)) {
            return id;
        }
        let (Some(background), PipelineId::Lit(variant)) = (&mut self.background, id) else {
            self.compile(device, (id, format));
            return id;
        };
        if background.pending.insert((id, format)) {
            let layouts = self.lit.as_ref().expect("made before its pipelines").layouts();
            // A worker that died (a panic in the driver) leaves the stand-in drawing.
            let _ = background.jobs.send(CompileJob { variant, format, layouts });
        }
        let general = PipelineId::Lit(variant.general());
        if !self.pipelines.contains_key(&(general, format)) {
            self.compile(device, (general, format));
        }
        self.stand_ins += 1;
        general
    }

    /// How many textures the pool ever made, and how many it holds now.
    pub fn textures_made(&self) -> (usize, usize) {
        (self.pool.made(), self.pool.len())
    }

    pub fn has_cockpit_geometry(&self) -> bool {
        self.cockpit.is_some()
    }

    /// How many meshes have their edge list on the GPU.
    pub fn uploaded_edge_lists(&self) -> usize {
        self.store.uploaded(VertexInput::Edges)
    }

    /// How many meshes have their own positions on the GPU.
    pub fn uploaded_position_buffers(&self) -> usize {
        self.store.position_buffers()
    }

    /// How many meshes have their vertex data for `input` on the GPU.
    pub fn uploaded(&self, input: VertexInput) -> usize {
        self.store.uploaded(input)
    }

    /// Creates what `plan` needs and is not there yet; returns the views of each plan texture.
    fn prepare(&mut self, gpu: &Gpu, plan: &FramePlan) -> Vec<FrameTexture> {
        let device = &gpu.device;
        let crease = plan.lighting.as_ref().map_or(0.0, |l| l.settings.crease_degrees);
        while let Some(done) = self.background.as_ref().and_then(|b| b.finished.try_recv().ok()) {
            self.adopt(done);
        }
        self.stand_ins = 0;
        let mut chosen_by_pass = Vec::with_capacity(plan.passes.len());
        for (index, pass) in plan.passes.iter().enumerate() {
            let format = plan.pass_format(index);
            let mut chosen = Vec::with_capacity(pass.draws.len());
            let scopes = ErrorScopes::open(device);
            for draw in &pass.draws {
                let id = draw.pipeline();
                self.make_pass_of(device, id);
                chosen.push(self.pipeline_for(device, id, format));
                if let (Draw::Mesh { mesh, .. }, Some(input)) = (draw, id.vertex_input()) {
                    self.store.prepare(device, *mesh, input, crease);
                }
                if let Some(Maps::Surface(surface)) = draw_maps(&self.store, draw) {
                    self.textures_mut().prepare(device, &gpu.queue, surface);
                }
            }
            self.errors.extend(scopes.close(|| format!("pass {:?}, preparing its draws", pass.name)));
            chosen_by_pass.push(chosen);
        }
        self.chosen = chosen_by_pass;
        let photographed_sky =
            plan.passes.iter().flat_map(|p| &p.draws).any(|d| matches!(d, Draw::Sky { cube: None, .. }));
        if photographed_sky && self.sky.as_ref().is_some_and(|s| s.photos().is_none()) {
            let faces = self.surface_textures.as_ref().and_then(|t| t.set().sky()).expect("planned with photographs");
            let faces = std::array::from_fn(|i| &faces[i]);
            self.sky.as_mut().expect("made for its draw").set_photos(device, &gpu.queue, &CubeImages { faces });
        }
        self.arena.get_or_insert_with(|| UniformArena::new(device));
        let frame = (plan.output.width, plan.output.height);
        let errors = std::cell::RefCell::new(Vec::new());
        let make = |name: &'static str, key: &PoolKey| {
            let scopes = ErrorScopes::open(device);
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some(name),
                size: wgpu::Extent3d { width: key.width, height: key.height, depth_or_array_layers: key.layers },
                mip_level_count: key.mip_levels,
                sample_count: key.samples,
                dimension: wgpu::TextureDimension::D2,
                format: key.format,
                usage: key.usage,
                view_formats: &[],
            });
            let layer_views = || {
                (0..key.layers)
                    .map(|layer| {
                        (0..key.mip_levels).map(|level| texture.create_view(&sky::layer_view(layer, level))).collect()
                    })
                    .collect()
            };
            let made = match key.layers {
                _ if key.array => FrameTexture {
                    view: texture.create_view(&crate::passes::shadow::array_view()),
                    layers: layer_views(),
                },
                1 => FrameTexture { view: texture.create_view(&Default::default()), layers: Vec::new() },
                _ => FrameTexture { view: texture.create_view(&sky::cube_view()), layers: layer_views() },
            };
            let size = || format!("texture {name:?} ({}x{}x{} {:?})", key.width, key.height, key.layers, key.format);
            errors.borrow_mut().extend(scopes.close(size));
            made
        };
        for texture in plan.textures.iter().filter(|t| t.kept) {
            let key = PoolKey::new(&texture.desc, frame);
            if self.kept.get(texture.name).is_none_or(|kept| kept.key != key) {
                self.kept.insert(texture.name, KeptTexture { key, texture: make(texture.name, &key) });
                // A new cube holds nothing yet.
                match texture.name {
                    "sky cube" => self.kept_contents.sky = None,
                    "mirror" => self.kept_contents.mirror = None,
                    "sun shadow" => self.kept_contents.sun_shadow = None,
                    _ => self.kept_contents.reflection = None,
                }
            }
        }
        let pooled: Vec<usize> = (0..plan.textures.len()).filter(|&i| !plan.textures[i].kept).collect();
        let keys: Vec<PoolKey> = pooled.iter().map(|&i| PoolKey::new(&plan.textures[i].desc, frame)).collect();
        let mut pooled_views =
            self.pool.assign(&keys, |index, key| make(plan.textures[pooled[index]].name, key)).into_iter().cloned();
        let textures = plan
            .textures
            .iter()
            .map(|t| match t.kept {
                true => {
                    let kept = &self.kept[t.name].texture;
                    FrameTexture { view: kept.view.clone(), layers: kept.layers.clone() }
                }
                false => pooled_views.next().expect("one per pooled texture"),
            })
            .collect();
        self.errors.extend(errors.into_inner());
        textures
    }

    /// Stages every draw's uniforms and returns their offsets, pass by pass, and the offset of
    /// the frame's `SunShadow` block if it has one.
    /// Each draw's bindings, and the frame's sun and local shadow blocks' offsets.
    fn stage_uniforms(&mut self, plan: &FramePlan) -> (Vec<Vec<Binding>>, [Option<u32>; 2]) {
        let arena = self.arena.as_mut().expect("prepared");
        arena.clear();
        if let Some(lit) = &mut self.lit {
            lit.clear();
        }
        let sun_shadow = plan.lighting.as_ref().and_then(|l| l.shadow.as_ref());
        let sun_shadow = sun_shadow.map(|s| arena.push(&SunShadowBlock::of(s)));
        let local_shadow = plan.lighting.as_ref().and_then(|l| l.local_shadow.as_ref());
        let local_shadow = local_shadow.map(|s| arena.push(&LocalShadowBlock::of(s)));
        let mut bindings = Vec::with_capacity(plan.passes.len());
        for pass in &plan.passes {
            let view = pass.view.map(|v| *plan.view(v));
            let (mut flat_view, mut lit_view, mut caster_view, mut volume_view) = (None, None, None, None);
            let mut pass_bindings = Vec::with_capacity(pass.draws.len());
            for draw in &pass.draws {
                let binding = match *draw {
                    Draw::Mesh { pipeline: PipelineId::ShadowCaster { .. }, mesh } => {
                        let view = view.expect("a caster is seen from its light camera");
                        let frame = *caster_view.get_or_insert_with(|| ShadowPass::push_view(arena, view.view_proj));
                        let model = view.model(self.store.summary(mesh).placement);
                        Binding::Shadow([frame, ShadowPass::push_draw(arena, model)])
                    }
                    Draw::Mesh { pipeline: PipelineId::VolumeDepth | PipelineId::VolumeStencil, mesh } => {
                        let view = view.expect("volumes are seen from the main view");
                        let sun = plan.lighting.as_ref().and_then(|l| l.shadow.as_ref()).expect("volumes of a sun").sun;
                        let frame =
                            *volume_view.get_or_insert_with(|| ShadowVolumePass::push_view(arena, view.view_proj, sun));
                        let model = view.model(self.store.summary(mesh).placement);
                        Binding::Volume([frame, ShadowPass::push_draw(arena, model)])
                    }
                    Draw::Mesh { pipeline: PipelineId::Lit(_), mesh } => {
                        let view = view.expect("mesh draws have a view");
                        let lighting = plan.lighting.as_ref().expect("lit draws come with lighting");
                        let frame = *lit_view.get_or_insert_with(|| LitPass::push_view(arena, &view, lighting));
                        let model = view.model(self.store.summary(mesh).placement);
                        let list = &lighting.reaching[&mesh];
                        let maps = draw_maps(&self.store, draw);
                        let draw_maps = match maps {
                            None => DrawMaps::NONE,
                            Some(Maps::Surface(surface)) => DrawMaps::surface(surface.uv_scale()),
                            Some(Maps::Model(mesh)) => DrawMaps::model(self.store.maps(mesh).expect("a model draw")),
                        };
                        let lit = self.lit.as_mut().expect("prepared");
                        let (object, window) =
                            lit.push_draw(arena, model, self.store.material(mesh), list, lighting, &draw_maps);
                        Binding::Lit([frame, object, window], maps)
                    }
                    Draw::Mesh { mesh, .. } => {
                        let view = view.expect("mesh draws have a view");
                        let frame = *flat_view.get_or_insert_with(|| FlatPass::push_view(arena, &view));
                        let model = view.model(self.store.summary(mesh).placement);
                        Binding::Flat([frame, FlatPass::push_draw(arena, model, self.store.fill_color(mesh))])
                    }
                    Draw::Tonemap(_) => {
                        let exposure = plan.lighting.as_ref().map_or(1.0, |l| l.settings.exposure);
                        Binding::Tonemap(TonemapPass::push_params(arena, exposure))
                    }
                    Draw::SkyBake { face } => {
                        let sky = plan.lighting.as_ref().and_then(|l| l.sky).expect("a bake comes with a sky");
                        let Some(crate::plan::Target::Layer { texture: cube, .. }) = pass.color.map(|c| c.target)
                        else {
                            unreachable!("a bake renders into a cube face")
                        };
                        let size = plan.texture(cube).desc.extent((plan.output.width, plan.output.height)).0;
                        Binding::Sky(SkyPass::push_bake(arena, &sky.sky.params(), face, size))
                    }
                    Draw::Sky { cube, .. } => {
                        let view = view.expect("a sky is seen from a view");
                        let lighting = plan.lighting.as_ref().expect("a sky comes with lighting");
                        let params = lighting.sky.expect("a sky draw has a sky plan").sky.params();
                        let sun = cube.map(|_| &params);
                        Binding::Sky(SkyPass::push_view(arena, &view, sun, lighting.settings.exposure))
                    }
                    Draw::Mirror { .. } => {
                        let view = view.expect("a mirror is seen from a view");
                        let lighting = plan.lighting.as_ref().expect("a mirror comes with lighting");
                        let m = lighting.mirror.expect("a mirror draw has a mirror plan");
                        let exposure = lighting.settings.exposure;
                        let (frame, view_proj) = (view.car_frame, view.view_proj);
                        Binding::Mirror(MirrorPass::push_draw(
                            arena,
                            &m.mirror,
                            frame,
                            view_proj,
                            m.texcoords,
                            exposure,
                        ))
                    }
                    Draw::Cabin { .. }
                    | Draw::Windshield
                    | Draw::SkyMip { .. }
                    | Draw::ShadowMapView { .. }
                    | Draw::CornerClear { .. } => Binding::None,
                };
                pass_bindings.push(binding);
            }
            bindings.push(pass_bindings);
        }
        (bindings, [sun_shadow, local_shadow])
    }

    /// Records `plan`, drawing into `output` (the plan's output format and size; unused by plans
    /// that do not write it), as one command buffer per pass, to be submitted in order before
    /// anything recorded after the frame. With `profiler`, each pass is timed by a pass query of
    /// its own name, in the order of the plan's passes.
    pub fn encode(
        &mut self,
        gpu: &Gpu,
        plan: &FramePlan,
        output: Option<&wgpu::TextureView>,
        profiler: Option<&wgpu_profiler::GpuProfiler>,
    ) -> Vec<wgpu::CommandBuffer> {
        let textures = self.prepare(gpu, plan);
        let (bindings, [sun_shadow_block, local_shadow_block]) = self.stage_uniforms(plan);
        let device = &gpu.device;
        let arena = self.arena.as_mut().expect("prepared");
        arena.upload(gpu);
        if let Some(lit) = &mut self.lit {
            lit.upload(gpu);
        }
        let arena = self.arena.as_ref().expect("prepared");
        let uses = |wanted: fn(&Binding) -> bool| bindings.iter().flatten().any(wanted);
        let flat_group = match &mut self.flat {
            Some(flat) if uses(|b| matches!(b, Binding::Flat(_))) => Some(flat.bind_group(device, arena)),
            _ => None,
        };
        let lit_group = match &mut self.lit {
            Some(lit) if uses(|b| matches!(b, Binding::Lit(..))) => Some(lit.bind_group(device, arena).clone()),
            _ => None,
        };
        // Each sampled surface's textures and the frame's sampler; each drawn model material's
        // maps and their samplers.
        let mut map_groups: HashMap<Maps, wgpu::BindGroup> = HashMap::new();
        if let (Some(lit), Some(texturing)) = (&self.lit, plan.lighting.as_ref().and_then(|l| l.texturing)) {
            let key = SamplerKey::of(&texturing);
            for maps in bindings.iter().flatten().filter_map(|b| match b {
                Binding::Lit(_, maps) => *maps,
                _ => None,
            }) {
                if map_groups.contains_key(&maps) {
                    continue;
                }
                let group = match maps {
                    Maps::Surface(surface) => {
                        let textures = self.surface_textures.as_mut().expect("prepared");
                        let layout = lit.surface_layout();
                        textures.bind_group(device, &gpu.queue, layout, surface, key, texturing.level_view)
                    }
                    Maps::Model(mesh) => {
                        let material_maps = self.store.maps(mesh).expect("a model draw");
                        let layout = lit.model_layout();
                        self.model_textures.bind_group(device, &gpu.queue, layout, mesh, material_maps, &texturing)
                    }
                };
                map_groups.insert(maps, group.clone());
            }
        }
        let view_of = |target: Target| match target {
            Target::Output => output.expect("a plan that writes the output is given one"),
            Target::Texture(id) => &textures[id.0 as usize].view,
            Target::Layer { texture, layer, level } => {
                &textures[texture.0 as usize].layers[layer as usize][level as usize]
            }
        };
        // The cube reflecting draws read: the plan's baked sky, or the photographs.
        let reflects = self.chosen.iter().flatten().any(|id| matches!(id, PipelineId::Lit(v) if v.reflects));
        let environment_group = match &mut self.lit {
            Some(lit) if reflects => {
                let named = |name: &str| plan.textures.iter().position(|t| t.name == name);
                let cube = match named("reflection cube").or(named("sky cube")) {
                    Some(index) => textures[index].view.clone(),
                    None => self.sky.as_ref().and_then(|s| s.photos()).expect("planned with photographs").clone(),
                };
                Some(lit.environment_group(device, &cube).clone())
            }
            _ => None,
        };
        let volume_group = match &mut self.volumes {
            Some(volumes) if uses(|b| matches!(b, Binding::Volume(_))) => {
                Some(volumes.bind_group(device, arena).clone())
            }
            _ => None,
        };
        let caster_group = match &mut self.shadow {
            Some(shadow) if uses(|b| matches!(b, Binding::Shadow(_))) => Some(shadow.bind_group(device, arena).clone()),
            _ => None,
        };
        // The sun's and the local lights' maps that shadowed draws look up: group 3 of each kind
        // the frame's variants use.
        let named = |name: &str| plan.textures.iter().position(|t| t.name == name).map(|i| &textures[i].view);
        let (sun_maps, local_maps) = (named(crate::planner::SUN_SHADOW), named(crate::planner::LOCAL_SHADOW));
        let mut lookup_groups: HashMap<usize, wgpu::BindGroup> = HashMap::new();
        if let Some(lit) = &mut self.lit {
            for id in self.chosen.iter().flatten() {
                let PipelineId::Lit(v) = id else { continue };
                let lookups = Lookups::of(v);
                if lookups.any() && !lookup_groups.contains_key(&lookups.index()) {
                    let group = lit.shadow_group(device, lookups, sun_maps, local_maps, arena).clone();
                    lookup_groups.insert(lookups.index(), group);
                }
            }
        }
        let uses_sky = uses(|b| matches!(b, Binding::Sky(_)));
        let bake_group = match &mut self.sky {
            Some(sky) if uses_sky => Some(sky.bake_group(device, arena).clone()),
            _ => None,
        };
        // The sky's cube: the plan's baked one or the photographs.
        let sky_group = plan.passes.iter().flat_map(|p| &p.draws).find_map(|d| match d {
            Draw::Sky { cube, .. } => Some(*cube),
            _ => None,
        });
        let sky_group = match (sky_group, &mut self.sky) {
            (Some(cube), Some(sky)) => {
                let view = match cube {
                    Some(id) => textures[id.0 as usize].view.clone(),
                    None => sky.photos().expect("a photographed sky is planned only with photographs").clone(),
                };
                Some(sky.draw_group(device, arena, &view).clone())
            }
            _ => None,
        };
        let mirror_texture = plan.passes.iter().flat_map(|p| &p.draws).find_map(|d| match d {
            Draw::Mirror { texture, .. } => Some(*texture),
            _ => None,
        });
        let mirror_group = match (mirror_texture, &mut self.mirror) {
            (Some(id), Some(mirror)) => Some(mirror.bind_group(device, arena, &textures[id.0 as usize].view).clone()),
            _ => None,
        };

        let mut buffers = Vec::with_capacity(plan.passes.len());
        for (index, pass_plan) in plan.passes.iter().enumerate() {
            let format = plan.pass_format(index);
            let color_attachment = pass_plan.color.map(|c| wgpu::RenderPassColorAttachment {
                view: view_of(c.target),
                depth_slice: None,
                resolve_target: c.resolve.map(view_of),
                ops: wgpu::Operations {
                    load: match c.clear {
                        Some([r, g, b, a]) => wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a }),
                        None => wgpu::LoadOp::Load,
                    },
                    store: if c.store { wgpu::StoreOp::Store } else { wgpu::StoreOp::Discard },
                },
            });
            let depth_stencil_attachment = pass_plan.depth.map(|d| {
                let store = if d.store { wgpu::StoreOp::Store } else { wgpu::StoreOp::Discard };
                let texture = &textures[d.texture.0 as usize];
                wgpu::RenderPassDepthStencilAttachment {
                    view: d.layer.map_or(&texture.view, |layer| &texture.layers[layer as usize][0]),
                    depth_ops: Some(wgpu::Operations {
                        load: d.clear.map_or(wgpu::LoadOp::Load, wgpu::LoadOp::Clear),
                        store,
                    }),
                    stencil_ops: plan.texture(d.texture).desc.format.has_stencil_aspect().then_some(wgpu::Operations {
                        load: if d.clear.is_some() { wgpu::LoadOp::Clear(0) } else { wgpu::LoadOp::Load },
                        store,
                    }),
                }
            });
            let tonemap_group = match (pass_plan.reads.first(), &mut self.tonemap) {
                (Some(&hdr), Some(tonemap)) if pass_plan.draws.iter().any(|d| matches!(d, Draw::Tonemap(_))) => {
                    Some(tonemap.bind_group(device, &textures[hdr.0 as usize].view, arena))
                }
                _ => None,
            };
            // Each pass in an encoder of its own, finished inside its error scopes: wgpu reports
            // what goes wrong inside a pass when its encoder finishes.
            let scopes = ErrorScopes::open(device);
            let mut encoder =
                device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(pass_plan.name) });
            let query = profiler.map(|p| p.begin_pass_query(pass_plan.name, &mut encoder));
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some(pass_plan.name),
                color_attachments: if color_attachment.is_some() {
                    std::slice::from_ref(&color_attachment)
                } else {
                    &[]
                },
                depth_stencil_attachment,
                timestamp_writes: query.as_ref().and_then(|q| q.render_pass_timestamp_writes()),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            for ((draw, binding), chosen) in pass_plan.draws.iter().zip(&bindings[index]).zip(&self.chosen[index]) {
                let id = draw.pipeline();
                pass.set_pipeline(&self.pipelines[&(*chosen, format)]);
                match (*draw, *binding) {
                    (Draw::Mesh { mesh, .. }, Binding::Flat(offsets)) => {
                        pass.set_bind_group(0, flat_group, &offsets);
                        self.store.draw(&mut pass, mesh, id.vertex_input().expect("a mesh pipeline"));
                    }
                    (Draw::Mesh { mesh, .. }, Binding::Lit(offsets, maps)) => {
                        pass.set_bind_group(0, lit_group.as_ref(), &offsets);
                        if let Some(maps) = maps {
                            pass.set_bind_group(1, &map_groups[&maps], &[]);
                        }
                        if matches!(chosen, PipelineId::Lit(v) if v.reflects) {
                            pass.set_bind_group(2, environment_group.as_ref(), &[]);
                        }
                        if let PipelineId::Lit(v) = chosen
                            && let lookups = Lookups::of(v)
                            && lookups.any()
                        {
                            let sun = lookups.sun.map(|_| sun_shadow_block.expect("staged with the plan's shadow"));
                            let local = lookups.local.then(|| local_shadow_block.expect("staged with the local maps"));
                            let offsets: Vec<u32> = sun.into_iter().chain(local).collect();
                            pass.set_bind_group(3, &lookup_groups[&lookups.index()], &offsets);
                        }
                        self.store.draw(&mut pass, mesh, id.vertex_input().expect("a mesh pipeline"));
                    }
                    (Draw::Mesh { mesh, .. }, Binding::Shadow(offsets)) => {
                        pass.set_bind_group(0, caster_group.as_ref(), &offsets);
                        self.store.draw(&mut pass, mesh, id.vertex_input().expect("a mesh pipeline"));
                    }
                    (Draw::Mesh { mesh, .. }, Binding::Volume(offsets)) => {
                        pass.set_bind_group(0, volume_group.as_ref(), &offsets);
                        self.store.draw(&mut pass, mesh, id.vertex_input().expect("a mesh pipeline"));
                    }
                    (Draw::Tonemap(_), Binding::Tonemap(offset)) => {
                        pass.set_bind_group(0, tonemap_group, &[offset]);
                        TonemapPass::draw(&mut pass);
                    }
                    (Draw::SkyBake { .. }, Binding::Sky(offset)) => {
                        pass.set_bind_group(0, bake_group.as_ref(), &[offset]);
                        SkyPass::draw(&mut pass);
                    }
                    (Draw::Sky { .. }, Binding::Sky(offset)) => {
                        pass.set_bind_group(0, sky_group.as_ref(), &[offset]);
                        SkyPass::draw(&mut pass);
                    }
                    (Draw::Mirror { .. }, Binding::Mirror(offset)) => {
                        pass.set_bind_group(0, mirror_group.as_ref(), &[offset]);
                        MirrorPass::draw(&mut pass);
                    }
                    (Draw::CornerClear { .. }, _) => ShadowPass::draw_corner_clear(&mut pass),
                    (Draw::ShadowMapView { packed, layer, .. }, _) => {
                        let map = &textures[pass_plan.reads[0].0 as usize].layers[layer as usize][0];
                        let view = self.map_view.as_mut().expect("prepared");
                        pass.set_bind_group(0, view.bind_group(device, packed, layer, map), &[]);
                        pass.draw(0..3, 0..1);
                    }
                    (Draw::SkyMip { face, level }, _) => {
                        let cube = pass_plan.reads[0];
                        let above = &textures[cube.0 as usize].layers[face as usize][level as usize - 1];
                        let group = self.sky.as_mut().expect("prepared").mip_group(device, above);
                        pass.set_bind_group(0, &group, &[]);
                        SkyPass::draw(&mut pass);
                    }
                    (Draw::Cabin { .. }, _) => self.cockpit.as_ref().expect("prepared").draw_cabin(&mut pass),
                    (Draw::Windshield, _) => self.cockpit.as_ref().expect("prepared").draw_windshield(&mut pass),
                    (draw, binding) => unreachable!("{draw:?} staged as {binding:?}"),
                }
            }
            drop(pass);
            if let (Some(profiler), Some(query)) = (profiler, query) {
                profiler.end_query(&mut encoder, query);
            }
            buffers.push(encoder.finish());
            self.errors.extend(scopes.close(|| format!("pass {:?}", pass_plan.name)));
        }
        if let Some(sky) = plan.lighting.as_ref().and_then(|l| l.sky).filter(|s| s.bakes) {
            self.kept_contents.sky = Some(sky.sky);
        }
        if let Some(reflection) = plan.lighting.as_ref().and_then(|l| l.reflection.as_ref()) {
            let previous = self.kept_contents.reflection;
            let (next_face, age) = match reflection.faces.last() {
                Some(&face) => ((face + 1) % 6, 0),
                None => previous.map_or((0, 0), |k| (k.next_face, k.age + 1)),
            };
            let (size, content) = (reflection.size, reflection.content);
            self.kept_contents.reflection = Some(KeptReflection { size, content, next_face, age });
        }
        if let Some(s) = plan.lighting.as_ref().and_then(|l| l.shadow.as_ref()) {
            self.kept_contents.sun_shadow = KeptSunShadow::after(s, self.kept_contents.sun_shadow);
        }
        if let Some(m) = plan.lighting.as_ref().and_then(|l| l.mirror) {
            let age = match self.kept_contents.mirror {
                Some(kept) if !m.renders => kept.age + 1,
                _ => 0,
            };
            let (mirror, size, samples, texcoords) = (m.mirror, m.size, m.samples, m.texcoords);
            self.kept_contents.mirror = Some(KeptMirror { mirror, size, samples, age, texcoords });
        }
        buffers
    }
}
