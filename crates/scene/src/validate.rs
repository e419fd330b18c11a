//! Validation of a race with errors that name the file and the field.
//!
//! Field paths use our model's names (`buildings[2].footprint[3]`, `track.left`), whatever format
//! the race came from. Element counts are checked first, so an oversized race is refused before
//! any per-element work; then numbers are checked for NaN, infinity and magnitude, so the
//! geometric checks that follow only see finite values of sane size.

use crate::geom::{ground_xy, segments_intersect, self_intersection_xz, signed_area_xz};
use crate::race::{Aabb, AreaLight, Race};
use crate::sim::STEP;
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
/// How far from 1 the sun direction's length may be: normalising in f32 leaves an error of a few
/// 1e-7.
const SUN_LENGTH_TOLERANCE: f32 = 1e-4;
/// Smallest building footprint, square metres.
const MIN_FOOTPRINT_AREA: f32 = 1e-2;
/// Cap on corners per building: the self-intersection test is quadratic.
pub const MAX_FOOTPRINT_CORNERS: usize = 1024;
/// Largest |coordinate| of any position, and largest bbox extent, metres. An f32 resolves about
/// 8 mm at 1e5 m, still finer than the road's 2 cm lift over the ground (`world::ROAD_LIFT`) and
/// the car's 0.33 m step at 20 m/s; far beyond it the view transform cancels the eye's position
/// against the scene's (a track near 4e29 m renders an empty frame), and the top camera's
/// orthographic depth range spans the whole bbox.
pub const MAX_COORDINATE: f32 = 1e5;

// Caps on element counts, so that meshing any race stays within about 4.5 million triangles
// (a few hundred MB of vertices) and seconds of work: a 16 MiB file could otherwise hold 300k
// trees, 12 s and 2.4 GB. Triangles per element are those of `world`'s mesh builders.
/// Curb pairs in the track and all tunnels together: 2 road triangles per track pair, 12 tunnel
/// triangles (two walls and a ceiling, each two-sided) per tunnel pair, so at most 1.2 million.
pub const MAX_CURB_PAIRS: usize = 100_000;
/// Tunnels; their curb pairs count towards [`MAX_CURB_PAIRS`].
pub const MAX_TUNNELS: usize = 1_000;
/// Buildings; their corners count towards [`MAX_FOOTPRINT_CORNERS_IN_ALL`].
pub const MAX_BUILDINGS: usize = 10_000;
/// Corners of all footprints together: about 3 triangles each (a wall quad and its share of the
/// roof), 300k in all; it also bounds the quadratic per-building checks to ~1e8 steps.
pub const MAX_FOOTPRINT_CORNERS_IN_ALL: usize = 100_000;
/// Trees: 96 triangles each (a 16-sided trunk and crown), 1.9 million in all.
pub const MAX_TREES: usize = 20_000;
/// Lamps: 44 triangles each (an 8-sided pole and a cube), 0.9 million in all.
pub const MAX_LAMPS: usize = 20_000;
/// Area lights: not meshed, but lit per fragment, so far fewer.
pub const MAX_AREA_LIGHTS: usize = 1_000;

/// Lightest car, kg: pushed by the largest force it accelerates at 1e7 m/s², which leaves an
/// hour's drive far inside f32 range, while 1e-30 kg overflows within a few steps.
pub const MIN_CAR_MASS: f32 = 1e-3;
/// Largest force, friction coefficient or steer rate of a car (N, N·s/m, rad/s): 500 times the
/// book's (20 N, 1 N·s/m, 5 rad/s), and with [`MIN_CAR_MASS`] a bound on the acceleration.
pub const MAX_CAR_CONSTANT: f32 = 1e4;

/// Checks everything a renderer or the simulation relies on; see the module docs for the order.
pub fn validate(race: &Race, file: &str) -> Result<(), RaceError> {
    let check = Checker { file };
    check.counts(race)?;
    check.all_finite_and_bounded(race)?;
    check.bbox(&race.bbox)?;
    check.curbs("track", &race.track.left, &race.track.right, true)?;
    for (i, tunnel) in race.tunnels.iter().enumerate() {
        let path = format!("tunnels[{i}]");
        check.curbs(&path, &tunnel.left, &tunnel.right, false)?;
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

/// `v` flattened onto the ground plane.
fn horizontal(v: Vec3) -> Vec3 {
    Vec3::new(v.x, 0.0, v.z)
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

    /// A position: finite and within [`MAX_COORDINATE`] of the origin on every axis.
    fn coordinates(&self, values: &[f32], field: impl FnOnce() -> String) -> Result<(), RaceError> {
        let problem = if !values.iter().all(|v| v.is_finite()) {
            "has a number that is not finite".to_owned()
        } else if values.iter().any(|v| v.abs() > MAX_COORDINATE) {
            format!("has a number beyond ±{MAX_COORDINATE} m, too far out for f32 rendering")
        } else {
            return Ok(());
        };
        self.fail(field(), format!("{values:?} {problem}"))
    }

    fn position(&self, p: Vec3, field: impl FnOnce() -> String) -> Result<(), RaceError> {
        self.coordinates(&p.to_array(), field)
    }

    fn positive(&self, value: f32, field: impl FnOnce() -> String) -> Result<(), RaceError> {
        if value > 0.0 { Ok(()) } else { self.fail(field(), format!("must be positive, is {value}")) }
    }

    fn non_negative(&self, value: f32, field: &str) -> Result<(), RaceError> {
        if value >= 0.0 { Ok(()) } else { self.fail(field, format!("must not be negative, is {value}")) }
    }

    /// Refuses races with more elements than the mesh builders are budgeted for (see the caps).
    fn counts(&self, race: &Race) -> Result<(), RaceError> {
        let at_most = |field: &str, count: usize, cap: usize, what: &str| -> Result<(), RaceError> {
            if count > cap {
                self.fail(field, format!("has {count} {what}; at most {cap} are supported"))
            } else {
                Ok(())
            }
        };
        at_most("tunnels", race.tunnels.len(), MAX_TUNNELS, "tunnels")?;
        at_most("buildings", race.buildings.len(), MAX_BUILDINGS, "buildings")?;
        at_most("trees", race.trees.len(), MAX_TREES, "trees")?;
        at_most("lamps", race.lamps.len(), MAX_LAMPS, "lamps")?;
        at_most("area_lights", race.area_lights.len(), MAX_AREA_LIGHTS, "area lights")?;
        // Totals are named at the element that pushes them over, where the file grows too big.
        let mut curb_pairs = race.track.left.len().max(race.track.right.len());
        at_most("track", curb_pairs, MAX_CURB_PAIRS, "curb pairs")?;
        for (i, tunnel) in race.tunnels.iter().enumerate() {
            curb_pairs += tunnel.left.len().max(tunnel.right.len());
            let field = format!("tunnels[{i}]");
            at_most(&field, curb_pairs, MAX_CURB_PAIRS, "curb pairs with the track and the tunnels before it")?;
        }
        let mut corners = 0;
        for (i, building) in race.buildings.iter().enumerate() {
            corners += building.footprint.len();
            let field = format!("buildings[{i}].footprint");
            let what = "corners with the buildings before it";
            at_most(&field, corners, MAX_FOOTPRINT_CORNERS_IN_ALL, what)?;
        }
        Ok(())
    }

    /// Content first, the bbox last, so that a bbox computed from bad content (book importer)
    /// does not hide the element that made it bad.
    fn all_finite_and_bounded(&self, race: &Race) -> Result<(), RaceError> {
        for (side, points) in [("left", &race.track.left), ("right", &race.track.right)] {
            for (j, &p) in points.iter().enumerate() {
                self.position(p, || format!("track.{side}[{j}]"))?;
            }
        }
        for (i, tunnel) in race.tunnels.iter().enumerate() {
            for (side, points) in [("left", &tunnel.left), ("right", &tunnel.right)] {
                for (j, &p) in points.iter().enumerate() {
                    self.position(p, || format!("tunnels[{i}].{side}[{j}]"))?;
                }
            }
            self.finite(tunnel.height, || format!("tunnels[{i}].height"))?;
        }
        for (i, building) in race.buildings.iter().enumerate() {
            for (j, &p) in building.footprint.iter().enumerate() {
                self.position(p, || format!("buildings[{i}].footprint[{j}]"))?;
            }
            for (j, &h) in building.heights.iter().enumerate() {
                self.finite(h, || format!("buildings[{i}].heights[{j}]"))?;
            }
        }
        for (i, tree) in race.trees.iter().enumerate() {
            self.position(tree.position, || format!("trees[{i}].position"))?;
            self.finite(tree.height, || format!("trees[{i}].height"))?;
        }
        for (i, lamp) in race.lamps.iter().enumerate() {
            self.position(lamp.position, || format!("lamps[{i}].position"))?;
            self.finite(lamp.height, || format!("lamps[{i}].height"))?;
        }
        for (i, light) in race.area_lights.iter().enumerate() {
            // The axes as well as the origin: they scale the rectangle and orient its light.
            self.coordinates(&light.frame.to_cols_array(), || format!("area_lights[{i}].frame"))?;
            self.finite_all(&light.size, || format!("area_lights[{i}].size"))?;
            self.finite_all(&light.color, || format!("area_lights[{i}].color"))?;
        }
        let weather = &race.weather;
        self.finite_vec(weather.sun_direction, || "weather.sun_direction".into())?;
        self.finite(weather.cloud_density, || "weather.cloud_density".into())?;
        self.finite(weather.rain_strength, || "weather.rain_strength".into())?;
        self.position(race.start.position, || "start.position".into())?;
        self.finite(race.start.heading, || "start.heading".into())?;
        self.position(race.photographer_position, || "photographer_position".into())?;
        self.position(race.observer_position, || "observer_position".into())?;
        self.position(race.bbox.min, || "bbox.min".into())?;
        self.position(race.bbox.max, || "bbox.max".into())?;
        let car = &race.car;
        for (name, value) in car_constants(car) {
            self.finite(value, || format!("car.{name}"))?;
        }
        Ok(())
    }

    fn bbox(&self, bbox: &Aabb) -> Result<(), RaceError> {
        if bbox.min.cmpgt(bbox.max).any() {
            return self.fail("bbox", format!("min {} is above max {} on some axis", bbox.min, bbox.max));
        }
        if bbox.size().max_element() > MAX_COORDINATE {
            return self.fail("bbox", format!("spans {} m; at most {MAX_COORDINATE} m on each axis", bbox.size()));
        }
        Ok(())
    }

    /// A road-like strip (the track or a tunnel): point `i` of `left` faces point `i` of `right`.
    /// The track is `closed` (its last pair joins the first), a tunnel is open.
    fn curbs(&self, path: &str, left: &[Vec3], right: &[Vec3], closed: bool) -> Result<(), RaceError> {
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
        let n = left.len();
        if n < 3 {
            return self.fail(format!("{path}.left"), format!("needs at least 3 points, has {n}"));
        }
        for (j, (l, r)) in left.iter().zip(right).enumerate() {
            // Seen from above: curbs one above the other leave no road to drive on.
            let width = horizontal(*r - *l).length();
            if width < MIN_ROAD_WIDTH {
                return self.fail(
                    format!("{path}.left[{j}]"),
                    format!(
                        "is {width:.3} m from {path}.right[{j}] seen from above; \
                         the road must be at least {MIN_ROAD_WIDTH} m wide"
                    ),
                );
            }
        }
        let steps = if closed { n } else { n - 1 };
        let next = |j: usize| (j + 1) % n;
        for (side, points) in [("left", left), ("right", right)] {
            for j in 0..steps {
                if horizontal(points[next(j)] - points[j]).length() < SAME_CORNER {
                    return self.fail(
                        format!("{path}.{side}[{}]", next(j)),
                        format!("repeats point {j} seen from above; a curb segment needs a length"),
                    );
                }
            }
        }
        self.curb_sides(path, left, right, closed)?;
        for j in 0..steps {
            let (l0, l1) = (ground_xy(left[j]), ground_xy(left[next(j)]));
            let (r0, r1) = (ground_xy(right[j]), ground_xy(right[next(j)]));
            if segments_intersect(l0, l1, r0, r1) {
                return self.fail(
                    format!("{path}.left[{j}]"),
                    format!(
                        "the left curb from here to point {} meets the right curb's segment there; \
                         the curbs must not cross",
                        next(j)
                    ),
                );
            }
        }
        Ok(())
    }

    /// Each pair must lie across the road the same way round as most of the others: a pair with
    /// its left and right points swapped twists its road quads into bow ties. The test is the
    /// sign of (right − left) × (centreline direction), whose y is positive where the left curb
    /// is on the driver's left walking in index order, as in our files and the book's.
    fn curb_sides(&self, path: &str, left: &[Vec3], right: &[Vec3], closed: bool) -> Result<(), RaceError> {
        let n = left.len();
        let centre = |j: usize| 0.5 * (left[j] + right[j]);
        let side_of = |j: usize| {
            let (before, after) = match (closed, j) {
                (true, _) => ((j + n - 1) % n, (j + 1) % n),
                (false, 0) => (0, 1),
                (false, _) if j == n - 1 => (j - 1, j),
                (false, _) => (j - 1, j + 1),
            };
            (right[j] - left[j]).cross(centre(after) - centre(before)).y
        };
        let sides: Vec<f32> = (0..n).map(side_of).collect();
        let drivers_left = sides.iter().filter(|&&s| s > 0.0).count();
        let drivers_right = sides.iter().filter(|&&s| s < 0.0).count();
        // Ties go to our format's convention, left on the driver's left.
        let majority = if drivers_left >= drivers_right { 1.0 } else { -1.0 };
        if let Some(j) = sides.iter().position(|&s| s * majority <= 0.0) {
            let problem = if sides[j] == 0.0 {
                "lies along the road rather than across it".to_owned()
            } else {
                format!("and {path}.right[{j}] are the other way round from most pairs; the curbs cross here")
            };
            return self.fail(format!("{path}.left[{j}]"), problem);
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
            if horizontal(a - b).length() < SAME_CORNER {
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
        let sun = weather.sun_direction;
        if sun.abs().max_element() == 0.0 {
            return self.fail("weather.sun_direction", "has no length, so it points nowhere");
        }
        // Loaders normalise it (format.rs), so this only catches races built in code.
        if (sun.length() - 1.0).abs() > SUN_LENGTH_TOLERANCE {
            return self
                .fail("weather.sun_direction", format!("{sun} has length {}; it must be a unit vector", sun.length()));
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
        if car.mass < MIN_CAR_MASS {
            return self.fail("car.mass", format!("is {} kg; a car must weigh at least {MIN_CAR_MASS} kg", car.mass));
        }
        // Mass is checked above; the rest are forces, frictions and a rate.
        for (name, value) in car_constants(car).into_iter().skip(1) {
            let field = format!("car.{name}");
            self.non_negative(value, &field)?;
            if value > MAX_CAR_CONSTANT {
                return self.fail(field, format!("is {value}; at most {MAX_CAR_CONSTANT} is supported"));
            }
        }
        // Explicit Euler scales the speed by 1 − friction·STEP/mass each step (sim.rs): at 1 or
        // more it overshoots zero every step and, beyond 2, grows without bound to NaN.
        let braking = car.linear_friction + car.braking_friction;
        let damping = braking * STEP / car.mass;
        if damping >= 1.0 {
            return self.fail(
                "car.linear_friction",
                format!(
                    "with car.braking_friction gives friction × step / mass = {damping} for a {} kg car; \
                     the 1/60 s Euler step needs it below 1 (lower the friction or raise the mass)",
                    car.mass
                ),
            );
        }
        Ok(())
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
            for corner in area_light_corners(light) {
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

/// The car's constants by field name, mass first.
fn car_constants(car: &crate::sim::PhysicsStatic) -> [(&'static str, f32); 6] {
    [
        ("mass", car.mass),
        ("forward_force", car.forward_force),
        ("backward_force", car.backward_force),
        ("braking_friction", car.braking_friction),
        ("linear_friction", car.linear_friction),
        ("steer_rate", car.steer_rate),
    ]
}
