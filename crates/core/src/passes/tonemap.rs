//! The tone-mapping pass: reads the lit pass's linear HDR texture and writes display colours
//! (sRGB-encoded values in an 8-bit `…Unorm` target, see `renderer`). Plans use it only where
//! the HDR image is kept; otherwise the lit pass tone-maps in its own fragment shader.

use crate::passes::shared::{self, CachedBindGroup, UniformArena};
use crate::plan::PassFormat;
use crate::settings::ToneMapper;
use crate::{shaders, wgsl};

/// tonemap.wgsl's `Params`.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Params {
    pub exposure: f32,
    pub padding: [f32; 3],
}

/// Created the first time a plan tone-maps in a pass of its own.
pub struct TonemapPass {
    bind_group_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    group: CachedBindGroup<(wgpu::TextureView, wgpu::Buffer)>,
}

impl TonemapPass {
    pub fn new(device: &wgpu::Device) -> TonemapPass {
        let stage = wgpu::ShaderStages::FRAGMENT;
        let (bind_group_layout, layout) = shared::layouts(
            device,
            "tonemap",
            &[shared::texture_entry(0, stage), shared::uniform_entry(1, stage, true)],
        );
        TonemapPass { bind_group_layout, layout, group: CachedBindGroup::default() }
    }

    pub fn push_params(arena: &mut UniformArena, exposure: f32) -> u32 {
        arena.push(&Params { exposure, padding: [0.0; 3] })
    }

    /// The bind group of a pass that reads `hdr`, after the arena is uploaded.
    pub fn bind_group(
        &mut self,
        device: &wgpu::Device,
        hdr: &wgpu::TextureView,
        arena: &UniformArena,
    ) -> &wgpu::BindGroup {
        let layout = &self.bind_group_layout;
        self.group.get((hdr.clone(), arena.buffer().clone()), || {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("tonemap"),
                layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(hdr) },
                    wgpu::BindGroupEntry { binding: 1, resource: arena.binding::<Params>() },
                ],
            })
        })
    }

    pub fn pipeline(&self, device: &wgpu::Device, operator: ToneMapper, format: &PassFormat) -> wgpu::RenderPipeline {
        let source = wgsl::compose(shaders::TONEMAP.name).expect("tonemap.wgsl imports only files of shaders/");
        let module = shared::shader_module(device, shaders::TONEMAP.name, &source);
        let label = format!("tonemap {}", operator.name());
        let constants = [("OPERATOR", operator.index() as f64)];
        shared::fullscreen_pipeline(device, &label, &self.layout, &module, &constants, "fs_tonemap", format)
    }

    pub fn draw(pass: &mut wgpu::RenderPass<'_>) {
        pass.draw(0..3, 0..1);
    }
}
