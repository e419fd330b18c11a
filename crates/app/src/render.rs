//! `nvmc render`: one deterministic frame to a PNG.

use std::path::Path;

use nvmc_core::Gpu;
use nvmc_core::offscreen::Image;
use nvmc_core::race_view::{self, Shot};

use crate::Failure;
use crate::cli::RenderArgs;

pub fn run(args: &RenderArgs) -> Result<(), Failure> {
    let race = crate::load_race(args.race.as_deref())?;
    let car = crate::load_car(&args.car)?;
    let textures = crate::load_textures(args.textures.as_deref())?;
    let settings = args.settings;
    let gpu = Gpu::headless().map_err(|e| Failure::System(e.to_string()))?;
    let mut renderer = race_view::renderer_for(&gpu, &race, &car);
    if let Some(set) = textures {
        renderer.set_textures(set);
    }
    crate::check_capabilities(&settings, &renderer)?;
    let shot = Shot::new(&renderer, &race, args.camera, args.time, &settings);
    if args.explain {
        crate::say(&format!("race {:?}: car at {:.2?} after {} s", race.name, shot.car.state.position, args.time));
        crate::say(&shot.plan.to_string());
    }
    let image = shot.render(&gpu, &mut renderer).map_err(|e| Failure::System(e.to_string()))?;
    crate::note_open_casters(&renderer);
    write_png(&args.out, &image, "--out")?;
    crate::say(&format!("wrote {}", args.out.display()));
    Ok(())
}

/// Writes through a temporary file and a rename, so a failure never leaves half a picture;
/// `flag` names where the path came from.
pub fn write_png(path: &Path, image: &Image, flag: &str) -> Result<(), Failure> {
    let parent = folder_of(path);
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out.png");
    let temporary = parent.join(format!(".{name}.partial"));
    let written = image::save_buffer_with_format(
        &temporary,
        &image.rgba,
        image.width,
        image.height,
        image::ExtendedColorType::Rgba8,
        image::ImageFormat::Png,
    )
    .map_err(|e| e.to_string())
    .and_then(|()| std::fs::rename(&temporary, path).map_err(|e| e.to_string()));
    written.map_err(|e| {
        let _ = std::fs::remove_file(&temporary);
        Failure::Input(format!("{flag}: cannot write '{}': {e}", path.display()))
    })
}

/// The folder `path` goes in: the current one for a bare file name.
pub fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    }
}
