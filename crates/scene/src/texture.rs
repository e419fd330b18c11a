//! Texture images (book §7.1–7.2) decoded from PNG and JPEG within limits: a file's header is
//! read first, and a size it claims beyond `MAX_TEXTURE_SIDE` texels a side or beyond the memory
//! budget is refused before anything of that size is allocated. Every image comes back as 8-bit
//! RGBA, whatever its colour type (greyscale, with alpha, 16 bits a channel).

use std::io::Cursor;
use std::path::Path;

use image::{ImageDecoder, ImageFormat, ImageReader, Limits};

/// The most texels a side: what wgpu guarantees for a 2D texture on every adapter it supports.
pub const MAX_TEXTURE_SIDE: u32 = 16384;
/// The memory one image may take while it is decoded, by default: an 8192² RGBA image, decoded
/// and converted.
pub const DEFAULT_TEXTURE_BUDGET: u64 = 512 << 20;

/// A decoded image: `width × height` texels of 8-bit RGBA, rows from the top.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TexelImage {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

impl TexelImage {
    /// The same image upside down: the book's UV origin is the bottom-left corner (§7.1), and
    /// its client flips rows on upload.
    pub fn flipped_vertically(mut self) -> TexelImage {
        let row = 4 * self.width as usize;
        let rows: Vec<u8> = self.rgba.chunks_exact(row).rev().flatten().copied().collect();
        self.rgba = rows;
        self
    }

    /// The mean colour of an sRGB image in linear light: what it looks like from far enough
    /// away that it is one texel (its last mip level); black for an empty image.
    pub fn mean_linear_rgb(&self) -> [f32; 3] {
        let mut sums = [0.0f64; 3];
        // sRGB decoding per byte value, once.
        let linear: Vec<f64> =
            (0..=255u8).map(|b| f64::from(crate::material::srgb_to_linear(f32::from(b) / 255.0))).collect();
        for texel in self.rgba.chunks_exact(4) {
            for (sum, &byte) in sums.iter_mut().zip(texel) {
                *sum += linear[byte as usize];
            }
        }
        let count = (self.rgba.len() / 4).max(1) as f64;
        sums.map(|sum| (sum / count) as f32)
    }
}

/// Why an image was refused: `"{file}: {field}: {message}"`, where field is `file`, `format`,
/// `size` or `data`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{file}: {field}: {message}")]
pub struct TextureError {
    pub file: String,
    pub field: &'static str,
    pub message: String,
}

/// Reads and decodes the image at `path` within `budget` bytes.
pub fn load(path: &Path, budget: u64) -> Result<TexelImage, TextureError> {
    let file = path.display().to_string();
    let error = |field, message: String| TextureError { file: file.clone(), field, message };
    // The file is read whole, so it must fit the budget too.
    let length = std::fs::metadata(path).map_err(|e| error("file", e.to_string()))?.len();
    if length > budget {
        return Err(error("file", format!("{length} bytes, more than the budget of {budget}")));
    }
    let bytes = std::fs::read(path).map_err(|e| error("file", e.to_string()))?;
    decode(&file, &bytes, budget)
}

/// Decodes `bytes` (a PNG or JPEG image named `file` in errors) within `budget` bytes.
pub fn decode(file: &str, bytes: &[u8], budget: u64) -> Result<TexelImage, TextureError> {
    let error = |field, message: String| TextureError { file: file.to_owned(), field, message };
    let reader =
        ImageReader::new(Cursor::new(bytes)).with_guessed_format().map_err(|e| error("data", e.to_string()))?;
    match reader.format() {
        Some(ImageFormat::Png | ImageFormat::Jpeg) => {}
        Some(other) => return Err(error("format", format!("a {other:?} image; textures are PNG or JPEG"))),
        None => return Err(error("format", "not a PNG or JPEG image".into())),
    }
    // zune-jpeg decodes a cut-short scan as grey rather than failing: the scan must end with the
    // end-of-image marker (0xFFD9; scan data escapes 0xFF, so neither marker occurs inside it).
    if reader.format() == Some(ImageFormat::Jpeg) {
        let last_scan = bytes.windows(2).rposition(|w| w == [0xFF, 0xDA]);
        let ended = last_scan.is_some_and(|start| bytes[start..].windows(2).any(|w| w == [0xFF, 0xD9]));
        if !ended {
            return Err(error("data", "cut short: no end-of-image marker after the last scan".into()));
        }
    }
    let mut reader = reader;
    let mut limits = Limits::default();
    limits.max_image_width = Some(MAX_TEXTURE_SIDE);
    limits.max_image_height = Some(MAX_TEXTURE_SIDE);
    limits.max_alloc = Some(budget);
    reader.limits(limits);
    // Reads the header only.
    let decoder = reader.into_decoder().map_err(|e| error("data", e.to_string()))?;
    let (width, height) = decoder.dimensions();
    if width == 0 || height == 0 || width > MAX_TEXTURE_SIDE || height > MAX_TEXTURE_SIDE {
        return Err(error("size", format!("{width}x{height} texels; 1 to {MAX_TEXTURE_SIDE} a side")));
    }
    // The decoded texels, and the RGBA copy they are converted into.
    let needed = decoder.total_bytes().saturating_add(4 * width as u64 * height as u64);
    if needed > budget {
        let mib = |bytes: u64| bytes as f64 / (1 << 20) as f64;
        let message = format!(
            "{width}x{height} needs {:.0} MiB to decode, over the budget of {:.0} MiB",
            mib(needed),
            mib(budget)
        );
        return Err(error("size", message));
    }
    let image = image::DynamicImage::from_decoder(decoder).map_err(|e| error("data", e.to_string()))?;
    Ok(TexelImage { width, height, rgba: image.into_rgba8().into_raw() })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Averaged in linear light: black and white make 0.5, not sRGB's mid-grey 0.5 (0.21 linear).
    #[test]
    fn the_mean_colour_is_taken_in_linear_light() {
        let image = TexelImage { width: 2, height: 1, rgba: vec![0, 0, 0, 255, 255, 255, 255, 255] };
        for c in image.mean_linear_rgb() {
            assert!((c - 0.5).abs() < 1e-6, "{c}");
        }
        let grey = TexelImage { width: 1, height: 1, rgba: vec![128, 128, 128, 255] };
        assert!((grey.mean_linear_rgb()[0] - 0.2158).abs() < 1e-3);
        assert_eq!(TexelImage { width: 0, height: 0, rgba: vec![] }.mean_linear_rgb(), [0.0; 3]);
    }
}
