//! Fixtures shared by the integration tests.
#![allow(dead_code)]

use heliotwist::experiment::simulate::{simulate, SensorChoice, SimulationRun};
use heliotwist::scenario::Scenario;

/// The thesis scenario with a 3000 s free decay (enough peaks for the envelope fit, half the time).
pub fn short_decay() -> Scenario {
    let mut s = Scenario::default();
    s.simulation.free_decay_duration_s = 3000.0;
    s
}

/// Simulate `s` for a `duration_s` maneuver with a sensor choice, no hook, no progress.
pub fn simulate_for(s: &Scenario, choice: SensorChoice, duration_s: f64) -> SimulationRun {
    let mut s = s.clone();
    s.simulation.duration_s = duration_s;
    simulate(&s, choice, None, &mut |_| {}).expect("runs")
}

/// The thesis's default scenario's sensing station, 5 of 19 elements of 200 m (m).
pub const THESIS_STATION_M: f64 = 5.0 * 200.0 / 19.0;
