//! The car simulation of the book's framework (Appendix A.2, book client's local server): a point
//! mass pushed along its heading, slowed by linear friction, turned at a fixed yaw rate. It runs
//! at a fixed 60 Hz step so that the same inputs always give the same states.

use glam::{Mat4, Vec3};
use serde::{Deserialize, Serialize};

/// The simulation step, seconds.
pub const STEP: f32 = 1.0 / 60.0;

/// What the driver asks for during one step: all or nothing from keys (book §2.5.3: W, S, A,
/// D), anything between from a gamepad's triggers and stick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Controls {
    /// 0 to 1 of the forward force.
    pub throttle: f32,
    /// 0 to 1 of the backward force (and of the braking friction while moving forward).
    pub brake: f32,
    /// −1 (full right) to 1 (full left) of the steering rate.
    pub steer: f32,
}

impl Controls {
    /// The keys' controls: each held key asks for all of its axis.
    pub const fn keys(accelerate: bool, brake: bool, steer_left: bool, steer_right: bool) -> Controls {
        Controls {
            throttle: accelerate as u8 as f32,
            brake: brake as u8 as f32,
            steer: steer_left as u8 as f32 - steer_right as u8 as f32,
        }
    }

    /// Within range on each axis, a NaN as nothing.
    pub fn clamped(self) -> Controls {
        let axis = |v: f32, low: f32| if v.is_nan() { 0.0 } else { v.clamp(low, 1.0) };
        Controls { throttle: axis(self.throttle, 0.0), brake: axis(self.brake, 0.0), steer: axis(self.steer, -1.0) }
    }

    /// The stronger of two inputs on each axis (the keyboard's and a gamepad's).
    pub fn or(self, other: Controls) -> Controls {
        let stronger = |a: f32, b: f32| if b.abs() > a.abs() { b } else { a };
        Controls {
            throttle: stronger(self.throttle, other.throttle),
            brake: stronger(self.brake, other.brake),
            steer: stronger(self.steer, other.steer),
        }
    }
}

/// Physical constants of a car (Appendix A.2). The book calls these "3-value arrays"; they are
/// scalars. Defaults are the book client's: terminal speed `forward_force / linear_friction`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsStatic {
    pub mass: f32,
    pub forward_force: f32,
    pub backward_force: f32,
    /// Friction coefficient added while braking with the car still moving forward.
    pub braking_friction: f32,
    /// Force per unit of speed opposing the motion.
    pub linear_friction: f32,
    /// Yaw rate while steering, rad/s (the book's car can turn in place).
    pub steer_rate: f32,
}

impl Default for PhysicsStatic {
    fn default() -> Self {
        PhysicsStatic {
            mass: 1.0,
            forward_force: 20.0,
            backward_force: 20.0,
            braking_friction: 0.0,
            linear_friction: 1.0,
            steer_rate: 5.0,
        }
    }
}

/// The state that changes every step (Appendix A.2). `frame` is rebuilt from `position` and
/// `heading` each step, so it stays exactly orthonormal however long the race runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicsDynamic {
    pub position: Vec3,
    /// Radians about +y, kept in [0, 2π).
    pub heading: f32,
    pub linear_velocity: Vec3,
    pub angular_velocity: Vec3,
    pub linear_acceleration: Vec3,
}

/// The car's forward direction for a heading: local −z of its frame (book §4.10.1 puts the chase
/// camera at +z, behind the car).
pub fn forward_from_heading(heading: f32) -> Vec3 {
    Vec3::new(heading.sin(), 0.0, heading.cos())
}

impl PhysicsDynamic {
    pub fn at_rest(position: Vec3, heading: f32) -> Self {
        PhysicsDynamic {
            position,
            heading: heading.rem_euclid(std::f32::consts::TAU),
            linear_velocity: Vec3::ZERO,
            angular_velocity: Vec3::ZERO,
            linear_acceleration: Vec3::ZERO,
        }
    }

    /// The car's 4×4 frame: columns x (right), y (up), z (backward), position.
    pub fn frame(&self) -> Mat4 {
        let back = -forward_from_heading(self.heading);
        let right = Vec3::Y.cross(back);
        Mat4::from_cols(right.extend(0.0), Vec3::Y.extend(0.0), back.extend(0.0), self.position.extend(1.0))
    }

    pub fn forward(&self) -> Vec3 {
        forward_from_heading(self.heading)
    }

    /// Signed speed along the heading, m/s.
    pub fn speed(&self) -> f32 {
        self.linear_velocity.dot(self.forward())
    }
}

/// One player: its constants and its state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Car {
    pub constants: PhysicsStatic,
    pub state: PhysicsDynamic,
}

impl Car {
    pub fn new(constants: PhysicsStatic, position: Vec3, heading: f32) -> Self {
        Car { constants, state: PhysicsDynamic::at_rest(position, heading) }
    }

    pub fn on_start(race: &crate::Race) -> Self {
        Car::new(race.car, race.start.position, race.start.heading)
    }

    /// Advances one fixed step with explicit Euler, as the book's server does. The velocity is
    /// kept along the heading (the book's car does not skid).
    pub fn step(&mut self, controls: Controls) {
        let c = self.constants;
        let s = &mut self.state;
        let controls = controls.clamped();
        let yaw = c.steer_rate * controls.steer;
        s.heading = (s.heading + yaw * STEP).rem_euclid(std::f32::consts::TAU);
        s.angular_velocity = Vec3::new(0.0, yaw, 0.0);
        let forward = s.forward();
        let speed = s.linear_velocity.length() * s.linear_velocity.dot(forward).signum();
        // The keys' all-or-nothing controls give exactly the book's sums.
        let force = c.forward_force * controls.throttle - c.backward_force * controls.brake;
        let mut friction = c.linear_friction;
        if controls.brake > 0.0 && speed > 0.0 {
            friction += c.braking_friction * controls.brake;
        }
        let acceleration = (force - friction * speed) / c.mass;
        let new_speed = speed + acceleration * STEP;
        s.linear_acceleration = forward * acceleration;
        s.linear_velocity = forward * new_speed;
        s.position += s.linear_velocity * STEP;
    }
}

/// Turns wall-clock frame times into whole fixed steps for an interactive client, carrying the
/// remainder from frame to frame so the race runs at real speed at any frame rate.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepClock {
    /// Seconds of wall time not yet simulated, always less than one step after `advance`.
    owed: f64,
}

impl StepClock {
    /// At most this many steps per frame: after a stall the backlog is dropped rather than
    /// simulated in a burst.
    pub const MAX_STEPS_PER_FRAME: u32 = 10;

    /// How many steps to run for a frame that took `elapsed` seconds.
    pub fn advance(&mut self, elapsed: f64) -> u32 {
        // A frame of exactly one step must give one step, whatever the rounding of 1/60.
        const SLACK: f64 = 1e-9;
        self.owed += elapsed.max(0.0);
        let step = STEP as f64;
        let due = ((self.owed + SLACK) / step).floor();
        if due > Self::MAX_STEPS_PER_FRAME as f64 {
            self.owed = 0.0;
            return Self::MAX_STEPS_PER_FRAME;
        }
        self.owed = (self.owed - due * step).max(0.0);
        due as u32
    }
}

/// The fixed scripted driver behind `nvmc render --time`: it drives along the track's
/// centreline, aiming a few metres ahead and slowing for sharp corners. Its only inputs are the race and
/// the car state, so a given race and time always give the same picture.
pub struct ScriptedDriver {
    centreline: Centreline,
    /// One steering step, so that the bang-bang steering does not oscillate.
    dead_band: f32,
}

impl ScriptedDriver {
    /// The driver for a validated race (whose track has at least 3 curb pairs).
    pub fn new(race: &crate::Race) -> ScriptedDriver {
        ScriptedDriver { centreline: Centreline::new(&race.track), dead_band: race.car.steer_rate * STEP }
    }

    /// What the driver does in `state`: steer for the centreline point a fixed distance ahead
    /// of the car's place on it (so coarse tracks, like the book's four-point square, are
    /// followed as well as dense ones), and ease off or brake when that point lies far to a side.
    pub fn controls(&self, state: &PhysicsDynamic) -> Controls {
        /// How far ahead along the centreline the driver aims.
        const LOOK_AHEAD: f32 = 8.0;
        /// Off the throttle above this angle to the aim point, and braking above the second,
        /// unless already slower than `CORNER_SPEED` (m/s): the steering's 5 rad/s then turns the
        /// car on a radius below 2 m, tight enough for the book's square corners.
        const EASE_OFF: f32 = 35f32.to_radians();
        const BRAKE: f32 = 60f32.to_radians();
        const CORNER_SPEED: f32 = 8.0;
        let target = self.centreline.point_ahead(state.position, LOOK_AHEAD);
        let to_target = target - state.position;
        let forward = state.forward();
        // Positive when the target is to the left (counter-clockwise seen from above).
        let side = forward.cross(to_target).y;
        let angle = side.atan2(forward.dot(to_target));
        let speed = state.speed();
        let dead_band = self.dead_band;
        Controls::keys(
            angle.abs() < EASE_OFF || speed < CORNER_SPEED,
            angle.abs() > BRAKE && speed > CORNER_SPEED,
            angle > dead_band,
            angle < -dead_band,
        )
    }
}

/// Where a point lies along the centreline: on segment `segment` (from point `segment` to the
/// next), a fraction `t` along it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OnCentreline {
    pub segment: usize,
    pub t: f32,
    /// From the point to its projection, metres.
    pub distance: f32,
}

/// The closed loop through the middles of the track's curb pairs, in index order (the driving
/// direction), for the scripted driver and the lap counter.
///
/// The points sit in a grid over the ground, so that a query finds the nearest point among the
/// few cells around it rather than by scanning the whole track, and finds exactly the point the
/// full scan would (the first of equals).
pub struct Centreline {
    pub points: Vec<Vec3>,
    grid: CentreGrid,
}

impl Centreline {
    /// The centreline of a validated track (at least 3 curb pairs, no repeated points).
    pub fn new(track: &crate::race::Track) -> Centreline {
        let points: Vec<Vec3> = track.left.iter().zip(&track.right).map(|(l, r)| 0.5 * (*l + *r)).collect();
        Centreline { grid: CentreGrid::new(&points), points }
    }

    /// `position`'s projection on whichever of the two segments meeting at the nearest point is
    /// closer.
    pub fn project(&self, position: Vec3) -> OnCentreline {
        let n = self.points.len();
        let nearest = self.nearest_index(position);
        let project = |segment: usize| {
            let (a, b) = (self.points[segment], self.points[(segment + 1) % n]);
            let t = ((position - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
            (segment, t, position.distance_squared(a.lerp(b, t)))
        };
        let (before, after) = (project((nearest + n - 1) % n), project(nearest));
        let (segment, t, distance_squared) = if before.2 < after.2 { before } else { after };
        OnCentreline { segment, t, distance: distance_squared.sqrt() }
    }

    /// The centreline point `distance` metres ahead (in index order) of `position`'s projection
    /// on the centreline near it.
    pub fn point_ahead(&self, position: Vec3, distance: f32) -> Vec3 {
        let n = self.points.len();
        let OnCentreline { mut segment, mut t, .. } = self.project(position);
        let mut remaining = distance;
        // Validation rejects repeated curb points, so every segment has a length; one lap at most.
        for _ in 0..n {
            let (a, b) = (self.points[segment], self.points[(segment + 1) % n]);
            let length = a.distance(b);
            let left_on_segment = (1.0 - t) * length;
            if remaining <= left_on_segment {
                return a.lerp(b, t + remaining / length);
            }
            remaining -= left_on_segment;
            segment = (segment + 1) % n;
            t = 0.0;
        }
        self.points[segment]
    }

    /// The index of the centreline point nearest to `position` (in 3D), the lowest of equally
    /// near ones: what a scan over every point finds.
    pub fn nearest_index(&self, position: Vec3) -> usize {
        let grid = &self.grid;
        let (column, row) = grid.cell_of(position);
        // Lexicographic on (distance², index), so the visiting order cannot change the answer.
        let mut best = (f32::INFINITY, usize::MAX);
        let last_ring = column.max(grid.columns - 1 - column).max(row).max(grid.rows - 1 - row);
        for ring in 0..=last_ring {
            grid.visit_ring(column, row, ring, |members| {
                for &i in members {
                    let i = i as usize;
                    let distance = self.points[i].distance_squared(position);
                    if distance < best.0 || (distance == best.0 && i < best.1) {
                        best = (distance, i);
                    }
                }
            });
            // Points not yet visited lie in cells at least `ring + 1` away, so more than `ring`
            // cell widths from `position` on the ground, less rounding of the cell edges; one
            // cell width of the at least 1 m is given up to that rounding.
            let reach = (ring as f32 - 1.0) * grid.cell;
            if reach > 0.0 && reach * reach > best.0 {
                break;
            }
        }
        best.1
    }
}

/// Centreline points bucketed by a square grid on the ground (x, z), each bucket in index order.
struct CentreGrid {
    origin_x: f32,
    origin_z: f32,
    /// Side of a cell, metres.
    cell: f32,
    columns: usize,
    rows: usize,
    /// Where each cell's members start in `members`, row by row, plus the end.
    starts: Vec<u32>,
    members: Vec<u32>,
}

impl CentreGrid {
    /// About one cell per point, but never under 1 m, so that the f32 rounding of cell edges
    /// stays a small fraction of a cell.
    const MIN_CELL: f32 = 1.0;

    fn new(points: &[Vec3]) -> CentreGrid {
        let (min, max) =
            points.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| (lo.min(p), hi.max(p)));
        let (min, max) = if points.is_empty() { (Vec3::ZERO, Vec3::ZERO) } else { (min, max) };
        let extent = (max.x - min.x).max(max.z - min.z);
        let per_side = (points.len() as f32).sqrt().ceil().max(1.0);
        let mut grid = CentreGrid {
            origin_x: min.x,
            origin_z: min.z,
            cell: (extent / per_side).max(Self::MIN_CELL),
            columns: usize::MAX,
            rows: usize::MAX,
            starts: Vec::new(),
            members: Vec::new(),
        };
        // The same rounding as every later lookup, so the farthest point gets the last cell.
        let (last_column, last_row) = grid.cell_of(max);
        (grid.columns, grid.rows) = (last_column + 1, last_row + 1);
        let cell_index = |p: Vec3| {
            let (c, r) = grid.cell_of(p);
            r * grid.columns + c
        };
        let mut counts = vec![0u32; grid.columns * grid.rows + 1];
        for &p in points {
            counts[cell_index(p) + 1] += 1;
        }
        for k in 1..counts.len() {
            counts[k] += counts[k - 1];
        }
        let mut filled = counts.clone();
        let mut members = vec![0u32; points.len()];
        // In index order, so each cell lists its points in index order.
        for (i, &p) in points.iter().enumerate() {
            let k = cell_index(p);
            members[filled[k] as usize] = i as u32;
            filled[k] += 1;
        }
        grid.starts = counts;
        grid.members = members;
        grid
    }

    /// The cell holding `p`, or the nearest cell of the grid when `p` lies outside it.
    fn cell_of(&self, p: Vec3) -> (usize, usize) {
        // `as` saturates (and sends NaN to 0), so a far-off car lands on the border.
        let along = |value: f32, origin: f32, count: usize| {
            (((value - origin) / self.cell).floor().max(0.0) as usize).min(count.saturating_sub(1))
        };
        (along(p.x, self.origin_x, self.columns), along(p.z, self.origin_z, self.rows))
    }

    fn members(&self, column: usize, row: usize) -> &[u32] {
        let k = row * self.columns + column;
        &self.members[self.starts[k] as usize..self.starts[k + 1] as usize]
    }

    /// Calls `visit` with the members of each of the grid's cells at Chebyshev distance `ring`
    /// from (`column`, `row`).
    fn visit_ring(&self, column: usize, row: usize, ring: usize, mut visit: impl FnMut(&[u32])) {
        let (first_column, last_column) = (column.saturating_sub(ring), (column + ring).min(self.columns - 1));
        for r in row.saturating_sub(ring)..=(row + ring).min(self.rows - 1) {
            if r.abs_diff(row) == ring {
                (first_column..=last_column).for_each(|c| visit(self.members(c, r)));
            } else {
                // Inside the ring's rows only its two side columns belong to it.
                if column >= ring {
                    visit(self.members(column - ring, r));
                }
                if ring > 0 && column + ring < self.columns {
                    visit(self.members(column + ring, r));
                }
            }
        }
    }
}

/// Drives the car from the start for `seconds` of simulated time with the [`ScriptedDriver`].
pub fn simulate_scripted(race: &crate::Race, seconds: f32) -> Car {
    let driver = ScriptedDriver::new(race);
    let mut car = Car::on_start(race);
    let steps = (seconds / STEP).round().max(0.0) as u64;
    for _ in 0..steps {
        let controls = driver.controls(&car.state);
        car.step(controls);
    }
    car
}

/// The first whole number of simulated seconds, up to `max_seconds`, after which the scripted
/// car is inside a tunnel: where the tunnel's area lights are seen (goldens, benchmark).
pub fn scripted_seconds_in_tunnel(race: &crate::Race, max_seconds: u32) -> Option<u32> {
    let driver = ScriptedDriver::new(race);
    let mut car = Car::on_start(race);
    let steps_per_second = (1.0 / STEP).round() as u32;
    for second in 1..=max_seconds {
        for _ in 0..steps_per_second {
            let controls = driver.controls(&car.state);
            car.step(controls);
        }
        if race.tunnels.iter().any(|t| crate::geom::inside_strip_xz(&t.left, &t.right, car.state.position)) {
            return Some(second);
        }
    }
    None
}
