//! Property tests: the loaders and the validator return Ok or Err on any input and never panic.
//! Mutations come from a small deterministic PRNG, so a failure repeats exactly.

use nvmc_scene::Race;
use nvmc_scene::book::parse_book_race;
use nvmc_scene::format::{RaceFormat, default_race, parse_race};
use nvmc_scene::validate::validate;
use std::path::Path;

/// xorshift64*: tiny, deterministic, good enough to pick mutations.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }

    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

const NUMBER_REPLACEMENTS: &[&str] = &["NaN", "1e39", "-1", "0", "-0.0", "1e-45", "inf", "", "--1", "1e", ".", "1.2.3"];

/// One random edit of the text: the kinds of damage a hand-edited or truncated file shows.
fn mutate(rng: &mut Rng, text: &str) -> String {
    let mut bytes = text.as_bytes().to_vec();
    let at = rng.below(bytes.len() + 1);
    match rng.below(9) {
        0 => {
            if let Some(b) = bytes.get_mut(at) {
                *b ^= 1 << rng.below(8);
            }
        }
        1 => {
            let end = (at + rng.below(64)).min(bytes.len());
            bytes.drain(at..end);
        }
        2 => bytes.truncate(at),
        3 => {
            // Replace the number that starts at or after `at`.
            let start = (at..bytes.len()).find(|&i| bytes[i].is_ascii_digit()).unwrap_or(bytes.len());
            let end = (start..bytes.len())
                .find(|&i| !matches!(bytes[i], b'0'..=b'9' | b'.' | b'e' | b'-'))
                .unwrap_or(bytes.len());
            bytes.splice(start..end, rng.pick(NUMBER_REPLACEMENTS).bytes());
        }
        4 => {
            // Duplicate a line: repeated keys, repeated list items.
            let start = bytes[..at].iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
            let end = bytes[at..].iter().position(|&b| b == b'\n').map_or(bytes.len(), |i| at + i + 1);
            let line = bytes[start..end].to_vec();
            bytes.splice(start..start, line);
        }
        5 => {
            let opener = *rng.pick(b"[{(");
            bytes.splice(at..at, std::iter::repeat_n(opener, 10_000));
        }
        6 => {
            let piece = *rng.pick(&["/*", "//", "\"", ",", ",,", ":", "}", "]", ")", ";", "=", "\u{fffd}", "é", "\0"]);
            bytes.splice(at..at, piece.bytes());
        }
        7 => {
            let key = *rng.pick(&[
                "colour: 1,",
                "height: 2,",
                "startPosition: [1,2,3],",
                "arealights: [],",
                "x:",
                "\"name\": 1,",
            ]);
            bytes.splice(at..at, key.bytes());
        }
        _ => {
            // Swap two chunks.
            let other = rng.below(bytes.len() + 1);
            let (a, b) = (at.min(other), at.max(other));
            if a < b {
                bytes[a..b].reverse();
            }
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

fn book_texts() -> Vec<String> {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/nvmc-book");
    let mut texts = vec![
        "NVMC.DefaultRace = { track : { leftCurb : [ -30, 0, 30, -30, 0, -30, 30, 0, -30 ], \
         rightCurb : [ -22, 0, 22, -22, 0, -22, 22, 0, -22 ], startPosition : [ -26, 0, 0 ] }, \
         weather : { sunLightDirection : [ 0, -1, 0 ], cloudDensity : 0, rainStrength : 0 } };"
            .to_owned(),
    ];
    match std::fs::read_dir(&folder) {
        Ok(entries) => {
            for entry in entries.flatten() {
                if entry.path().extension().is_some_and(|e| e == "js") {
                    texts.push(std::fs::read_to_string(entry.path()).unwrap());
                }
            }
        }
        Err(_) => println!("note: {} is absent; fuzzing only the built-in book text", folder.display()),
    }
    texts
}

const MUTATIONS_PER_TEXT: usize = 2500;

fn fuzz(seed: u64, text: &str, parse: impl Fn(&str) -> bool) -> (usize, usize) {
    let mut rng = Rng(seed);
    let mut accepted = 0;
    for _ in 0..MUTATIONS_PER_TEXT {
        // Stack a few edits now and then, so damage compounds.
        let mut mutated = mutate(&mut rng, text);
        for _ in 0..rng.below(3) {
            mutated = mutate(&mut rng, &mutated);
        }
        if parse(&mutated) {
            accepted += 1;
        }
    }
    (accepted, MUTATIONS_PER_TEXT)
}

#[test]
fn mutated_ron_never_panics() {
    let text = include_str!("../../../assets/default-race.ron");
    let (accepted, total) = fuzz(1, text, |t| parse_race(t, "fuzz.ron", RaceFormat::Ron).is_ok());
    println!("RON: {accepted} of {total} mutations still loaded");
    assert!(accepted < total, "no mutation was rejected: the fuzzer is not mutating");
}

#[test]
fn mutated_json_never_panics() {
    let text = serde_json::to_string_pretty(&default_race()).unwrap();
    let (accepted, total) = fuzz(2, &text, |t| parse_race(t, "fuzz.json", RaceFormat::Json).is_ok());
    println!("JSON: {accepted} of {total} mutations still loaded");
    assert!(accepted < total);
}

#[test]
fn mutated_book_files_never_panic() {
    for (i, text) in book_texts().iter().enumerate() {
        let seed = 3 + i as u64;
        let (parsed, total) = fuzz(seed, text, |t| parse_book_race(t, "fuzz.js").is_ok());
        let (loaded, _) = fuzz(seed, text, |t| parse_race(t, "fuzz.js", RaceFormat::Book).is_ok());
        println!("book text {i}: {parsed} of {total} mutations parsed, {loaded} loaded");
        assert!(loaded <= parsed && loaded < total);
    }
}

#[test]
fn arbitrary_bytes_never_panic() {
    let mut rng = Rng(99);
    for _ in 0..2000 {
        let length = rng.below(200);
        let bytes: Vec<u8> = (0..length).map(|_| *rng.pick(b"{}[](),:;=.-+eE0123456789 \n/*NVMCab\"'")).collect();
        let text = String::from_utf8_lossy(&bytes);
        for kind in [RaceFormat::Ron, RaceFormat::Json, RaceFormat::Book] {
            let _ = parse_race(&text, "bytes", kind);
        }
    }
}

/// What validation must say when a number is set to a huge or a negative value.
#[derive(Clone, Copy)]
struct Expect {
    huge_rejected: bool,
    negative_rejected: bool,
}

const POSITION: Expect = Expect { huge_rejected: true, negative_rejected: false };
const EXTENT: Expect = Expect { huge_rejected: true, negative_rejected: true };
const INTENSITY: Expect = Expect { huge_rejected: false, negative_rejected: true };
const FREE: Expect = Expect { huge_rejected: false, negative_rejected: false };

/// Calls `visit` on every number of the race with what validation must do with it.
fn each_number(race: &mut Race, visit: &mut dyn FnMut(&str, Expect, &mut f32)) {
    let vec3 = |name: &str, expect: Expect, v: &mut glam::Vec3, visit: &mut dyn FnMut(&str, Expect, &mut f32)| {
        for c in v.as_mut() {
            visit(name, expect, c);
        }
    };
    for p in race.track.left.iter_mut().chain(race.track.right.iter_mut()) {
        vec3("track", POSITION, p, visit);
    }
    for tunnel in &mut race.tunnels {
        for p in tunnel.left.iter_mut().chain(tunnel.right.iter_mut()) {
            vec3("tunnel", POSITION, p, visit);
        }
        visit("tunnel.height", EXTENT, &mut tunnel.height);
    }
    for building in &mut race.buildings {
        for p in &mut building.footprint {
            vec3("footprint", POSITION, p, visit);
        }
        for h in &mut building.heights {
            visit("building.height", EXTENT, h);
        }
    }
    for tree in &mut race.trees {
        vec3("tree", POSITION, &mut tree.position, visit);
        visit("tree.height", EXTENT, &mut tree.height);
    }
    for lamp in &mut race.lamps {
        vec3("lamp", POSITION, &mut lamp.position, visit);
        visit("lamp.height", EXTENT, &mut lamp.height);
    }
    for light in &mut race.area_lights {
        for (i, m) in light.frame.as_mut().iter_mut().enumerate() {
            // Column 1 (the frame's y axis) does not move the rectangle; row 3 must stay 0 0 0 1.
            let expect = match (i / 4, i % 4) {
                (_, 3) => EXTENT,
                (1, _) => FREE,
                _ => POSITION,
            };
            visit("light.frame", expect, m);
        }
        for s in &mut light.size {
            visit("light.size", EXTENT, s);
        }
        for c in &mut light.color {
            visit("light.color", INTENSITY, c);
        }
    }
    vec3("sun", FREE, &mut race.weather.sun_direction, visit);
    visit("cloud", EXTENT, &mut race.weather.cloud_density);
    visit("rain", EXTENT, &mut race.weather.rain_strength);
    vec3("start", POSITION, &mut race.start.position, visit);
    visit("heading", FREE, &mut race.start.heading);
    vec3("photographer", POSITION, &mut race.photographer_position, visit);
    let observer = &mut race.observer_position;
    visit("observer.x", POSITION, &mut observer.x);
    visit("observer.y", FREE, &mut observer.y);
    visit("observer.z", POSITION, &mut observer.z);
    vec3("bbox.min", POSITION, &mut race.bbox.min, visit);
    vec3("bbox.max", FREE, &mut race.bbox.max, visit);
    let car = &mut race.car;
    visit("mass", INTENSITY, &mut car.mass);
    for value in [
        &mut car.forward_force,
        &mut car.backward_force,
        &mut car.braking_friction,
        &mut car.linear_friction,
        &mut car.steer_rate,
    ] {
        visit("car", INTENSITY, value);
    }
}

#[test]
fn mutated_race_numbers_are_rejected_without_panics() {
    let original = default_race();
    let mut count = 0;
    each_number(&mut original.clone(), &mut |_, _, _| count += 1);
    let mut rng = Rng(7);
    for _ in 0..3000 {
        let target = rng.below(count);
        let bad = *rng.pick(&[f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e30, -1e30, -1.0]);
        let mut race = original.clone();
        let mut index = 0;
        let mut changed: Option<(String, Expect, f32)> = None;
        each_number(&mut race, &mut |name, expect, value| {
            if index == target {
                changed = Some((name.to_owned(), expect, *value));
                *value = bad;
            }
            index += 1;
        });
        let (name, expect, old) = changed.unwrap();
        let result = validate(&race, "fuzz.ron");
        let must_fail = !bad.is_finite()
            || (bad.abs() >= 1e30 && expect.huge_rejected && (bad > 0.0 || name != "bbox.min"))
            || (bad < 0.0 && expect.negative_rejected && old >= 0.0);
        if must_fail {
            assert!(result.is_err(), "{name} = {bad} (was {old}) was accepted");
        }
    }
}
