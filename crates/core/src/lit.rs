//! The lit pass (book chapter 6): solids shaded in linear HDR by the sun, the street lamps, the
//! headlights and the tunnel area lights through one reflection model of `lighting.wgsl`.
//!
//! Each pipeline is compiled for one `LitVariant`: the model and how many lights of each kind
//! reach the draw are constants prepended to the WGSL, so a frame lit only by the sun contains no
//! lamp, spot or area-light code, the model switch folds away and the light loops unroll.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use nvmc_scene::lights::{LightCounts, PointLight, RectLight, SpotLight};
use nvmc_scene::material::{Material, ShadingModel};

use crate::plan::{LightingPlan, TargetPlan};
use crate::renderer::{FrameState, depth_compare};
use crate::settings::AreaMode;
use crate::shaders;

/// One lit pipeline's compile-time choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LitVariant {
    pub model: ShadingModel,
    pub lights: LightCounts,
    /// Only meaningful with area lights; `Book` otherwise, so no duplicate pipelines exist.
    pub area: AreaMode,
    /// Only where the cockpit stencil is 0.
    pub masked: bool,
}

impl LitVariant {
    pub fn new(model: ShadingModel, lights: LightCounts, area: AreaMode, masked: bool) -> LitVariant {
        LitVariant { model, lights, area: if lights.rects > 0 { area } else { AreaMode::Book }, masked }
    }

    /// The WGSL of this variant: its constants, the lighting library, the lit pass and the sum
    /// over the draw's lights.
    pub fn source(&self) -> String {
        let (area_mode, area_samples) = match self.area {
            AreaMode::Book => (0, 1),
            AreaMode::Exact => (1, 1),
            AreaMode::Reference(n) => (2, n.max(1)),
        };
        format!(
            "// Variant: {self:?}\nconst SHADING_MODEL: u32 = {}u;\nconst HAS_SUN: bool = {};\n\
             const AREA_MODE: u32 = {area_mode}u;\nconst AREA_SAMPLES: u32 = {area_samples}u;\n\
             const LIGHT_WORDS: u32 = {LIGHT_WORDS}u;\n\n{}\n{}\n{}",
            self.model.index(),
            self.lights.sun,
            shaders::LIGHTING_LIBRARY,
            shaders::LIT,
            self.light_sum()
        )
    }

    /// `draw_lights_sum`: one call per light of the draw, in straight-line code. llvmpipe runs a
    /// loop at about 1.4 times the cost of the same calls unrolled, and NIR unrolls only short ones.
    fn light_sum(&self) -> String {
        let c = self.lights;
        let mut body = String::new();
        let mut word = 0;
        for (count, function, accessor, words) in [
            (c.points, "point_light", "point_spot_at", POINT_SPOT_WORDS),
            (c.spots, "spot_light", "point_spot_at", POINT_SPOT_WORDS),
            (c.rects, "rect_light", "rect_at", RECT_WORDS),
        ] {
            for _ in 0..count {
                body += &format!("    sum += {function}({accessor}(first_word + {word}u), p, n, v, m);\n");
                word += words;
            }
        }
        format!(
            "// The draw's lights (generated for this variant).\n\
             fn draw_lights_sum(p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, m: Material, first_word: u32) -> vec3<f32> {{\n\
             \x20   var sum = vec3<f32>(0.0);\n{body}    return sum;\n}}\n"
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
                // One light of each kind present, and two spots, as the headlights come.
                let lights = LightCounts {
                    sun: bits & 1 != 0,
                    points: (bits >> 1 & 1) as u16,
                    spots: 2 * (bits >> 2 & 1) as u16,
                    rects: (bits >> 3 & 1) as u16,
                };
                let areas: &[AreaMode] = if lights.rects > 0 {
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
}

/// What lit.wgsl's range window takes: 1 / range², finite (a light without range is culled).
pub fn inverse_range_squared(range: f32) -> f32 {
    if range > 0.0 { (1.0 / (range * range)).min(f32::MAX) } else { f32::MAX }
}

/// lit.wgsl's `PointSpot`: position and 1 / range²; unit axis and cosine of the cutoff; colour
/// and fall-off.
fn point_light(p: &PointLight) -> [[f32; 4]; POINT_SPOT_WORDS] {
    [p.position.extend(inverse_range_squared(p.range)).to_array(), [0.0; 4], p.color.extend(0.0).to_array()]
}

fn spot_light(s: &SpotLight) -> [[f32; 4]; POINT_SPOT_WORDS] {
    [
        s.position.extend(inverse_range_squared(s.range)).to_array(),
        s.direction.extend(s.cos_cutoff).to_array(),
        s.color.extend(s.falloff).to_array(),
    ]
}

/// lit.wgsl's `Rect`: centre and 1 / range², the two half edges, the lit side's normal, colour.
fn rect_light(r: &RectLight) -> [[f32; 4]; RECT_WORDS] {
    [
        r.center.extend(inverse_range_squared(r.range)).to_array(),
        r.half_u.extend(0.0).to_array(),
        r.half_v.extend(0.0).to_array(),
        r.normal.extend(0.0).to_array(),
        r.color.extend(0.0).to_array(),
    ]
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

/// The words (vec4s) of one draw's light window in lit.wgsl, WebGPU's default 64 KiB uniform binding.
pub const LIGHT_WORDS: usize = 4096;
/// Words per point or spot light and per area light in a draw's window.
pub const POINT_SPOT_WORDS: usize = 3;
pub const RECT_WORDS: usize = 5;
const LIGHT_WINDOW_BYTES: u64 = (LIGHT_WORDS * 16) as u64;
/// The most lights one draw evaluates; the plan keeps the nearest (`LightList::keep_nearest`).
pub const MAX_POINT_SPOTS_PER_DRAW: usize = 1024;
pub const MAX_RECTS_PER_DRAW: usize = 200;
const _: () = assert!(POINT_SPOT_WORDS * MAX_POINT_SPOTS_PER_DRAW + RECT_WORDS * MAX_RECTS_PER_DRAW <= LIGHT_WORDS);

/// The GPU side of lighting: created the first time a plan is lit.
pub struct LitResources {
    bind_group_layout: wgpu::BindGroupLayout,
    pub layout: wgpu::PipelineLayout,
    frame: wgpu::Buffer,
    objects: wgpu::Buffer,
    /// Every draw's light window, one after the other; grows to fit.
    draw_lights: wgpu::Buffer,
    /// Where each mesh's window starts in `draw_lights`.
    light_offsets: Vec<u32>,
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
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lit"),
            entries: &[entry(0, uniform(false)), entry(1, uniform(true)), entry(2, uniform(true))],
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
        let draw_lights = light_windows(device, 0);
        let bind_group = bind_group(device, &bind_group_layout, &frame, &objects, &draw_lights);
        LitResources { bind_group_layout, layout, frame, objects, draw_lights, light_offsets: Vec::new(), bind_group }
    }

    /// The dynamic offsets of mesh `index`'s object slot and light window.
    pub fn offsets(&self, index: usize) -> [u32; 2] {
        [(index as u64 * OBJECT_SLOT) as u32, self.light_offsets[index]]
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

        let mut windows: Vec<[f32; 4]> = Vec::new();
        self.light_offsets.clear();
        let mut slots = vec![0u8; OBJECT_SLOT as usize * meshes.len()];
        for (index, (model, material)) in meshes.enumerate() {
            let list = &lighting.reaching[index];
            // Windows start at the dynamic-offset alignment: 16 words.
            windows.resize(windows.len().next_multiple_of(16), [0.0; 4]);
            self.light_offsets.push((windows.len() * 16) as u32);
            let points = list.points.iter().map(|&i| point_light(&lights.points[i as usize]));
            let spots = list.spots.iter().map(|&i| spot_light(&lights.spots[i as usize]));
            windows.extend(points.chain(spots).flatten());
            windows.extend(list.rects.iter().flat_map(|&i| rect_light(&lights.rects[i as usize])));
            let normal = nvmc_scene::normals::normal_matrix(model);
            let object = ObjectUniforms {
                model: model.to_cols_array_2d(),
                normal_matrix: [normal.x_axis.extend(0.0), normal.y_axis.extend(0.0), normal.z_axis.extend(0.0)]
                    .map(|c| c.to_array()),
                material: packed_material(&material),
            };
            let start = index * OBJECT_SLOT as usize;
            slots[start..start + std::mem::size_of::<ObjectUniforms>()].copy_from_slice(bytemuck::bytes_of(&object));
        }
        gpu.queue.write_buffer(&self.objects, 0, &slots);
        // The last window is bound in full, so the buffer reaches a whole window past its start.
        let needed = self.light_offsets.last().map_or(0, |&o| o as u64) + LIGHT_WINDOW_BYTES;
        if needed > self.draw_lights.size() {
            self.draw_lights = light_windows(&gpu.device, needed);
            self.bind_group =
                bind_group(&gpu.device, &self.bind_group_layout, &self.frame, &self.objects, &self.draw_lights);
        }
        if !windows.is_empty() {
            gpu.queue.write_buffer(&self.draw_lights, 0, bytemuck::cast_slice(&windows));
        }
    }
}

fn light_windows(device: &wgpu::Device, bytes: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("draw lights"),
        size: bytes.max(LIGHT_WINDOW_BYTES).next_power_of_two(),
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

fn bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    frame: &wgpu::Buffer,
    objects: &wgpu::Buffer,
    draw_lights: &wgpu::Buffer,
) -> wgpu::BindGroup {
    let window = |buffer, bytes: u64| {
        wgpu::BindingResource::Buffer(wgpu::BufferBinding { buffer, offset: 0, size: wgpu::BufferSize::new(bytes) })
    };
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("lit"),
        layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: frame.as_entire_binding() },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: window(objects, std::mem::size_of::<ObjectUniforms>() as u64),
            },
            wgpu::BindGroupEntry { binding: 2, resource: window(draw_lights, LIGHT_WINDOW_BYTES) },
        ],
    })
}
