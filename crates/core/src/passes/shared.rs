//! What every pass module builds the same way: bind-group layout entries, the render-pipeline
//! descriptor, the depth test, and the frame's uniform arena.

use bytemuck::Pod;

use crate::gpu::Gpu;
use crate::plan::PassFormat;
use crate::wgsl::Composed;

/// A uniform buffer binding; `dynamic` ones are addressed with offsets into the uniform arena.
pub fn uniform_entry(binding: u32, visibility: wgpu::ShaderStages, dynamic: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: dynamic,
            min_binding_size: None,
        },
        count: None,
    }
}

/// A 2D float texture read with `textureLoad`.
pub fn texture_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    float_texture_entry(binding, visibility, false)
}

/// A filterable 2D float texture, sampled in the fragment shader.
pub fn sampled_texture_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    float_texture_entry(binding, wgpu::ShaderStages::FRAGMENT, true)
}

/// A 2D float texture read by `visibility`'s stages, sampled with filtering where `filterable`.
pub fn float_texture_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    filterable: bool,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

/// A filterable float cube texture, sampled in the fragment shader.
pub fn cube_texture_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: wgpu::TextureViewDimension::Cube,
            multisampled: false,
        },
        count: None,
    }
}

/// A filtering sampler of the fragment shader.
pub fn sampler_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    sampler_entry_for(binding, wgpu::ShaderStages::FRAGMENT)
}

/// A filtering sampler of `visibility`'s stages.
pub fn sampler_entry_for(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
        count: None,
    }
}

/// A bind-group layout and the pipeline layout that holds only it, as every pass has.
pub fn layouts(
    device: &wgpu::Device,
    label: &str,
    entries: &[wgpu::BindGroupLayoutEntry],
) -> (wgpu::BindGroupLayout, wgpu::PipelineLayout) {
    let bind_group_layout =
        device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[Some(&bind_group_layout)],
        immediate_size: 0,
    });
    (bind_group_layout, layout)
}

/// The module of a composed shader, labelled with its root file.
pub fn shader_module(device: &wgpu::Device, label: &str, source: &Composed) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.text().into()),
    })
}

/// The depth test of a pipeline; `or_equal` lets a line win over the triangle it lies on.
pub fn depth_compare(reversed_z: bool, or_equal: bool) -> wgpu::CompareFunction {
    use wgpu::CompareFunction as C;
    match (reversed_z, or_equal) {
        (false, false) => C::Less,
        (false, true) => C::LessEqual,
        (true, false) => C::Greater,
        (true, true) => C::GreaterEqual,
    }
}

/// How a pipeline treats the pass's depth (and stencil) attachment, if the pass has one.
#[derive(Clone, Debug)]
pub struct DepthUse {
    pub write: bool,
    pub compare: wgpu::CompareFunction,
    pub stencil: wgpu::StencilState,
    pub bias: wgpu::DepthBiasState,
}

impl DepthUse {
    /// An opaque surface's: tested against what is nearer and written, no bias.
    pub fn opaque(format: &PassFormat, stencil: wgpu::StencilState) -> DepthUse {
        DepthUse {
            write: true,
            compare: depth_compare(format.reversed_z, false),
            stencil,
            bias: wgpu::DepthBiasState::default(),
        }
    }
}

/// Everything of a render pipeline but the pass's formats, which `PassFormat` supplies.
pub struct PipelineSpec<'a> {
    pub label: &'a str,
    pub layout: &'a wgpu::PipelineLayout,
    pub module: &'a wgpu::ShaderModule,
    /// The module's pipeline-overridable constants, by name.
    pub constants: &'a [(&'a str, f64)],
    pub vertex_entry: &'a str,
    pub fragment_entry: Option<&'a str>,
    pub buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    pub primitive: wgpu::PrimitiveState,
    pub depth: DepthUse,
    pub blend: Option<wgpu::BlendState>,
    pub write_mask: wgpu::ColorWrites,
}

pub fn render_pipeline(device: &wgpu::Device, spec: &PipelineSpec<'_>, format: &PassFormat) -> wgpu::RenderPipeline {
    let color_targets = format.color_targets(spec.blend, spec.write_mask);
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(spec.label),
        layout: Some(spec.layout),
        vertex: wgpu::VertexState {
            module: spec.module,
            entry_point: Some(spec.vertex_entry),
            compilation_options: wgpu::PipelineCompilationOptions { constants: spec.constants, ..Default::default() },
            buffers: spec.buffers,
        },
        primitive: spec.primitive,
        depth_stencil: format.depth.map(|depth| wgpu::DepthStencilState {
            format: depth,
            depth_write_enabled: Some(spec.depth.write),
            depth_compare: Some(spec.depth.compare),
            stencil: spec.depth.stencil.clone(),
            bias: spec.depth.bias,
        }),
        multisample: wgpu::MultisampleState { count: format.samples, ..Default::default() },
        fragment: spec.fragment_entry.map(|entry| wgpu::FragmentState {
            module: spec.module,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions { constants: spec.constants, ..Default::default() },
            // A depth-only pipeline has no colour target at all, not an empty slot.
            targets: if format.color.is_some() { &color_targets } else { &[] },
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// A full-screen triangle's pipeline (`fullscreen.wgsl`'s `vs_fullscreen`, no vertex buffers, no
/// depth test, no blending) with `fragment_entry` of `module`.
pub fn fullscreen_pipeline(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    constants: &[(&str, f64)],
    fragment_entry: &str,
    format: &PassFormat,
) -> wgpu::RenderPipeline {
    render_pipeline(
        device,
        &PipelineSpec {
            label,
            layout,
            module,
            constants,
            vertex_entry: "vs_fullscreen",
            fragment_entry: Some(fragment_entry),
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

/// A bind group kept while what it binds stays the same: the arena's buffer and the pooled
/// textures change only when they grow or a resize remakes them, not every frame.
pub struct CachedBindGroup<K> {
    cached: Option<(K, wgpu::BindGroup)>,
}

impl<K> Default for CachedBindGroup<K> {
    fn default() -> Self {
        CachedBindGroup { cached: None }
    }
}

impl<K: PartialEq> CachedBindGroup<K> {
    /// The bind group for `key`, made by `make` when the key differs from the kept one's.
    pub fn get(&mut self, key: K, make: impl FnOnce() -> wgpu::BindGroup) -> &wgpu::BindGroup {
        if self.cached.as_ref().is_none_or(|(kept, _)| *kept != key) {
            self.cached = Some((key, make()));
        }
        &self.cached.as_ref().expect("kept above").1
    }
}

/// Group 0 of a pass that binds one per-view block `V` and one per-draw block `D` of the frame's
/// arena at dynamic offsets (bindings 0 and 1), and the pipeline layout holding only it.
pub struct ViewDrawGroup<V, D> {
    bind_group_layout: wgpu::BindGroupLayout,
    pub layout: wgpu::PipelineLayout,
    label: &'static str,
    group: CachedBindGroup<wgpu::Buffer>,
    blocks: std::marker::PhantomData<(V, D)>,
}

impl<V, D> ViewDrawGroup<V, D> {
    pub fn new(device: &wgpu::Device, label: &'static str, stages: wgpu::ShaderStages) -> ViewDrawGroup<V, D> {
        let entries = [uniform_entry(0, stages, true), uniform_entry(1, stages, true)];
        let (bind_group_layout, layout) = layouts(device, label, &entries);
        ViewDrawGroup {
            bind_group_layout,
            layout,
            label,
            group: CachedBindGroup::default(),
            blocks: std::marker::PhantomData,
        }
    }

    /// The frame's bind group, after the arena is uploaded.
    pub fn bind_group(&mut self, device: &wgpu::Device, arena: &UniformArena) -> &wgpu::BindGroup {
        let (layout, label) = (&self.bind_group_layout, self.label);
        self.group.get(arena.buffer().clone(), || {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: arena.binding::<V>() },
                    wgpu::BindGroupEntry { binding: 1, resource: arena.binding::<D>() },
                ],
            })
        })
    }
}

/// Uniform slots are addressed with dynamic offsets, which must be 256-byte aligned.
pub const UNIFORM_ALIGNMENT: usize = 256;

/// One buffer for every uniform block of a frame: passes push their per-view and per-draw
/// blocks while the frame is recorded, the arena uploads them in one write and binds them at
/// dynamic offsets. It grows to fit and never shrinks.
pub struct UniformArena {
    buffer: wgpu::Buffer,
    staged: Vec<u8>,
}

impl UniformArena {
    pub fn new(device: &wgpu::Device) -> UniformArena {
        UniformArena { buffer: arena_buffer(device, 64 * 1024), staged: Vec::new() }
    }

    pub fn clear(&mut self) {
        self.staged.clear();
    }

    /// Stages `block` and returns its offset.
    pub fn push<T: Pod>(&mut self, block: &T) -> u32 {
        let offset = self.staged.len().next_multiple_of(UNIFORM_ALIGNMENT);
        self.staged.resize(offset, 0);
        self.staged.extend_from_slice(bytemuck::bytes_of(block));
        offset as u32
    }

    /// Writes what was staged, after growing the buffer if it must.
    pub fn upload(&mut self, gpu: &Gpu) {
        self.upload_to(&gpu.device, &gpu.queue);
    }

    /// `upload` on any device and queue.
    pub fn upload_to(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) {
        // A block bound at the last offset reaches up to one alignment past it.
        let needed = (self.staged.len() + UNIFORM_ALIGNMENT) as u64;
        if needed > self.buffer.size() {
            self.buffer = arena_buffer(device, needed.next_power_of_two());
        }
        if !self.staged.is_empty() {
            queue.write_buffer(&self.buffer, 0, &self.staged);
        }
    }

    /// The buffer the blocks are bound from; a new one only when the arena grows.
    pub fn buffer(&self) -> &wgpu::Buffer {
        &self.buffer
    }

    /// A binding of one `T` block, at the dynamic offset given when drawing.
    pub fn binding<T>(&self) -> wgpu::BindingResource<'_> {
        wgpu::BindingResource::Buffer(wgpu::BufferBinding {
            buffer: &self.buffer,
            offset: 0,
            size: wgpu::BufferSize::new(std::mem::size_of::<T>() as u64),
        })
    }
}

fn arena_buffer(device: &wgpu::Device, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("uniform arena"),
        size,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}
