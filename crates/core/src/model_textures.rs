//! A glTF model's material maps on the GPU (glTF 2.0 §3.8–3.9): each image uploaded once per
//! format it is read in (sRGB for base colour and emissive, linear for metallic-roughness,
//! linear and renormalised per level for normal maps), with a full mip chain made on the GPU;
//! each map's sampler from the file's wrap and filters, the frame's filtering where the file
//! names none; and one bind group per material.

use std::collections::HashMap;
use std::sync::Arc;

use nvmc_scene::model::{DEFAULT_SAMPLER, MapImage, MaterialMaps, SamplerInfo, TexelFilter, Wrap};
use nvmc_scene::texture::TexelImage;

use crate::passes::mipmap::MipmapPass;
use crate::plan::MeshHandle;
use crate::settings::{Filter, Texturing};
use crate::surface_textures::upload;

/// How a map's texels are read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Reading {
    /// Base colour and emissive: sRGB, decoded to linear by the format.
    Color,
    /// Metallic-roughness: linear data.
    Data,
    /// Normal maps: linear, renormalised per mip level.
    Normals,
}

impl Reading {
    fn name(self) -> &'static str {
        match self {
            Reading::Color => "colour",
            Reading::Data => "data",
            Reading::Normals => "normals",
        }
    }

    fn format(self) -> wgpu::TextureFormat {
        match self {
            Reading::Color => wgpu::TextureFormat::Rgba8UnormSrgb,
            Reading::Data | Reading::Normals => wgpu::TextureFormat::Rgba8Unorm,
        }
    }
}

/// lit.wgsl's `MAP_*` bits of `Object.surface.z`, by name: which maps read the second uv set,
/// and whether roughness and metalness come from a map.
pub const MAP_BITS: [(&str, u32); 5] = [
    ("BASE_COLOR_SET", 1),
    ("METALLIC_ROUGHNESS_SET", 2),
    ("NORMAL_SET", 4),
    ("EMISSIVE_SET", 8),
    ("METALLIC_ROUGHNESS_FROM_MAP", 16),
];

/// The `MAP_BITS` of `maps`.
pub fn map_bits(maps: &MaterialMaps) -> u32 {
    let second = |map: &Option<MapImage>, bit: usize| match map {
        Some(m) if m.tex_coord == 1 => MAP_BITS[bit].1,
        _ => 0,
    };
    let from_map = if maps.metallic_roughness.is_some() { MAP_BITS[4].1 } else { 0 };
    second(&maps.base_color, 0)
        | second(&maps.metallic_roughness, 1)
        | second(&maps.normal, 2)
        | second(&maps.emissive, 3)
        | from_map
}

/// A map's sampler by what it is made from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MapSamplerKey {
    pub wrap: [Wrap; 2],
    pub magnify: TexelFilter,
    pub minify: TexelFilter,
    /// None: the base level only (the file asks for no mipmaps).
    pub between_levels: Option<TexelFilter>,
    pub anisotropy: u16,
}

impl MapSamplerKey {
    /// The file's sampler, with the frame's filtering where the file names none. wgpu allows
    /// anisotropy only when every filter is linear.
    pub fn of(info: &SamplerInfo, texturing: &Texturing) -> MapSamplerKey {
        let linear = |on: bool| if on { TexelFilter::Linear } else { TexelFilter::Nearest };
        let frame_texels = linear(texturing.filter != Filter::Nearest);
        let frame_levels = linear(texturing.filter == Filter::Trilinear);
        let minify = info.minify.unwrap_or(frame_texels);
        // A file that names a minifying filter without mipmaps wants the base level alone.
        let between_levels = match info.minify {
            Some(_) => info.between_levels,
            None => Some(frame_levels),
        };
        let magnify = info.magnify.unwrap_or(frame_texels);
        let all_linear = [Some(magnify), Some(minify), between_levels].iter().all(|f| *f == Some(TexelFilter::Linear));
        let anisotropy = if all_linear { texturing.anisotropy.clamp(1, 16) } else { 1 };
        MapSamplerKey { wrap: info.wrap, magnify, minify, between_levels, anisotropy }
    }

    pub fn descriptor(self) -> wgpu::SamplerDescriptor<'static> {
        let address = |wrap| match wrap {
            Wrap::Repeat => wgpu::AddressMode::Repeat,
            Wrap::ClampToEdge => wgpu::AddressMode::ClampToEdge,
            Wrap::MirroredRepeat => wgpu::AddressMode::MirrorRepeat,
        };
        let texels = |f| match f {
            TexelFilter::Nearest => wgpu::FilterMode::Nearest,
            TexelFilter::Linear => wgpu::FilterMode::Linear,
        };
        let levels = match self.between_levels {
            Some(TexelFilter::Linear) => wgpu::MipmapFilterMode::Linear,
            _ => wgpu::MipmapFilterMode::Nearest,
        };
        wgpu::SamplerDescriptor {
            label: Some("model map"),
            address_mode_u: address(self.wrap[0]),
            address_mode_v: address(self.wrap[1]),
            mag_filter: texels(self.magnify),
            min_filter: texels(self.minify),
            mipmap_filter: levels,
            lod_max_clamp: if self.between_levels.is_some() { 32.0 } else { 0.0 },
            anisotropy_clamp: self.anisotropy,
            ..Default::default()
        }
    }
}

/// lit.wgsl's group 1 for model draws: four maps (base colour, metallic-roughness, normal,
/// emissive), then their four samplers. Its bindings follow the surfaces' (0–2), so that one
/// module holds both.
pub fn bind_group_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    use crate::passes::shared::{sampled_texture_entry, sampler_entry};
    let entries: Vec<_> = (3..7).map(sampled_texture_entry).chain((7..11).map(sampler_entry)).collect();
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("model maps"), entries: &entries })
}

/// A bind group of the model layout: `maps` views in binding order, then their samplers.
pub fn bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    views: [&wgpu::TextureView; 4],
    samplers: [&wgpu::Sampler; 4],
) -> wgpu::BindGroup {
    let views = views.into_iter().enumerate().map(|(i, view)| wgpu::BindGroupEntry {
        binding: 3 + i as u32,
        resource: wgpu::BindingResource::TextureView(view),
    });
    let samplers = samplers.into_iter().enumerate().map(|(i, sampler)| wgpu::BindGroupEntry {
        binding: 7 + i as u32,
        resource: wgpu::BindingResource::Sampler(sampler),
    });
    let entries: Vec<_> = views.chain(samplers).collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("model maps"), layout, entries: &entries })
}

struct Uploaded {
    /// Kept so that the allocation, and so the key, stays this image's.
    _image: Arc<TexelImage>,
    /// The first material and map that read it, for panels.
    label: String,
    texture: wgpu::Texture,
    view: wgpu::TextureView,
}

/// A view of each mip level of a texture, with the level's size.
pub type LevelViews = Vec<(wgpu::TextureView, (u32, u32))>;

/// The maps of the model materials that plans have drawn.
#[derive(Default)]
pub struct ModelTextures {
    /// By image (its shared allocation, kept alive here so the address stays its own) and how
    /// it is read.
    uploaded: HashMap<(usize, Reading), Uploaded>,
    /// What a map the material lacks reads: a white texel, sRGB and linear, and the flat normal.
    defaults: Option<[wgpu::TextureView; 3]>,
    samplers: HashMap<MapSamplerKey, wgpu::Sampler>,
    groups: HashMap<(MeshHandle, [MapSamplerKey; 4]), wgpu::BindGroup>,
    mipmaps: Option<MipmapPass>,
}

impl ModelTextures {
    /// How many images are on the GPU (one per image and way it is read).
    pub fn uploaded(&self) -> usize {
        self.uploaded.len()
    }

    /// The uploaded maps' labels, sorted.
    pub fn labels(&self) -> Vec<String> {
        let mut labels: Vec<String> = self.uploaded.values().map(|u| u.label.clone()).collect();
        labels.sort();
        labels
    }

    /// Each uploaded map by label, with a view of each of its mip levels and their sizes: what a
    /// panel shows the levels with.
    pub fn level_views(&self) -> Vec<(String, LevelViews)> {
        let mut maps: Vec<_> = self
            .uploaded
            .values()
            .map(|u| {
                let size = |level: u32| ((u.texture.width() >> level).max(1), (u.texture.height() >> level).max(1));
                let levels = (0..u.texture.mip_level_count())
                    .map(|level| (crate::surface_textures::level_view(&u.texture, level), size(level)))
                    .collect();
                (u.label.clone(), levels)
            })
            .collect();
        maps.sort_by(|a, b| a.0.cmp(&b.0));
        maps
    }

    /// The bind group of `handle`'s `maps` under `texturing`'s filtering, uploading what it reads.
    pub fn bind_group(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layout: &wgpu::BindGroupLayout,
        handle: MeshHandle,
        maps: &MaterialMaps,
        texturing: &Texturing,
    ) -> &wgpu::BindGroup {
        let slots = [
            (&maps.base_color, Reading::Color, "base colour"),
            (&maps.metallic_roughness, Reading::Data, "metallic-roughness"),
            (&maps.normal, Reading::Normals, "normal"),
            (&maps.emissive, Reading::Color, "emissive"),
        ];
        let keys = slots
            .map(|(map, _, _)| MapSamplerKey::of(map.as_ref().map_or(&DEFAULT_SAMPLER, |m| &m.sampler), texturing));
        if !self.groups.contains_key(&(handle, keys)) {
            let mipmaps = self.mipmaps.get_or_insert_with(|| MipmapPass::new(device));
            let defaults = self.defaults.get_or_insert_with(|| {
                let mut texel = |label, rgba: [u8; 4], reading: Reading| {
                    let image = TexelImage { width: 1, height: 1, rgba: rgba.to_vec() };
                    let texture =
                        upload(device, queue, mipmaps, label, &image, reading.format(), reading == Reading::Normals);
                    texture.create_view(&Default::default())
                };
                [
                    texel("white", [255; 4], Reading::Color),
                    texel("white data", [255; 4], Reading::Data),
                    texel("flat normals", [128, 128, 255, 255], Reading::Normals),
                ]
            });
            let mut views = Vec::with_capacity(4);
            for (map, reading, kind) in slots {
                let view = match map {
                    Some(map) => {
                        let key = (Arc::as_ptr(&map.image) as usize, reading);
                        let entry = self.uploaded.entry(key).or_insert_with(|| {
                            let label = format!("{}: {kind} map ({})", maps.material, reading.name());
                            let normals = reading == Reading::Normals;
                            let texture = upload(device, queue, mipmaps, &label, &map.image, reading.format(), normals);
                            let view = texture.create_view(&Default::default());
                            Uploaded { _image: map.image.clone(), label, texture, view }
                        });
                        entry.view.clone()
                    }
                    None => match reading {
                        Reading::Color => defaults[0].clone(),
                        Reading::Data => defaults[1].clone(),
                        Reading::Normals => defaults[2].clone(),
                    },
                };
                views.push(view);
            }
            for key in keys {
                self.samplers.entry(key).or_insert_with(|| device.create_sampler(&key.descriptor()));
            }
            let samplers = keys.map(|key| &self.samplers[&key]);
            let group = bind_group(device, layout, [&views[0], &views[1], &views[2], &views[3]], samplers);
            self.groups.insert((handle, keys), group);
        }
        &self.groups[&(handle, keys)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A map's sampler: the file's wrap and filters where it names them, the frame's filtering
    /// and anisotropy where it does not; a file naming a minifying filter without mipmaps reads
    /// the base level alone; anisotropy only where every filter is linear.
    #[test]
    fn map_samplers_take_the_files_choices_and_the_frames_elsewhere() {
        let frame = Texturing { filter: Filter::Trilinear, anisotropy: 8, ..Texturing::default() };
        let unnamed = MapSamplerKey::of(&DEFAULT_SAMPLER, &frame);
        let linear = TexelFilter::Linear;
        assert_eq!((unnamed.magnify, unnamed.minify, unnamed.between_levels), (linear, linear, Some(linear)));
        assert_eq!((unnamed.wrap, unnamed.anisotropy), ([Wrap::Repeat; 2], 8));
        assert_eq!(unnamed.descriptor().lod_max_clamp, 32.0);

        let nearest_frame = Texturing { filter: Filter::Nearest, ..frame };
        let near = MapSamplerKey::of(&DEFAULT_SAMPLER, &nearest_frame);
        assert_eq!(
            (near.minify, near.between_levels, near.anisotropy),
            (TexelFilter::Nearest, Some(TexelFilter::Nearest), 1)
        );

        let no_mipmaps = SamplerInfo {
            wrap: [Wrap::ClampToEdge, Wrap::MirroredRepeat],
            magnify: Some(TexelFilter::Nearest),
            minify: Some(TexelFilter::Linear),
            between_levels: None,
        };
        let file = MapSamplerKey::of(&no_mipmaps, &frame);
        assert_eq!(
            (file.magnify, file.minify, file.between_levels, file.anisotropy),
            (TexelFilter::Nearest, linear, None, 1)
        );
        let descriptor = file.descriptor();
        assert_eq!(descriptor.lod_max_clamp, 0.0, "the base level alone");
        assert_eq!(
            (descriptor.address_mode_u, descriptor.address_mode_v),
            (wgpu::AddressMode::ClampToEdge, wgpu::AddressMode::MirrorRepeat)
        );
    }
}
