//! The surfaces' textures on the GPU (book §7.4): each surface's colour image in an sRGB format
//! (sampled in linear light) and its normal map, uploaded with a full mip chain made on the GPU
//! the first time a plan samples the surface, and the samplers of the filtering settings.

use std::collections::HashMap;

use nvmc_scene::surface::{Surface, TextureSet};
use nvmc_scene::texture::TexelImage;

use crate::lit_variant::LitTexture;
use crate::passes::mipmap::{self, MipmapPass};
use crate::settings::{Filter, Texturing};

/// A sampler by what it is made from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SamplerKey {
    pub filter: Filter,
    pub anisotropy: u16,
}

impl SamplerKey {
    /// The sampler of `texturing`. wgpu allows anisotropy only when every filter is linear:
    /// with nearest or bilinear (nearest between levels) filtering it is 1.
    pub fn of(texturing: &Texturing) -> SamplerKey {
        let anisotropy = if texturing.filter == Filter::Trilinear { texturing.anisotropy.clamp(1, 16) } else { 1 };
        SamplerKey { filter: texturing.filter, anisotropy }
    }

    pub fn descriptor(self) -> wgpu::SamplerDescriptor<'static> {
        use wgpu::{FilterMode as F, MipmapFilterMode as M};
        let (texels, levels) = match self.filter {
            Filter::Nearest => (F::Nearest, M::Nearest),
            Filter::Bilinear => (F::Linear, M::Nearest),
            Filter::Trilinear => (F::Linear, M::Linear),
        };
        wgpu::SamplerDescriptor {
            label: Some("surface"),
            // book §7.4: the textures tile.
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            address_mode_w: wgpu::AddressMode::Repeat,
            mag_filter: texels,
            min_filter: texels,
            mipmap_filter: levels,
            anisotropy_clamp: self.anisotropy,
            ..Default::default()
        }
    }
}

/// The false colour of each mip level in the level view (book Fig. 7.9), display sRGB: level 0
/// red, then orange, yellow, green, cyan, blue, violet, magenta, white; deeper levels grey.
pub const LEVEL_COLORS: [[u8; 3]; 9] = [
    [255, 0, 0],
    [255, 128, 0],
    [255, 255, 0],
    [0, 255, 0],
    [0, 255, 255],
    [0, 0, 255],
    [128, 0, 255],
    [255, 0, 255],
    [255, 255, 255],
];

/// The colour of level `level` in the level view.
pub fn level_color(level: u32) -> [u8; 3] {
    LEVEL_COLORS.get(level as usize).copied().unwrap_or([128, 128, 128])
}

struct Uploaded {
    /// Kept for views of single levels (`level_views`).
    albedo_texture: wgpu::Texture,
    albedo: wgpu::TextureView,
    /// The same size and levels, each level one false colour: made when the level view asks.
    level_colors: Option<wgpu::TextureView>,
    /// None: the flat normal map stands in.
    normal: Option<wgpu::TextureView>,
    levels: Vec<(u32, u32)>,
}

/// The textures of a `TextureSet` as far as plans have sampled them.
pub struct SurfaceTextures {
    set: TextureSet,
    uploaded: HashMap<Surface, Uploaded>,
    /// (0.5, 0.5, 1): the normal of a surface without a normal map.
    flat_normal: Option<wgpu::TextureView>,
    samplers: HashMap<SamplerKey, wgpu::Sampler>,
    groups: HashMap<(Surface, SamplerKey, bool), wgpu::BindGroup>,
    mipmaps: Option<MipmapPass>,
}

/// The lit pass's group 1: the colour texture, the normal map and the sampler.
pub fn bind_group_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    use crate::passes::shared::{sampled_texture_entry, sampler_entry};
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("surface textures"),
        entries: &[sampled_texture_entry(0), sampled_texture_entry(1), sampler_entry(2)],
    })
}

/// A bind group of group 1's layout from these views and sampler.
pub fn bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    albedo: &wgpu::TextureView,
    normal: &wgpu::TextureView,
    sampler: &wgpu::Sampler,
) -> wgpu::BindGroup {
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("surface textures"),
        layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(albedo) },
            wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(normal) },
            wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(sampler) },
        ],
    })
}

/// Uploads `image` as level 0 of a texture with a full mip chain and makes the other levels on
/// the GPU; `format` sRGB for colours, linear for normal maps.
pub fn upload(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    mipmaps: &mut MipmapPass,
    label: &str,
    image: &TexelImage,
    format: wgpu::TextureFormat,
    normals: bool,
) -> wgpu::Texture {
    let size = wgpu::Extent3d { width: image.width, height: image.height, depth_or_array_layers: 1 };
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size,
        mip_level_count: mipmap::level_count(image.width, image.height),
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_DST
            | wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    queue.write_texture(
        texture.as_image_copy(),
        &image.rgba,
        wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * image.width), rows_per_image: None },
        size,
    );
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("mipmaps") });
    mipmaps.generate(device, &mut encoder, &texture, normals);
    queue.submit([encoder.finish()]);
    texture
}

/// A view of one mip level of `texture`: what panels show it with.
pub fn level_view(texture: &wgpu::Texture, level: u32) -> wgpu::TextureView {
    texture.create_view(&wgpu::TextureViewDescriptor {
        label: Some("one mip level"),
        base_mip_level: level,
        mip_level_count: Some(1),
        ..Default::default()
    })
}

/// A texture with these level sizes, each level filled with its false colour.
fn level_color_texture(device: &wgpu::Device, queue: &wgpu::Queue, levels: &[(u32, u32)]) -> wgpu::TextureView {
    let (width, height) = levels[0];
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("mip level colours"),
        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        mip_level_count: levels.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8UnormSrgb,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    for (level, &(w, h)) in levels.iter().enumerate() {
        let [r, g, b] = level_color(level as u32);
        let texels: Vec<u8> = std::iter::repeat_n([r, g, b, 255], (w * h) as usize).flatten().collect();
        queue.write_texture(
            wgpu::TexelCopyTextureInfo { mip_level: level as u32, ..texture.as_image_copy() },
            &texels,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * w), rows_per_image: None },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
    }
    texture.create_view(&Default::default())
}

impl SurfaceTextures {
    pub fn new(set: TextureSet) -> SurfaceTextures {
        SurfaceTextures {
            set,
            uploaded: HashMap::new(),
            flat_normal: None,
            samplers: HashMap::new(),
            groups: HashMap::new(),
            mipmaps: None,
        }
    }

    pub fn set(&self) -> &TextureSet {
        &self.set
    }

    /// Whether `surface` has a normal map in this set.
    pub fn has_normal_map(&self, surface: Surface) -> bool {
        self.set.get(surface).normal.is_some()
    }

    /// Uploads `surface`'s images unless they are there.
    pub fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, surface: Surface) {
        if self.uploaded.contains_key(&surface) {
            return;
        }
        let mipmaps = self.mipmaps.get_or_insert_with(|| MipmapPass::new(device));
        let images = self.set.get(surface);
        let name = format!("{surface:?}");
        let albedo = upload(device, queue, mipmaps, &name, &images.albedo, wgpu::TextureFormat::Rgba8UnormSrgb, false);
        let normal = images.normal.as_ref().map(|image| {
            upload(device, queue, mipmaps, &format!("{name} normals"), image, wgpu::TextureFormat::Rgba8Unorm, true)
        });
        let levels = (0..albedo.mip_level_count())
            .map(|level| ((albedo.width() >> level).max(1), (albedo.height() >> level).max(1)))
            .collect();
        let view = |t: &wgpu::Texture| t.create_view(&Default::default());
        let uploaded = Uploaded {
            albedo: view(&albedo),
            albedo_texture: albedo,
            level_colors: None,
            normal: normal.as_ref().map(view),
            levels,
        };
        self.uploaded.insert(surface, uploaded);
        if self.flat_normal.is_none() {
            let flat = TexelImage { width: 1, height: 1, rgba: vec![128, 128, 255, 255] };
            let texture = upload(device, queue, mipmaps, "flat normals", &flat, wgpu::TextureFormat::Rgba8Unorm, true);
            self.flat_normal = Some(view(&texture));
        }
    }

    /// The sizes of `surface`'s mip levels once uploaded: for panels and tests.
    pub fn levels(&self, surface: Surface) -> Option<&[(u32, u32)]> {
        self.uploaded.get(&surface).map(|u| u.levels.as_slice())
    }

    /// For each way a variant reads textures, one bind group (sampled with `key`) per shape of
    /// texture the surfaces it is drawn with have: a software rasteriser compiles a fragment
    /// shader again for each texture shape it meets (power of two or not, one level or many), so
    /// a variant's warm-up draws use each shape once. `normal_maps`: whether the frames read them.
    pub fn warm_up_groups(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layout: &wgpu::BindGroupLayout,
        key: SamplerKey,
        normal_maps: bool,
    ) -> Vec<(LitTexture, Vec<wgpu::BindGroup>)> {
        let shape = |u: &Uploaded| {
            let pot = |(w, h): (u32, u32)| (w.is_power_of_two(), h.is_power_of_two());
            (pot(u.levels[0]), u.normal.is_some())
        };
        let mut surfaces: Vec<Surface> = self.uploaded.keys().copied().collect();
        surfaces.sort();
        let mut kinds: Vec<(LitTexture, Vec<_>, Vec<wgpu::BindGroup>)> = Vec::new();
        for surface in surfaces {
            let texture = match (normal_maps, self.uploaded[&surface].normal.is_some()) {
                (true, true) => LitTexture::NormalMapped(surface.normal_space()),
                _ => LitTexture::Albedo,
            };
            let kind = shape(&self.uploaded[&surface]);
            let index = match kinds.iter().position(|(t, _, _)| *t == texture) {
                Some(index) => index,
                None => {
                    kinds.push((texture, Vec::new(), Vec::new()));
                    kinds.len() - 1
                }
            };
            if !kinds[index].1.contains(&kind) {
                let group = self.bind_group(device, queue, layout, surface, key, false).clone();
                kinds[index].1.push(kind);
                kinds[index].2.push(group);
            }
        }
        kinds.into_iter().map(|(texture, _, groups)| (texture, groups)).collect()
    }

    /// A view of each mip level of `surface`'s colour texture, once uploaded: what a panel
    /// shows the levels with.
    pub fn level_views(&self, surface: Surface) -> Option<Vec<wgpu::TextureView>> {
        let texture = &self.uploaded.get(&surface)?.albedo_texture;
        Some((0..texture.mip_level_count()).map(|level| level_view(texture, level)).collect())
    }

    /// How many surfaces are on the GPU.
    pub fn uploaded(&self) -> usize {
        self.uploaded.len()
    }

    /// The bind group of `surface` (prepared) sampled with `key`; with `level_view` its colour
    /// texture is replaced by one whose every mip level is a false colour (`level_color`).
    pub fn bind_group(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layout: &wgpu::BindGroupLayout,
        surface: Surface,
        key: SamplerKey,
        level_view: bool,
    ) -> &wgpu::BindGroup {
        let sampler = self.samplers.entry(key).or_insert_with(|| device.create_sampler(&key.descriptor()));
        let uploaded = self.uploaded.get_mut(&surface).expect("prepared before binding");
        if level_view && uploaded.level_colors.is_none() {
            uploaded.level_colors = Some(level_color_texture(device, queue, &uploaded.levels));
        }
        let albedo = if level_view { uploaded.level_colors.as_ref().expect("made above") } else { &uploaded.albedo };
        let flat = self.flat_normal.as_ref().expect("made with the first upload");
        self.groups
            .entry((surface, key, level_view))
            .or_insert_with(|| bind_group(device, layout, albedo, uploaded.normal.as_ref().unwrap_or(flat), sampler))
    }
}
