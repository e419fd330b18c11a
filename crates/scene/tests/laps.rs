//! The race as a player meets it: the lights hold the car, laps count over the start line in the
//! driving direction only, lap times are steady for the steady scripted driver, and a car off
//! the road is put back on it.

use std::path::Path;

use glam::Vec3;
use nvmc_scene::Race;
use nvmc_scene::format::{default_race, load_race};
use nvmc_scene::laps::{OFF_ROAD_SECONDS, Phase, RaceProgress, START_LIGHTS, lap_clock};
use nvmc_scene::sim::{Car, Controls, STEP, ScriptedDriver};

fn steps(seconds: f64) -> usize {
    (seconds / STEP as f64).round() as usize
}

const THROTTLE: Controls = Controls::keys(true, false, false, false);

/// Races with the scripted driver for `seconds` after the lights.
fn scripted(race: &Race, seconds: f64) -> (RaceProgress, Car) {
    let driver = ScriptedDriver::new(race);
    let mut progress = RaceProgress::new(race);
    let mut car = Car::on_start(race);
    for _ in 0..steps(START_LIGHTS as f64 + 1.0 + seconds) {
        let controls = driver.controls(&car.state);
        progress.step(&mut car, controls);
    }
    (progress, car)
}

#[test]
fn the_lights_hold_the_car_then_go_out() {
    let race = default_race();
    let mut progress = RaceProgress::new(&race);
    let mut car = Car::on_start(&race);
    assert_eq!(progress.phase(), Phase::Lights(1));
    let mut seen = Vec::new();
    for _ in 0..steps(START_LIGHTS as f64 + 1.0) {
        if let Phase::Lights(lit) = progress.phase()
            && seen.last() != Some(&lit)
        {
            seen.push(lit);
        }
        progress.step(&mut car, THROTTLE);
    }
    assert_eq!(seen, (1..=START_LIGHTS).collect::<Vec<_>>());
    assert_eq!(car.state.position, race.start.position, "held under the lights with the throttle down");
    assert_eq!(progress.phase(), Phase::Racing);
    assert!(progress.race_time().abs() < 1e-9, "{}", progress.race_time());
    assert!((progress.simulated() - (START_LIGHTS as f64 + 1.0)).abs() < 1e-6, "{}", progress.simulated());
    progress.step(&mut car, THROTTLE);
    assert!(car.state.speed() > 0.0);
}

#[test]
fn scripted_laps_count_and_time_steadily() {
    for race in [Some(default_race()), chapter4_race()].into_iter().flatten() {
        let (progress, _) = scripted(&race, 200.0);
        let laps = progress.laps();
        assert!(
            laps.len() >= 3,
            "{}: {} laps in 200 s of a {:.0} m loop",
            race.name,
            laps.len(),
            progress.lap_length()
        );
        // A standing start, then the same driver on the same loop: flying laps within 1 %.
        let flying = &laps[1..];
        let (min, max) = flying.iter().fold((f64::MAX, 0.0f64), |(lo, hi), &t| (lo.min(t), hi.max(t)));
        assert!(max - min < 0.01 * min, "{}: flying laps {flying:?}", race.name);
        assert!(laps[0] > min, "{}: the standing lap {} is slower than {min}", race.name, laps[0]);
        // No faster than the car's top speed (20 m/s) allows, give or take the corners it cuts.
        assert!(min > 0.9 * progress.lap_length() / 20.0, "{}: {min} s for {} m", race.name, progress.lap_length());
        assert_eq!(progress.best_lap(), Some(min));
        assert_eq!(progress.resets(), 0, "{}: the scripted driver stays on the road", race.name);
    }
}

#[test]
fn a_lap_driven_backwards_does_not_count() {
    let race = default_race();
    let mut progress = RaceProgress::new(&race);
    // Turned round on the start line: the same laps the wrong way.
    let mut car = Car::new(race.car, race.start.position, race.start.heading + std::f32::consts::PI);
    let backwards = ScriptedDriver::new(&reversed(&race));
    for _ in 0..steps(START_LIGHTS as f64 + 1.0 + 150.0) {
        let controls = backwards.controls(&car.state);
        progress.step(&mut car, controls);
    }
    assert!(progress.laps().is_empty(), "backwards laps counted: {:?}", progress.laps());
    // Forward again, the laps only count once the ground lost is made up.
    let forwards = ScriptedDriver::new(&race);
    for _ in 0..steps(60.0) {
        let controls = forwards.controls(&car.state);
        progress.step(&mut car, controls);
    }
    assert!(progress.laps().is_empty(), "a lap counted while making up backwards laps: {:?}", progress.laps());
}

/// The race with its track walked the other way round.
fn reversed(race: &Race) -> Race {
    let mut reversed = race.clone();
    reversed.track.left = race.track.right.iter().rev().copied().collect();
    reversed.track.right = race.track.left.iter().rev().copied().collect();
    reversed
}

#[test]
fn a_car_off_the_road_is_put_back_on_it() {
    let race = default_race();
    let mut progress = RaceProgress::new(&race);
    let mut car = Car::on_start(&race);
    for _ in 0..steps(START_LIGHTS as f64 + 1.0) {
        progress.step(&mut car, Controls::default());
    }
    // 10 m to the side of the start, at rest: off the 8 m road.
    let right = car.state.frame().x_axis.truncate();
    car.state.position += 10.0 * right;
    assert!(!progress.on_road(car.state.position));
    for step in 0..steps(OFF_ROAD_SECONDS) {
        assert_eq!(progress.resets(), 0, "reset after {step} steps");
        progress.step(&mut car, Controls::default());
    }
    assert_eq!(progress.resets(), 1);
    assert!(progress.on_road(car.state.position), "put back at {}", car.state.position);
    assert!(car.state.position.distance(race.start.position) < 1.0, "{} from the start", car.state.position);
    assert!(car.state.forward().dot(Vec3::new(race.start.heading.sin(), 0.0, race.start.heading.cos())) > 0.95);
    assert_eq!(car.state.speed(), 0.0);
    // The reset keeps the lap count honest: a whole lap is still to drive.
    let driver = ScriptedDriver::new(&race);
    for _ in 0..steps(progress.lap_length() / 25.0) {
        let controls = driver.controls(&car.state);
        progress.step(&mut car, controls);
    }
    assert!(progress.laps().is_empty());
}

#[test]
fn lap_clocks_read_minutes_seconds_and_hundredths() {
    assert_eq!(lap_clock(0.0), "0:00.00");
    assert_eq!(lap_clock(61.234), "1:01.23");
    assert_eq!(lap_clock(59.999), "1:00.00");
    assert_eq!(lap_clock(-3.0), "0:00.00");
}

fn chapter4_race() -> Option<Race> {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/nvmc-book");
    folder.is_dir().then(|| load_race(&folder.join("race-chapter4.js")).unwrap_or_else(|e| panic!("{e}")))
}
