//! Mipmaps on the GPU (book §7.3.2): one render pass per level, each level box-filtered from the
//! one above it (see `mipmap.wgsl`). Run once when a texture is uploaded, not every frame.

use std::collections::HashMap;

use crate::passes::shared;
use crate::plan::PassFormat;

/// The levels of a full chain down to 1 × 1 for a `width × height` image (odd sizes round down).
pub fn level_count(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

/// The format of the scratch chain: linear, 16-bit float.
const SCRATCH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// What one pass of the chain does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Step {
    /// The texture's level 0 (stored texels) to scratch level 1.
    First,
    /// Scratch level k − 1 to scratch level k.
    Chain,
    /// Scratch level k to the texture's level k, stored in its format.
    Store,
}

/// The downsampling pipelines, one per target format, kind and step.
pub struct MipmapPass {
    bind_group_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    module: wgpu::ShaderModule,
    pipelines: HashMap<(wgpu::TextureFormat, bool, Step), wgpu::RenderPipeline>,
}

impl MipmapPass {
    pub fn new(device: &wgpu::Device) -> MipmapPass {
        let (bind_group_layout, layout) =
            shared::layouts(device, "mipmap", &[shared::texture_entry(0, wgpu::ShaderStages::FRAGMENT)]);
        let source = crate::wgsl::compose(crate::shaders::MIPMAP.name).expect("mipmap.wgsl composes");
        let module = shared::shader_module(device, "mipmap.wgsl", &source);
        MipmapPass { bind_group_layout, layout, module, pipelines: HashMap::new() }
    }

    fn pipeline(
        &mut self,
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        normals: bool,
        step: Step,
    ) -> wgpu::RenderPipeline {
        let (layout, module) = (&self.layout, &self.module);
        let target = if step == Step::Store { format } else { SCRATCH_FORMAT };
        self.pipelines
            .entry((format, normals, step))
            .or_insert_with(|| {
                let flag = |on: bool| if on { 1.0 } else { 0.0 };
                let constants = [
                    ("NORMALS", flag(normals)),
                    ("FROM_TEXELS", flag(step == Step::First)),
                    ("TO_TEXELS", flag(step == Step::Store)),
                    ("HALVE", flag(step != Step::Store)),
                ];
                let format = PassFormat { color: Some(target), depth: None, samples: 1, reversed_z: false };
                shared::fullscreen_pipeline(device, "mipmap", layout, module, &constants, "fs_downsample", &format)
            })
            .clone()
    }

    /// Fills levels 1.. of `texture` from its level 0; `normals` for a normal map (averaged as
    /// vectors and renormalised). Each level is made in a 16-bit float scratch chain and stored
    /// once: two passes per level.
    pub fn generate(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        texture: &wgpu::Texture,
        normals: bool,
    ) {
        let levels = texture.mip_level_count();
        if levels < 2 {
            return;
        }
        let scratch = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("mip chain"),
            size: texture.size(),
            mip_level_count: levels,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: SCRATCH_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let level_view = |texture: &wgpu::Texture, level: u32| {
            texture.create_view(&wgpu::TextureViewDescriptor {
                label: Some("mip level"),
                base_mip_level: level,
                mip_level_count: Some(1),
                ..Default::default()
            })
        };
        let format = texture.format();
        for level in 1..levels {
            let (source, step) = if level == 1 {
                (level_view(texture, 0), Step::First)
            } else {
                (level_view(&scratch, level - 1), Step::Chain)
            };
            let make = self.pipeline(device, format, normals, step);
            self.draw(device, encoder, make, &source, &level_view(&scratch, level));
            let store = self.pipeline(device, format, normals, Step::Store);
            self.draw(device, encoder, store, &level_view(&scratch, level), &level_view(texture, level));
        }
    }

    fn draw(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        pipeline: wgpu::RenderPipeline,
        source: &wgpu::TextureView,
        target: &wgpu::TextureView,
    ) {
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mipmap"),
            layout: &self.bind_group_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(source) }],
        });
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("mipmap"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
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
