//! An offscreen colour target and its read-back to tightly packed RGBA8 rows.

use crate::gpu::{Gpu, GpuError};
use crate::plan::FramePlan;
use crate::renderer::Renderer;

/// The format of offscreen frames: 8-bit display (sRGB-encoded) values, what a PNG stores. See
/// `renderer` for why the target is not an `…Srgb` format.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// A rendered frame on the CPU: `width * height * 4` bytes, rows top to bottom.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

/// A buffer that a texture is copied into and read back from, rows padded to 256 bytes.
pub struct Readback {
    buffer: wgpu::Buffer,
    padded_row: u32,
    width: u32,
    height: u32,
}

impl Readback {
    pub fn new(gpu: &Gpu, texture: &wgpu::Texture) -> Readback {
        let (width, height) = (texture.width(), texture.height());
        let padded_row = (width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: padded_row as u64 * height as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Readback { buffer, padded_row, width, height }
    }

    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, texture: &wgpu::Texture) {
        encoder.copy_texture_to_buffer(
            texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &self.buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d { width: self.width, height: self.height, depth_or_array_layers: 1 },
        );
    }

    /// Waits for the copy and returns RGBA8 rows; BGRA surfaces are swizzled.
    pub fn read(&self, gpu: &Gpu, format: wgpu::TextureFormat) -> Result<Image, GpuError> {
        let mut rgba = gpu.read_buffer(&self.buffer, |mapped| {
            let mut rgba = Vec::with_capacity((self.width * self.height * 4) as usize);
            for row in mapped.chunks_exact(self.padded_row as usize) {
                rgba.extend_from_slice(&row[..(self.width * 4) as usize]);
            }
            rgba
        })?;
        let bgra = matches!(format, wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb);
        if bgra {
            rgba.chunks_exact_mut(4).for_each(|p| p.swap(0, 2));
        }
        Ok(Image { width: self.width, height: self.height, rgba })
    }
}

pub struct OffscreenTarget {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    readback: Readback,
}

impl OffscreenTarget {
    pub fn new(gpu: &Gpu, width: u32, height: u32) -> OffscreenTarget {
        let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("offscreen colour"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        let readback = Readback::new(gpu, &texture);
        OffscreenTarget { texture, view, readback }
    }

    pub fn view(&self) -> &wgpu::TextureView {
        &self.view
    }

    /// Reads back what the target holds (the last frame drawn into `view`).
    pub fn read(&self, gpu: &Gpu) -> Result<Image, GpuError> {
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        self.readback.record(&mut encoder, &self.texture);
        gpu.queue.submit([encoder.finish()]);
        gpu.check_errors()?;
        self.readback.read(gpu, FORMAT)
    }

    /// Renders `plan` into this target and reads the picture back.
    pub fn render(&self, gpu: &Gpu, renderer: &mut Renderer, plan: &FramePlan) -> Result<Image, GpuError> {
        let frame = renderer.encode(gpu, plan, Some(&self.view), None);
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        self.readback.record(&mut encoder, &self.texture);
        gpu.queue.submit(frame.into_iter().chain([encoder.finish()]));
        renderer.check_errors(gpu)?;
        self.readback.read(gpu, FORMAT)
    }
}
