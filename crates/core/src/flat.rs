//! The flat pass (book §2.5.3): flat-coloured solids pushed back by a depth bias, the book's edge
//! list drawn as lines on top, and the depth-only variant used as the benchmark floor.

use crate::plan::{PipelineId, TargetPlan};
use crate::renderer::depth_compare;
use crate::shaders;

/// Per-vertex data of the flat pass: positions only, since flat colour needs nothing else.
pub const VERTEX_STRIDE: u64 = 12;

const POSITION: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![0 => Float32x3];

/// Builds one of the flat pass's pipelines for the plan's targets.
pub fn pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    id: PipelineId,
    targets: &TargetPlan,
) -> wgpu::RenderPipeline {
    let module = shaders::FLAT.module(device);
    // Edges lie exactly on their triangles, so they pass on equal depth; nothing drawn after them
    // needs their depth, so they do not write it.
    let (masked, topology, vertex, fragment, bias, edge) = match id {
        PipelineId::Fill { masked } => {
            (masked, wgpu::PrimitiveTopology::TriangleList, "vs_fill", Some("fs_fill"), true, false)
        }
        PipelineId::Edges { masked } => {
            (masked, wgpu::PrimitiveTopology::LineList, "vs_position", Some("fs_edge"), false, true)
        }
        PipelineId::DepthOnly => (false, wgpu::PrimitiveTopology::TriangleList, "vs_position", None, false, false),
        other => unreachable!("{other:?} is not a flat-pass pipeline"),
    };
    // book §2.5.3: polygon offset (factor 1, units 1) pushes the fill behind its own edges;
    // with reversed-Z "behind" is smaller depth, so the bias changes sign.
    let sign = if targets.reversed_z { -1 } else { 1 };
    let depth_bias = if bias {
        wgpu::DepthBiasState { constant: sign, slope_scale: sign as f32, clamp: 0.0 }
    } else {
        wgpu::DepthBiasState::default()
    };
    let stencil = if masked { crate::cockpit::scene_stencil() } else { wgpu::StencilState::default() };
    let color_targets = targets.color_targets(None, wgpu::ColorWrites::ALL);
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(&format!("{id:?}")),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some(vertex),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: VERTEX_STRIDE,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &POSITION,
            })],
        },
        primitive: wgpu::PrimitiveState {
            topology,
            front_face: wgpu::FrontFace::Ccw,
            cull_mode: Some(wgpu::Face::Back),
            ..Default::default()
        },
        depth_stencil: targets.depth.map(|format| wgpu::DepthStencilState {
            format,
            depth_write_enabled: Some(!edge),
            depth_compare: Some(depth_compare(targets.reversed_z, edge)),
            stencil,
            bias: depth_bias,
        }),
        multisample: wgpu::MultisampleState { count: targets.samples, ..Default::default() },
        fragment: fragment.map(|entry| wgpu::FragmentState {
            module: &module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            targets: &color_targets,
        }),
        multiview_mask: None,
        cache: None,
    })
}
