//! Mipmaps on the GPU (book §7.3.2): one render pass per level, each level box-filtered from the
//! one above it (see `mipmap.wgsl`). Run once when a texture is uploaded, not every frame.

use std::collections::HashMap;

use crate::passes::shared;
use crate::plan::PassFormat;

/// The levels of a full chain down to 1 × 1 for a `width × height` image (odd sizes round down).
pub fn level_count(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

/// The downsampling pipelines, one per texture format and kind.
pub struct MipmapPass {
    bind_group_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    module: wgpu::ShaderModule,
    pipelines: HashMap<(wgpu::TextureFormat, bool), wgpu::RenderPipeline>,
}

impl MipmapPass {
    pub fn new(device: &wgpu::Device) -> MipmapPass {
        let (bind_group_layout, layout) =
            shared::layouts(device, "mipmap", &[shared::texture_entry(0, wgpu::ShaderStages::FRAGMENT)]);
        let source = crate::wgsl::compose(crate::shaders::MIPMAP.name).expect("mipmap.wgsl composes");
        let module = shared::shader_module(device, "mipmap.wgsl", &source);
        MipmapPass { bind_group_layout, layout, module, pipelines: HashMap::new() }
    }

    fn pipeline(&mut self, device: &wgpu::Device, format: wgpu::TextureFormat, normals: bool) -> &wgpu::RenderPipeline {
        let (layout, module) = (&self.layout, &self.module);
        self.pipelines.entry((format, normals)).or_insert_with(|| {
            let constants = [("NORMALS", if normals { 1.0 } else { 0.0 })];
            shared::render_pipeline(
                device,
                &shared::PipelineSpec {
                    label: "mipmap",
                    layout,
                    module,
                    constants: &constants,
                    vertex_entry: "vs_fullscreen",
                    fragment_entry: Some("fs_downsample"),
                    buffers: &[],
                    primitive: wgpu::PrimitiveState::default(),
                    depth: shared::DepthUse {
                        write: false,
                        compare: wgpu::CompareFunction::Always,
                        stencil: wgpu::StencilState::default(),
                        bias: wgpu::DepthBiasState::default(),
                    },
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                },
                &PassFormat { color: Some(format), depth: None, samples: 1, reversed_z: false },
            )
        })
    }

    /// Fills levels 1.. of `texture` from its level 0, one pass per level; `normals` for a
    /// normal map (averaged as vectors and renormalised).
    pub fn generate(&mut self, device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder, texture: &wgpu::Texture, normals: bool) {
        let format = texture.format();
        let pipeline = self.pipeline(device, format, normals).clone();
        let level_view = |level: u32| {
            texture.create_view(&wgpu::TextureViewDescriptor {
                label: Some("mip level"),
                base_mip_level: level,
                mip_level_count: Some(1),
                ..Default::default()
            })
        };
        for level in 1..texture.mip_level_count() {
            let source = level_view(level - 1);
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("mipmap"),
                layout: &self.bind_group_layout,
                entries: &[wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&source) }],
            });
            let target = level_view(level);
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("mipmap"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &group, &[]);
            pass.draw(0..3, 0..1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_chain_ends_at_one_texel() {
        assert_eq!(level_count(1, 1), 1);
        assert_eq!(level_count(2, 1), 2);
        assert_eq!(level_count(1024, 1024), 11);
        assert_eq!(level_count(256, 192), 9);
        assert_eq!(level_count(5, 3), 3);
        assert_eq!(level_count(1, 16384), 15);
    }
}
