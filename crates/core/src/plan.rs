//! The frame plan: a pure description of a frame as passes over named views and textures. It
//! says which views a frame is seen from, which textures it needs (by descriptor, not by GPU
//! object), and an ordered list of passes, each with its view, its attachments and their load
//! and store operations, the textures it reads and its draws. `planner` derives plans from the
//! scene, the camera, the lights and the settings; `renderer` executes them. Nothing here makes
//! a GPU object.

use std::collections::BTreeMap;
use std::fmt;

use glam::{Mat4, Vec3};
use nvmc_scene::camera::CameraKind;
use nvmc_scene::lights::{LightKinds, LightList, SceneLights};
use nvmc_scene::material::ShadingModel;
use nvmc_scene::race::Aabb;
use nvmc_scene::world::Part;

use crate::lit_variant::{self, LightCode, LitOutput, LitTexture, LitVariant};
use crate::settings::{CubeContent, Lighting, MAX_CASCADES, ShadowFormat, Shadows, SkySource, Texturing, ToneMapper};
use nvmc_scene::mirror::Mirror;
use nvmc_scene::shadow::LightCamera;
use nvmc_scene::sky::{Sky, SkyIrradiance};

/// The faces of a cube map in wgpu's layer order.
pub const CUBE_FACE_NAMES: [&str; 6] = ["+X", "-X", "+Y", "-Y", "+Z", "-Z"];
use nvmc_scene::surface::{NormalSpace, Surface};

/// The colour format lit passes shade into when the HDR image is kept (linear, beyond 1).
pub const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// The colour format of the book's RGBA8 shadow maps (book §8.3.1).
pub const PACKED_SHADOW_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// A mesh of the renderer's mesh store; any pass can draw any mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MeshHandle(pub u32);

/// A render pipeline the renderer may need. Each maps to one WGSL entry-point pair of one pass
/// module.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PipelineId {
    /// Flat-coloured triangles (book §2.5.3). `under_edges`: pushed back by a depth bias so the
    /// edges drawn over them win; without edges no bias, which at a few pixels per frame would
    /// push whole triangles behind their neighbours (its slope term grows as pixels shrink).
    /// `masked`: only where the cockpit stencil is 0 (book §5.3.4).
    Fill { masked: bool, under_edges: bool },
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
    /// Lit solids (book chapter 6).
    Lit(LitVariant),
    /// HDR to display colours.
    Tonemap(ToneMapper),
    /// One face of the analytic sky's cube map (book §7.7.3), from Preetham's model.
    SkyBake,
    /// One mip level of a sky cube's face from the level above: the blur rough reflections read.
    SkyMip,
    /// The sky's cube drawn at infinity where nothing opaque was drawn, with the sun's disc.
    /// `masked` as `Lit`'s; `output` linear or tone-mapped as the lit draws of its pass.
    Sky { masked: bool, output: LitOutput },
    /// The car's mirror textured with its mirrored camera's image (book §7.6); `masked` and
    /// `output` as `Lit`'s.
    Mirror { masked: bool, output: LitOutput },
    /// A shadow caster seen from the sun (book §8.3): depth only, or with `packed` its depth
    /// written as RGBA8 digits; both faces, pushed back by `slope_bias` (an f32's bits) times
    /// its depth slope.
    ShadowCaster { packed: bool, slope_bias: u32 },
    /// The far depth (and with `packed` its RGBA8 digits) over the top-left `extent` (an f32's
    /// bits) of a layer's side: a corner map's clear that leaves the rest of its layer alone.
    CornerClear { packed: bool, extent: u32 },
    /// The depth of the main view's draws the sun lights, which its shadow volumes are counted
    /// against (book §8.5).
    VolumeDepth,
    /// A caster's shadow volume counted into the stencil where it fails the depth test.
    VolumeStencil,
    /// One layer of the sun's maps drawn grey by depth for the Shadows panel, its top-left
    /// `extent` (an f32's bits) filling the view; `packed` reads the RGBA8 digits.
    ShadowMapView { packed: bool, extent: u32 },
}

/// The vertex data a pipeline reads from the mesh store.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VertexInput {
    /// Positions and the triangle list.
    Positions,
    /// Positions and the edge list (lines).
    Edges,
    /// Positions and normals smoothed at the lighting's crease angle, vertices split at creases.
    Shaded,
    /// `Shaded`'s streams, then texture coordinates and tangents (xyz, and w the handedness) for
    /// textures and tangent-space normal maps (book §7.4, §7.8.3).
    Textured,
    /// A model's own vertices (its normals as the file gives them), first uvs, tangents and
    /// second uvs: what its material's maps read.
    Model,
    /// Every face on its own corners with its normal and centroid: flat shading (book §6.8).
    Faceted,
    /// The mesh's shadow-volume geometry (`nvmc_scene::shadow_volume::VolumeMesh`): positions,
    /// face normals with roles, and its triangle list.
    Volume,
}

impl PipelineId {
    /// What the pipeline reads from the mesh store; None for screen-space draws.
    pub fn vertex_input(&self) -> Option<VertexInput> {
        match self {
            PipelineId::Fill { .. }
            | PipelineId::DepthOnly
            | PipelineId::ShadowCaster { .. }
            | PipelineId::VolumeDepth => Some(VertexInput::Positions),
            PipelineId::VolumeStencil => Some(VertexInput::Volume),
            PipelineId::Edges { .. } => Some(VertexInput::Edges),
            PipelineId::Lit(v) if matches!(v.texture, LitTexture::Model { .. }) => Some(VertexInput::Model),
            PipelineId::Lit(v) if v.texture != LitTexture::None => Some(VertexInput::Textured),
            PipelineId::Lit(v) if v.model == ShadingModel::Flat => Some(VertexInput::Faceted),
            PipelineId::Lit(_) => Some(VertexInput::Shaded),
            _ => None,
        }
    }
}

impl fmt::Display for PipelineId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PipelineId::Lit(v) => {
                let c = v.lights;
                let count = |code: LightCode, name: &str| match code {
                    LightCode::Calls(0) => None,
                    LightCode::Calls(n) => Some(format!("{n} {name}")),
                    LightCode::Loop => Some(format!("{name} loop")),
                };
                let kinds: Vec<String> = c
                    .sun
                    .then(|| "sun".to_owned())
                    .into_iter()
                    .chain(
                        [count(c.points, "point"), count(c.spots, "spot"), count(c.rects, "area")]
                            .into_iter()
                            .flatten(),
                    )
                    .collect();
                let kinds = if kinds.is_empty() { "ambient only".to_owned() } else { kinds.join(" + ") };
                let area = if c.rects.is_present() { format!(", area {}", v.area.name()) } else { String::new() };
                let masked = if v.masked { ", masked" } else { "" };
                let masked = if v.sky_ambient { format!(", sky ambient{masked}") } else { masked.to_owned() };
                let masked = if v.reflects { format!(", reflecting{masked}") } else { masked };
                let masked = if v.mirrored { format!("{masked}, mirrored") } else { masked };
                let masked = if v.headlight_pattern { format!(", headlight pattern{masked}") } else { masked };
                let masked = match v.shadow.filter_and_book() {
                    None if v.shadow == lit_variant::ShadowLookup::Stencil { sun_blocked: true } => {
                        format!(", where shadow volumes block the sun{masked}")
                    }
                    None if v.shadow == lit_variant::ShadowLookup::Stencil { sun_blocked: false } => {
                        format!(", where no shadow volume is{masked}")
                    }
                    None => masked,
                    Some((filter, book)) => {
                        let packed =
                            if matches!(v.shadow, lit_variant::ShadowLookup::Packed { .. }) { " RGBA8" } else { "" };
                        let book = if book { " × 0.6" } else { "" };
                        format!(", sun shadow{packed} {}{book}{masked}", filter.name())
                    }
                };
                let l = v.local_shadows;
                let masked = match (l.points, l.spots) {
                    (0, 0) => masked,
                    (points, spots) => format!("{masked}, shadows of {points} lamp(s) and {spots} spot(s)"),
                };
                let masked = match v.shadow_view {
                    crate::settings::ShadowView::Shaded => masked,
                    view => format!("{masked}, showing {}", view.name()),
                };
                let texture = match v.texture {
                    LitTexture::None => "",
                    LitTexture::Albedo => ", textured",
                    LitTexture::NormalMapped(NormalSpace::Tangent) => ", textured, tangent-space normal map",
                    LitTexture::NormalMapped(NormalSpace::Object) => ", textured, object-space normal map",
                    LitTexture::Model { normal_map: false } => ", model maps",
                    LitTexture::Model { normal_map: true } => ", model maps, tangent-space normal map",
                };
                let output = match v.output {
                    LitOutput::Hdr => String::new(),
                    LitOutput::Display(operator) => format!(", tone-mapped {}", operator.name()),
                };
                write!(f, "Lit({}, {kinds}{area}{texture}{masked}{output})", v.model)
            }
            PipelineId::Tonemap(operator) => write!(f, "Tonemap({})", operator.name()),
            PipelineId::ShadowCaster { packed, slope_bias } => {
                let packed = if *packed { "RGBA8 digits" } else { "depth" };
                write!(f, "ShadowCaster({packed}, slope bias {})", f32::from_bits(*slope_bias))
            }
            PipelineId::CornerClear { packed, extent } => {
                let packed = if *packed { "RGBA8 digits" } else { "depth" };
                write!(f, "CornerClear({packed}, top-left {} of the side)", f32::from_bits(*extent))
            }
            PipelineId::ShadowMapView { packed, extent } => {
                let packed = if *packed { "RGBA8 digits" } else { "depth" };
                write!(f, "ShadowMapView({packed}, top-left {} of the side)", f32::from_bits(*extent))
            }
            PipelineId::Sky { masked, output } | PipelineId::Mirror { masked, output } => {
                let name = if matches!(self, PipelineId::Sky { .. }) { "Sky" } else { "Mirror" };
                let masked = if *masked { ", masked" } else { "" };
                match output {
                    LitOutput::Hdr => write!(f, "{name}(linear{masked})"),
                    LitOutput::Display(operator) => write!(f, "{name}(tone-mapped {}{masked})", operator.name()),
                }
            }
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
#[derive(Clone, Debug, PartialEq)]
pub struct MeshSummary {
    pub handle: MeshHandle,
    pub part: Part,
    /// The model material's own name (glTF `materials[i].name`), which names its draws.
    pub name: Option<std::sync::Arc<str>>,
    pub placement: Placement,
    pub triangles: u32,
    /// In the mesh's own space; None for an empty mesh.
    pub bounds: Option<Aabb>,
    /// The material's own reflection model, if it names one.
    pub model: Option<ShadingModel>,
    /// What it wears when the frame is textured.
    pub surface: Option<SurfaceSummary>,
    /// A model material's own maps, which textured frames draw.
    pub maps: Option<MapsSummary>,
}

impl MeshSummary {
    /// What names the mesh: its part, and its model material's name if it has one
    /// (`CarBody body_paint`).
    pub fn label(&self) -> String {
        match &self.name {
            Some(name) => format!("{:?} {name}", self.part),
            None => format!("{:?}", self.part),
        }
    }
}

/// A model material's maps as the planner sees them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MapsSummary {
    pub normal_map: bool,
}

/// A mesh's surface, and whether the renderer's texture set has a normal map for it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SurfaceSummary {
    pub surface: Surface,
    pub normal_map: bool,
}

/// What one pass draws, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Draw {
    Mesh {
        pipeline: PipelineId,
        mesh: MeshHandle,
    },
    /// The cockpit's cabin: `CockpitMask`, `CabinStencil` or `CabinOverlay`.
    Cabin {
        pipeline: PipelineId,
    },
    Windshield,
    /// A full-screen triangle that reads the pass's first texture.
    Tonemap(ToneMapper),
    /// A full-screen triangle writing one face of the sky's cube (+X, −X, +Y, −Y, +Z, −Z).
    SkyBake {
        face: u32,
    },
    /// A full-screen triangle writing mip `level` of face `face` of the pass's first read, from
    /// `level − 1`.
    SkyMip {
        face: u32,
        level: u32,
    },
    /// The sky behind everything: the baked `cube`, or with None the photographs of
    /// `--textures` (`cubemap/*.jpg`), which the renderer holds.
    Sky {
        pipeline: PipelineId,
        cube: Option<TextureId>,
    },
    /// A full-screen triangle writing layer `layer` of the pass's first read (the sun's maps),
    /// grey by depth, its top-left `extent` (an f32's bits) filling the view.
    ShadowMapView {
        packed: bool,
        layer: u32,
        extent: u32,
    },
    /// The clear of a map in the top-left `extent` (an f32's bits) of its layer (`CornerClear`),
    /// before its casters.
    CornerClear {
        packed: bool,
        extent: u32,
    },
    /// The car's mirror (the plan's `LightingPlan::mirror`), its glass showing `texture`.
    Mirror {
        pipeline: PipelineId,
        texture: TextureId,
    },
}

impl Draw {
    pub fn pipeline(&self) -> PipelineId {
        match *self {
            Draw::Mesh { pipeline, .. }
            | Draw::Cabin { pipeline }
            | Draw::Sky { pipeline, .. }
            | Draw::Mirror { pipeline, .. } => pipeline,
            Draw::Windshield => PipelineId::Windshield,
            Draw::Tonemap(operator) => PipelineId::Tonemap(operator),
            Draw::SkyBake { .. } => PipelineId::SkyBake,
            Draw::SkyMip { .. } => PipelineId::SkyMip,
            Draw::ShadowMapView { packed, extent, .. } => PipelineId::ShadowMapView { packed, extent },
            Draw::CornerClear { packed, extent } => PipelineId::CornerClear { packed, extent },
        }
    }
}

/// Where the frame is seen from: world to clip space, the car's frame and the eye. Draws wholly
/// outside a view are not planned into its passes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// World to clip space, in the plan's depth convention.
    pub view_proj: Mat4,
    /// Car space to world space.
    pub car_frame: Mat4,
    /// The eye in world space (lighting needs the view vector).
    pub eye: Vec3,
}

impl View {
    /// Whether some of `mesh` may lie inside the view volume's four sides and in front of the
    /// eye. Each side is a plane in clip space (x = ±w, y = ±w, w = 0); a box is culled only when
    /// all eight corners lie beyond the same one, so the test never drops a visible mesh.
    pub fn may_see(&self, mesh: &MeshSummary) -> bool {
        let Some(bounds) = mesh.bounds else { return true };
        self.may_see_box(&bounds, mesh.placement)
    }

    /// `may_see` for a box placed so.
    pub fn may_see_box(&self, bounds: &Aabb, placement: Placement) -> bool {
        let to_clip = self.view_proj * self.model(placement);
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

    /// The model matrix of a mesh placed so.
    pub fn model(&self, placement: Placement) -> Mat4 {
        match placement {
            Placement::World => Mat4::IDENTITY,
            Placement::Car => self.car_frame,
        }
    }
}

/// A named view of the plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewPlan {
    pub name: &'static str,
    pub view: View,
}

/// Index into `FramePlan::views`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ViewId(pub u8);

/// Index into `FramePlan::textures`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TextureId(pub u8);

/// How big a texture is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TextureSize {
    /// The frame's size: reallocated when the window resizes.
    Frame,
    /// Its own size, whatever the frame's (a shadow map, a mirror, a cube face).
    Fixed { width: u32, height: u32 },
}

/// A texture by what it is, not which GPU object holds it: the renderer's pool hands out any
/// texture with the same resolved descriptor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TextureDesc {
    pub size: TextureSize,
    pub format: wgpu::TextureFormat,
    pub mip_levels: u32,
    pub layers: u32,
    /// Its layers are sampled as a 2D array (shadow maps), not as a cube.
    pub array: bool,
    pub samples: u32,
    pub usage: wgpu::TextureUsages,
}

impl TextureDesc {
    /// A one-level, one-layer texture the size of the frame.
    pub fn frame_sized(format: wgpu::TextureFormat, samples: u32, usage: wgpu::TextureUsages) -> TextureDesc {
        TextureDesc { size: TextureSize::Frame, format, mip_levels: 1, layers: 1, array: false, samples, usage }
    }

    /// Width and height for a frame of `frame` pixels.
    pub fn extent(&self, frame: (u32, u32)) -> (u32, u32) {
        match self.size {
            TextureSize::Frame => frame,
            TextureSize::Fixed { width, height } => (width, height),
        }
    }

    /// GPU memory for a frame of `frame` pixels, every mip level and sample counted.
    pub fn bytes(&self, frame: (u32, u32)) -> u64 {
        let (width, height) = self.extent(frame);
        let texel = self.format.block_copy_size(None).unwrap_or_else(|| {
            // Combined depth-stencil formats have no single copy size: depth and stencil planes.
            let depth = self.format.block_copy_size(Some(wgpu::TextureAspect::DepthOnly)).unwrap_or(4);
            let stencil = self.format.block_copy_size(Some(wgpu::TextureAspect::StencilOnly)).unwrap_or(0);
            depth + stencil
        }) as u64;
        let level_texels: u64 = (0..self.mip_levels)
            .map(|level| ((width >> level).max(1) as u64) * ((height >> level).max(1) as u64))
            .sum();
        level_texels * texel * self.layers as u64 * self.samples as u64
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TexturePlan {
    pub name: &'static str,
    pub desc: TextureDesc,
    /// Its contents outlive the frame: the renderer keeps it by name, not in the pool, and a
    /// plan may read it without writing it (the sky's cube between two moves of the sun).
    pub kept: bool,
}

/// What a colour attachment renders into.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Target {
    /// The caller's target: the offscreen image or the window.
    Output,
    Texture(TextureId),
    /// One mip level of one layer of a texture: a cube's face.
    Layer {
        texture: TextureId,
        layer: u32,
        level: u32,
    },
}

impl Target {
    /// The texture as a whole, which is what passes read: any layer written counts.
    fn whole(self) -> Target {
        match self {
            Target::Layer { texture, .. } => Target::Texture(texture),
            other => other,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColorAttachment {
    /// Where the samples are rendered.
    pub target: Target,
    /// Where a multisampled target is resolved to.
    pub resolve: Option<Target>,
    /// Cleared to this display or linear colour, or None to keep what is there.
    pub clear: Option<[f64; 4]>,
    /// Whether `target` keeps its samples after the pass (a resolved target need not).
    pub store: bool,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepthAttachment {
    pub texture: TextureId,
    /// The layer of an array texture rendered into; None for a texture of one layer.
    pub layer: Option<u32>,
    /// Cleared to this depth, or None to keep what is there.
    pub clear: Option<f32>,
    /// Whether later passes may read or load the depth (and stencil).
    pub store: bool,
}

/// One render pass, in order.
#[derive(Clone, Debug, PartialEq)]
pub struct PassPlan {
    pub name: &'static str,
    /// The view its mesh draws are seen from; None for a pass drawn in screen space only.
    pub view: Option<ViewId>,
    pub color: Option<ColorAttachment>,
    pub depth: Option<DepthAttachment>,
    /// Textures it samples.
    pub reads: Vec<TextureId>,
    pub draws: Vec<Draw>,
}

impl PassPlan {
    /// The resources whose contents the pass leaves for later passes or the frame.
    fn writes(&self) -> Vec<Target> {
        let mut writes = Vec::new();
        if let Some(color) = &self.color {
            if color.store {
                writes.push(color.target.whole());
            }
            writes.extend(color.resolve.map(Target::whole));
        }
        if let Some(depth) = &self.depth
            && depth.store
        {
            writes.push(Target::Texture(depth.texture));
        }
        writes
    }

    /// The resources whose earlier contents the pass needs: what it samples and what it loads.
    fn needs(&self) -> Vec<Target> {
        let mut needs: Vec<Target> = self.reads.iter().map(|&t| Target::Texture(t)).collect();
        if let Some(color) = &self.color
            && color.clear.is_none()
        {
            needs.push(color.target);
        }
        if let Some(depth) = &self.depth
            && depth.clear.is_none()
        {
            needs.push(Target::Texture(depth.texture));
        }
        needs
    }
}

/// What a pipeline depends on in the pass it is drawn in: formats, sample count and the depth
/// convention; never the frame's size, so a resize compiles nothing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PassFormat {
    pub color: Option<wgpu::TextureFormat>,
    pub depth: Option<wgpu::TextureFormat>,
    pub samples: u32,
    pub reversed_z: bool,
}

impl PassFormat {
    /// The one colour target of a pipeline drawn into this pass (none for a depth-only pass).
    pub fn color_targets(
        &self,
        blend: Option<wgpu::BlendState>,
        write_mask: wgpu::ColorWrites,
    ) -> [Option<wgpu::ColorTargetState>; 1] {
        [self.color.map(|format| wgpu::ColorTargetState { format, blend, write_mask })]
    }
}

/// The caller's target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OutputPlan {
    pub width: u32,
    pub height: u32,
    pub format: wgpu::TextureFormat,
}

/// What a lit frame uploads besides meshes: the lights, which of them reach each mesh, and the
/// tone-mapping parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct LightingPlan {
    pub settings: Lighting,
    pub lights: SceneLights,
    /// The lights that reach each lit mesh.
    pub reaching: BTreeMap<MeshHandle, LightList>,
    /// Lights that reach a draw but did not fit its light window: the farthest ones.
    pub left_out: usize,
    /// How the frame's textures are sampled; None for an untextured frame.
    pub texturing: Option<Texturing>,
    /// The sky drawn behind the scene; None where the frame clears to a colour.
    pub sky: Option<SkyPlan>,
    /// The sky's light for `AmbientSource::Sky`; None with the constant ambient term.
    pub sky_ambient: Option<SkyIrradiance>,
    /// The dynamic reflection cube's faces this frame renders; None without dynamic reflections.
    pub reflection: Option<ReflectionPlan>,
    /// The mirror the frame shows; None where its camera sees none (or mirrors are off).
    pub mirror: Option<MirrorPlan>,
    /// The sun's shadow maps; None without shadows or without a sun.
    pub shadow: Option<ShadowPlan>,
    /// The local lights' shadow maps (the headlights', the nearest lamps'); None without.
    pub local_shadow: Option<LocalShadowPlan>,
}

/// A local light of the frame's `SceneLights`, by index.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LocalLight {
    Spot(u32),
    Point(u32),
}

/// A local light that casts shadows through maps of its own: a spot one perspective map, a lamp
/// a cube of six (book §8.2's light camera for each).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalCaster {
    pub light: LocalLight,
    /// Its first layer of the "local shadow" texture.
    pub first_layer: u32,
    /// The normal offset: metres per metre from the light (a texel's width grows with distance).
    pub normal_per_metre: f32,
}

/// The local lights' shadow maps a frame renders and looks up: layer k of the "local shadow"
/// texture is what `layers[k]` (world to clip space) sees.
#[derive(Clone, Debug, PartialEq)]
pub struct LocalShadowPlan {
    pub layers: Vec<Mat4>,
    pub casters: Vec<LocalCaster>,
    pub size: u32,
}

impl LocalShadowPlan {
    /// The shadow word of `light`'s entry in a light window (lit_lights.wgsl's `PointSpot::shadow`):
    /// its first layer (−1 for none), 1 for a cube, the normal offset per metre.
    pub fn word(plan: Option<&LocalShadowPlan>, light: LocalLight) -> [f32; 4] {
        let caster = plan.and_then(|p| p.caster(light));
        match caster {
            None => [-1.0, 0.0, 0.0, 0.0],
            Some(c) => {
                let cube = matches!(light, LocalLight::Point(_));
                [c.first_layer as f32, if cube { 1.0 } else { 0.0 }, c.normal_per_metre, 0.0]
            }
        }
    }

    pub fn casts(&self, light: LocalLight) -> bool {
        self.caster(light).is_some()
    }

    pub fn caster(&self, light: LocalLight) -> Option<&LocalCaster> {
        self.casters.iter().find(|c| c.light == light)
    }
}

/// The sun's shadow maps a frame looks up (book chapter 8): layer k of the "sun shadow" texture
/// holds what `layers[k]` sees.
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowPlan {
    /// The settings, clamped.
    pub shadows: Shadows,
    /// Towards the sun.
    pub sun: Vec3,
    /// The cascades (the book's one camera), then with `car` the car's camera.
    pub layers: Vec<LightCamera>,
    pub car: bool,
    /// The layers rendered this frame; the others hold what an earlier frame rendered.
    pub rendered: Vec<u32>,
}

impl ShadowPlan {
    /// Layers that hold the static world: the cascades.
    pub fn cascades(&self) -> &[LightCamera] {
        &self.layers[..self.layers.len() - self.car as usize]
    }
}

/// The sun's static cascades a kept shadow texture holds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeptSunShadow {
    pub sun: Vec3,
    pub size: u32,
    pub format: ShadowFormat,
    /// The texture's layers.
    pub layers: u32,
    /// Each cascade's camera as it was rendered.
    pub cascades: [Option<LightCamera>; MAX_CASCADES as usize],
}

impl KeptSunShadow {
    /// What the kept texture holds once `plan` is rendered over what it held (`previous`);
    /// None for the book's map, which is not kept.
    pub fn after(plan: &ShadowPlan, previous: Option<KeptSunShadow>) -> Option<KeptSunShadow> {
        if plan.shadows.mode != crate::settings::ShadowMode::Maps {
            return None;
        }
        let layers = plan.layers.len() as u32;
        let (sun, size, format) = (plan.sun, plan.shadows.size, plan.shadows.format);
        let previous = previous.filter(|k| k.holds(sun, &plan.shadows, layers));
        let mut cascades = previous.map_or([None; MAX_CASCADES as usize], |k| k.cascades);
        for &layer in plan.rendered.iter().filter(|&&l| (l as usize) < plan.cascades().len()) {
            cascades[layer as usize] = Some(plan.layers[layer as usize]);
        }
        Some(KeptSunShadow { sun, size, format, layers, cascades })
    }

    /// Whether its cascades hold the static world under the sun at `sun` for a texture of
    /// `layers` layers made by `shadows`.
    pub fn holds(&self, sun: Vec3, shadows: &Shadows, layers: u32) -> bool {
        self.sun == sun && self.size == shadows.size && self.format == shadows.format && self.layers == layers
    }
}

/// The car's mirror a frame shows (book §7.6), and whether it renders the mirror's image anew.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MirrorPlan {
    pub mirror: Mirror,
    pub size: u32,
    pub samples: u32,
    /// Rendered this frame; otherwise the kept image of an earlier frame is shown.
    pub renders: bool,
    /// Car space to the clip space of the mirrored camera that rendered the image: the glass's
    /// projective texture coordinates.
    pub texcoords: Mat4,
}

/// The faces of the dynamic reflection cube (`size`² each) a frame renders, in order.
#[derive(Clone, Debug, PartialEq)]
pub struct ReflectionPlan {
    pub size: u32,
    pub content: CubeContent,
    /// None between updates (`ReflectionCube::interval`): the cube keeps what it holds.
    pub faces: Vec<u32>,
}

/// What the renderer's kept textures hold, so that a plan renders only what changed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Kept {
    /// The sky the analytic sky's cube holds.
    pub sky: Option<Sky>,
    /// The dynamic reflection cube, once all its faces are rendered.
    pub reflection: Option<KeptReflection>,
    /// The mirror's image.
    pub mirror: Option<KeptMirror>,
    /// The sun's static cascades.
    pub sun_shadow: Option<KeptSunShadow>,
}

/// The image a mirror's kept texture holds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeptMirror {
    pub mirror: Mirror,
    pub size: u32,
    pub samples: u32,
    /// Frames since it was rendered (0 in the frame that rendered it).
    pub age: u32,
    /// As `MirrorPlan::texcoords` when it was rendered.
    pub texcoords: Mat4,
}

/// A dynamic reflection cube whose every face has been rendered at least once.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KeptReflection {
    pub size: u32,
    pub content: CubeContent,
    /// The face the round robin renders next.
    pub next_face: u32,
    /// Frames since faces were last rendered (0 in that frame).
    pub age: u32,
}

/// The sky a lit frame draws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SkyPlan {
    pub source: SkySource,
    /// The sky of the frame's lights; the analytic cube is baked from it.
    pub sky: Sky,
    /// Whether this frame bakes the analytic cube (the sun moved, or nothing is baked yet).
    pub bakes: bool,
    /// Whether it is drawn behind the scene; otherwise only reflections show it.
    pub drawn: bool,
}

#[derive(Clone, Debug, PartialEq)]
pub struct FramePlan {
    pub camera: CameraKind,
    pub output: OutputPlan,
    /// Near maps to depth 1 and far to 0 in every view.
    pub reversed_z: bool,
    pub views: Vec<ViewPlan>,
    pub textures: Vec<TexturePlan>,
    pub passes: Vec<PassPlan>,
    /// Textures the caller reads after the frame, besides the output (the benchmark's depth).
    pub exports: Vec<TextureId>,
    /// The meshes the plan considered, by handle, so `--explain` can name what each draw is.
    pub meshes: Vec<MeshSummary>,
    /// None for the chapters 2–5 look.
    pub lighting: Option<LightingPlan>,
}

impl FramePlan {
    pub fn view(&self, id: ViewId) -> &View {
        &self.views[id.0 as usize].view
    }

    pub fn texture(&self, id: TextureId) -> &TexturePlan {
        &self.textures[id.0 as usize]
    }

    pub fn mesh(&self, handle: MeshHandle) -> &MeshSummary {
        let index = self.meshes.binary_search_by_key(&handle, |m| m.handle).expect("a planned mesh");
        &self.meshes[index]
    }

    /// Every pipeline the plan draws with, by what it depends on, each once.
    pub fn pipeline_keys(&self) -> Vec<(PipelineId, PassFormat)> {
        let mut keys = Vec::new();
        for (index, pass) in self.passes.iter().enumerate() {
            let format = self.pass_format(index);
            for draw in &pass.draws {
                let key = (draw.pipeline(), format);
                if !keys.contains(&key) {
                    keys.push(key);
                }
            }
        }
        keys
    }

    /// The formats and sample count pass `index` renders with.
    pub fn pass_format(&self, index: usize) -> PassFormat {
        let pass = &self.passes[index];
        let format_of = |target: Target| match target {
            Target::Output => (self.output.format, 1),
            Target::Texture(id) | Target::Layer { texture: id, .. } => {
                (self.texture(id).desc.format, self.texture(id).desc.samples)
            }
        };
        let color = pass.color.map(|c| format_of(c.target));
        let depth = pass.depth.map(|d| self.texture(d.texture).desc);
        PassFormat {
            color: color.map(|(format, _)| format),
            depth: depth.map(|d| d.format),
            samples: color.map(|(_, samples)| samples).or(depth.map(|d| d.samples)).unwrap_or(1),
            reversed_z: self.reversed_z,
        }
    }

    /// The depth (and stencil) format of the first pass that has one.
    pub fn depth_format(&self) -> Option<wgpu::TextureFormat> {
        (0..self.passes.len()).find_map(|i| self.pass_format(i).depth)
    }

    /// The sample count of the first pass: the frame's MSAA.
    pub fn samples(&self) -> u32 {
        if self.passes.is_empty() { 1 } else { self.pass_format(0).samples }
    }

    /// Leaves out every pass whose output no later pass reads or loads and the frame does not
    /// show, and every texture no remaining pass names; texture ids are renumbered.
    pub fn without_unread_passes(mut self) -> FramePlan {
        let mut live: Vec<Target> = vec![Target::Output];
        live.extend(self.exports.iter().map(|&t| Target::Texture(t)));
        let mut kept = Vec::new();
        for pass in self.passes.into_iter().rev() {
            if pass.writes().iter().any(|w| live.contains(w)) {
                live.extend(pass.needs());
                kept.push(pass);
            }
        }
        kept.reverse();
        let named: Vec<TextureId> = (0..self.textures.len() as u8)
            .map(TextureId)
            .filter(|&id| self.exports.contains(&id) || kept.iter().any(|p| p.names(id)))
            .collect();
        let renumber = |id: TextureId| TextureId(named.iter().position(|&n| n == id).expect("a named texture") as u8);
        for pass in &mut kept {
            pass.renumber(&renumber);
        }
        self.exports = self.exports.iter().map(|&t| renumber(t)).collect();
        self.textures = named.iter().map(|&id| self.textures[id.0 as usize]).collect();
        self.passes = kept;
        self
    }

    /// Every distinct pipeline the plan uses, sorted.
    pub fn pipelines(&self) -> Vec<PipelineId> {
        let mut ids: Vec<PipelineId> = self.passes.iter().flat_map(|p| p.draws.iter().map(Draw::pipeline)).collect();
        ids.sort();
        ids.dedup();
        ids
    }

    pub fn uses_stencil(&self) -> bool {
        self.depth_format().is_some_and(|f| f.has_stencil_aspect())
    }

    pub fn uses_cockpit(&self) -> bool {
        self.passes.iter().flat_map(|p| &p.draws).any(|d| matches!(d, Draw::Cabin { .. } | Draw::Windshield))
    }

    /// Whether some pass renders into a texture of the HDR format.
    pub fn uses_hdr(&self) -> bool {
        self.textures.iter().any(|t| t.desc.format == HDR_FORMAT)
    }

    /// Triangles rasterised by fill, lit and depth draws.
    pub fn triangles(&self) -> u64 {
        self.passes
            .iter()
            .flat_map(|p| &p.draws)
            .filter_map(|d| match *d {
                Draw::Mesh {
                    pipeline:
                        PipelineId::Fill { .. }
                        | PipelineId::DepthOnly
                        | PipelineId::Lit(_)
                        | PipelineId::ShadowCaster { .. }
                        | PipelineId::VolumeDepth,
                    mesh,
                } => Some(self.mesh(mesh).triangles as u64),
                _ => None,
            })
            .sum()
    }

    /// The surfaces whose textures the frame samples, each once, in order.
    pub fn surfaces(&self) -> Vec<Surface> {
        let mut surfaces: Vec<Surface> = self
            .passes
            .iter()
            .flat_map(|p| &p.draws)
            .filter_map(|d| match *d {
                Draw::Mesh { pipeline: PipelineId::Lit(v), mesh }
                    if matches!(v.texture, LitTexture::Albedo | LitTexture::NormalMapped(_)) =>
                {
                    self.mesh(mesh).surface.map(|s| s.surface)
                }
                _ => None,
            })
            .collect();
        surfaces.sort();
        surfaces.dedup();
        surfaces
    }

    /// The light kinds the lit pipelines were built for (none for the chapters 2–5 look).
    pub fn light_kinds(&self) -> LightKinds {
        self.lighting.as_ref().map_or_else(LightKinds::default, |l| l.lights.kinds())
    }

    /// GPU memory of the plan's textures at its output size.
    pub fn texture_bytes(&self) -> u64 {
        self.textures.iter().map(|t| t.desc.bytes((self.output.width, self.output.height))).sum()
    }
}

impl PassPlan {
    fn names(&self, id: TextureId) -> bool {
        let target = Target::Texture(id);
        self.reads.contains(&id)
            || self.color.is_some_and(|c| c.target.whole() == target || c.resolve == Some(target))
            || self.depth.is_some_and(|d| d.texture == id)
            || self.draws.iter().any(|d| match *d {
                Draw::Sky { cube: Some(texture), .. } | Draw::Mirror { texture, .. } => texture == id,
                _ => false,
            })
    }

    fn renumber(&mut self, renumber: &impl Fn(TextureId) -> TextureId) {
        let target = |t: Target| match t {
            Target::Output => Target::Output,
            Target::Texture(id) => Target::Texture(renumber(id)),
            Target::Layer { texture, layer, level } => Target::Layer { texture: renumber(texture), layer, level },
        };
        for read in &mut self.reads {
            *read = renumber(*read);
        }
        for draw in &mut self.draws {
            if let Draw::Sky { cube: Some(texture), .. } | Draw::Mirror { texture, .. } = draw {
                *texture = renumber(*texture);
            }
        }
        if let Some(color) = &mut self.color {
            color.target = target(color.target);
            color.resolve = color.resolve.map(target);
        }
        if let Some(depth) = &mut self.depth {
            depth.texture = renumber(depth.texture);
        }
    }
}

fn mebibytes(bytes: u64) -> String {
    format!("{:.2} MiB", bytes as f64 / (1024.0 * 1024.0))
}

impl fmt::Display for FramePlan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let o = self.output;
        let z = if self.reversed_z { "reversed-Z" } else { "standard Z" };
        writeln!(
            f,
            "frame plan: camera {:?}, {}x{} {:?}, {} sample(s), {z}",
            self.camera,
            o.width,
            o.height,
            o.format,
            self.samples()
        )?;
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
            if let Some(t) = &lighting.texturing {
                let surfaces: Vec<String> = self.surfaces().iter().map(|s| format!("{s:?}")).collect();
                writeln!(
                    f,
                    "  textures: {} filtering, anisotropy {}, mip bias {}, normal maps {}; samples {}",
                    t.filter.name(),
                    t.anisotropy,
                    t.mip_bias,
                    if t.normal_maps { "on" } else { "off" },
                    if surfaces.is_empty() { "none".to_owned() } else { surfaces.join(", ") }
                )?;
            }
            if let Some(sky) = &lighting.sky {
                let bake = match (sky.source, sky.bakes) {
                    (SkySource::Analytic, true) => ", baked into its cube this frame (the sun moved)",
                    (SkySource::Analytic, false) => ", its cube kept from an earlier frame (the sun stood still)",
                    _ => "",
                };
                let d = sky.sky.sun_direction;
                writeln!(f, "  sky: {}, sun towards ({:.3}, {:.3}, {:.3}){bake}", sky.source.name(), d.x, d.y, d.z)?;
            }
            if lighting.shadow.as_ref().is_some_and(|s| s.shadows.mode == crate::settings::ShadowMode::Volumes) {
                writeln!(
                    f,
                    "  shadows: volumes, counted depth-fail in the main view's stencil (reflections and mirrors unshadowed)"
                )?;
            } else if let Some(s) = &lighting.shadow {
                let b = s.shadows.bias;
                let rendered: Vec<String> = s.rendered.iter().map(|l| l.to_string()).collect();
                writeln!(
                    f,
                    "  shadows: {}, {} cascade(s){}, {}² {}, filter {}, bias {} + {} × slope + {} texel(s) along the normal; layers rendered this frame: {}",
                    s.shadows.mode.name(),
                    s.cascades().len(),
                    if s.car { " and the car's map" } else { "" },
                    s.shadows.size,
                    s.shadows.format.name(),
                    s.shadows.filter.name(),
                    b.constant,
                    b.slope,
                    b.normal,
                    if rendered.is_empty() { "none (kept)".to_owned() } else { rendered.join(", ") }
                )?;
            }
            if let Some(l) = &lighting.local_shadow {
                let spots = l.casters.iter().filter(|c| matches!(c.light, LocalLight::Spot(_))).count();
                writeln!(
                    f,
                    "  local shadows: {spots} headlight map(s), {} lamp cube(s), {}² each, {} layer(s), rendered every frame",
                    l.casters.len() - spots,
                    l.size,
                    l.layers.len()
                )?;
            }
            if let Some(m) = &lighting.mirror {
                let which = if m.mirror.inside { "the rear-view mirror" } else { "the wing mirror" };
                let when = if m.renders { "rendered this frame" } else { "kept from an earlier frame" };
                writeln!(f, "  mirror: {which}, {}² texels, {} sample(s), {when}", m.size, m.samples)?;
            }
            if lighting.left_out > 0 {
                writeln!(
                    f,
                    "  {} light(s) left out where a draw is reached by more than {} point and spot lights or {} area lights",
                    lighting.left_out,
                    lit_variant::MAX_POINT_SPOTS_PER_DRAW,
                    lit_variant::MAX_RECTS_PER_DRAW
                )?;
            }
        }
        for (i, v) in self.views.iter().enumerate() {
            let e = v.view.eye;
            writeln!(f, "  view {i} {:?}: eye at ({:.2}, {:.2}, {:.2})", v.name, e.x, e.y, e.z)?;
        }
        let frame = (o.width, o.height);
        for (i, t) in self.textures.iter().enumerate() {
            let d = t.desc;
            let (w, h) = d.extent(frame);
            let size = match d.size {
                TextureSize::Frame => format!("{w}x{h} (frame-sized)"),
                TextureSize::Fixed { .. } => format!("{w}x{h}"),
            };
            let stencil = if d.format.has_stencil_aspect() { ", with stencil" } else { "" };
            let stencil = if t.kept { format!("{stencil}, kept across frames") } else { stencil.to_owned() };
            writeln!(
                f,
                "  texture {i} {:?}: {size} {:?}{stencil}, {} mip(s), {} layer(s), {} sample(s), {}",
                t.name,
                d.format,
                d.mip_levels,
                d.layers,
                d.samples,
                mebibytes(d.bytes(frame))
            )?;
        }
        writeln!(f, "  textures in all: {}", mebibytes(self.texture_bytes()))?;
        let pipelines: Vec<String> = self.pipelines().iter().map(PipelineId::to_string).collect();
        writeln!(f, "  pipelines: {}", pipelines.join(", "))?;
        let target_name = |t: Target| match t {
            Target::Output => "the output".to_owned(),
            Target::Texture(id) => format!("texture {} {:?}", id.0, self.texture(id).name),
            Target::Layer { texture, layer, level } => {
                format!("layer {layer} level {level} of texture {} {:?}", texture.0, self.texture(texture).name)
            }
        };
        for pass in &self.passes {
            let view = pass
                .view
                .map_or("screen space".to_owned(), |v| format!("view {} {:?}", v.0, self.views[v.0 as usize].name));
            writeln!(f, "  pass {:?} ({view}), {} draw(s)", pass.name, pass.draws.len())?;
            if let Some(c) = &pass.color {
                let load = if c.clear.is_some() { "clear" } else { "load" };
                let store = if c.store { "store" } else { "discard" };
                let resolve = c.resolve.map_or(String::new(), |r| format!(", resolved into {}", target_name(r)));
                writeln!(f, "    writes colour {} ({load}, {store}){resolve}", target_name(c.target))?;
            }
            if let Some(d) = &pass.depth {
                let load = if d.clear.is_some() { "clear" } else { "load" };
                let store = if d.store { "store" } else { "discard" };
                let target = match d.layer {
                    Some(layer) => Target::Layer { texture: d.texture, layer, level: 0 },
                    None => Target::Texture(d.texture),
                };
                writeln!(f, "    writes depth {} ({load}, {store})", target_name(target))?;
            }
            for &read in &pass.reads {
                writeln!(f, "    reads {}", target_name(Target::Texture(read)))?;
            }
            for draw in &pass.draws {
                match *draw {
                    Draw::Mesh { pipeline, mesh } => {
                        let m = self.mesh(mesh);
                        write!(f, "    {pipeline} {} ({:?} space, {} triangles", m.label(), m.placement, m.triangles)?;
                        match self.lighting.as_ref().and_then(|l| l.reaching.get(&mesh)) {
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
                    Draw::ShadowMapView { layer, extent, .. } => writeln!(
                        f,
                        "    ShadowMapView layer {layer} of the sun's maps, its top-left {} (full screen)",
                        f32::from_bits(extent)
                    )?,
                    Draw::CornerClear { extent, .. } => {
                        writeln!(f, "    CornerClear top-left {} of the layer (far depth)", f32::from_bits(extent))?
                    }
                    Draw::SkyMip { face, level } => writeln!(
                        f,
                        "    SkyMip face {} level {level} from level {} (full screen)",
                        CUBE_FACE_NAMES[face as usize],
                        level - 1
                    )?,
                    Draw::SkyBake { face } => {
                        writeln!(f, "    SkyBake face {} (full screen)", CUBE_FACE_NAMES[face as usize])?
                    }
                    Draw::Sky { pipeline, cube: Some(cube) } => writeln!(
                        f,
                        "    {pipeline} from {} (full screen, behind the scene)",
                        target_name(Target::Texture(cube))
                    )?,
                    Draw::Sky { pipeline, cube: None } => {
                        writeln!(f, "    {pipeline} from the photographed cube map (full screen, behind the scene)")?
                    }
                    Draw::Mirror { pipeline, texture } => writeln!(
                        f,
                        "    {pipeline} glass showing {} (projective texture coordinates)",
                        target_name(Target::Texture(texture))
                    )?,
                }
            }
        }
        write!(f, "  total: {} triangles", self.triangles())
    }
}
