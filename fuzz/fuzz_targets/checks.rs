//! What a race that loads must survive: the targets for race files share it.

use nvmc_scene::Race;
use nvmc_scene::laps::RaceProgress;
use nvmc_scene::sim::{Car, ScriptedDriver};

/// Builds the race's world and races it for the lights and a second with the scripted driver,
/// counting laps; every position stays finite.
pub fn race_plays(race: &Race) {
    for drawable in nvmc_scene::world::static_drawables(race) {
        assert!(drawable.mesh.positions.iter().all(|p| p.is_finite()), "{:?}: a position is not finite", drawable.part);
    }
    let driver = ScriptedDriver::new(race);
    let mut progress = RaceProgress::new(race);
    let mut car = Car::on_start(race);
    for _ in 0..(5 * 60) {
        let controls = driver.controls(&car.state);
        progress.step(&mut car, controls);
    }
    assert!(car.state.position.is_finite(), "the car left for {}", car.state.position);
}
