//! A race as a player meets it: start lights, laps counted where the car crosses the start line
//! in the driving direction, lap and best-lap times, and the car put back on the road when it
//! leaves it. The book's client leaves all of this to its server; we keep it beside the 60 Hz
//! simulation, so a lap is timed to the step whoever drives.

use glam::Vec3;

use crate::sim::{Car, Centreline, Controls, OnCentreline, PhysicsDynamic, STEP};

/// Red start lights, coming on one a second; the race starts when the last has burnt a second.
pub const START_LIGHTS: u32 = 3;
/// Seconds off the road after which the car is put back on it.
pub const OFF_ROAD_SECONDS: f64 = 3.0;

const STEPS_PER_SECOND: u64 = 60;
/// The steps under the lights: one second for each, and one with all of them on.
const START_STEPS: u64 = (START_LIGHTS as u64 + 1) * STEPS_PER_SECOND;

/// Where the race stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Before the start: this many red lights burn (0 to `START_LIGHTS`); the car is held.
    Lights(u32),
    Racing,
}

/// One car's race from the lights on: the simulation steps through it.
pub struct RaceProgress {
    centreline: Centreline,
    /// The track's curbs, to tell whether the car is on the road.
    left: Vec<Vec3>,
    right: Vec<Vec3>,
    /// Arc length at each centreline point, from point 0, and the loop's length, metres.
    arc: Vec<f64>,
    length: f64,
    /// The start line's arc length: where the race's start pose projects.
    start_arc: f64,
    /// Simulation steps since the lights came on.
    steps: u64,
    /// Metres along the centreline from the start line, forward less backward, not wrapped: a
    /// lap ends each time it passes a further multiple of the loop's length.
    progress: f64,
    last_arc: f64,
    /// Race time (seconds from the start) at which the current lap began.
    lap_began: f64,
    laps: Vec<f64>,
    off_road_steps: u32,
    resets: u32,
}

impl RaceProgress {
    /// The race of a validated track, its lights about to come on.
    pub fn new(race: &crate::Race) -> RaceProgress {
        let centreline = Centreline::new(&race.track);
        let points = &centreline.points;
        let n = points.len();
        let mut arc = Vec::with_capacity(n);
        let mut length = 0.0;
        for i in 0..n {
            arc.push(length);
            length += points[i].distance(points[(i + 1) % n]) as f64;
        }
        let mut progress = RaceProgress {
            centreline,
            left: race.track.left.clone(),
            right: race.track.right.clone(),
            arc,
            length,
            start_arc: 0.0,
            steps: 0,
            progress: 0.0,
            last_arc: 0.0,
            lap_began: 0.0,
            laps: Vec::new(),
            off_road_steps: 0,
            resets: 0,
        };
        progress.start_arc = progress.arc_of(progress.centreline.project(race.start.position));
        progress.last_arc = progress.start_arc;
        progress
    }

    fn arc_of(&self, on: OnCentreline) -> f64 {
        let n = self.arc.len();
        let next = if on.segment + 1 == n { self.length } else { self.arc[on.segment + 1] };
        self.arc[on.segment] + on.t as f64 * (next - self.arc[on.segment])
    }

    /// The loop's length along the centreline, metres.
    pub fn lap_length(&self) -> f64 {
        self.length
    }

    pub fn phase(&self) -> Phase {
        if self.steps >= START_STEPS {
            Phase::Racing
        } else {
            Phase::Lights(((self.steps / STEPS_PER_SECOND) as u32 + 1).min(START_LIGHTS))
        }
    }

    /// Seconds simulated since the lights came on.
    pub fn simulated(&self) -> f64 {
        self.steps as f64 * STEP as f64
    }

    /// Seconds since the start (negative under the lights).
    pub fn race_time(&self) -> f64 {
        (self.steps as f64 - START_STEPS as f64) * STEP as f64
    }

    /// The times of the laps completed, seconds.
    pub fn laps(&self) -> &[f64] {
        &self.laps
    }

    pub fn best_lap(&self) -> Option<f64> {
        self.laps.iter().copied().min_by(f64::total_cmp)
    }

    /// Seconds into the current lap (0 under the lights).
    pub fn lap_time(&self) -> f64 {
        (self.race_time() - self.lap_began).max(0.0)
    }

    /// How often the car was put back on the road.
    pub fn resets(&self) -> u32 {
        self.resets
    }

    /// Whether the car's centre lies on the road (between the curbs of the quads around its
    /// place on the centreline).
    pub fn on_road(&self, position: Vec3) -> bool {
        let n = self.left.len();
        let segment = self.centreline.project(position).segment;
        (0..3).any(|k| {
            let (i, j) = ((segment + n - 1 + k) % n, (segment + k) % n);
            crate::geom::inside_strip_xz(&[self.left[i], self.left[j]], &[self.right[i], self.right[j]], position)
        })
    }

    /// One simulation step of `car` driven with `controls`: held under the lights, then counting
    /// laps, and put back on the road after `OFF_ROAD_SECONDS` off it.
    pub fn step(&mut self, car: &mut Car, controls: Controls) {
        let racing = self.phase() == Phase::Racing;
        self.steps += 1;
        if !racing {
            return;
        }
        car.step(controls);
        let arc = self.arc_of(self.centreline.project(car.state.position));
        // Wrapped into half a loop either way: the car moves far less than that in a step.
        let half = 0.5 * self.length;
        let delta = (arc - self.last_arc + half).rem_euclid(self.length) - half;
        self.last_arc = arc;
        let before = self.progress;
        self.progress += delta;
        let next_lap = (self.laps.len() + 1) as f64 * self.length;
        if before < next_lap && self.progress >= next_lap {
            // The crossing's time within the step, so lap times are not rounded to steps.
            let within = (next_lap - before) / delta;
            let crossed = self.race_time() - (1.0 - within) * STEP as f64;
            self.laps.push(crossed - self.lap_began);
            self.lap_began = crossed;
        }
        if self.on_road(car.state.position) {
            self.off_road_steps = 0;
        } else {
            self.off_road_steps += 1;
            if self.off_road_steps as f64 * STEP as f64 >= OFF_ROAD_SECONDS {
                self.reset_car(car);
            }
        }
    }

    /// Puts `car` back on the centreline where it is nearest, at rest, facing the driving
    /// direction (the R key, and automatically off the road).
    pub fn reset_car(&mut self, car: &mut Car) {
        let on = self.centreline.project(car.state.position);
        let points = &self.centreline.points;
        let (a, b) = (points[on.segment], points[(on.segment + 1) % points.len()]);
        let along = b - a;
        // Forward is (sin heading, 0, cos heading) (`sim::forward_from_heading`).
        car.state = PhysicsDynamic::at_rest(a.lerp(b, on.t), along.x.atan2(along.z));
        self.last_arc = self.arc_of(self.centreline.project(car.state.position));
        self.off_road_steps = 0;
        self.resets += 1;
    }
}

/// `seconds` as the HUD shows a lap time: `m:ss.cc`.
pub fn lap_clock(seconds: f64) -> String {
    let hundredths = (seconds.max(0.0) * 100.0).round() as u64;
    format!("{}:{:02}.{:02}", hundredths / 6000, hundredths / 100 % 60, hundredths % 100)
}
