//! Texture images decode within limits: every colour type and odd size works, and a file that is
//! not an image, is cut short, or claims too much gets one error naming it, with nothing of the
//! claimed size allocated.

use image::{DynamicImage, ImageFormat};
use nvmc_scene::texture::{DEFAULT_TEXTURE_BUDGET, MAX_TEXTURE_SIDE, TexelImage, TextureError, decode, load};

fn encoded(image: &DynamicImage, format: ImageFormat) -> Vec<u8> {
    let mut bytes = std::io::Cursor::new(Vec::new());
    image.write_to(&mut bytes, format).expect("encodes");
    bytes.into_inner()
}

fn decoded(image: &DynamicImage, format: ImageFormat) -> Result<TexelImage, TextureError> {
    decode("test.png", &encoded(image, format), DEFAULT_TEXTURE_BUDGET)
}

#[test]
fn every_colour_type_and_odd_size_comes_back_as_rgba() {
    let rgba = DynamicImage::ImageRgba8(image::RgbaImage::from_fn(3, 5, |x, y| {
        image::Rgba([x as u8 * 80, y as u8 * 50, 7, 128])
    }));
    let got = decoded(&rgba, ImageFormat::Png).expect("rgba");
    assert_eq!((got.width, got.height), (3, 5));
    assert_eq!(got.rgba, rgba.to_rgba8().into_raw());

    let one = DynamicImage::ImageRgb8(image::RgbImage::from_pixel(1, 1, image::Rgb([10, 20, 30])));
    assert_eq!(decoded(&one, ImageFormat::Png).expect("1x1").rgba, vec![10, 20, 30, 255]);

    let tall =
        DynamicImage::ImageLuma8(image::GrayImage::from_fn(1, MAX_TEXTURE_SIDE, |_, y| image::Luma([(y % 251) as u8])));
    let got = decoded(&tall, ImageFormat::Png).expect("1x16384 greyscale");
    assert_eq!((got.width, got.height), (1, MAX_TEXTURE_SIDE));
    assert_eq!(&got.rgba[4 * 300..4 * 301], &[49, 49, 49, 255]);

    let grey_alpha = DynamicImage::ImageLumaA8(image::GrayAlphaImage::from_pixel(2, 3, image::LumaA([200, 40])));
    assert_eq!(&decoded(&grey_alpha, ImageFormat::Png).expect("grey and alpha").rgba[..4], &[200, 200, 200, 40]);

    let deep =
        DynamicImage::ImageRgba16(image::ImageBuffer::from_pixel(2, 2, image::Rgba([65535u16, 32896, 0, 65535])));
    assert_eq!(&decoded(&deep, ImageFormat::Png).expect("16-bit").rgba[..4], &[255, 128, 0, 255]);

    let photo = DynamicImage::ImageRgb8(image::RgbImage::from_pixel(9, 7, image::Rgb([200, 100, 50])));
    let got = decoded(&photo, ImageFormat::Jpeg).expect("jpeg");
    assert_eq!((got.width, got.height), (9, 7));
    let [r, g, b, a] = [got.rgba[0], got.rgba[1], got.rgba[2], got.rgba[3]];
    assert!(r.abs_diff(200) <= 4 && g.abs_diff(100) <= 4 && b.abs_diff(50) <= 4 && a == 255, "{r} {g} {b} {a}");
}

#[test]
fn what_is_not_a_png_or_jpeg_is_named_in_one_line() {
    let error = decode("grass.png", b"hello, I am not an image", DEFAULT_TEXTURE_BUDGET).expect_err("text");
    assert_eq!(error.field, "format");
    assert!(error.to_string().starts_with("grass.png: format: "), "{error}");
    let gif = b"GIF89a\x02\x00\x02\x00\x00\x00\x00;";
    let error = decode("a.gif", gif, DEFAULT_TEXTURE_BUDGET).expect_err("gif");
    assert_eq!(error.field, "format");
    assert!(error.message.contains("Gif"), "{error}");
    let error = decode("x", &[], DEFAULT_TEXTURE_BUDGET).expect_err("empty");
    assert!(!error.to_string().contains('\n'), "{error}");
}

#[test]
fn a_file_cut_short_is_refused() {
    let noise = DynamicImage::ImageRgb8(image::RgbImage::from_fn(64, 64, |x, y| {
        image::Rgb([(x * 7 + y * 13) as u8, (x * y) as u8, 3])
    }));
    for format in [ImageFormat::Png, ImageFormat::Jpeg] {
        let whole = encoded(&noise, format);
        for keep in [whole.len() / 2, 40, 8] {
            match decode("cut", &whole[..keep], DEFAULT_TEXTURE_BUDGET) {
                Err(error) => assert!(["data", "format"].contains(&error.field), "{format:?} at {keep}: {error}"),
                Ok(image) => panic!(
                    "{format:?} cut at {keep} of {} bytes decoded as {}x{}",
                    whole.len(),
                    image.width,
                    image.height
                ),
            }
        }
    }
}

/// The IEEE CRC-32 of PNG chunks.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &byte in bytes {
        crc ^= byte as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

/// A valid 1×1 PNG whose header claims `width × height`, its checksum mended.
fn png_claiming(width: u32, height: u32) -> Vec<u8> {
    let mut png = encoded(&DynamicImage::new_rgba8(1, 1), ImageFormat::Png);
    // Signature (8), IHDR length (4), "IHDR" (4), width, height.
    png[16..20].copy_from_slice(&width.to_be_bytes());
    png[20..24].copy_from_slice(&height.to_be_bytes());
    let crc = crc32(&png[12..29]);
    png[29..33].copy_from_slice(&crc.to_be_bytes());
    png
}

#[test]
fn a_header_that_claims_too_much_is_refused_before_decoding() {
    let wide =
        decode("wide.png", &png_claiming(MAX_TEXTURE_SIDE + 1, 1), DEFAULT_TEXTURE_BUDGET).expect_err("too wide");
    assert!(["size", "data"].contains(&wide.field), "{wide}");
    // Within the side limit but 1 GiB of texels: over the budget, refused from the header alone.
    let huge = decode("huge.png", &png_claiming(MAX_TEXTURE_SIDE, MAX_TEXTURE_SIDE), DEFAULT_TEXTURE_BUDGET)
        .expect_err("huge");
    assert_eq!(huge.field, "size", "{huge}");
    assert!(huge.to_string().contains("16384x16384"), "{huge}");
    // A small budget refuses a real image that fits the side limit.
    let real = encoded(&DynamicImage::new_rgb8(512, 512), ImageFormat::Png);
    assert_eq!(decode("big.png", &real, 1 << 20).expect_err("budget").field, "size");
    assert!(decode("big.png", &real, 4 << 20).is_ok());
}

#[test]
fn loading_names_the_file_and_bounds_its_size() {
    let folder = std::env::temp_dir().join(format!("nvmc-textures-{}", std::process::id()));
    std::fs::create_dir_all(&folder).expect("temp folder");
    let path = folder.join("street4.png");
    std::fs::write(&path, encoded(&DynamicImage::new_rgb8(4, 2), ImageFormat::Png)).expect("written");
    assert_eq!(load(&path, DEFAULT_TEXTURE_BUDGET).expect("loads").rgba.len(), 4 * 2 * 4);
    let error = load(&path, 16).expect_err("file over the budget");
    assert_eq!(error.field, "file");
    let missing = load(&folder.join("facade9.jpg"), DEFAULT_TEXTURE_BUDGET).expect_err("missing");
    assert!(missing.to_string().contains("facade9.jpg: file: "), "{missing}");
    std::fs::remove_dir_all(&folder).ok();
}

fn temp_folder(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("nvmc-book-textures-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// An image whose top row is red and the rest blue.
fn red_top(width: u32, height: u32) -> DynamicImage {
    DynamicImage::ImageRgb8(image::RgbImage::from_fn(width, height, |_, y| {
        if y == 0 { image::Rgb([255, 0, 0]) } else { image::Rgb([0, 0, 255]) }
    }))
}

/// The book's folder is read by its file names; what is missing falls back to ours, with one
/// note naming it; images are flipped so that v = 0 is their bottom row (book §7.1).
#[test]
fn the_book_folder_is_read_by_name_and_falls_back_to_ours() {
    use nvmc_scene::surface::{Surface, TextureSet};
    let dir = temp_folder("partial");
    std::fs::write(dir.join("street4.png"), encoded(&red_top(4, 3), ImageFormat::Png)).unwrap();
    std::fs::write(dir.join("facade2.jpg"), encoded(&red_top(8, 8), ImageFormat::Jpeg)).unwrap();
    let (set, note) = TextureSet::from_book_folder(&dir, DEFAULT_TEXTURE_BUDGET).expect("a usable folder");
    let ours = TextureSet::ours();
    let road = set.get(Surface::Road);
    assert_eq!((road.albedo.width, road.albedo.height), (4, 3));
    // Flipped: the image's top row is the texture's last.
    assert_eq!(&road.albedo.rgba[..4], &[0, 0, 255, 255]);
    assert_eq!(&road.albedo.rgba[4 * 4 * 2..4 * 4 * 2 + 4], &[255, 0, 0, 255]);
    assert_eq!(road.normal, None, "the book's road without its normal map has none, not ours");
    assert!(set.get(Surface::Facade(1)).source.ends_with("facade2.jpg"));
    for fallback in [Surface::Grass, Surface::Facade(0), Surface::Facade(2), Surface::Roof, Surface::Bark] {
        assert_eq!(set.get(fallback), ours.get(fallback), "{fallback:?} keeps ours");
    }
    let note = note.expect("a note for what is missing");
    assert!(!note.contains('\n'), "{note}");
    for name in
        ["grass_tile_003_col.png", "facade1.jpg", "facade3.jpg", "concreteplane2k.jpg", "asphalt_normal_map.jpg"]
    {
        assert!(note.contains(name), "{note} names {name}");
    }
    assert!(!note.contains("street4.png"), "{note}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A hostile image in the folder is an error naming it, not a fallback; so are a folder that
/// is not there and a link that leads out of the folder.
#[test]
fn a_bad_image_in_the_book_folder_is_an_error_naming_it() {
    use nvmc_scene::surface::TextureSet;
    let dir = temp_folder("hostile");
    std::fs::write(dir.join("grass_tile_003_col.png"), b"not a png at all").unwrap();
    let error = TextureSet::from_book_folder(&dir, DEFAULT_TEXTURE_BUDGET).expect_err("a hostile image");
    assert!(error.file.ends_with("grass_tile_003_col.png") && error.field == "format", "{error}");
    std::fs::remove_file(dir.join("grass_tile_003_col.png")).unwrap();

    let outside = temp_folder("outside");
    std::fs::write(outside.join("secret.png"), encoded(&red_top(2, 2), ImageFormat::Png)).unwrap();
    std::os::unix::fs::symlink(outside.join("secret.png"), dir.join("street4.png")).unwrap();
    let error = TextureSet::from_book_folder(&dir, DEFAULT_TEXTURE_BUDGET).expect_err("a link out");
    assert!(error.file.ends_with("street4.png") && error.message.contains("leaves"), "{error}");

    let error = TextureSet::from_book_folder(&dir.join("nothing here"), DEFAULT_TEXTURE_BUDGET).expect_err("missing");
    assert_eq!(error.field, "folder", "{error}");
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&outside).unwrap();
}

/// Ours cover every surface, decode, and the normal maps are where the relief shows.
#[test]
fn our_textures_cover_every_surface() {
    use nvmc_scene::surface::{Surface, TextureSet};
    let set = TextureSet::ours();
    for surface in Surface::all() {
        let images = set.get(surface);
        assert!(images.albedo.width >= 128 && images.albedo.height >= 128, "{surface:?}");
        assert_eq!(images.normal.is_some(), matches!(surface, Surface::Road | Surface::Facade(_)), "{surface:?}");
    }
}
