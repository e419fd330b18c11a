//! Quality settings of a frame: the knobs users trade speed for accuracy with.

use glam::Vec3;
use nvmc_scene::lights::LightSettings;
use nvmc_scene::material::ShadingModel;
use nvmc_scene::surface::Surface;

/// How depth is stored (book §5.2: fixed point loses precision away from the near plane).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DepthPrecision {
    /// 24-bit fixed point (`Depth24Plus`).
    Fixed24,
    /// 32-bit float (`Depth32Float`).
    Float32,
}

/// How a tunnel's rectangular area light is evaluated per fragment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum AreaMode {
    /// The book's 3 × 2 point samples (book §6.7.7): cheap, blotchy close to the light.
    Book,
    /// The polygon's exact diffuse integral, clipped to the horizon.
    Exact,
    /// `n × n` samples weighted by both cosines: the reference of the accuracy table.
    Reference(u32),
}

impl AreaMode {
    pub fn name(self) -> String {
        match self {
            AreaMode::Book => "book".into(),
            AreaMode::Exact => "exact".into(),
            AreaMode::Reference(n) => format!("reference-{n}x{n}"),
        }
    }

    /// lit_lights.wgsl's `AREA_MODE`; the sample count of `Reference` is `AREA_SAMPLES`.
    pub fn index(self) -> u32 {
        match self {
            AreaMode::Book => 0,
            AreaMode::Exact => 1,
            AreaMode::Reference(_) => 2,
        }
    }
}

/// The operator that maps linear HDR colours into 0..1 before display encoding.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ToneMapper {
    /// Clip at 1: what the book's 8-bit canvas does.
    Clamp,
    /// x / (1 + x).
    Reinhard,
    /// Narkowicz's fit of the ACES filmic curve.
    Aces,
}

impl ToneMapper {
    pub const ALL: [ToneMapper; 3] = [ToneMapper::Clamp, ToneMapper::Reinhard, ToneMapper::Aces];

    pub fn name(self) -> &'static str {
        match self {
            ToneMapper::Clamp => "clamp",
            ToneMapper::Reinhard => "reinhard",
            ToneMapper::Aces => "aces",
        }
    }

    pub fn parse(text: &str) -> Option<ToneMapper> {
        ToneMapper::ALL.into_iter().find(|t| t.name() == text)
    }

    /// The shader's `OPERATOR` constant.
    pub fn index(self) -> u32 {
        self as u32
    }

    /// tone_curves.wgsl's `display_color` on the CPU: the display value of a linear colour, e.g.
    /// for a pass that clears to the sky where the lit pass tone-maps in its fragment shader.
    pub fn display(self, linear: Vec3, exposure: f32) -> Vec3 {
        let x = linear.clamp(Vec3::ZERO, Vec3::splat(MAX_HALF)) * exposure;
        let mapped = match self {
            ToneMapper::Clamp => x.clamp(Vec3::ZERO, Vec3::ONE),
            ToneMapper::Reinhard => x / (Vec3::ONE + x),
            ToneMapper::Aces => {
                let curve = x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14);
                curve.clamp(Vec3::ZERO, Vec3::ONE)
            }
        };
        let encode = |c: f32| if c <= 0.003_130_8 { c * 12.92 } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
        Vec3::new(encode(mapped.x), encode(mapped.y), encode(mapped.z))
    }
}

/// The largest finite 16-bit float: HDR colours are clamped to it.
const MAX_HALF: f32 = 65504.0;

/// The exposure range the settings accept: beyond it every pixel is black or white.
pub const EXPOSURE_RANGE: std::ops::RangeInclusive<f32> = 1.0 / 1024.0..=1024.0;

/// What a lit frame shows behind its geometry (book §7.7.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SkySource {
    /// The clear colour: the book's blue by day, dark blue at night, as its clients before §7.7.3.
    Off,
    /// Preetham's daylight sky from the sun at the time of day, baked into a cube map whenever
    /// the sun moves, with the sun's disc.
    Analytic,
    /// The six photographs of `--textures DIR` (`cubemap/posx.jpg` …), as the book's skybox.
    Textures,
}

impl SkySource {
    pub const ALL: [SkySource; 3] = [SkySource::Analytic, SkySource::Textures, SkySource::Off];

    pub fn name(self) -> &'static str {
        match self {
            SkySource::Off => "off",
            SkySource::Analytic => "analytic",
            SkySource::Textures => "textures",
        }
    }

    pub fn parse(text: &str) -> Option<SkySource> {
        SkySource::ALL.into_iter().find(|s| s.name() == text)
    }
}

/// Where the ambient term's light comes from (book eq. 6.58's L_amb).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AmbientSource {
    /// One colour from everywhere, fading with the time of day (`lights::sky_ambient`).
    Constant,
    /// The analytic sky at the time of day, along each surface's normal: its irradiance as nine
    /// spherical harmonics, so that faces towards the sun's side of the sky and upward faces get
    /// more than faces towards the ground.
    Sky,
}

impl AmbientSource {
    pub const ALL: [AmbientSource; 2] = [AmbientSource::Constant, AmbientSource::Sky];

    pub fn name(self) -> &'static str {
        match self {
            AmbientSource::Constant => "constant",
            AmbientSource::Sky => "sky",
        }
    }
}

/// What the car's body, glass and chrome reflect (book §7.7.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Reflections {
    Off,
    /// The sky's cube (the analytic sky, or the photographs where those are drawn) along the
    /// reflected view direction, weighted by Schlick's Fresnel term, blurred by roughness.
    Static,
    /// The same from a cube rendered around the car without the car (book §7.7.4's on-the-fly
    /// cube map): the road, the buildings and the trees too.
    Dynamic,
}

impl Reflections {
    pub const ALL: [Reflections; 3] = [Reflections::Off, Reflections::Static, Reflections::Dynamic];

    pub fn name(self) -> &'static str {
        match self {
            Reflections::Off => "off",
            Reflections::Static => "static",
            Reflections::Dynamic => "dynamic",
        }
    }
}

/// The dynamic reflection cube's knobs: what a frame spends on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ReflectionCube {
    /// Texels a face side, 16–1024.
    pub size: u32,
    /// Faces re-rendered per frame, round robin: 6, 3, 2 or 1.
    pub faces_per_frame: u32,
    /// Faces are rendered every this many frames (1–`MAX_CUBE_INTERVAL`); between, the cube
    /// keeps what it holds.
    pub interval: u32,
    /// What the faces draw.
    pub content: CubeContent,
}

/// What the dynamic cube's faces draw: the cost of a face against what the car reflects.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CubeContent {
    /// The world lit as the main view lights it, and the sky.
    Full,
    /// The world's albedo (textures or material colours) with no light evaluated, and the sky.
    Albedo,
    /// The sky alone: a cube as the static one, rendered around the car.
    Sky,
}

impl CubeContent {
    pub const ALL: [CubeContent; 3] = [CubeContent::Full, CubeContent::Albedo, CubeContent::Sky];

    pub fn name(self) -> &'static str {
        match self {
            CubeContent::Full => "full",
            CubeContent::Albedo => "albedo",
            CubeContent::Sky => "sky",
        }
    }
}

impl ReflectionCube {
    /// Within the accepted ranges: the size a power of two (the mip levels halve exactly), the
    /// faces per frame one of `CUBE_FACES_PER_FRAME` (the next one up), the interval at least 1.
    pub fn clamped(self) -> ReflectionCube {
        let size = self.size.clamp(*CUBE_SIZE_RANGE.start(), *CUBE_SIZE_RANGE.end()).next_power_of_two();
        let faces_per_frame = CUBE_FACES_PER_FRAME.into_iter().find(|&n| n >= self.faces_per_frame).unwrap_or(6);
        ReflectionCube { size, faces_per_frame, interval: self.interval.clamp(1, MAX_CUBE_INTERVAL), ..self }
    }
}

impl Default for ReflectionCube {
    fn default() -> Self {
        ReflectionCube { size: 128, faces_per_frame: 1, interval: 1, content: CubeContent::Full }
    }
}

pub const MAX_CUBE_INTERVAL: u32 = 60;

/// The face sizes and faces per frame the settings accept.
pub const CUBE_SIZE_RANGE: std::ops::RangeInclusive<u32> = 16..=1024;
pub const CUBE_FACES_PER_FRAME: [u32; 4] = [1, 2, 3, 6];

/// The car's mirrors (book §7.6): the rear-view mirror in the driver's view, the wing mirror in
/// the others, each the scene rendered from its mirrored camera into a texture.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MirrorSettings {
    pub on: bool,
    /// Texels a side of the square texture, 32–1024.
    pub size: u32,
    /// Rendered every this many frames (1–`MAX_MIRROR_INTERVAL`); between, it shows the last.
    pub interval: u32,
    /// Samples per texel: 1 or 4.
    pub msaa: u32,
}

impl MirrorSettings {
    /// Within the accepted ranges: the size clamped, the interval at least 1, MSAA 1 or 4.
    pub fn clamped(self) -> MirrorSettings {
        MirrorSettings {
            size: self.size.clamp(*MIRROR_SIZE_RANGE.start(), *MIRROR_SIZE_RANGE.end()),
            interval: self.interval.clamp(1, MAX_MIRROR_INTERVAL),
            msaa: if self.msaa > 1 { 4 } else { 1 },
            ..self
        }
    }
}

impl Default for MirrorSettings {
    fn default() -> Self {
        MirrorSettings { on: false, size: 256, interval: 1, msaa: 1 }
    }
}

pub const MIRROR_SIZE_RANGE: std::ops::RangeInclusive<u32> = 32..=1024;
pub const MAX_MIRROR_INTERVAL: u32 = 60;

/// What shadows the sun (book chapter 8).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ShadowMode {
    Off,
    /// The book's client (§8.3): one map around the whole scene, re-rendered every frame, and
    /// "× 0.6 where shadowed" over the whole colour.
    Book,
    /// Cascades over the view frustum for the static world, rendered only when the sun moves or
    /// the view leaves a cascade, and a map around the car every frame; a shadow takes away the
    /// sun's direct light only.
    Maps,
    /// Shadow volumes (book §8.5) counted in the stencil (depth-fail): exact hard shadows of the
    /// main view, the reference the maps are scored against. Reflections and mirrors are not
    /// shadowed. Needs depth clamping (`Capabilities::unclipped_depth`).
    Volumes,
}

impl ShadowMode {
    pub const ALL: [ShadowMode; 4] = [ShadowMode::Off, ShadowMode::Book, ShadowMode::Maps, ShadowMode::Volumes];

    pub fn name(self) -> &'static str {
        match self {
            ShadowMode::Off => "off",
            ShadowMode::Book => "book",
            ShadowMode::Maps => "maps",
            ShadowMode::Volumes => "volumes",
        }
    }
}

/// How a shadow map is filtered where it is looked up (book §8.4.2: average the tests, never the
/// depths).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ShadowFilter {
    /// One depth test at the texel under the point: the book client's default.
    Single,
    /// Four tests at ± half a texel, averaged: the book client's filter.
    Book4,
    /// The comparison sampler's bilinear 2×2 (one tap).
    Hw2x2,
    /// The 3 × 3 texels around the point in 2 × 2 bilinear taps, and its 5 × 5 in 3 × 3 taps
    /// (tent-weighted).
    Pcf3,
    Pcf5,
    /// 16 bilinear taps on a Poisson disc of 2 texels, turned per texel to trade banding for noise.
    Poisson,
    /// Percentage-closer soft shadows: the blockers' mean depth sets a penumbra as wide as the
    /// sun's 0.53° disc makes it, then Poisson taps over that width.
    Pcss,
}

impl ShadowFilter {
    pub const ALL: [ShadowFilter; 7] = [
        ShadowFilter::Single,
        ShadowFilter::Book4,
        ShadowFilter::Hw2x2,
        ShadowFilter::Pcf3,
        ShadowFilter::Pcf5,
        ShadowFilter::Poisson,
        ShadowFilter::Pcss,
    ];

    pub fn name(self) -> &'static str {
        match self {
            ShadowFilter::Single => "single",
            ShadowFilter::Book4 => "book4",
            ShadowFilter::Hw2x2 => "hw2x2",
            ShadowFilter::Pcf3 => "pcf3",
            ShadowFilter::Pcf5 => "pcf5",
            ShadowFilter::Poisson => "poisson",
            ShadowFilter::Pcss => "pcss",
        }
    }

    /// shadow_filters.wgsl's `SHADOW_FILTER`.
    pub fn index(self) -> u32 {
        self as u32
    }

    /// Texels beyond the looked-up one that the filter reads at most: a cascade is chosen only
    /// where all of them lie inside it.
    pub fn reach_texels(self) -> f32 {
        match self {
            ShadowFilter::Single | ShadowFilter::Book4 | ShadowFilter::Hw2x2 => 1.0,
            ShadowFilter::Pcf3 => 2.0,
            ShadowFilter::Pcf5 => 3.0,
            ShadowFilter::Poisson => 3.0,
            ShadowFilter::Pcss => MAX_PENUMBRA_TEXELS + 1.0,
        }
    }
}

/// The widest penumbra PCSS filters over, texels.
pub const MAX_PENUMBRA_TEXELS: f32 = 12.0;

/// How shadow-map depths are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ShadowFormat {
    /// `Depth32Float`, read through a comparison sampler.
    Depth32,
    /// The book's RGBA8 colour target holding the depth as four base-255 digits (book §8.3.1,
    /// its base-256 erratum fixed), read with `textureLoad`.
    Rgba8,
}

impl ShadowFormat {
    pub const ALL: [ShadowFormat; 2] = [ShadowFormat::Depth32, ShadowFormat::Rgba8];

    pub fn name(self) -> &'static str {
        match self {
            ShadowFormat::Depth32 => "depth32",
            ShadowFormat::Rgba8 => "rgba8",
        }
    }
}

/// What lit fragments show of the sun's shadow: the Shadows panel's debug views.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ShadowView {
    /// The shaded colour.
    #[default]
    Shaded,
    /// The sun's visibility in red where the surface faces the sun (green), not tone-mapped: what
    /// the shadows' error measure classifies.
    Visibility,
    /// The colour tinted by the map that shadows each point: a colour per cascade, the car's map.
    Cascades,
}

impl ShadowView {
    pub const ALL: [ShadowView; 3] = [ShadowView::Shaded, ShadowView::Visibility, ShadowView::Cascades];

    pub fn name(self) -> &'static str {
        match self {
            ShadowView::Shaded => "shaded",
            ShadowView::Visibility => "visibility",
            ShadowView::Cascades => "cascades",
        }
    }

    /// lit.wgsl's `SHADOW_VIEW`.
    pub fn index(self) -> u32 {
        self as u32
    }
}

/// What keeps a surface from shadowing itself (book §8.4.1: acne), each a knob.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowBias {
    /// Subtracted from the point's depth before the test, in the map's depth units (0…1 over
    /// its depth range): the book's `DepthBias`.
    pub constant: f32,
    /// Times the caster's depth slope, added as it is rendered (the pipeline's slope-scaled bias).
    pub slope: f32,
    /// The point moved along its normal before it is looked up, in texels of its map.
    pub normal: f32,
}

/// The sun's shadows (book chapter 8) and their knobs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shadows {
    pub mode: ShadowMode,
    /// Texels a side of each map, 256–8192 (a power of two).
    pub size: u32,
    /// Cascades of `ShadowMode::Maps`, 1–`MAX_CASCADES`.
    pub cascades: u32,
    pub bias: ShadowBias,
    pub filter: ShadowFilter,
    pub format: ShadowFormat,
    pub view: ShadowView,
    /// Under `ShadowMode::Maps`, the lamps nearest the eye among those reaching the view that cast
    /// shadows through a cube of maps, 0–`MAX_LAMP_SHADOWS`.
    pub lamps: u32,
    /// Under `ShadowMode::Maps`, the headlights cast shadows through a perspective map each.
    pub headlights: bool,
    /// The frame also draws each of the sun's maps, grey by depth, into a small image the
    /// Shadows panel shows.
    pub show_maps: bool,
}

pub const MAX_CASCADES: u32 = 4;
pub const MAX_LAMP_SHADOWS: u32 = 4;
/// Spots (the headlights) casting shadows at most, each through one perspective map.
pub const MAX_SPOT_SHADOWS: u32 = 2;
/// Texels a side of each local light's map: a headlight's, a lamp cube's face.
pub const LOCAL_SHADOW_SIZE: u32 = 1024;
pub const SHADOW_SIZE_RANGE: std::ops::RangeInclusive<u32> = 256..=8192;

impl Shadows {
    /// The book's chapter-8 client: a 4096² map, bias 0.007, one tap, × 0.6 in shadow.
    pub fn book() -> Shadows {
        Shadows {
            mode: ShadowMode::Book,
            size: 4096,
            cascades: 1,
            bias: ShadowBias { constant: 0.007, slope: 0.0, normal: 0.0 },
            filter: ShadowFilter::Single,
            format: ShadowFormat::Depth32,
            view: ShadowView::Shaded,
            lamps: 0,
            headlights: false,
            show_maps: false,
        }
    }

    /// Ours: three 2048² cascades, a small constant bias with slope and normal offsets, the
    /// comparison sampler's 2 × 2.
    pub fn maps() -> Shadows {
        Shadows {
            mode: ShadowMode::Maps,
            size: 2048,
            cascades: 3,
            bias: ShadowBias { constant: 0.0002, slope: 1.5, normal: 1.0 },
            // One bilinear comparison: at 2048² it misclassifies as few pixels as the 3 × 3's four
            // taps (README, speed against accuracy), a little less soft, for 0.06× of the frame.
            filter: ShadowFilter::Hw2x2,
            format: ShadowFormat::Depth32,
            view: ShadowView::Shaded,
            lamps: 0,
            headlights: true,
            show_maps: false,
        }
    }

    /// The settings of `mode`, its own defaults.
    pub fn of(mode: ShadowMode) -> Shadows {
        match mode {
            ShadowMode::Off | ShadowMode::Volumes => Shadows { mode, ..Shadows::maps() },
            ShadowMode::Book => Shadows::book(),
            ShadowMode::Maps => Shadows::maps(),
        }
    }

    /// Within the accepted ranges: the size a power of two, 1–4 cascades (1 for the book's), the
    /// biases finite and not negative.
    pub fn clamped(self) -> Shadows {
        let size = self.size.clamp(*SHADOW_SIZE_RANGE.start(), *SHADOW_SIZE_RANGE.end()).next_power_of_two();
        let cascades = if self.mode == ShadowMode::Book { 1 } else { self.cascades.clamp(1, MAX_CASCADES) };
        let sane = |x: f32| if x.is_finite() { x.max(0.0) } else { 0.0 };
        let bias = ShadowBias {
            constant: sane(self.bias.constant).min(1.0),
            slope: sane(self.bias.slope),
            normal: sane(self.bias.normal),
        };
        Shadows { size, cascades, bias, lamps: self.lamps.min(MAX_LAMP_SHADOWS), ..self }
    }
}

impl Default for Shadows {
    fn default() -> Self {
        Shadows::of(ShadowMode::Off)
    }
}

/// Lighting (book chapter 6): everything a lit frame adds to the chapters 2–5 look.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lighting {
    /// The global reflection model; a material may name its own.
    pub model: ShadingModel,
    pub lights: LightSettings,
    pub area: AreaMode,
    pub tone_mapper: ToneMapper,
    /// Multiplies the linear colour before tone mapping.
    pub exposure: f32,
    /// Dihedral angle in degrees above which vertex normals are split (book §6.6).
    pub crease_degrees: f32,
    /// Shade into a 16-bit float image and tone-map it in a pass of its own even where nothing
    /// else reads the image (by default the lit pass then tone-maps in its fragment shader).
    pub separate_tonemap: bool,
    /// What is seen where no geometry is (`Look::Full` draws the analytic sky).
    pub sky: SkySource,
    pub ambient: AmbientSource,
    pub reflections: Reflections,
    pub reflection_cube: ReflectionCube,
    pub mirror: MirrorSettings,
    /// The headlights project a lens pattern with a sharp cut-off line (book §7.7.5) in place of
    /// the smooth cone.
    pub headlight_pattern: bool,
    /// The sun's shadows (book chapter 8).
    pub shadows: Shadows,
}

impl Default for Lighting {
    fn default() -> Self {
        Lighting {
            model: ShadingModel::Phong,
            lights: LightSettings::default(),
            area: AreaMode::Book,
            tone_mapper: ToneMapper::Aces,
            exposure: 1.0,
            crease_degrees: nvmc_scene::normals::DEFAULT_CREASE_DEGREES,
            separate_tonemap: false,
            sky: SkySource::Off,
            ambient: AmbientSource::Constant,
            reflections: Reflections::Off,
            reflection_cube: ReflectionCube::default(),
            mirror: MirrorSettings::default(),
            headlight_pattern: false,
            shadows: Shadows::default(),
        }
    }
}

/// How a texture is filtered (book §7.3.1–7.3.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Filter {
    /// The texel under the sample, from the nearest mip level.
    Nearest,
    /// Four texels blended, from the nearest level (WebGL's `LINEAR_MIPMAP_NEAREST`).
    Bilinear,
    /// Bilinear in the two nearest levels, blended (`LINEAR_MIPMAP_LINEAR`, the book's choice).
    Trilinear,
}

impl Filter {
    pub const ALL: [Filter; 3] = [Filter::Nearest, Filter::Bilinear, Filter::Trilinear];

    pub fn name(self) -> &'static str {
        match self {
            Filter::Nearest => "nearest",
            Filter::Bilinear => "bilinear",
            Filter::Trilinear => "trilinear",
        }
    }
}

/// The anisotropy levels a sampler may take: 1 is isotropic.
pub const ANISOTROPY_LEVELS: [u16; 5] = [1, 2, 4, 8, 16];
/// The mip bias range the settings accept: beyond ±16 every sample is the base or the last level.
pub const MIP_BIAS_RANGE: std::ops::RangeInclusive<f32> = -16.0..=16.0;

/// Textures (book chapter 7): what a lit frame's surfaces wear and how they are sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Texturing {
    pub filter: Filter,
    /// 1, 2, 4, 8 or 16; only with bilinear filtering between texels (wgpu requires it).
    pub anisotropy: u16,
    /// Added to the mip level the derivatives select (book §7.3.2's L = log2 ρ).
    pub mip_bias: f32,
    /// Perturb normals by the surfaces' normal maps (book §7.8).
    pub normal_maps: bool,
    /// Texture only what the book's chapter-7 client textures: the ground, the road, the
    /// facades and the roofs.
    pub book_surfaces_only: bool,
    /// The reflection model of draws that wear no texture, where it differs from the frame's
    /// (the book's chapter-7 client lights its trees and car by Lambert while textures are unlit).
    pub untextured_model: Option<ShadingModel>,
    /// Show which mip level each pixel samples, in false colours (book Fig. 7.9).
    pub level_view: bool,
}

impl Texturing {
    /// Whether frames textured so put a texture on `surface`.
    pub fn textures(&self, surface: Surface) -> bool {
        !self.book_surfaces_only || surface.book_file_name().is_some()
    }
}

impl Default for Texturing {
    fn default() -> Self {
        Texturing {
            filter: Filter::Trilinear,
            anisotropy: 1,
            mip_bias: 0.0,
            normal_maps: true,
            book_surfaces_only: false,
            untextured_model: None,
            level_view: false,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    /// Samples per pixel: 1 or 4.
    pub msaa: u32,
    pub depth: DepthPrecision,
    /// Near maps to depth 1 and far to 0; with a float buffer this spreads precision evenly.
    pub reversed_z: bool,
    /// Draw every triangle's edges over the solids (book §2.5.3); the chapters 2–5 look only.
    pub edges: bool,
    /// None: the chapters 2–5 look, flat colours with no lights. Some: lit in linear HDR.
    pub lighting: Option<Lighting>,
    /// Textures on lit frames; None draws material colours only.
    pub texturing: Option<Texturing>,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 1280,
            height: 720,
            msaa: 1,
            depth: DepthPrecision::Float32,
            reversed_z: true,
            edges: true,
            lighting: None,
            texturing: None,
        }
    }
}

impl RenderSettings {
    /// The textures alone: unlit and clamped, so a pixel is the filtered texel (what the texture
    /// tests and the filtering measurements look at).
    pub fn textures_only(width: u32, height: u32, texturing: Texturing) -> RenderSettings {
        let lighting = Lighting { model: ShadingModel::Unlit, tone_mapper: ToneMapper::Clamp, ..Lighting::default() };
        RenderSettings {
            width,
            height,
            edges: false,
            lighting: Some(lighting),
            texturing: Some(texturing),
            ..RenderSettings::default()
        }
    }

    pub fn aspect(&self) -> f32 {
        self.width as f32 / self.height.max(1) as f32
    }
}

/// Towards the sun of the book's chapter-8 clients, which light along (−2.4, −1, 0).
pub const BOOK_8_SUN: Vec3 = Vec3::new(2.4, 1.0, 0.0);

/// The feature set of one of the book's clients, or everything nvmc draws: what a frame looks
/// like before other flags override parts of it. Each later chapter adds its client's look.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Look {
    /// The chapters 2–5 clients (book §4.1's race): flat colours and every triangle's edges.
    Book4_1,
    /// The chapter-6 client (book §6.3 on): Phong shading under every light, the book's 3 × 2
    /// samples per area light and lamps that burn all day, as its lamps do.
    Book6_3,
    /// The chapter-7 client (book §7.4): the ground, the road, the facades and the roofs
    /// textured (trilinear, repeat) and unlit; the trees and the car lit by the sun, Lambert.
    Book7_0,
    /// The chapter-7 client with its skybox and on-the-fly car reflections (book §7.7.3–7.7.4):
    /// `Book7_0`, the skybox photographs of `--textures` (ours where they are missing), and the
    /// car reflecting a cube of six 512² faces rendered every frame.
    Book7_4,
    /// The chapter-8 client (book §8.3): `Book7_4` with the sun's shadow of `Shadows::book`
    /// (one 4096² map around the scene rendered every frame, bias 0.007, one tap, × 0.6) and the
    /// sun where that client puts it, towards (2.4, 1, 0).
    Book8_1,
    /// Everything nvmc draws: GGX under every light that is on, the exact area-light integral,
    /// the analytic sky and the car's mirrors.
    Full,
}

impl Look {
    pub const ALL: [Look; 6] = [Look::Book4_1, Look::Book6_3, Look::Book7_0, Look::Book7_4, Look::Book8_1, Look::Full];

    pub fn name(self) -> &'static str {
        match self {
            Look::Book4_1 => "book-4.1",
            Look::Book6_3 => "book-6.3",
            Look::Book7_0 => "book-7.0",
            Look::Book7_4 => "book-7.4",
            Look::Book8_1 => "book-8.1",
            Look::Full => "full",
        }
    }

    /// The look's lighting; None for the unlit chapters 2–5 look.
    pub fn lighting(self) -> Option<Lighting> {
        match self {
            Look::Book4_1 => None,
            Look::Book6_3 => {
                let mut lighting = Lighting { model: ShadingModel::Phong, area: AreaMode::Book, ..Lighting::default() };
                lighting.lights.lamps_on_below_sun_degrees = 90.0;
                Some(lighting)
            }
            Look::Book7_0 => {
                // Its only light is the sun (the chapter-7 client has no lamps or headlights), and
                // its texture colours reach the 8-bit canvas with no tone curve.
                let mut lighting =
                    Lighting { model: ShadingModel::Unlit, tone_mapper: ToneMapper::Clamp, ..Lighting::default() };
                lighting.lights.lamps_on_below_sun_degrees = -90.0;
                lighting.lights.headlights = false;
                Some(lighting)
            }
            Look::Book7_4 => Look::Book7_0.lighting().map(|lighting| Lighting {
                sky: SkySource::Textures,
                reflections: Reflections::Dynamic,
                reflection_cube: ReflectionCube { size: 512, faces_per_frame: 6, ..ReflectionCube::default() },
                ..lighting
            }),
            Look::Book8_1 => Look::Book7_4.lighting().map(|lighting| {
                let mut lighting = Lighting { shadows: Shadows::book(), ..lighting };
                lighting.lights.fixed_sun = Some(BOOK_8_SUN);
                lighting
            }),
            Look::Full => Some(Lighting {
                model: ShadingModel::Ggx,
                area: AreaMode::Exact,
                sky: SkySource::Analytic,
                mirror: MirrorSettings { on: true, ..MirrorSettings::default() },
                shadows: Shadows::maps(),
                ..Lighting::default()
            }),
        }
    }

    /// The look's textures; None for the looks before chapter 7.
    pub fn texturing(self) -> Option<Texturing> {
        match self {
            Look::Book4_1 | Look::Book6_3 => None,
            Look::Book7_0 | Look::Book7_4 | Look::Book8_1 => Some(Texturing {
                normal_maps: false,
                book_surfaces_only: true,
                untextured_model: Some(ShadingModel::Lambert),
                ..Texturing::default()
            }),
            // Trilinear without anisotropy: on lavapipe 8× anisotropy made the full frame about 3
            // times as slow (`cargo xtask bench book-chapter4/chase`: 162 against 50 ms).
            Look::Full => Some(Texturing::default()),
        }
    }

    /// The look's settings at the default size and quality.
    pub fn settings(self) -> RenderSettings {
        let lighting = self.lighting();
        RenderSettings { edges: lighting.is_none(), lighting, texturing: self.texturing(), ..RenderSettings::default() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Shadow settings come back within range: sizes a power of two in 256–8192, 1–4 cascades
    /// (one for the book's map), biases finite and not negative.
    #[test]
    fn shadow_settings_are_clamped_into_range() {
        let wild = Shadows {
            size: 3000,
            cascades: 9,
            bias: ShadowBias { constant: f32::NAN, slope: -2.0, normal: f32::INFINITY },
            ..Shadows::maps()
        };
        let c = wild.clamped();
        assert_eq!((c.size, c.cascades), (4096, MAX_CASCADES));
        assert_eq!(c.bias, ShadowBias { constant: 0.0, slope: 0.0, normal: 0.0 });
        assert_eq!(Shadows { size: 1, cascades: 0, ..Shadows::maps() }.clamped().size, 256);
        assert_eq!(Shadows { size: 1 << 20, ..Shadows::maps() }.clamped().size, 8192);
        assert_eq!(Shadows { cascades: 0, ..Shadows::maps() }.clamped().cascades, 1);
        assert_eq!(Shadows { cascades: 3, ..Shadows::book() }.clamped().cascades, 1, "the book's one map");
        assert_eq!(Shadows::maps().clamped(), Shadows::maps(), "the defaults are in range");
    }
}
