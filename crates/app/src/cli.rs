//! Command-line parsing (clap) with one-line errors that name the flag.

use std::ffi::OsString;
use std::path::PathBuf;
use std::sync::LazyLock;

use clap::builder::PossibleValue;
use clap::error::{ContextKind, ContextValue, ErrorKind};
use clap::{Args, CommandFactory, Parser, ValueEnum};
use nvmc_core::settings::{
    ANISOTROPY_LEVELS, AmbientSource, CUBE_FACES_PER_FRAME, CubeContent, EXPOSURE_RANGE, Filter, Look, MIP_BIAS_RANGE,
    MirrorSettings, ReflectionCube, Reflections, ShadowBias, ShadowFilter, ShadowFormat, ShadowMode, ShadowView,
    Shadows, SkySource, Texturing,
};
use nvmc_core::{AreaMode, DepthPrecision, Lighting, RenderSettings, ToneMapper};
use nvmc_scene::camera::CameraKind;
use nvmc_scene::lights::TimeOfDay;
use nvmc_scene::material::ShadingModel;
use nvmc_scene::world::CarChoice;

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
    /// The book client's texture folder, read by its file names; None: ours.
    pub textures: Option<PathBuf>,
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
    pub drive: Drive,
    /// Seconds of the race the scripted driver drives before the first frame.
    pub time: f32,
    /// The panels open at the start (names from `play::PANELS`).
    pub panels: Vec<&'static str>,
    /// Destroys the GPU device before this frame, to test that the client rebuilds.
    pub lose_device: Option<u64>,
    /// Where each frame's CPU and GPU times go, written when the client quits.
    pub frame_times: Option<PathBuf>,
    /// The textures the window starts with; the Textures panel changes them.
    pub texturing: Option<Texturing>,
    /// The book client's texture folder; None: ours.
    pub textures: Option<PathBuf>,
}

/// Who drives the car in `nvmc play`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Drive {
    /// The keyboard (arrows, W/A/S/D).
    Keys,
    /// The scripted driver of `nvmc render --time`, lap after lap.
    Scripted,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    Render(RenderArgs),
    Play(PlayArgs),
    /// Help or version text for stdout.
    Print(String),
}

/// The largest frame side we accept: lavapipe's 2D texture limit.
const MAX_SIDE: u32 = 16384;
/// The largest frame we accept: its RGBA8 read-back must fit one 256 MiB buffer, WebGPU's default
/// `max_buffer_size`.
const MAX_PIXELS: u64 = 256 * 1024 * 1024 / 4;
/// Longest scripted drive, simulated seconds (an hour of racing).
const MAX_TIME: f32 = 3600.0;

const NOTES: &str = "\
race files: ours (.ron, .json) or the book's (.js); without --race the built-in default race
lighting (book chapter 6): any of --shading, --time-of-day, --headlights, --area-lights, --tonemap
and --exposure lights the frame in linear HDR; without them it has the chapters 2-5 flat look
textures (book chapter 7): any of --textures, --filter, --anisotropy, --mip-bias and --normal-maps
textures a lit frame (and lights an unlit look, as the lighting flags do); --shading unlit draws
the textures alone, as the book's chapter-7 clients do
cars: the book's chapter-4 box, our glTF car (the default), or a .glb/.gltf file

examples:
  nvmc render --camera driver --size 640x360 --out driver.png
  nvmc render --shading ggx --time-of-day 17:30 --explain
  nvmc render --look book-7.0 --textures path/to/book/textures --filter bilinear
  nvmc play --car box --msaa 4";

/// The car-racing world of "Introduction to Computer Graphics: A Practical Learning Approach".
#[derive(Parser)]
#[command(name = "nvmc", version, after_help = NOTES)]
struct Cli {
    #[command(subcommand)]
    command: Option<Subcommand>,
}

#[derive(clap::Subcommand)]
enum Subcommand {
    /// Renders one deterministic frame to a PNG, without a window.
    Render(RenderFlags),
    /// Opens the desktop client: drive the car, switch cameras, tune the lights.
    Play(PlayFlags),
}

#[derive(Args)]
struct RaceFlags {
    /// The race: ours (.ron, .json) or the book's (.js) [default: the built-in race]
    #[arg(long, value_name = "FILE")]
    race: Option<PathBuf>,
    /// The car: box, default or a .glb/.gltf file
    #[arg(long, value_name = "box|default|FILE", default_value = "default", value_parser = parse_car)]
    car: CarChoice,
}

/// A flag given twice takes its last value, so a script can append to a command line.
#[derive(Args)]
#[command(args_override_self = true)]
struct RenderFlags {
    #[command(flatten)]
    race: RaceFlags,
    /// The feature set of a book client (book-4.1: flat colours and edges; book-6.3: Phong under
    /// every light; book-7.0: textures, unlit; book-7.4: and a skybox and a car reflecting a cube
    /// of six 512² faces rendered every frame), or everything nvmc draws; other flags override
    /// parts of it
    #[arg(long, value_enum, default_value_t = LookArg::default())]
    look: LookArg,
    /// The camera the frame is seen from
    #[arg(long, value_enum, default_value_t = Camera::Chase)]
    camera: Camera,
    /// Seconds of scripted driving before the frame, 0 to 3600
    #[arg(long, value_name = "SECONDS", default_value_t = 0.0, value_parser = parse_time)]
    #[arg(allow_negative_numbers = true)]
    time: f32,
    /// The frame's size in pixels
    #[arg(long, value_name = "WxH", default_value_t = Size::of(&RenderSettings::default()), value_parser = parse_size)]
    size: Size,
    /// Samples per pixel, 1 or 4
    #[arg(long, value_name = "1|4", default_value_t = RenderSettings::default().msaa, value_parser = parse_msaa)]
    msaa: u32,
    /// Depth buffer: 24-bit fixed point or 32-bit float
    #[arg(long, value_enum, default_value_t = Depth::from(RenderSettings::default().depth))]
    depth: Depth,
    /// Near at depth 1 and far at 0
    #[arg(long, value_name = "on|off", value_enum)]
    #[arg(default_value_t = Switch::from(RenderSettings::default().reversed_z))]
    reversed_z: Switch,
    /// Every triangle's edges over the solids (book §2.5.3; the chapters 2-5 look, not lit) [default: on when unlit]
    #[arg(long, value_name = "on|off", value_enum)]
    edges: Option<Switch>,
    /// The PNG to write, in a folder that exists
    #[arg(long, value_name = "FILE.png", default_value = "nvmc.png", value_parser = parse_png_path)]
    out: PathBuf,
    /// Print the frame plan: passes, draws and, when lit, the lights each draw evaluates
    #[arg(long)]
    explain: bool,
    #[command(flatten)]
    lighting: LightingFlags,
    #[command(flatten)]
    texturing: TexturingFlags,
}

#[derive(Args)]
#[command(args_override_self = true)]
struct PlayFlags {
    #[command(flatten)]
    race: RaceFlags,
    /// The look the window starts with (see nvmc render --help); the Lighting panel changes it
    #[arg(long, value_enum, default_value_t = LookArg::default())]
    look: LookArg,
    /// Samples per pixel, 1 or 4
    #[arg(long, value_name = "1|4", default_value_t = 1, value_parser = parse_msaa)]
    msaa: u32,
    /// Draw N frames, one simulation step each, then quit
    #[arg(long, value_name = "N", value_parser = parse_frames, allow_negative_numbers = true)]
    frames: Option<u64>,
    /// Save the window's last frame (needs --frames) to a PNG, in a folder that exists
    #[arg(long, value_name = "FILE.png", value_parser = parse_png_path)]
    screenshot: Option<PathBuf>,
    /// Who drives the car
    #[arg(long, value_enum, default_value_t = Drive::Keys)]
    drive: Drive,
    /// Seconds of the race the scripted driver drives before the first frame (the 4 s of start
    /// lights included), 0 to 3600
    #[arg(long, value_name = "SECONDS", default_value_t = 0.0, value_parser = parse_time)]
    #[arg(allow_negative_numbers = true)]
    time: f32,
    /// Panels open at the start, by name: camera, timings, car, lighting, materials, textures, sky,
    /// reflections, mirror, shadows, log, keys
    #[arg(long, value_name = "NAME,...", value_delimiter = ',', value_parser = parse_panel)]
    panels: Vec<&'static str>,
    /// Destroy the GPU device before frame N (counting from 0), as a driver reset would: the
    /// client rebuilds its renderer from the scene and the race goes on
    #[arg(long, value_name = "N")]
    lose_device: Option<u64>,
    /// Write each frame's times (wall, CPU, GPU per pass) to a CSV file when the client quits
    #[arg(long, value_name = "FILE.csv", value_parser = parse_csv_path)]
    frame_times: Option<PathBuf>,
    #[command(flatten)]
    lighting: LightingFlags,
    #[command(flatten)]
    texturing: TexturingFlags,
}

/// Any of them textures the frame (book chapter 7); the ones not given keep the look's, or
/// `Texturing::default()`.
#[derive(Args, Clone)]
#[command(next_help_heading = "Textures (book chapter 7; any of these textures the frame)")]
struct TexturingFlags {
    /// The book client's texture folder, read by its file names (grass_tile_003_col.png,
    /// street4.png, facade1-3.jpg, concreteplane2k.jpg, asphalt_normal_map.jpg); what is missing
    /// stays ours [default: ours]
    #[arg(long, value_name = "DIR")]
    textures: Option<PathBuf>,
    /// Between texels and mip levels: nearest, bilinear (nearest level) or trilinear [default: trilinear]
    #[arg(long, value_enum)]
    filter: Option<FilterArg>,
    /// Anisotropic filtering, with trilinear only: 1, 2, 4, 8 or 16 [default: 1]
    #[arg(long, value_name = "N", value_parser = parse_anisotropy)]
    anisotropy: Option<u16>,
    /// Added to the mip level the texel footprint selects, -16 to 16 [default: 0]
    #[arg(long, value_name = "X", value_parser = parse_mip_bias, allow_negative_numbers = true)]
    mip_bias: Option<f32>,
    /// Normal maps on the road (object space, book §7.8.2) and the facades (tangent space) [default: on]
    #[arg(long, value_name = "on|off", value_enum)]
    normal_maps: Option<Switch>,
}

impl TexturingFlags {
    fn given(&self) -> bool {
        let TexturingFlags { textures, filter, anisotropy, mip_bias, normal_maps } = self;
        textures.is_some() || filter.is_some() || anisotropy.is_some() || mip_bias.is_some() || normal_maps.is_some()
    }

    /// The look's texturing with these flags over it.
    fn over(&self, look: Look) -> Option<Texturing> {
        if !self.given() {
            return look.texturing();
        }
        let default = look.texturing().unwrap_or_default();
        Some(Texturing {
            filter: self.filter.map_or(default.filter, |f| f.0),
            anisotropy: self.anisotropy.unwrap_or(default.anisotropy),
            mip_bias: self.mip_bias.unwrap_or(default.mip_bias),
            normal_maps: self.normal_maps.map_or(default.normal_maps, bool::from),
            ..default
        })
    }

    /// The frame's lighting and texturing: a textured frame is lit.
    fn with(&self, lighting: &LightingFlags, look: Look) -> (Option<Lighting>, Option<Texturing>) {
        let texturing = self.over(look);
        let lighting = lighting.over(look).or_else(|| texturing.map(|_| Lighting::default()));
        (lighting, texturing)
    }
}

/// Any of them lights the frame (book chapter 6); the ones not given keep `Lighting::default()`.
#[derive(Args, Clone, Copy)]
#[command(next_help_heading = "Lighting (book chapter 6; any of these lights the frame)")]
struct LightingFlags {
    /// The reflection model of every material without its own [default: phong]
    #[arg(long, value_enum)]
    shading: Option<Shading>,
    /// 23:00 turns the sun off and leaves the street lamps, headlights and tunnel lights [default: 12:00]
    #[arg(long, value_name = "HH:MM", value_parser = TimeOfDay::parse)]
    time_of_day: Option<TimeOfDay>,
    /// The car's headlights [default: on]
    #[arg(long, value_name = "on|off", value_enum)]
    headlights: Option<Switch>,
    /// The headlights project a lens pattern with a sharp cut-off line (book §7.7.5) in place of
    /// the smooth cone [default: off]
    #[arg(long, value_name = "on|off", value_enum)]
    headlight_pattern: Option<Switch>,
    /// The tunnel lights: the book's 3x2 samples or the exact integral [default: book]
    #[arg(long, value_enum)]
    area_lights: Option<AreaLights>,
    /// From linear HDR to the display [default: aces]
    #[arg(long, value_enum)]
    tonemap: Option<ToneMap>,
    /// Multiplies the linear colour before tone mapping, 1/1024 to 1024 [default: 1]
    #[arg(long, value_name = "X", value_parser = parse_exposure, allow_negative_numbers = true)]
    exposure: Option<f32>,
    /// Behind the scene: Preetham's sky from the sun at --time-of-day, the skybox photographs of
    /// --textures DIR (cubemap/posx.jpg ...; ours where they are missing), or the book's clear
    /// colour [default: analytic in the full look, off in the book's]
    #[arg(long, value_enum)]
    sky: Option<SkyArg>,
    /// The ambient light: one colour from everywhere, or the analytic sky's along each normal
    /// (nine spherical harmonics) [default: constant]
    #[arg(long, value_enum)]
    ambient: Option<AmbientArg>,
    /// What the car's paint, glass and chrome reflect: the sky's cube along the reflected view,
    /// by Fresnel and blurred by roughness (book §7.7.4) [default: off]
    #[arg(long, value_enum)]
    reflections: Option<ReflectionsArg>,
    /// Texels a side of each face of the dynamic reflection cube, 16 to 1024 (rounded up to a
    /// power of two) [default: 128]
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(16..=1024))]
    cube_size: Option<u32>,
    /// Faces of the dynamic reflection cube rendered per frame, round robin [default: 1]
    #[arg(long, value_name = "1|2|3|6", value_parser = parse_faces_per_frame)]
    cube_faces_per_frame: Option<u32>,
    /// The dynamic cube's faces are rendered every N frames, 1 to 60 [default: 1]
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=60))]
    cube_interval: Option<u32>,
    /// What the dynamic cube's faces draw: the lit world and the sky, the world's albedo unlit
    /// and the sky, or the sky alone [default: full]
    #[arg(long, value_enum)]
    cube_content: Option<CubeContentArg>,
    /// The car's mirrors (book §7.6): the rear-view mirror in the driver's view, the wing
    /// mirror from outside, each the scene seen from its mirrored camera [default: on in the
    /// full look, off in the book's]
    #[arg(long, value_name = "on|off", value_enum)]
    mirror: Option<Switch>,
    /// Texels a side of the mirror's image, 32 to 1024 [default: 256]
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(32..=1024))]
    mirror_size: Option<u32>,
    /// The mirror's image is rendered every N frames, 1 to 60; between, it shows the last [default: 1]
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=60))]
    mirror_interval: Option<u32>,
    /// Samples per texel of the mirror's image, 1 or 4 [default: 1]
    #[arg(long, value_name = "1|4", value_parser = parse_msaa)]
    mirror_msaa: Option<u32>,
    /// The sun's shadows (book chapter 8): the book client's one map around the scene with its
    /// × 0.6, cascaded maps that take the sun's light alone, or exact shadow volumes (the
    /// reference; the main view only) [default: maps in the full look, off in the book's]
    #[arg(long, value_enum)]
    shadows: Option<ShadowsArg>,
    /// Texels a side of each shadow map, 256 to 8192 (rounded up to a power of two) [default:
    /// 2048 for maps, 4096 for the book's]
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(256..=8192))]
    shadow_size: Option<u32>,
    /// Cascades of --shadows maps over the view, 1 to 4 [default: 3]
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u32).range(1..=4))]
    cascades: Option<u32>,
    /// Constant (depth units), slope-scaled and normal-offset (texels) shadow bias [default:
    /// 0.0002,1.5,1 for maps, 0.007,0,0 for the book's]
    #[arg(long, value_name = "C,S,N", value_parser = parse_shadow_bias)]
    shadow_bias: Option<ShadowBias>,
    /// How shadow maps are filtered [default: hw2x2 for maps, single for the book's]
    #[arg(long, value_enum)]
    shadow_filter: Option<ShadowFilterArg>,
    /// How shadow depths are stored: a float depth texture, or the book's RGBA8 digits [default: depth32]
    #[arg(long, value_enum)]
    shadow_format: Option<ShadowFormatArg>,
    /// What lit surfaces show of the sun's shadow: their colour, the sun's visibility (red) where
    /// they face the sun (green), or their colour tinted by the map that shadows them [default: shaded]
    #[arg(long, value_enum)]
    shadow_view: Option<ShadowViewArg>,
    /// Lamps nearest the eye that cast shadows through a cube of maps under --shadows maps, 0 to 4
    /// [default: 0]
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(0..=4))]
    lamp_shadows: Option<u32>,
    /// Whether the headlights cast shadows through a perspective map each under --shadows maps
    /// [default: on]
    #[arg(long, value_name = "on|off", value_enum)]
    headlight_shadows: Option<Switch>,
}

impl LightingFlags {
    /// The names of the lighting flags on the command line.
    fn given(self) -> Vec<&'static str> {
        let LightingFlags {
            shading,
            time_of_day,
            headlights,
            headlight_pattern,
            area_lights,
            tonemap,
            exposure,
            sky,
            ambient,
            reflections,
            cube_size,
            cube_faces_per_frame,
            cube_interval,
            cube_content,
            mirror,
            mirror_size,
            mirror_interval,
            mirror_msaa,
            shadows,
            shadow_size,
            cascades,
            shadow_bias,
            shadow_filter,
            shadow_format,
            shadow_view,
            lamp_shadows,
            headlight_shadows,
        } = self;
        [
            ("--shading", shading.is_some()),
            ("--time-of-day", time_of_day.is_some()),
            ("--headlights", headlights.is_some()),
            ("--headlight-pattern", headlight_pattern.is_some()),
            ("--area-lights", area_lights.is_some()),
            ("--tonemap", tonemap.is_some()),
            ("--exposure", exposure.is_some()),
            ("--sky", sky.is_some()),
            ("--ambient", ambient.is_some()),
            ("--reflections", reflections.is_some()),
            ("--cube-size", cube_size.is_some()),
            ("--cube-faces-per-frame", cube_faces_per_frame.is_some()),
            ("--cube-interval", cube_interval.is_some()),
            ("--cube-content", cube_content.is_some()),
            ("--mirror", mirror.is_some()),
            ("--mirror-size", mirror_size.is_some()),
            ("--mirror-interval", mirror_interval.is_some()),
            ("--mirror-msaa", mirror_msaa.is_some()),
            ("--shadows", shadows.is_some()),
            ("--shadow-size", shadow_size.is_some()),
            ("--cascades", cascades.is_some()),
            ("--shadow-bias", shadow_bias.is_some()),
            ("--shadow-filter", shadow_filter.is_some()),
            ("--shadow-format", shadow_format.is_some()),
            ("--shadow-view", shadow_view.is_some()),
            ("--lamp-shadows", lamp_shadows.is_some()),
            ("--headlight-shadows", headlight_shadows.is_some()),
        ]
        .into_iter()
        .filter_map(|(name, given)| given.then_some(name))
        .collect()
    }

    /// The look's lighting with these flags over it; any of them lights an unlit look, from
    /// `Lighting::default()`.
    fn over(self, look: Look) -> Option<Lighting> {
        let LightingFlags {
            shading,
            time_of_day,
            headlights,
            headlight_pattern,
            area_lights,
            tonemap,
            exposure,
            sky,
            ambient,
            reflections,
            cube_size,
            cube_faces_per_frame,
            cube_interval,
            cube_content,
            mirror,
            mirror_size,
            mirror_interval,
            mirror_msaa,
            shadows,
            shadow_size,
            cascades,
            shadow_bias,
            shadow_filter,
            shadow_format,
            shadow_view,
            lamp_shadows,
            headlight_shadows,
        } = self;
        if self.given().is_empty() {
            return look.lighting();
        }
        Some({
            let default = look.lighting().unwrap_or_default();
            let mut lighting = Lighting {
                model: shading.map_or(default.model, |s| s.0),
                area: area_lights.map_or(default.area, AreaMode::from),
                tone_mapper: tonemap.map_or(default.tone_mapper, |t| t.0),
                exposure: exposure.unwrap_or(default.exposure),
                sky: sky.map_or(default.sky, |s| s.0),
                ambient: ambient.map_or(default.ambient, |a| a.0),
                reflections: reflections.map_or(default.reflections, |r| r.0),
                reflection_cube: ReflectionCube {
                    size: cube_size.unwrap_or(default.reflection_cube.size),
                    faces_per_frame: cube_faces_per_frame.unwrap_or(default.reflection_cube.faces_per_frame),
                    interval: cube_interval.unwrap_or(default.reflection_cube.interval),
                    content: cube_content.map_or(default.reflection_cube.content, |c| c.0),
                },
                headlight_pattern: headlight_pattern.map_or(default.headlight_pattern, bool::from),
                mirror: MirrorSettings {
                    on: mirror.map_or(default.mirror.on, bool::from),
                    size: mirror_size.unwrap_or(default.mirror.size),
                    interval: mirror_interval.unwrap_or(default.mirror.interval),
                    msaa: mirror_msaa.unwrap_or(default.mirror.msaa),
                },
                shadows: {
                    // A mode's own defaults, then the knobs given.
                    let base = shadows.map_or(default.shadows, |s| Shadows::of(s.0));
                    Shadows {
                        size: shadow_size.unwrap_or(base.size),
                        cascades: cascades.unwrap_or(base.cascades),
                        bias: shadow_bias.unwrap_or(base.bias),
                        filter: shadow_filter.map_or(base.filter, |f| f.0),
                        format: shadow_format.map_or(base.format, |f| f.0),
                        view: shadow_view.map_or(base.view, |v| v.0),
                        lamps: lamp_shadows.unwrap_or(base.lamps),
                        headlights: headlight_shadows.map_or(base.headlights, bool::from),
                        ..base
                    }
                },
                ..default
            };
            let lights = &mut lighting.lights;
            lights.time_of_day = time_of_day.unwrap_or(lights.time_of_day);
            lights.headlights = headlights.map_or(lights.headlights, bool::from);
            lighting
        })
    }
}

impl RenderFlags {
    fn into_args(self) -> Result<RenderArgs, UsageError> {
        let look = self.look.0;
        let (lighting, texturing) = self.texturing.with(&self.lighting, look);
        if self.edges == Some(Switch::On) && lighting.is_some() {
            let mut flags = self.lighting.given();
            if self.texturing.given() {
                flags.push("texture flags");
            }
            let why = if flags.is_empty() { format!("the {} look", look.name()) } else { flags.join(", ") };
            return Err(UsageError(format!(
                "--edges: on draws the chapters 2-5 wireframe, but a lit frame (book chapter 6; lit by {why}) has \
                 no edges; use --look book-4.1"
            )));
        }
        let settings = RenderSettings {
            width: self.size.width,
            height: self.size.height,
            msaa: self.msaa,
            depth: self.depth.into(),
            reversed_z: self.reversed_z.into(),
            edges: self.edges.map_or(lighting.is_none(), bool::from),
            lighting,
            texturing,
        };
        Ok(RenderArgs {
            race: self.race.race,
            car: self.race.car,
            camera: self.camera.into(),
            time: self.time,
            settings,
            out: self.out,
            explain: self.explain,
            textures: self.texturing.textures,
        })
    }
}

impl PlayFlags {
    fn into_args(self) -> Result<PlayArgs, UsageError> {
        if self.screenshot.is_some() && self.frames.is_none() {
            return Err(UsageError("--screenshot: needs --frames N (the frame to save)".into()));
        }
        let (lighting, texturing) = self.texturing.with(&self.lighting, self.look.0);
        Ok(PlayArgs {
            race: self.race.race,
            car: self.race.car,
            msaa: self.msaa,
            frames: self.frames,
            screenshot: self.screenshot,
            lighting,
            drive: self.drive,
            time: self.time,
            panels: self.panels,
            lose_device: self.lose_device,
            frame_times: self.frame_times,
            texturing,
            textures: self.texturing.textures,
        })
    }
}

/// Parses the arguments after the program name.
pub fn parse<I>(args: I) -> Result<Command, UsageError>
where
    I: IntoIterator,
    I::Item: Into<OsString>,
{
    let line = std::iter::once(OsString::from("nvmc")).chain(args.into_iter().map(Into::into));
    let cli = match Cli::try_parse_from(line) {
        Ok(cli) => cli,
        Err(error) if matches!(error.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) => {
            return Ok(Command::Print(error.to_string().trim_end().to_owned()));
        }
        Err(error) => return Err(UsageError(one_line(&error))),
    };
    match cli.command {
        None => Ok(Command::Print(Cli::command().render_help().to_string().trim_end().to_owned())),
        Some(Subcommand::Render(flags)) => flags.into_args().map(Command::Render),
        Some(Subcommand::Play(flags)) => flags.into_args().map(Command::Play),
    }
}

/// Clap's error in one line: its first line (which names the flag or command) and the valid
/// or suggested values it would list below, without the usage block.
fn one_line(error: &clap::Error) -> String {
    let rendered = error.to_string();
    let first = rendered.lines().next().unwrap_or_default();
    let mut line = first.strip_prefix("error: ").unwrap_or(first).to_owned();
    let listed = |kind| match error.get(kind) {
        Some(ContextValue::String(value)) => Some(value.clone()),
        Some(ContextValue::Strings(values)) if !values.is_empty() => Some(values.join(", ")),
        _ => None,
    };
    if let Some(valid) = listed(ContextKind::ValidValue) {
        line.push_str(&format!(": expected one of {valid}"));
    }
    if let Some(similar) = listed(ContextKind::SuggestedValue).or_else(|| listed(ContextKind::SuggestedArg)) {
        line.push_str(&format!("; did you mean {similar}?"));
    }
    line
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Camera {
    Top,
    Chase,
    Photographer,
    Observer,
    Driver,
}

impl From<Camera> for CameraKind {
    fn from(camera: Camera) -> CameraKind {
        match camera {
            Camera::Top => CameraKind::Top,
            Camera::Chase => CameraKind::Chase,
            Camera::Photographer => CameraKind::Photographer,
            Camera::Observer => CameraKind::Observer,
            Camera::Driver => CameraKind::Driver,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Switch {
    On,
    Off,
}

impl From<Switch> for bool {
    fn from(switch: Switch) -> bool {
        switch == Switch::On
    }
}

impl From<bool> for Switch {
    fn from(on: bool) -> Switch {
        if on { Switch::On } else { Switch::Off }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Depth {
    #[value(name = "24")]
    Fixed24,
    #[value(name = "32f")]
    Float32,
}

impl From<Depth> for DepthPrecision {
    fn from(depth: Depth) -> DepthPrecision {
        match depth {
            Depth::Fixed24 => DepthPrecision::Fixed24,
            Depth::Float32 => DepthPrecision::Float32,
        }
    }
}

impl From<DepthPrecision> for Depth {
    fn from(depth: DepthPrecision) -> Depth {
        match depth {
            DepthPrecision::Fixed24 => Depth::Fixed24,
            DepthPrecision::Float32 => Depth::Float32,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum AreaLights {
    Book,
    Exact,
}

impl From<AreaLights> for AreaMode {
    fn from(area: AreaLights) -> AreaMode {
        match area {
            AreaLights::Book => AreaMode::Book,
            AreaLights::Exact => AreaMode::Exact,
        }
    }
}

fn parse_faces_per_frame(text: &str) -> Result<u32, String> {
    text.parse()
        .ok()
        .filter(|k| CUBE_FACES_PER_FRAME.contains(k))
        .ok_or_else(|| format!("expected one of 1, 2, 3 or 6, got {text:?}"))
}

/// A clap value for each of a type's `ALL`, named by its `name()`.
macro_rules! value_enum_by_name {
    ($value:ident, $inner:ty) => {
        #[derive(Clone, Copy, Debug)]
        struct $value($inner);

        impl ValueEnum for $value {
            fn value_variants<'a>() -> &'a [Self] {
                static ALL: LazyLock<Vec<$value>> = LazyLock::new(|| <$inner>::ALL.map($value).to_vec());
                &ALL
            }
            fn to_possible_value(&self) -> Option<PossibleValue> {
                Some(PossibleValue::new(self.0.name()))
            }
        }
    };
}

value_enum_by_name!(Shading, ShadingModel);
value_enum_by_name!(ToneMap, ToneMapper);
value_enum_by_name!(LookArg, Look);
value_enum_by_name!(FilterArg, Filter);
value_enum_by_name!(SkyArg, SkySource);
value_enum_by_name!(AmbientArg, AmbientSource);
value_enum_by_name!(ReflectionsArg, Reflections);
value_enum_by_name!(CubeContentArg, CubeContent);
value_enum_by_name!(ShadowsArg, ShadowMode);
value_enum_by_name!(ShadowFilterArg, ShadowFilter);
value_enum_by_name!(ShadowFormatArg, ShadowFormat);
value_enum_by_name!(ShadowViewArg, ShadowView);

/// `C,S,N`: three finite numbers, none negative.
fn parse_shadow_bias(text: &str) -> Result<ShadowBias, String> {
    let numbers: Vec<f32> = text
        .split(',')
        .map(|part| part.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("expected three numbers C,S,N (constant, slope, normal), got {text:?}"))?;
    match numbers[..] {
        [constant, slope, normal] if numbers.iter().all(|x| x.is_finite() && *x >= 0.0) => {
            Ok(ShadowBias { constant, slope, normal })
        }
        _ => Err(format!("expected three numbers C,S,N, none negative, got {text:?}")),
    }
}

impl Default for LookArg {
    fn default() -> Self {
        LookArg(Look::Full)
    }
}

impl std::fmt::Display for LookArg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.0.name())
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Size {
    width: u32,
    height: u32,
}

impl Size {
    fn of(settings: &RenderSettings) -> Size {
        Size { width: settings.width, height: settings.height }
    }
}

impl std::fmt::Display for Size {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}", self.width, self.height)
    }
}

fn parse_car(v: &str) -> Result<CarChoice, String> {
    Ok(match v {
        "box" => CarChoice::Box,
        "default" => CarChoice::Default,
        path if path.to_ascii_lowercase().ends_with(".glb") || path.to_ascii_lowercase().ends_with(".gltf") => {
            CarChoice::File(PathBuf::from(path))
        }
        _ => return Err("expected box, default or a .glb/.gltf file".into()),
    })
}

fn parse_time(v: &str) -> Result<f32, String> {
    match v.parse::<f32>() {
        Ok(t) if t.is_finite() && (0.0..=MAX_TIME).contains(&t) => Ok(t),
        _ => Err(format!("expected seconds between 0 and {MAX_TIME}")),
    }
}

fn parse_panel(v: &str) -> Result<&'static str, String> {
    let panels = crate::play::PANELS;
    panels.iter().copied().find(|name| name.eq_ignore_ascii_case(v)).ok_or_else(|| {
        let names: Vec<String> = panels.iter().map(|name| name.to_lowercase()).collect();
        format!("expected panel names among {}", names.join(", "))
    })
}

fn parse_size(v: &str) -> Result<Size, String> {
    let bad = || format!("expected WxH with sides 1..={MAX_SIDE}, like 1280x720");
    let (width, height) = v.split_once(['x', 'X']).ok_or_else(bad)?;
    let side = |s: &str| s.parse::<u32>().ok().filter(|n| (1..=MAX_SIDE).contains(n));
    let size = Size { width: side(width).ok_or_else(bad)?, height: side(height).ok_or_else(bad)? };
    if size.width as u64 * size.height as u64 > MAX_PIXELS {
        return Err(format!("{size} is more than {MAX_PIXELS} pixels (e.g. 8192x8192)"));
    }
    Ok(size)
}

fn parse_msaa(v: &str) -> Result<u32, String> {
    match v {
        "1" => Ok(1),
        "4" => Ok(4),
        _ => Err("expected 1 or 4".into()),
    }
}

fn parse_frames(v: &str) -> Result<u64, String> {
    v.parse::<u64>().ok().filter(|n| *n > 0).ok_or_else(|| "expected a positive whole number".into())
}

fn parse_exposure(v: &str) -> Result<f32, String> {
    v.parse::<f32>()
        .ok()
        .filter(|e| EXPOSURE_RANGE.contains(e))
        .ok_or_else(|| format!("expected a number from {} to {}", EXPOSURE_RANGE.start(), EXPOSURE_RANGE.end()))
}

/// A `.png` path in a folder that exists. Checked with the other flags, before any window or GPU
/// starts: a typo in the folder should not cost a render, and GPU drivers may print to stderr,
/// which would bury the one error line.
fn parse_anisotropy(v: &str) -> Result<u16, String> {
    v.parse::<u16>()
        .ok()
        .filter(|n| ANISOTROPY_LEVELS.contains(n))
        .ok_or_else(|| format!("{v:?} is not 1, 2, 4, 8 or 16"))
}

fn parse_mip_bias(v: &str) -> Result<f32, String> {
    match v.parse::<f32>() {
        Ok(x) if MIP_BIAS_RANGE.contains(&x) => Ok(x),
        _ => Err(format!("{v:?} is not a number from -16 to 16")),
    }
}

fn parse_png_path(v: &str) -> Result<PathBuf, String> {
    output_path(v, "png")
}

fn parse_csv_path(v: &str) -> Result<PathBuf, String> {
    output_path(v, "csv")
}

/// A path ending in `.{extension}` in a folder that exists.
fn output_path(v: &str, extension: &str) -> Result<PathBuf, String> {
    let path = PathBuf::from(v);
    if path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() != Some(extension) {
        return Err(format!("must end in .{extension}"));
    }
    let folder = crate::render::folder_of(&path);
    if !folder.is_dir() {
        return Err(format!("folder '{}' does not exist", folder.display()));
    }
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn render_defaults_and_flags() {
        let Command::Render(r) = parse(args("render")).unwrap() else { panic!() };
        assert_eq!((r.camera, r.settings.width, r.settings.height, r.settings.msaa), (CameraKind::Chase, 1280, 720, 1));
        let Command::Render(r) =
            parse(args("render --camera driver --size 64x32 --msaa 4 --time 2.5 --out a.png --explain")).unwrap()
        else {
            panic!()
        };
        assert_eq!(
            (r.camera, r.settings.width, r.settings.height, r.settings.msaa, r.time, r.explain),
            (CameraKind::Driver, 64, 32, 4, 2.5, true)
        );
    }

    #[test]
    fn play_drives_by_script_and_writes_frame_times() {
        let Command::Play(p) = parse(args("play --drive scripted --frame-times times.csv")).unwrap() else { panic!() };
        assert_eq!((p.drive, p.frame_times), (Drive::Scripted, Some(PathBuf::from("times.csv"))));
        let Command::Play(p) = parse(args("play")).unwrap() else { panic!() };
        assert_eq!((p.drive, p.frame_times, p.time, p.panels.len()), (Drive::Keys, None, 0.0, 0));
        let Command::Play(p) = parse(args("play --time 30 --panels Keys,timings")).unwrap() else { panic!() };
        assert_eq!((p.time, p.panels), (30.0, vec!["Keys", "Timings"]));
    }

    /// A look sets the lighting and the edges; other flags override parts of it.
    #[test]
    fn looks_set_what_other_flags_override() {
        let render = |line: &str| match parse(args(line)).unwrap() {
            Command::Render(r) => r.settings,
            _ => panic!("{line}"),
        };
        assert_eq!(render("render"), RenderSettings { ..Look::Full.settings() }, "full by default");
        let chapters_2_5 = render("render --look book-4.1");
        assert_eq!((chapters_2_5.lighting, chapters_2_5.edges), (None, true));
        assert!(!render("render --look book-4.1 --edges off").edges);
        let book_6 = render("render --look book-6.3").lighting.expect("lit");
        assert_eq!((book_6.model, book_6.area), (ShadingModel::Phong, AreaMode::Book));
        assert_eq!(book_6.lights.lamps_on_below_sun_degrees, 90.0, "the book's lamps burn all day");
        let overridden = render("render --look book-6.3 --shading ggx").lighting.expect("lit");
        assert_eq!((overridden.model, overridden.lights.lamps_on_below_sun_degrees), (ShadingModel::Ggx, 90.0));
        let lit_from_unlit = render("render --look book-4.1 --time-of-day 23:00");
        assert_eq!(lit_from_unlit.lighting.map(|l| l.model), Some(Lighting::default().model));
        assert!(!lit_from_unlit.edges, "a lighting flag lights the frame, which has no edges");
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
            ("render --edges on --time-of-day 23:00", "--edges"),
            ("render --edges on", "--edges"),
            ("render --look book-6.3 --edges on", "--edges"),
            ("render --look book-5", "--look"),
            ("play --drive robot", "--drive"),
            ("play --panels keys,hud", "--panels"),
            ("play --time 4000", "--time"),
            ("play --frame-times times.txt", "--frame-times"),
            ("play --frame-times /no/such/folder/times.csv", "--frame-times"),
            ("render --tonemap aces --edges on", "--edges"),
            ("render --filter linear", "--filter"),
            ("render --anisotropy 3", "--anisotropy"),
            ("render --anisotropy 32", "--anisotropy"),
            ("render --mip-bias 17", "--mip-bias"),
            ("render --mip-bias nan", "--mip-bias"),
            ("render --normal-maps maybe", "--normal-maps"),
            ("render --look book-4.1 --filter nearest --edges on", "--edges"),
        ] {
            let UsageError(message) = parse(args(line)).expect_err(line);
            assert!(message.contains(flag), "{line}: {message}");
        }
    }

    #[test]
    fn help_comes_from_clap() {
        for line in ["--help", "render --help", "play -h", "help render"] {
            let Command::Print(help) = parse(args(line)).expect(line) else { panic!("{line}") };
            assert!(help.contains("Usage: nvmc"), "{line}: {help}");
        }
        let Command::Print(help) = parse(args("render --help")).unwrap() else { panic!() };
        assert!(help.contains("--camera") && help.contains("--exposure"), "{help}");
        let Command::Print(overview) = parse(args("")).unwrap() else { panic!() };
        assert!(overview.contains("render") && overview.contains("play"), "{overview}");
    }

    #[test]
    fn a_repeated_flag_takes_its_last_value() {
        let Command::Render(r) = parse(args("render --camera top --camera driver --size 8x8 --size 64x32")).unwrap()
        else {
            panic!()
        };
        assert_eq!((r.camera, r.settings.width, r.settings.height), (CameraKind::Driver, 64, 32));
    }

    /// Texture flags texture the frame over the look's textures, and light an unlit look.
    /// The sky and reflection flags, and book-7.4's look.
    #[test]
    fn sky_and_reflection_flags_reach_the_lighting() {
        let lighting = |line: &str| match parse(args(line)).unwrap() {
            Command::Render(r) => r.settings.lighting.expect("lit"),
            _ => panic!("{line}"),
        };
        let l =
            lighting("render --sky off --ambient sky --reflections dynamic --cube-size 100 --cube-faces-per-frame 3");
        assert_eq!((l.sky, l.ambient, l.reflections), (SkySource::Off, AmbientSource::Sky, Reflections::Dynamic));
        assert_eq!(l.reflection_cube, ReflectionCube { size: 100, faces_per_frame: 3, ..ReflectionCube::default() });
        assert_eq!(l.reflection_cube.clamped().size, 128, "a power of two");
        let full = lighting("render");
        assert_eq!((full.sky, full.reflections), (SkySource::Analytic, Reflections::Off));
        let book = lighting("render --look book-7.4");
        assert_eq!((book.sky, book.reflections), (SkySource::Textures, Reflections::Dynamic));
        assert_eq!(book.reflection_cube, ReflectionCube { size: 512, faces_per_frame: 6, ..ReflectionCube::default() });
        assert_eq!(lighting("render --look book-7.0").sky, SkySource::Off, "the chapter-7/0 client has no skybox");
        let cube = lighting("render --reflections dynamic --cube-interval 4 --cube-content albedo").reflection_cube;
        assert_eq!((cube.interval, cube.content), (4, CubeContent::Albedo));
        let mirror = lighting("render --mirror-size 512 --mirror-interval 3 --mirror-msaa 4").mirror;
        assert_eq!(mirror, MirrorSettings { on: true, size: 512, interval: 3, msaa: 4 }, "on in the full look");
        assert!(!lighting("render --look book-6.3 --mirror-size 64").mirror.on, "off in the book's");
        assert!(lighting("render --look book-6.3 --mirror on").mirror.on);
        assert!(!lighting("render --mirror off").mirror.on);
        // Shadows: maps in the full look, off in the book's; a mode brings its own defaults and
        // the knobs given override them.
        assert_eq!(lighting("render").shadows, Shadows::maps());
        assert_eq!(lighting("render --look book-6.3 --time-of-day 12:00").shadows.mode, ShadowMode::Off);
        let book = lighting("render --shadows book --shadow-filter book4").shadows;
        assert_eq!((book.size, book.bias.constant, book.filter), (4096, 0.007, ShadowFilter::Book4));
        let maps = lighting("render --look book-6.3 --shadows maps --cascades 2 --shadow-size 1024 --shadow-bias 0.001,2,0.5 --shadow-format rgba8").shadows;
        assert_eq!((maps.cascades, maps.size, maps.format), (2, 1024, ShadowFormat::Rgba8));
        assert_eq!(maps.bias, ShadowBias { constant: 0.001, slope: 2.0, normal: 0.5 });
        let volumes = lighting("render --shadows volumes --shadow-view visibility").shadows;
        assert_eq!((volumes.mode, volumes.view), (ShadowMode::Volumes, ShadowView::Visibility));
        let lamps = lighting("render --lamp-shadows 3 --shadow-view cascades").shadows;
        assert_eq!((lamps.mode, lamps.lamps, lamps.view), (ShadowMode::Maps, 3, ShadowView::Cascades));
        assert!(lamps.headlights && !lighting("render --headlight-shadows off").shadows.headlights);
        assert!(lighting("render --headlight-pattern on").headlight_pattern);
        assert!(!lighting("render").headlight_pattern);
        for (line, flag) in [
            ("render --cube-faces-per-frame 4", "--cube-faces-per-frame"),
            ("render --cube-size 8", "--cube-size"),
            ("render --cube-size 2048", "--cube-size"),
            ("render --sky cloudy", "--sky"),
            ("render --reflections mirror", "--reflections"),
            ("render --mirror-size 16", "--mirror-size"),
            ("render --cube-interval 0", "--cube-interval"),
            ("render --cube-content lit", "--cube-content"),
            ("render --mirror-size 2048", "--mirror-size"),
            ("render --mirror-interval 0", "--mirror-interval"),
            ("render --mirror-msaa 2", "--mirror-msaa"),
            ("render --mirror sometimes", "--mirror"),
            ("render --shadows soft", "--shadows"),
            ("render --shadow-size 128", "--shadow-size"),
            ("render --cascades 5", "--cascades"),
            ("render --shadow-bias 0.1,2", "--shadow-bias"),
            ("render --shadow-bias 0.1,-2,1", "--shadow-bias"),
            ("render --shadow-bias 0.1,nan,1", "--shadow-bias"),
            ("render --shadow-filter pcf7", "--shadow-filter"),
            ("render --lamp-shadows 5", "--lamp-shadows"),
            ("render --headlight-shadows maybe", "--headlight-shadows"),
            ("render --shadow-view map", "--shadow-view"),
            ("render --shadow-format rgba16", "--shadow-format"),
        ] {
            let Err(UsageError(message)) = parse(args(line)) else { panic!("{line} parsed") };
            assert!(message.contains(flag), "{line}: {message}");
        }
    }

    #[test]
    fn texture_flags_texture_the_frame() {
        let render = |line: &str| match parse(args(line)).unwrap() {
            Command::Render(r) => r,
            _ => panic!("{line}"),
        };
        assert_eq!(render("render --look book-6.3").settings.texturing, None, "the chapter-6 look is untextured");
        let book_7 = render("render --look book-7.0").settings;
        let texturing = book_7.texturing.expect("textured");
        assert_eq!(
            (texturing.filter, texturing.anisotropy, texturing.book_surfaces_only),
            (Filter::Trilinear, 1, true)
        );
        assert_eq!(book_7.lighting.map(|l| l.model), Some(ShadingModel::Unlit));
        let r = render("render --look book-4.1 --filter nearest --mip-bias -1.5 --normal-maps off --textures book");
        let texturing = r.settings.texturing.expect("texture flags texture the frame");
        assert_eq!((texturing.filter, texturing.mip_bias, texturing.normal_maps), (Filter::Nearest, -1.5, false));
        assert!(r.settings.lighting.is_some() && !r.settings.edges, "and light it");
        assert_eq!(r.textures, Some(PathBuf::from("book")));
        assert_eq!(render("render --anisotropy 16").settings.texturing.map(|t| t.anisotropy), Some(16));
        let Command::Play(p) = parse(args("play --look book-6.3 --filter bilinear")).unwrap() else { panic!() };
        assert_eq!(p.texturing.map(|t| t.filter), Some(Filter::Bilinear));
    }

    #[test]
    fn lighting_flags_light_play_as_they_light_render() {
        let Command::Play(p) = parse(args("play --frames 2 --look book-4.1")).unwrap() else { panic!() };
        assert_eq!(p.lighting, None, "the chapters 2-5 look is unlit");
        let Command::Play(p) = parse(args("play --frames 2")).unwrap() else { panic!() };
        assert_eq!(p.lighting, Look::Full.lighting(), "the full look by default");
        let line =
            "--shading ggx --time-of-day 23:00 --headlights off --area-lights exact --tonemap clamp --exposure 2";
        let Command::Play(p) = parse(args(&format!("play {line}"))).unwrap() else { panic!() };
        let Command::Render(r) = parse(args(&format!("render {line}"))).unwrap() else { panic!() };
        let lighting = p.lighting.expect("lighting flags turn lighting on");
        assert_eq!(Some(lighting), r.settings.lighting);
        assert_eq!(
            (lighting.model, lighting.lights.time_of_day, lighting.lights.headlights, lighting.area),
            (ShadingModel::Ggx, TimeOfDay::NIGHT, false, AreaMode::Exact)
        );
        assert_eq!((lighting.tone_mapper, lighting.exposure), (ToneMapper::Clamp, 2.0));
    }
}
