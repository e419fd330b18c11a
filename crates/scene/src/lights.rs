//! The light sources of book §6.7: the sun (§6.7.2), the street lamps (§6.7.4), the car's
//! headlights and the tunnels' area lights (§6.7.7), gathered in world space, and conservative
//! tests of which lights can reach a draw's bounding box.
//!
//! The book's clients move every light into view space before upload [L5863, L6103]; that is the
//! renderer's job. Everything here is in world space (metres, y up).

use std::fmt;

use glam::{Mat4, Vec3};

use crate::Race;
use crate::race::{Aabb, AreaLight, Lamp, Weather};
use crate::sky::Sky;
use crate::world::LAMP_HEAD_SIDE;

const MINUTES_PER_DAY: u32 = 24 * 60;

/// A time of day in whole minutes since midnight, 00:00 to 23:59.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TimeOfDay {
    minutes: u16,
}

impl TimeOfDay {
    pub const NOON: TimeOfDay = TimeOfDay { minutes: 12 * 60 };
    /// 17:30: the sun is low and warm, and the lamps and headlights are on.
    pub const DUSK: TimeOfDay = TimeOfDay { minutes: 17 * 60 + 30 };
    pub const NIGHT: TimeOfDay = TimeOfDay { minutes: 23 * 60 };

    /// Reads `HH:MM`. A one-digit hour (`7:05`) is accepted as well; minutes always take two digits.
    pub fn parse(text: &str) -> Result<TimeOfDay, String> {
        let invalid = || format!("expected HH:MM with HH 00–23 and MM 00–59, got {text:?}");
        // Only ASCII digits: `str::parse` alone would take a sign ("+1").
        let field = |digits: &str, widths: std::ops::RangeInclusive<usize>, below: u32| {
            let plain = widths.contains(&digits.len()) && digits.bytes().all(|b| b.is_ascii_digit());
            plain.then(|| digits.parse::<u32>().ok()).flatten().filter(|&value| value < below)
        };
        let (hours, minutes) = text.split_once(':').ok_or_else(invalid)?;
        match (field(hours, 1..=2, 24), field(minutes, 2..=2, 60)) {
            (Some(hours), Some(minutes)) => TimeOfDay::from_minutes(hours * 60 + minutes).ok_or_else(invalid),
            _ => Err(invalid()),
        }
    }

    /// `None` from 1440 (24:00) on.
    pub fn from_minutes(minutes: u32) -> Option<TimeOfDay> {
        (minutes < MINUTES_PER_DAY).then_some(TimeOfDay { minutes: minutes as u16 })
    }

    pub fn minutes(self) -> u32 {
        u32::from(self.minutes)
    }

    /// Hours since midnight, fractional: 18:30 is 18.5.
    pub fn hours(self) -> f32 {
        f32::from(self.minutes) / 60.0
    }
}

impl fmt::Display for TimeOfDay {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:02}:{:02}", self.minutes / 60, self.minutes % 60)
    }
}

/// Distance attenuation of point, spot and area-light samples: `1 / (c + l·d + q·d²)`, times a
/// window that takes it smoothly to zero at the light's range. `constant` must be positive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attenuation {
    pub constant: f32,
    pub linear: f32,
    pub quadratic: f32,
}

impl Attenuation {
    /// The book's lamps divide by (0.03·3.14·3.14·d)² ≈ 0.0875·d² [L6073–6082], which is infinite
    /// at the lamp and above 1 within 3.4 m of it. GAP: we add the constant 1, so the factor
    /// never exceeds 1 and barely changes beyond a few metres.
    pub const BOOK: Attenuation = Attenuation { constant: 1.0, linear: 0.0, quadratic: 0.0875 };

    /// The factor at `distance` from a light reaching `range`: the window
    /// `saturate(1 − (d/range)⁴)²` (Karis 2013) divided by `c + l·d + q·d²`. It is exactly 0 from
    /// `range` on, so culling lights by their range (`SceneLights::reaching`) changes no pixel;
    /// it is 0 for a range that is not positive, and never NaN for finite coefficients.
    pub fn factor(&self, distance: f32, range: f32) -> f32 {
        let distance = distance.max(0.0);
        // Not `distance >= range`, which lets a NaN range through.
        if distance.partial_cmp(&range) != Some(std::cmp::Ordering::Less) {
            return 0.0;
        }
        let window = unit_interval(1.0 - (distance / range).powi(4)).powi(2);
        window / (self.constant + self.linear * distance + self.quadratic * distance * distance)
    }
}

/// What the scene's lights look like; everything the book leaves open (spec §7, gaps 1–2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSettings {
    pub time_of_day: TimeOfDay,
    pub attenuation: Attenuation,
    pub lamp_color: Vec3,
    pub lamp_range: f32,
    /// The street lamps are on while the sun stands lower than this, degrees of elevation.
    pub lamps_on_below_sun_degrees: f32,
    pub headlights: bool,
    pub headlight_color: Vec3,
    pub headlight_range: f32,
    /// Half-angle of the spot cone, from its axis.
    pub spot_cutoff_degrees: f32,
    /// The exponent f of (cos α)^f (book eq. 6.41).
    pub spot_falloff: f32,
    pub area_range: f32,
    /// The sun stands here (towards it) with the sky of that sun, whatever the time of day:
    /// the book's chapter-8 clients light from their own direction (book §8.3).
    pub fixed_sun: Option<Vec3>,
}

impl Default for LightSettings {
    fn default() -> Self {
        LightSettings {
            time_of_day: TimeOfDay::NOON,
            attenuation: Attenuation::BOOK,
            // GAP: the book's light colour defaults to white [L6043]; ours is a warm white, as
            // street lamps are.
            lamp_color: Vec3::new(1.0, 0.9, 0.75),
            // Where BOOK attenuation is down to 1.3 %, so the window cuts off little light.
            lamp_range: 30.0,
            // GAP: the book's lamps are lit all day. Ours come on a little before sunset and go
            // off a little after sunrise; 10° keeps them on at DUSK (17:30) whatever the race's
            // noon sun, which stands at most 7.5° high then (`sun_direction_at`).
            lamps_on_below_sun_degrees: 10.0,
            headlights: true,
            // GAP: twice a lamp's strength, so the road 10 m ahead gets about 0.2.
            headlight_color: Vec3::new(2.0, 1.95, 1.8),
            headlight_range: 40.0,
            // GAP: the book client's cutoff 0.2 (peers.md) has no unit. As a full aperture β
            // (eq. 6.42 tests α < β/2) it would be a 5.7° pencil, as a cosine a 78° flood; as a
            // half-angle in radians it is an 11.5° cone, a low beam's spread.
            spot_cutoff_degrees: 0.2_f32.to_degrees(),
            spot_falloff: 8.0,
            // The tunnels' lights hang 4 m up (peers.md); 12 m covers the walls and the road.
            area_range: 12.0,
            fixed_sun: None,
        }
    }
}

/// The directional light (book §6.7.1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sun {
    /// Unit vector towards the sun.
    pub direction: Vec3,
    /// Linear RGB.
    pub color: Vec3,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLight {
    pub position: Vec3,
    pub color: Vec3,
    pub range: f32,
}

/// A spotlight (book eq. 6.41–6.42): lights a point only where the angle α between `direction`
/// and the direction to the point has cos α > `cos_cutoff`, scaled by (cos α)^`falloff`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpotLight {
    pub position: Vec3,
    /// Unit axis of the cone.
    pub direction: Vec3,
    pub color: Vec3,
    pub cos_cutoff: f32,
    pub falloff: f32,
    pub range: f32,
}

/// A rectangle: centre, half-extent vectors along the frame's x and z axes, the unit emitting
/// normal (one-sided), radiance colour. A point p is on the lit side when
/// `dot(p − center, normal) > 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RectLight {
    pub center: Vec3,
    pub half_u: Vec3,
    pub half_v: Vec3,
    pub normal: Vec3,
    pub color: Vec3,
    pub range: f32,
}

/// Every light of a frame, in world space.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneLights {
    pub sun: Option<Sun>,
    /// The ambient radiance L_amb of book eq. 6.58, added once, not per light.
    pub ambient: Vec3,
    pub points: Vec<PointLight>,
    pub spots: Vec<SpotLight>,
    pub rects: Vec<RectLight>,
    /// The sky at the same time: the sun's direction even below the horizon, for twilight.
    pub sky: Sky,
}

/// Which kinds of light a set contains (decides which shader code paths a frame builds).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LightKinds {
    pub sun: bool,
    pub point: bool,
    pub spot: bool,
    pub rect: bool,
}

/// How many lights of each kind reach one draw: a lit pipeline is compiled for exactly these,
/// its light loops unrolled (llvmpipe runs a loop over a count it reads at run time at about
/// 1.4 times the cost of the same lights in straight-line code).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LightCounts {
    pub sun: bool,
    pub points: u16,
    pub spots: u16,
    pub rects: u16,
}

impl LightCounts {
    pub fn kinds(&self) -> LightKinds {
        LightKinds { sun: self.sun, point: self.points > 0, spot: self.spots > 0, rect: self.rects > 0 }
    }
}

/// The lights that can reach one draw: indices into SceneLights' vectors.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LightList {
    pub sun: bool,
    pub points: Vec<u32>,
    pub spots: Vec<u32>,
    pub rects: Vec<u32>,
}

impl LightList {
    /// The number of lights, the sun counting as one.
    pub fn len(&self) -> usize {
        usize::from(self.sun) + self.points.len() + self.spots.len() + self.rects.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn kinds(&self) -> LightKinds {
        self.counts().kinds()
    }

    /// The counts of each kind; at most u16::MAX of a kind (a plan keeps far fewer).
    pub fn counts(&self) -> LightCounts {
        let count = |n: usize| n.min(u16::MAX as usize) as u16;
        LightCounts {
            sun: self.sun,
            points: count(self.points.len()),
            spots: count(self.spots.len()),
            rects: count(self.rects.len()),
        }
    }

    /// Cuts the list to at most `max_point_spots` points and spots together and `max_rects`
    /// rectangles, keeping those nearest `centre` in their listed order; returns how many lights
    /// it left out. The spots, the headlights, are kept or left out together, at the nearest
    /// one's distance (`as_a_pair`). A list within both limits is unchanged.
    pub fn keep_nearest(
        &mut self,
        lights: &SceneLights,
        centre: Vec3,
        max_point_spots: usize,
        max_rects: usize,
    ) -> usize {
        let before = self.len();
        let distance = |position: Vec3| position.distance_squared(centre);
        if self.points.len() + self.spots.len() > max_point_spots {
            // A point by its index, the spots together as None.
            let spots_at =
                self.spots.iter().map(|&i| distance(lights.spots[i as usize].position)).min_by(f32::total_cmp);
            let mut by_distance: Vec<(f32, Option<u32>)> = (self.points.iter())
                .map(|&i| (distance(lights.points[i as usize].position), Some(i)))
                .chain(spots_at.map(|d| (d, None)))
                .collect();
            by_distance.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (mut room, mut points, mut spots_kept) = (max_point_spots, Vec::new(), false);
            for (_, light) in by_distance {
                let size = if light.is_some() { 1 } else { self.spots.len() };
                if size <= room {
                    room -= size;
                    match light {
                        Some(i) => points.push(i),
                        None => spots_kept = true,
                    }
                }
            }
            points.sort_unstable();
            self.points = points;
            if !spots_kept {
                self.spots.clear();
            }
        }
        if self.rects.len() > max_rects {
            let mut by_distance: Vec<(f32, u32)> =
                self.rects.iter().map(|&i| (distance(lights.rects[i as usize].center), i)).collect();
            by_distance.sort_by(|a, b| a.0.total_cmp(&b.0));
            self.rects = by_distance[..max_rects].iter().map(|r| r.1).collect();
            self.rects.sort_unstable();
        }
        before - self.len()
    }
}

/// The book's sun colour (0.9, 0.9, 0.9) [L5961], reached once the sun stands high.
const SUN_COLOR: f32 = 0.9;
/// GAP (the book's sun has one colour): the sun gains strength over its first 15° of elevation
/// and turns from `SUN_HORIZON_TINT` to white by 30°; these are the sines of those angles.
const SUN_FULL_STRENGTH_SINE: f32 = 0.258_819;
const SUN_WHITE_SINE: f32 = 0.5;
const SUN_HORIZON_TINT: Vec3 = Vec3::new(1.0, 0.5, 0.25);
/// GAP: the book's clients ignore `cloudDensity` [L9612]; a fully overcast sky halves the sun.
const CLOUD_DIMMING: f32 = 0.5;
/// GAP (spec §7, gap 4: no ambient level): moonlight and starlight, slightly blue, so that nothing
/// is ever pitch black; and the clear day sky.
const NIGHT_AMBIENT: Vec3 = Vec3::new(0.02, 0.022, 0.03);
const DAY_AMBIENT: Vec3 = Vec3::new(0.16, 0.17, 0.2);
/// The sky brightens from civil twilight (sun 6° below the horizon) until the sun is 20° up;
/// sines of those elevations.
const TWILIGHT_START_SINE: f32 = -0.104_528;
const DAY_SKY_SINE: f32 = 0.342_02;

/// The sun at `time`, or `None` while it is below the horizon. See `sun_direction_at` for its path.
pub fn sun_at(weather: &Weather, time: TimeOfDay) -> Option<Sun> {
    let direction = sun_direction_at(weather, time);
    // The sine of the sun's elevation.
    let height = direction.y;
    if height <= 0.0 {
        return None;
    }
    let clouds = 1.0 - CLOUD_DIMMING * unit_interval(weather.cloud_density);
    let strength = SUN_COLOR * clouds * smoothstep(0.0, SUN_FULL_STRENGTH_SINE, height);
    let tint = SUN_HORIZON_TINT.lerp(Vec3::ONE, smoothstep(0.0, SUN_WHITE_SINE, height));
    Some(Sun { direction, color: strength * tint })
}

/// The ambient term L_amb of book eq. 6.58: the sky's light, fading through twilight to a dim
/// moonlight that is never zero.
pub fn sky_ambient(weather: &Weather, time: TimeOfDay) -> Vec3 {
    let height = sun_direction_at(weather, time).y;
    NIGHT_AMBIENT.lerp(DAY_AMBIENT, smoothstep(TWILIGHT_START_SINE, DAY_SKY_SINE, height))
}

/// Whether the street lamps are on: while the sun at the settings' time stands lower than
/// `lamps_on_below_sun_degrees`, so from dusk until after dawn.
pub fn lamps_on(weather: &Weather, settings: &LightSettings) -> bool {
    let height = sun_direction_at(weather, settings.time_of_day).y;
    height < settings.lamps_on_below_sun_degrees.to_radians().sin()
}

/// GAP: the book's server moves the sun over time [L5999] but never says how. The race's
/// direction is the sun at noon; the sun turns about the axis p = cos(e0)·up − sin(e0)·s (s the
/// noon azimuth, e0 the noon elevation; p ⟂ the noon direction) by the hour angle, 15° an hour.
/// So it crosses the horizon at 06:00 and 18:00 whatever e0 is, rising on the side s × up, and
/// stands lowest at midnight, at −e0.
pub fn sun_direction_at(weather: &Weather, time: TimeOfDay) -> Vec3 {
    let noon = weather.sun_direction.normalize_or(Vec3::Y);
    let horizontal = Vec3::new(noon.x, 0.0, noon.z);
    // A sun straight overhead has no azimuth: any horizontal one will do.
    let azimuth = horizontal.try_normalize().unwrap_or(Vec3::X);
    let axis = horizontal.length() * Vec3::Y - noon.y * azimuth;
    let hour_angle =
        (time.minutes() as f32 - MINUTES_PER_DAY as f32 / 2.0) * (std::f32::consts::TAU / MINUTES_PER_DAY as f32);
    // Rodrigues' rotation of a vector perpendicular to the axis.
    noon * hour_angle.cos() + axis.cross(noon) * hour_angle.sin()
}

/// Where the headlight spots sit in car space. Our car frame looks down −z like the book's
/// (`sim::PhysicsDynamic::frame`, `model::CarModel`), so the book's (±0.6, 0.5, −1.9) needs no
/// mirroring, but that point lies inside both our cars. Ours sit 3 cm in front of our glTF car's
/// headlight lenses, centred at (±0.6, 0.6) with their faces at z = −2.12
/// (xtask/src/car_model.rs), which is also ahead of the book's box car's nose at z = −2.
const HEADLIGHT_POSITIONS: [Vec3; 2] = [Vec3::new(-0.6, 0.6, -2.15), Vec3::new(0.6, 0.6, -2.15)];
/// GAP: the book gives no headlight direction. Dipped 3° below the car's forward, the beams'
/// axes meet the road about 11 m ahead.
const HEADLIGHT_DIP_DEGREES: f32 = 3.0;

/// The car's two headlights in world space, or none when they are off (or `car_frame` squashes
/// the forward direction to nothing).
pub fn headlights(car_frame: Mat4, settings: &LightSettings) -> Vec<SpotLight> {
    if !settings.headlights {
        return Vec::new();
    }
    let dip = HEADLIGHT_DIP_DEGREES.to_radians();
    let local_direction = Vec3::new(0.0, -dip.sin(), -dip.cos());
    // A direction is carried with w = 0, so the car's position does not bend it (spec §1.3: the
    // book's listing multiplies directions like points).
    let Some(direction) = car_frame.transform_vector3(local_direction).try_normalize() else {
        return Vec::new();
    };
    // Clamped so that 0° (cos 1) and 90° (cos 0, not cos's −4e-8) both work; NaN becomes 0°.
    let cos_cutoff = (90.0 * unit_interval(settings.spot_cutoff_degrees / 90.0)).to_radians().cos().max(0.0);
    HEADLIGHT_POSITIONS
        .map(|position| SpotLight {
            position: car_frame.transform_point3(position),
            direction,
            color: settings.headlight_color,
            cos_cutoff,
            falloff: settings.spot_falloff.max(0.0),
            range: settings.headlight_range,
        })
        .to_vec()
}

/// The headlights' projected pattern (book §7.7.5) at `st`, the point across the spot's cone
/// (−1…1 each way from its axis, x to the car's right, y up; the cone's edge at |st| = 1): a low
/// beam's lens pattern of ours. Dark above a sharp cut-off line 1.7° above the beam's axis (1.3°
/// below the horizontal, the axis dipping 3°), which rises at 15° on the right, the kerb's side in
/// right-hand traffic; a hot spot just under it, a wide spread below, fading to 0 at the cone.
pub fn headlight_pattern_at(st: glam::Vec2) -> f32 {
    let r = st.length();
    // NaN too: only a point inside the cone is lit.
    if r.is_nan() || r >= 1.0 {
        return 0.0;
    }
    let cut_off = HEADLIGHT_CUT_OFF + st.x.max(0.0) * 15f32.to_radians().tan();
    if st.y > cut_off {
        return 0.0;
    }
    let gauss =
        |x: f32, y: f32, cx: f32, cy: f32, sx: f32, sy: f32| (-((x - cx) / sx).powi(2) - ((y - cy) / sy).powi(2)).exp();
    let hot_spot = gauss(st.x, st.y, 0.1, HEADLIGHT_CUT_OFF - 0.12, 0.45, 0.12);
    let spread = 0.45 * gauss(st.x, st.y, 0.0, -0.15, 0.8, 0.4);
    // Dark from 98 % of the radius out, so the cone's edge texels are 0.
    let edge = ((0.98 - r) / 0.13).clamp(0.0, 1.0);
    (hot_spot + spread).min(1.0) * edge * edge * (3.0 - 2.0 * edge)
}

/// Where the pattern's cut-off line crosses the beam's axis and to its left, in units of the
/// cone's radius.
const HEADLIGHT_CUT_OFF: f32 = 0.15;

/// `headlight_pattern_at` as a `size`² image, each texel at its centre, row 0 at the top, the
/// value in every channel (linear, 8 bits).
pub fn headlight_pattern(size: u32) -> crate::texture::TexelImage {
    let mut rgba = Vec::with_capacity((4 * size * size) as usize);
    for row in 0..size {
        for column in 0..size {
            let st = glam::Vec2::new(
                (column as f32 + 0.5) / size as f32 * 2.0 - 1.0,
                1.0 - (row as f32 + 0.5) / size as f32 * 2.0,
            );
            let value = (headlight_pattern_at(st) * 255.0).round() as u8;
            rgba.extend([value, value, value, 255]);
        }
    }
    crate::texture::TexelImage { width: size, height: size, rgba }
}

/// GAP: the book never says where a lamp's light sits (spec §1.2). Ours is on the lamp's axis
/// this far below the head cube, so it lights the head's underside like a glowing shade and is
/// not inside the cube. The pole reaches up to the head (`world::lamp_mesh`), so the point lies
/// in the pole's top: harmless while only the sun casts shadows (book §8.3), but a lamp mesh must
/// not cast shadows for its own light if lamp shadows are ever added.
const LAMP_LIGHT_BELOW_HEAD: f32 = 0.05;

fn lamp_light(lamp: &Lamp, settings: &LightSettings) -> PointLight {
    let head_bottom = lamp.height - LAMP_HEAD_SIDE.min(lamp.height);
    PointLight {
        position: lamp.position + Vec3::Y * (head_bottom - LAMP_LIGHT_BELOW_HEAD).max(0.0),
        color: settings.lamp_color,
        range: settings.lamp_range,
    }
}

/// An area light as a rectangle; `None` for a frame with no y axis, which gives no emitting side.
fn rect_light(light: &AreaLight, range: f32) -> Option<RectLight> {
    let frame = light.frame;
    // Book L6194/L6317: the emitter normal is the frame's y column and only the −y side is lit
    // (the tunnel floor below a light). The book's frames are left-handed (x × y = −z), so the
    // normal is read from the y column, never derived from x and z.
    let normal = -frame.y_axis.truncate().try_normalize()?;
    Some(RectLight {
        center: frame.transform_point3(Vec3::ZERO),
        half_u: frame.x_axis.truncate() * (0.5 * light.size[0]),
        half_v: frame.z_axis.truncate() * (0.5 * light.size[1]),
        normal,
        color: Vec3::from(light.color),
        range,
    })
}

/// Every light of the race for one frame: the sun and sky at the settings' time, a point light
/// per street lamp while they are on (`lamps_on`), the car's headlights, a rectangle per area
/// light.
pub fn scene_lights(race: &Race, car_frame: Mat4, settings: &LightSettings) -> SceneLights {
    // A fixed sun is the race's noon sun moved there.
    let (weather, settings) = match settings.fixed_sun {
        Some(sun) => {
            let weather = Weather { sun_direction: sun.normalize_or(Vec3::Y), ..race.weather };
            (weather, LightSettings { time_of_day: TimeOfDay::NOON, ..*settings })
        }
        None => (race.weather, *settings),
    };
    let settings = &settings;
    let lamps = if lamps_on(&weather, settings) { race.lamps.as_slice() } else { &[] };
    SceneLights {
        sun: sun_at(&weather, settings.time_of_day),
        ambient: sky_ambient(&weather, settings.time_of_day),
        points: lamps.iter().map(|lamp| lamp_light(lamp, settings)).collect(),
        spots: headlights(car_frame, settings),
        rects: race.area_lights.iter().filter_map(|light| rect_light(light, settings.area_range)).collect(),
        sky: Sky::at(&weather, settings.time_of_day),
    }
}

/// Slack of the culling tests, metres and radians: it covers f32 rounding, so that a light
/// culled from a box is dark at every point of it.
const CULL_SLACK: f32 = 1e-3;
const CULL_SLACK_ANGLE: f32 = 1e-3;

impl SceneLights {
    pub fn kinds(&self) -> LightKinds {
        LightKinds {
            sun: self.sun.is_some(),
            point: !self.points.is_empty(),
            spot: !self.spots.is_empty(),
            rect: !self.rects.is_empty(),
        }
    }

    /// Lights whose bounding volume (sphere of `range`; for spots the cone; for rects the range
    /// box in front of the emitting side) can reach `bounds`. Conservative: a light left out gives
    /// nothing to any point of `bounds`, while one listed may still give nothing.
    pub fn reaching(&self, bounds: &Aabb) -> LightList {
        LightList {
            sun: self.sun.is_some(),
            points: indices_where(&self.points, |light| sphere_reaches(light.position, light.range, bounds)),
            spots: self.as_a_pair(indices_where(&self.spots, |light| spot_reaches(light, bounds))),
            rects: indices_where(&self.rects, |light| rect_reaches(light, bounds)),
        }
    }

    /// The spots are the car's headlights, which go together: a box either reaches gets both.
    /// Their beams overlap almost everywhere they reach, and the one a box gets for nothing
    /// gives it exactly nothing (beyond its cone or range); a draw lit by one headlight alone is
    /// a pipeline of its own (`LightCounts`) that the car meets only at the edges of their
    /// reach, for one frame here and there, which a lap's precompile cannot foresee.
    fn as_a_pair(&self, spots: Vec<u32>) -> Vec<u32> {
        if spots.is_empty() { spots } else { (0..self.spots.len() as u32).collect() }
    }
}

impl SceneLights {
    /// The lights that can reach a box given in a mesh's own space, placed in the world by the
    /// rigid `frame`: `reaching` of the placed box, and a spot must also reach the box in the
    /// mesh's own space. There the car's body stays behind its own headlights however the car
    /// turns, while the world box around the turned car takes in the lamps' apexes.
    pub fn reaching_placed(&self, bounds: &Aabb, frame: Mat4) -> LightList {
        let mut list = self.reaching(&bounds.transformed(frame));
        let to_local = frame.inverse();
        list.spots.retain(|&i| {
            let spot = &self.spots[i as usize];
            let direction = to_local.transform_vector3(spot.direction);
            let local = SpotLight { position: to_local.transform_point3(spot.position), direction, ..*spot };
            // Only a rigid frame keeps the cone's angle and range as they are.
            !direction.is_finite() || (direction.length() - 1.0).abs() > 1e-3 || spot_reaches(&local, bounds)
        });
        list.spots = self.as_a_pair(list.spots);
        list
    }
}

fn indices_where<T>(lights: &[T], reaches: impl Fn(&T) -> bool) -> Vec<u32> {
    (0..lights.len() as u32).filter(|&i| reaches(&lights[i as usize])).collect()
}

/// Whether a ball of `range` about `centre` meets the box; `Attenuation::factor` is zero outside.
fn sphere_reaches(centre: Vec3, range: f32, bounds: &Aabb) -> bool {
    if range.is_nan() || range <= 0.0 {
        return false;
    }
    // Not `Vec3::clamp`, which asserts min ≤ max.
    let nearest = centre.max(bounds.min).min(bounds.max);
    nearest.distance_squared(centre) <= (range + CULL_SLACK).powi(2)
}

fn spot_reaches(spot: &SpotLight, bounds: &Aabb) -> bool {
    if !sphere_reaches(spot.position, spot.range, bounds) {
        return false;
    }
    let half = 0.5 * bounds.size();
    let to_centre = bounds.center() - spot.position;
    // A cone no wider than a half-space lies in front of its apex plane.
    let farthest_ahead = to_centre.dot(spot.direction) + half.dot(spot.direction.abs());
    if spot.cos_cutoff >= 0.0 && farthest_ahead < -CULL_SLACK {
        return false;
    }
    // The cone against the box's bounding sphere: seen from the apex, the sphere's directions lie
    // within asin(radius / distance) of its centre's.
    let radius = half.length();
    let distance = to_centre.length();
    if distance <= radius + CULL_SLACK {
        return true;
    }
    let off_axis = (to_centre.dot(spot.direction) / distance).clamp(-1.0, 1.0).acos();
    let spread = (radius / distance).asin();
    off_axis - spread < spot.cos_cutoff.clamp(-1.0, 1.0).acos() + CULL_SLACK_ANGLE
}

fn rect_reaches(rect: &RectLight, bounds: &Aabb) -> bool {
    if rect.range.is_nan() || rect.range <= 0.0 {
        return false;
    }
    // Every point within range of the rectangle lies in its box grown by the range.
    let reach = rect.half_u.abs() + rect.half_v.abs() + Vec3::splat(rect.range + CULL_SLACK);
    let near = bounds.min.cmple(rect.center + reach).all() && bounds.max.cmpge(rect.center - reach).all();
    // The lit side, widened by the rectangle's own depth along the normal: a shader that tests
    // each sample point (book L6317) instead of the centre is covered too when a frame is sheared.
    let depth = rect.half_u.dot(rect.normal).abs() + rect.half_v.dot(rect.normal).abs();
    let half = 0.5 * bounds.size();
    let farthest_in_front = (bounds.center() - rect.center).dot(rect.normal) + half.dot(rect.normal.abs());
    near && farthest_in_front > -(depth + CULL_SLACK)
}

/// Clamps to [0, 1], NaN to 0 (`f32::clamp` keeps a NaN).
pub(crate) fn unit_interval(x: f32) -> f32 {
    if x >= 1.0 {
        1.0
    } else if x > 0.0 {
        x
    } else {
        0.0
    }
}

pub(crate) fn smoothstep(edge0: f32, edge1: f32, x: f32) -> f32 {
    let t = unit_interval((x - edge0) / (edge1 - edge0));
    t * t * (3.0 - 2.0 * t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::{default_race, load_race};
    use crate::sim::PhysicsDynamic;
    use glam::{Vec3Swizzles, Vec4};
    use std::path::Path;

    fn book_race() -> Option<Race> {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/nvmc-book/race-chapter4.js");
        if !path.is_file() {
            println!("note: {} is absent; skipping the book-race checks", path.display());
            return None;
        }
        Some(load_race(&path).unwrap_or_else(|e| panic!("{e}")))
    }

    fn at(text: &str) -> TimeOfDay {
        TimeOfDay::parse(text).unwrap_or_else(|e| panic!("{e}"))
    }

    fn weather(sun_direction: Vec3) -> Weather {
        Weather { sun_direction: sun_direction.normalize(), cloud_density: 0.0, rain_strength: 0.0 }
    }

    /// Noon directions to try: the two races', one straight up, a low one, a negative-x one.
    fn weathers() -> Vec<Weather> {
        [
            Vec3::new(0.4319, 0.8639, 0.2592),
            Vec3::new(0.4, 1.0, 0.6),
            Vec3::Y,
            Vec3::new(1.0, 0.1, 0.0),
            Vec3::new(-0.3, 0.5, -0.8),
        ]
        .map(weather)
        .to_vec()
    }

    fn every_minute() -> impl Iterator<Item = TimeOfDay> {
        (0..MINUTES_PER_DAY).map(|m| TimeOfDay::from_minutes(m).unwrap())
    }

    #[test]
    fn time_of_day_parses_hh_mm() {
        assert_eq!(at("12:00"), TimeOfDay::NOON);
        assert_eq!(at("00:00").minutes(), 0);
        assert_eq!(at("23:59").minutes(), 1439);
        assert_eq!(at("17:30"), TimeOfDay::DUSK);
        assert_eq!(at("23:00"), TimeOfDay::NIGHT);
        assert_eq!(at("7:05").minutes(), 7 * 60 + 5);
        assert_eq!(at("07:05"), at("7:05"));
        for bad in [
            "24:00", "12:60", "", "ab:cd", "-1:00", "+1:00", "12:5", "12:000", "123:00", "12-00", " 12:00", ":", "1200",
        ] {
            let error = TimeOfDay::parse(bad).expect_err(bad);
            assert!(error.contains("HH:MM") && error.contains(&format!("{bad:?}")), "{error}");
        }
        assert_eq!(TimeOfDay::parse("25:00").unwrap_err(), "expected HH:MM with HH 00–23 and MM 00–59, got \"25:00\"");
    }

    #[test]
    fn time_of_day_displays_and_parses_back() {
        for time in every_minute() {
            assert_eq!(at(&time.to_string()), time);
        }
        assert_eq!(at("7:05").to_string(), "07:05");
        assert_eq!(TimeOfDay::from_minutes(1439).map(|t| t.to_string()), Some("23:59".into()));
        assert_eq!(TimeOfDay::from_minutes(1440), None);
        assert_eq!(TimeOfDay::DUSK.hours(), 17.5);
    }

    #[test]
    fn sun_at_noon_follows_the_race() {
        for weather in weathers() {
            let sun = sun_at(&weather, TimeOfDay::NOON).unwrap();
            assert!(sun.direction.abs_diff_eq(weather.sun_direction, 1e-6), "{sun:?} vs {weather:?}");
        }
    }

    #[test]
    fn sun_crosses_the_horizon_at_six_and_eighteen() {
        for weather in weathers() {
            for horizon in ["06:00", "18:00"] {
                assert!(sun_direction_at(&weather, at(horizon)).y.abs() < 1e-5, "{horizon}, {weather:?}");
            }
            for (time, up) in [("05:59", false), ("06:01", true), ("17:59", true), ("18:01", false)] {
                assert_eq!(sun_at(&weather, at(time)).is_some(), up, "{time}, {weather:?}");
            }
            for night in ["23:00", "00:00", "03:00", "18:30"] {
                assert_eq!(sun_at(&weather, at(night)), None, "{night}");
            }
        }
    }

    #[test]
    fn sun_climbs_all_morning() {
        for weather in weathers() {
            let heights: Vec<f32> =
                (6 * 60..=12 * 60).map(|m| sun_direction_at(&weather, TimeOfDay::from_minutes(m).unwrap()).y).collect();
            assert!(heights.windows(2).all(|w| w[1] > w[0]), "{weather:?}");
        }
    }

    #[test]
    fn sun_is_finite_and_unit_all_day() {
        for weather in weathers() {
            for time in every_minute() {
                assert!((sun_direction_at(&weather, time).length() - 1.0).abs() < 1e-5);
                if let Some(sun) = sun_at(&weather, time) {
                    assert!(
                        sun.color.is_finite() && sun.color.min_element() >= 0.0 && sun.color.max_element() <= SUN_COLOR
                    );
                }
            }
        }
    }

    #[test]
    fn sun_is_book_white_high_up_and_warmer_and_dimmer_near_the_horizon() {
        let clear = weather(Vec3::new(0.4, 1.0, 0.6));
        assert!(sun_at(&clear, TimeOfDay::NOON).unwrap().color.abs_diff_eq(Vec3::splat(0.9), 1e-6));
        let early = sun_at(&clear, at("06:20")).unwrap().color;
        assert!(early.x > 2.0 * early.z && early.x < 0.9, "{early}");
        let brightness: Vec<f32> = (6 * 60 + 1..=12 * 60)
            .map(|m| sun_at(&clear, TimeOfDay::from_minutes(m).unwrap()).unwrap().color.x)
            .collect();
        assert!(brightness.windows(2).all(|w| w[1] >= w[0]));
        let overcast = Weather { cloud_density: 1.0, ..clear };
        assert!(sun_at(&overcast, TimeOfDay::NOON).unwrap().color.x < 0.9 * 0.75);
    }

    #[test]
    fn sky_ambient_is_dim_but_never_black_at_night() {
        for weather in weathers() {
            for time in every_minute() {
                let ambient = sky_ambient(&weather, time);
                assert!(ambient.is_finite() && ambient.min_element() >= 0.02 && ambient.max_element() <= 0.2);
            }
            // A sun that stays low at noon keeps a twilight all night, like a far-northern summer.
            if weather.sun_direction.y > DAY_SKY_SINE {
                let noon = sky_ambient(&weather, TimeOfDay::NOON);
                let night = sky_ambient(&weather, TimeOfDay::NIGHT);
                assert_eq!(noon, DAY_AMBIENT);
                assert!(night.max_element() <= 0.03, "{night}");
            }
        }
    }

    #[test]
    fn attenuation_starts_at_one_and_ends_at_the_range() {
        let book = Attenuation::BOOK;
        assert_eq!(book.factor(0.0, 30.0), 1.0);
        assert_eq!(book.factor(30.0, 30.0), 0.0);
        assert_eq!(book.factor(31.0, 30.0), 0.0);
        // Far from the lamp but well inside the range, close to the book's 1/(0.0875·d²).
        // 0.03·3.14·3.14: the book writes π as 3.14.
        let book_at_10 = 1.0 / (0.295_788_f32 * 10.0).powi(2);
        assert!((book.factor(10.0, 1000.0) / book_at_10 - 1.0).abs() < 0.12);
        let samples: Vec<f32> = (0..=3000).map(|i| book.factor(i as f32 * 0.01, 30.0)).collect();
        assert!(samples.windows(2).all(|w| w[1] <= w[0] && w[1] >= 0.0 && w[0] <= 1.0));
        assert!(samples[2999] > 0.0);
    }

    #[test]
    fn attenuation_is_never_nan() {
        let values = [0.0, -1.0, 1e-30, 1e-3, 1.0, 29.999, 30.0, 1e30, f32::INFINITY, f32::NAN, f32::MAX];
        for distance in values {
            for range in values {
                let factor = Attenuation::BOOK.factor(distance, range);
                assert!((0.0..=1.0).contains(&factor), "factor({distance}, {range}) = {factor}");
            }
        }
    }

    #[test]
    fn headlights_shine_ahead_of_the_car_symmetrically() {
        let settings = LightSettings::default();
        for (position, heading) in
            [(Vec3::ZERO, 0.0), (Vec3::new(79.0, 0.0, 2.5), 5.9168), (Vec3::new(-3.0, 1.0, 4.0), 2.0)]
        {
            let car = PhysicsDynamic::at_rest(position, heading);
            let (forward, right) = (car.forward(), car.frame().x_axis.truncate());
            let lights = headlights(car.frame(), &settings);
            assert_eq!(lights.len(), 2);
            for light in &lights {
                assert!((light.position - position).dot(forward) > 2.1, "{light:?}");
                assert!(light.direction.dot(forward) > 0.99 && light.direction.y < 0.0, "{light:?}");
                assert!((light.direction.length() - 1.0).abs() < 1e-5);
                assert!((light.cos_cutoff - 0.2_f32.cos()).abs() < 1e-6 && light.falloff == 8.0);
            }
            let [left, right_light] = [lights[0], lights[1]];
            let across = |light: SpotLight| (light.position - position).dot(right);
            assert!((across(left) + across(right_light)).abs() < 1e-4 && across(left).abs() > 0.5);
            assert!((left.position.y - right_light.position.y).abs() < 1e-5);
            assert_eq!(left.direction, right_light.direction);
        }
    }

    #[test]
    fn headlight_directions_ignore_the_cars_position() {
        let settings = LightSettings::default();
        let here = headlights(PhysicsDynamic::at_rest(Vec3::ZERO, 1.0).frame(), &settings);
        let there = headlights(PhysicsDynamic::at_rest(Vec3::new(50.0, 3.0, -20.0), 1.0).frame(), &settings);
        assert!(here[0].direction.abs_diff_eq(there[0].direction, 1e-6));
    }

    #[test]
    fn headlights_sit_just_in_front_of_both_cars_lamps() {
        let lights = headlights(Mat4::IDENTITY, &LightSettings::default());
        let model = crate::model::default_car().unwrap();
        let lens_material = model.materials.iter().position(|m| m.name == "headlight").unwrap();
        let lenses: Vec<Aabb> =
            model.parts.iter().filter(|p| p.material == lens_material).filter_map(|p| p.mesh.bounds()).collect();
        assert_eq!(lenses.len(), 2);
        for light in &lights {
            let in_front_of = |lens: &Aabb| {
                let p = light.position;
                let over_lens = (lens.min.x..=lens.max.x).contains(&p.x) && (lens.min.y..=lens.max.y).contains(&p.y);
                over_lens && p.z < lens.min.z && p.z > lens.min.z - 0.1
            };
            assert!(lenses.iter().any(in_front_of), "{light:?} vs {lenses:?}");
        }
        let box_car = crate::world::car_body_mesh().bounds().unwrap();
        assert!(lights.iter().all(|light| light.position.z < box_car.min.z));
    }

    #[test]
    fn headlights_off_or_degenerate_give_none() {
        let off = LightSettings { headlights: false, ..LightSettings::default() };
        assert!(headlights(Mat4::IDENTITY, &off).is_empty());
        assert!(headlights(Mat4::ZERO, &LightSettings::default()).is_empty());
        let cone = |degrees: f32| {
            let settings = LightSettings { spot_cutoff_degrees: degrees, ..LightSettings::default() };
            headlights(Mat4::IDENTITY, &settings)[0].cos_cutoff
        };
        assert_eq!(cone(0.0), 1.0);
        assert_eq!(cone(90.0), 0.0);
        assert_eq!(cone(120.0), 0.0);
        assert_eq!(cone(f32::NAN), 1.0);
    }

    fn all_finite(lights: &SceneLights) -> bool {
        let sun = lights.sun.is_none_or(|s| s.direction.is_finite() && s.color.is_finite());
        let points = lights.points.iter().all(|l| l.position.is_finite() && l.color.is_finite() && l.range.is_finite());
        let spots = lights.spots.iter().all(|l| {
            [l.position, l.direction, l.color].iter().all(|v| v.is_finite())
                && [l.cos_cutoff, l.falloff, l.range].iter().all(|x| x.is_finite())
        });
        let rects = lights.rects.iter().all(|l| {
            [l.center, l.half_u, l.half_v, l.normal, l.color].iter().all(|v| v.is_finite()) && l.range.is_finite()
        });
        sun && points && spots && rects && lights.ambient.is_finite()
    }

    fn check_race_lights(race: &Race) {
        let car = PhysicsDynamic::at_rest(race.start.position, race.start.heading).frame();
        let lights = scene_lights(race, car, &LightSettings::default());
        assert!(all_finite(&lights));
        assert!(lights.points.is_empty(), "the lamps are off at noon");
        assert_eq!(lights.rects.len(), race.area_lights.len());
        assert_eq!(lights.spots.len(), 2);
        assert!(lights.sun.is_some());
        assert_eq!(
            lights.kinds(),
            LightKinds { sun: true, point: false, spot: true, rect: !race.area_lights.is_empty() }
        );
        let night =
            scene_lights(race, car, &LightSettings { time_of_day: TimeOfDay::NIGHT, ..LightSettings::default() });
        assert_eq!(night.sun, None);
        assert!(night.ambient.min_element() > 0.0 && all_finite(&night));
        assert_eq!(night.points.len(), race.lamps.len());
        for (light, lamp) in night.points.iter().zip(&race.lamps) {
            let top = lamp.position + Vec3::Y * lamp.height;
            let below_top = top.y - light.position.y;
            assert!(
                light.position.xz() == lamp.position.xz()
                    && below_top > LAMP_HEAD_SIDE
                    && below_top < LAMP_HEAD_SIDE + 0.1
            );
        }
        for rect in &lights.rects {
            assert!(rect.normal.y < -0.99, "{rect:?}");
            // The road below the light is lit, and `reaching` lists the light for a box there.
            let floor = Vec3::new(rect.center.x, 0.0, rect.center.z);
            assert!((floor - rect.center).dot(rect.normal) > 0.0);
            let floor_box = Aabb { min: floor - Vec3::new(1.0, 0.0, 1.0), max: floor + Vec3::new(1.0, 0.1, 1.0) };
            let index = lights.rects.iter().position(|r| r == rect).unwrap() as u32;
            assert!(lights.reaching(&floor_box).rects.contains(&index));
            let above =
                Aabb { min: rect.center + Vec3::new(-1.0, 0.1, -1.0), max: rect.center + Vec3::new(1.0, 2.0, 1.0) };
            assert!(!lights.reaching(&above).rects.contains(&index));
        }
    }

    #[test]
    fn lamps_are_on_from_dusk_until_after_dawn() {
        let race = default_race();
        let car = PhysicsDynamic::at_rest(race.start.position, race.start.heading).frame();
        let lamps_at = |time: &str, threshold: f32| {
            let settings = LightSettings {
                time_of_day: at(time),
                lamps_on_below_sun_degrees: threshold,
                ..LightSettings::default()
            };
            scene_lights(&race, car, &settings).points.len()
        };
        let default = LightSettings::default().lamps_on_below_sun_degrees;
        assert_eq!(lamps_at("12:00", default), 0, "noon");
        for time in ["17:30", "23:00", "03:00", "06:15"] {
            assert_eq!(lamps_at(time, default), race.lamps.len(), "{time}");
        }
        assert_eq!(lamps_at("09:00", default), 0);
        // The threshold moves the switch: at 16:00 the sun stands about 25° high.
        assert_eq!(lamps_at("16:00", default), 0);
        assert_eq!(lamps_at("16:00", 30.0), race.lamps.len());
        assert_eq!(lamps_at("23:00", -90.0), 0, "never on");
        assert_eq!(lamps_at("12:00", 90.0), race.lamps.len(), "always on below a sun at the zenith");
        // Whatever a race's noon sun, at DUSK it stands below the default threshold.
        for weather in weathers() {
            let settings = LightSettings { time_of_day: TimeOfDay::DUSK, ..LightSettings::default() };
            assert!(lamps_on(&weather, &settings), "{weather:?}");
        }
    }

    #[test]
    fn default_race_lights() {
        let race = default_race();
        assert!(!race.lamps.is_empty() && !race.area_lights.is_empty());
        check_race_lights(&race);
    }

    #[test]
    fn book_race_lights() {
        if let Some(race) = book_race() {
            assert_eq!((race.lamps.len(), race.area_lights.len()), (12, 7));
            check_race_lights(&race);
        }
    }

    #[test]
    fn degenerate_area_light_frames_are_skipped_or_finite() {
        let light = |frame: Mat4| AreaLight { frame, size: [1.0, 1.0], color: [0.8; 3] };
        assert_eq!(rect_light(&light(Mat4::ZERO), 12.0), None);
        let flat = Mat4::from_cols(Vec4::ZERO, Vec4::Y, Vec4::ZERO, Vec4::new(1.0, 4.0, 2.0, 1.0));
        let rect = rect_light(&light(flat), 12.0).unwrap();
        assert_eq!(
            (rect.center, rect.half_u, rect.half_v, rect.normal),
            (Vec3::new(1.0, 4.0, 2.0), Vec3::ZERO, Vec3::ZERO, Vec3::NEG_Y)
        );
        let lights = SceneLights { rects: vec![rect], ..SceneLights::default() };
        let below = Aabb { min: Vec3::new(0.0, 0.0, 1.0), max: Vec3::new(2.0, 1.0, 3.0) };
        assert_eq!(lights.reaching(&below).rects, vec![0]);
    }

    #[test]
    fn light_lists_count_the_sun_once() {
        let list = LightList { sun: true, points: vec![0, 3], spots: vec![], rects: vec![1] };
        assert_eq!(list.len(), 4);
        assert_eq!(list.kinds(), LightKinds { sun: true, point: true, spot: false, rect: true });
        assert!(LightList::default().is_empty());
        assert_eq!(LightList { sun: true, ..LightList::default() }.len(), 1);
    }

    #[test]
    fn reaching_culls_far_and_behind_boxes() {
        let spot = SpotLight {
            position: Vec3::ZERO,
            direction: Vec3::NEG_Z,
            color: Vec3::ONE,
            cos_cutoff: 0.2_f32.cos(),
            falloff: 8.0,
            range: 40.0,
        };
        let lights = SceneLights {
            points: vec![PointLight { position: Vec3::ZERO, color: Vec3::ONE, range: 10.0 }],
            spots: vec![spot],
            ..SceneLights::default()
        };
        let cube_at = |centre: Vec3| Aabb { min: centre - Vec3::ONE, max: centre + Vec3::ONE };
        assert_eq!(
            lights.reaching(&cube_at(Vec3::new(0.0, 0.0, -20.0))),
            LightList { spots: vec![0], ..LightList::default() }
        );
        assert!(lights.reaching(&cube_at(Vec3::new(0.0, 0.0, 5.0))).spots.is_empty(), "behind the apex");
        assert!(lights.reaching(&cube_at(Vec3::new(15.0, 0.0, -20.0))).spots.is_empty(), "beside the cone");
        assert!(lights.reaching(&cube_at(Vec3::new(0.0, 0.0, -45.0))).is_empty(), "beyond both ranges");
        assert_eq!(lights.reaching(&cube_at(Vec3::new(0.0, 0.0, 5.0))).points, vec![0]);
    }

    /// A lamp on the x axis, reaching 10 m.
    fn lamp_on_x(x: f32) -> PointLight {
        PointLight { position: Vec3::new(x, 0.0, 0.0), color: Vec3::ONE, range: 10.0 }
    }

    #[test]
    fn keep_nearest_cuts_a_long_list_to_the_nearest_lights_in_order() {
        let rect = |x: f32| RectLight {
            center: Vec3::new(x, 4.0, 0.0),
            half_u: Vec3::X,
            half_v: Vec3::Z,
            normal: Vec3::NEG_Y,
            color: Vec3::ONE,
            range: 12.0,
        };
        let lights = SceneLights {
            points: [5.0, -1.0, 3.0, 0.5].map(lamp_on_x).to_vec(),
            rects: [-9.0, 2.0, 8.0].map(rect).to_vec(),
            ..SceneLights::default()
        };
        let full = LightList { sun: true, points: vec![0, 1, 2, 3], spots: vec![], rects: vec![0, 1, 2] };
        let mut within = full.clone();
        assert_eq!(within.keep_nearest(&lights, Vec3::ZERO, 4, 3), 0);
        assert_eq!(within, full, "a list within its limits is left alone");
        let mut cut = full.clone();
        assert_eq!(cut.keep_nearest(&lights, Vec3::ZERO, 2, 1), 4);
        assert_eq!(cut, LightList { sun: true, points: vec![1, 3], spots: vec![], rects: vec![1] });
    }

    #[test]
    fn keep_nearest_keeps_or_leaves_the_headlights_together() {
        let spot = |x: f32| SpotLight {
            position: Vec3::new(x, 0.0, 0.0),
            direction: Vec3::X,
            color: Vec3::ONE,
            cos_cutoff: 0.5,
            falloff: 8.0,
            range: 10.0,
        };
        let lights = SceneLights {
            points: [1.0, 2.0, 4.0].map(lamp_on_x).to_vec(),
            spots: [0.5, 6.0].map(spot).to_vec(),
            ..SceneLights::default()
        };
        let full = LightList { sun: false, points: vec![0, 1, 2], spots: vec![0, 1], rects: vec![] };
        // The nearer spot comes first by distance: the pair takes two of three places.
        let mut three = full.clone();
        assert_eq!(three.keep_nearest(&lights, Vec3::ZERO, 3, 0), 2);
        assert_eq!(three, LightList { points: vec![0], ..full.clone() });
        // One place: the pair does not fit, the nearest lamp does.
        let mut one = full.clone();
        assert_eq!(one.keep_nearest(&lights, Vec3::ZERO, 1, 0), 4);
        assert_eq!(one, LightList { points: vec![0], spots: vec![], ..full.clone() });
        // Nearer the lamps: two come first, the pair does not fit in the place left, the third
        // lamp does.
        let mut far = full.clone();
        assert_eq!(far.keep_nearest(&lights, Vec3::new(2.0, 0.0, 0.0), 3, 0), 2);
        assert_eq!(far, LightList { points: vec![0, 1, 2], spots: vec![], ..full });
    }

    /// SplitMix64: a small deterministic generator for the property tests.
    struct Random(u64);

    impl Random {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        /// Uniform in [lo, hi).
        fn between(&mut self, lo: f32, hi: f32) -> f32 {
            lo + (hi - lo) * ((self.next() >> 40) as f32 / (1u64 << 24) as f32)
        }
        fn vector(&mut self, lo: f32, hi: f32) -> Vec3 {
            Vec3::new(self.between(lo, hi), self.between(lo, hi), self.between(lo, hi))
        }
        fn direction(&mut self) -> Vec3 {
            loop {
                let v = self.vector(-1.0, 1.0);
                if (0.01..=1.0).contains(&v.length_squared()) {
                    return v.normalize();
                }
            }
        }
        fn one_in(&mut self, n: u64) -> bool {
            self.next().is_multiple_of(n)
        }
    }

    fn random_spot(random: &mut Random) -> SpotLight {
        let degrees = match random.next() % 4 {
            0 => 0.0,
            1 => 90.0,
            _ => random.between(0.0, 90.0),
        };
        let settings = LightSettings { spot_cutoff_degrees: degrees, ..LightSettings::default() };
        SpotLight {
            position: random.vector(-10.0, 10.0),
            direction: random.direction(),
            color: Vec3::ONE,
            cos_cutoff: headlights(Mat4::IDENTITY, &settings)[0].cos_cutoff,
            falloff: random.between(0.0, 16.0),
            range: random.between(0.5, 15.0),
        }
    }

    /// An area light with an orthonormal frame, either handedness, or a random affine one.
    fn random_rect(random: &mut Random) -> Option<RectLight> {
        let origin = random.vector(-10.0, 10.0).extend(1.0);
        let frame = if random.one_in(2) {
            let rotation = Mat4::from_quat(glam::Quat::from_axis_angle(random.direction(), random.between(0.0, 7.0)));
            let handedness = if random.one_in(2) { -1.0 } else { 1.0 };
            Mat4::from_cols(rotation.x_axis, rotation.y_axis, rotation.z_axis * handedness, origin)
        } else {
            Mat4::from_cols(
                random.vector(-1.5, 1.5).extend(0.0),
                random.vector(-1.5, 1.5).extend(0.0),
                random.vector(-1.5, 1.5).extend(0.0),
                origin,
            )
        };
        let size = [random.between(0.0, 3.0), random.between(0.0, 3.0)];
        rect_light(&AreaLight { frame, size, color: [0.8; 3] }, random.between(0.5, 15.0))
    }

    fn random_box(random: &mut Random) -> Aabb {
        let min = random.vector(-25.0, 25.0);
        let mut size = random.vector(0.0, 8.0);
        if random.one_in(4) {
            size.y = 0.0;
        }
        Aabb { min, max: min + size }
    }

    /// A point of the box: a corner a quarter of the time, else anywhere inside.
    fn point_in(random: &mut Random, bounds: &Aabb) -> Vec3 {
        let t = if random.one_in(4) {
            Vec3::new((random.next() % 2) as f32, (random.next() % 2) as f32, (random.next() % 2) as f32)
        } else {
            random.vector(0.0, 1.0)
        };
        bounds.min + t * bounds.size()
    }

    fn point_lights_up(light: &PointLight, p: Vec3) -> bool {
        Attenuation::BOOK.factor(p.distance(light.position), light.range) > 0.0
    }

    /// Book eq. 6.42 with our cutoff: (cos α)^f where cos α > cos_cutoff, else 0.
    fn spot_lights_up(light: &SpotLight, p: Vec3) -> bool {
        let cos_angle = (p - light.position).normalize_or_zero().dot(light.direction);
        let cone = cos_angle > light.cos_cutoff && cos_angle.powf(light.falloff) > 0.0;
        cone && Attenuation::BOOK.factor(p.distance(light.position), light.range) > 0.0
    }

    /// Whether any of many sample points of the rectangle lights `p`, testing the lit side at the
    /// sample (book L6317) or at the centre (`RectLight`'s convention).
    fn rect_lights_up(light: &RectLight, p: Vec3, random: &mut Random) -> bool {
        let corners = [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0), (0.0, 0.0)];
        let inside = (0..24).map(|_| (random.between(-1.0, 1.0), random.between(-1.0, 1.0)));
        let centre_side = (p - light.center).dot(light.normal) > 0.0;
        corners.into_iter().chain(inside).any(|(a, b)| {
            let sample = light.center + a * light.half_u + b * light.half_v;
            let lit_side = centre_side || (p - sample).dot(light.normal) > 0.0;
            lit_side && Attenuation::BOOK.factor(p.distance(sample), light.range) > 0.0
        })
    }

    #[test]
    fn reaching_never_drops_a_light_that_lights_the_box() {
        let mut random = Random(0x5EED_0F11_6475);
        let (mut lit_samples, mut culled) = ([0usize; 3], [0usize; 3]);
        for _ in 0..400 {
            let lights = SceneLights {
                sun: None,
                ambient: Vec3::ZERO,
                points: vec![PointLight {
                    position: random.vector(-10.0, 10.0),
                    color: Vec3::ONE,
                    range: random.between(0.5, 15.0),
                }],
                spots: vec![random_spot(&mut random)],
                rects: random_rect(&mut random).into_iter().collect(),
                sky: Sky::default(),
            };
            for _ in 0..25 {
                let bounds = random_box(&mut random);
                let listed = lights.reaching(&bounds);
                culled[0] += usize::from(listed.points.is_empty());
                culled[1] += usize::from(listed.spots.is_empty());
                culled[2] += usize::from(listed.rects.is_empty() && !lights.rects.is_empty());
                for _ in 0..40 {
                    let p = point_in(&mut random, &bounds);
                    let lit = [
                        point_lights_up(&lights.points[0], p),
                        spot_lights_up(&lights.spots[0], p),
                        lights.rects.first().is_some_and(|rect| rect_lights_up(rect, p, &mut random)),
                    ];
                    let kept = [!listed.points.is_empty(), !listed.spots.is_empty(), !listed.rects.is_empty()];
                    for kind in 0..3 {
                        assert!(
                            !lit[kind] || kept[kind],
                            "light kind {kind} lights {p} in {bounds:?} but was culled: {lights:?}"
                        );
                        lit_samples[kind] += usize::from(lit[kind]);
                    }
                }
            }
        }
        // The test means something only if both outcomes happen often.
        assert!(lit_samples.iter().all(|&n| n > 2000), "{lit_samples:?}");
        assert!(culled.iter().all(|&n| n > 1000), "{culled:?}");
    }

    /// A turned car: the world box around it takes in its headlights, its own box does not.
    #[test]
    fn a_cars_body_is_not_lit_by_its_own_headlights() {
        let frame = Mat4::from_rotation_translation(glam::Quat::from_rotation_y(0.7), Vec3::new(30.0, 0.0, -12.0));
        let lights = SceneLights { spots: headlights(frame, &LightSettings::default()), ..SceneLights::default() };
        // Our glTF car's body, in car space (xtask/src/car_model.rs).
        let body = Aabb { min: Vec3::new(-0.9, 0.0, -2.1), max: Vec3::new(0.9, 1.3, 2.1) };
        assert_eq!(lights.reaching(&body.transformed(frame)).spots, vec![0, 1], "the world box holds both apexes");
        assert!(lights.reaching_placed(&body, frame).spots.is_empty());
        let road_ahead = Aabb { min: Vec3::new(-2.0, -0.1, -14.0), max: Vec3::new(2.0, 0.0, -6.0) };
        assert_eq!(lights.reaching_placed(&road_ahead, frame).spots, vec![0, 1]);
    }

    /// A box at the edge of one headlight's reach, beside the car: both light it, or neither.
    #[test]
    fn the_headlights_reach_a_box_together() {
        let frame = Mat4::from_rotation_translation(glam::Quat::from_rotation_y(0.3), Vec3::new(-5.0, 0.0, 8.0));
        let settings = LightSettings::default();
        let lights = SceneLights { spots: headlights(frame, &settings), ..SceneLights::default() };
        let (mut one_beam, mut both) = (0, 0);
        for step in 0..400 {
            // Small boxes across the beams' far edge.
            let x = -12.0 + 0.06 * step as f32;
            let centre = frame.transform_point3(Vec3::new(x, 0.0, -settings.headlight_range + 2.0));
            let bounds = Aabb { min: centre - Vec3::splat(0.2), max: centre + Vec3::splat(0.2) };
            let alone = (0..2).filter(|&i| spot_reaches(&lights.spots[i], &bounds)).count();
            one_beam += usize::from(alone == 1);
            let listed = lights.reaching(&bounds).spots;
            assert!(listed.is_empty() || listed == [0, 1], "{listed:?} at {centre}");
            assert_eq!(listed.is_empty(), alone == 0);
            both += usize::from(!listed.is_empty());
        }
        // The test means something only if boxes one beam alone reaches were met.
        assert!(one_beam > 5 && both > one_beam, "one beam {one_beam}, listed {both}");
    }

    #[test]
    fn reaching_placed_never_drops_a_spot_that_lights_the_placed_box() {
        let mut random = Random(0x0DD_CA75);
        let (mut lit_samples, mut culled) = (0usize, 0usize);
        for _ in 0..400 {
            let lights = SceneLights { spots: vec![random_spot(&mut random)], ..SceneLights::default() };
            let rotation = glam::Quat::from_axis_angle(random.direction(), random.between(0.0, 7.0));
            let frame = Mat4::from_rotation_translation(rotation, random.vector(-10.0, 10.0));
            for _ in 0..25 {
                let bounds = random_box(&mut random);
                let kept = !lights.reaching_placed(&bounds, frame).spots.is_empty();
                culled += usize::from(!kept);
                for _ in 0..40 {
                    let p = frame.transform_point3(point_in(&mut random, &bounds));
                    let lit = spot_lights_up(&lights.spots[0], p);
                    assert!(!lit || kept, "the spot lights {p} of {bounds:?} placed by {frame:?} but was culled");
                    lit_samples += usize::from(lit);
                }
            }
        }
        assert!(lit_samples > 2000 && culled > 1000, "lit {lit_samples}, culled {culled}");
    }

    /// The lens pattern: dark above its cut-off line (rising on the right), bright just under it
    /// near the axis, zero at and beyond the cone's edge, and never above 1.
    #[test]
    fn the_headlight_pattern_has_a_sharp_cut_off() {
        use glam::Vec2;
        assert!(headlight_pattern_at(Vec2::new(-0.3, HEADLIGHT_CUT_OFF + 0.01)) == 0.0);
        assert!(headlight_pattern_at(Vec2::new(-0.3, HEADLIGHT_CUT_OFF - 0.02)) > 0.4);
        assert!(headlight_pattern_at(Vec2::new(0.1, HEADLIGHT_CUT_OFF - 0.1)) > 0.9, "the hot spot");
        // On the right the line has risen: lit where the left is dark.
        assert!(headlight_pattern_at(Vec2::new(0.5, HEADLIGHT_CUT_OFF + 0.05)) > 0.1);
        for angle in 0..64 {
            let a = angle as f32 / 64.0 * std::f32::consts::TAU;
            for r in [1.0, 1.5, f32::INFINITY] {
                assert_eq!(headlight_pattern_at(Vec2::new(a.cos(), a.sin()) * r), 0.0);
            }
        }
        assert_eq!(headlight_pattern_at(Vec2::NAN), 0.0);
        let image = headlight_pattern(64);
        assert!(image.rgba.chunks_exact(4).all(|t| t[0] == t[1] && t[1] == t[2] && t[3] == 255));
        let border: Vec<u8> = (0..64).flat_map(|i| [image.rgba[4 * i], image.rgba[4 * (64 * i)]]).collect();
        assert!(border.iter().all(|&v| v == 0), "the cone's edge is dark");
    }

    /// A fixed sun (the book's chapter-8 clients) stands where it is told at every time of day,
    /// with the sky, ambient light and lamps of that sun at noon.
    #[test]
    fn a_fixed_sun_ignores_the_time_of_day() {
        let race = default_race();
        let fixed = Vec3::new(2.4, 1.0, 0.0);
        let noon =
            scene_lights(&race, Mat4::IDENTITY, &LightSettings { fixed_sun: Some(fixed), ..LightSettings::default() });
        assert!(noon.sun.unwrap().direction.distance(fixed.normalize()) < 1e-6);
        for time in ["00:00", "06:00", "17:30", "23:00"] {
            let settings = LightSettings { fixed_sun: Some(fixed), time_of_day: at(time), ..LightSettings::default() };
            assert_eq!(scene_lights(&race, Mat4::IDENTITY, &settings), noon, "{time}");
        }
        let night = scene_lights(
            &race,
            Mat4::IDENTITY,
            &LightSettings { time_of_day: at("23:00"), ..LightSettings::default() },
        );
        assert!(night.sun.is_none(), "without it the night has no sun");
    }
}
