//! glTF models (GLB, or glTF JSON with data URIs): any bytes load or give an error, and a model
//! that loads becomes the car's drawables (tangents for its normal maps included).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(model) = nvmc_scene::model::parse_self_contained(data, "fuzz.glb") {
        for drawable in nvmc_scene::world::model_drawables(&model) {
            assert!(drawable.mesh.positions.iter().all(|p| p.is_finite()), "a position is not finite");
        }
    }
});
