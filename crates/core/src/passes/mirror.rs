//! The car's mirror (book §7.6) drawn in the main view: its glass textured with the mirror pass's
//! image through per-fragment projective coordinates, and its housing. The mirror pass itself is
//! a lit pass seen from the mirrored camera (`planner`), drawn with the lit pipelines.

use glam::{Mat4, Vec4};
use nvmc_scene::mirror::Mirror;

use crate::lit_variant::LitOutput;
use crate::passes::shared::{self, CachedBindGroup, DepthUse, PipelineSpec, UniformArena};
use crate::plan::{PassFormat, PipelineId};
use crate::settings::ToneMapper;
use crate::{shaders, wgsl};

/// The housing's linear grey: dark plastic.
const HOUSING_GREY: f32 = 0.02;

/// mirror.wgsl's `MirrorDraw`.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct MirrorBlock {
    pub clip: [[f32; 4]; 4],
    pub projective: [[f32; 4]; 4],
    pub rim: [f32; 4],
}

/// Created the first time a plan draws a mirror.
pub struct MirrorPass {
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    sampler: wgpu::Sampler,
    group: CachedBindGroup<(wgpu::TextureView, wgpu::Buffer)>,
}

impl MirrorPass {
    pub fn new(device: &wgpu::Device) -> MirrorPass {
        let stages = wgpu::ShaderStages::VERTEX_FRAGMENT;
        let entries =
            [shared::uniform_entry(0, stages, true), shared::sampled_texture_entry(1), shared::sampler_entry(2)];
        let (layout, pipeline_layout) = shared::layouts(device, "mirror", &entries);
        // The book's render target: linear filtering, no mip levels (§7.6). Clamped, so the
        // glass's edge never reads the opposite side.
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("mirror"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        MirrorPass { layout, pipeline_layout, sampler, group: CachedBindGroup::default() }
    }

    /// Stages a draw of `mirror` for a car at `car_frame` seen through `view_proj`; `texcoords`
    /// takes car space to the clip space of the mirrored camera that rendered its texture.
    pub fn push_draw(
        arena: &mut UniformArena,
        mirror: &Mirror,
        car_frame: Mat4,
        view_proj: Mat4,
        texcoords: Mat4,
        exposure: f32,
    ) -> u32 {
        let [p0, p1, _, p3] = mirror.corners;
        let (width, height) = ((p1 - p0).length(), (p3 - p0).length());
        let clip = mirror.corners.map(|c| (view_proj * car_frame * c.extend(1.0)).to_array());
        let projective = mirror.corners.map(|c| (texcoords * c.extend(1.0)).to_array());
        let rim = Vec4::new(mirror.rim / width, mirror.rim / height, HOUSING_GREY, exposure);
        arena.push(&MirrorBlock { clip, projective, rim: rim.to_array() })
    }

    /// The bind group of a mirror drawn from `texture`, after the arena is uploaded.
    pub fn bind_group(
        &mut self,
        device: &wgpu::Device,
        arena: &UniformArena,
        texture: &wgpu::TextureView,
    ) -> &wgpu::BindGroup {
        let (layout, sampler) = (&self.layout, &self.sampler);
        self.group.get((texture.clone(), arena.buffer().clone()), || {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("mirror"),
                layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: arena.binding::<MirrorBlock>() },
                    wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(texture) },
                    wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(sampler) },
                ],
            })
        })
    }

    /// `Mirror` for a pass of `format`: depth-tested and written like any opaque surface, both
    /// sides drawn (the planner draws only a mirror whose reflecting side faces the eye).
    pub fn pipeline(&self, device: &wgpu::Device, id: PipelineId, format: &PassFormat) -> wgpu::RenderPipeline {
        let PipelineId::Mirror { masked, output } = id else { unreachable!("{id:?} is not a mirror pipeline") };
        let source = wgsl::compose(shaders::MIRROR.name).expect("mirror.wgsl imports only files of shaders/");
        let module = shared::shader_module(device, shaders::MIRROR.name, &source);
        let (fragment_entry, operator) = match output {
            LitOutput::Hdr => ("fs_mirror", ToneMapper::Clamp),
            LitOutput::Display(operator) => ("fs_mirror_display", operator),
        };
        let stencil = if masked { crate::passes::cockpit::scene_stencil() } else { wgpu::StencilState::default() };
        let label = format!("{id}");
        shared::render_pipeline(
            device,
            &PipelineSpec {
                label: &label,
                layout: &self.pipeline_layout,
                module: &module,
                constants: &[("OPERATOR", operator.index() as f64)],
                vertex_entry: "vs_mirror",
                fragment_entry: Some(fragment_entry),
                buffers: &[],
                primitive: wgpu::PrimitiveState::default(),
                depth: DepthUse::opaque(format, stencil),
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            },
            format,
        )
    }

    pub fn draw(pass: &mut wgpu::RenderPass<'_>) {
        pass.draw(0..6, 0..1);
    }
}
