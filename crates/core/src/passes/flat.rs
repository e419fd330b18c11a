//! The flat pass (book §2.5.3): flat-coloured solids pushed back by a depth bias, the book's edge
//! list drawn as lines on top, and the depth-only variant used as the benchmark floor.

use bytemuck::{Pod, Zeroable};
use glam::Mat4;

use crate::passes::shared::{self, DepthUse, PipelineSpec, UniformArena, ViewDrawGroup};
use crate::plan::{PassFormat, PipelineId, View};
use crate::{shaders, wgsl};

/// flat.wgsl's `Frame`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct FrameUniforms {
    pub view_proj: [[f32; 4]; 4],
}

/// flat.wgsl's `Object`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct ObjectUniforms {
    pub model: [[f32; 4]; 4],
    pub fill_color: [f32; 4],
}

/// Per-vertex data of the flat pass: positions only, since flat colour needs nothing else.
const POSITION: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![0 => Float32x3];

/// The flat pass's layouts: made the first time a plan draws flat or depth-only.
pub struct FlatPass {
    group: ViewDrawGroup<FrameUniforms, ObjectUniforms>,
}

impl FlatPass {
    pub fn new(device: &wgpu::Device) -> FlatPass {
        FlatPass { group: ViewDrawGroup::new(device, "flat", wgpu::ShaderStages::VERTEX_FRAGMENT) }
    }

    /// Builds one of the flat pass's pipelines for a pass of `format`.
    pub fn pipeline(&self, device: &wgpu::Device, id: PipelineId, format: &PassFormat) -> wgpu::RenderPipeline {
        let source = wgsl::compose(shaders::FLAT.name).expect("imports only files of shaders/");
        let module = shared::shader_module(device, shaders::FLAT.name, &source);
        // Edges lie exactly on their triangles, so they pass on equal depth; nothing drawn after
        // them needs their depth, so they do not write it.
        let (masked, topology, vertex_entry, fragment_entry, biased, edge) = match id {
            PipelineId::Fill { masked, under_edges } => {
                (masked, wgpu::PrimitiveTopology::TriangleList, "vs_fill", Some("fs_fill"), under_edges, false)
            }
            PipelineId::Edges { masked } => {
                (masked, wgpu::PrimitiveTopology::LineList, "vs_position", Some("fs_edge"), false, true)
            }
            PipelineId::DepthOnly => (false, wgpu::PrimitiveTopology::TriangleList, "vs_position", None, false, false),
            other => unreachable!("{other:?} is not a flat-pass pipeline"),
        };
        // book §2.5.3: polygon offset (factor 1, units 1) pushes the fill behind its own edges;
        // with reversed-Z "behind" is smaller depth, so the bias changes sign.
        let sign = if format.reversed_z { -1 } else { 1 };
        let bias = if biased {
            wgpu::DepthBiasState { constant: sign, slope_scale: sign as f32, clamp: 0.0 }
        } else {
            wgpu::DepthBiasState::default()
        };
        let stencil = if masked { crate::passes::cockpit::scene_stencil() } else { wgpu::StencilState::default() };
        let label = format!("{id:?}");
        shared::render_pipeline(
            device,
            &PipelineSpec {
                label: &label,
                layout: &self.group.layout,
                module: &module,
                constants: &[],
                vertex_entry,
                fragment_entry,
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: 12,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &POSITION,
                })],
                primitive: wgpu::PrimitiveState {
                    topology,
                    front_face: wgpu::FrontFace::Ccw,
                    cull_mode: Some(wgpu::Face::Back),
                    ..Default::default()
                },
                depth: DepthUse {
                    write: !edge,
                    compare: shared::depth_compare(format.reversed_z, edge),
                    stencil,
                    bias,
                },
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            },
            format,
        )
    }

    /// Stages a view's block; its offset serves every flat draw of a pass.
    pub fn push_view(arena: &mut UniformArena, view: &View) -> u32 {
        arena.push(&FrameUniforms { view_proj: view.view_proj.to_cols_array_2d() })
    }

    /// Stages one draw's block.
    pub fn push_draw(arena: &mut UniformArena, model: Mat4, fill_color: [f32; 4]) -> u32 {
        arena.push(&ObjectUniforms { model: model.to_cols_array_2d(), fill_color })
    }

    /// The frame's bind group, after the arena is uploaded.
    pub fn bind_group(&mut self, device: &wgpu::Device, arena: &UniformArena) -> &wgpu::BindGroup {
        self.group.bind_group(device, arena)
    }
}
