//! The tone-mapping pass: reads the lit pass's linear HDR target and writes display colours
//! (sRGB-encoded values in an 8-bit `…Unorm` target, see `renderer`).

use crate::plan::TargetPlan;
use crate::settings::ToneMapper;
use crate::shaders;

impl ToneMapper {
    /// The WGSL of this operator: its constant and the pass.
    pub fn source(self) -> String {
        format!("const OPERATOR: u32 = {}u;\n\n{}", self.index(), shaders::TONEMAP)
    }
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    exposure: f32,
    padding: [f32; 3],
}

/// Created the first time a plan tone-maps.
pub struct ToneMapResources {
    bind_group_layout: wgpu::BindGroupLayout,
    pub layout: wgpu::PipelineLayout,
    params: wgpu::Buffer,
}

impl ToneMapResources {
    pub fn new(device: &wgpu::Device) -> ToneMapResources {
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("tonemap"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("tonemap"),
            bind_group_layouts: &[Some(&bind_group_layout)],
            immediate_size: 0,
        });
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("tonemap params"),
            size: std::mem::size_of::<Params>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        ToneMapResources { bind_group_layout, layout, params }
    }

    pub fn bind_group(&self, device: &wgpu::Device, hdr: &wgpu::TextureView) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("tonemap"),
            layout: &self.bind_group_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(hdr) },
                wgpu::BindGroupEntry { binding: 1, resource: self.params.as_entire_binding() },
            ],
        })
    }

    pub fn upload(&self, gpu: &crate::Gpu, exposure: f32) {
        let params = Params { exposure, padding: [0.0; 3] };
        gpu.queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
    }
}

pub fn pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    operator: ToneMapper,
    targets: &TargetPlan,
) -> wgpu::RenderPipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("tonemap.wgsl"),
        source: wgpu::ShaderSource::Wgsl(operator.source().into()),
    });
    let color_targets = targets.color_targets(None, wgpu::ColorWrites::ALL);
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(&format!("tonemap {}", operator.name())),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_fullscreen"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs_tonemap"),
            compilation_options: Default::default(),
            targets: &color_targets,
        }),
        multiview_mask: None,
        cache: None,
    })
}
