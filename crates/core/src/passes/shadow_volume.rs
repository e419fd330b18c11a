//! The sun's shadow volumes (book §8.5) in the main view: the depth of the draws the sun lights,
//! then every caster's volume counted into the stencil where it lies behind that depth
//! (depth-fail, "Carmack's reverse": back faces add one, front faces take one away), so a
//! count other than 0 is a point the sun does not reach, wherever the eye is. The lit pass then
//! draws each of those draws twice, lit where the count is 0 and without the sun elsewhere
//! (`ShadowLookup::Stencil`).
//!
//! The count wraps in the stencil's seven low bits; the cabin, drawn over it at the start of the
//! lit pass, sets the top bit alone (`cockpit::CABIN_STENCIL`), so neither lit draw passes there.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};

use crate::passes::shadow::CasterBlock;
use crate::passes::shared::{self, DepthUse, PipelineSpec, UniformArena, ViewDrawGroup};
use crate::plan::{PassFormat, PipelineId};
use crate::{shaders, wgsl};

/// The stencil bits the volumes count in.
pub const COUNT_BITS: u32 = 0x7f;

/// shadow_volume.wgsl's `VolumeView`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct VolumeViewBlock {
    pub view_proj: [[f32; 4]; 4],
    pub towards_sun: [f32; 4],
}

const POSITION: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![0 => Float32x3];
const FACE: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![1 => Float32x4];

/// The lit pass's stencil test for a draw the sun lights (`sun_blocked` false: where the count
/// is 0 and no cabin) or a draw without the sun (where the count is not 0, which it never is
/// under the cabin).
pub fn lit_stencil(sun_blocked: bool) -> wgpu::StencilState {
    let (compare, read_mask) = match sun_blocked {
        false => (wgpu::CompareFunction::Equal, 0xff),
        true => (wgpu::CompareFunction::NotEqual, COUNT_BITS),
    };
    let keep = wgpu::StencilOperation::Keep;
    let face = wgpu::StencilFaceState { compare, fail_op: keep, depth_fail_op: keep, pass_op: keep };
    wgpu::StencilState { front: face, back: face, read_mask, write_mask: 0 }
}

/// The pass module's layout and bind group over the frame's uniform arena.
pub struct ShadowVolumePass {
    group: ViewDrawGroup<VolumeViewBlock, CasterBlock>,
}

impl ShadowVolumePass {
    pub fn new(device: &wgpu::Device) -> ShadowVolumePass {
        ShadowVolumePass { group: ViewDrawGroup::new(device, "shadow volume", wgpu::ShaderStages::VERTEX) }
    }

    /// `VolumeDepth`: back faces culled and depth written as the lit draws would. `VolumeStencil`:
    /// both faces, depth tested and not written, clamped rather than clipped so that the walls
    /// reach infinity, the count changed where the test fails.
    pub fn pipeline(&self, device: &wgpu::Device, id: PipelineId, format: &PassFormat) -> wgpu::RenderPipeline {
        let source = wgsl::compose(shaders::SHADOW_VOLUME.name).expect("imports only files of shaders/");
        let module = shared::shader_module(device, shaders::SHADOW_VOLUME.name, &source);
        let stream = |attributes: &'static [wgpu::VertexAttribute], array_stride| {
            Some(wgpu::VertexBufferLayout { array_stride, step_mode: wgpu::VertexStepMode::Vertex, attributes })
        };
        let compare = shared::depth_compare(format.reversed_z, false);
        let label = id.to_string();
        let (vertex_entry, buffers, primitive, depth) = match id {
            PipelineId::VolumeDepth => (
                "vs_depth",
                vec![stream(&POSITION, 12)],
                wgpu::PrimitiveState { cull_mode: Some(wgpu::Face::Back), ..Default::default() },
                DepthUse::opaque(format, wgpu::StencilState::default()),
            ),
            PipelineId::VolumeStencil => {
                let counting = |depth_fail_op| wgpu::StencilFaceState {
                    compare: wgpu::CompareFunction::Always,
                    fail_op: wgpu::StencilOperation::Keep,
                    depth_fail_op,
                    pass_op: wgpu::StencilOperation::Keep,
                };
                let stencil = wgpu::StencilState {
                    front: counting(wgpu::StencilOperation::DecrementWrap),
                    back: counting(wgpu::StencilOperation::IncrementWrap),
                    read_mask: 0xff,
                    write_mask: COUNT_BITS,
                };
                (
                    "vs_volume",
                    vec![stream(&POSITION, 12), stream(&FACE, 16)],
                    wgpu::PrimitiveState { cull_mode: None, unclipped_depth: true, ..Default::default() },
                    DepthUse { write: false, compare, stencil, bias: wgpu::DepthBiasState::default() },
                )
            }
            other => unreachable!("{other:?} is not a shadow-volume pipeline"),
        };
        shared::render_pipeline(
            device,
            &PipelineSpec {
                label: &label,
                layout: &self.group.layout,
                module: &module,
                constants: &[],
                vertex_entry,
                fragment_entry: None,
                buffers: &buffers,
                primitive,
                depth,
                blend: None,
                write_mask: wgpu::ColorWrites::empty(),
            },
            format,
        )
    }

    pub fn push_view(arena: &mut UniformArena, view_proj: Mat4, towards_sun: Vec3) -> u32 {
        arena.push(&VolumeViewBlock {
            view_proj: view_proj.to_cols_array_2d(),
            towards_sun: towards_sun.extend(0.0).into(),
        })
    }

    pub fn bind_group(&mut self, device: &wgpu::Device, arena: &UniformArena) -> &wgpu::BindGroup {
        self.group.bind_group(device, arena)
    }
}
