//! The shadow pass (book §8.3): the sun's casters rendered from its light cameras into the layers
//! of the "sun shadow" texture, and what lit variants look the maps up with (group 3 of
//! shadow_lookup.wgsl: the maps, the comparison sampler and the `SunShadow` block).

use bytemuck::{Pod, Zeroable};
use glam::Mat4;

use crate::lit_variant::{LitVariant, ShadowLookup};
use crate::passes::shared::{self, DepthUse, PipelineSpec, UniformArena, ViewDrawGroup};
use crate::plan::{LocalShadowPlan, PassFormat, PipelineId, ShadowPlan};
use crate::settings::{MAX_CASCADES, MAX_PENUMBRA_TEXELS, ShadowFormat};
use crate::{shaders, wgsl};

/// Layers of the sun's shadow texture at most: the cascades and the car's map.
pub const MAX_LAYERS: usize = MAX_CASCADES as usize + 1;

/// shadow_lookup.wgsl's `SunShadow`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct SunShadowBlock {
    pub light_frame: [[f32; 4]; 4],
    pub map_scale: [[f32; 4]; MAX_LAYERS],
    pub map_offset: [[f32; 4]; MAX_LAYERS],
    pub params: [f32; 4],
    pub map: [f32; 4],
    pub car: [f32; 4],
}

/// The sun's disc, 0.53° across: a blocker d metres above a receiver casts a penumbra
/// 2 d tan(0.265°) wide.
const SUN_DISC_PENUMBRA_PER_METRE: f32 = 2.0 * 0.004_625_2;

impl SunShadowBlock {
    pub fn of(plan: &ShadowPlan) -> SunShadowBlock {
        let mut block = SunShadowBlock::zeroed();
        block.light_frame = nvmc_scene::shadow::light_rotation(plan.sun).to_cols_array_2d();
        let cascades = plan.cascades().len();
        // The car's map in the last slot whatever the cascades, so the shader reads it at a
        // constant index (shadow_lookup.wgsl's `CAR_SLOT`).
        for (k, camera) in plan.layers.iter().enumerate().take(MAX_LAYERS) {
            let slot = if k < cascades { k } else { MAX_LAYERS - 1 };
            let (scale, offset) = camera.frame_to_map(plan.sun);
            block.map_scale[slot] = scale.extend(camera.texel).to_array();
            block.map_offset[slot] = offset.extend(camera.depth_range).to_array();
        }
        let s = plan.shadows;
        let cascades = cascades as f32;
        let car = if plan.car { cascades } else { -1.0 };
        block.params = [cascades, car, s.bias.constant, s.bias.normal];
        block.map = [s.size as f32, MAX_PENUMBRA_TEXELS, SUN_DISC_PENUMBRA_PER_METRE, s.filter.reach_texels()];
        let car_extent = plan.layers.last().filter(|_| plan.car).map_or(1.0, |camera| camera.extent);
        block.car = [car_extent, 0.0, 0.0, 0.0];
        block
    }
}

/// shadow.wgsl's `CasterView` and `Caster`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct CasterViewBlock {
    pub view_proj: [[f32; 4]; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct CasterBlock {
    pub model: [[f32; 4]; 4],
}

const POSITION: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![0 => Float32x3];
const CASTER_BUFFERS: [Option<wgpu::VertexBufferLayout<'static>>; 1] = [Some(wgpu::VertexBufferLayout {
    array_stride: 12,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &POSITION,
})];

/// Layers of the local lights' shadow texture at most: two headlights and `MAX_LAMP_SHADOWS`
/// cubes of six (local_shadow_lookup.wgsl's `LocalShadow`).
pub const MAX_LOCAL_LAYERS: usize =
    (crate::settings::MAX_SPOT_SHADOWS + 6 * crate::settings::MAX_LAMP_SHADOWS) as usize;

// local_shadow_lookup.wgsl reads the headlights' layers, the first two, at constant indices.
const _: () = assert!(crate::settings::MAX_SPOT_SHADOWS == 2);

/// local_shadow_lookup.wgsl's `LocalShadow`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct LocalShadowBlock {
    pub to_clip: [[[f32; 4]; 4]; MAX_LOCAL_LAYERS],
}

impl LocalShadowBlock {
    pub fn of(plan: &LocalShadowPlan) -> LocalShadowBlock {
        let mut block = LocalShadowBlock::zeroed();
        for (k, layer) in plan.layers.iter().enumerate().take(MAX_LOCAL_LAYERS) {
            block.to_clip[k] = layer.to_cols_array_2d();
        }
        block
    }
}

/// What group 3 of a lit variant holds: the sun's maps in a format (bindings 0–2), the local
/// lights' maps (bindings 3–5), both, or nothing (no group 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Lookups {
    pub sun: Option<ShadowFormat>,
    pub local: bool,
}

impl Lookups {
    pub fn of(variant: &LitVariant) -> Lookups {
        let sun = match variant.shadow {
            ShadowLookup::None | ShadowLookup::Stencil { .. } => None,
            ShadowLookup::Depth { .. } => Some(ShadowFormat::Depth32),
            ShadowLookup::Packed { .. } => Some(ShadowFormat::Rgba8),
        };
        Lookups { sun, local: variant.has_local_shadows() }
    }

    /// 0 (no group 3) to 5.
    pub fn index(self) -> usize {
        let sun = match self.sun {
            None => 0,
            Some(ShadowFormat::Depth32) => 1,
            Some(ShadowFormat::Rgba8) => 2,
        };
        sun + 3 * self.local as usize
    }

    pub fn any(self) -> bool {
        self.index() != 0
    }
}

/// Group 3's layout for each `Lookups::index` (None for 0).
pub fn lookup_layouts(device: &wgpu::Device) -> [Option<wgpu::BindGroupLayout>; 6] {
    let stages = wgpu::ShaderStages::VERTEX_FRAGMENT;
    let array = |binding, sample_type| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: stages,
        ty: wgpu::BindingType::Texture {
            sample_type,
            view_dimension: wgpu::TextureViewDimension::D2Array,
            multisampled: false,
        },
        count: None,
    };
    let comparison = |binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: stages,
        ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
        count: None,
    };
    std::array::from_fn(|index| {
        let sun = [None, Some(ShadowFormat::Depth32), Some(ShadowFormat::Rgba8)][index % 3];
        let local = index >= 3;
        let mut entries = match sun {
            None => vec![],
            Some(ShadowFormat::Depth32) => {
                vec![array(0, wgpu::TextureSampleType::Depth), comparison(1), shared::uniform_entry(2, stages, true)]
            }
            Some(ShadowFormat::Rgba8) => vec![
                array(0, wgpu::TextureSampleType::Float { filterable: false }),
                shared::uniform_entry(2, stages, true),
            ],
        };
        if local {
            entries.extend([
                array(3, wgpu::TextureSampleType::Depth),
                comparison(4),
                shared::uniform_entry(5, stages, true),
            ]);
        }
        (index != 0).then(|| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("shadow lookups"),
                entries: &entries,
            })
        })
    })
}

/// A view of every layer of a shadow texture, as group 3 reads it.
pub fn array_view() -> wgpu::TextureViewDescriptor<'static> {
    wgpu::TextureViewDescriptor {
        label: Some("sun shadow layers"),
        dimension: Some(wgpu::TextureViewDimension::D2Array),
        ..Default::default()
    }
}

/// The comparison sampler of depth maps: lit where the reference is no deeper than the map,
/// 2×2 bilinear, clamped at the edges.
pub fn comparison_sampler(device: &wgpu::Device) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("sun shadow"),
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        compare: Some(wgpu::CompareFunction::LessEqual),
        ..Default::default()
    })
}

/// Group 3 of `layout` (`lookup_layouts`): `sun` (a 2D array view of the sun's maps in its
/// format), `local` (the local lights' maps), the comparison sampler and the arena's blocks.
pub fn lookup_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    sun: Option<(ShadowFormat, &wgpu::TextureView)>,
    local: Option<&wgpu::TextureView>,
    sampler: &wgpu::Sampler,
    arena: &UniformArena,
) -> wgpu::BindGroup {
    let view = |binding, view| wgpu::BindGroupEntry { binding, resource: wgpu::BindingResource::TextureView(view) };
    let sampler = |binding| wgpu::BindGroupEntry { binding, resource: wgpu::BindingResource::Sampler(sampler) };
    let mut entries = Vec::new();
    match sun {
        None => {}
        Some((ShadowFormat::Depth32, maps)) => entries.extend([view(0, maps), sampler(1)]),
        Some((ShadowFormat::Rgba8, maps)) => entries.push(view(0, maps)),
    }
    if sun.is_some() {
        entries.push(wgpu::BindGroupEntry { binding: 2, resource: arena.binding::<SunShadowBlock>() });
    }
    if let Some(maps) = local {
        entries.extend([view(3, maps), sampler(4)]);
        entries.push(wgpu::BindGroupEntry { binding: 5, resource: arena.binding::<LocalShadowBlock>() });
    }
    device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("shadow lookups"), layout, entries: &entries })
}

/// The shadow pass's layouts (the casters' and the corner clear's, which binds nothing) and
/// bind group over the frame's uniform arena.
pub struct ShadowPass {
    group: ViewDrawGroup<CasterViewBlock, CasterBlock>,
    corner_layout: wgpu::PipelineLayout,
}

impl ShadowPass {
    pub fn new(device: &wgpu::Device) -> ShadowPass {
        let corner_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("corner clear"),
            bind_group_layouts: &[],
            immediate_size: 0,
        });
        ShadowPass { group: ViewDrawGroup::new(device, "shadow", wgpu::ShaderStages::VERTEX), corner_layout }
    }

    /// A caster pipeline (both faces, as meshes need not be closed, the standard depth test of
    /// light cameras whatever the frame's convention, and the slope-scaled bias), or a corner
    /// clear (the far depth written whatever was there).
    pub fn pipeline(&self, device: &wgpu::Device, id: PipelineId, format: &PassFormat) -> wgpu::RenderPipeline {
        let source = wgsl::compose(shaders::SHADOW.name).expect("imports only files of shaders/");
        let module = shared::shader_module(device, shaders::SHADOW.name, &source);
        let label = id.to_string();
        let constants;
        let spec = match id {
            PipelineId::ShadowCaster { packed, slope_bias } => {
                let slope = f32::from_bits(slope_bias);
                constants = [("SLOPE_BIAS", slope as f64)];
                // The RGBA8 map biases its colour in the shader; its depth buffer only keeps the
                // nearest.
                let bias =
                    wgpu::DepthBiasState { constant: 0, slope_scale: if packed { 0.0 } else { slope }, clamp: 0.0 };
                PipelineSpec {
                    label: &label,
                    layout: &self.group.layout,
                    module: &module,
                    constants: if packed { &constants } else { &[] },
                    vertex_entry: "vs_caster",
                    fragment_entry: packed.then_some("fs_packed"),
                    buffers: &CASTER_BUFFERS,
                    primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
                    depth: DepthUse {
                        write: true,
                        compare: wgpu::CompareFunction::Less,
                        stencil: wgpu::StencilState::default(),
                        bias,
                    },
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                }
            }
            PipelineId::CornerClear { packed, extent } => {
                constants = [("CORNER_EXTENT", f32::from_bits(extent) as f64)];
                PipelineSpec {
                    label: &label,
                    layout: &self.corner_layout,
                    module: &module,
                    constants: &constants,
                    vertex_entry: "vs_corner_clear",
                    fragment_entry: packed.then_some("fs_corner_clear_packed"),
                    buffers: &[],
                    primitive: wgpu::PrimitiveState {
                        topology: wgpu::PrimitiveTopology::TriangleStrip,
                        ..Default::default()
                    },
                    depth: DepthUse {
                        write: true,
                        compare: wgpu::CompareFunction::Always,
                        stencil: wgpu::StencilState::default(),
                        bias: wgpu::DepthBiasState::default(),
                    },
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                }
            }
            _ => unreachable!("a shadow pipeline"),
        };
        shared::render_pipeline(device, &spec, format)
    }

    /// A corner clear's draw: its strip's four corners.
    pub fn draw_corner_clear(pass: &mut wgpu::RenderPass<'_>) {
        pass.draw(0..4, 0..1);
    }

    pub fn push_view(arena: &mut UniformArena, view_proj: Mat4) -> u32 {
        arena.push(&CasterViewBlock { view_proj: view_proj.to_cols_array_2d() })
    }

    pub fn push_draw(arena: &mut UniformArena, model: Mat4) -> u32 {
        arena.push(&CasterBlock { model: model.to_cols_array_2d() })
    }

    pub fn bind_group(&mut self, device: &wgpu::Device, arena: &UniformArena) -> &wgpu::BindGroup {
        self.group.bind_group(device, arena)
    }
}
