//! The lit pass (book chapter 6): solids shaded in linear HDR by the sun, the street lamps, the
//! headlights and the tunnel area lights through one reflection model of `lighting.wgsl`.
//!
//! Each pipeline is compiled for one `LitVariant`: the model and the kinds of light the scene
//! has are constants prepended to the WGSL, so a frame lit only by the sun contains no lamp,
//! spot or area-light code, and the model switch folds away.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use nvmc_scene::lights::{LightKinds, PointLight, RectLight, SpotLight};
use nvmc_scene::material::{Material, ShadingModel};

use crate::plan::{LightingPlan, TargetPlan};
use crate::renderer::{FrameState, depth_compare};
use crate::settings::AreaMode;
use crate::shaders;

/// One lit pipeline's compile-time choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LitVariant {
    pub model: ShadingModel,
    pub lights: LightKinds,
    /// Only meaningful with area lights; `Book` otherwise, so no duplicate pipelines exist.
    pub area: AreaMode,
    /// Only where the cockpit stencil is 0.
    pub masked: bool,
}

impl LitVariant {
    pub fn new(model: ShadingModel, lights: LightKinds, area: AreaMode, masked: bool) -> LitVariant {
        LitVariant { model, lights, area: if lights.rect { area } else { AreaMode::Book }, masked }
    }

    /// The WGSL of this variant: its constants, the lighting library and the lit pass.
    pub fn source(&self) -> String {
        let (area_mode, area_samples) = match self.area {
            AreaMode::Book => (0, 1),
            AreaMode::Exact => (1, 1),
            AreaMode::Reference(n) => (2, n.max(1)),
        };
        let k = self.lights;
        format!(
            "// Variant: {self:?}\nconst SHADING_MODEL: u32 = {}u;\nconst HAS_SUN: bool = {};\nconst HAS_POINT: bool = {};\n\
             const HAS_SPOT: bool = {};\nconst HAS_RECT: bool = {};\nconst AREA_MODE: u32 = {area_mode}u;\n\
             const AREA_SAMPLES: u32 = {area_samples}u;\n\n{}\n{}",
            self.model.index(),
            k.sun,
            k.point,
            k.spot,
            k.rect,
            shaders::LIGHTING_LIBRARY,
            shaders::LIT
        )
    }

    /// Vertex and fragment entry points: Gouraud lights vertices, every other model fragments.
    pub fn entry_points(&self) -> (&'static str, &'static str) {
        match self.model {
            ShadingModel::Gouraud => ("vs_gouraud", "fs_gouraud"),
            _ => ("vs_lit", "fs_lit"),
        }
    }

    /// Every variant a plan can ask for, with a small reference grid: the shader tests walk it.
    pub fn all() -> Vec<LitVariant> {
        let mut variants = Vec::new();
        for model in ShadingModel::ALL {
            for bits in 0..16u32 {
                let lights =
                    LightKinds { sun: bits & 1 != 0, point: bits & 2 != 0, spot: bits & 4 != 0, rect: bits & 8 != 0 };
                let areas: &[AreaMode] = if lights.rect {
                    &[AreaMode::Book, AreaMode::Exact, AreaMode::Reference(4)]
                } else {
                    &[AreaMode::Book]
                };
                variants.extend(areas.iter().map(|&area| LitVariant::new(model, lights, area, false)));
            }
        }
        variants
    }
}

/// Position and normal, interleaved.
pub const VERTEX_STRIDE: u64 = 24;
const ATTRIBUTES: [wgpu::VertexAttribute; 2] = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];

pub fn pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    variant: LitVariant,
    targets: &TargetPlan,
) -> wgpu::RenderPipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("lit.wgsl"),
        source: wgpu::ShaderSource::Wgsl(variant.source().into()),
    });
    let (vertex, fragment) = variant.entry_points();
    let stencil = if variant.masked { crate::cockpit::scene_stencil() } else { wgpu::StencilState::default() };
    let color_targets = targets.color_targets(None, wgpu::ColorWrites::ALL);
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(&format!("{variant:?}")),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some(vertex),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: VERTEX_STRIDE,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &ATTRIBUTES,
            })],
        },
        primitive: wgpu::PrimitiveState {
            front_face: wgpu::FrontFace::Ccw,
            cull_mode: Some(wgpu::Face::Back),
            ..Default::default()
        },
        depth_stencil: targets.depth.map(|format| wgpu::DepthStencilState {
            format,
            depth_write_enabled: Some(true),
            depth_compare: Some(depth_compare(targets.reversed_z, false)),
            stencil,
            bias: wgpu::DepthBiasState::default(),
        }),
        multisample: wgpu::MultisampleState { count: targets.samples, ..Default::default() },
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some(fragment),
            compilation_options: Default::default(),
            targets: &color_targets,
        }),
        multiview_mask: None,
        cache: None,
    })
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct FrameUniforms {
    view_proj: [[f32; 4]; 4],
    camera_position: [f32; 4],
    sun_direction: [f32; 4],
    sun_color: [f32; 4],
    ambient: [f32; 4],
    attenuation: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct ObjectUniforms {
    model: [[f32; 4]; 4],
    normal_matrix: [[f32; 4]; 3],
    material: [[f32; 4]; 3],
    lights: [u32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuPointSpot {
    position: [f32; 4],
    direction: [f32; 4],
    color: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuRect {
    center: [f32; 4],
    half_u: [f32; 4],
    half_v: [f32; 4],
    normal: [f32; 4],
    color: [f32; 4],
}

fn point_light(p: &PointLight) -> GpuPointSpot {
    GpuPointSpot {
        position: p.position.extend(p.range).to_array(),
        direction: [0.0; 4],
        color: p.color.extend(0.0).to_array(),
    }
}

fn spot_light(s: &SpotLight) -> GpuPointSpot {
    GpuPointSpot {
        position: s.position.extend(s.range).to_array(),
        direction: s.direction.extend(s.cos_cutoff).to_array(),
        color: s.color.extend(s.falloff).to_array(),
    }
}

fn rect_light(r: &RectLight) -> GpuRect {
    GpuRect {
        center: r.center.extend(r.range).to_array(),
        half_u: r.half_u.extend(0.0).to_array(),
        half_v: r.half_v.extend(0.0).to_array(),
        normal: r.normal.extend(0.0).to_array(),
        color: r.color.extend(0.0).to_array(),
    }
}

fn packed_material(m: &Material) -> [[f32; 4]; 3] {
    let [r, g, b] = m.base_color;
    [
        [r, g, b, m.ambient],
        [m.diffuse, m.specular, m.shininess, m.roughness],
        [m.metalness, m.f0, m.oren_nayar_sigma, m.minnaert_k],
    ]
}

/// Uniform slots are addressed with dynamic offsets, which must be 256-byte aligned.
const OBJECT_SLOT: u64 = 256;

/// A storage buffer that grows to fit; never smaller than one element of any light array, which WebGPU requires of a binding.
struct StorageArray {
    buffer: wgpu::Buffer,
    label: &'static str,
}

impl StorageArray {
    fn new(device: &wgpu::Device, label: &'static str, bytes: u64) -> StorageArray {
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: bytes.max(256).next_power_of_two(),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        StorageArray { buffer, label }
    }

    /// Writes `data`; returns true when the buffer had to be replaced (bind groups go stale).
    fn write(&mut self, gpu: &crate::Gpu, data: &[u8]) -> bool {
        let grown = data.len() as u64 > self.buffer.size();
        if grown {
            *self = StorageArray::new(&gpu.device, self.label, data.len() as u64);
        }
        if !data.is_empty() {
            gpu.queue.write_buffer(&self.buffer, 0, data);
        }
        grown
    }
}

/// The GPU side of lighting: created the first time a plan is lit.
pub struct LitResources {
    bind_group_layout: wgpu::BindGroupLayout,
    pub layout: wgpu::PipelineLayout,
    frame: wgpu::Buffer,
    objects: wgpu::Buffer,
    point_spots: StorageArray,
    rects: StorageArray,
    indices: StorageArray,
    pub bind_group: wgpu::BindGroup,
}

impl LitResources {
    pub fn new(device: &wgpu::Device, mesh_count: usize) -> LitResources {
        let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty,
            count: None,
        };
        let uniform = |dynamic| wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: dynamic,
            min_binding_size: None,
        };
        let storage = wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: false,
            min_binding_size: None,
        };
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lit"),
            entries: &[
                entry(0, uniform(false)),
                entry(1, uniform(true)),
                entry(2, storage),
                entry(3, storage),
                entry(4, storage),
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("lit"),
            bind_group_layouts: &[Some(&bind_group_layout)],
            immediate_size: 0,
        });
        let uniform_buffer = |label, size| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let frame = uniform_buffer("lit frame", std::mem::size_of::<FrameUniforms>() as u64);
        let objects = uniform_buffer("lit objects", OBJECT_SLOT * mesh_count.max(1) as u64);
        let point_spots = StorageArray::new(device, "point and spot lights", 0);
        let rects = StorageArray::new(device, "area lights", 0);
        let indices = StorageArray::new(device, "light indices", 0);
        let bind_group = bind_group(device, &bind_group_layout, &frame, &objects, [&point_spots, &rects, &indices]);
        LitResources { bind_group_layout, layout, frame, objects, point_spots, rects, indices, bind_group }
    }

    /// The dynamic offset of mesh `index`'s object slot.
    pub fn object_offset(index: usize) -> u32 {
        (index as u64 * OBJECT_SLOT) as u32
    }

    /// Uploads the frame's lights, each mesh's light list, model matrix and material.
    pub fn upload(
        &mut self,
        gpu: &crate::Gpu,
        lighting: &LightingPlan,
        frame: &FrameState,
        meshes: impl ExactSizeIterator<Item = (Mat4, Material)>,
    ) {
        let lights = &lighting.lights;
        let sun = lights.sun.map_or((Vec3::Y, Vec3::ZERO), |s| (s.direction, s.color));
        let a = lighting.settings.lights.attenuation;
        let uniforms = FrameUniforms {
            view_proj: frame.view_proj.to_cols_array_2d(),
            camera_position: frame.camera_position.extend(1.0).to_array(),
            sun_direction: sun.0.extend(0.0).to_array(),
            sun_color: sun.1.extend(0.0).to_array(),
            ambient: lights.ambient.extend(0.0).to_array(),
            attenuation: [a.constant, a.linear, a.quadratic, 0.0],
        };
        gpu.queue.write_buffer(&self.frame, 0, bytemuck::bytes_of(&uniforms));

        // Spots follow points in one array, so a spot's index is offset by the point count.
        let gpu_lights: Vec<GpuPointSpot> =
            lights.points.iter().map(point_light).chain(lights.spots.iter().map(spot_light)).collect();
        let gpu_rects: Vec<GpuRect> = lights.rects.iter().map(rect_light).collect();
        let spot_base = lights.points.len() as u32;
        let mut indices: Vec<u32> = Vec::new();
        let mut slots = vec![0u8; OBJECT_SLOT as usize * meshes.len()];
        for (index, (model, material)) in meshes.enumerate() {
            let list = &lighting.reaching[index];
            let first = indices.len() as u32;
            indices.extend(&list.points);
            indices.extend(list.spots.iter().map(|s| s + spot_base));
            indices.extend(&list.rects);
            let normal = nvmc_scene::normals::normal_matrix(model);
            let object = ObjectUniforms {
                model: model.to_cols_array_2d(),
                normal_matrix: [normal.x_axis.extend(0.0), normal.y_axis.extend(0.0), normal.z_axis.extend(0.0)]
                    .map(|c| c.to_array()),
                material: packed_material(&material),
                lights: [first, list.points.len() as u32, list.spots.len() as u32, list.rects.len() as u32],
            };
            let start = index * OBJECT_SLOT as usize;
            slots[start..start + std::mem::size_of::<ObjectUniforms>()].copy_from_slice(bytemuck::bytes_of(&object));
        }
        gpu.queue.write_buffer(&self.objects, 0, &slots);
        let grown = self.point_spots.write(gpu, bytemuck::cast_slice(&gpu_lights))
            | self.rects.write(gpu, bytemuck::cast_slice(&gpu_rects))
            | self.indices.write(gpu, bytemuck::cast_slice(&indices));
        if grown {
            self.bind_group = bind_group(
                &gpu.device,
                &self.bind_group_layout,
                &self.frame,
                &self.objects,
                [&self.point_spots, &self.rects, &self.indices],
            );
        }
    }
}

fn bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    frame: &wgpu::Buffer,
    objects: &wgpu::Buffer,
    storage: [&StorageArray; 3],
) -> wgpu::BindGroup {
    let [point_spots, rects, indices] = storage;
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("lit"),
        layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: frame.as_entire_binding() },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: objects,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<ObjectUniforms>() as u64),
                }),
            },
            wgpu::BindGroupEntry { binding: 2, resource: point_spots.buffer.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 3, resource: rects.buffer.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 4, resource: indices.buffer.as_entire_binding() },
        ],
    })
}
