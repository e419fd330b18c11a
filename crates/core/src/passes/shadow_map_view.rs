//! The Shadows panel's view of the sun's maps (book chapter 8): each layer drawn grey by depth
//! into a small kept image the panel shows, since a depth texture cannot be shown as it is.

use crate::passes::shared::{self, CachedBindGroup};
use crate::plan::{PassFormat, PipelineId};
use crate::{shaders, wgsl};

/// Layouts for one layer of a depth map array (`[0]`, binding 0) and of an RGBA8 one (`[1]`,
/// binding 1), and each layer's group.
pub struct ShadowMapViewPass {
    layouts: [(wgpu::BindGroupLayout, wgpu::PipelineLayout); 2],
    groups: Vec<CachedBindGroup<(bool, wgpu::TextureView)>>,
}

impl ShadowMapViewPass {
    pub fn new(device: &wgpu::Device) -> ShadowMapViewPass {
        let entry = |binding, sample_type| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type,
                view_dimension: wgpu::TextureViewDimension::D2,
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
        ShadowMapViewPass { layouts, groups: Vec::new() }
    }

    pub fn pipeline(&self, device: &wgpu::Device, id: PipelineId, format: &PassFormat) -> wgpu::RenderPipeline {
        let PipelineId::ShadowMapView { packed, extent } = id else { unreachable!("a shadow map view pipeline") };
        let source = wgsl::compose(shaders::SHADOW_MAP_VIEW.name).expect("imports only files of shaders/");
        let module = shared::shader_module(device, shaders::SHADOW_MAP_VIEW.name, &source);
        let layout = &self.layouts[packed as usize].1;
        let fragment = if packed { "fs_packed" } else { "fs_depth" };
        let constants = [("MAP_EXTENT", f32::from_bits(extent) as f64)];
        shared::fullscreen_pipeline(device, &id.to_string(), layout, &module, &constants, fragment, format)
    }

    /// The group that reads one layer's `map` (a 2D view of it), kept per layer.
    pub fn bind_group(
        &mut self,
        device: &wgpu::Device,
        packed: bool,
        layer: u32,
        map: &wgpu::TextureView,
    ) -> &wgpu::BindGroup {
        let layout = &self.layouts[packed as usize].0;
        if self.groups.len() <= layer as usize {
            self.groups.resize_with(layer as usize + 1, CachedBindGroup::default);
        }
        self.groups[layer as usize].get((packed, map.clone()), || {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("shadow map view"),
                layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: packed as u32,
                    resource: wgpu::BindingResource::TextureView(map),
                }],
            })
        })
    }
}
