//! Our race format, RON or JSON by the first byte: any bytes load or give an error, and a race
//! that loads builds its world and runs a few seconds of a scripted race with laps.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nvmc_scene::format::{RaceFormat, parse_race};

fuzz_target!(|data: &[u8]| {
    let Some((&selector, rest)) = data.split_first() else { return };
    let (kind, file) = if selector & 1 == 0 { (RaceFormat::Ron, "fuzz.ron") } else { (RaceFormat::Json, "fuzz.json") };
    if let Ok(race) = parse_race(&String::from_utf8_lossy(rest), file, kind) {
        nvmc_fuzz_checks::race_plays(&race);
    }
});

#[path = "checks.rs"]
mod nvmc_fuzz_checks;
