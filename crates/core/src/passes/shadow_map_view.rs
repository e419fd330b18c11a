//! The Shadows panel's view of the sun's maps (book chapter 8): each layer drawn grey by depth
//! into a small kept image the panel shows, since a depth texture cannot be shown as it is.

use crate::passes::shared::{self, CachedBindGroup, DepthUse, PipelineSpec};
use crate::plan::{PassFormat, PipelineId};
use crate::{shaders, wgsl};

/// Layouts for a depth map array (`[0]`, binding 0) and an RGBA8 one (`[1]`, binding 1).
pub struct ShadowMapViewPass {
    layouts: [(wgpu::BindGroupLayout, wgpu::PipelineLayout); 2],
    group: CachedBindGroup<(bool, wgpu::TextureView)>,
}

impl ShadowMapViewPass {
    pub fn new(device: &wgpu::Device) -> ShadowMapViewPass {
        let entry = |binding, sample_type| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type,
                view_dimension: wgpu::TextureViewDimension::D2Array,
                multisampled: false,
            },
            count: None,
        };
        let layouts = [
            shared::layouts(device, "shadow map view (depth)", &[entry(0, wgpu::TextureSampleType::Depth)]),
            shared::layouts(
                device,
                "shadow map view (RGBA8)",
                &[entry(1, wgpu::TextureSampleType::Float { filterable: false })],
            ),
        ];
        ShadowMapViewPass { layouts, group: CachedBindGroup::default() }
    }

    pub fn pipeline(&self, device: &wgpu::Device, id: PipelineId, format: &PassFormat) -> wgpu::RenderPipeline {
        let PipelineId::ShadowMapView { packed } = id else { unreachable!("a shadow map view pipeline") };
        let source = wgsl::compose(shaders::SHADOW_MAP_VIEW.name).expect("imports only files of shaders/");
        let module = shared::shader_module(device, shaders::SHADOW_MAP_VIEW.name, &source);
        let label = id.to_string();
        shared::render_pipeline(
            device,
            &PipelineSpec {
                label: &label,
                layout: &self.layouts[packed as usize].1,
                module: &module,
                constants: &[],
                vertex_entry: "vs_map_view",
                fragment_entry: Some(if packed { "fs_packed" } else { "fs_depth" }),
                buffers: &[],
                primitive: wgpu::PrimitiveState::default(),
                depth: DepthUse {
                    write: false,
                    compare: wgpu::CompareFunction::Always,
                    stencil: wgpu::StencilState::default(),
                    bias: wgpu::DepthBiasState::default(),
                },
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            },
            format,
        )
    }

    /// The group that reads `maps` (every layer, as a 2D array view).
    pub fn bind_group(&mut self, device: &wgpu::Device, packed: bool, maps: &wgpu::TextureView) -> &wgpu::BindGroup {
        let layout = &self.layouts[packed as usize].0;
        self.group.get((packed, maps.clone()), || {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("shadow map view"),
                layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: packed as u32,
                    resource: wgpu::BindingResource::TextureView(maps),
                }],
            })
        })
    }

    /// Draws layer `layer` as the draw's one instance.
    pub fn draw(pass: &mut wgpu::RenderPass<'_>, layer: u32) {
        pass.draw(0..3, layer..layer + 1);
    }
}
