//! The sky (book §7.7.3): bakes the analytic sky into a cube map, a face per pass, and draws a
//! cube map (the baked one or the book's photographs) at infinity where the opaque scene left
//! the far depth. The sun's disc is drawn here, not baked: it is smaller than a cube texel, and a
//! cube without it can light the scene without counting the sun twice.

use glam::{Mat4, Vec3, Vec4};
use nvmc_scene::sky::{SUN_ANGULAR_RADIUS, SkyParams};
use nvmc_scene::texture::TexelImage;

use crate::lit_variant::LitOutput;
use crate::passes::shared::{self, CachedBindGroup, DepthUse, PipelineSpec, UniformArena};
use crate::plan::{PassFormat, PipelineId, View};
use crate::settings::ToneMapper;
use crate::{shaders, wgsl};

/// sky.wgsl's `SkyParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct ParamsBlock {
    pub perez_a: [f32; 4],
    pub perez_b: [f32; 4],
    pub perez_c: [f32; 4],
    pub perez_d: [f32; 4],
    pub perez_e: [f32; 4],
    pub zenith: [f32; 4],
    pub model_sun: [f32; 4],
    pub night: [f32; 4],
}

impl ParamsBlock {
    fn of(params: &SkyParams) -> ParamsBlock {
        let [perez_a, perez_b, perez_c, perez_d, perez_e] = params.perez.map(|c| c.extend(0.0).to_array());
        ParamsBlock {
            perez_a,
            perez_b,
            perez_c,
            perez_d,
            perez_e,
            zenith: params.zenith.extend(0.0).to_array(),
            model_sun: params.model_sun.extend(0.0).to_array(),
            night: params.night.extend(params.desaturation).to_array(),
        }
    }
}

/// sky.wgsl's `Bake`.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct BakeBlock {
    pub sky: ParamsBlock,
    pub face: [f32; 4],
}

/// sky.wgsl's `SkyView`.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct ViewBlock {
    pub clip_to_direction: [[f32; 4]; 4],
    pub sun: [f32; 4],
    pub disc: [f32; 4],
}

/// The direction through texel coordinates `uv` (−1…1, v down the rows) of cube face `face`
/// (+X, −X, +Y, −Y, +Z, −Z), as wgpu (like Vulkan and D3D) looks cubes up: sky.wgsl's
/// `face_direction`.
pub fn face_direction(face: u32, uv: glam::Vec2) -> Vec3 {
    let (a, b) = (uv.x, uv.y);
    match face {
        0 => Vec3::new(1.0, -b, -a),
        1 => Vec3::new(-1.0, -b, a),
        2 => Vec3::new(a, 1.0, b),
        3 => Vec3::new(a, -1.0, -b),
        4 => Vec3::new(a, -b, 1.0),
        _ => Vec3::new(-a, -b, -1.0),
    }
}

/// The six photographs of a skybox in wgpu's layer order, each square and all of one size.
pub struct CubeImages<'a> {
    pub faces: [&'a TexelImage; 6],
}

/// Mip groups kept at most: the sky cube's and a reflection cube's levels (6 × 5 and 6 × 9),
/// with room to spare.
const MAX_MIP_GROUPS: usize = 128;

/// Created the first time a plan has a sky.
pub struct SkyPass {
    bake_layout: wgpu::BindGroupLayout,
    bake_pipeline_layout: wgpu::PipelineLayout,
    mip_layout: wgpu::BindGroupLayout,
    mip_pipeline_layout: wgpu::PipelineLayout,
    draw_layout: wgpu::BindGroupLayout,
    draw_pipeline_layout: wgpu::PipelineLayout,
    sampler: wgpu::Sampler,
    bake_group: CachedBindGroup<wgpu::Buffer>,
    draw_group: CachedBindGroup<(wgpu::TextureView, wgpu::Buffer)>,
    /// Each mip pass's group, by the level view it reads.
    mip_groups: Vec<(wgpu::TextureView, wgpu::BindGroup)>,
    /// The photographed cube, once uploaded, and a view of each face for panels.
    photos: Option<wgpu::TextureView>,
    photo_faces: Vec<wgpu::TextureView>,
}

impl SkyPass {
    pub fn new(device: &wgpu::Device) -> SkyPass {
        let fragment = wgpu::ShaderStages::FRAGMENT;
        let (bake_layout, bake_pipeline_layout) =
            shared::layouts(device, "sky bake", &[shared::uniform_entry(0, fragment, true)]);
        let (mip_layout, mip_pipeline_layout) =
            shared::layouts(device, "sky mip", &[shared::texture_entry(4, fragment)]);
        let entries =
            [shared::uniform_entry(1, fragment, true), shared::cube_texture_entry(2), shared::sampler_entry(3)];
        let (draw_layout, draw_pipeline_layout) = shared::layouts(device, "sky", &entries);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("sky"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        SkyPass {
            bake_layout,
            bake_pipeline_layout,
            mip_layout,
            mip_pipeline_layout,
            draw_layout,
            draw_pipeline_layout,
            sampler,
            bake_group: CachedBindGroup::default(),
            draw_group: CachedBindGroup::default(),
            mip_groups: Vec::new(),
            photos: None,
            photo_faces: Vec::new(),
        }
    }

    /// Stages the bake of face `face` (texels `size` a side) of `params`' sky.
    pub fn push_bake(arena: &mut UniformArena, params: &SkyParams, face: u32, size: u32) -> u32 {
        arena.push(&BakeBlock { sky: ParamsBlock::of(params), face: [face as f32, size as f32, 0.0, 0.0] })
    }

    /// Stages a sky draw seen from `view`; `sun` is the disc to add (None for photographs, whose
    /// sun is in the picture).
    pub fn push_view(arena: &mut UniformArena, view: &View, sun: Option<&SkyParams>, exposure: f32) -> u32 {
        // Clip space of a camera at the origin: the eye's translation taken out before the
        // inverse, so that a far eye costs the directions no precision.
        let clip_to_direction = (view.view_proj * Mat4::from_translation(view.eye)).inverse();
        let (direction, disc) = sun.map_or((Vec3::Y, Vec3::ZERO), |p| (p.sun_direction, p.sun_disc));
        arena.push(&ViewBlock {
            clip_to_direction: clip_to_direction.to_cols_array_2d(),
            sun: direction.extend(SUN_ANGULAR_RADIUS.cos()).to_array(),
            disc: Vec4::from((disc, exposure)).to_array(),
        })
    }

    /// Uploads the book's photographed cube (sRGB colours), replacing any before.
    pub fn set_photos(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, images: &CubeImages<'_>) {
        let size = images.faces[0].width;
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("sky photographs"),
            size: wgpu::Extent3d { width: size, height: size, depth_or_array_layers: 6 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8UnormSrgb,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        for (layer, image) in images.faces.iter().enumerate() {
            queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d { x: 0, y: 0, z: layer as u32 },
                    aspect: wgpu::TextureAspect::All,
                },
                &image.rgba,
                wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * size), rows_per_image: Some(size) },
                wgpu::Extent3d { width: size, height: size, depth_or_array_layers: 1 },
            );
        }
        self.photos = Some(texture.create_view(&cube_view()));
        self.photo_faces = (0..6).map(|layer| texture.create_view(&layer_view(layer, 0))).collect();
    }

    /// The photographed cube's faces in layer order, once uploaded.
    pub fn photo_faces(&self) -> &[wgpu::TextureView] {
        &self.photo_faces
    }

    /// The photographed cube, if one was given.
    pub fn photos(&self) -> Option<&wgpu::TextureView> {
        self.photos.as_ref()
    }

    /// Forgets the photographed cube: the texture set changed.
    pub fn clear_photos(&mut self) {
        self.photos = None;
        self.photo_faces.clear();
    }

    pub fn bake_group(&mut self, device: &wgpu::Device, arena: &UniformArena) -> &wgpu::BindGroup {
        let layout = &self.bake_layout;
        self.bake_group.get(arena.buffer().clone(), || {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("sky bake"),
                layout,
                entries: &[wgpu::BindGroupEntry { binding: 0, resource: arena.binding::<BakeBlock>() }],
            })
        })
    }

    /// The bind group of a mip pass that reads `level_above` (a face's level as a 2D view), made
    /// once per view: the kept cubes' level views live as long as their cubes.
    pub fn mip_group(&mut self, device: &wgpu::Device, level_above: &wgpu::TextureView) -> wgpu::BindGroup {
        if let Some((_, group)) = self.mip_groups.iter().find(|(view, _)| view == level_above) {
            return group.clone();
        }
        // Views of cubes remade at another size are never read again.
        if self.mip_groups.len() >= MAX_MIP_GROUPS {
            self.mip_groups.clear();
        }
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sky mip"),
            layout: &self.mip_layout,
            entries: &[wgpu::BindGroupEntry { binding: 4, resource: wgpu::BindingResource::TextureView(level_above) }],
        });
        self.mip_groups.push((level_above.clone(), group.clone()));
        group
    }

    /// The bind group of a sky drawn from `cube`, after the arena is uploaded.
    pub fn draw_group(
        &mut self,
        device: &wgpu::Device,
        arena: &UniformArena,
        cube: &wgpu::TextureView,
    ) -> &wgpu::BindGroup {
        let (layout, sampler) = (&self.draw_layout, &self.sampler);
        self.draw_group.get((cube.clone(), arena.buffer().clone()), || {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("sky"),
                layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 1, resource: arena.binding::<ViewBlock>() },
                    wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(cube) },
                    wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::Sampler(sampler) },
                ],
            })
        })
    }

    /// `SkyBake` or `Sky` for a pass of `format`.
    pub fn pipeline(&self, device: &wgpu::Device, id: PipelineId, format: &PassFormat) -> wgpu::RenderPipeline {
        let source = wgsl::compose(shaders::SKY.name).expect("sky.wgsl imports only files of shaders/");
        let module = shared::shader_module(device, shaders::SKY.name, &source);
        match id {
            PipelineId::SkyBake => shared::fullscreen_pipeline(
                device,
                "sky bake",
                &self.bake_pipeline_layout,
                &module,
                &[],
                "fs_bake",
                format,
            ),
            PipelineId::SkyMip => shared::fullscreen_pipeline(
                device,
                "sky mip",
                &self.mip_pipeline_layout,
                &module,
                &[],
                "fs_mip",
                format,
            ),
            PipelineId::Sky { masked, output } => {
                let (fragment_entry, operator) = match output {
                    LitOutput::Hdr => ("fs_sky", ToneMapper::Clamp),
                    LitOutput::Display(operator) => ("fs_sky_display", operator),
                };
                let (far, near) = if format.reversed_z { (0.0, 1.0) } else { (1.0, 0.0) };
                let constants = [("FAR_DEPTH", far), ("NEAR_DEPTH", near), ("OPERATOR", operator.index() as f64)];
                let stencil =
                    if masked { crate::passes::cockpit::scene_stencil() } else { wgpu::StencilState::default() };
                let label = format!("{id}");
                shared::render_pipeline(
                    device,
                    &PipelineSpec {
                        label: &label,
                        layout: &self.draw_pipeline_layout,
                        module: &module,
                        constants: &constants,
                        vertex_entry: "vs_sky",
                        fragment_entry: Some(fragment_entry),
                        buffers: &[],
                        primitive: wgpu::PrimitiveState::default(),
                        // Where the depth is still the far plane's: nothing opaque was drawn.
                        depth: DepthUse {
                            write: false,
                            compare: shared::depth_compare(format.reversed_z, true),
                            stencil,
                            bias: wgpu::DepthBiasState::default(),
                        },
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    },
                    format,
                )
            }
            other => unreachable!("{other:?} is not a sky pipeline"),
        }
    }

    pub fn draw(pass: &mut wgpu::RenderPass<'_>) {
        pass.draw(0..3, 0..1);
    }
}

/// A view of all six layers as a cube.
pub fn cube_view() -> wgpu::TextureViewDescriptor<'static> {
    wgpu::TextureViewDescriptor {
        label: Some("cube"),
        dimension: Some(wgpu::TextureViewDimension::Cube),
        array_layer_count: Some(6),
        ..Default::default()
    }
}

/// A view of one mip level of one layer (a cube face): a render target, or what the next level
/// is made from.
pub fn layer_view(layer: u32, level: u32) -> wgpu::TextureViewDescriptor<'static> {
    wgpu::TextureViewDescriptor {
        label: Some("cube face"),
        dimension: Some(wgpu::TextureViewDimension::D2),
        base_array_layer: layer,
        array_layer_count: Some(1),
        base_mip_level: level,
        mip_level_count: Some(1),
        ..Default::default()
    }
}
