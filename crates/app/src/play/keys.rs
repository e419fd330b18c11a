//! The client's keyboard bindings in one table: the key handler, the Keys panel and the README's
//! table (checked by a test) all read `BINDINGS`.

use nvmc_scene::camera::Key;
use winit::keyboard::KeyCode;

/// What a key does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Command {
    /// Held keys of the car and the cameras (`nvmc_scene::camera::Cameras::key`).
    Camera(Key),
    Headlights,
    /// The car back on the road, at rest, facing along it.
    ResetCar,
    /// The pause menu: resume, restart the race, quit.
    Pause,
    /// A timestamped PNG of the window in the working directory.
    Screenshot,
}

pub struct Binding {
    pub keys: &'static [(KeyCode, Command)],
    /// The keys as the table shows them.
    pub names: &'static str,
    pub does: &'static str,
}

pub const BINDINGS: &[Binding] = &[
    Binding {
        keys: &[
            (KeyCode::ArrowUp, Command::Camera(Key::Up)),
            (KeyCode::ArrowDown, Command::Camera(Key::Down)),
            (KeyCode::ArrowLeft, Command::Camera(Key::Left)),
            (KeyCode::ArrowRight, Command::Camera(Key::Right)),
        ],
        names: "↑ ↓ ← →",
        does: "drive the car, always: accelerate, brake and reverse, steer",
    },
    Binding {
        keys: &[
            (KeyCode::KeyW, Command::Camera(Key::W)),
            (KeyCode::KeyA, Command::Camera(Key::A)),
            (KeyCode::KeyS, Command::Camera(Key::S)),
            (KeyCode::KeyD, Command::Camera(Key::D)),
        ],
        names: "W A S D",
        does: "drive the car too, except while the observer camera is active: then they fly the observer",
    },
    Binding {
        keys: &[
            (KeyCode::Digit1, Command::Camera(Key::Digit1)),
            (KeyCode::Digit2, Command::Camera(Key::Digit2)),
            (KeyCode::Digit3, Command::Camera(Key::Digit3)),
            (KeyCode::Digit4, Command::Camera(Key::Digit4)),
            (KeyCode::Digit5, Command::Camera(Key::Digit5)),
        ],
        names: "1 2 3 4 5",
        does: "top, chase, photographer, observer, driver camera",
    },
    Binding { keys: &[(KeyCode::KeyC, Command::Camera(Key::C))], names: "C", does: "the next camera in that order" },
    Binding {
        keys: &[(KeyCode::KeyQ, Command::Camera(Key::Q)), (KeyCode::KeyE, Command::Camera(Key::E))],
        names: "Q E",
        does: "photographer up, down (held; 0.5–1.8 m)",
    },
    Binding {
        keys: &[(KeyCode::KeyL, Command::Camera(Key::L)), (KeyCode::KeyU, Command::Camera(Key::U))],
        names: "L U",
        does: "photographer locks on the car, unlocks",
    },
    Binding {
        keys: &[(KeyCode::KeyT, Command::Camera(Key::T))],
        names: "T",
        does: "observer: fly or virtual trackball (§4.11.3)",
    },
    Binding { keys: &[(KeyCode::KeyH, Command::Headlights)], names: "H", does: "headlights on, off (seen when lit)" },
    Binding {
        keys: &[(KeyCode::KeyR, Command::ResetCar)],
        names: "R",
        does: "the car back on the road, at rest, facing along it (also after 3 s off the road)",
    },
    Binding {
        keys: &[(KeyCode::Escape, Command::Pause)],
        names: "Esc",
        does: "pause menu: resume, restart the race, quit; the race stands still meanwhile",
    },
    Binding {
        keys: &[(KeyCode::F12, Command::Screenshot)],
        names: "F12",
        does: "screenshot: nvmc-YYYYMMDD-HHMMSS.png in the working directory",
    },
];

/// What `code` does, if anything.
pub fn command(code: KeyCode) -> Option<Command> {
    BINDINGS.iter().flat_map(|b| b.keys).find(|(key, _)| *key == code).map(|(_, command)| *command)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table as Markdown, as the README shows it.
    fn markdown() -> String {
        let mut table = String::from("| keys | what they do |\n|---|---|\n");
        for binding in BINDINGS {
            table += &format!("| {} | {} |\n", binding.names, binding.does);
        }
        table
    }

    #[test]
    fn no_key_is_bound_twice() {
        let codes: Vec<KeyCode> = BINDINGS.iter().flat_map(|b| b.keys).map(|(code, _)| *code).collect();
        for (i, code) in codes.iter().enumerate() {
            assert!(!codes[i + 1..].contains(code), "{code:?} is bound twice");
        }
    }

    #[test]
    fn the_readme_shows_the_table() {
        let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md")).expect("README");
        let table = markdown();
        assert!(readme.contains(&table), "the README's keys table differs from play/keys.rs; it should read:\n{table}");
    }
}
