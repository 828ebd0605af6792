//! Fixtures shared by the integration tests.
#![allow(dead_code)]

use heliotwist::experiment::simulate::{simulate, SensorChoice, SimulationReport, SimulationRun};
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

/// `scenarios/damping.toml`, the recommended design.
pub fn damping_scenario() -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/damping.toml");
    Scenario::load(&path).expect("scenarios/damping.toml is valid")
}

/// The report of `s` validated and simulated with the ideal sensor.
pub fn ideal_report(s: &Scenario) -> SimulationReport {
    s.validate().expect("valid scenario");
    simulate(s, SensorChoice::Ideal, None, &mut |_| {})
        .expect("runs")
        .report
}
