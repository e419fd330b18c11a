//! Executes frame plans: owns the scene's GPU buffers and creates, on first use, exactly the
//! pipelines and targets a plan names.
//!
//! Colour targets hold display values (sRGB-encoded, in a `…Unorm` format), as the book's WebGL
//! canvas does. The chapters 2–5 look has only flat colours, which are display values already, so
//! nothing is encoded per pixel: on lavapipe an `…Srgb` target's per-pixel encoding made the
//! flat frame about 1.6x slower. Blending and MSAA resolves therefore mix display values, as in
//! the book's client; passes that shade in linear light encode when they write.

use std::collections::HashMap;

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use nvmc_scene::camera::CameraKind;
use nvmc_scene::lights::SceneLights;
use nvmc_scene::material::Material;
use nvmc_scene::mesh::Mesh;
use nvmc_scene::world::{self, Drawable};
use wgpu::util::DeviceExt;

use crate::cockpit::{self, CockpitGeometry};
use crate::gpu::Gpu;
use crate::lit::{self, LitResources};
use crate::plan::{
    Capabilities, Draw, FramePlan, HDR_FORMAT, MeshSummary, PassOutput, PipelineId, Placement, TargetPlan, View,
};
use crate::settings::{Lighting, RenderSettings};
use crate::tonemap::{self, ToneMapResources};

/// Uniform slots are addressed with dynamic offsets, which must be 256-byte aligned.
const OBJECT_SLOT: u64 = 256;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct FrameUniforms {
    view_proj: [[f32; 4]; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct ObjectUniforms {
    model: [[f32; 4]; 4],
    fill_color: [f32; 4],
}

struct GpuMesh {
    summary: MeshSummary,
    color: [f32; 4],
    vertices: wgpu::Buffer,
    triangles: wgpu::Buffer,
    triangle_indices: u32,
    /// The edge list, uploaded only once a plan draws edges.
    edge_list: Vec<u32>,
    edges: Option<wgpu::Buffer>,
}

/// Meshes that share a part and a material, edited together.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialGroup {
    pub label: String,
    pub part: nvmc_scene::world::Part,
    pub material: Material,
}

/// A mesh of the lit scene: the world cut into lighting cells, and the car. Its GPU buffers are
/// made the first time a lit plan draws it.
struct LitSource {
    summary: MeshSummary,
    material: Material,
    mesh: Mesh,
    gpu: Option<LitMesh>,
}

/// A mesh with normals smoothed at one crease angle (book §6.6), position and normal interleaved.
struct LitMesh {
    crease_degrees: f32,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
}

/// What changes from frame to frame.
#[derive(Clone, Copy, Debug)]
pub struct FrameState {
    /// Projection times view, for the plan's depth convention.
    pub view_proj: Mat4,
    /// The car's frame (car space to world space).
    pub car_frame: Mat4,
    /// Where the eye is, in world space (lighting needs the view vector).
    pub camera_position: Vec3,
}

impl FrameState {
    pub fn view(&self) -> View {
        View { view_proj: self.view_proj, car_frame: self.car_frame }
    }
}

/// The window- or image-sized attachments of one pass's targets.
struct Attachments {
    depth: Option<wgpu::TextureView>,
    multisampled_color: Option<wgpu::TextureView>,
}

/// The lit passes' 16-bit float target and the tone-mapping bind group that reads it.
struct HdrTarget {
    size: (u32, u32),
    view: wgpu::TextureView,
    tonemap: wgpu::BindGroup,
}

pub struct Renderer {
    meshes: Vec<GpuMesh>,
    lit_meshes: Vec<LitSource>,
    frame_uniforms: wgpu::Buffer,
    object_uniforms: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    layout: wgpu::PipelineLayout,
    pipelines: HashMap<(PipelineId, TargetPlan), wgpu::RenderPipeline>,
    cockpit: Option<CockpitGeometry>,
    attachments: HashMap<TargetPlan, Attachments>,
    hdr: Option<HdrTarget>,
    lit: Option<LitResources>,
    tonemap: Option<ToneMapResources>,
    caps: Capabilities,
}

/// The depth test of a pipeline; `or_equal` lets a line win over the triangle it lies on.
pub fn depth_compare(reversed_z: bool, or_equal: bool) -> wgpu::CompareFunction {
    use wgpu::CompareFunction as C;
    match (reversed_z, or_equal) {
        (false, false) => C::Less,
        (false, true) => C::LessEqual,
        (true, false) => C::Greater,
        (true, true) => C::GreaterEqual,
    }
}

impl Renderer {
    /// Uploads the static world (world space) and the car (car space) for the chapters 2–5 look,
    /// and prepares the lit scene: the same world cut into cells of `world::LIGHTING_CELL`, so a
    /// lit draw evaluates only the lights near it (uploaded on first use).
    pub fn new(gpu: &Gpu, world: &[Drawable], car: &[Drawable]) -> Renderer {
        let device = &gpu.device;
        let summary = |drawable: &Drawable, placement| MeshSummary {
            part: drawable.part,
            placement,
            triangles: drawable.mesh.triangle_count() as u32,
            bounds: drawable.mesh.bounds(),
            model: drawable.material.model,
        };
        let mut meshes = Vec::new();
        let placed = world.iter().map(|d| (d, Placement::World)).chain(car.iter().map(|d| (d, Placement::Car)));
        for (drawable, placement) in placed {
            let mesh = &drawable.mesh;
            let positions: Vec<[f32; 3]> = mesh.positions.iter().map(|p| p.to_array()).collect();
            let edges = mesh.edge_indices();
            let buffer = |label: &str, contents: &[u8], usage| {
                device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
            };
            meshes.push(GpuMesh {
                summary: summary(drawable, placement),
                color: drawable.color,
                vertices: buffer("vertices", bytemuck::cast_slice(&positions), wgpu::BufferUsages::VERTEX),
                triangles: buffer("triangles", bytemuck::cast_slice(&mesh.indices), wgpu::BufferUsages::INDEX),
                triangle_indices: mesh.indices.len() as u32,
                edge_list: edges,
                edges: None,
            });
        }
        let cells = world::chunked(world, world::LIGHTING_CELL);
        let lit_placed = cells.iter().map(|d| (d, Placement::World)).chain(car.iter().map(|d| (d, Placement::Car)));
        let lit_meshes = lit_placed
            .map(|(drawable, placement)| LitSource {
                summary: summary(drawable, placement),
                material: drawable.material,
                mesh: drawable.mesh.clone(),
                gpu: None,
            })
            .collect();
        let frame_uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame uniforms"),
            size: std::mem::size_of::<FrameUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let object_uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("object uniforms"),
            size: OBJECT_SLOT * meshes.len().max(1) as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let uniform = |binding, dynamic| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: dynamic,
                min_binding_size: None,
            },
            count: None,
        };
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("flat"),
            entries: &[uniform(0, false), uniform(1, true)],
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("flat"),
            layout: &bind_group_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: frame_uniforms.as_entire_binding() },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &object_uniforms,
                        offset: 0,
                        size: wgpu::BufferSize::new(std::mem::size_of::<ObjectUniforms>() as u64),
                    }),
                },
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("flat"),
            bind_group_layouts: &[Some(&bind_group_layout)],
            immediate_size: 0,
        });
        Renderer {
            meshes,
            lit_meshes,
            frame_uniforms,
            object_uniforms,
            bind_group,
            layout,
            pipelines: HashMap::new(),
            cockpit: None,
            attachments: HashMap::new(),
            hdr: None,
            lit: None,
            tonemap: None,
            caps: Capabilities { depth32_stencil8: gpu.has(wgpu::Features::DEPTH32FLOAT_STENCIL8) },
        }
    }

    /// The scene as the planner sees it.
    pub fn scene(&self) -> Vec<MeshSummary> {
        self.meshes.iter().map(|m| m.summary).collect()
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
        let scene: Vec<MeshSummary> = self.lit_meshes.iter().map(|m| m.summary).collect();
        FramePlan::lit(&scene, camera, view, settings, lighting, self.caps, color_format, lights)
    }

    /// The scene's materials, one entry per distinct (part, material) pair: what a materials
    /// panel edits. Chunks of one part share an entry.
    pub fn material_groups(&self) -> Vec<MaterialGroup> {
        let mut groups: Vec<MaterialGroup> = Vec::new();
        for mesh in &self.lit_meshes {
            let (part, material) = (mesh.summary.part, mesh.material);
            if !groups.iter().any(|g| g.part == part && g.material == material) {
                let same_part = groups.iter().filter(|g| g.part == part).count();
                let label = if same_part == 0 { format!("{part:?}") } else { format!("{part:?} {}", same_part + 1) };
                groups.push(MaterialGroup { label, part, material });
            }
        }
        groups
    }

    /// Replaces the material of every mesh in `group` (as returned by `material_groups`) with
    /// `material`, sanitized; takes effect from the next frame. Returns false for a stale group.
    pub fn set_group_material(&mut self, group: &MaterialGroup, material: Material) -> bool {
        let material = material.sanitized();
        let mut found = false;
        for mesh in self.lit_meshes.iter_mut().filter(|m| m.summary.part == group.part && m.material == group.material)
        {
            mesh.material = material;
            mesh.summary.model = material.model;
            found = true;
        }
        found
    }

    /// Whether the lit pass's GPU resources (light buffers, bind group) exist.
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

    pub fn has_cockpit_geometry(&self) -> bool {
        self.cockpit.is_some()
    }

    /// How many meshes have their edge list on the GPU.
    pub fn uploaded_edge_lists(&self) -> usize {
        self.meshes.iter().filter(|m| m.edges.is_some()).count()
    }

    /// Creates what `plan` needs and is not there yet.
    fn prepare(&mut self, gpu: &Gpu, plan: &FramePlan) {
        let device = &gpu.device;
        if plan.lighting.is_some() && self.lit.is_none() {
            self.lit = Some(LitResources::new(device, self.lit_meshes.len()));
        }
        let tone_maps = plan.pipelines().iter().any(|p| matches!(p, PipelineId::Tonemap(_)));
        if tone_maps && self.tonemap.is_none() {
            self.tonemap = Some(ToneMapResources::new(device));
        }
        for pass in &plan.passes {
            let targets = pass.targets;
            for draw in &pass.draws {
                let id = draw.pipeline();
                let (flat_layout, lit, tone) = (&self.layout, &self.lit, &self.tonemap);
                self.pipelines.entry((id, targets)).or_insert_with(|| match id {
                    PipelineId::CockpitMask
                    | PipelineId::CabinStencil
                    | PipelineId::CabinOverlay
                    | PipelineId::Windshield => cockpit::pipeline(device, id, &targets),
                    PipelineId::Lit(variant) => {
                        lit::pipeline(device, &lit.as_ref().expect("created above").layout, variant, &targets)
                    }
                    PipelineId::Tonemap(operator) => {
                        tonemap::pipeline(device, &tone.as_ref().expect("created above").layout, operator, &targets)
                    }
                    PipelineId::Fill { .. } | PipelineId::Edges { .. } | PipelineId::DepthOnly => {
                        crate::flat::pipeline(device, flat_layout, id, &targets)
                    }
                });
            }
        }
        for draw in plan.passes.iter().flat_map(|p| &p.draws) {
            match *draw {
                Draw::Mesh { pipeline: PipelineId::Edges { .. }, mesh } => {
                    let m = &mut self.meshes[mesh];
                    m.edges.get_or_insert_with(|| {
                        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                            label: Some("edges"),
                            contents: bytemuck::cast_slice(&m.edge_list),
                            usage: wgpu::BufferUsages::INDEX,
                        })
                    });
                }
                Draw::Mesh { pipeline: PipelineId::Lit(_), mesh } => {
                    let crease = plan.lighting.as_ref().expect("lit draws come with lighting").settings.crease_degrees;
                    let m = &mut self.lit_meshes[mesh];
                    if m.gpu.as_ref().is_none_or(|l| l.crease_degrees != crease) {
                        m.gpu = Some(upload_lit_mesh(device, &m.mesh, crease));
                    }
                }
                _ => {}
            }
        }
        if plan.uses_cockpit() && self.cockpit.is_none() {
            self.cockpit = Some(CockpitGeometry::new(device));
        }
        self.attachments.retain(|key, _| plan.passes.iter().any(|p| p.targets == *key));
        for pass in &plan.passes {
            let targets = pass.targets;
            self.attachments.entry(targets).or_insert_with(|| {
                let texture = |label: &str, format| {
                    sized_texture(
                        device,
                        label,
                        &targets,
                        targets.samples,
                        format,
                        wgpu::TextureUsages::RENDER_ATTACHMENT,
                    )
                };
                Attachments {
                    depth: targets.depth.map(|format| texture("depth", format)),
                    multisampled_color: match (targets.resolve, targets.color) {
                        (true, Some(format)) => Some(texture("multisampled colour", format)),
                        _ => None,
                    },
                }
            });
        }
        if plan.uses_hdr() {
            let main = *plan.main_targets();
            if self.hdr.as_ref().is_none_or(|h| h.size != (main.width, main.height)) {
                let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
                let view = sized_texture(device, "hdr colour", &main, 1, HDR_FORMAT, usage);
                let tonemap = self.tonemap.as_ref().expect("an HDR plan tone-maps").bind_group(device, &view);
                self.hdr = Some(HdrTarget { size: (main.width, main.height), view, tonemap });
            }
        }
    }

    /// Records `plan` into `encoder`, drawing into `output` (the plan's colour format and size;
    /// ignored by depth-only plans). `timestamps` brackets the main pass when given.
    pub fn encode(
        &mut self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        plan: &FramePlan,
        frame: &FrameState,
        output: Option<&wgpu::TextureView>,
        timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        self.prepare(gpu, plan);
        let model_of = |placement| match placement {
            Placement::World => Mat4::IDENTITY,
            Placement::Car => frame.car_frame,
        };
        // A frame is either lit or in the chapters 2–5 look: only its own uniforms are written.
        if let Some(lighting) = &plan.lighting {
            let lit = self.lit.as_mut().expect("prepared above");
            let meshes = self.lit_meshes.iter().map(|m| (model_of(m.summary.placement), m.material));
            lit.upload(gpu, lighting, frame, meshes);
            if let Some(tonemap) = &self.tonemap {
                tonemap.upload(gpu, lighting.settings.exposure);
            }
        } else {
            let uniforms = FrameUniforms { view_proj: frame.view_proj.to_cols_array_2d() };
            gpu.queue.write_buffer(&self.frame_uniforms, 0, bytemuck::bytes_of(&uniforms));
            let mut slots = vec![0u8; self.object_uniforms.size() as usize];
            for (index, mesh) in self.meshes.iter().enumerate() {
                let model = model_of(mesh.summary.placement).to_cols_array_2d();
                let object = ObjectUniforms { model, fill_color: mesh.color };
                let start = index * OBJECT_SLOT as usize;
                slots[start..start + std::mem::size_of::<ObjectUniforms>()]
                    .copy_from_slice(bytemuck::bytes_of(&object));
            }
            gpu.queue.write_buffer(&self.object_uniforms, 0, &slots);
        }

        let last_pass = plan.passes.len().saturating_sub(1);
        for (pass_index, pass_plan) in plan.passes.iter().enumerate() {
            let targets = &pass_plan.targets;
            let attachments = &self.attachments[targets];
            let destination = match pass_plan.output {
                PassOutput::Frame => output,
                PassOutput::Hdr => self.hdr.as_ref().map(|h| &h.view),
            };
            let color_attachment = match (targets.color, destination) {
                (Some(_), Some(destination)) => Some(wgpu::RenderPassColorAttachment {
                    view: attachments.multisampled_color.as_ref().unwrap_or(destination),
                    depth_slice: None,
                    resolve_target: attachments.multisampled_color.as_ref().map(|_| destination),
                    ops: wgpu::Operations {
                        load: match pass_plan.clear_color {
                            Some([r, g, b, a]) => wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a }),
                            None => wgpu::LoadOp::Load,
                        },
                        store: wgpu::StoreOp::Store,
                    },
                }),
                _ => None,
            };
            let depth_stencil_attachment = targets.depth.map(|format| wgpu::RenderPassDepthStencilAttachment {
                view: attachments.depth.as_ref().expect("prepared with the targets"),
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(if targets.reversed_z { 0.0 } else { 1.0 }),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: format
                    .has_stencil_aspect()
                    .then_some(wgpu::Operations { load: wgpu::LoadOp::Clear(0), store: wgpu::StoreOp::Discard }),
            });
            // The timer brackets the whole frame: it starts with the first pass, ends with the last.
            let timestamp_writes = timestamps.as_ref().map(|t| wgpu::RenderPassTimestampWrites {
                query_set: t.query_set,
                beginning_of_pass_write_index: if pass_index == 0 { t.beginning_of_pass_write_index } else { None },
                end_of_pass_write_index: if pass_index == last_pass { t.end_of_pass_write_index } else { None },
            });
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some(pass_plan.name),
                // A depth-only pipeline has no colour target at all, not an empty slot.
                color_attachments: if color_attachment.is_some() {
                    std::slice::from_ref(&color_attachment)
                } else {
                    &[]
                },
                depth_stencil_attachment,
                timestamp_writes,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            for draw in &pass_plan.draws {
                let pipeline = &self.pipelines[&(draw.pipeline(), *targets)];
                pass.set_pipeline(pipeline);
                match *draw {
                    Draw::Mesh { pipeline: PipelineId::Lit(variant), mesh } => {
                        let lit = self.lit.as_ref().expect("prepared above");
                        let m = self.lit_meshes[mesh].gpu.as_ref().expect("prepared above");
                        if variant.masked {
                            pass.set_stencil_reference(0);
                        }
                        pass.set_bind_group(0, &lit.bind_group, &lit.offsets(mesh));
                        pass.set_vertex_buffer(0, m.vertices.slice(..));
                        pass.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
                        pass.draw_indexed(0..m.index_count, 0, 0..1);
                    }
                    Draw::Mesh { pipeline: id, mesh } => {
                        let m = &self.meshes[mesh];
                        if matches!(id, PipelineId::Fill { masked: true } | PipelineId::Edges { masked: true }) {
                            pass.set_stencil_reference(0);
                        }
                        pass.set_bind_group(0, &self.bind_group, &[(mesh as u64 * OBJECT_SLOT) as u32]);
                        pass.set_vertex_buffer(0, m.vertices.slice(..));
                        if matches!(id, PipelineId::Edges { .. }) {
                            let edges = m.edges.as_ref().expect("prepared above");
                            pass.set_index_buffer(edges.slice(..), wgpu::IndexFormat::Uint32);
                            pass.draw_indexed(0..m.edge_list.len() as u32, 0, 0..1);
                        } else {
                            pass.set_index_buffer(m.triangles.slice(..), wgpu::IndexFormat::Uint32);
                            pass.draw_indexed(0..m.triangle_indices, 0, 0..1);
                        }
                    }
                    Draw::Cabin { .. } => {
                        let c = self.cockpit.as_ref().expect("prepared above");
                        pass.set_stencil_reference(cockpit::CABIN_STENCIL);
                        pass.set_vertex_buffer(0, c.cabin.slice(..));
                        pass.draw(0..c.cabin_vertices, 0..1);
                    }
                    Draw::Windshield => {
                        let c = self.cockpit.as_ref().expect("prepared above");
                        pass.set_vertex_buffer(0, c.windshield.slice(..));
                        pass.draw(0..c.windshield_vertices, 0..1);
                    }
                    Draw::Tonemap(_) => {
                        pass.set_bind_group(0, &self.hdr.as_ref().expect("prepared above").tonemap, &[]);
                        pass.draw(0..3, 0..1);
                    }
                }
            }
        }
    }
}

fn sized_texture(
    device: &wgpu::Device,
    label: &str,
    targets: &TargetPlan,
    samples: u32,
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::TextureView {
    device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d { width: targets.width, height: targets.height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: samples,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
        .create_view(&Default::default())
}

fn upload_lit_mesh(device: &wgpu::Device, mesh: &Mesh, crease_degrees: f32) -> LitMesh {
    let smooth = nvmc_scene::normals::smooth_normals(mesh, crease_degrees);
    let vertices: Vec<[f32; 6]> =
        smooth.positions.iter().zip(&smooth.normals).map(|(p, n)| [p.x, p.y, p.z, n.x, n.y, n.z]).collect();
    let buffer = |label: &str, contents: &[u8], usage| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
    };
    LitMesh {
        crease_degrees,
        vertices: buffer("lit vertices", bytemuck::cast_slice(&vertices), wgpu::BufferUsages::VERTEX),
        indices: buffer("lit triangles", bytemuck::cast_slice(&smooth.indices), wgpu::BufferUsages::INDEX),
        index_count: smooth.indices.len() as u32,
    }
}
