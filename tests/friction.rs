//! Friction in the loop (issue 11) against independent values: a stuck root that a closed form
//! says cannot move, LuGre's presliding stiffness, the compensated loop's damping against the
//! friction-free loop's, step halving with stiction on, and an unstable loop reported as such.

mod common;

use common::simulate_for;
use heliotwist::actuator::StictionKind;
use heliotwist::control::{CompensationKind, ManeuverKind};
use heliotwist::experiment::simulate::{SensorChoice, SimulationReport};
use heliotwist::scenario::Scenario;
use heliotwist::sim::run_ideal;

fn stiction_scenario() -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/stiction.toml");
    Scenario::load(&path).expect("scenarios/stiction.toml is valid")
}

fn report(s: &Scenario) -> SimulationReport {
    simulate_for(s, SensorChoice::Ideal, s.simulation.duration_s).report
}

/// A micro-motion reference on the inner loop alone: `amplitude_rad` at `omega_rad_s`; returns the
/// root's amplitude over the last reference period divided by the reference's.
fn micro_motion_ratio(mut s: Scenario, amplitude_rad: f64) -> (f64, f64) {
    s.controller.designs.smith_thesis.outer_gain = 0.0;
    s.maneuver.kind = ManeuverKind::HalfP;
    s.maneuver.amplitude_deg = amplitude_rad.to_degrees();
    // 0.01 rad/s at Omega = pi/90 rad/s: 0.2865 cycles per revolution.
    s.maneuver.frequency_per_rev = 0.01 / (std::f64::consts::PI / 90.0);
    let system = s.closed_loop();
    let reference = s.reference();
    let mut opts = s.run_options();
    opts.duration_s = 3.0 * reference.period_s();
    let out = run_ideal(&system, &reference, &opts);
    let rec = &out.record;
    let start = rec.t_s.len() - (reference.period_s() / opts.step_s) as usize;
    let span = |v: &[f64]| {
        let (lo, hi) = v[start..]
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(*x), b.max(*x))
            });
        0.5 * (hi - lo)
    };
    (span(&rec.theta_1_rad) / amplitude_rad, out.stick_fraction)
}

/// The Stribeck map without compensation: a 1e-3 rad reference asks the proportional loop for at
/// most 26.55 N m/rad x 1e-3 rad = 0.027 N m, far below the 1.2 N m breakaway, so the root never
/// moves (exactly zero) and is stuck throughout.
#[test]
fn static_map_root_cannot_break_away_below_the_breakaway_torque() {
    let mut s = Scenario::default();
    s.actuator.stiction = StictionKind::Stribeck;
    let (ratio, stick) = micro_motion_ratio(s, 1e-3);
    assert_eq!(ratio, 0.0);
    assert_eq!(stick, 1.0);
}

/// LuGre without compensation: in presliding the bristles are a spring sigma_0 = 1000 N m/rad in
/// parallel with the loop's k_tau N k_i = 26.55 N m/rad, so the root moves k / (k + sigma_0) =
/// 2.59 % of a slow micro-motion command (closed form; the damping terms change it by < 0.1 %).
/// With the friction observer the root tracks the 1e-4 rad, 0.01 rad/s sine within 10 % (the
/// inner loop alone, 0.12 rad/s wide, gives 99.7 %).
#[test]
fn micro_motion_sticks_without_compensation_and_tracks_with_the_observer() {
    let mut s = Scenario::default();
    s.actuator.stiction = StictionKind::Lugre;
    let (stuck, _) = micro_motion_ratio(s.clone(), 1e-4);
    let closed = 26.55 / (26.55 + 1000.0);
    assert!((stuck / closed - 1.0).abs() < 0.05, "{stuck} vs {closed}");
    s.controller.friction_compensation = CompensationKind::Observer;
    let (tracked, _) = micro_motion_ratio(s, 1e-4);
    assert!((tracked - 1.0).abs() < 0.1, "{tracked}");
}

/// scenarios/stiction.toml (LuGre, observer) keeps at least 90 % of the friction-free loop's
/// first-mode damping with root tracking within 0.04 rad; the harsher gearhead of issue 11
/// (breakaway 2 N m, Stribeck 5e-4 rad/s, sigma_0 1e4, sigma_1 100), its observer given the same
/// model, at least 80 %.
#[test]
fn stiction_scenario_keeps_the_damping() {
    let base = report(&Scenario::default());
    let z0 = base.first_mode_damping_ratio.expect("damping");
    let s = stiction_scenario();
    let r = report(&s);
    assert!(r.stable, "{:?}", r.warnings);
    let z = r.first_mode_damping_ratio.expect("damping");
    assert!(z >= 0.9 * z0, "{z} vs {z0}");
    assert!(r.summary.root_tracking_error_rad <= 0.04);
    assert_eq!(r.friction_model, "lugre");
    assert_eq!(r.friction_compensation, "observer");
    let mut harsh = s;
    harsh.actuator.static_friction_root_nm = 2.0;
    harsh.actuator.stribeck_velocity_rad_s = 5e-4;
    harsh.actuator.bristle_stiffness_nm_per_rad = 1e4;
    harsh.actuator.bristle_damping_nm_s_per_rad = 100.0;
    let r = report(&harsh);
    let z = r.first_mode_damping_ratio.expect("damping");
    assert!(r.stable && z >= 0.8 * z0, "{z} vs {z0}");
    // Without compensation the same stiction leaves a few per cent of it (measured 3.7 %).
    let mut none = stiction_scenario();
    none.controller.friction_compensation = CompensationKind::None;
    let z = report(&none).first_mode_damping_ratio.expect("damping");
    assert!(z < 0.1 * z0, "{z}");
}

/// Halving the step (0.05 -> 0.025 s) with LuGre on changes the damping, tracking and power by
/// under 1 % (measured: 0.3 % for the damping without compensation, 0.01 % with the observer).
#[test]
fn step_halving_with_lugre_changes_results_under_one_percent() {
    for compensation in [CompensationKind::None, CompensationKind::Observer] {
        let mut a = stiction_scenario();
        a.controller.friction_compensation = compensation;
        a.simulation.duration_s = 3000.0;
        a.simulation.free_decay_duration_s = 3000.0;
        let mut b = a.clone();
        b.simulation.step_s = 0.025;
        let (ra, rb) = (report(&a), report(&b));
        let rel = |x: f64, y: f64| (x / y - 1.0).abs();
        let (za, zb) = (
            ra.first_mode_damping_ratio.expect("damping"),
            rb.first_mode_damping_ratio.expect("damping"),
        );
        assert!(rel(za, zb) < 0.01, "{compensation:?}: {za} vs {zb}");
        assert!(
            rel(
                ra.summary.root_tracking_error_rad,
                rb.summary.root_tracking_error_rad
            ) < 0.01
        );
        assert!(rel(ra.summary.avg_power_drawn_w, rb.summary.avg_power_drawn_w) < 0.01);
    }
}

/// Two hundred times the thesis's outer gain: the linearised loop has unstable poles (the
/// Nyquist test of tests/control_sim.rs finds them independently) and the run says so, with no
/// damping figure.
#[test]
fn an_unstable_loop_is_reported_unstable() {
    let mut s = Scenario::default();
    s.controller.designs.smith_thesis.outer_gain = 80.0;
    let r = report(&s);
    assert!(!r.stable);
    assert!(r.unstable_eigen_modes > 0);
    assert!(r.first_mode_damping_ratio.is_none() && r.first_mode_damping_ratio_eig.is_none());
    assert!(!r.warnings.is_empty());
    assert!(report(&Scenario::default()).stable);
}
