//! The car simulation: frame, speed curve, braking, steering, determinism, race constants and the
//! scripted driver staying on the road and matching a full scan of the centreline.

use glam::{Mat4, Vec3};
use nvmc_scene::Race;
use nvmc_scene::format::{default_race, load_race};
use nvmc_scene::race::Track;
use nvmc_scene::sim::{
    Car, Centreline, Controls, PhysicsDynamic, PhysicsStatic, STEP, ScriptedDriver, simulate_scripted,
};
use std::f32::consts::TAU;
use std::path::Path;

const ACCELERATE: Controls = Controls::keys(true, false, false, false);
const BRAKE: Controls = Controls::keys(false, true, false, false);
const STEER_LEFT: Controls = Controls::keys(false, false, true, false);

fn car_at_origin(heading: f32) -> Car {
    Car::new(PhysicsStatic::default(), Vec3::ZERO, heading)
}

fn steps_for(seconds: f32) -> usize {
    (seconds / STEP).round() as usize
}

fn drive(car: &mut Car, controls: Controls, seconds: f32) {
    for _ in 0..steps_for(seconds) {
        car.step(controls);
    }
}

/// A deterministic mix of every control, switching at irregular intervals (a small LCG).
fn control_pattern(length: usize) -> Vec<Controls> {
    let mut seed: u32 = 12345;
    let mut held = Controls::default();
    (0..length)
        .map(|_| {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            // Change the held controls about every 16 steps, so speeds and turns build up.
            if (seed >> 28) == 0 {
                let bits = seed >> 8;
                held = Controls::keys(bits & 1 != 0, bits & 2 != 0, bits & 4 != 0, bits & 8 != 0);
            }
            held
        })
        .collect()
}

/// Signed difference `a - b` of two angles, folded into [-π, π).
fn angle_difference(a: f32, b: f32) -> f32 {
    (a - b + std::f32::consts::PI).rem_euclid(TAU) - std::f32::consts::PI
}

fn assert_rigid_frame(frame: Mat4, step: usize) {
    let [x, y, z] = [frame.x_axis.truncate(), frame.y_axis.truncate(), frame.z_axis.truncate()];
    for (name, axis) in [("x", x), ("y", y), ("z", z)] {
        assert!((axis.length() - 1.0).abs() < 1e-5, "step {step}: {name} axis has length {}", axis.length());
    }
    for (name, dot) in [("x·y", x.dot(y)), ("y·z", y.dot(z)), ("z·x", z.dot(x))] {
        assert!(dot.abs() < 1e-5, "step {step}: {name} = {dot}");
    }
    let determinant = frame.determinant();
    assert!((determinant - 1.0).abs() < 1e-5, "step {step}: determinant {determinant}");
    let bottom_row = [frame.x_axis.w, frame.y_axis.w, frame.z_axis.w, frame.w_axis.w];
    assert_eq!(bottom_row, [0.0, 0.0, 0.0, 1.0], "step {step}: bottom row");
    assert!(frame.w_axis.is_finite(), "step {step}: position {:?}", frame.w_axis);
}

#[test]
fn frame_and_state_stay_sound_over_a_million_steps() {
    // Terminal speed is force / friction = 20 m/s either way; the margin covers f32 rounding.
    const SPEED_LIMIT: f32 = 20.001;
    let mut car = car_at_origin(4.17);
    for (step, controls) in control_pattern(1_000_000).into_iter().enumerate() {
        car.step(controls);
        let state = car.state;
        assert!(state.position.is_finite(), "step {step}: position {:?}", state.position);
        assert!(state.linear_velocity.is_finite(), "step {step}: velocity {:?}", state.linear_velocity);
        let speed = state.speed();
        assert!((-SPEED_LIMIT..=SPEED_LIMIT).contains(&speed), "step {step}: speed {speed}");
        assert_rigid_frame(state.frame(), step);
    }
}

#[test]
fn frame_axes_are_right_up_backward() {
    let car = car_at_origin(1.0);
    let frame = car.state.frame();
    let forward = car.state.forward();
    let drivers_left = Vec3::Y.cross(forward);
    assert!(frame.z_axis.truncate().distance(-forward) < 1e-6, "z is backward");
    assert!(frame.x_axis.truncate().distance(-drivers_left) < 1e-6, "x is the driver's right");
    assert_eq!(frame.y_axis.truncate(), Vec3::Y);
}

#[test]
fn accelerating_approaches_terminal_speed() {
    let constants = PhysicsStatic::default();
    let terminal = constants.forward_force / constants.linear_friction;
    assert_eq!(terminal, 20.0);
    let mut car = car_at_origin(0.0);
    drive(&mut car, ACCELERATE, 10.0);
    let speed = car.state.speed();
    assert!((speed - terminal).abs() < 0.01 * terminal, "speed after 10 s: {speed}");
    assert!(speed < terminal, "friction keeps the speed below terminal: {speed}");
}

#[test]
fn speed_follows_the_exponential_curve() {
    // Exact: v(t) = 20 (1 − e^−t). Euler gives v_n = 20 (1 − (1 − h)^n); their gap is
    // 20 t e^−t h / 2 to first order in h, at most 20 h / (2e) ≈ 0.061 m/s (at t = 1 s).
    let mut car = car_at_origin(0.0);
    let mut largest_gap: f32 = 0.0;
    for step in 1..=steps_for(5.0) {
        car.step(ACCELERATE);
        let t = step as f32 * STEP;
        let exact = 20.0 * (1.0 - (-t).exp());
        let gap = (car.state.speed() - exact).abs();
        largest_gap = largest_gap.max(gap);
        if step == steps_for(1.0) {
            assert!(gap < 0.1, "gap at t = 1 s: {gap}");
        }
    }
    assert!(largest_gap < 0.07, "largest gap to the exact curve: {largest_gap}");
    // Explicit Euler runs ahead here: (1 − h)^n < e^−nh, so the friction it applies is always
    // that of the slower speed at the start of the step.
    let mut car = car_at_origin(0.0);
    drive(&mut car, ACCELERATE, 1.0);
    assert!(car.state.speed() > 20.0 * (1.0 - (-1.0f32).exp()));
}

#[test]
fn car_moves_along_its_heading() {
    let heading = 4.17;
    let mut car = car_at_origin(heading);
    drive(&mut car, ACCELERATE, 2.0);
    let travelled = car.state.position;
    assert!(travelled.normalize().distance(car.state.forward()) < 1e-5, "moved along {travelled:?}");
    assert!(travelled.length() > 10.0);
    assert_eq!(travelled.y, 0.0);
}

#[test]
fn braking_slows_stops_and_reverses() {
    let mut car = car_at_origin(0.0);
    drive(&mut car, ACCELERATE, 10.0);
    let cruising = car.state.speed();
    let mut previous = cruising;
    let mut stopped_at = None;
    for step in 1..=steps_for(20.0) {
        car.step(BRAKE);
        let speed = car.state.speed();
        // Non-strict: near the reverse terminal speed f32 steps no longer change it.
        assert!(speed <= previous, "step {step}: braking must keep slowing ({previous} → {speed})");
        previous = speed;
        if stopped_at.is_none() && speed <= 0.0 {
            stopped_at = Some(step as f32 * STEP);
        }
    }
    // With friction 1 and both forces 20, v' = −20 − v from ~20 m/s reaches 0 at t = ln 2.
    let stopped_at = stopped_at.expect("braking never stopped the car");
    assert!((stopped_at - 2f32.ln()).abs() < 0.05, "stopped after {stopped_at} s");
    let reverse = car.state.speed();
    assert!((reverse + 20.0).abs() < 0.01 * 20.0, "reverse speed after 20 s of braking: {reverse}");
    // Reversing moves the car backwards, against its heading.
    assert!(car.state.linear_velocity.dot(car.state.forward()) < 0.0);
}

#[test]
fn idle_car_rolls_to_a_stop() {
    let mut car = car_at_origin(0.0);
    drive(&mut car, ACCELERATE, 5.0);
    drive(&mut car, Controls::default(), 20.0);
    assert!(car.state.speed().abs() < 1e-3, "speed after coasting: {}", car.state.speed());
}

#[test]
fn steering_turns_at_five_radians_per_second_in_place() {
    let start = 0.3;
    let mut car = car_at_origin(start);
    drive(&mut car, STEER_LEFT, 1.0);
    let turned = angle_difference(car.state.heading, start);
    let expected = angle_difference(5.0, 0.0);
    assert!((turned - expected).abs() < 1e-4, "turned {turned} rad, expected {expected} (5 rad mod 2π)");
    assert_eq!(car.state.position, Vec3::ZERO, "turning in place must not move the car");
    assert!((0.0..TAU).contains(&car.state.heading));

    let mut car = car_at_origin(start);
    drive(&mut car, Controls::keys(false, false, false, true), 1.0);
    let turned = angle_difference(car.state.heading, start);
    assert!((turned + expected).abs() < 1e-4, "steering right turned {turned} rad");

    // Both at once cancel out.
    let mut car = car_at_origin(start);
    drive(&mut car, Controls::keys(false, false, true, true), 1.0);
    assert_eq!(car.state.heading, start);
}

#[test]
fn steer_left_turns_towards_the_drivers_left() {
    // Seen from above (+y), left turns are counter-clockwise. A driver facing `forward` with y up
    // has its left at up × forward; e.g. facing +z the left is +x.
    for start in [0.0, 1.0, 2.5, 4.17, 6.0] {
        let mut car = car_at_origin(start);
        let forward = car.state.forward();
        let drivers_left = Vec3::Y.cross(forward);
        car.step(STEER_LEFT);
        let turn = car.state.forward() - forward;
        assert!(turn.dot(drivers_left) > 0.0, "heading {start}: steer_left turned by {turn:?}");
        assert!(forward.cross(car.state.forward()).y > 0.0, "heading {start}: not counter-clockwise");
    }
    let facing_z = car_at_origin(0.0);
    assert!(Vec3::Y.cross(facing_z.state.forward()).distance(Vec3::X) < 1e-6);

    // Driving while steering left circles counter-clockwise around a centre on the driver's left.
    let mut car = car_at_origin(0.0);
    drive(&mut car, ACCELERATE, 5.0);
    let forward = car.state.forward();
    let start = car.state.position;
    drive(&mut car, Controls::keys(true, false, true, false), 0.2);
    let sideways = (car.state.position - start).dot(Vec3::Y.cross(forward));
    assert!(sideways > 0.0, "drifted {sideways} m to the left");
}

#[test]
fn same_controls_give_bit_identical_states() {
    let controls = control_pattern(20_000);
    let run = || {
        let mut car = car_at_origin(4.17);
        let mut states = Vec::with_capacity(controls.len());
        for &c in &controls {
            car.step(c);
            states.push(car.state);
        }
        states
    };
    let (first, second) = (run(), run());
    for (step, (a, b)) in first.iter().zip(&second).enumerate() {
        assert_eq!(state_bits(a), state_bits(b), "step {step} differs");
    }
}

fn state_bits(state: &PhysicsDynamic) -> Vec<u32> {
    let vectors = [state.position, state.linear_velocity, state.angular_velocity, state.linear_acceleration];
    let mut bits: Vec<u32> = vectors.iter().flat_map(|v| v.to_array()).map(f32::to_bits).collect();
    bits.push(state.heading.to_bits());
    bits
}

#[test]
fn car_constants_come_from_the_race() {
    let race = default_race();
    let mut heavy_race = race.clone();
    heavy_race.car.mass = 2.0;
    let mut light = Car::on_start(&race);
    let mut heavy = Car::on_start(&heavy_race);
    assert_eq!(heavy.constants.mass, 2.0);
    assert_eq!(light.state.position, race.start.position);
    light.step(ACCELERATE);
    heavy.step(ACCELERATE);
    let ratio = heavy.state.speed() / light.state.speed();
    assert!((ratio - 0.5).abs() < 1e-6, "heavy/light speed after one step: {ratio}");
    let ratio = heavy.state.linear_acceleration.length() / light.state.linear_acceleration.length();
    assert!((ratio - 0.5).abs() < 1e-6, "heavy/light acceleration: {ratio}");
    // The terminal speed depends on force and friction only: the heavy car just gets there later.
    drive(&mut heavy, ACCELERATE, 20.0);
    assert!((heavy.state.speed() - 20.0).abs() < 0.01 * 20.0, "heavy car's speed after 20 s: {}", heavy.state.speed());
}

fn ground(p: Vec3) -> Vec3 {
    Vec3::new(p.x, 0.0, p.z)
}

/// Where a point is relative to the closed centreline (midpoints of facing curb points).
struct RoadPosition {
    /// Index of the nearest centreline segment, from point `segment` to point `segment + 1`.
    segment: usize,
    /// Ground distance to the centreline.
    off_centre: f32,
    /// Half the road width there, interpolated between the segment's two curb pairs.
    half_width: f32,
}

fn road_position(track: &Track, p: Vec3) -> RoadPosition {
    let count = track.left.len();
    let centre = |i: usize| ground(0.5 * (track.left[i % count] + track.right[i % count]));
    let half_width = |i: usize| 0.5 * ground(track.left[i % count]).distance(ground(track.right[i % count]));
    let p = ground(p);
    let mut best = RoadPosition { segment: 0, off_centre: f32::INFINITY, half_width: 0.0 };
    for segment in 0..count {
        let (a, b) = (centre(segment), centre(segment + 1));
        let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
        let off_centre = p.distance(a.lerp(b, t));
        if off_centre < best.off_centre {
            let half_width = half_width(segment) + t * (half_width(segment + 1) - half_width(segment));
            best = RoadPosition { segment, off_centre, half_width };
        }
    }
    best
}

/// Drives `race` for 60 s with the scripted driver, checking every step that the car is on the
/// road (0.5 m margin), and returns how many laps it completed in index order.
fn laps_of_scripted_driving(race: &Race) -> f32 {
    const MARGIN: f32 = 0.5;
    let segments = race.track.left.len() as i64;
    let driver = ScriptedDriver::new(race);
    let mut car = Car::on_start(race);
    let mut previous = road_position(&race.track, car.state.position).segment as i64;
    let mut progress: i64 = 0;
    let mut worst_excess = f32::NEG_INFINITY;
    for step in 0..steps_for(60.0) {
        car.step(driver.controls(&car.state));
        let at = road_position(&race.track, car.state.position);
        let excess = at.off_centre - at.half_width;
        worst_excess = worst_excess.max(excess);
        assert!(
            excess <= MARGIN,
            "{}: step {step} (t = {:.2} s): car at {:?} is {:.2} m from the centreline, road half-width {:.2} m",
            race.name,
            step as f32 * STEP,
            car.state.position,
            at.off_centre,
            at.half_width
        );
        // Segment changes are small each step; fold the wrap-around at the start line.
        let delta = (at.segment as i64 - previous + segments / 2).rem_euclid(segments) - segments / 2;
        progress += delta;
        previous = at.segment as i64;
    }
    let laps = progress as f32 / segments as f32;
    println!("{}: {laps:.2} laps in 60 s, worst excess over the half-width {worst_excess:.2} m", race.name);
    laps
}

#[test]
fn scripted_driver_stays_on_the_default_road_and_laps() {
    let laps = laps_of_scripted_driving(&default_race());
    assert!(laps >= 1.0, "completed only {laps:.2} laps in 60 s");
}

/// Every book race: the chapter-2 and chapter-4 circuits and the four-point square of
/// `nvmc-config.js`, whose 5 m road turns through right angles.
#[test]
fn scripted_driver_stays_on_every_book_road_and_laps() {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/nvmc-book");
    if !folder.is_dir() {
        println!("note: {} is absent; skipping the book's races", folder.display());
        return;
    }
    for file in ["race-chapter2.js", "race-chapter4.js", "nvmc-config.js"] {
        let race = load_race(&folder.join(file)).unwrap_or_else(|e| panic!("{e}"));
        let laps = laps_of_scripted_driving(&race);
        assert!(laps >= 1.0, "{file}: completed only {laps:.2} laps in 60 s");
    }
}

fn chapter4_race() -> Option<Race> {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/nvmc-book");
    folder.is_dir().then(|| load_race(&folder.join("race-chapter4.js")).unwrap_or_else(|e| panic!("{e}")))
}

fn centreline_3d(track: &Track) -> Vec<Vec3> {
    track.left.iter().zip(&track.right).map(|(l, r)| 0.5 * (*l + *r)).collect()
}

/// The nearest centreline point by scanning them all, the first of equals: what the scripted
/// driver did before it kept a grid.
fn nearest_by_scan(centre: &[Vec3], p: Vec3) -> usize {
    (0..centre.len()).min_by(|&a, &b| centre[a].distance_squared(p).total_cmp(&centre[b].distance_squared(p))).unwrap()
}

/// A square loop of curbs around the origin, `points_per_side` pairs per side, 8 m wide.
fn square_track(half_side: f32, points_per_side: usize) -> Track {
    let corners = [(-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0), (1.0, 1.0)];
    let (mut left, mut right) = (Vec::new(), Vec::new());
    for k in 0..4 {
        let ((x0, z0), (x1, z1)) = (corners[k], corners[(k + 1) % 4]);
        for j in 0..points_per_side {
            let t = j as f32 / points_per_side as f32;
            let unit = Vec3::new(x0 + t * (x1 - x0), 0.0, z0 + t * (z1 - z0));
            left.push(unit * (half_side + 4.0));
            right.push(unit * (half_side - 4.0));
        }
    }
    Track { left, right }
}

#[test]
fn scripted_driver_finds_the_nearest_centre_point_a_full_scan_finds() {
    let mut races = vec![default_race()];
    races.extend(chapter4_race());
    let mut dense = default_race();
    // Dense enough for many points per row of the grid, and symmetric, so that many distances
    // tie exactly (the origin is as far from every corner).
    dense.track = square_track(60.0, 250);
    races.push(dense);
    for race in &races {
        let centreline = Centreline::new(&race.track);
        let centre = centreline_3d(&race.track);
        let (min, max) = (race.bbox.min, race.bbox.max);
        let mut queries = vec![Vec3::ZERO, Vec3::new(1e9, 0.0, -1e9), Vec3::new(-3e4, 5.0, 2e2), race.start.position];
        // A lattice over twice the bbox, off the curb points' own coordinates.
        for i in 0..=60 {
            for j in 0..=60 {
                let (u, v) = (i as f32 / 60.0 * 2.0 - 0.5, j as f32 / 60.0 * 2.0 - 0.5);
                queries.push(Vec3::new(min.x + u * (max.x - min.x) + 0.37, 0.0, min.z + v * (max.z - min.z) - 0.21));
            }
        }
        queries.extend(centre.iter().map(|&c| c + Vec3::new(0.01, 0.0, 0.0)));
        queries.extend(centre.iter().copied());
        for p in queries {
            assert_eq!(centreline.nearest_index(p), nearest_by_scan(&centre, p), "{}: at {p}", race.name);
        }
    }
}

#[test]
fn simulate_scripted_steps_the_scripted_driver_from_the_start() {
    let race = default_race();
    let driver = ScriptedDriver::new(&race);
    let mut car = Car::on_start(&race);
    for _ in 0..steps_for(3.0) {
        car.step(driver.controls(&car.state));
    }
    assert_eq!(state_bits(&simulate_scripted(&race, 3.0).state), state_bits(&car.state));
}

#[test]
fn the_step_clock_runs_the_race_at_wall_speed_at_any_frame_rate() {
    let steps = |frame_seconds: f64, frames: usize| {
        let mut clock = nvmc_scene::sim::StepClock::default();
        (0..frames).map(|_| clock.advance(frame_seconds)).collect::<Vec<u32>>()
    };
    // 60 Hz frames: one step each, in spite of 1/60 not being exact in binary.
    assert!(steps(1.0 / 60.0, 600).iter().all(|&n| n == 1));
    // 144 Hz: most frames step nothing, yet 10 s of frames make 10 s of race.
    let fast = steps(1.0 / 144.0, 1440);
    assert!(fast.contains(&0));
    assert!((fast.iter().sum::<u32>() as i64 - 600).abs() <= 1, "{}", fast.iter().sum::<u32>());
    // 25 Hz: the remainder carries, 2 or 3 steps a frame, 60 per second.
    let slow = steps(1.0 / 25.0, 250);
    assert!(slow.iter().all(|&n| n == 2 || n == 3));
    assert!((slow.iter().sum::<u32>() as i64 - 600).abs() <= 1);
    // A 2 s stall runs at most the cap and forgets the rest.
    let mut clock = nvmc_scene::sim::StepClock::default();
    assert_eq!(clock.advance(2.0), nvmc_scene::sim::StepClock::MAX_STEPS_PER_FRAME);
    assert_eq!(clock.advance(1.0 / 60.0), 1);
}

#[test]
fn a_point_is_inside_a_strip_only_between_its_sides() {
    let left = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 10.0), Vec3::new(0.0, 0.0, 20.0)];
    let right = [Vec3::new(4.0, 0.0, 0.0), Vec3::new(4.0, 0.0, 10.0), Vec3::new(4.0, 0.0, 20.0)];
    assert!(nvmc_scene::geom::inside_strip_xz(&left, &right, Vec3::new(2.0, 3.0, 15.0)));
    assert!(!nvmc_scene::geom::inside_strip_xz(&left, &right, Vec3::new(5.0, 0.0, 15.0)));
    assert!(!nvmc_scene::geom::inside_strip_xz(&left, &right, Vec3::new(2.0, 0.0, 25.0)));
    assert!(!nvmc_scene::geom::inside_strip_xz(&left[..1], &right[..1], Vec3::new(2.0, 0.0, 0.0)));
}

#[test]
fn the_scripted_car_reaches_the_default_race_tunnel() {
    let race = nvmc_scene::format::default_race();
    let seconds = nvmc_scene::sim::scripted_seconds_in_tunnel(&race, 120).expect("the drive passes the tunnel");
    let car = nvmc_scene::sim::simulate_scripted(&race, seconds as f32);
    let tunnel = &race.tunnels[0];
    assert!(nvmc_scene::geom::inside_strip_xz(&tunnel.left, &tunnel.right, car.state.position));
    // A race without tunnels never gets there.
    let mut open = race.clone();
    open.tunnels.clear();
    assert_eq!(nvmc_scene::sim::scripted_seconds_in_tunnel(&open, 30), None);
}

/// A gamepad's analog controls scale the book's forces and turn rate; out-of-range and NaN
/// inputs are clamped, and of two inputs the stronger drives.
#[test]
fn analog_controls_scale_force_and_steering() {
    let constants = PhysicsStatic::default();
    let terminal = constants.forward_force / constants.linear_friction;
    let at = |controls: Controls, seconds: f32| {
        let mut car = Car::new(constants, Vec3::ZERO, 0.0);
        drive(&mut car, controls, seconds);
        car.state
    };
    let half = at(Controls { throttle: 0.5, ..Controls::default() }, 30.0);
    assert!((half.speed() - 0.5 * terminal).abs() < 0.01 * terminal, "half throttle: {} m/s", half.speed());
    let full_turn = at(Controls::keys(false, false, true, false), 0.2).heading;
    let half_turn = at(Controls { steer: 0.5, ..Controls::default() }, 0.2).heading;
    assert!((half_turn - 0.5 * full_turn).abs() < 1e-5, "{half_turn} against {full_turn}");
    let wild = at(Controls { throttle: 7.0, brake: f32::NAN, steer: -3.0 }, 1.0);
    let clamped = at(Controls { throttle: 1.0, brake: 0.0, steer: -1.0 }, 1.0);
    assert_eq!(state_bits(&wild), state_bits(&clamped));
    let keys = Controls::keys(true, false, false, false);
    let pad = Controls { throttle: 0.3, brake: 0.0, steer: -0.4 };
    assert_eq!(keys.or(pad), Controls { throttle: 1.0, brake: 0.0, steer: -0.4 });
}
