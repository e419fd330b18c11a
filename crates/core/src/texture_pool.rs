//! Textures that live across frames, handed out by descriptor: a plan names what it needs, the
//! pool reuses a texture with the same resolved descriptor, makes the missing ones and frees
//! those no plan names any more. A resize changes only frame-sized descriptors, so only those
//! are made again.

use crate::plan::TextureDesc;

/// A texture descriptor with its size resolved for one frame size.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PoolKey {
    pub width: u32,
    pub height: u32,
    pub format: wgpu::TextureFormat,
    pub mip_levels: u32,
    pub layers: u32,
    pub array: bool,
    pub samples: u32,
    pub usage: wgpu::TextureUsages,
}

impl PoolKey {
    pub fn new(desc: &TextureDesc, frame: (u32, u32)) -> PoolKey {
        let (width, height) = desc.extent(frame);
        PoolKey {
            width,
            height,
            format: desc.format,
            mip_levels: desc.mip_levels,
            layers: desc.layers,
            array: desc.array,
            samples: desc.samples,
            usage: desc.usage,
        }
    }
}

/// Generic over what a texture is, so the reuse rules are tested without a GPU.
pub struct TexturePool<T> {
    entries: Vec<(PoolKey, T)>,
    made: usize,
}

impl<T> Default for TexturePool<T> {
    fn default() -> Self {
        TexturePool { entries: Vec::new(), made: 0 }
    }
}

impl<T> TexturePool<T> {
    /// Hands out one texture per key, in order: kept ones where a texture with the same key
    /// exists, new ones made by `make` (given the key's index) where none is left; every
    /// texture not handed out is freed.
    pub fn assign(&mut self, keys: &[PoolKey], mut make: impl FnMut(usize, &PoolKey) -> T) -> Vec<&T> {
        let mut old: Vec<Option<(PoolKey, T)>> = std::mem::take(&mut self.entries).into_iter().map(Some).collect();
        for (index, key) in keys.iter().enumerate() {
            let reused = old.iter_mut().find(|e| e.as_ref().is_some_and(|(k, _)| k == key)).and_then(Option::take);
            let entry = reused.unwrap_or_else(|| {
                self.made += 1;
                (*key, make(index, key))
            });
            self.entries.push(entry);
        }
        self.entries.iter().map(|(_, texture)| texture).collect()
    }

    /// Textures made since the pool was created.
    pub fn made(&self) -> usize {
        self.made
    }

    /// Textures alive now.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::TextureSize;

    fn desc(size: TextureSize) -> TextureDesc {
        TextureDesc {
            size,
            format: wgpu::TextureFormat::Depth32Float,
            mip_levels: 1,
            layers: 1,
            array: false,
            samples: 1,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        }
    }

    #[test]
    fn a_resize_remakes_only_frame_sized_textures() {
        let mut pool = TexturePool::default();
        let frame_sized = desc(TextureSize::Frame);
        let shadow = desc(TextureSize::Fixed { width: 2048, height: 2048 });
        let mut serial = 0;
        let mut make = |_: usize, _: &PoolKey| {
            serial += 1;
            serial
        };
        let keys = |frame| [PoolKey::new(&frame_sized, frame), PoolKey::new(&shadow, frame)];
        assert_eq!(pool.assign(&keys((1280, 720)), &mut make), vec![&1, &2]);
        assert_eq!(pool.assign(&keys((1280, 720)), &mut make), vec![&1, &2], "the same plan reuses both");
        assert_eq!(pool.assign(&keys((640, 360)), &mut make), vec![&3, &2], "the fixed-size one is kept");
        assert_eq!((pool.made(), pool.len()), (3, 2), "the old frame-sized texture is freed");
    }

    #[test]
    fn two_textures_with_one_descriptor_are_two_textures() {
        let mut pool = TexturePool::default();
        let key = PoolKey::new(&desc(TextureSize::Frame), (64, 64));
        let mut serial = 0;
        let mut make = |_: usize, _: &PoolKey| {
            serial += 1;
            serial
        };
        assert_eq!(pool.assign(&[key, key], &mut make), vec![&1, &2]);
        assert_eq!(pool.assign(&[key], &mut make), vec![&1]);
        assert_eq!(pool.len(), 1, "a texture no plan names is freed");
        assert!(pool.assign(&[], &mut make).is_empty());
        assert!(pool.is_empty());
    }
}
