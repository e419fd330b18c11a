//! The lit pass (book chapter 6): solids shaded by the sun, the street lamps, the headlights and
//! the tunnel area lights through one reflection model of `lighting.wgsl`, into linear HDR or,
//! tone-mapped in the same shader, into display colours.
//!
//! Each pipeline is compiled for one `LitVariant` (see `lit_variant`): the model is a pipeline
//! constant and the lights of each kind that reach the draw are the variant's own WGSL, so a frame
//! lit only by the sun contains no lamp, spot or area-light code, and the model switch folds away.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec2, Vec3};
use nvmc_scene::lights::{LightList, PointLight, RectLight, SpotLight};
use nvmc_scene::material::{Material, ShadingModel};

use crate::gpu::Gpu;
use crate::lit_variant::{LIGHT_WORDS, LitTexture, LitVariant, POINT_SPOT_WORDS, RECT_WORDS, ShadowLookup};
use crate::passes::shadow;
use crate::passes::shared::{self, CachedBindGroup, DepthUse, PipelineSpec, UniformArena};
use crate::plan::{LightingPlan, LocalLight, LocalShadowPlan, PassFormat, View};
use crate::settings::ShadowFormat;
use crate::surface_textures;

/// lit_lights.wgsl's `Frame`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct FrameUniforms {
    pub view_proj: [[f32; 4]; 4],
    pub camera_position: [f32; 4],
    pub sun_direction: [f32; 4],
    pub sun_color: [f32; 4],
    pub ambient: [f32; 4],
    pub attenuation: [f32; 4],
    pub display: [f32; 4],
    pub sky_ambient: [[f32; 4]; 9],
}

/// lit_lights.wgsl's `Object`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct ObjectUniforms {
    pub model: [[f32; 4]; 4],
    pub normal_matrix: [[f32; 4]; 3],
    pub material0: [f32; 4],
    pub material1: [f32; 4],
    pub material2: [f32; 4],
    pub light_counts: [u32; 4],
    pub surface: [f32; 4],
    pub emissive: [f32; 4],
    pub base_color_scale: [f32; 4],
}

/// What a textured draw adds to its `Object` block.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrawMaps {
    /// `Object.surface`: a surface's repeats per unit of its uvs, or a model's map bits in z.
    pub surface: [f32; 4],
    /// `Object.emissive`: a model's emitted light and its normal map's scale.
    pub emissive: [f32; 4],
    /// `Object.base_color_scale`: the inverse of a model's base colour map's mean.
    pub base_color_scale: [f32; 4],
}

impl DrawMaps {
    /// An untextured draw's.
    pub const NONE: DrawMaps =
        DrawMaps { surface: [1.0, 1.0, 0.0, 0.0], emissive: [0.0, 0.0, 0.0, 1.0], base_color_scale: [1.0; 4] };

    /// A world surface's: texture repeats per unit of the mesh's uvs (`Surface::uv_scale`).
    pub fn surface(uv_scale: Vec2) -> DrawMaps {
        DrawMaps { surface: [uv_scale.x, uv_scale.y, 0.0, 0.0], ..DrawMaps::NONE }
    }

    /// A model material's (`model_textures::map_bits`).
    pub fn model(maps: &nvmc_scene::model::MaterialMaps) -> DrawMaps {
        let bits = crate::model_textures::map_bits(maps) as f32;
        let [r, g, b] = maps.emissive_factor.map(|c| if c.is_finite() { c.max(0.0) } else { 0.0 });
        let scale = if maps.normal_scale.is_finite() { maps.normal_scale } else { 1.0 };
        // A black map's mean is 0, and so is the colour it scales: any finite scale keeps it 0.
        let [sr, sg, sb] = maps.base_color_mean.map(|m| 1.0 / m.max(1e-6));
        DrawMaps { surface: [1.0, 1.0, bits, 0.0], emissive: [r, g, b, scale], base_color_scale: [sr, sg, sb, 1.0] }
    }
}

/// lit_lights.wgsl's `PointSpot`: position and 1 / range²; unit axis and cosine of the cutoff;
/// colour and fall-off.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct PointSpotRecord {
    pub position: [f32; 4],
    pub direction: [f32; 4],
    pub color: [f32; 4],
    /// `LocalShadowPlan::word`.
    pub shadow: [f32; 4],
}

/// lit_lights.wgsl's `Rect`: centre and 1 / range², the two half edges, the lit side's normal,
/// colour.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct RectRecord {
    pub center: [f32; 4],
    pub half_u: [f32; 4],
    pub half_v: [f32; 4],
    pub normal: [f32; 4],
    pub color: [f32; 4],
}

const _: () =
    assert!(size_of::<PointSpotRecord>() == 16 * POINT_SPOT_WORDS && size_of::<RectRecord>() == 16 * RECT_WORDS);

/// Positions in one vertex buffer, normals in another: a pass that needs only positions (a
/// shadow map, the depth floor) reads the same mesh without the normals.
const POSITION: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![0 => Float32x3];
const NORMAL: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![1 => Float32x3];
/// Flat shading's third stream: the face's centroid at each of its corners.
const CENTROID: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![2 => Float32x3];
/// Textured draws' third and fourth streams, and model draws' fifth, the second uv set.
const UV: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![2 => Float32x2];
const TANGENT: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![3 => Float32x4];
const SECOND_UV: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![4 => Float32x2];

/// What lit.wgsl's range window takes: 1 / range², finite (a light without range is culled).
pub fn inverse_range_squared(range: f32) -> f32 {
    if range > 0.0 { (1.0 / (range * range)).min(f32::MAX) } else { f32::MAX }
}

/// A lamp's record: it has no axis.
fn point_light(p: &PointLight, shadow: [f32; 4]) -> PointSpotRecord {
    PointSpotRecord {
        position: p.position.extend(inverse_range_squared(p.range)).to_array(),
        direction: [0.0; 4],
        color: p.color.extend(0.0).to_array(),
        shadow,
    }
}

/// A spot's record; `shadow` its maps' word (`LocalShadowPlan::word`).
pub fn spot_light(s: &SpotLight, shadow: [f32; 4]) -> PointSpotRecord {
    PointSpotRecord {
        position: s.position.extend(inverse_range_squared(s.range)).to_array(),
        direction: s.direction.extend(s.cos_cutoff).to_array(),
        color: s.color.extend(s.falloff).to_array(),
        shadow,
    }
}

pub fn rect_light(r: &RectLight) -> RectRecord {
    RectRecord {
        center: r.center.extend(inverse_range_squared(r.range)).to_array(),
        half_u: r.half_u.extend(0.0).to_array(),
        half_v: r.half_v.extend(0.0).to_array(),
        normal: r.normal.extend(0.0).to_array(),
        color: r.color.extend(0.0).to_array(),
    }
}

/// lit.wgsl's `unpack_material` reads these three vec4s.
fn packed_material(m: &Material) -> [[f32; 4]; 3] {
    let [r, g, b] = m.base_color;
    [
        [r, g, b, m.ambient],
        [m.diffuse, m.specular, m.shininess, m.roughness],
        [m.metalness, m.f0, m.oren_nayar_sigma, m.minnaert_k],
    ]
}

const LIGHT_WINDOW_BYTES: u64 = (LIGHT_WORDS * 16) as u64;

/// The pipeline layouts of lit variants: textured ones add group 1, the surface's textures or
/// a model material's maps.
#[derive(Clone)]
pub struct LitLayouts {
    /// By group 1 (none, a surface's textures, a model's maps), then with group 2 or not (the
    /// environment cube that reflecting variants read), then by group 3 (none, the sun's depth
    /// maps, its RGBA8 maps, each with the local lights' maps or not: `shadow::Lookups::index`).
    layouts: [[[wgpu::PipelineLayout; 6]; 2]; 3],
}

impl LitLayouts {
    fn of(&self, variant: &LitVariant) -> &wgpu::PipelineLayout {
        let group_1 = match variant.texture {
            LitTexture::None => 0,
            LitTexture::Albedo | LitTexture::NormalMapped(_) => 1,
            LitTexture::Model { .. } => 2,
        };
        &self.layouts[group_1][variant.reflects as usize][shadow::Lookups::of(variant).index()]
    }
}

/// What a frame's group 3 of one kind was made from: the sun's maps, the local maps, the arena.
type LookupViews = (Option<wgpu::TextureView>, Option<wgpu::TextureView>, wgpu::Buffer);

/// The lit pass's layouts and every draw's light window: created the first time a plan is lit.
pub struct LitPass {
    bind_group_layout: wgpu::BindGroupLayout,
    surface_layout: wgpu::BindGroupLayout,
    model_layout: wgpu::BindGroupLayout,
    environment_layout: wgpu::BindGroupLayout,
    /// The trilinear sampler of the environment's cube.
    environment_sampler: wgpu::Sampler,
    environment_group: CachedBindGroup<wgpu::TextureView>,
    /// Group 3 of shadowed variants (`shadow::lookup_layouts`), its comparison sampler and the
    /// frame's group of each kind.
    shadow_layouts: [Option<wgpu::BindGroupLayout>; 6],
    shadow_sampler: wgpu::Sampler,
    shadow_groups: [CachedBindGroup<LookupViews>; 6],
    layouts: LitLayouts,
    /// Every draw's light window, one after the other; grows to fit.
    draw_lights: wgpu::Buffer,
    staged_lights: Vec<[f32; 4]>,
    group: CachedBindGroup<(wgpu::Buffer, wgpu::Buffer)>,
    /// The headlights' lens pattern (book §7.7.5), in every frame group whether a variant reads
    /// it or not; uploaded with the first light windows.
    pattern: HeadlightPattern,
    pattern_uploaded: bool,
}

/// Texels a side of the headlights' pattern: its cut-off line is one texel sharp, 0.09° of an
/// 11.5° cone.
const HEADLIGHT_PATTERN_SIZE: u32 = 256;

/// The headlights' pattern texture (linear, one channel) and its clamped bilinear sampler.
struct HeadlightPattern {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    sampler: wgpu::Sampler,
}

impl HeadlightPattern {
    fn new(device: &wgpu::Device, size: u32) -> HeadlightPattern {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("headlight pattern"),
            size: wgpu::Extent3d { width: size, height: size, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::R8Unorm,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("headlight pattern"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        HeadlightPattern { view: texture.create_view(&Default::default()), texture, sampler }
    }

    fn upload(&self, queue: &wgpu::Queue) {
        let size = self.texture.width();
        let image = nvmc_scene::lights::headlight_pattern(size);
        let texels: Vec<u8> = image.rgba.chunks_exact(4).map(|t| t[0]).collect();
        queue.write_texture(
            self.texture.as_image_copy(),
            &texels,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(size), rows_per_image: Some(size) },
            wgpu::Extent3d { width: size, height: size, depth_or_array_layers: 1 },
        );
    }
}

impl LitPass {
    pub fn new(device: &wgpu::Device) -> LitPass {
        let stages = wgpu::ShaderStages::VERTEX_FRAGMENT;
        let (bind_group_layout, _) = shared::layouts(
            device,
            "lit",
            &[
                shared::uniform_entry(0, stages, true),
                shared::uniform_entry(1, stages, true),
                shared::uniform_entry(2, stages, true),
                // The headlights' pattern, read wherever spots are: per vertex in Gouraud variants.
                shared::float_texture_entry(3, stages, true),
                shared::sampler_entry_for(4, stages),
            ],
        );
        let surface_layout = surface_textures::bind_group_layout(device);
        let model_layout = crate::model_textures::bind_group_layout(device);
        let environment_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lit environment"),
            entries: &[shared::cube_texture_entry(0), shared::sampler_entry(1)],
        });
        let shadow_layouts = shadow::lookup_layouts(device);
        let layout =
            |group_1: Option<&wgpu::BindGroupLayout>, reflects: bool, shadow: Option<&wgpu::BindGroupLayout>| {
                device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: Some("lit"),
                    bind_group_layouts: &[
                        Some(&bind_group_layout),
                        group_1,
                        reflects.then_some(&environment_layout),
                        shadow,
                    ],
                    immediate_size: 0,
                })
            };
        let groups_1 = [None, Some(&surface_layout), Some(&model_layout)];
        let groups_3: [Option<&wgpu::BindGroupLayout>; 6] = std::array::from_fn(|i| shadow_layouts[i].as_ref());
        let layouts = groups_1
            .map(|group_1| [false, true].map(|reflects| groups_3.map(|group_3| layout(group_1, reflects, group_3))));
        let environment_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("environment"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        LitPass {
            bind_group_layout,
            surface_layout,
            model_layout,
            environment_layout,
            environment_sampler,
            environment_group: CachedBindGroup::default(),
            shadow_sampler: shadow::comparison_sampler(device),
            shadow_layouts,
            shadow_groups: Default::default(),
            layouts: LitLayouts { layouts },
            draw_lights: light_windows(device, 0),
            staged_lights: Vec::new(),
            group: CachedBindGroup::default(),
            pattern: HeadlightPattern::new(device, HEADLIGHT_PATTERN_SIZE),
            pattern_uploaded: false,
        }
    }

    pub fn pipeline(&self, device: &wgpu::Device, variant: LitVariant, format: &PassFormat) -> wgpu::RenderPipeline {
        build_pipeline(device, &self.layouts, variant, format)
    }

    /// The pipeline layouts, for compiling pipelines on another thread.
    pub fn layouts(&self) -> LitLayouts {
        self.layouts.clone()
    }

    /// Group 1 of textured variants.
    pub fn surface_layout(&self) -> &wgpu::BindGroupLayout {
        &self.surface_layout
    }

    /// Group 1 of model variants.
    pub fn model_layout(&self) -> &wgpu::BindGroupLayout {
        &self.model_layout
    }

    /// Group 2 of reflecting variants: `cube` and its trilinear sampler.
    pub fn environment_group(&mut self, device: &wgpu::Device, cube: &wgpu::TextureView) -> &wgpu::BindGroup {
        let (layout, sampler) = (&self.environment_layout, &self.environment_sampler);
        self.environment_group.get(cube.clone(), || {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("lit environment"),
                layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(cube) },
                    wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(sampler) },
                ],
            })
        })
    }

    /// Group 3 of variants that look up `lookups`: the sun's maps (a 2D array view of the
    /// frame's format) and the local lights' maps, and the arena's blocks.
    pub fn shadow_group(
        &mut self,
        device: &wgpu::Device,
        lookups: shadow::Lookups,
        sun: Option<&wgpu::TextureView>,
        local: Option<&wgpu::TextureView>,
        arena: &UniformArena,
    ) -> &wgpu::BindGroup {
        let index = lookups.index();
        let layout = self.shadow_layouts[index].as_ref().expect("a variant with lookups");
        let sampler = &self.shadow_sampler;
        let sun = lookups.sun.map(|format| (format, sun.expect("the sun's maps of a sun lookup")));
        let local = local.filter(|_| lookups.local);
        let key = (sun.map(|(_, v)| v.clone()), local.cloned(), arena.buffer().clone());
        self.shadow_groups[index].get(key, || shadow::lookup_group(device, layout, sun, local, sampler, arena))
    }

    /// Starts a frame's light windows.
    pub fn clear(&mut self) {
        self.staged_lights.clear();
    }

    /// Stages a view's block: the camera, the sun, the ambient term, the exposure and the mip bias.
    pub fn push_view(arena: &mut UniformArena, view: &View, lighting: &LightingPlan) -> u32 {
        let lights = &lighting.lights;
        let sun = lights.sun.map_or((Vec3::Y, Vec3::ZERO), |s| (s.direction, s.color));
        let a = lighting.settings.lights.attenuation;
        arena.push(&FrameUniforms {
            view_proj: view.view_proj.to_cols_array_2d(),
            camera_position: view.eye.extend(1.0).to_array(),
            sun_direction: sun.0.extend(0.0).to_array(),
            sun_color: sun.1.extend(0.0).to_array(),
            ambient: lights.ambient.extend(0.0).to_array(),
            attenuation: [a.constant, a.linear, a.quadratic, 0.0],
            display: [lighting.settings.exposure, lighting.texturing.map_or(0.0, |t| t.mip_bias), 0.0, 0.0],
            sky_ambient: lighting
                .sky_ambient
                .map_or([[0.0; 4]; 9], |sh| sh.coefficients.map(|c| c.extend(0.0).to_array())),
        })
    }

    /// Stages one draw's block and its light window; returns their offsets.
    pub fn push_draw(
        &mut self,
        arena: &mut UniformArena,
        model: Mat4,
        material: &Material,
        list: &LightList,
        lighting: &LightingPlan,
        maps: &DrawMaps,
    ) -> (u32, u32) {
        let (lights, local) = (&lighting.lights, lighting.local_shadow.as_ref());
        let normal = nvmc_scene::normals::normal_matrix(model);
        let counts = [list.points.len() as u32, list.spots.len() as u32, list.rects.len() as u32, 0];
        let [material0, material1, material2] = packed_material(material);
        let object = arena.push(&ObjectUniforms {
            model: model.to_cols_array_2d(),
            normal_matrix: [normal.x_axis.extend(0.0), normal.y_axis.extend(0.0), normal.z_axis.extend(0.0)]
                .map(|c| c.to_array()),
            material0,
            material1,
            material2,
            light_counts: counts,
            surface: maps.surface,
            emissive: maps.emissive,
            base_color_scale: maps.base_color_scale,
        });
        // Windows start at the dynamic-offset alignment: 16 words.
        let windows = &mut self.staged_lights;
        windows.resize(windows.len().next_multiple_of(shared::UNIFORM_ALIGNMENT / 16), [0.0; 4]);
        let window = (windows.len() * 16) as u32;
        let word = |light| LocalShadowPlan::word(local, light);
        let points = list.points.iter().map(|&i| point_light(&lights.points[i as usize], word(LocalLight::Point(i))));
        let spots = list.spots.iter().map(|&i| spot_light(&lights.spots[i as usize], word(LocalLight::Spot(i))));
        windows.extend(points.chain(spots).flat_map(bytemuck::cast::<_, [[f32; 4]; POINT_SPOT_WORDS]>));
        let rects = list.rects.iter().map(|&i| rect_light(&lights.rects[i as usize]));
        windows.extend(rects.flat_map(bytemuck::cast::<_, [[f32; 4]; RECT_WORDS]>));
        (object, window)
    }

    /// Writes the staged light windows, after growing their buffer if it must.
    pub fn upload(&mut self, gpu: &Gpu) {
        // The last window is bound in full, so the buffer reaches a whole window past its start.
        let needed = (self.staged_lights.len() * 16) as u64 + LIGHT_WINDOW_BYTES;
        if needed > self.draw_lights.size() {
            self.draw_lights = light_windows(&gpu.device, needed);
        }
        if !self.staged_lights.is_empty() {
            gpu.queue.write_buffer(&self.draw_lights, 0, bytemuck::cast_slice(&self.staged_lights));
        }
        if !self.pattern_uploaded {
            self.pattern.upload(&gpu.queue);
            self.pattern_uploaded = true;
        }
    }

    /// The frame's bind group, after the arena and the light windows are uploaded.
    pub fn bind_group(&mut self, device: &wgpu::Device, arena: &UniformArena) -> &wgpu::BindGroup {
        let (layout, draw_lights, pattern) = (&self.bind_group_layout, &self.draw_lights, &self.pattern);
        self.group.get((arena.buffer().clone(), draw_lights.clone()), || {
            bind_group(device, layout, arena, draw_lights, pattern)
        })
    }
}

/// The lit bind group: the arena's frame and object blocks, a window of `draw_lights`, and the
/// headlights' pattern.
fn bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    arena: &UniformArena,
    draw_lights: &wgpu::Buffer,
    pattern: &HeadlightPattern,
) -> wgpu::BindGroup {
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("lit"),
        layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: arena.binding::<FrameUniforms>() },
            wgpu::BindGroupEntry { binding: 1, resource: arena.binding::<ObjectUniforms>() },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: draw_lights,
                    offset: 0,
                    size: wgpu::BufferSize::new(LIGHT_WINDOW_BYTES),
                }),
            },
            wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(&pattern.view) },
            wgpu::BindGroupEntry { binding: 4, resource: wgpu::BindingResource::Sampler(&pattern.sampler) },
        ],
    })
}

/// Draws `pipeline` (a lit pipeline made on `device` for a pass of `format`) once into one
/// pixel. A driver that compiles a shader again at its first draw (lavapipe: 100–400 ms for a
/// long variant, on the thread that executes draws) does it here rather than in a frame, and
/// lavapipe keeps what it compiled in its disk cache, where another device finds it. Lavapipe
/// also compiles again for each texture shape and sampler a textured variant meets: it is drawn
/// once with each of `surfaces` (group 1), or with a one-texel stand-in where none are given.
pub fn warm_up(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    pipeline: &wgpu::RenderPipeline,
    variant: &LitVariant,
    format: &PassFormat,
    surfaces: &[wgpu::BindGroup],
) {
    let textured = variant.texture != LitTexture::None;
    let identity = Mat4::IDENTITY.to_cols_array_2d();
    let mut arena = UniformArena::new(device);
    let frame = arena.push(&FrameUniforms { view_proj: identity, ..Zeroable::zeroed() });
    let object = arena.push(&ObjectUniforms { model: identity, ..Zeroable::zeroed() });
    let shadow_block = arena.push(&shadow::SunShadowBlock::zeroed());
    let local_block = arena.push(&shadow::LocalShadowBlock::zeroed());
    arena.upload_to(device, queue);
    let draw_lights = light_windows(device, 0);
    // An unwritten pattern: its texels' values do not change what the driver compiles.
    let pattern = HeadlightPattern::new(device, 1);
    let group = &bind_group(device, &pipeline.get_bind_group_layout(0), &arena, &draw_lights, &pattern);
    // A textured variant's group 1: one texel for each map.
    let model = matches!(variant.texture, LitTexture::Model { .. });
    // A sampled texture of one texel a layer.
    let one_texel = |format, layers| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some("warm-up texel"),
            size: wgpu::Extent3d { width: 1, height: 1, depth_or_array_layers: layers },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        })
    };
    let stand_in = (textured && surfaces.is_empty()).then(|| {
        let texel = |format| one_texel(format, 1).create_view(&Default::default());
        let sampler = device.create_sampler(&Default::default());
        let (albedo, normal) = (texel(wgpu::TextureFormat::Rgba8UnormSrgb), texel(wgpu::TextureFormat::Rgba8Unorm));
        let layout = &pipeline.get_bind_group_layout(1);
        if model {
            let views = [&albedo, &normal, &normal, &albedo];
            crate::model_textures::bind_group(device, layout, views, [&sampler; 4])
        } else {
            surface_textures::bind_group(device, layout, &albedo, &normal, &sampler)
        }
    });
    // A reflecting variant's group 2: a one-texel cube.
    let environment = variant.reflects.then(|| {
        let view = one_texel(crate::plan::HDR_FORMAT, 6).create_view(&crate::passes::sky::cube_view());
        let sampler = device.create_sampler(&Default::default());
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("warm-up environment"),
            layout: &pipeline.get_bind_group_layout(2),
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&view) },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&sampler) },
            ],
        })
    });
    // A shadowed variant's group 3: one-texel maps of its kinds.
    let lookups = shadow::Lookups::of(variant);
    let shadow_group = lookups.any().then(|| {
        let texel = |format| one_texel(format, 1).create_view(&shadow::array_view());
        let sun = lookups.sun.map(|format| match format {
            ShadowFormat::Depth32 => (format, texel(wgpu::TextureFormat::Depth32Float)),
            ShadowFormat::Rgba8 => (format, texel(crate::plan::PACKED_SHADOW_FORMAT)),
        });
        let local = lookups.local.then(|| texel(wgpu::TextureFormat::Depth32Float));
        let sampler = shadow::comparison_sampler(device);
        let layout = pipeline.get_bind_group_layout(3);
        shadow::lookup_group(device, &layout, sun.as_ref().map(|(f, v)| (*f, v)), local.as_ref(), &sampler, &arena)
    });
    let shadow_offsets: Vec<u32> =
        lookups.sun.map(|_| shadow_block).into_iter().chain(lookups.local.then_some(local_block)).collect();
    // One triangle over the pixel, in front of a cleared depth buffer either way round; padded
    // to the 48 bytes the tangent stream (16 a vertex) reads from the same buffer, which every
    // stream reads.
    let corners: [f32; 12] = [-1.0, -1.0, 0.5, 3.0, -1.0, 0.5, -1.0, 3.0, 0.5, 0.0, 0.0, 0.0];
    let stream = wgpu::util::DeviceExt::create_buffer_init(
        device,
        &wgpu::util::BufferInitDescriptor {
            label: Some("warm-up triangle"),
            contents: bytemuck::cast_slice(&corners),
            usage: wgpu::BufferUsages::VERTEX,
        },
    );
    let pixel = |texel: wgpu::TextureFormat| {
        device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some("warm-up pixel"),
                size: wgpu::Extent3d { width: 1, height: 1, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: format.samples,
                dimension: wgpu::TextureDimension::D2,
                format: texel,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            })
            .create_view(&Default::default())
    };
    let color = format.color.map(pixel);
    let depth = format.depth.map(pixel);
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let color_attachment = color.as_ref().map(|view| wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Discard },
        });
        let depth_format = format.depth;
        let mut render = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("warm-up"),
            color_attachments: if color_attachment.is_some() { std::slice::from_ref(&color_attachment) } else { &[] },
            depth_stencil_attachment: depth.as_ref().map(|view| wgpu::RenderPassDepthStencilAttachment {
                view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(if format.reversed_z { 0.0 } else { 1.0 }),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: depth_format
                    .filter(|f| f.has_stencil_aspect())
                    .map(|_| wgpu::Operations { load: wgpu::LoadOp::Clear(0), store: wgpu::StoreOp::Discard }),
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        render.set_pipeline(pipeline);
        render.set_bind_group(0, group, &[frame, object, 0]);
        if let Some(environment) = &environment {
            render.set_bind_group(2, environment, &[]);
        }
        if let Some(shadow_group) = &shadow_group {
            render.set_bind_group(3, shadow_group, &shadow_offsets);
        }
        for slot in 0..5 {
            render.set_vertex_buffer(slot, stream.slice(..));
        }
        let groups: Vec<&wgpu::BindGroup> = stand_in.iter().chain(surfaces).collect();
        if groups.is_empty() {
            render.draw(0..3, 0..1);
        }
        for group in groups {
            render.set_bind_group(1, group, &[]);
            render.draw(0..3, 0..1);
        }
    }
    queue.submit([encoder.finish()]);
    let _ = device.poll(wgpu::PollType::wait_indefinitely());
}

/// Compiles one lit variant for a pass of `format`; callable from any thread.
pub fn build_pipeline(
    device: &wgpu::Device,
    layouts: &LitLayouts,
    variant: LitVariant,
    format: &PassFormat,
) -> wgpu::RenderPipeline {
    let layout = layouts.of(&variant);
    let module = shared::shader_module(device, "lit.wgsl", &variant.source());
    let constants = variant.constants();
    let (vertex_entry, fragment_entry) = variant.entry_points();
    let stencil = match variant.shadow {
        ShadowLookup::Stencil { sun_blocked } => crate::passes::shadow_volume::lit_stencil(sun_blocked),
        _ if variant.masked => crate::passes::cockpit::scene_stencil(),
        _ => wgpu::StencilState::default(),
    };
    // Over the depth the shadow volumes were counted against, which it meets to the bit.
    let depth = match variant.shadow {
        ShadowLookup::Stencil { .. } => DepthUse {
            write: false,
            compare: shared::depth_compare(format.reversed_z, true),
            ..DepthUse::opaque(format, stencil)
        },
        _ => DepthUse::opaque(format, stencil),
    };
    let label = format!("{variant:?}");
    let stream = |location: &'static [wgpu::VertexAttribute], array_stride| {
        Some(wgpu::VertexBufferLayout { array_stride, step_mode: wgpu::VertexStepMode::Vertex, attributes: location })
    };
    let position_normal = [stream(&POSITION, 12), stream(&NORMAL, 12)];
    let textured = [stream(&UV, 8), stream(&TANGENT, 16)];
    let streams: Vec<_> = if let LitTexture::Model { .. } = variant.texture {
        position_normal.into_iter().chain(textured).chain([stream(&SECOND_UV, 8)]).collect()
    } else if variant.texture != LitTexture::None {
        position_normal.into_iter().chain(textured).collect()
    } else if variant.model == ShadingModel::Flat {
        position_normal.into_iter().chain([stream(&CENTROID, 12)]).collect()
    } else {
        position_normal.to_vec()
    };
    shared::render_pipeline(
        device,
        &PipelineSpec {
            label: &label,
            layout,
            module: &module,
            constants: &constants,
            vertex_entry,
            fragment_entry: Some(fragment_entry),
            buffers: &streams,
            primitive: wgpu::PrimitiveState {
                front_face: if variant.mirrored { wgpu::FrontFace::Cw } else { wgpu::FrontFace::Ccw },
                cull_mode: Some(wgpu::Face::Back),
                ..Default::default()
            },
            depth,
            blend: None,
            write_mask: wgpu::ColorWrites::ALL,
        },
        format,
    )
}

fn light_windows(device: &wgpu::Device, bytes: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("draw lights"),
        size: bytes.max(LIGHT_WINDOW_BYTES).next_power_of_two(),
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}
