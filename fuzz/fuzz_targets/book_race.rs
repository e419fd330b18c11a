//! The book's race files (`.js` object literals): any bytes load or give an error, and a race that
//! loads builds its world and runs a few seconds of a scripted race with laps.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(race) = nvmc_scene::book::parse_book_race(&text, "fuzz.js") {
        nvmc_fuzz_checks::race_plays(&race);
    }
});

#[path = "checks.rs"]
mod nvmc_fuzz_checks;
