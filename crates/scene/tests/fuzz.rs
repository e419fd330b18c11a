//! Property tests: the loaders and the validator return Ok or Err on any input and never panic,
//! and every race they accept builds finite meshes, simulates to a finite car and gives every
//! camera finite matrices. Mutations come from a small deterministic PRNG, so a failure repeats
//! exactly.

use glam::Mat4;
use nvmc_scene::Race;
use nvmc_scene::book::parse_book_race;
use nvmc_scene::camera::{CameraKind, Cameras};
use nvmc_scene::format::{RaceFormat, default_race, parse_race};
use nvmc_scene::sim::simulate_scripted;
use nvmc_scene::validate::validate;
use nvmc_scene::world::{Drawable, car_drawables, static_drawables};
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
    // A square loop of four pairs: with only three, the closing pair's curbs would both run
    // along one diagonal, a zero-width road that validation refuses.
    let mut texts = vec![
        "NVMC.DefaultRace = { track : { leftCurb : [ -30, 0, 30, -30, 0, -30, 30, 0, -30, 30, 0, 30 ], \
         rightCurb : [ -22, 0, 22, -22, 0, -22, 22, 0, -22, 22, 0, 22 ], startPosition : [ -26, 0, 0 ] }, \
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

/// Checks that a race that passed validation renders soundly: what `nvmc render` does with it,
/// less the GPU. `what` says which mutation made it, for the failure message.
fn assert_renders_soundly(race: &Race, what: &str) {
    for drawable in static_drawables(race).iter().chain(&car_drawables()) {
        assert_sound_mesh(drawable, what);
    }
    let car = simulate_scripted(race, SIMULATED_SECONDS);
    let state = car.state;
    let vectors = [state.position, state.linear_velocity, state.angular_velocity, state.linear_acceleration];
    assert!(vectors.iter().all(|v| v.is_finite()) && state.heading.is_finite(), "{what}: car state {state:?}");
    let cameras = Cameras::new(race);
    for kind in CameraKind::ALL {
        for aspect in [0.5, 1.78] {
            let view = cameras.view_of(kind, state.frame(), race, aspect);
            assert_finite_matrix(view.view, || format!("{what}: {kind:?} view at aspect {aspect}"));
            assert!(view.eye.is_finite(), "{what}: {kind:?} eye {}", view.eye);
            for reversed in [false, true] {
                let projection = view.projection.matrix(aspect, reversed);
                let describe = || format!("{what}: {kind:?} projection at aspect {aspect}, reversed {reversed}");
                assert_finite_matrix(projection, describe);
                assert_finite_matrix(projection * view.view, describe);
            }
        }
    }
}

/// Long enough for the car to leave the start and take a bend or two.
const SIMULATED_SECONDS: f32 = 5.0;

fn assert_sound_mesh(drawable: &Drawable, what: &str) {
    let mesh = &drawable.mesh;
    let part = drawable.part;
    let count = mesh.positions.len();
    assert!(mesh.positions.iter().all(|p| p.is_finite()), "{what}: {part:?} has a position that is not finite");
    assert!(mesh.normals.iter().all(|n| n.is_finite()), "{what}: {part:?} has a normal that is not finite");
    assert!(mesh.uvs.iter().all(|uv| uv.is_finite()), "{what}: {part:?} has a UV that is not finite");
    assert_eq!(mesh.normals.len(), count, "{what}: {part:?} normals");
    assert_eq!(mesh.uvs.len(), count, "{what}: {part:?} UVs");
    assert!(mesh.indices.len().is_multiple_of(3), "{what}: {part:?} has a partial triangle");
    if let Some(&bad) = mesh.indices.iter().find(|&&i| i as usize >= count) {
        panic!("{what}: {part:?} index {bad} is past its {count} vertices");
    }
}

fn assert_finite_matrix(m: Mat4, what: impl FnOnce() -> String) {
    assert!(m.is_finite(), "{}: {m}", what());
}

/// Parses `text`, and when the race loads, checks that it renders soundly.
fn loads_and_renders(text: &str, file: &str, kind: RaceFormat) -> bool {
    match parse_race(text, file, kind) {
        Ok(race) => {
            assert_renders_soundly(&race, &format!("a mutation of {file} that loads"));
            true
        }
        Err(_) => false,
    }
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
    let (accepted, total) = fuzz(1, text, |t| loads_and_renders(t, "fuzz.ron", RaceFormat::Ron));
    println!("RON: {accepted} of {total} mutations still loaded");
    assert!(accepted < total, "no mutation was rejected: the fuzzer is not mutating");
}

#[test]
fn mutated_json_never_panics() {
    let text = serde_json::to_string_pretty(&default_race()).unwrap();
    let (accepted, total) = fuzz(2, &text, |t| loads_and_renders(t, "fuzz.json", RaceFormat::Json));
    println!("JSON: {accepted} of {total} mutations still loaded");
    assert!(accepted < total);
}

#[test]
fn mutated_book_files_never_panic() {
    for (i, text) in book_texts().iter().enumerate() {
        let seed = 3 + i as u64;
        let (parsed, total) = fuzz(seed, text, |t| parse_book_race(t, "fuzz.js").is_ok());
        let (loaded, _) = fuzz(seed, text, |t| loads_and_renders(t, "fuzz.js", RaceFormat::Book));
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
            loads_and_renders(&text, "bytes", kind);
        }
    }
}

/// What validation must say when a number is set to a huge or a negative value.
#[derive(Clone, Copy)]
struct Expect {
    huge_rejected: bool,
    negative_rejected: bool,
}

/// Coordinates are capped in magnitude (`validate::MAX_COORDINATE`); so is each component of the
/// sun direction, which must be a unit vector.
const POSITION: Expect = Expect { huge_rejected: true, negative_rejected: false };
/// Lengths, fractions and the car's forces, frictions and steer rate.
const EXTENT: Expect = Expect { huge_rejected: true, negative_rejected: true };
/// Light colours and the car's mass: any size, but not negative.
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
            // Row 3 must stay 0 0 0 1.
            let expect = if i % 4 == 3 { EXTENT } else { POSITION };
            visit("light.frame", expect, m);
        }
        for s in &mut light.size {
            visit("light.size", EXTENT, s);
        }
        for c in &mut light.color {
            visit("light.color", INTENSITY, c);
        }
    }
    vec3("sun", POSITION, &mut race.weather.sun_direction, visit);
    visit("cloud", EXTENT, &mut race.weather.cloud_density);
    visit("rain", EXTENT, &mut race.weather.rain_strength);
    vec3("start", POSITION, &mut race.start.position, visit);
    visit("heading", FREE, &mut race.start.heading);
    vec3("photographer", POSITION, &mut race.photographer_position, visit);
    let observer = &mut race.observer_position;
    visit("observer.x", POSITION, &mut observer.x);
    visit("observer.y", POSITION, &mut observer.y);
    visit("observer.z", POSITION, &mut observer.z);
    vec3("bbox.min", POSITION, &mut race.bbox.min, visit);
    vec3("bbox.max", POSITION, &mut race.bbox.max, visit);
    let car = &mut race.car;
    visit("mass", INTENSITY, &mut car.mass);
    for value in [
        &mut car.forward_force,
        &mut car.backward_force,
        &mut car.braking_friction,
        &mut car.linear_friction,
        &mut car.steer_rate,
    ] {
        visit("car", EXTENT, value);
    }
}

/// Sets number `target` of `race` (in `each_number`'s order) to `value`; returns its name, what
/// validation must do with it, and its old value.
fn set_number(race: &mut Race, target: usize, value: f32) -> (String, Expect, f32) {
    let mut index = 0;
    let mut changed = None;
    each_number(race, &mut |name, expect, number| {
        if index == target {
            changed = Some((name.to_owned(), expect, *number));
            *number = value;
        }
        index += 1;
    });
    changed.expect("target is below the count of numbers")
}

fn number_at(race: &Race, target: usize) -> f32 {
    set_number(&mut race.clone(), target, 0.0).2
}

fn count_numbers(race: &Race) -> usize {
    let mut count = 0;
    each_number(&mut race.clone(), &mut |_, _, _| count += 1);
    count
}

#[test]
fn mutated_race_numbers_are_rejected_without_panics() {
    let original = default_race();
    let count = count_numbers(&original);
    let mut rng = Rng(7);
    for _ in 0..3000 {
        let target = rng.below(count);
        let bad = *rng.pick(&[f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e30, -1e30, -1.0]);
        let mut race = original.clone();
        let (name, expect, old) = set_number(&mut race, target, bad);
        let result = validate(&race, "fuzz.ron");
        let must_fail = !bad.is_finite()
            || (bad.abs() >= 1e30 && expect.huge_rejected)
            || (bad < 0.0 && expect.negative_rejected && old >= 0.0);
        if must_fail {
            assert!(result.is_err(), "{name} = {bad} (was {old}) was accepted");
        } else if result.is_ok() {
            assert_renders_soundly(&race, &format!("{name} = {bad} (was {old})"));
        }
    }
}

#[test]
fn races_with_plausible_but_odd_numbers_render_soundly_when_they_validate() {
    let original = default_race();
    let count = count_numbers(&original);
    // The numbers after the element lists (weather, start, cameras, bbox, car) are few but each
    // matters to the whole race, so half of the changes go to them.
    let mut scalars_only = original.clone();
    scalars_only.track.left.clear();
    scalars_only.track.right.clear();
    scalars_only.tunnels.clear();
    scalars_only.buildings.clear();
    scalars_only.trees.clear();
    scalars_only.lamps.clear();
    scalars_only.area_lights.clear();
    let scalars = count_numbers(&scalars_only);
    let mut rng = Rng(11);
    let mut validated = 0;
    for _ in 0..1500 {
        let mut race = original.clone();
        let mut changes = Vec::new();
        // One to three numbers each: scaled, shifted, zeroed or set to the edges of the caps.
        for _ in 0..=rng.below(3) {
            let target = if rng.below(2) == 0 { count - scalars + rng.below(scalars) } else { rng.below(count) };
            let old = number_at(&race, target);
            let value = match rng.below(6) {
                0 => old * *rng.pick(&[0.0, -1.0, 0.5, 1.001, 2.0, 10.0, 1e-3]),
                1 => old + *rng.pick(&[-5.0, -0.3, 0.01, 0.3, 5.0]),
                2 => *rng.pick(&[0.0, -0.0, 1e-30, 1e-3, 1e4, 99_999.0, -99_999.0]),
                3 => f32::from_bits(old.to_bits() ^ 1),
                4 => old.mul_add(1.0, 1e-6),
                _ => -old,
            };
            let (name, _, _) = set_number(&mut race, target, value);
            changes.push(format!("{name} = {value} (was {old})"));
        }
        if validate(&race, "fuzz.ron").is_ok() {
            validated += 1;
            assert_renders_soundly(&race, &changes.join(", "));
        }
    }
    println!("{validated} of 1500 odd races validated");
    assert!(validated >= 300, "only {validated} odd races validated: the mutations are too harsh to prove much");
}
