//! `nvmc`: the headless renderer (`nvmc render`) and the desktop client (`nvmc play`).

mod cli;
mod play;
mod render;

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
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match cli::parse(&args) {
        Ok(cli::Command::Help) => {
            println!("{}", cli::USAGE);
            Ok(())
        }
        Ok(cli::Command::Render(render_args)) => render::run(&render_args),
        Ok(cli::Command::Play(play_args)) => play::run(&play_args),
        Err(cli::UsageError(message)) => Err(Failure::Input(format!("{message} (see nvmc --help)"))),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(message)) => {
            eprintln!("error: {message}");
            ExitCode::from(2)
        }
        Err(Failure::System(message)) => {
            eprintln!("error: {message}");
            ExitCode::from(1)
        }
    }
}

/// The race named by `--race`, or the built-in default race.
pub fn load_race(path: Option<&std::path::Path>) -> Result<Race, Failure> {
    match path {
        Some(path) => nvmc_scene::format::load_race(path).map_err(|e| Failure::Input(e.to_string())),
        None => Ok(nvmc_scene::format::default_race()),
    }
}
