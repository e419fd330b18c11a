//! Race file I/O: our RON/JSON format, the book's `.js` race files, and validation errors.

use glam::Vec3;
use nvmc_scene::Race;
use nvmc_scene::book::parse_book_race;
use nvmc_scene::format::{RaceFormat, default_race, load_race, parse_race, to_ron};
use nvmc_scene::geom::signed_area_xz;
use nvmc_scene::race::{Aabb, Building, Track, Tree, Tunnel};
use nvmc_scene::sim::forward_from_heading;
use nvmc_scene::validate::{
    MAX_AREA_LIGHTS, MAX_BUILDINGS, MAX_CURB_PAIRS, MAX_FOOTPRINT_CORNERS, MAX_FOOTPRINT_CORNERS_IN_ALL, MAX_LAMPS,
    MAX_TREES, MAX_TUNNELS, RaceError, validate,
};
use std::path::{Path, PathBuf};

/// The book's race files live outside the project (../shared/nvmc-book); never copied in.
fn book_folder() -> Option<PathBuf> {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/nvmc-book");
    if folder.is_dir() {
        Some(folder)
    } else {
        println!("note: {} is absent; skipping the book-file checks", folder.display());
        None
    }
}

fn load_book(name: &str) -> Option<Race> {
    let path = book_folder()?.join(name);
    Some(load_race(&path).unwrap_or_else(|e| panic!("{e}")))
}

fn ground(p: Vec3) -> Vec3 {
    Vec3::new(p.x, 0.0, p.z)
}

fn centreline(track: &Track) -> Vec<Vec3> {
    track.left.iter().zip(&track.right).map(|(l, r)| ground(0.5 * (*l + *r))).collect()
}

/// Distance in the ground plane from `p` to the closed centreline, and that segment's direction.
fn nearest_on_centreline(track: &Track, p: Vec3) -> (f32, Vec3) {
    let centre = centreline(track);
    let p = ground(p);
    let mut best = (f32::INFINITY, Vec3::ZERO);
    for (i, &a) in centre.iter().enumerate() {
        let b = centre[(i + 1) % centre.len()];
        let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
        let d = p.distance(a + t * (b - a));
        if d < best.0 {
            best = (d, (b - a).normalize());
        }
    }
    best
}

fn contains_xz(polygon: &[Vec3], p: Vec3) -> bool {
    let mut inside = false;
    for (i, a) in polygon.iter().enumerate() {
        let b = polygon[(i + 1) % polygon.len()];
        if (a.z > p.z) != (b.z > p.z) && p.x < a.x + (p.z - a.z) * (b.x - a.x) / (b.z - a.z) {
            inside = !inside;
        }
    }
    inside
}

fn road_widths(track: &Track) -> impl Iterator<Item = f32> + '_ {
    track.left.iter().zip(&track.right).map(|(l, r)| l.distance(*r))
}

fn assert_error(result: Result<impl std::fmt::Debug, RaceError>, field: &str, words: &str) -> RaceError {
    let error = result.expect_err("expected an error");
    assert_eq!(error.field, field, "wrong field in: {error}");
    assert!(error.message.contains(words), "expected {words:?} in: {error}");
    assert!(!error.to_string().contains('\n'), "error should be one line: {error}");
    error
}

// ---- our default race ----

#[test]
fn default_race_validates_and_round_trips_through_ron() {
    let race = default_race();
    validate(&race, "default").unwrap();
    let text = to_ron(&race);
    let again = parse_race(&text, "round-trip.ron", RaceFormat::Ron).unwrap();
    assert_eq!(again, race);
}

#[test]
fn default_race_round_trips_through_json() {
    let race = default_race();
    let text = serde_json::to_string_pretty(&race).unwrap();
    let again = parse_race(&text, "round-trip.json", RaceFormat::Json).unwrap();
    assert_eq!(again, race);
}

#[test]
fn default_race_road_is_eight_metres_wide_with_left_curb_on_the_left() {
    let race = default_race();
    let track = &race.track;
    assert!((60..=100).contains(&track.left.len()), "{} curb points", track.left.len());
    for (i, width) in road_widths(track).enumerate() {
        assert!((width - 8.0).abs() < 0.05, "road width {width} at {i}");
    }
    let centre = centreline(track);
    for i in 0..centre.len() {
        let forward = centre[(i + 1) % centre.len()] - centre[(i + centre.len() - 1) % centre.len()];
        let right = forward.cross(Vec3::Y).normalize();
        assert!((track.right[i] - track.left[i]).dot(right) > 7.0, "curbs swapped at {i}");
    }
}

#[test]
fn default_race_keeps_scenery_off_the_road() {
    let race = default_race();
    let clear = 4.0 + 1.0;
    for (i, tree) in race.trees.iter().enumerate() {
        let (d, _) = nearest_on_centreline(&race.track, tree.position);
        assert!(d > clear, "tree {i} is {d} m from the centreline");
    }
    for (i, lamp) in race.lamps.iter().enumerate() {
        let (d, _) = nearest_on_centreline(&race.track, lamp.position);
        assert!(d > clear, "lamp {i} is {d} m from the centreline");
    }
    for (i, building) in race.buildings.iter().enumerate() {
        let corners = &building.footprint;
        for (j, &a) in corners.iter().enumerate() {
            let b = corners[(j + 1) % corners.len()];
            for k in 0..=20 {
                let p = a.lerp(b, k as f32 / 20.0);
                let (d, _) = nearest_on_centreline(&race.track, p);
                assert!(d > clear, "building {i} edge {j} is {d} m from the centreline");
            }
        }
        for c in centreline(&race.track) {
            assert!(!contains_xz(corners, c), "building {i} stands on the road at {c}");
        }
    }
    let (d, _) = nearest_on_centreline(&race.track, race.photographer_position);
    assert!(d > 4.0, "photographer on the road");
    assert!((race.photographer_position.y - 1.5).abs() < 0.01);
    assert!(race.observer_position.y > 10.0, "observer should look from above");
}

#[test]
fn default_race_start_is_on_the_road_facing_along_it() {
    let race = default_race();
    let (d, road_direction) = nearest_on_centreline(&race.track, race.start.position);
    assert!(d < 3.0, "start is {d} m from the centreline");
    let forward = forward_from_heading(race.start.heading);
    let angle = forward.dot(road_direction).clamp(-1.0, 1.0).acos();
    assert!(angle < 0.2, "start heading is {angle} rad off the road direction");
}

#[test]
fn default_race_has_the_designed_features() {
    let race = default_race();
    assert!(race.bbox.size().x >= 190.0 && race.bbox.size().z >= 190.0);
    assert!(!race.tunnels.is_empty());
    let tunnel = &race.tunnels[0];
    assert!((tunnel.height - 5.0).abs() < 0.5);
    assert!(road_widths(&Track { left: tunnel.left.clone(), right: tunnel.right.clone() }).all(|w| w > 8.5));
    let lights_inside = race
        .area_lights
        .iter()
        .filter(|light| {
            let origin = light.frame.w_axis.truncate();
            let tunnel_track = Track { left: tunnel.left.clone(), right: tunnel.right.clone() };
            let near = centreline(&tunnel_track).iter().any(|c| c.distance(ground(origin)) < 4.0);
            let level = (origin.y - (tunnel.height - 1.0)).abs() < 0.01;
            let horizontal = light.frame.y_axis.truncate().normalize().dot(Vec3::Y) > 0.999;
            near && level && horizontal && light.size == [1.0, 1.0]
        })
        .count();
    assert!(lights_inside >= 3, "{lights_inside} area lights inside the tunnel");
    assert!(race.buildings.iter().any(|b| b.heights.iter().any(|&h| h != b.heights[0])), "no sloped or stepped roof");
    assert!(race.buildings.iter().any(is_concave), "no concave building");
    assert!((15..=30).contains(&race.trees.len()));
    assert!((8..=15).contains(&race.lamps.len()));
    assert!(race.lamps.iter().all(|l| (l.height - 4.0).abs() < 0.5));
    assert!(race.weather.cloud_density > 0.0 && race.weather.sun_direction.y > 0.0);
}

fn is_concave(building: &Building) -> bool {
    let p = &building.footprint;
    let n = p.len();
    (0..n).any(|i| {
        let (a, b, c) = (p[i], p[(i + 1) % n], p[(i + 2) % n]);
        // Counter-clockwise seen from above turns left at every convex corner: (b-a)x(c-b) has y > 0.
        (b - a).cross(c - b).y < 0.0
    })
}

// ---- the book's files ----

#[test]
fn every_book_file_loads() {
    let Some(folder) = book_folder() else { return };
    let mut loaded = 0;
    for entry in std::fs::read_dir(folder).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "js") {
            let race = load_race(&path).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(race.name, path.file_stem().unwrap().to_str().unwrap());
            for building in &race.buildings {
                assert!(signed_area_xz(&building.footprint) > 0.0, "footprint not counter-clockwise");
            }
            loaded += 1;
        }
    }
    assert!(loaded >= 3, "only {loaded} book files");
}

#[test]
fn book_chapter4_race_has_the_known_contents() {
    let Some(race) = load_book("race-chapter4.js") else { return };
    assert_eq!(race.track.left.len(), 74);
    assert_eq!(race.track.right.len(), 74);
    assert_eq!(race.tunnels.len(), 3);
    assert!(race.tunnels.iter().all(|t| t.height == 5.0));
    assert_eq!(race.area_lights.len(), 7);
    assert_eq!(race.lamps.len(), 12);
    assert_eq!(race.trees.len(), 24);
    assert_eq!(race.buildings.len(), 7);
    assert_eq!(race.bbox.min, Vec3::new(-100.0, 0.0, -100.0));
    assert_eq!(race.bbox.max, Vec3::new(100.0, 10.0, 100.0));
    for width in road_widths(&race.track) {
        assert!((width - 8.0).abs() < 0.01, "road width {width}");
    }
    let light = race.area_lights[0];
    assert_eq!(light.frame.w_axis, glam::Vec4::new(-27.75, 4.0, -75.4688, 1.0));
    assert_eq!(light.color, [0.8, 0.8, 0.8]);
    assert!((race.weather.sun_direction - Vec3::new(0.4, 1.0, 0.6).normalize()).length() < 1e-6);
    assert_eq!(race.start.position, Vec3::new(3.71, 0.0, 61.19));
    assert_eq!(race.photographer_position, Vec3::new(-55.0, 0.0, -80.0));
    assert_eq!(race.observer_position, Vec3::new(-9.0, 20.0, -79.0));
}

#[test]
fn book_chapter4_start_heading_is_near_the_book_clients() {
    let Some(race) = load_book("race-chapter4.js") else { return };
    let book_client_heading = 4.17f32;
    let difference = (race.start.heading - book_client_heading).abs();
    assert!(difference < 0.35, "heading {} is {difference} rad from 4.17", race.start.heading);
}

#[test]
fn book_config_gets_a_computed_bbox_derived_cameras_and_an_upward_sun() {
    let Some(race) = load_book("nvmc-config.js") else { return };
    assert_eq!(race.track.left.len(), 4, "an open list of 4 corners keeps all 4");
    assert_eq!(race.start.position, Vec3::new(-18.0, 0.0, 10.0));
    // Contents span x in [-21, 20] (a tree stands outside the curbs), z in [-20, 20] and y in
    // [0, 4]; 5 m margin except below.
    assert_eq!(race.bbox.min, Vec3::new(-26.0, 0.0, -25.0));
    assert_eq!(race.bbox.max, Vec3::new(25.0, 9.0, 25.0));
    assert_eq!(race.weather.sun_direction, Vec3::Y);
    // The start is on the west side, driving towards -z.
    assert!((race.start.heading - std::f32::consts::PI).abs() < 1e-5);
    let (d, _) = nearest_on_centreline(&race.track, race.photographer_position);
    assert!(d > 2.5 && (race.photographer_position.y - 1.5).abs() < 1e-5, "{}", race.photographer_position);
    assert_eq!(race.observer_position, Vec3::new(-0.5, 19.0, 0.0));
    // The footprint is clockwise from above in the file; heights follow their corners.
    let building = &race.buildings[0];
    for (corner, height) in building.footprint.iter().zip(&building.heights) {
        let expected = if corner.z > 0.0 { 3.0 } else { 4.0 };
        assert_eq!(*height, expected, "height moved off corner {corner}");
    }
}

// ---- the book's syntax ----

/// A small race in the book's syntax, written for these tests.
const SMALL_BOOK_RACE: &str = "NVMC.DefaultRace = {
    track : {
        leftCurb  : [ -30, 0, 30,  -30, 0, -30,  30, 0, -30,  30, 0, 30 ],
        rightCurb : [ -22, 0, 22,  -22, 0, -22,  22, 0, -22,  22, 0, 22 ],
    },
    startPosition : [ -26, 0, 0 ],
    weather : { sunLightDirection : [ 0, 1, 0 ], cloudDensity : 0, rainStrength : 0 },
};
";

fn with_book(replace: &str, by: &str) -> String {
    assert!(SMALL_BOOK_RACE.contains(replace));
    SMALL_BOOK_RACE.replacen(replace, by, 1)
}

fn parse_book(text: &str) -> Result<Race, RaceError> {
    parse_race(text, "races/small.js", RaceFormat::Book)
}

#[test]
fn book_syntax_accepts_comments_exponents_negative_zero_and_trailing_commas() {
    let text = with_book(
        "startPosition : [ -26, 0, 0 ],",
        "/* start */ startPosition : [ -2.6e1, -0.0, 0E+0, ], // west side",
    );
    let race = parse_book(&text).unwrap();
    assert_eq!(race.name, "small");
    assert_eq!(race.start.position, Vec3::new(-26.0, 0.0, 0.0));
    assert!(race.start.position.y.is_sign_negative());
    let bare = parse_book(SMALL_BOOK_RACE.trim_start_matches("NVMC.DefaultRace =").trim_end().trim_end_matches(';'));
    assert_eq!(bare.unwrap().track, race.track);
}

#[test]
fn book_syntax_errors_give_line_and_column() {
    let error = assert_error(parse_book(&with_book("[ -26, 0, 0 ]", "[ -26 0, 0 ]")), "6:27", "expected ','");
    assert!(error.to_string().starts_with("races/small.js: 6:27: "), "{error}");
    assert_error(parse_book(&with_book("};\n", "}; extra\n")), "8:4", "end of the file");
    assert_error(parse_book(&with_book("[ -26, 0, 0 ]", "[ -26, 0x1, 0 ]")), "6:29", "expected ','");
    assert_error(parse_book(&with_book("[ -26, 0, 0 ]", "[ -26, 1e, 0 ]")), "6:28", "is not a number");
    assert_error(parse_book(&with_book("track :", "/* track :")), "2:5", "never closed");
    assert_error(parse_book(&with_book("[ -26, 0, 0 ]", "[ -26, , 0 ]")), "6:28", "expected a number");
    let deep = with_book("[ -26, 0, 0 ]", &format!("{}{}", "[".repeat(10_000), "]".repeat(10_000)));
    assert_error(parse_book(&deep), "6:52", "nested deeper");
}

#[test]
fn book_unknown_and_repeated_keys_name_the_key_path() {
    assert_error(parse_book(&with_book("rightCurb", "rightCurbs")), "track.rightCurbs", "unknown key at 4:9");
    assert_error(
        parse_book(&with_book("cloudDensity : 0,", "cloudDensity : 0, cloudDensity : 1,")),
        "weather.cloudDensity",
        "given twice",
    );
    assert_error(parse_book(&with_book("track : {", "sky : 1, track : {")), "sky", "unknown key");
    let both = with_book("weather", "arealigths : [], arealights : [], weather");
    assert_error(parse_book(&both), "arealights", "given twice");
    let in_track = with_book("track : {", "track : { startPosition : [ 0, 0, 0 ],");
    assert_error(parse_book(&in_track), "startPosition", "both");
}

#[test]
fn book_wrong_types_and_arity_name_the_field() {
    assert_error(parse_book(&with_book("[ -26, 0, 0 ]", "[ -26, 0 ]")), "startPosition", "expected 3 numbers, found 2");
    assert_error(parse_book(&with_book("[ -26, 0, 0 ]", "5")), "startPosition", "expected a list");
    assert_error(
        parse_book(&with_book("-30, 0, 30,  -30", "-30, 0, 30,  [1]")),
        "track.leftCurb[3]",
        "expected a number",
    );
    assert_error(
        parse_book(&with_book("-30, 0, 30,  -30, 0, -30,", "-30, 0, 30,  -30, 0,")),
        "track.leftCurb",
        "multiple of 3",
    );
    let building = with_book("weather", "buildings : [ { outline : [ 0, 0, 0, 5,  1, 0, 0, 5,  1, 0, 1 ] } ], weather");
    assert_error(parse_book(&building), "buildings[0].outline", "multiple of 4");
    let light =
        with_book("weather", "arealights : [ { frame : [ 1, 0 ], size : [ 1, 1 ], color : [ 1, 1, 1 ] } ], weather");
    assert_error(parse_book(&light), "arealights[0].frame", "expected 16 numbers");
    assert_error(parse_book(&with_book("startPosition : [ -26, 0, 0 ],", "")), "startPosition", "missing");
    let tree = with_book("weather", "trees : [ { position : [ 30, 0, 0 ] } ], weather");
    assert_error(parse_book(&tree), "trees[0].height", "missing");
    assert_error(parse_book(&with_book("weather", "tunnels : {}, weather")), "tunnels", "expected a list");
}

#[test]
fn book_import_derives_what_the_file_leaves_out() {
    let race = parse_book(SMALL_BOOK_RACE).unwrap();
    // The start is on the west side, heading -z, i.e. pi; the photographer stands to its right (+x).
    assert!((race.start.heading - std::f32::consts::PI).abs() < 1e-5);
    assert!(race.photographer_position.x > -22.0 && race.photographer_position.y == 1.5);
    assert_eq!(race.bbox.min, Vec3::new(-35.0, 0.0, -35.0));
    assert_eq!(race.bbox.max.x, 35.0);
    assert!(race.observer_position.y > race.bbox.max.y);
}

#[test]
fn book_sun_pointing_down_is_flipped_towards_the_sun() {
    let race = parse_book(&with_book("[ 0, 1, 0 ]", "[ -0.3, -2, 0.4 ]")).unwrap();
    let expected = Vec3::new(0.3, 2.0, -0.4).normalize();
    assert!((race.weather.sun_direction - expected).length() < 1e-6);
}

#[test]
fn book_import_is_checked_by_validation_in_our_field_names() {
    let overlapping = with_book("rightCurb : [ -22, 0, 22", "rightCurb : [ -30, 0, 30.1");
    assert_error(parse_book(&overlapping), "track.left[0]", "wide");
}

// ---- our format's syntax ----

const DEFAULT_RON: &str = include_str!("../../../assets/default-race.ron");

#[test]
fn ron_unknown_key_is_an_error_with_position_and_name() {
    let text = DEFAULT_RON.replacen("    name: \"default\",\n", "    name: \"default\",\n    colour: 1.0,\n", 1);
    let error = parse_race(&text, "x.ron", RaceFormat::Ron).unwrap_err();
    assert_eq!(error.field, "6:11", "{error}");
    assert!(error.message.contains("colour"), "{error}");
}

#[test]
fn ron_and_json_syntax_errors_give_line_and_column() {
    let error = assert_error(
        parse_race("(\n  name: \"x\",\n  bbox: oops", "x.ron", RaceFormat::Ron),
        "3:13",
        "Expected struct `Aabb`",
    );
    assert!(!error.message.is_empty());
    let error = assert_error(
        parse_race("{\n  \"name\": \"x\",\n  \"bbox\": oops", "x.json", RaceFormat::Json),
        "3:11",
        "expected value",
    );
    assert!(!error.message.contains("line"), "position belongs in the field: {error}");
    let json = serde_json::to_string(&default_race()).unwrap().replacen("\"name\"", "\"nmae\"", 1);
    assert_error(parse_race(&json, "x.json", RaceFormat::Json), "1:7", "unknown field `nmae`");
}

// ---- files ----

fn scratch_file(name: &str, contents: &[u8]) -> PathBuf {
    let folder = std::env::temp_dir().join(format!("nvmc-scene-race-io-{}", std::process::id()));
    std::fs::create_dir_all(&folder).unwrap();
    let path = folder.join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

#[test]
fn load_race_reads_ron_and_json_files() {
    let race = default_race();
    let ron_path = scratch_file("ours.ron", to_ron(&race).as_bytes());
    assert_eq!(load_race(&ron_path).unwrap(), race);
    let json_path = scratch_file("ours.JSON", serde_json::to_string(&race).unwrap().as_bytes());
    assert_eq!(load_race(&json_path).unwrap(), race);
}

#[test]
fn load_race_refuses_missing_odd_and_oversized_files() {
    assert_error(load_race(Path::new("/nonexistent/race.ron")), "file", "cannot read");
    assert_error(load_race(&scratch_file("race.txt", b"")), "file", "unknown extension");
    assert_error(load_race(&scratch_file("bad.ron", &[0xff, 0xfe])), "file", "UTF-8");
    let huge = vec![b' '; 16 * 1024 * 1024 + 1];
    let huge_path = scratch_file("huge.js", &huge);
    assert_error(load_race(&huge_path), "file", "larger than 16 MiB");
    std::fs::remove_file(huge_path).unwrap();
    assert_error(parse_race(std::str::from_utf8(&huge).unwrap(), "huge.ron", RaceFormat::Ron), "file", "larger");
}

// ---- validation, one rule at a time ----

fn invalid(change: impl FnOnce(&mut Race)) -> Result<(), RaceError> {
    let mut race = default_race();
    change(&mut race);
    validate(&race, "test.ron")
}

/// A square building in the empty north-west corner of the default race.
fn square(side: f32, height: f32) -> Building {
    let corners = [(0.0, 0.0), (side, 0.0), (side, -side), (0.0, -side)];
    Building { footprint: corners.map(|(x, z)| Vec3::new(-90.0 + x, 0.0, 90.0 + z)).to_vec(), heights: vec![height; 4] }
}

#[test]
fn validation_rejects_non_finite_numbers_where_they_are() {
    assert_error(invalid(|r| r.track.left[3].x = f32::NAN), "track.left[3]", "finite");
    assert_error(invalid(|r| r.buildings[0].footprint[1].z = f32::INFINITY), "buildings[0].footprint[1]", "finite");
    assert_error(invalid(|r| r.tunnels[0].height = f32::NAN), "tunnels[0].height", "finite");
    assert_error(invalid(|r| r.area_lights[1].frame.x_axis.y = f32::NEG_INFINITY), "area_lights[1].frame", "finite");
    assert_error(invalid(|r| r.start.heading = f32::NAN), "start.heading", "finite");
    assert_error(invalid(|r| r.bbox.max.y = f32::INFINITY), "bbox.max", "finite");
    assert_error(invalid(|r| r.car.mass = f32::NAN), "car.mass", "finite");
}

#[test]
fn validation_rejects_bad_curbs() {
    assert_error(invalid(|r| _ = r.track.right.pop()), "track", "must pair up");
    assert_error(
        invalid(|r| {
            r.track.left.truncate(2);
            r.track.right.truncate(2);
        }),
        "track.left",
        "at least 3",
    );
    assert_error(
        invalid(|r| r.track.right[5] = r.track.left[5] + Vec3::X * 0.1),
        "track.left[5]",
        "at least 0.5 m wide",
    );
    assert_error(invalid(|r| _ = r.tunnels[0].left.pop()), "tunnels[0]", "must pair up");
    assert_error(invalid(|r| r.tunnels[0].right[2] = r.tunnels[0].left[2]), "tunnels[0].left[2]", "wide");
}

#[test]
fn validation_rejects_bad_footprints() {
    assert_error(
        invalid(|r| {
            r.buildings[0].footprint.pop();
            r.buildings[0].footprint.pop();
            r.buildings[0].heights.truncate(2);
        }),
        "buildings[0].footprint",
        "at least 3 corners",
    );
    assert_error(
        invalid(|r| {
            let b = &mut r.buildings[0];
            b.footprint.insert(1, b.footprint[0]);
            b.heights.push(b.heights[0]);
        }),
        "buildings[0].footprint[1]",
        "repeats corner 0",
    );
    assert_error(
        invalid(|r| {
            let b = &mut r.buildings[0];
            b.footprint = vec![Vec3::new(-90.0, 0.0, 90.0), Vec3::new(-85.0, 0.0, 90.0), Vec3::new(-80.0, 0.0, 90.0)];
            b.heights = vec![5.0; 3];
        }),
        "buildings[0].footprint",
        "next to nothing",
    );
    assert_error(
        invalid(|r| {
            // A bow tie with unequal lobes, so that its area does not cancel out.
            let corners = [(-90.0, 80.0), (-80.0, 80.0), (-90.0, 88.0), (-78.0, 90.0)];
            r.buildings[0].footprint = corners.map(|(x, z)| Vec3::new(x, 0.0, z)).to_vec();
        }),
        "buildings[0].footprint",
        "crosses",
    );
    assert_error(invalid(|r| _ = r.buildings[2].heights.pop()), "buildings[2].heights", "one per corner");
    let too_many = |r: &mut Race| {
        r.buildings[0].footprint = (0..2000).map(|i| Vec3::new((i as f32).cos(), 0.0, (i as f32).sin())).collect();
    };
    assert_error(invalid(too_many), "buildings[0].footprint", "at most 1024");
}

#[test]
fn validation_rejects_non_positive_heights() {
    assert_error(invalid(|r| r.buildings[1].heights[2] = 0.0), "buildings[1].heights[2]", "positive");
    assert_error(invalid(|r| r.trees[4].height = -3.0), "trees[4].height", "positive");
    assert_error(invalid(|r| r.lamps[0].height = 0.0), "lamps[0].height", "positive");
    assert_error(invalid(|r| r.tunnels[0].height = -1.0), "tunnels[0].height", "positive");
}

#[test]
fn validation_rejects_elements_outside_the_bbox() {
    assert_error(invalid(|r| r.track.left[0].x += 150.0), "track.left[0]", "outside the bbox");
    assert_error(invalid(|r| r.tunnels[0].height = 30.0), "tunnels[0].height", "outside");
    assert_error(invalid(|r| r.buildings[0] = square(8.0, 25.0)), "buildings[0].heights[0]", "outside");
    assert_error(invalid(|r| r.buildings[0].footprint[1].x = 130.0), "buildings[0].footprint[1]", "outside");
    assert_error(invalid(|r| r.trees[0].height = 100.0), "trees[0].height", "outside");
    assert_error(invalid(|r| r.lamps[0].position.z = -101.0), "lamps[0].position", "outside");
    assert_error(invalid(|r| r.area_lights[0].size = [500.0, 1.0]), "area_lights[0].frame", "outside");
    assert_error(invalid(|r| r.start.position.y = -1.0), "start.position", "outside");
    assert_error(invalid(|r| r.photographer_position.x = 120.0), "photographer_position", "outside");
    assert_error(invalid(|r| r.observer_position.z = 120.0), "observer_position", "outside");
    assert_error(invalid(|r| r.observer_position.y = -5.0), "observer_position", "outside");
    invalid(|r| r.observer_position.y = 500.0).expect("the observer may start above the bbox");
    invalid(|r| r.track.left[0].x = r.bbox.max.x + 0.01).expect("a small tolerance");
    assert_error(invalid(|r| r.bbox.min.x = 200.0), "bbox", "above max");
}

#[test]
fn validation_measures_road_width_seen_from_above() {
    // One curb a metre above the other is 1 m apart in 3D but leaves no road.
    assert_error(invalid(|r| r.track.right[5] = r.track.left[5] + Vec3::Y), "track.left[5]", "seen from above");
    assert_error(
        invalid(|r| r.tunnels[0].right[3] = r.tunnels[0].left[3] + Vec3::new(0.1, 2.0, 0.0)),
        "tunnels[0].left[3]",
        "at least 0.5 m wide",
    );
    invalid(|r| r.track.right[5].y += 3.0).expect("a sloping road is fine");
}

#[test]
fn validation_rejects_curbs_swapped_on_some_pairs() {
    let swap = |left: &mut [Vec3], right: &mut [Vec3], i: usize| std::mem::swap(&mut left[i], &mut right[i]);
    assert_error(
        invalid(|r| swap(&mut r.track.left, &mut r.track.right, 7)),
        "track.left[7]",
        "other way round from most pairs",
    );
    assert_error(
        invalid(|r| {
            for i in [20, 21, 22] {
                swap(&mut r.track.left, &mut r.track.right, i);
            }
        }),
        "track.left[20]",
        "the curbs cross",
    );
    let tunnel = |r: &mut Race| {
        let tunnel = &mut r.tunnels[0];
        swap(&mut tunnel.left, &mut tunnel.right, 0);
    };
    assert_error(invalid(tunnel), "tunnels[0].left[0]", "other way round");
    // Only a side that disagrees with the rest is an error: a race driven the other way round,
    // all curbs swapped, draws fine (the road mesh turns its triangles up either way).
    invalid(|r| std::mem::swap(&mut r.track.left, &mut r.track.right)).expect("consistently swapped curbs");
}

#[test]
fn validation_rejects_curb_segments_that_cross() {
    // Seen from above: a strip going +x that doubles back at its middle pair. Every pair lies the
    // right way round for the road's local direction there, but the first quad's curbs cross.
    let points = |xz: [(f32, f32); 3]| xz.map(|(x, z)| Vec3::new(x, 0.0, z)).to_vec();
    let doubling_back = Tunnel {
        left: points([(0.0, -4.0), (10.0, 6.0), (-5.0, 4.0)]),
        right: points([(0.0, 4.0), (10.0, -6.0), (-5.0, -4.0)]),
        height: 5.0,
    };
    assert_error(invalid(|r| r.tunnels[0] = doubling_back), "tunnels[0].left[0]", "must not cross");
}

#[test]
fn validation_rejects_repeated_curb_points() {
    assert_error(
        invalid(|r| {
            r.track.left.insert(6, r.track.left[5]);
            r.track.right.insert(6, r.track.right[5]);
        }),
        "track.left[6]",
        "repeats point 5",
    );
    // The track is a loop, so a last pair repeating the first (as the book's files have it,
    // which the importer drops) is a repeat too.
    let n = default_race().track.left.len();
    assert_error(
        invalid(|r| {
            r.track.left.push(r.track.left[0]);
            r.track.right.push(r.track.right[0]);
        }),
        "track.left[0]",
        &format!("repeats point {n}"),
    );
    // Straight above is the same point of the ground.
    assert_error(
        invalid(|r| {
            let tunnel = &mut r.tunnels[0];
            tunnel.right[3] = tunnel.right[2] + Vec3::Y;
        }),
        "tunnels[0].right[3]",
        "repeats point 2",
    );
}

#[test]
fn validation_rejects_car_constants_that_make_the_simulation_diverge() {
    assert_error(invalid(|r| r.car.mass = 1e-30), "car.mass", "at least 0.001 kg");
    assert_error(invalid(|r| r.car.linear_friction = 1000.0), "car.linear_friction", "needs it below 1");
    // Braking adds its friction: 1 + 59 per 1/60 s step on 1 kg removes the whole speed.
    assert_error(invalid(|r| r.car.braking_friction = 59.0), "car.linear_friction", "with car.braking_friction");
    invalid(|r| r.car.braking_friction = 58.0).expect("just below the limit");
    for (name, change) in [
        ("car.forward_force", (|r: &mut Race| r.car.forward_force = 1e5) as fn(&mut Race)),
        ("car.backward_force", |r| r.car.backward_force = 2e4),
        ("car.steer_rate", |r| r.car.steer_rate = 1e30),
        ("car.braking_friction", |r| r.car.braking_friction = 1e5),
    ] {
        assert_error(invalid(change), name, "at most 10000");
    }
    assert_error(invalid(|r| r.car.steer_rate = -1.0), "car.steer_rate", "negative");
}

#[test]
fn validation_rejects_coordinates_too_large_for_f32_rendering() {
    let far_track = |r: &mut Race| {
        r.bbox = Aabb { min: Vec3::splat(-1e30), max: Vec3::splat(1e30) };
        for p in r.track.left.iter_mut().chain(&mut r.track.right) {
            p.x += 4e29;
        }
    };
    assert_error(invalid(far_track), "track.left[0]", "beyond ±100000 m");
    assert_error(invalid(|r| r.bbox.min.x = -1e30), "bbox.min", "beyond");
    assert_error(invalid(|r| r.observer_position.y = 2e5), "observer_position", "beyond");
    assert_error(invalid(|r| r.area_lights[0].frame.y_axis.y = 1e6), "area_lights[0].frame", "beyond");
    assert_error(
        invalid(|r| r.bbox = Aabb { min: Vec3::new(-6e4, 0.0, -100.0), max: Vec3::new(6e4, 20.0, 100.0) }),
        "bbox",
        "at most 100000 m on each axis",
    );
    invalid(|r| r.bbox.max.x = 9e4).expect("a large but representable bbox");
}

#[test]
fn validation_caps_element_counts() {
    let tree = Tree { position: Vec3::new(-90.0, 0.0, -90.0), height: 5.0 };
    invalid(|r| r.trees = vec![tree; MAX_TREES]).expect("as many trees as allowed");
    assert_error(invalid(|r| r.trees = vec![tree; MAX_TREES + 1]), "trees", "at most 20000");
    assert_error(invalid(|r| r.lamps = vec![r.lamps[0]; MAX_LAMPS + 1]), "lamps", "at most 20000");
    assert_error(invalid(|r| r.area_lights = vec![r.area_lights[0]; MAX_AREA_LIGHTS + 1]), "area_lights", "at most");
    assert_error(invalid(|r| r.tunnels = vec![r.tunnels[0].clone(); MAX_TUNNELS + 1]), "tunnels", "at most 1000");
    assert_error(invalid(|r| r.buildings = vec![square(4.0, 5.0); MAX_BUILDINGS + 1]), "buildings", "at most");
    let long_curbs = |r: &mut Race| {
        r.track.left.resize(MAX_CURB_PAIRS + 1, Vec3::ZERO);
        r.track.right.resize(MAX_CURB_PAIRS + 1, Vec3::ZERO);
    };
    assert_error(invalid(long_curbs), "track", "at most 100000");
    // The tunnels share the track's budget; the one that exceeds it is named.
    let long_tunnel = |r: &mut Race| {
        let room = MAX_CURB_PAIRS - r.track.left.len() - r.tunnels[0].left.len();
        let mut tunnel = r.tunnels[0].clone();
        tunnel.left.resize(room + 1, Vec3::ZERO);
        r.tunnels.push(tunnel);
    };
    assert_error(invalid(long_tunnel), "tunnels[1]", "curb pairs with the track and the tunnels before it");
    let many_corners = |r: &mut Race| {
        let mut big = square(4.0, 5.0);
        big.footprint.resize(MAX_FOOTPRINT_CORNERS, Vec3::ZERO);
        r.buildings = vec![big; MAX_FOOTPRINT_CORNERS_IN_ALL / MAX_FOOTPRINT_CORNERS + 1];
    };
    let last = MAX_FOOTPRINT_CORNERS_IN_ALL / MAX_FOOTPRINT_CORNERS;
    assert_error(invalid(many_corners), &format!("buildings[{last}].footprint"), "corners with the buildings");
}

#[test]
fn loading_normalises_any_finite_sun_direction() {
    for (given, expected) in [
        ("(1e30, 1e30, 0.0)", Vec3::new(1.0, 1.0, 0.0).normalize()),
        ("(0.0, 3e-30, 4e-30)", Vec3::new(0.0, 0.6, 0.8)),
        ("(0.0, 2.0, 0.0)", Vec3::Y),
    ] {
        let text =
            DEFAULT_RON.replacen("sun_direction: (0.4319, 0.8639, 0.2592)", &format!("sun_direction: {given}"), 1);
        assert_ne!(text, DEFAULT_RON);
        let loaded = parse_race(&text, "sun.ron", RaceFormat::Ron).unwrap_or_else(|e| panic!("{given}: {e}"));
        let sun = loaded.weather.sun_direction;
        assert!(sun.distance(expected) < 1e-6, "{given} loaded as {sun}");
    }
    // A race built in code bypasses the loaders, so validation checks the promise itself.
    assert_error(
        invalid(|r| r.weather.sun_direction = Vec3::new(1e30, 1e30, 0.0)),
        "weather.sun_direction",
        "unit vector",
    );
}

#[test]
fn validation_rejects_bad_weather() {
    assert_error(invalid(|r| r.weather.sun_direction = Vec3::ZERO), "weather.sun_direction", "no length");
    assert_error(invalid(|r| r.weather.cloud_density = 1.5), "weather.cloud_density", "[0, 1]");
    assert_error(invalid(|r| r.weather.rain_strength = -0.1), "weather.rain_strength", "[0, 1]");
}

#[test]
fn validation_rejects_bad_area_lights_and_cars() {
    assert_error(invalid(|r| r.area_lights[2].size[1] = 0.0), "area_lights[2].size", "positive");
    assert_error(invalid(|r| r.area_lights[0].color[0] = -0.5), "area_lights[0].color", "negative");
    assert_error(invalid(|r| r.area_lights[0].frame.x_axis.w = 0.5), "area_lights[0].frame", "bottom row");
    assert_error(invalid(|r| r.car.mass = 0.0), "car.mass", "positive");
    assert_error(invalid(|r| r.car.forward_force = -1.0), "car.forward_force", "negative");
    assert_error(invalid(|r| r.car.linear_friction = -1.0), "car.linear_friction", "negative");
}

#[test]
fn loading_turns_clockwise_footprints_counter_clockwise_with_their_heights() {
    let mut race = default_race();
    let original = race.buildings[1].clone();
    race.buildings[1].footprint.reverse();
    race.buildings[1].heights.reverse();
    assert!(signed_area_xz(&race.buildings[1].footprint) < 0.0);
    let loaded = parse_race(&to_ron(&race), "cw.ron", RaceFormat::Ron).unwrap();
    let building = &loaded.buildings[1];
    assert!(signed_area_xz(&building.footprint) > 0.0);
    for (corner, height) in building.footprint.iter().zip(&building.heights) {
        let i = original.footprint.iter().position(|c| c == corner).unwrap();
        assert_eq!(*height, original.heights[i]);
    }
}

#[test]
fn parse_book_race_alone_does_not_validate() {
    let text = with_book("cloudDensity : 0", "cloudDensity : 7");
    assert_eq!(parse_book_race(&text, "small.js").unwrap().weather.cloud_density, 7.0);
    assert_error(parse_book(&text), "weather.cloud_density", "[0, 1]");
}
