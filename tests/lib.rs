//! Helpers for the cross-crate tests: golden images compared with FLIP, and the shared folder.
//!
//! Regenerate every reference image with
//! `NVMC_UPDATE_GOLDEN=1 cargo test --release -p nvmc-tests --test golden`; on a failed
//! comparison the actual and difference images are written to `target/golden/`.

use std::path::{Path, PathBuf};

use nvmc_core::offscreen::Image;
use nvmc_scene::world::{self, CarChoice, Drawable};

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("tests/ is inside the workspace").to_path_buf()
}

/// Our default glTF car, as `nvmc render` draws it without `--car`.
pub fn default_car() -> Vec<Drawable> {
    world::car_choice_drawables(&CarChoice::Default).expect("the built-in car loads")
}

/// The book's race files beside the checkout, or `None` (with a printed note) where this clone
/// lives outside the workplace that provides `../shared`.
pub fn book_races_dir() -> Option<PathBuf> {
    let dir = workspace_root().join("../shared/nvmc-book");
    if dir.is_dir() {
        Some(dir)
    } else {
        println!("note: {} is absent; skipping the book's race files", dir.display());
        None
    }
}

/// How close an image must be to its reference.
#[derive(Clone, Copy, Debug)]
pub struct Tolerance {
    /// Largest allowed mean FLIP error over the image.
    pub mean: f32,
    /// Largest allowed share of pixels with a FLIP error above 0.5 (clearly visible).
    pub visible_share: f32,
}

/// FLIP statistics of an image against its reference.
#[derive(Clone, Copy, Debug)]
pub struct FlipStats {
    pub mean: f32,
    pub max: f32,
    pub visible_share: f32,
}

fn rgb(image: &Image) -> Vec<u8> {
    image.rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect()
}

/// Compares two images of the same size with NVIDIA FLIP; also returns the error map as RGB.
pub fn flip(reference: &Image, test: &Image) -> (FlipStats, Vec<u8>) {
    assert_eq!((reference.width, reference.height), (test.width, test.height), "image sizes differ");
    let a = nv_flip::FlipImageRgb8::with_data(reference.width, reference.height, &rgb(reference));
    let b = nv_flip::FlipImageRgb8::with_data(test.width, test.height, &rgb(test));
    let error = nv_flip::flip(a, b, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let values = error.to_vec();
    let pool = nv_flip::FlipPool::from_image(&error);
    let visible = values.iter().filter(|v| **v > 0.5).count() as f32 / values.len().max(1) as f32;
    let stats = FlipStats { mean: pool.mean(), max: pool.max_value(), visible_share: visible };
    (stats, error.apply_color_lut(&nv_flip::magma_lut()).to_vec())
}

pub fn save_png(path: &Path, image: &Image) {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).expect("create the output folder");
    }
    image::save_buffer(path, &image.rgba, image.width, image.height, image::ExtendedColorType::Rgba8)
        .unwrap_or_else(|e| panic!("write {}: {e}", path.display()));
}

pub fn load_png(path: &Path) -> Option<Image> {
    let decoded = image::open(path).ok()?.to_rgba8();
    Some(Image { width: decoded.width(), height: decoded.height(), rgba: decoded.into_raw() })
}

/// Checks `actual` against `tests/references/{name}.png`, or rewrites the reference when
/// `NVMC_UPDATE_GOLDEN=1`.
pub fn assert_golden(name: &str, actual: &Image, tolerance: Tolerance) {
    let reference_path = workspace_root().join("tests/references").join(format!("{name}.png"));
    if std::env::var("NVMC_UPDATE_GOLDEN").is_ok_and(|v| v == "1") {
        save_png(&reference_path, actual);
        println!("updated {}", reference_path.display());
        return;
    }
    let out_dir = workspace_root().join("target/golden");
    let actual_path = out_dir.join(format!("{name}.actual.png"));
    let Some(reference) = load_png(&reference_path) else {
        save_png(&actual_path, actual);
        panic!(
            "{name}: no reference at {} (actual written to {}); create it with NVMC_UPDATE_GOLDEN=1",
            reference_path.display(),
            actual_path.display()
        );
    };
    if (reference.width, reference.height) != (actual.width, actual.height) {
        save_png(&actual_path, actual);
        panic!(
            "{name}: size {}x{} differs from the reference's {}x{}",
            actual.width, actual.height, reference.width, reference.height
        );
    }
    let (stats, diff) = flip(&reference, actual);
    if stats.mean > tolerance.mean || stats.visible_share > tolerance.visible_share {
        save_png(&actual_path, actual);
        let diff_path = out_dir.join(format!("{name}.diff.png"));
        image::save_buffer(&diff_path, &diff, actual.width, actual.height, image::ExtendedColorType::Rgb8)
            .unwrap_or_else(|e| panic!("write {}: {e}", diff_path.display()));
        panic!(
            "{name}: FLIP mean {:.4} (limit {:.4}), visible-error share {:.4} (limit {:.4}), max {:.3}; actual {} and difference {}",
            stats.mean,
            tolerance.mean,
            stats.visible_share,
            tolerance.visible_share,
            stats.max,
            actual_path.display(),
            diff_path.display()
        );
    }
}

/// How a shadow technique's `--shadow-view visibility` frame disagrees with the shadow volumes'
/// (book §8.5): fractions of the pixels that face the sun in the volumes' frame (green above
/// half, and no blue, which the sky and unlit draws have), each shadowed where its visibility
/// (red) is below half.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowErrors {
    /// Pixels facing the sun, of all.
    pub facing: f32,
    /// Shadowed by the volumes.
    pub shadowed: f32,
    /// Shadowed here, lit by the volumes: acne, and shadows grown by filtering or bias.
    pub false_shadow: f32,
    /// Lit here, shadowed by the volumes: peter-panning and light leaking at contacts.
    pub false_light: f32,
}

pub fn shadow_errors(volumes: &Image, test: &Image) -> ShadowErrors {
    assert_eq!((volumes.width, volumes.height), (test.width, test.height), "image sizes differ");
    let (mut facing, mut shadowed, mut false_shadow, mut false_light) = (0usize, 0usize, 0usize, 0usize);
    for (reference, pixel) in volumes.rgba.chunks_exact(4).zip(test.rgba.chunks_exact(4)) {
        if reference[1] < 128 || reference[2] != 0 {
            continue;
        }
        let (truth, here) = (reference[0] < 128, pixel[0] < 128);
        facing += 1;
        shadowed += truth as usize;
        false_shadow += (here && !truth) as usize;
        false_light += (!here && truth) as usize;
    }
    let of_facing = |n: usize| n as f32 / facing.max(1) as f32;
    ShadowErrors {
        facing: facing as f32 / (volumes.rgba.len() / 4).max(1) as f32,
        shadowed: of_facing(shadowed),
        false_shadow: of_facing(false_shadow),
        false_light: of_facing(false_light),
    }
}
