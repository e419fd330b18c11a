//! The car simulation of the book's framework (Appendix A.2, book client's local server): a point
//! mass pushed along its heading, slowed by linear friction, turned at a fixed yaw rate. It runs
//! at a fixed 60 Hz step so that the same inputs always give the same states.

use glam::{Mat4, Vec3};
use serde::{Deserialize, Serialize};

/// The simulation step, seconds.
pub const STEP: f32 = 1.0 / 60.0;

/// What the driver asks for during one step (book §2.5.3: W, S, A, D).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Controls {
    pub accelerate: bool,
    pub brake: bool,
    pub steer_left: bool,
    pub steer_right: bool,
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
        let yaw = match (controls.steer_left, controls.steer_right) {
            (true, false) => c.steer_rate,
            (false, true) => -c.steer_rate,
            _ => 0.0,
        };
        s.heading = (s.heading + yaw * STEP).rem_euclid(std::f32::consts::TAU);
        s.angular_velocity = Vec3::new(0.0, yaw, 0.0);
        let forward = s.forward();
        let speed = s.linear_velocity.length() * s.linear_velocity.dot(forward).signum();
        let mut force = 0.0;
        if controls.accelerate {
            force += c.forward_force;
        }
        if controls.brake {
            force -= c.backward_force;
        }
        let mut friction = c.linear_friction;
        if controls.brake && speed > 0.0 {
            friction += c.braking_friction;
        }
        let acceleration = (force - friction * speed) / c.mass;
        let new_speed = speed + acceleration * STEP;
        s.linear_acceleration = forward * acceleration;
        s.linear_velocity = forward * new_speed;
        s.position += s.linear_velocity * STEP;
    }
}

/// The fixed scripted driver behind `nvmc render --time`: it holds the accelerator and steers
/// towards a point of the track's centreline a few metres ahead. Its only inputs are the race and
/// the car state, so a given race and time always give the same picture.
pub fn scripted_controls(race: &crate::Race, state: &PhysicsDynamic) -> Controls {
    const LOOK_AHEAD: usize = 2;
    let centre: Vec<Vec3> = race.track.left.iter().zip(&race.track.right).map(|(l, r)| 0.5 * (*l + *r)).collect();
    let n = centre.len();
    let nearest = (0..n)
        .min_by(|&a, &b| {
            let da = centre[a].distance_squared(state.position);
            let db = centre[b].distance_squared(state.position);
            da.total_cmp(&db)
        })
        .unwrap_or(0);
    let target = centre[(nearest + LOOK_AHEAD) % n.max(1)];
    let to_target = target - state.position;
    let forward = state.forward();
    // Positive when the target is to the left (counter-clockwise seen from above).
    let side = forward.cross(to_target).y;
    let angle = side.atan2(forward.dot(to_target));
    // Dead band of one steering step, so the bang-bang steering does not oscillate.
    let dead_band = race.car.steer_rate * STEP;
    Controls { accelerate: true, brake: false, steer_left: angle > dead_band, steer_right: angle < -dead_band }
}

/// Drives the car from the start for `seconds` of simulated time with `scripted_controls`.
pub fn simulate_scripted(race: &crate::Race, seconds: f32) -> Car {
    let mut car = Car::on_start(race);
    let steps = (seconds / STEP).round().max(0.0) as u64;
    for _ in 0..steps {
        let controls = scripted_controls(race, &car.state);
        car.step(controls);
    }
    car
}
