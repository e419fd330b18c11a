//! The `nvmc` binary from the outside: exit codes, one-line errors, and the files it leaves.
//!
//! Rendering needs a GPU adapter; on machines without one, run with Mesa lavapipe and
//! `WGPU_BACKEND=vulkan` (CI does). The tests only inherit the environment.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A fresh folder under the system temp dir, removed when dropped.
struct Scratch {
    path: PathBuf,
}

impl Scratch {
    fn new(test_name: &str) -> Scratch {
        let path = std::env::temp_dir().join(format!("nvmc-cli-test-{}-{test_name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).unwrap_or_else(|e| panic!("cannot create {}: {e}", path.display()));
        Scratch { path }
    }

    fn join(&self, name: &str) -> PathBuf {
        self.path.join(name)
    }

    fn write(&self, name: &str, contents: &str) -> PathBuf {
        let path = self.join(name);
        std::fs::write(&path, contents).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
        path
    }

    /// The names in the folder, hidden ones included.
    fn listing(&self) -> BTreeSet<String> {
        std::fs::read_dir(&self.path)
            .unwrap_or_else(|e| panic!("cannot list {}: {e}", self.path.display()))
            .map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned())
            .collect()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

/// Runs nvmc without RUST_LOG, whose log lines would join the one error line on stderr.
fn nvmc<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nvmc")).args(args).env_remove("RUST_LOG").output().expect("the nvmc binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn path_arg(path: &Path) -> String {
    path.to_str().expect("temp paths are UTF-8").to_owned()
}

fn default_race_text() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/default-race.ron");
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {path}: {e}"))
}

/// Renders a small frame with `extra` flags and checks the PNG that comes out.
fn render_ok(test_name: &str, extra: &[&str]) -> Output {
    let scratch = Scratch::new(test_name);
    let out = scratch.join("frame.png");
    let mut args = vec!["render".to_owned(), "--size".into(), "64x48".into(), "--out".into(), path_arg(&out)];
    args.extend(extra.iter().map(|s| s.to_string()));
    let output = nvmc(&args);
    assert!(output.status.success(), "{args:?} failed with {}: {}", output.status, text(&output.stderr));
    let image = image::open(&out).unwrap_or_else(|e| panic!("{args:?}: {} does not decode: {e}", out.display()));
    assert_eq!((image.width(), image.height()), (64, 48), "{args:?}");
    assert_eq!(scratch.listing(), BTreeSet::from(["frame.png".to_owned()]), "{args:?} left other files");
    output
}

/// Checks exit code 2 and a single `error:` line on stderr that contains every one of `needles`.
fn assert_input_error(case: &str, output: &Output, needles: &[&str]) {
    let stderr = text(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{case}: exit status {}, stderr: {stderr}", output.status);
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{case}: stderr must be one line, is: {stderr}");
    assert!(lines[0].starts_with("error:"), "{case}: {stderr}");
    for needle in needles {
        assert!(lines[0].contains(needle), "{case}: the error does not mention '{needle}': {stderr}");
    }
}

/// Runs `render` into a fresh folder with `bad` flags after a valid `--out`, and checks the error
/// and that the folder holds afterwards exactly what `setup` put there.
fn assert_render_rejected(case: &str, setup: impl FnOnce(&Scratch) -> Vec<String>, needles: &[&str]) {
    let scratch = Scratch::new(case);
    let bad = setup(&scratch);
    let before = scratch.listing();
    let mut args = vec!["render".to_owned(), "--size".into(), "64x48".into(), "--out".into()];
    args.push(path_arg(&scratch.join("frame.png")));
    args.extend(bad);
    let output = nvmc(&args);
    assert_input_error(case, &output, needles);
    assert_eq!(scratch.listing(), before, "{case}: the output folder changed");
}

fn just_flags(list: &[&str]) -> impl FnOnce(&Scratch) -> Vec<String> {
    let list: Vec<String> = list.iter().map(|s| s.to_string()).collect();
    move |_| list
}

#[test]
fn renders_a_png_of_the_requested_size() {
    let output = render_ok("default", &[]);
    assert!(text(&output.stdout).contains("wrote "), "{}", text(&output.stdout));
}

/// A headless render needs no window system. Without XDG_RUNTIME_DIR, where Wayland's socket
/// lives, anything that still reaches for a compositor (Mesa's device-select Vulkan layer did)
/// makes libwayland print an `error:` line although the render succeeds.
#[test]
fn renders_without_a_window_system_and_prints_no_error() {
    let scratch = Scratch::new("no-xdg-runtime-dir");
    let out = scratch.join("frame.png");
    let output = Command::new(env!("CARGO_BIN_EXE_nvmc"))
        .args(["render", "--size", "64x36", "--out", &path_arg(&out)])
        .env_remove("RUST_LOG")
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .expect("the nvmc binary runs");
    let stderr = text(&output.stderr);
    assert!(output.status.success(), "failed with {}: {stderr}", output.status);
    assert!(!stderr.lines().any(|line| line.starts_with("error:")), "a successful render printed: {stderr}");
    assert!(out.is_file(), "no {}", out.display());
}

#[test]
fn every_camera_renders() {
    for camera in ["top", "chase", "photographer", "observer", "driver"] {
        render_ok(&format!("camera-{camera}"), &["--camera", camera, "--time", "2"]);
    }
}

#[test]
fn multisampling_renders() {
    render_ok("msaa4", &["--msaa", "4", "--camera", "driver"]);
}

#[test]
fn explain_prints_the_frame_plan_with_the_cockpit_only_for_the_driver() {
    let driver = text(&render_ok("explain-driver", &["--camera", "driver", "--explain"]).stdout);
    assert!(driver.contains("frame plan") && driver.contains("total:"), "{driver}");
    assert!(driver.contains("CockpitMask") && driver.contains("stencil"), "{driver}");
    // The full look's rear-view mirror (book §7.6): a pass from the mirrored camera into a kept
    // texture, mirrored lit draws, and the glass drawn masked by the cabin.
    for needle in [
        "mirror: the rear-view mirror, 256² texels, 1 sample(s), rendered this frame",
        // Its view follows the sun's shadow views.
        "\"mirror\": eye at",
        "\"mirror\": 256x256 Rgba16Float, kept across frames",
        "pass \"mirror\" (view ",
        ", mirrored)",
        "Mirror(tone-mapped aces, masked) glass showing texture",
    ] {
        assert!(driver.contains(needle), "missing {needle:?} in: {driver}");
    }

    let chase = text(&render_ok("explain-chase", &["--camera", "chase", "--explain"]).stdout);
    assert!(chase.contains("frame plan") && chase.contains("total:"), "{chase}");
    assert!(!chase.contains("CockpitMask") && !chase.to_lowercase().contains("stencil"), "{chase}");

    // Views, textures with their bytes, and passes with what each writes and reads: at four
    // samples the lit pass resolves into an HDR texture that the tone-mapping pass reads.
    let kept =
        text(&render_ok("explain-msaa", &["--msaa", "4", "--mirror", "off", "--shadows", "off", "--explain"]).stdout);
    for needle in [
        "view 0 \"main\"",
        "texture 0 \"sky cube\": 128x128 Rgba16Float, kept across frames, 6 mip(s), 6 layer(s)",
        "texture 2 \"hdr colour\": 64x48 (frame-sized) Rgba16Float",
        "MiB",
        "pass \"sky +X\" (screen space)",
        "writes colour layer 0 level 0 of texture 0 \"sky cube\"",
        "writes colour layer 5 level 5 of texture 0 \"sky cube\"",
        "SkyMip face -Z level 5 from level 4",
        "pass \"lit\" (view 0 \"main\")",
        "reads texture 0 \"sky cube\"",
        "Sky(linear) from texture 0 \"sky cube\"",
        "resolved into texture 2 \"hdr colour\"",
        "pass \"tonemap\" (screen space)",
        "reads texture 2 \"hdr colour\"",
        "writes colour the output",
    ] {
        assert!(kept.contains(needle), "missing {needle:?} in: {kept}");
    }
    let fused = text(&render_ok("explain-fused", &["--explain"]).stdout);
    assert!(!fused.contains("tonemap") && fused.contains("tone-mapped"), "one pass tone-maps at one sample: {fused}");
    // The full look's sun shadows (book chapter 8): the cascades and the car's map rendered into
    // the layers of one kept texture before the lit pass, which reads it; the car's map clears
    // only its corner of its layer.
    for needle in [
        "shadows: maps, 3 cascade(s) and the car's map, 2048² depth32, filter hw2x2",
        "\"sun shadow\": 2048x2048 Depth32Float, kept across frames, 1 mip(s), 4 layer(s)",
        "pass \"sun cascade 0\" (view 1 \"sun cascade 0\")",
        "writes depth layer 0 level 0 of texture 0 \"sun shadow\" (clear, store)",
        "writes depth layer 3 level 0 of texture 0 \"sun shadow\" (load, store)",
        "CornerClear top-left 0.25 of the layer (far depth)",
        "ShadowCaster(depth, slope bias 1.5) CarBody",
        // The car's draws are named by its file's materials.
        "CarBody body_paint (Car space",
        "CarBody glass (Car space",
        "reads texture 0 \"sun shadow\"",
        "sun shadow hw2x2",
    ] {
        assert!(fused.contains(needle), "missing {needle:?} in: {fused}");
    }
    let book =
        text(&render_ok("explain-book-shadow", &["--shadows", "book", "--shadow-format", "rgba8", "--explain"]).stdout);
    for needle in ["\"sun shadow\": 4096x4096 Rgba8Unorm", "ShadowCaster(RGBA8 digits", "sun shadow RGBA8 single × 0.6"]
    {
        assert!(book.contains(needle), "missing {needle:?} in: {book}");
    }
}

#[test]
fn renders_the_book_race() {
    let book = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/nvmc-book"));
    if !book.is_dir() {
        eprintln!("note: {} is missing; skipping the book race", book.display());
        return;
    }
    let race = path_arg(&book.join("race-chapter4.js"));
    render_ok("book-chapter4", &["--race", &race, "--camera", "top"]);
}

#[test]
fn same_arguments_give_identical_files() {
    let scratch = Scratch::new("identical");
    let render_to = |name: &str| {
        let out = scratch.join(name);
        let args = ["render", "--size", "64x48", "--msaa", "4", "--time", "3.5", "--out", &path_arg(&out)];
        let output = nvmc(&args);
        assert!(output.status.success(), "{args:?}: {}", text(&output.stderr));
        std::fs::read(&out).unwrap_or_else(|e| panic!("cannot read {}: {e}", out.display()))
    };
    assert!(render_to("first.png") == render_to("second.png"), "two runs with the same arguments differ");
}

#[test]
fn no_arguments_print_usage() {
    let output = nvmc::<&str>(&[]);
    assert!(output.status.success(), "{}", output.status);
    let stdout = text(&output.stdout);
    assert!(stdout.contains("Usage:") && stdout.contains("nvmc render"), "{stdout}");
}

#[test]
fn unknown_command_is_rejected() {
    assert_input_error("unknown command", &nvmc(&["fly"]), &["fly"]);
}

#[test]
fn bad_flags_are_rejected_by_name() {
    let cases: &[(&str, &[&str], &str)] = &[
        ("size-zero", &["--size", "0x5"], "--size"),
        ("size-huge", &["--size", "99999x5"], "--size"),
        ("size-word", &["--size", "abc"], "--size"),
        ("msaa-2", &["--msaa", "2"], "--msaa"),
        ("camera-unknown", &["--camera", "drone"], "drone"),
        ("time-negative", &["--time", "-1"], "--time"),
        ("time-nan", &["--time", "nan"], "--time"),
        ("time-huge", &["--time", "1e9"], "--time"),
        ("unknown-flag", &["--bogus"], "--bogus"),
        ("missing-value-last", &["--race"], "--race"),
        ("missing-value-before-flag", &["--camera", "--explain"], "--camera"),
    ];
    for &(case, bad, needle) in cases {
        assert_render_rejected(case, just_flags(bad), &[needle]);
    }
}

#[test]
fn out_must_be_a_png_in_an_existing_folder() {
    assert_render_rejected(
        "out-jpg",
        |scratch| vec!["--out".into(), path_arg(&scratch.join("frame.jpg"))],
        &["--out", "frame.jpg"],
    );
    assert_render_rejected(
        "out-missing-folder",
        |scratch| vec!["--out".into(), path_arg(&scratch.join("missing/frame.png"))],
        &["--out", "missing"],
    );
}

#[test]
fn bad_race_files_are_rejected_naming_the_file() {
    let missing = |scratch: &Scratch| vec!["--race".into(), path_arg(&scratch.join("absent.ron"))];
    assert_render_rejected("race-missing", missing, &["absent.ron"]);

    let directory = |scratch: &Scratch| {
        let folder = scratch.join("folder.ron");
        std::fs::create_dir(&folder).unwrap();
        vec!["--race".into(), path_arg(&folder)]
    };
    assert_render_rejected("race-directory", directory, &["folder.ron"]);

    let race = default_race_text();
    let first_number = "(83.9164, 0.0, 0.8134)";
    assert!(race.contains(first_number), "the default race's first curb point moved; update this test");
    let with_nan = race.replacen(first_number, "(NaN, 0.0, 0.8134)", 1);
    let nan = |scratch: &Scratch| vec!["--race".into(), path_arg(&scratch.write("nan.ron", &with_nan))];
    assert_render_rejected("race-nan", nan, &["nan.ron", "track.left[0]"]);

    let name_line = "name: \"default\",";
    assert!(race.contains(name_line), "the default race's name line moved; update this test");
    let with_unknown_key = race.replacen(name_line, "name: \"default\", pit_lane: 3,", 1);
    let unknown_key = |scratch: &Scratch| vec!["--race".into(), path_arg(&scratch.write("key.ron", &with_unknown_key))];
    assert_render_rejected("race-unknown-key", unknown_key, &["key.ron", "pit_lane"]);

    let half_the_lines = race.lines().count() / 2;
    let truncated: String = race.lines().take(half_the_lines).map(|line| format!("{line}\n")).collect();
    let cut = |scratch: &Scratch| vec!["--race".into(), path_arg(&scratch.write("cut.ron", &truncated))];
    assert_render_rejected("race-truncated", cut, &["cut.ron"]);
}

#[test]
fn every_car_renders() {
    render_ok("car-box", &["--car", "box"]);
    render_ok("car-default", &["--car", "default"]);
    let model = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/car.glb");
    render_ok("car-file", &["--car", model]);
}

#[test]
fn bad_car_models_are_rejected_naming_the_file() {
    let missing = |scratch: &Scratch| vec!["--car".into(), path_arg(&scratch.join("absent.glb"))];
    assert_render_rejected("car-missing", missing, &["absent.glb"]);

    let model = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/car.glb")).expect("our car");
    let truncated = move |scratch: &Scratch| {
        let path = scratch.join("cut.glb");
        std::fs::write(&path, &model[..model.len() / 2]).unwrap();
        vec!["--car".into(), path_arg(&path)]
    };
    assert_render_rejected("car-truncated", truncated, &["cut.glb"]);

    let escaping = |scratch: &Scratch| {
        let gltf = r#"{"asset":{"version":"2.0"},"buffers":[{"uri":"../outside.bin","byteLength":4}]}"#;
        vec!["--car".into(), path_arg(&scratch.write("escape.gltf", gltf))]
    };
    assert_render_rejected("car-escape", escaping, &["escape.gltf", "buffers[0]"]);

    // A map on a third uv set, which nothing draws, and a map image that is not an image.
    let material_map = |texture: &'static str, image: &'static [u8]| {
        move |scratch: &Scratch| {
            std::fs::write(scratch.join("paint.png"), image).unwrap();
            let gltf = format!(
                r#"{{"asset":{{"version":"2.0"}},"images":[{{"uri":"paint.png"}}],"textures":[{{"source":0}}],
                    "materials":[{{"pbrMetallicRoughness":{{"baseColorTexture":{texture}}}}}]}}"#
            );
            vec!["--car".into(), path_arg(&scratch.write("maps.gltf", &gltf))]
        }
    };
    let png: &'static [u8] = include_bytes!("../../../assets/textures/grass.png");
    let third_set = material_map(r#"{"index":0,"texCoord":2}"#, png);
    assert_render_rejected(
        "car-uv-set",
        third_set,
        &["maps.gltf", "materials[0].pbrMetallicRoughness.baseColorTexture.texCoord"],
    );
    let not_an_image = material_map(r#"{"index":0}"#, b"<svg/>");
    assert_render_rejected("car-map-image", not_an_image, &["maps.gltf", "images[0]"]);
}

/// Renders `flags` at 64×48 and returns the picture's mean channel value, 0..=255.
fn mean_brightness(test_name: &str, flags: &[&str]) -> f64 {
    let scratch = Scratch::new(test_name);
    let out = scratch.join("frame.png");
    let mut args = vec!["render".to_owned(), "--size".into(), "64x48".into(), "--out".into(), path_arg(&out)];
    args.extend(flags.iter().map(|s| s.to_string()));
    let output = nvmc(&args);
    assert!(output.status.success(), "{args:?} failed with {}: {}", output.status, text(&output.stderr));
    let rgb = image::open(&out).unwrap_or_else(|e| panic!("{args:?}: {e}")).to_rgb8();
    rgb.as_raw().iter().map(|&c| f64::from(c)).sum::<f64>() / rgb.as_raw().len() as f64
}

#[test]
fn a_lit_frame_may_turn_edges_off() {
    render_ok("lit-edges-off", &["--edges", "off", "--shading", "phong"]);
}

#[test]
fn every_shading_model_renders() {
    for model in nvmc_scene::material::ShadingModel::ALL {
        render_ok(&format!("shading-{model}"), &["--shading", model.name()]);
    }
}

#[test]
fn bad_lighting_flags_are_rejected_by_name() {
    let cases: &[(&str, &[&str], &str)] = &[
        ("shading-unknown", &["--shading", "toon"], "--shading"),
        ("time-of-day-25", &["--time-of-day", "25:00"], "--time-of-day"),
        ("time-of-day-word", &["--time-of-day", "noon"], "--time-of-day"),
        ("headlights-maybe", &["--headlights", "maybe"], "--headlights"),
        ("area-lights-x", &["--area-lights", "x"], "--area-lights"),
        ("tonemap-x", &["--tonemap", "x"], "--tonemap"),
        ("exposure-zero", &["--exposure", "0"], "--exposure"),
        ("exposure-nan", &["--exposure", "nan"], "--exposure"),
        ("exposure-missing", &["--exposure"], "--exposure"),
    ];
    for &(case, bad, needle) in cases {
        assert_render_rejected(case, just_flags(bad), &[needle]);
    }
    // Edges are a feature of the chapters 2-5 look, which a lighting flag leaves.
    assert_render_rejected(
        "edges-on-lit",
        just_flags(&["--edges", "on", "--shading", "phong"]),
        &["--edges", "--shading"],
    );
    assert_render_rejected(
        "lit-edges-on",
        just_flags(&["--exposure", "2", "--edges", "on"]),
        &["--edges", "--exposure"],
    );
    // play reads the same flags; a bad one fails before any window opens.
    assert_input_error("play-shading", &nvmc(&["play", "--shading", "toon"]), &["--shading", "toon"]);
}

/// `play` with no window system to open a window on: a bad flag must be caught before it tries.
fn play_without_a_display(args: &[String]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nvmc"))
        .arg("play")
        .args(args)
        .env_remove("RUST_LOG")
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("the nvmc binary runs")
}

#[test]
fn play_checks_its_flags_before_opening_a_window() {
    let scratch = Scratch::new("play-flags");
    let frames_and_shot =
        |shot: &str| vec!["--frames".into(), "2".into(), "--screenshot".into(), path_arg(&scratch.join(shot))];
    let cases: Vec<(&str, Vec<String>, Vec<&str>)> = vec![
        ("screenshot-missing-folder", frames_and_shot("missing/shot.png"), vec!["--screenshot", "missing"]),
        ("screenshot-jpg", frames_and_shot("shot.jpg"), vec!["--screenshot", "shot.jpg"]),
        (
            "screenshot-without-frames",
            vec!["--screenshot".into(), path_arg(&scratch.join("shot.png"))],
            vec!["--screenshot", "--frames"],
        ),
        ("frames-zero", vec!["--frames".into(), "0".into()], vec!["--frames"]),
        ("msaa-2", vec!["--msaa".into(), "2".into()], vec!["--msaa"]),
        ("race-missing", vec!["--race".into(), path_arg(&scratch.join("absent.ron"))], vec!["absent.ron"]),
        ("car-missing", vec!["--car".into(), path_arg(&scratch.join("absent.glb"))], vec!["absent.glb"]),
    ];
    for (case, args, needles) in cases {
        assert_input_error(case, &play_without_a_display(&args), &needles);
    }
    assert_eq!(scratch.listing(), BTreeSet::new(), "play left files");
}

#[test]
fn explain_at_night_lists_the_lights_each_draw_evaluates() {
    let night =
        text(&render_ok("explain-night", &["--shading", "phong", "--time-of-day", "23:00", "--explain"]).stdout);
    assert!(night.contains("lights: sun off") && night.contains("shading phong"), "{night}");
    let draws: Vec<&str> = night.lines().filter(|line| line.contains(" space, ")).collect();
    assert!(!draws.is_empty(), "no mesh draws in: {night}");
    for draw in &draws {
        assert!(draw.contains(" light(s): sun 0,"), "a draw evaluates the sun at night: {draw}");
        let count = draw.split("evaluates ").nth(1).and_then(|rest| rest.split(' ').next());
        assert!(count.is_some_and(|n| n.parse::<usize>().is_ok()), "no light count in: {draw}");
    }
    // The headlights are on by default and light what is in front of the car.
    assert!(draws.iter().any(|d| !d.contains(" 0 spot")), "no draw evaluates a headlight: {night}");

    let unlit = text(&render_ok("explain-unlit", &["--look", "book-4.1", "--explain"]).stdout);
    assert!(!unlit.contains("evaluates") && !unlit.contains("lights:"), "unlit frames evaluate no lights: {unlit}");
}

#[test]
fn night_is_darker_than_noon() {
    let noon = mean_brightness("noon", &["--shading", "phong", "--time-of-day", "12:00"]);
    let night = mean_brightness("night", &["--shading", "phong", "--time-of-day", "23:00"]);
    assert!(night < noon * 0.8, "mean brightness at night {night:.1}, at noon {noon:.1}");
}

/// A PNG of `width × height` texels of one colour.
fn png_of(width: u32, height: u32, rgb: [u8; 3]) -> Vec<u8> {
    let image = image::RgbImage::from_pixel(width, height, image::Rgb(rgb));
    let mut bytes = std::io::Cursor::new(Vec::new());
    image.write_to(&mut bytes, image::ImageFormat::Png).expect("encodes");
    bytes.into_inner()
}

/// `--textures DIR` reads the book's file names; what is missing falls back to ours with one
/// note on stderr, and the frame changes where the book's images are used.
#[test]
fn the_book_texture_folder_is_used_by_name() {
    let scratch = Scratch::new("book-textures");
    let folder = scratch.join("textures");
    std::fs::create_dir(&folder).unwrap();
    let ours = mean_brightness("ours", &["--look", "book-7.0", "--camera", "top"]);
    std::fs::write(folder.join("grass_tile_003_col.png"), png_of(8, 8, [250, 250, 250])).unwrap();
    let output = render_ok("book-grass", &["--look", "book-7.0", "--textures", &path_arg(&folder)]);
    let stderr = text(&output.stderr);
    let notes: Vec<&str> = stderr.lines().collect();
    assert_eq!(notes.len(), 1, "one note: {stderr}");
    assert!(notes[0].starts_with("note:") && notes[0].contains("street4.png"), "{stderr}");
    assert!(!notes[0].contains("grass_tile_003_col.png"), "{stderr}");
    let white_grass =
        mean_brightness("white-grass", &["--look", "book-7.0", "--textures", &path_arg(&folder), "--camera", "top"]);
    assert!(white_grass > ours + 40.0, "white grass from above: {white_grass} against {ours}");
}

/// A hostile image, a folder that is not there and a file that is not an image each fail with
/// one error line naming the file, exit 2 and no picture.
#[test]
fn bad_texture_folders_are_rejected_naming_the_file() {
    let not_there = |scratch: &Scratch| vec!["--textures".into(), path_arg(&scratch.join("no-such-folder"))];
    assert_render_rejected("textures-missing", not_there, &["--textures", "no-such-folder"]);
    let hostile = |scratch: &Scratch| {
        let folder = scratch.join("book");
        std::fs::create_dir(&folder).unwrap();
        // A PNG header that claims 100000 × 100000 texels.
        let mut png = png_of(1, 1, [0, 0, 0]);
        png[16..20].copy_from_slice(&100_000u32.to_be_bytes());
        png[20..24].copy_from_slice(&100_000u32.to_be_bytes());
        std::fs::write(folder.join("street4.png"), png).unwrap();
        vec!["--textures".into(), path_arg(&folder)]
    };
    assert_render_rejected("textures-huge", hostile, &["street4.png"]);
    let not_an_image = |scratch: &Scratch| {
        let folder = scratch.join("book");
        std::fs::create_dir(&folder).unwrap();
        std::fs::write(folder.join("facade2.jpg"), "<html>not a photo</html>").unwrap();
        vec!["--textures".into(), path_arg(&folder)]
    };
    assert_render_rejected("textures-text", not_an_image, &["facade2.jpg", "format"]);
    let cut_short = |scratch: &Scratch| {
        let folder = scratch.join("book");
        std::fs::create_dir(&folder).unwrap();
        let png = png_of(64, 64, [10, 200, 30]);
        std::fs::write(folder.join("concreteplane2k.jpg"), &png[..png.len() / 2]).unwrap();
        vec!["--textures".into(), path_arg(&folder)]
    };
    assert_render_rejected("textures-cut", cut_short, &["concreteplane2k.jpg"]);
}
