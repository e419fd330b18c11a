//! Validation of a race with errors that name the file and the field.
//!
//! Field paths use our model's names (`buildings[2].footprint[3]`, `track.left`), whatever format
//! the race came from. Numbers are checked for NaN and infinity first, so the geometric checks
//! that follow only see finite values.

use crate::geom::{self_intersection_xz, signed_area_xz};
use crate::race::{Aabb, AreaLight, Race};
use glam::{Mat4, Vec3, Vec4};

/// Why a race file was rejected: `"{file}: {field}: {message}"`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{file}: {field}: {message}")]
pub struct RaceError {
    pub file: String,
    /// Where in the race: a path like `buildings[2].footprint[3]`, or `line:col` for syntax errors.
    pub field: String,
    pub message: String,
}

impl RaceError {
    pub fn new(file: &str, field: impl Into<String>, message: impl Into<String>) -> Self {
        RaceError { file: file.to_owned(), field: field.into(), message: message.into() }
    }
}

/// Narrowest road (or tunnel) a facing pair of curb points may leave, metres.
pub const MIN_ROAD_WIDTH: f32 = 0.5;
/// How far outside its bbox an element may stick out: the book's files round to ~1e-4 m.
pub const BBOX_TOLERANCE: f32 = 0.05;
/// Building corners closer than this count as the same corner, metres.
const SAME_CORNER: f32 = 1e-3;
/// Smallest building footprint, square metres.
const MIN_FOOTPRINT_AREA: f32 = 1e-2;
/// Cap on corners per building: the self-intersection test is quadratic.
pub const MAX_FOOTPRINT_CORNERS: usize = 1024;

/// Checks everything a renderer or the simulation relies on; see the module docs for the order.
pub fn validate(race: &Race, file: &str) -> Result<(), RaceError> {
    let check = Checker { file };
    check.all_finite(race)?;
    check.bbox(&race.bbox)?;
    check.curbs("track", &race.track.left, &race.track.right)?;
    for (i, tunnel) in race.tunnels.iter().enumerate() {
        let path = format!("tunnels[{i}]");
        check.curbs(&path, &tunnel.left, &tunnel.right)?;
        check.positive(tunnel.height, || format!("{path}.height"))?;
    }
    for (i, building) in race.buildings.iter().enumerate() {
        check.building(i, &building.footprint, &building.heights)?;
    }
    for (i, tree) in race.trees.iter().enumerate() {
        check.positive(tree.height, || format!("trees[{i}].height"))?;
    }
    for (i, lamp) in race.lamps.iter().enumerate() {
        check.positive(lamp.height, || format!("lamps[{i}].height"))?;
    }
    for (i, light) in race.area_lights.iter().enumerate() {
        check.area_light(i, &light.frame, light.size, light.color)?;
    }
    check.weather(race)?;
    check.car(race)?;
    check.contained(race)
}

/// The corners of an area light's rectangle in world space (Appendix A.1: the rectangle lies in
/// the XZ plane of its frame, centred on the frame's origin).
pub(crate) fn area_light_corners(light: &AreaLight) -> [Vec3; 4] {
    let [half_x, half_z] = light.size.map(|s| 0.5 * s);
    [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .map(|(sx, sz)| light.frame.transform_point3(Vec3::new(sx * half_x, 0.0, sz * half_z)))
}

struct Checker<'a> {
    file: &'a str,
}

impl Checker<'_> {
    fn fail<T>(&self, field: impl Into<String>, message: impl Into<String>) -> Result<T, RaceError> {
        Err(RaceError::new(self.file, field, message))
    }

    fn finite(&self, value: f32, field: impl FnOnce() -> String) -> Result<(), RaceError> {
        if value.is_finite() { Ok(()) } else { self.fail(field(), format!("{value} is not a finite number")) }
    }

    fn finite_vec(&self, v: Vec3, field: impl FnOnce() -> String) -> Result<(), RaceError> {
        if v.is_finite() { Ok(()) } else { self.fail(field(), format!("{v} has a number that is not finite")) }
    }

    fn finite_all(&self, values: &[f32], field: impl FnOnce() -> String) -> Result<(), RaceError> {
        if values.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            self.fail(field(), format!("{values:?} has a number that is not finite"))
        }
    }

    fn positive(&self, value: f32, field: impl FnOnce() -> String) -> Result<(), RaceError> {
        if value > 0.0 { Ok(()) } else { self.fail(field(), format!("must be positive, is {value}")) }
    }

    fn non_negative(&self, value: f32, field: &str) -> Result<(), RaceError> {
        if value >= 0.0 { Ok(()) } else { self.fail(field, format!("must not be negative, is {value}")) }
    }

    /// Content first, the bbox last, so that a bbox computed from bad content (book importer)
    /// does not hide the element that made it bad.
    fn all_finite(&self, race: &Race) -> Result<(), RaceError> {
        for (side, points) in [("left", &race.track.left), ("right", &race.track.right)] {
            for (j, &p) in points.iter().enumerate() {
                self.finite_vec(p, || format!("track.{side}[{j}]"))?;
            }
        }
        for (i, tunnel) in race.tunnels.iter().enumerate() {
            for (side, points) in [("left", &tunnel.left), ("right", &tunnel.right)] {
                for (j, &p) in points.iter().enumerate() {
                    self.finite_vec(p, || format!("tunnels[{i}].{side}[{j}]"))?;
                }
            }
            self.finite(tunnel.height, || format!("tunnels[{i}].height"))?;
        }
        for (i, building) in race.buildings.iter().enumerate() {
            for (j, &p) in building.footprint.iter().enumerate() {
                self.finite_vec(p, || format!("buildings[{i}].footprint[{j}]"))?;
            }
            for (j, &h) in building.heights.iter().enumerate() {
                self.finite(h, || format!("buildings[{i}].heights[{j}]"))?;
            }
        }
        for (i, tree) in race.trees.iter().enumerate() {
            self.finite_vec(tree.position, || format!("trees[{i}].position"))?;
            self.finite(tree.height, || format!("trees[{i}].height"))?;
        }
        for (i, lamp) in race.lamps.iter().enumerate() {
            self.finite_vec(lamp.position, || format!("lamps[{i}].position"))?;
            self.finite(lamp.height, || format!("lamps[{i}].height"))?;
        }
        for (i, light) in race.area_lights.iter().enumerate() {
            self.finite_all(&light.frame.to_cols_array(), || format!("area_lights[{i}].frame"))?;
            self.finite_all(&light.size, || format!("area_lights[{i}].size"))?;
            self.finite_all(&light.color, || format!("area_lights[{i}].color"))?;
        }
        let weather = &race.weather;
        self.finite_vec(weather.sun_direction, || "weather.sun_direction".into())?;
        self.finite(weather.cloud_density, || "weather.cloud_density".into())?;
        self.finite(weather.rain_strength, || "weather.rain_strength".into())?;
        self.finite_vec(race.start.position, || "start.position".into())?;
        self.finite(race.start.heading, || "start.heading".into())?;
        self.finite_vec(race.photographer_position, || "photographer_position".into())?;
        self.finite_vec(race.observer_position, || "observer_position".into())?;
        self.finite_vec(race.bbox.min, || "bbox.min".into())?;
        self.finite_vec(race.bbox.max, || "bbox.max".into())?;
        let car = &race.car;
        for (name, value) in [
            ("mass", car.mass),
            ("forward_force", car.forward_force),
            ("backward_force", car.backward_force),
            ("braking_friction", car.braking_friction),
            ("linear_friction", car.linear_friction),
            ("steer_rate", car.steer_rate),
        ] {
            self.finite(value, || format!("car.{name}"))?;
        }
        Ok(())
    }

    fn bbox(&self, bbox: &Aabb) -> Result<(), RaceError> {
        if bbox.min.cmpgt(bbox.max).any() {
            return self.fail("bbox", format!("min {} is above max {} on some axis", bbox.min, bbox.max));
        }
        Ok(())
    }

    /// A road-like strip (the track or a tunnel): point `i` of `left` faces point `i` of `right`.
    fn curbs(&self, path: &str, left: &[Vec3], right: &[Vec3]) -> Result<(), RaceError> {
        if left.len() != right.len() {
            return self.fail(
                path,
                format!(
                    "the left curb has {} points and the right curb {}; they must pair up",
                    left.len(),
                    right.len()
                ),
            );
        }
        if left.len() < 3 {
            return self.fail(format!("{path}.left"), format!("needs at least 3 points, has {}", left.len()));
        }
        for (j, (l, r)) in left.iter().zip(right).enumerate() {
            let width = l.distance(*r);
            if width < MIN_ROAD_WIDTH {
                return self.fail(
                    format!("{path}.left[{j}]"),
                    format!(
                        "is {width:.3} m from {path}.right[{j}]; the road must be at least {MIN_ROAD_WIDTH} m wide"
                    ),
                );
            }
        }
        Ok(())
    }

    fn building(&self, i: usize, footprint: &[Vec3], heights: &[f32]) -> Result<(), RaceError> {
        let path = format!("buildings[{i}].footprint");
        let n = footprint.len();
        if n < 3 {
            return self.fail(path, format!("needs at least 3 corners, has {n}"));
        }
        if n > MAX_FOOTPRINT_CORNERS {
            return self.fail(path, format!("has {n} corners; at most {MAX_FOOTPRINT_CORNERS} are supported"));
        }
        if heights.len() != n {
            return self.fail(
                format!("buildings[{i}].heights"),
                format!("has {} heights for {n} footprint corners; give one per corner", heights.len()),
            );
        }
        for j in 0..n {
            let next = (j + 1) % n;
            let (a, b) = (footprint[j], footprint[next]);
            if Vec3::new(a.x - b.x, 0.0, a.z - b.z).length() < SAME_CORNER {
                return self.fail(format!("{path}[{next}]"), format!("repeats corner {j}"));
            }
        }
        let area = signed_area_xz(footprint).abs();
        if area < MIN_FOOTPRINT_AREA {
            return self.fail(path, format!("encloses {area} m², next to nothing"));
        }
        if let Some((a, b)) = self_intersection_xz(footprint) {
            return self.fail(path, format!("edge {a} crosses edge {b}; the outline must be a simple polygon"));
        }
        for (j, &h) in heights.iter().enumerate() {
            self.positive(h, || format!("buildings[{i}].heights[{j}]"))?;
        }
        Ok(())
    }

    fn area_light(&self, i: usize, frame: &Mat4, size: [f32; 2], color: [f32; 3]) -> Result<(), RaceError> {
        if frame.row(3) != Vec4::W {
            return self.fail(
                format!("area_lights[{i}].frame"),
                format!("bottom row is {}; a frame's must be (0, 0, 0, 1)", frame.row(3)),
            );
        }
        if size.iter().any(|&s| s <= 0.0) {
            return self.fail(format!("area_lights[{i}].size"), format!("{size:?} must be positive"));
        }
        if color.iter().any(|&c| c < 0.0) {
            return self.fail(format!("area_lights[{i}].color"), format!("{color:?} must not be negative"));
        }
        Ok(())
    }

    fn weather(&self, race: &Race) -> Result<(), RaceError> {
        let weather = &race.weather;
        if weather.sun_direction.length() < 1e-6 {
            return self.fail("weather.sun_direction", "has no length, so it points nowhere");
        }
        for (name, value) in [("cloud_density", weather.cloud_density), ("rain_strength", weather.rain_strength)] {
            if !(0.0..=1.0).contains(&value) {
                return self.fail(format!("weather.{name}"), format!("must lie in [0, 1], is {value}"));
            }
        }
        Ok(())
    }

    fn car(&self, race: &Race) -> Result<(), RaceError> {
        let car = &race.car;
        self.positive(car.mass, || "car.mass".into())?;
        self.non_negative(car.forward_force, "car.forward_force")?;
        self.non_negative(car.backward_force, "car.backward_force")?;
        self.non_negative(car.braking_friction, "car.braking_friction")?;
        self.non_negative(car.linear_friction, "car.linear_friction")?;
        self.non_negative(car.steer_rate, "car.steer_rate")
    }

    /// Appendix A.1 promises that every scene element lies inside the bbox; tall elements are
    /// checked at their tops too.
    fn contained(&self, race: &Race) -> Result<(), RaceError> {
        let bbox = race.bbox;
        let inside = |p: Vec3, field: &dyn Fn() -> String| -> Result<(), RaceError> {
            if bbox.contains(p, BBOX_TOLERANCE) {
                Ok(())
            } else {
                self.fail(field(), format!("{p} lies outside the bbox {} .. {}", bbox.min, bbox.max))
            }
        };
        let up = |h: f32| Vec3::new(0.0, h, 0.0);
        for (side, points) in [("left", &race.track.left), ("right", &race.track.right)] {
            for (j, &p) in points.iter().enumerate() {
                inside(p, &|| format!("track.{side}[{j}]"))?;
            }
        }
        for (i, tunnel) in race.tunnels.iter().enumerate() {
            for (side, points) in [("left", &tunnel.left), ("right", &tunnel.right)] {
                for (j, &p) in points.iter().enumerate() {
                    inside(p, &|| format!("tunnels[{i}].{side}[{j}]"))?;
                    inside(p + up(tunnel.height), &|| format!("tunnels[{i}].height"))?;
                }
            }
        }
        for (i, building) in race.buildings.iter().enumerate() {
            for (j, (&p, &h)) in building.footprint.iter().zip(&building.heights).enumerate() {
                inside(p, &|| format!("buildings[{i}].footprint[{j}]"))?;
                inside(p + up(h), &|| format!("buildings[{i}].heights[{j}]"))?;
            }
        }
        for (i, tree) in race.trees.iter().enumerate() {
            inside(tree.position, &|| format!("trees[{i}].position"))?;
            inside(tree.position + up(tree.height), &|| format!("trees[{i}].height"))?;
        }
        for (i, lamp) in race.lamps.iter().enumerate() {
            inside(lamp.position, &|| format!("lamps[{i}].position"))?;
            inside(lamp.position + up(lamp.height), &|| format!("lamps[{i}].height"))?;
        }
        for (i, light) in race.area_lights.iter().enumerate() {
            let [half_x, half_z] = light.size.map(|s| 0.5 * s);
            for (sx, sz) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let corner = light.frame.transform_point3(Vec3::new(sx * half_x, 0.0, sz * half_z));
                inside(corner, &|| format!("area_lights[{i}].frame"))?;
            }
        }
        inside(race.start.position, &|| "start.position".into())?;
        inside(race.photographer_position, &|| "photographer_position".into())?;
        // The observer is a flying camera, not a scene element: it may start above the box (the
        // book's chapter-4 race puts it at y = 20 over a 10 m tall bbox), but not beside or below it.
        let observer = race.observer_position;
        let grounded = Vec3::new(observer.x, observer.y.min(bbox.max.y), observer.z);
        inside(grounded, &|| "observer_position".into())
    }
}
