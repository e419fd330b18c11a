//! The driver view's cockpit (book §5.3.4): the cabin is drawn first in screen space and writes
//! stencil 1; the scene is then drawn only where the stencil is still 0, which saves the depth
//! work on pixels the cabin covers; the windshield band is alpha-blended over everything.

use nvmc_scene::cockpit::CockpitVertex;
use wgpu::util::DeviceExt;

use crate::passes::shared::{self, DepthUse, PipelineSpec};
use crate::plan::{PassFormat, PipelineId};
use crate::{shaders, wgsl};

const ATTRIBUTES: [wgpu::VertexAttribute; 2] = wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x4];

/// The cockpit's vertex buffers and pipeline layout; created only for plans that use the driver
/// camera.
pub struct CockpitPass {
    cabin: wgpu::Buffer,
    cabin_vertices: u32,
    windshield: wgpu::Buffer,
    windshield_vertices: u32,
    layout: wgpu::PipelineLayout,
}

/// Stencil state of the scene's pipelines under the cockpit: draw only where stencil is 0.
pub fn scene_stencil() -> wgpu::StencilState {
    stencil(wgpu::CompareFunction::Equal, wgpu::StencilOperation::Keep, 0)
}

/// The same test and operation on both faces, whatever the depth test says.
fn stencil(compare: wgpu::CompareFunction, op: wgpu::StencilOperation, write_mask: u32) -> wgpu::StencilState {
    let face = wgpu::StencilFaceState { compare, fail_op: op, depth_fail_op: op, pass_op: op };
    wgpu::StencilState { front: face, back: face, read_mask: 0xff, write_mask }
}

/// The stencil reference each cockpit pipeline is drawn with: the top bit, so that shadow
/// volumes can count in the bits below it (`shadow_volume::COUNT_BITS`).
pub const CABIN_STENCIL: u32 = 0x80;

impl CockpitPass {
    pub fn new(device: &wgpu::Device) -> Self {
        let upload = |label: &str, vertices: Vec<CockpitVertex>| {
            let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(&vertices),
                usage: wgpu::BufferUsages::VERTEX,
            });
            (buffer, vertices.len() as u32)
        };
        let (cabin, cabin_vertices) = upload("cabin", nvmc_scene::cockpit::cabin_triangles());
        let (windshield, windshield_vertices) = upload("windshield", nvmc_scene::cockpit::windshield_triangles());
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("cockpit"),
            bind_group_layouts: &[],
            immediate_size: 0,
        });
        CockpitPass { cabin, cabin_vertices, windshield, windshield_vertices, layout }
    }

    pub fn pipeline(&self, device: &wgpu::Device, id: PipelineId, format: &PassFormat) -> wgpu::RenderPipeline {
        let source = wgsl::compose(shaders::COCKPIT.name).expect("imports only files of shaders/");
        let module = shared::shader_module(device, shaders::COCKPIT.name, &source);
        // The depth buffer is clear, so every cabin fragment passes and writes 1.
        let write_cabin = stencil(wgpu::CompareFunction::Always, wgpu::StencilOperation::Replace, 0xff);
        let (stencil, blend, write_mask) = match id {
            PipelineId::CockpitMask => (write_cabin, None, wgpu::ColorWrites::ALL),
            // A cabin over an HDR frame writes its stencil only: its colour is a display value,
            // drawn after tone mapping.
            PipelineId::CabinStencil => (write_cabin, None, wgpu::ColorWrites::empty()),
            PipelineId::CabinOverlay => (wgpu::StencilState::default(), None, wgpu::ColorWrites::ALL),
            PipelineId::Windshield => {
                (wgpu::StencilState::default(), Some(wgpu::BlendState::ALPHA_BLENDING), wgpu::ColorWrites::ALL)
            }
            other => unreachable!("{other:?} is not a cockpit pipeline"),
        };
        let label = format!("{id:?}");
        shared::render_pipeline(
            device,
            &PipelineSpec {
                label: &label,
                layout: &self.layout,
                module: &module,
                constants: &[],
                vertex_entry: "vs_main",
                fragment_entry: Some("fs_main"),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<CockpitVertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &ATTRIBUTES,
                })],
                primitive: wgpu::PrimitiveState::default(),
                depth: DepthUse {
                    write: false,
                    compare: wgpu::CompareFunction::Always,
                    stencil,
                    bias: wgpu::DepthBiasState::default(),
                },
                blend,
                write_mask,
            },
            format,
        )
    }

    /// Draws the cabin with stencil reference 1, then leaves the reference at 0 for the scene's
    /// masked draws, which pass where the cabin left the stencil alone.
    pub fn draw_cabin(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_stencil_reference(CABIN_STENCIL);
        pass.set_vertex_buffer(0, self.cabin.slice(..));
        pass.draw(0..self.cabin_vertices, 0..1);
        pass.set_stencil_reference(0);
    }

    pub fn draw_windshield(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_vertex_buffer(0, self.windshield.slice(..));
        pass.draw(0..self.windshield_vertices, 0..1);
    }
}
