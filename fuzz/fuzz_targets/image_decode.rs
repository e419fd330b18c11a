//! Texture images (PNG, JPEG): any bytes decode within the memory budget or give an error, and
//! never allocate what a header claims past the budget.
#![no_main]

use libfuzzer_sys::fuzz_target;

/// Smaller than the renderer's, so that a header claiming a huge image is refused fast.
const BUDGET: u64 = 64 << 20;

fuzz_target!(|data: &[u8]| {
    if let Ok(image) = nvmc_scene::texture::decode("fuzz.png", data, BUDGET) {
        assert!(
            image.width as u64 * image.height as u64 * 4 <= BUDGET,
            "{}x{} past the budget",
            image.width,
            image.height
        );
    }
});
