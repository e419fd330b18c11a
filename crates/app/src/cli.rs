//! Command-line parsing with one-line errors that name the flag.

use std::path::PathBuf;

use nvmc_core::settings::EXPOSURE_RANGE;
use nvmc_core::{AreaMode, DepthPrecision, Lighting, RenderSettings, ToneMapper};
use nvmc_scene::camera::CameraKind;
use nvmc_scene::lights::TimeOfDay;
use nvmc_scene::material::ShadingModel;
use nvmc_scene::world::CarChoice;

pub const USAGE: &str = "usage:
  nvmc render [--race FILE] [--car box|default|FILE] [--camera top|chase|photographer|observer|driver]
              [--time SECONDS] [--size WxH] [--msaa 1|4] [--depth 24|32f] [--reversed-z on|off]
              [--edges on|off] [--out FILE.png] [--explain]
              [--shading flat|gouraud|phong|blinn-phong|cook-torrance|ggx|oren-nayar|minnaert]
              [--time-of-day HH:MM] [--headlights on|off] [--area-lights book|exact]
              [--tonemap clamp|reinhard|aces] [--exposure X]
  nvmc play   [--race FILE] [--car box|default|FILE] [--msaa 1|4] [--frames N --screenshot FILE.png]
              [--shading MODEL] [--time-of-day HH:MM] [--headlights on|off] [--area-lights book|exact]
              [--tonemap clamp|reinhard|aces] [--exposure X]

race files: ours (.ron, .json) or the book's (.js); without --race the built-in default race
lighting (book chapter 6): any of --shading, --time-of-day, --headlights, --area-lights, --tonemap
and --exposure lights the frame in linear HDR; without them it has the chapters 2-5 flat look
cars: the book's chapter-4 box, our glTF car (the default), or a .glb/.gltf file";

/// A bad command line: the message names the flag and what was wrong.
#[derive(Debug, PartialEq)]
pub struct UsageError(pub String);

#[derive(Clone, Debug, PartialEq)]
pub struct RenderArgs {
    pub race: Option<PathBuf>,
    pub car: CarChoice,
    pub camera: CameraKind,
    pub time: f32,
    pub settings: RenderSettings,
    pub out: PathBuf,
    pub explain: bool,
}

#[derive(Clone, Debug, PartialEq)]
pub struct PlayArgs {
    pub race: Option<PathBuf>,
    pub car: CarChoice,
    pub msaa: u32,
    pub frames: Option<u64>,
    pub screenshot: Option<PathBuf>,
    /// The lighting the window starts with; the Lighting panel changes it.
    pub lighting: Option<Lighting>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    Render(RenderArgs),
    Play(PlayArgs),
    Help,
}

/// The largest frame side we accept: lavapipe's 2D texture limit.
const MAX_SIDE: u32 = 16384;
/// The largest frame we accept: its RGBA8 read-back must fit one 256 MiB buffer, WebGPU's default
/// `max_buffer_size`.
const MAX_PIXELS: u64 = 256 * 1024 * 1024 / 4;
/// Longest scripted drive, simulated seconds (an hour of racing).
const MAX_TIME: f32 = 3600.0;

pub fn parse(args: &[String]) -> Result<Command, UsageError> {
    let Some((command, rest)) = args.split_first() else {
        return Ok(Command::Help);
    };
    match command.as_str() {
        "render" => parse_render(rest).map(Command::Render),
        "play" => parse_play(rest).map(Command::Play),
        "help" | "--help" | "-h" => Ok(Command::Help),
        other => Err(UsageError(format!("unknown command '{other}' (expected render or play)"))),
    }
}

/// Walks `--flag value` pairs and lone `--switch`es.
struct Flags<'a> {
    args: std::slice::Iter<'a, String>,
}

impl<'a> Flags<'a> {
    fn next_flag(&mut self) -> Option<&'a str> {
        self.args.next().map(String::as_str)
    }
    fn value(&mut self, flag: &str) -> Result<&'a str, UsageError> {
        match self.args.next() {
            Some(v) if !v.starts_with("--") => Ok(v),
            _ => Err(UsageError(format!("{flag}: missing value"))),
        }
    }
}

fn parse_render(args: &[String]) -> Result<RenderArgs, UsageError> {
    let mut out = RenderArgs {
        race: None,
        car: CarChoice::Default,
        camera: CameraKind::Chase,
        time: 0.0,
        settings: RenderSettings::default(),
        out: PathBuf::from("nvmc.png"),
        explain: false,
    };
    let mut flags = Flags { args: args.iter() };
    while let Some(flag) = flags.next_flag() {
        match flag {
            "--race" => out.race = Some(PathBuf::from(flags.value(flag)?)),
            "--car" => out.car = parse_car(flags.value(flag)?)?,
            "--camera" => out.camera = parse_camera(flags.value(flag)?)?,
            "--time" => out.time = parse_time(flags.value(flag)?)?,
            "--size" => (out.settings.width, out.settings.height) = parse_size(flags.value(flag)?)?,
            "--msaa" => out.settings.msaa = parse_msaa(flags.value(flag)?)?,
            "--depth" => {
                out.settings.depth = match flags.value(flag)? {
                    "24" => DepthPrecision::Fixed24,
                    "32f" => DepthPrecision::Float32,
                    other => return Err(UsageError(format!("--depth: expected 24 or 32f, got '{other}'"))),
                }
            }
            "--reversed-z" => out.settings.reversed_z = parse_switch(flag, flags.value(flag)?)?,
            "--edges" => out.settings.edges = parse_switch(flag, flags.value(flag)?)?,
            "--out" => {
                let path = PathBuf::from(flags.value(flag)?);
                if path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() != Some("png") {
                    return Err(UsageError(format!("--out: '{}' must end in .png", path.display())));
                }
                out.out = path;
            }
            "--explain" => out.explain = true,
            _ if LIGHTING_FLAGS.contains(&flag) => {
                let value = flags.value(flag)?;
                parse_lighting(flag, value, out.settings.lighting.get_or_insert_with(Lighting::default))?
            }
            other => return Err(UsageError(format!("unknown flag '{other}' for render"))),
        }
    }
    Ok(out)
}

/// The flags `parse_lighting` reads; any of them turns lighting on.
const LIGHTING_FLAGS: [&str; 6] =
    ["--shading", "--time-of-day", "--headlights", "--area-lights", "--tonemap", "--exposure"];

/// One lighting flag (book chapter 6) into `lighting`.
fn parse_lighting(flag: &str, value: &str, lighting: &mut Lighting) -> Result<(), UsageError> {
    match flag {
        "--shading" => {
            lighting.model = ShadingModel::parse(value).ok_or_else(|| {
                let names: Vec<&str> = ShadingModel::ALL.iter().map(|m| m.name()).collect();
                UsageError(format!("--shading: expected one of {}, got '{value}'", names.join(", ")))
            })?
        }
        "--time-of-day" => {
            lighting.lights.time_of_day =
                TimeOfDay::parse(value).map_err(|e| UsageError(format!("--time-of-day: {e}")))?
        }
        "--headlights" => lighting.lights.headlights = parse_switch(flag, value)?,
        "--area-lights" => {
            lighting.area = match value {
                "book" => AreaMode::Book,
                "exact" => AreaMode::Exact,
                other => return Err(UsageError(format!("--area-lights: expected book or exact, got '{other}'"))),
            }
        }
        "--tonemap" => {
            lighting.tone_mapper = ToneMapper::parse(value)
                .ok_or_else(|| UsageError(format!("--tonemap: expected clamp, reinhard or aces, got '{value}'")))?
        }
        "--exposure" => {
            lighting.exposure = value.parse::<f32>().ok().filter(|e| EXPOSURE_RANGE.contains(e)).ok_or_else(|| {
                UsageError(format!(
                    "--exposure: expected a number from {} to {}, got '{value}'",
                    EXPOSURE_RANGE.start(),
                    EXPOSURE_RANGE.end()
                ))
            })?
        }
        other => unreachable!("{other} is not a lighting flag"),
    }
    Ok(())
}

fn parse_play(args: &[String]) -> Result<PlayArgs, UsageError> {
    let mut out =
        PlayArgs { race: None, car: CarChoice::Default, msaa: 1, frames: None, screenshot: None, lighting: None };
    let mut flags = Flags { args: args.iter() };
    while let Some(flag) = flags.next_flag() {
        match flag {
            "--race" => out.race = Some(PathBuf::from(flags.value(flag)?)),
            "--car" => out.car = parse_car(flags.value(flag)?)?,
            "--msaa" => out.msaa = parse_msaa(flags.value(flag)?)?,
            "--frames" => {
                let v = flags.value(flag)?;
                out.frames = Some(
                    v.parse::<u64>()
                        .ok()
                        .filter(|n| *n > 0)
                        .ok_or_else(|| UsageError(format!("--frames: expected a positive whole number, got '{v}'")))?,
                );
            }
            "--screenshot" => out.screenshot = Some(PathBuf::from(flags.value(flag)?)),
            _ if LIGHTING_FLAGS.contains(&flag) => {
                let value = flags.value(flag)?;
                parse_lighting(flag, value, out.lighting.get_or_insert_with(Lighting::default))?
            }
            other => return Err(UsageError(format!("unknown flag '{other}' for play"))),
        }
    }
    if out.screenshot.is_some() && out.frames.is_none() {
        return Err(UsageError("--screenshot: needs --frames N (the frame to save)".into()));
    }
    Ok(out)
}

pub fn parse_camera(v: &str) -> Result<CameraKind, UsageError> {
    Ok(match v {
        "top" => CameraKind::Top,
        "chase" => CameraKind::Chase,
        "photographer" => CameraKind::Photographer,
        "observer" => CameraKind::Observer,
        "driver" => CameraKind::Driver,
        other => {
            return Err(UsageError(format!(
                "--camera: expected top, chase, photographer, observer or driver, got '{other}'"
            )));
        }
    })
}

fn parse_car(v: &str) -> Result<CarChoice, UsageError> {
    Ok(match v {
        "box" => CarChoice::Box,
        "default" => CarChoice::Default,
        path if path.to_ascii_lowercase().ends_with(".glb") || path.to_ascii_lowercase().ends_with(".gltf") => {
            CarChoice::File(PathBuf::from(path))
        }
        other => return Err(UsageError(format!("--car: expected box, default or a .glb/.gltf file, got '{other}'"))),
    })
}

fn parse_time(v: &str) -> Result<f32, UsageError> {
    match v.parse::<f32>() {
        Ok(t) if t.is_finite() && (0.0..=MAX_TIME).contains(&t) => Ok(t),
        _ => Err(UsageError(format!("--time: expected seconds between 0 and {MAX_TIME}, got '{v}'"))),
    }
}

fn parse_size(v: &str) -> Result<(u32, u32), UsageError> {
    let bad = || UsageError(format!("--size: expected WxH with sides 1..={MAX_SIDE}, like 1280x720, got '{v}'"));
    let (w, h) = v.split_once(['x', 'X']).ok_or_else(bad)?;
    let side = |s: &str| s.parse::<u32>().ok().filter(|n| (1..=MAX_SIDE).contains(n));
    let (w, h) = (side(w).ok_or_else(bad)?, side(h).ok_or_else(bad)?);
    if w as u64 * h as u64 > MAX_PIXELS {
        return Err(UsageError(format!("--size: {w}x{h} is more than {MAX_PIXELS} pixels (e.g. 8192x8192)")));
    }
    Ok((w, h))
}

fn parse_msaa(v: &str) -> Result<u32, UsageError> {
    match v {
        "1" => Ok(1),
        "4" => Ok(4),
        other => Err(UsageError(format!("--msaa: expected 1 or 4, got '{other}'"))),
    }
}

fn parse_switch(flag: &str, v: &str) -> Result<bool, UsageError> {
    match v {
        "on" => Ok(true),
        "off" => Ok(false),
        other => Err(UsageError(format!("{flag}: expected on or off, got '{other}'"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn render_defaults_and_flags() {
        let Command::Render(r) = parse(&args("render")).unwrap() else { panic!() };
        assert_eq!((r.camera, r.settings.width, r.settings.height, r.settings.msaa), (CameraKind::Chase, 1280, 720, 1));
        let Command::Render(r) =
            parse(&args("render --camera driver --size 64x32 --msaa 4 --time 2.5 --out a.png --explain")).unwrap()
        else {
            panic!()
        };
        assert_eq!(
            (r.camera, r.settings.width, r.settings.height, r.settings.msaa, r.time, r.explain),
            (CameraKind::Driver, 64, 32, 4, 2.5, true)
        );
    }

    #[test]
    fn bad_flags_name_themselves() {
        for (line, flag) in [
            ("render --size 0x5", "--size"),
            ("render --size 20000x5", "--size"),
            ("render --size abc", "--size"),
            ("render --size 16384x16384", "--size"),
            ("render --msaa 2", "--msaa"),
            ("render --camera drone", "--camera"),
            ("render --time -1", "--time"),
            ("render --time nan", "--time"),
            ("render --out picture.jpg", "--out"),
            ("render --car tank", "--car"),
            ("play --car car.obj", "--car"),
            ("render --race", "--race"),
            ("render --bogus", "--bogus"),
            ("play --frames 0", "--frames"),
            ("play --screenshot a.png", "--screenshot"),
            ("play --shading toon", "--shading"),
            ("play --time-of-day 24:00", "--time-of-day"),
            ("play --exposure 0", "--exposure"),
        ] {
            let UsageError(message) = parse(&args(line)).expect_err(line);
            assert!(message.contains(flag), "{line}: {message}");
        }
    }

    #[test]
    fn lighting_flags_light_play_as_they_light_render() {
        let Command::Play(p) = parse(&args("play --frames 2")).unwrap() else { panic!() };
        assert_eq!(p.lighting, None, "no lighting flag: the chapters 2-5 look");
        let line =
            "--shading ggx --time-of-day 23:00 --headlights off --area-lights exact --tonemap clamp --exposure 2";
        let Command::Play(p) = parse(&args(&format!("play {line}"))).unwrap() else { panic!() };
        let Command::Render(r) = parse(&args(&format!("render {line}"))).unwrap() else { panic!() };
        let lighting = p.lighting.expect("lighting flags turn lighting on");
        assert_eq!(Some(lighting), r.settings.lighting);
        assert_eq!(
            (lighting.model, lighting.lights.time_of_day, lighting.lights.headlights, lighting.area),
            (ShadingModel::Ggx, TimeOfDay::NIGHT, false, AreaMode::Exact)
        );
        assert_eq!((lighting.tone_mapper, lighting.exposure), (ToneMapper::Clamp, 2.0));
    }
}
