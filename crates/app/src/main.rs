//! `nvmc`: the headless renderer (`nvmc render`) and the desktop client (`nvmc play`).

mod cli;
mod play;
mod render;

use std::io::Write;
use std::process::ExitCode;

use nvmc_scene::Race;

/// A failure the user can act on; printed as one `error:` line.
pub enum Failure {
    /// Bad input (flags, race files, paths): exit 2.
    Input(String),
    /// The GPU or the window system failed: exit 1.
    System(String),
}

fn main() -> ExitCode {
    // wgpu and winit log through `log`. Only RUST_LOG (e.g. `wgpu=warn`) shows them: by default
    // nothing joins a failure's one error line on stderr.
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("off")).init();
    let result = match cli::parse(std::env::args_os().skip(1)) {
        Ok(cli::Command::Print(text)) => {
            say(&text);
            Ok(())
        }
        Ok(cli::Command::Render(render_args)) => {
            // SAFETY: nvmc runs on one thread until the GPU opens.
            unsafe { nvmc_core::gpu::skip_display_gpu_probe() };
            render::run(&render_args)
        }
        Ok(cli::Command::Play(play_args)) => play::run(&play_args),
        Err(cli::UsageError(message)) => Err(Failure::Input(format!("{message} (see nvmc --help)"))),
    };
    let (message, code) = match result {
        Ok(()) => return ExitCode::SUCCESS,
        Err(Failure::Input(message)) => (message, 2),
        Err(Failure::System(message)) => (message, 1),
    };
    // One line, whatever the source: wgpu's validation errors span several.
    let line: Vec<&str> = message.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
    let _ = writeln!(std::io::stderr(), "error: {}", line.join(" | "));
    ExitCode::from(code)
}

/// Prints a line to stdout; a closed pipe (`nvmc render --explain | head -1`) is not an error
/// worth a panic, so write failures are ignored.
pub fn say(text: &str) {
    let _ = writeln!(std::io::stdout(), "{text}");
}

/// What the settings ask of the GPU that it may lack: shadow volumes reach infinity through
/// depth clamping.
pub fn check_capabilities(settings: &nvmc_core::RenderSettings, renderer: &nvmc_core::Renderer) -> Result<(), Failure> {
    let volumes = settings.lighting.is_some_and(|l| l.shadows.mode == nvmc_core::settings::ShadowMode::Volumes);
    if volumes && !renderer.capabilities().unclipped_depth {
        return Err(Failure::System(
            "--shadows volumes: this GPU cannot clamp depth (wgpu's DEPTH_CLIP_CONTROL), which shadow volumes need"
                .into(),
        ));
    }
    Ok(())
}

/// One note on stderr naming the shadow casters that are not closed meshes (book §8.5): each of
/// their triangles casts a prism of its own.
pub fn note_open_casters(renderer: &nvmc_core::Renderer) {
    let casters = renderer.shadow_volume_casters();
    let mut open: Vec<String> =
        casters.iter().filter(|(_, closed)| !closed).map(|(mesh, _)| format!("{:?}", mesh.part)).collect();
    if open.is_empty() {
        return;
    }
    let count = open.len();
    open.sort();
    open.dedup();
    eprintln!(
        "note: shadow volumes: {count} of {} casting meshes are not closed ({}); each of their triangles casts a prism of its own",
        casters.len(),
        open.join(", ")
    );
}

/// The car named by `--car`: a bad model file is bad input.
pub fn load_car(choice: &nvmc_scene::world::CarChoice) -> Result<Vec<nvmc_scene::world::Drawable>, Failure> {
    nvmc_scene::world::car_choice_drawables(choice).map_err(|e| Failure::Input(e.to_string()))
}

/// The book client's texture folder named by `--textures`, with the note of what fell back to
/// ours on stderr; None: ours.
pub fn load_textures(folder: Option<&std::path::Path>) -> Result<Option<nvmc_scene::surface::TextureSet>, Failure> {
    let Some(folder) = folder else { return Ok(None) };
    let budget = nvmc_scene::texture::DEFAULT_TEXTURE_BUDGET;
    let (set, note) = nvmc_scene::surface::TextureSet::from_book_folder(folder, budget)
        .map_err(|e| Failure::Input(format!("--textures: {e}")))?;
    if let Some(note) = note {
        eprintln!("note: {note}");
    }
    Ok(Some(set))
}

/// The race named by `--race`, or the built-in default race.
pub fn load_race(path: Option<&std::path::Path>) -> Result<Race, Failure> {
    match path {
        Some(path) => nvmc_scene::format::load_race(path).map_err(|e| Failure::Input(e.to_string())),
        None => Ok(nvmc_scene::format::default_race()),
    }
}
