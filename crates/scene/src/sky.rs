//! The daylight sky: book §7.7.3 draws a photographed cube map at infinity; ours is analytic by
//! default, Preetham, Shirley and Smits's model ("A Practical Analytic Model for Daylight", 1999)
//! from the sun's direction at the race's time of day, with the sun's disc, fading through civil
//! twilight to a dark night sky. `SkyParams::radiance` is the reference the GPU's bake
//! (shaders/sky.wgsl) is tested against, and `SkyIrradiance` the sky's light as an ambient term.

use glam::Vec3;

use crate::lights::{self, TimeOfDay, smoothstep, unit_interval};
use crate::race::Weather;

/// The sun's angular radius, 0.265° (its disc is 0.53° across), in radians.
pub const SUN_ANGULAR_RADIUS: f32 = 0.004_625;
/// Preetham's turbidity for a clear day, and for our cloudiest (his model's range is 2–10).
const CLEAR_TURBIDITY: f32 = 2.5;
const CLOUDY_TURBIDITY: f32 = 8.0;
/// Our radiance per kcd/m² of the model's luminance: the zenith under a sun 60° up, as at our
/// races' noon (8.2 kcd/m² at turbidity 2.5), gets the luminance of the book's sky blue (0.4,
/// 0.6, 0.8), 0.30 in linear light, so the sky sits in the range of the book's lights (its sun is
/// 0.9); a lower sun gives a darker sky, as it does outdoors.
const LUMINANCE_SCALE: f32 = 0.0367;
/// The night sky: the dark blue of the clear colour at night.
const NIGHT_SKY: Vec3 = Vec3::new(0.004, 0.006, 0.015);
/// The day's sky fades out while the sun sinks from the horizon to 10° below it (the sine),
/// between civil and nautical twilight, so that half an hour after sunset the horizon under the
/// sun still glows.
const TWILIGHT_END_SINE: f32 = -0.173_648;
/// Below the horizon the cube shows a haze of the horizon's colour, this much darker a little
/// way down: nothing in the world is drawn there but the view past the ground's edge.
const BELOW_HORIZON: f32 = 0.3;
/// How far down (the direction's y) the haze takes to darken.
const BELOW_HORIZON_FADE: f32 = 0.2;
/// Preetham's Perez function divides by the view's cosine to the zenith: held this far above 0.
const MIN_ZENITH_COSINE: f32 = 1e-3;
/// Clouds wash the sky's colour out towards grey.
const CLOUD_DESATURATION: f32 = 0.8;

/// What the sky depends on: the sun's direction (even below the horizon, for twilight), its
/// colour (black while it is down) and the weather's clouds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sky {
    /// Unit, from the ground towards the sun.
    pub sun_direction: Vec3,
    pub sun_color: Vec3,
    /// 0 clear … 1 very cloudy.
    pub cloud_density: f32,
}

impl Default for Sky {
    /// A clear sky with the sun straight overhead.
    fn default() -> Sky {
        Sky { sun_direction: Vec3::Y, sun_color: Vec3::splat(0.9), cloud_density: 0.0 }
    }
}

impl Sky {
    /// The sky of `weather` at `time`: the sun where `lights::sun_at` puts it.
    pub fn at(weather: &Weather, time: TimeOfDay) -> Sky {
        Sky {
            sun_direction: lights::sun_direction_at(weather, time),
            sun_color: lights::sun_at(weather, time).map_or(Vec3::ZERO, |sun| sun.color),
            cloud_density: unit_interval(weather.cloud_density),
        }
    }

    /// The model's coefficients for this sky: what the bake and the sky's draw upload.
    pub fn params(&self) -> SkyParams {
        let sun = self.sun_direction.normalize_or(Vec3::Y);
        // Preetham's model ends at the horizon; below it the sky fades to night instead.
        let model_sun = Vec3::new(sun.x, sun.y.max(0.0), sun.z).normalize_or(Vec3::Y);
        let theta_s = model_sun.y.clamp(0.0, 1.0).acos();
        let t = CLEAR_TURBIDITY + (CLOUDY_TURBIDITY - CLEAR_TURBIDITY) * unit_interval(self.cloud_density);
        // Preetham's Table 1 (appendix A.2): each Perez coefficient is linear in turbidity, for
        // the luminance Y and the chromaticities x and y.
        let perez = [
            Vec3::new(0.1787 * t - 1.4630, -0.0193 * t - 0.2592, -0.0167 * t - 0.2608),
            Vec3::new(-0.3554 * t + 0.4275, -0.0665 * t + 0.0008, -0.0950 * t + 0.0092),
            Vec3::new(-0.0227 * t + 5.3251, -0.0004 * t + 0.2125, -0.0079 * t + 0.2102),
            Vec3::new(0.1206 * t - 2.5771, -0.0641 * t - 0.8989, -0.0441 * t - 1.6537),
            Vec3::new(-0.0670 * t + 0.3703, -0.0033 * t + 0.0452, -0.0109 * t + 0.0529),
        ];
        // The zenith's luminance (kcd/m², appendix A.2) and chromaticities.
        let chi = (4.0 / 9.0 - t / 120.0) * (std::f32::consts::PI - 2.0 * theta_s);
        let zenith_luminance = (4.0453 * t - 4.9710) * chi.tan() - 0.2155 * t + 2.4192;
        let cubic = |c: [f32; 4]| ((c[0] * theta_s + c[1]) * theta_s + c[2]) * theta_s + c[3];
        let zenith_x = t * t * cubic([0.00166, -0.00375, 0.00209, 0.0])
            + t * cubic([-0.02903, 0.06377, -0.03202, 0.00394])
            + cubic([0.11693, -0.21196, 0.06052, 0.25886]);
        let zenith_y = t * t * cubic([0.00275, -0.00610, 0.00317, 0.0])
            + t * cubic([-0.04214, 0.08970, -0.04153, 0.00516])
            + cubic([0.15346, -0.26756, 0.06670, 0.26688]);
        // The model gives the zenith's value; any other direction's is the zenith's times
        // F(θ, γ) / F(0, θs).
        let at_zenith = perez_function(&perez, 1.0, theta_s.cos(), theta_s);
        let day = smoothstep(TWILIGHT_END_SINE, 0.0, sun.y);
        let zenith = Vec3::new(zenith_luminance.max(0.0) * LUMINANCE_SCALE * day, zenith_x, zenith_y) / at_zenith;
        let sun_disc = self.sun_color.max(Vec3::ZERO) / (std::f32::consts::PI * SUN_ANGULAR_RADIUS.powi(2));
        SkyParams {
            perez,
            zenith,
            model_sun,
            night: NIGHT_SKY * (1.0 - day),
            desaturation: CLOUD_DESATURATION * unit_interval(self.cloud_density),
            sun_direction: sun,
            sun_disc,
        }
    }
}

/// The Perez function F(θ, γ) = (1 + A e^(B / cos θ)) (1 + C e^(D γ) + E cos² γ), for Y, x and y
/// at once.
fn perez_function(perez: &[Vec3; 5], cos_theta: f32, cos_gamma: f32, gamma: f32) -> Vec3 {
    let [a, b, c, d, e] = *perez;
    let horizon = Vec3::ONE + a * (b / cos_theta).exp();
    let circumsolar = Vec3::ONE + c * (d * gamma).exp() + e * (cos_gamma * cos_gamma);
    horizon * circumsolar
}

/// CIE xyY (x, y chromaticity, Y luminance) to linear sRGB (Rec. 709 primaries, D65).
fn xyy_to_linear_rgb(luminance: f32, x: f32, y: f32) -> Vec3 {
    let y = y.max(1e-4);
    let xyz = Vec3::new(x / y * luminance, luminance, (1.0 - x - y) / y * luminance);
    Vec3::new(
        3.240_454 * xyz.x - 1.537_138 * xyz.y - 0.498_531 * xyz.z,
        -0.969_266 * xyz.x + 1.876_011 * xyz.y + 0.041_556 * xyz.z,
        0.055_643 * xyz.x - 0.204_026 * xyz.y + 1.057_225 * xyz.z,
    )
    .max(Vec3::ZERO)
}

/// Rec. 709 luminance of a linear colour.
fn luminance(c: Vec3) -> f32 {
    c.dot(Vec3::new(0.2126, 0.7152, 0.0722))
}

/// One sky's Preetham coefficients and the rest of what its radiance needs; sky.wgsl's `SkyParams`
/// mirrors this.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SkyParams {
    /// Perez's A … E, each for (Y, x, y).
    pub perez: [Vec3; 5],
    /// The zenith's (Y, x, y) over F(0, θs), Y in our units and faded by twilight.
    pub zenith: Vec3,
    /// The sun the model sees: the real one held at the horizon while it is below.
    pub model_sun: Vec3,
    /// The night sky's radiance, added as the day's fades.
    pub night: Vec3,
    /// How far colours are washed out towards grey by clouds.
    pub desaturation: f32,
    /// The real sun, unit.
    pub sun_direction: Vec3,
    /// The radiance of the sun's disc: its colour spread over its solid angle.
    pub sun_disc: Vec3,
}

impl SkyParams {
    /// The sky's radiance along `direction` (any length), without the sun's disc.
    pub fn radiance(&self, direction: Vec3) -> Vec3 {
        let d = direction.normalize_or(Vec3::Y);
        let cos_theta = d.y.max(MIN_ZENITH_COSINE);
        let cos_gamma = d.dot(self.model_sun).clamp(-1.0, 1.0);
        let yxy = self.zenith * perez_function(&self.perez, cos_theta, cos_gamma, cos_gamma.acos());
        let color = xyy_to_linear_rgb(yxy.x, yxy.y, yxy.z);
        let washed = color.lerp(Vec3::splat(luminance(color)), self.desaturation);
        let below = BELOW_HORIZON + (1.0 - BELOW_HORIZON) * smoothstep(-BELOW_HORIZON_FADE, 0.0, d.y);
        washed * below + self.night
    }

    /// The sun's disc along `direction`: its radiance inside the disc, black outside.
    pub fn sun_disc(&self, direction: Vec3) -> Vec3 {
        let inside = direction.normalize_or(Vec3::Y).dot(self.sun_direction) >= SUN_ANGULAR_RADIUS.cos();
        if inside { self.sun_disc } else { Vec3::ZERO }
    }

    /// The sky's light on every normal (the disc left out: the sun is a light of its own), as
    /// nine spherical-harmonic coefficients (Ramamoorthi and Hanrahan 2001), integrated over a
    /// grid of equal solid angles.
    pub fn irradiance(&self) -> SkyIrradiance {
        // 2048 directions: the sky changes over tens of degrees, and a plan makes this per frame.
        let (rings, segments) = (32, 64);
        let mut coefficients = [Vec3::ZERO; 9];
        let solid_angle = 4.0 * std::f32::consts::PI / (rings * segments) as f32;
        for ring in 0..rings {
            // Uniform in y is uniform in solid angle.
            let y = 1.0 - 2.0 * (ring as f32 + 0.5) / rings as f32;
            let r = (1.0 - y * y).max(0.0).sqrt();
            for segment in 0..segments {
                let phi = std::f32::consts::TAU * (segment as f32 + 0.5) / segments as f32;
                let d = Vec3::new(r * phi.cos(), y, r * phi.sin());
                let radiance = self.radiance(d) * solid_angle;
                for (c, basis) in coefficients.iter_mut().zip(sh_basis(d)) {
                    *c += radiance * basis;
                }
            }
        }
        // Convolved with the clamped cosine (Â0 = π, Â1 = 2π/3, Â2 = π/4) and divided by π: the
        // radiance of a uniform sky that lights that normal alike.
        let band = [1.0, 2.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0, 0.25, 0.25, 0.25, 0.25, 0.25];
        for (c, a) in coefficients.iter_mut().zip(band) {
            *c *= a;
        }
        SkyIrradiance { coefficients }
    }
}

/// The nine real spherical harmonics of bands 0–2 at unit `d`.
fn sh_basis(d: Vec3) -> [f32; 9] {
    [
        0.282_095,
        0.488_603 * d.y,
        0.488_603 * d.z,
        0.488_603 * d.x,
        1.092_548 * d.x * d.y,
        1.092_548 * d.y * d.z,
        0.315_392 * (3.0 * d.z * d.z - 1.0),
        1.092_548 * d.x * d.z,
        0.546_274 * (d.x * d.x - d.y * d.y),
    ]
}

/// The sky's light as spherical harmonics, already convolved for irradiance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SkyIrradiance {
    pub coefficients: [Vec3; 9],
}

impl SkyIrradiance {
    /// The ambient radiance for a surface facing `normal`: irradiance / π, so that a uniform sky
    /// of radiance L gives L.
    pub fn ambient(&self, normal: Vec3) -> Vec3 {
        let d = normal.normalize_or(Vec3::Y);
        self.coefficients.iter().zip(sh_basis(d)).map(|(&c, basis)| c * basis).sum::<Vec3>().max(Vec3::ZERO)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sky_with_sun_at(elevation_degrees: f32) -> Sky {
        let e = elevation_degrees.to_radians();
        let sun_direction = Vec3::new(e.cos(), e.sin(), 0.0);
        let sun_color = if e > 0.0 { Vec3::splat(0.9) } else { Vec3::ZERO };
        Sky { sun_direction, sun_color, cloud_density: 0.0 }
    }

    fn directions() -> Vec<Vec3> {
        let mut directions = vec![Vec3::Y, -Vec3::Y, Vec3::X, -Vec3::Z, Vec3::ZERO, Vec3::new(1.0, 1e-7, 0.0)];
        for i in 0..200 {
            let y = 1.0 - 2.0 * (i as f32 + 0.5) / 200.0;
            let phi = i as f32 * 2.399_963;
            let r = (1.0 - y * y).sqrt();
            directions.push(Vec3::new(r * phi.cos(), y, r * phi.sin()));
        }
        directions
    }

    #[test]
    fn the_sky_is_finite_and_not_negative_for_every_sun_and_direction() {
        for elevation in [90.0, 60.0, 0.5, 0.0, -0.0001, -3.0, -6.0, -45.0, -90.0] {
            for clouds in [0.0, 0.5, 1.0] {
                let sky = Sky { cloud_density: clouds, ..sky_with_sun_at(elevation) };
                let params = sky.params();
                for d in directions() {
                    let c = params.radiance(d);
                    assert!(c.is_finite() && c.min_element() >= 0.0, "{c} at {d}, sun {elevation}°");
                    assert!(params.sun_disc(d).is_finite());
                }
                let sh = params.irradiance();
                assert!(sh.coefficients.iter().all(|c| c.is_finite()), "sun {elevation}°");
            }
        }
    }

    #[test]
    fn the_sun_straight_overhead_or_on_the_horizon_gives_a_sky() {
        // Exactly at the zenith the sun has no azimuth; on the horizon θs = 90° and the model's
        // zenith term tan χ is 0.
        for sky in [Sky::default(), sky_with_sun_at(0.0)] {
            let zenith = sky.params().radiance(Vec3::Y);
            assert!(zenith.min_element() > 0.0 && zenith.is_finite(), "{zenith}");
        }
    }

    #[test]
    fn a_day_sky_is_blue_at_the_zenith_with_the_book_skys_luminance() {
        let zenith = sky_with_sun_at(60.0).params().radiance(Vec3::Y);
        assert!(zenith.z > zenith.y && zenith.y > zenith.x, "blue above: {zenith}");
        let book_blue = luminance(Vec3::new(0.4, 0.6, 0.8).map(crate::material::srgb_to_linear));
        assert!((luminance(zenith) / book_blue - 1.0).abs() < 0.1, "{} against {book_blue}", luminance(zenith));
    }

    #[test]
    fn the_sky_is_brightest_around_the_sun() {
        let params = sky_with_sun_at(30.0).params();
        let near_sun = params.radiance(Vec3::new(1.0, 0.7, 0.1));
        let away = params.radiance(Vec3::new(-1.0, 0.7, 0.1));
        assert!(luminance(near_sun) > 2.0 * luminance(away), "{near_sun} against {away}");
        let sun = params.sun_direction;
        assert!(params.sun_disc(sun).min_element() > 1000.0 * luminance(near_sun));
        assert_eq!(params.sun_disc(Vec3::new(1.0, 0.7, 0.1)), Vec3::ZERO);
    }

    #[test]
    fn dusk_reddens_the_horizon_under_the_sun() {
        let params = sky_with_sun_at(2.0).params();
        let under_sun = params.radiance(Vec3::new(1.0, 0.03, 0.0));
        let zenith = params.radiance(Vec3::Y);
        let warmth = |c: Vec3| c.x / c.z;
        assert!(warmth(under_sun) > 1.0, "red over blue at the horizon: {under_sun}");
        assert!(warmth(under_sun) > 2.0 * warmth(zenith), "{under_sun} against the zenith's {zenith}");
    }

    #[test]
    fn a_night_sky_is_the_dark_night_blue() {
        let params = sky_with_sun_at(-20.0).params();
        for d in directions() {
            let c = params.radiance(d);
            assert!((c - NIGHT_SKY).abs().max_element() < 1e-6, "{c} at {d}");
            assert_eq!(params.sun_disc(d), Vec3::ZERO);
        }
        // Twilight lies between.
        let twilight = luminance(sky_with_sun_at(-6.0).params().radiance(Vec3::Y));
        let sunset = luminance(sky_with_sun_at(0.0).params().radiance(Vec3::Y));
        assert!(luminance(NIGHT_SKY) < twilight && twilight < sunset, "{twilight} {sunset}");
    }

    #[test]
    fn the_sky_is_continuous_across_the_horizon_and_darkens_below_it() {
        let params = sky_with_sun_at(20.0).params();
        for x in [-1.0, 0.0, 1.0] {
            let above = params.radiance(Vec3::new(x, 1e-4, 0.5));
            let below = params.radiance(Vec3::new(x, -1e-4, 0.5));
            assert!((above - below).abs().max_element() < 1e-3 * above.max_element(), "{above} {below}");
            let deep = params.radiance(Vec3::new(x, -1.0, 0.5));
            assert!(luminance(deep) < 0.5 * luminance(above));
        }
    }

    #[test]
    fn a_uniform_sky_gives_its_radiance_on_every_normal() {
        let uniform = SkyParams {
            perez: [Vec3::ZERO; 5],
            zenith: Vec3::ZERO,
            model_sun: Vec3::Y,
            night: Vec3::new(0.2, 0.3, 0.4),
            desaturation: 0.0,
            sun_direction: Vec3::Y,
            sun_disc: Vec3::ZERO,
        };
        let sh = uniform.irradiance();
        for n in directions().into_iter().skip(5) {
            let ambient = sh.ambient(n);
            assert!((ambient - uniform.night).abs().max_element() < 1e-3, "{ambient} facing {n}");
        }
    }

    /// The cosine-weighted mean of the sky over the hemisphere around `n`, by brute force.
    fn brute_force_ambient(params: &SkyParams, n: Vec3) -> Vec3 {
        let (rings, segments) = (256, 512);
        let mut sum = Vec3::ZERO;
        let solid_angle = 4.0 * std::f32::consts::PI / (rings * segments) as f32;
        for ring in 0..rings {
            let y = 1.0 - 2.0 * (ring as f32 + 0.5) / rings as f32;
            let r = (1.0 - y * y).sqrt();
            for segment in 0..segments {
                let phi = std::f32::consts::TAU * (segment as f32 + 0.5) / segments as f32;
                let d = Vec3::new(r * phi.cos(), y, r * phi.sin());
                sum += params.radiance(d) * d.dot(n).max(0.0) * solid_angle;
            }
        }
        sum / std::f32::consts::PI
    }

    #[test]
    fn the_harmonics_match_the_skys_light_integrated_directly() {
        let params = sky_with_sun_at(25.0).params();
        let sh = params.irradiance();
        for n in [Vec3::Y, Vec3::X, -Vec3::X, Vec3::Z, -Vec3::Y] {
            let (fast, exact) = (sh.ambient(n), brute_force_ambient(&params, n));
            let error = (fast - exact).abs().max_element() / exact.max_element();
            assert!(error < 0.1, "facing {n}: {fast} against {exact}");
        }
        assert!(luminance(sh.ambient(Vec3::Y)) > 2.0 * luminance(sh.ambient(-Vec3::Y)), "the sky lights from above");
    }

    #[test]
    fn the_race_sky_follows_the_time_of_day() {
        let weather = Weather { sun_direction: Vec3::new(0.4, 0.9, 0.3), cloud_density: 0.0, rain_strength: 0.0 };
        let noon = Sky::at(&weather, TimeOfDay::NOON);
        let night = Sky::at(&weather, TimeOfDay::NIGHT);
        assert!(noon.sun_direction.y > 0.8 && noon.sun_color.min_element() > 0.0);
        assert!(night.sun_direction.y < 0.0 && night.sun_color == Vec3::ZERO);
        assert!(luminance(noon.params().radiance(Vec3::Y)) > 10.0 * luminance(night.params().radiance(Vec3::Y)));
    }
}
