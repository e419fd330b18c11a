//! The book's race files (`.js` object literals), imported and validated as `--race` does: any
//! bytes load or give an error, and a race that loads builds its world and runs a few seconds of
//! a scripted race with laps.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nvmc_scene::format::{RaceFormat, parse_race};

fuzz_target!(|data: &[u8]| {
    if let Ok(race) = parse_race(&String::from_utf8_lossy(data), "fuzz.js", RaceFormat::Book) {
        nvmc_fuzz_checks::race_plays(&race);
    }
});

#[path = "checks.rs"]
mod nvmc_fuzz_checks;
