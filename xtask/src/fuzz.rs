//! `cargo xtask fuzz SECONDS`: every libFuzzer target of `fuzz/` for that long, each seeded with
//! our files and the book's race files, then a table of executions and findings
//! (`target/fuzz.json`). Installs `cargo-fuzz` from crates.io when it is missing; the targets
//! build on the nightly toolchain with AddressSanitizer.

use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};

use crate::workspace_root;

/// The targets of `fuzz/Cargo.toml`, what each reads, and the longest input it is given.
const TARGETS: [(&str, &str, usize); 4] = [
    ("book_race", "the book's .js race files", 1 << 20),
    ("our_race", "our RON (first byte even) and JSON (odd) race files", 1 << 20),
    ("gltf_model", "glTF models, GLB or JSON with data URIs", 1 << 20),
    // Past 64 KiB a PNG or JPEG seed is cut short, which exercises the truncated-file paths and
    // keeps each run in microseconds.
    ("image_decode", "PNG and JPEG texture images", 1 << 16),
];

struct Outcome {
    target: &'static str,
    executions: u64,
    seconds: f64,
    corpus: usize,
    /// The input that crashed it, kept under fuzz/artifacts/.
    crash: Option<String>,
}

pub fn run(seconds: u32, runs: Option<u64>) -> Result<(), String> {
    let root = workspace_root();
    ensure_cargo_fuzz()?;
    let mut outcomes = Vec::new();
    for (target, reads, max_len) in TARGETS {
        let corpus = root.join("target/fuzz-corpus").join(target);
        let seeds = seed(&root, target, &corpus)?;
        let bar = ProgressBar::new_spinner().with_message(format!("{target}: {reads}, {seeds} seed(s)"));
        bar.set_style(ProgressStyle::with_template("{spinner} {msg} {elapsed}").expect("a valid template"));
        bar.enable_steady_tick(std::time::Duration::from_millis(250));
        let started = Instant::now();
        let output = Command::new("cargo")
            .current_dir(root.join("fuzz"))
            .env_remove("RUSTUP_TOOLCHAIN")
            .args(["+nightly", "fuzz", "run", target])
            .arg(&corpus)
            .arg("--")
            .arg(format!("-max_total_time={seconds}"))
            .arg(format!("-max_len={max_len}"))
            .args(["-print_final_stats=1", "-rss_limit_mb=2048"])
            .args(runs.map(|n| format!("-runs={n}")))
            .output()
            .map_err(|e| format!("cannot run cargo +nightly fuzz: {e}"))?;
        bar.finish_and_clear();
        let log = String::from_utf8_lossy(&output.stderr).into_owned();
        let log_path = root.join("target/fuzz-logs").join(format!("{target}.log"));
        std::fs::create_dir_all(log_path.parent().expect("a folder")).map_err(|e| e.to_string())?;
        std::fs::write(&log_path, &log).map_err(|e| format!("{}: {e}", log_path.display()))?;
        let executions = final_stat(&log, "stat::number_of_executed_units");
        let crash = if output.status.success() {
            None
        } else {
            let artifact = log.lines().find_map(|l| l.split_once("Test unit written to ").map(|(_, p)| p.to_owned()));
            match (artifact, executions) {
                (Some(path), _) => Some(path),
                (None, None) => {
                    return Err(format!("{target}: the fuzzer did not run; see {}", log_path.display()));
                }
                (None, Some(_)) => Some(format!("exit {}, see {}", output.status, log_path.display())),
            }
        };
        let outcome = Outcome {
            target,
            executions: executions.unwrap_or(0),
            seconds: started.elapsed().as_secs_f64(),
            corpus: std::fs::read_dir(&corpus).map_or(0, |entries| entries.count()),
            crash,
        };
        println!(
            "{target}: {} executions in {:.0} s, corpus {} inputs, {}",
            outcome.executions,
            outcome.seconds,
            outcome.corpus,
            outcome.crash.as_deref().map_or("no crash".to_owned(), |c| format!("CRASH {c}"))
        );
        outcomes.push(outcome);
    }
    println!("\n| target | executions | corpus | findings |\n|---|---:|---:|---|");
    for o in &outcomes {
        println!("| `{}` | {} | {} | {} |", o.target, o.executions, o.corpus, o.crash.as_deref().unwrap_or("none"));
    }
    let json: Vec<serde_json::Value> = outcomes
        .iter()
        .map(|o| {
            serde_json::json!({"target": o.target, "executions": o.executions, "seconds": o.seconds,
                "corpus": o.corpus, "crash": o.crash})
        })
        .collect();
    let report = root.join("target/fuzz.json");
    std::fs::write(&report, serde_json::to_string_pretty(&json).expect("plain JSON"))
        .map_err(|e| format!("{}: {e}", report.display()))?;
    match outcomes.iter().filter(|o| o.crash.is_some()).count() {
        0 => Ok(()),
        crashed => Err(format!("{crashed} target(s) crashed; the inputs are under fuzz/artifacts/")),
    }
}

/// A `stat::name: value` line of libFuzzer's final statistics.
fn final_stat(log: &str, name: &str) -> Option<u64> {
    log.lines().rev().find_map(|line| line.strip_prefix(name)?.trim_start_matches(':').trim().parse().ok())
}

fn ensure_cargo_fuzz() -> Result<(), String> {
    let present = Command::new("cargo").args(["fuzz", "--version"]).output().is_ok_and(|o| o.status.success());
    if present {
        return Ok(());
    }
    println!("installing cargo-fuzz from crates.io");
    let status = Command::new("cargo")
        .args(["install", "cargo-fuzz", "--locked"])
        .status()
        .map_err(|e| format!("cannot run cargo install: {e}"))?;
    if status.success() { Ok(()) } else { Err("cargo install cargo-fuzz failed".into()) }
}

/// Fills `corpus` with `target`'s seeds (kept between runs, so the corpus grows); returns how
/// many there are. The book's files are read from `../shared` and copied only under `target/`.
fn seed(root: &Path, target: &str, corpus: &Path) -> Result<usize, String> {
    std::fs::create_dir_all(corpus).map_err(|e| format!("{}: {e}", corpus.display()))?;
    let files_in = |folder: PathBuf, extensions: &[&str]| -> Vec<PathBuf> {
        let mut files: Vec<PathBuf> = std::fs::read_dir(folder)
            .into_iter()
            .flatten()
            .flatten()
            .map(|entry| entry.path())
            .filter(|p| p.extension().and_then(|e| e.to_str()).is_some_and(|e| extensions.contains(&e)))
            .collect();
        files.sort();
        files
    };
    let mut seeds: Vec<(String, Vec<u8>)> = Vec::new();
    let read = |path: &Path| std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()));
    let name_of = |path: &Path| path.file_name().map_or(String::new(), |n| n.to_string_lossy().into_owned());
    match target {
        "book_race" => {
            let book = root.join("../shared/nvmc-book");
            if !book.is_dir() {
                println!("note: {} is absent; the book_race target starts from nothing", book.display());
            }
            for path in files_in(book, &["js"]) {
                seeds.push((name_of(&path), read(&path)?));
            }
        }
        "our_race" => {
            let ron = read(&root.join("assets/default-race.ron"))?;
            seeds.push(("default-race.ron".into(), [&[0u8][..], &ron].concat()));
            let json = serde_json::to_vec_pretty(&nvmc_scene::format::default_race()).map_err(|e| e.to_string())?;
            seeds.push(("default-race.json".into(), [&[1u8][..], &json].concat()));
        }
        "gltf_model" => seeds.push(("car.glb".into(), read(&root.join("assets/car.glb"))?)),
        "image_decode" => {
            for path in files_in(root.join("assets/textures"), &["png", "jpg"])
                .into_iter()
                .chain(files_in(root.join("tests/references"), &["png"]).into_iter().take(4))
            {
                seeds.push((name_of(&path), read(&path)?));
            }
            seeds.extend(small_images());
        }
        _ => return Err(format!("no seeds for {target}")),
    }
    for (name, bytes) in &seeds {
        std::fs::write(corpus.join(format!("seed-{name}")), bytes).map_err(|e| format!("{}: {e}", corpus.display()))?;
    }
    Ok(seeds.len())
}

/// Tiny images of the kinds the decoder must take: 1×1, 1×16 16-bit grey, 3×5 with alpha, and
/// an 8×8 JPEG.
fn small_images() -> Vec<(String, Vec<u8>)> {
    let encode = |image: image::DynamicImage, format: image::ImageFormat| {
        let mut bytes = Cursor::new(Vec::new());
        image.write_to(&mut bytes, format).expect("a small image encodes");
        bytes.into_inner()
    };
    let png = image::ImageFormat::Png;
    vec![
        ("1x1.png".into(), encode(image::DynamicImage::new_rgba8(1, 1), png)),
        ("1x16-grey16.png".into(), encode(image::DynamicImage::new_luma16(1, 16), png)),
        ("3x5-alpha.png".into(), encode(image::DynamicImage::new_luma_a8(3, 5), png)),
        ("8x8.jpg".into(), encode(image::DynamicImage::new_rgb8(8, 8), image::ImageFormat::Jpeg)),
    ]
}
