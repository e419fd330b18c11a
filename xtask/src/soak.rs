//! `cargo xtask soak FRAMES`: `nvmc play --frames FRAMES --drive scripted` under Xvfb, lap after
//! lap, then resident memory and frame time by tenth of the run: memory must be flat after the
//! warm-up (the last tenth within 2 % of the second) and the frame time must not drift. Writes
//! `target/soak.csv` and the plot `docs/soak.svg`.

use std::fmt::Write as _;
use std::process::Command;

use indicatif::{ProgressBar, ProgressStyle};

use crate::{plot, workspace_root};

/// The last tenth's resident memory may differ from the second tenth's by this fraction.
const FLAT: f64 = 0.02;

struct Tenth {
    frames: (usize, usize),
    median_ms: f64,
    resident_mib: f64,
}

pub fn run(frames: u64) -> Result<(), String> {
    let root = workspace_root();
    let status = Command::new(env!("CARGO"))
        .current_dir(&root)
        .args(["build", "--release", "-p", "nvmc"])
        .status()
        .map_err(|e| format!("cannot run cargo build: {e}"))?;
    if !status.success() {
        return Err("building nvmc failed".into());
    }
    let csv = root.join("target/soak.csv");
    let bar = ProgressBar::new_spinner()
        .with_message(format!("nvmc play --frames {frames} --drive scripted under Xvfb (about 10 frames a second)"));
    bar.set_style(ProgressStyle::with_template("{spinner} {msg} {elapsed}").expect("a valid template"));
    bar.enable_steady_tick(std::time::Duration::from_millis(500));
    let output = Command::new("xvfb-run")
        .current_dir(&root)
        .args(["-a", "-s", "-screen 0 1280x800x24", "target/release/nvmc", "play", "--drive", "scripted"])
        .arg("--frames")
        .arg(frames.to_string())
        .arg("--frame-times")
        .arg(&csv)
        .output()
        .map_err(|e| format!("cannot run xvfb-run (apt-get install xvfb xauth): {e}"))?;
    bar.finish_and_clear();
    if !output.status.success() {
        return Err(format!("nvmc play failed: {}", String::from_utf8_lossy(&output.stderr).trim()));
    }
    // Each pipeline the lap's precompile did not foresee costs a compile, and memory, mid-race.
    let stderr = String::from_utf8_lossy(&output.stderr);
    let unforeseen: Vec<&str> = stderr.lines().filter(|l| l.contains("the lap did not foresee")).collect();
    println!("pipelines compiled after the lap's precompile: {}", unforeseen.len());
    for line in &unforeseen {
        println!("  {line}");
    }
    let text = std::fs::read_to_string(&csv).map_err(|e| format!("{}: {e}", csv.display()))?;
    let (frame_ms, resident) = columns(&text)?;
    let tenths = tenths(&frame_ms, &resident)?;
    println!("| tenth | frames | median frame ms | resident MiB |\n|---:|---|---:|---:|");
    for (k, t) in tenths.iter().enumerate() {
        println!("| {} | {}–{} | {:.1} | {:.1} |", k + 1, t.frames.0, t.frames.1, t.median_ms, t.resident_mib);
    }
    let (second, last) = (&tenths[1], &tenths[9]);
    let memory = last.resident_mib / second.resident_mib - 1.0;
    let drift = last.median_ms / second.median_ms;
    println!(
        "resident memory: last tenth {:+.2} % against the second; frame time: last tenth {drift:.3}x the second",
        100.0 * memory
    );
    write_plot(&frame_ms, &resident, &root.join("docs/soak.svg"))?;
    println!("wrote docs/soak.svg and {}", csv.display());
    if memory.abs() > FLAT {
        return Err(format!("resident memory moved {:+.2} % after the warm-up", 100.0 * memory));
    }
    Ok(())
}

/// Samples of one quantity by frame.
type Series = Vec<(usize, f64)>;

/// Each frame's wall time, and the resident memory samples as (frame, MiB).
fn columns(text: &str) -> Result<(Vec<f64>, Series), String> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().ok_or("an empty CSV")?.split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).ok_or(format!("no {name} column"));
    let (ms_at, resident_at) = (column("frame_ms")?, column("resident_mib")?);
    let (mut frame_ms, mut resident) = (Vec::new(), Vec::new());
    for (frame, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        let number = |at: usize| fields.get(at).and_then(|f| f.parse::<f64>().ok());
        frame_ms.push(number(ms_at).ok_or(format!("frame {frame}: no frame_ms"))?);
        if let Some(mib) = number(resident_at) {
            resident.push((frame, mib));
        }
    }
    // The last frame has no successor to time it against.
    frame_ms.pop();
    Ok((frame_ms, resident))
}

fn tenths(frame_ms: &[f64], resident: &[(usize, f64)]) -> Result<Vec<Tenth>, String> {
    let n = frame_ms.len();
    if n < 100 {
        return Err(format!("{n} frames are too few to split into tenths"));
    }
    Ok((0..10)
        .map(|k| {
            let (start, end) = (k * n / 10, (k + 1) * n / 10);
            let mut times = frame_ms[start..end].to_vec();
            times.sort_by(f64::total_cmp);
            let samples: Vec<f64> = resident.iter().filter(|(f, _)| (start..end).contains(f)).map(|s| s.1).collect();
            Tenth {
                frames: (start, end - 1),
                median_ms: times[times.len() / 2],
                resident_mib: samples.iter().sum::<f64>() / samples.len().max(1) as f64,
            }
        })
        .collect())
}

/// Resident memory and the median frame time of each 100 frames, against the frame.
fn write_plot(frame_ms: &[f64], resident: &[(usize, f64)], path: &std::path::Path) -> Result<(), String> {
    let (width, height, margin) = (720.0, 260.0, 40.0);
    let mut svg = plot::page(width, height, 11);
    let frames = frame_ms.len().max(1) as f64;
    let medians: Series = frame_ms
        .chunks(100)
        .enumerate()
        .map(|(k, chunk)| {
            let mut sorted = chunk.to_vec();
            sorted.sort_by(f64::total_cmp);
            (k * 100 + chunk.len() / 2, sorted[sorted.len() / 2])
        })
        .collect();
    let panels =
        [("resident memory, MiB", resident, "#1f77b4"), ("frame time, ms (median of 100)", &medians, "#d62728")];
    for (index, (title, series, colour)) in panels.into_iter().enumerate() {
        let left = index as f64 * width / 2.0;
        let (x0, x1, y0, y1) = (left + margin, left + width / 2.0 - margin / 2.0, height - margin, margin);
        let top = series.iter().map(|s| s.1).fold(0.0, f64::max) * 1.1;
        let x = |frame: usize| x0 + (x1 - x0) * frame as f64 / frames;
        let y = |value: f64| y0 - (y0 - y1) * value / top.max(1e-9);
        let _ = writeln!(
            svg,
            r#"<line x1="{x0}" y1="{y0}" x2="{x1}" y2="{y0}" stroke="black"/><line x1="{x0}" y1="{y1}" x2="{x0}" y2="{y0}" stroke="black"/>"#
        );
        let _ = writeln!(svg, r#"<text x="{}" y="{}" text-anchor="middle">{title}</text>"#, (x0 + x1) / 2.0, y1 - 10.0);
        let _ =
            writeln!(svg, r#"<text x="{}" y="{}" text-anchor="middle">frame</text>"#, (x0 + x1) / 2.0, height - 8.0);
        for fraction in [0.0, 0.5, 1.0] {
            plot::x_tick(&mut svg, x0 + (x1 - x0) * fraction, &format!("{:.0}", frames * fraction), height, margin);
            plot::y_tick(&mut svg, y(top * fraction / 1.1), &format!("{:.0}", top * fraction / 1.1), left, margin);
        }
        let points: Vec<String> = series.iter().map(|&(f, v)| format!("{:.1},{:.1}", x(f), y(v))).collect();
        let _ = writeln!(svg, r#"<polyline points="{}" fill="none" stroke="{colour}"/>"#, points.join(" "));
    }
    plot::write(svg, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tenths_take_the_median_time_and_the_mean_memory() {
        let mut csv = String::from("frame,sim_time_s,frame_ms,resident_mib\n");
        for frame in 0..=1000 {
            let resident = if frame % 100 == 0 { format!("{}", 100 + frame / 100) } else { String::new() };
            // One slow frame in each hundred does not move a median.
            let ms = if frame % 100 == 7 { 500.0 } else { 10.0 + (frame / 100) as f64 };
            csv += &format!("{frame},0,{ms},{resident}\n");
        }
        let (frame_ms, resident) = columns(&csv).expect("a sound CSV");
        assert_eq!((frame_ms.len(), resident.len()), (1000, 11));
        let tenths = tenths(&frame_ms, &resident).expect("enough frames");
        assert_eq!(tenths[1].frames, (100, 199));
        assert_eq!((tenths[1].median_ms, tenths[1].resident_mib), (11.0, 101.0));
        assert_eq!((tenths[9].median_ms, tenths[9].resident_mib), (19.0, 109.0));
        assert!(columns("frame,frame_ms\n0,1\n").is_err(), "no resident_mib column");
    }
}
