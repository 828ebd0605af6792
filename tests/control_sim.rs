//! The closed loops (thesis ch. 3) against independent values: step halving, eigenvalues vs free
//! decay, Nyquist vs eigenvalues, a first-order closed form for root tracking, and the thesis's
//! headline results.

mod common;

use common::{short_decay as shortened, simulate_for};
use heliotwist::analysis::loops::{analyze_loop, LoopKind};
use heliotwist::experiment::simulate::{SensorChoice, SimulationReport};
use heliotwist::scenario::Scenario;
use heliotwist::sim::{run_ideal, summarise, RunOptions};

fn sim(s: &Scenario, quantised: bool) -> SimulationReport {
    let choice = if quantised {
        SensorChoice::Quantized
    } else {
        SensorChoice::Ideal
    };
    simulate_for(s, choice, 400.0).report
}

/// Halving the step (0.05 s -> 0.025 s) over 1500 s of the half-p with both loops changes the root
/// and tip twist histories by less than 2e-4 rad (0.08 % of the 0.26 rad maneuver) and the summary
/// figures by < 0.5 %. Measured (`cargo run --release --example step_check`): 1.1e-4 rad, falling
/// to 8e-6 rad at the next halving; with the friction kept linear the change is 4e-6 rad, so what
/// remains is where the friction enters and leaves its kinetic limit, located to h/16.
#[test]
fn step_halving_converges() {
    let s = Scenario::default();
    let system = s.closed_loop();
    let reference = s.reference();
    let mut runs = Vec::new();
    for h in [0.05, 0.025] {
        let opts = RunOptions {
            duration_s: 1500.0,
            step_s: h,
            delay_s: 0.0,
        };
        let rec = run_ideal(&system, &reference, &opts).record;
        runs.push(rec);
    }
    let (a, b) = (&runs[0], &runs[1]);
    let mut worst: f64 = 0.0;
    for (i, t) in a.t_s.iter().enumerate() {
        let j = 2 * i;
        assert!((b.t_s[j] - t).abs() < 1e-9);
        worst = worst
            .max((a.theta_1_rad[i] - b.theta_1_rad[j]).abs())
            .max((a.theta_tip_rad[i] - b.theta_tip_rad[j]).abs());
    }
    assert!(
        worst < 2e-4,
        "step halving changed the twist by {worst} rad"
    );
    let (sa, sb) = (summarise(a, &reference), summarise(b, &reference));
    assert!((sa.root_tracking_error_rad / sb.root_tracking_error_rad - 1.0).abs() < 5e-3);
    assert!((sa.avg_power_w / sb.avg_power_w - 1.0).abs() < 5e-3);
}

/// The friction saturates at the kinetic limit without chattering: over the half-p the friction
/// changes sign only as often as the root's velocity does (twice a period of the reference, plus
/// the start).
#[test]
fn friction_does_not_chatter() {
    let s = Scenario::default();
    let system = s.closed_loop();
    let reference = s.reference();
    let opts = s.run_options();
    let rec = run_ideal(&system, &reference, &opts).record;
    let sign_changes = rec
        .friction_nm
        .windows(2)
        .filter(|w| w[0].signum() != w[1].signum())
        .count();
    let half_periods = (opts.duration_s / (reference.period_s() / 2.0)).ceil() as usize;
    assert!(
        sign_changes <= half_periods + 2,
        "{sign_changes} sign changes in {half_periods} half periods"
    );
}

/// The free decay starts from the first closed-loop mode's own eigenvector, so its envelope must
/// decay at that eigenvalue's rate: agreement within 10 %, with and without the outer loop, checks
/// the exact-ZOH time stepping (with its friction switching) and the envelope fit, not the
/// eigenvalue analysis itself (the Nyquist test below checks that independently).
#[test]
fn free_decay_from_the_modes_eigenvector_decays_at_its_eigenvalue() {
    for outer in [0.0, 0.4] {
        let mut s = shortened();
        s.controller.designs.smith_thesis.outer_gain = outer;
        let report = sim(&s, false);
        let (fd, eig) = (
            report.first_mode_damping_ratio.expect("fit"),
            report.first_mode_damping_ratio_eig.expect("linear"),
        );
        assert!(
            (fd / eig - 1.0).abs() < 0.1,
            "outer {outer}: free decay {fd} vs eig {eig}"
        );
    }
}

/// Thesis Section 3.3: the outer loop raises first-mode damping by about two orders of magnitude
/// (0.001 % -> 0.09 %); required here: at least 30-fold. The 0.71 deg quantiser keeps most of it
/// (thesis: 0.075 %, i.e. 83 %); required: at least half.
#[test]
fn outer_loop_adds_damping_and_quantiser_keeps_it() {
    let mut s = shortened();
    s.controller.designs.smith_thesis.outer_gain = 0.0;
    let inner = sim(&s, false);
    let s = shortened();
    let outer = sim(&s, false);
    let quant = sim(&s, true);
    let z_in = inner.first_mode_damping_ratio.expect("fit");
    let z_out = outer.first_mode_damping_ratio.expect("fit");
    let z_q = quant.first_mode_damping_ratio.expect("fit");
    assert!(
        z_in > 0.5e-5 && z_in < 2e-5,
        "inner-only zeta {z_in} (thesis 0.001 %)"
    );
    assert!(z_out > 30.0 * z_in, "outer {z_out} vs inner {z_in}");
    assert!(z_q > 0.5 * z_out, "quantised {z_q} vs ideal {z_out}");
    assert!(
        quant.first_mode_damping_ratio_eig.is_none(),
        "a quantised loop is not linear"
    );
}

/// Root tracking against a closed form: with the friction kept linear (kinetic limit raised), the
/// inner loop is first order with crossover w_c (from the frequency response), so a sine of
/// amplitude A at w leaves an error amplitude A w / sqrt(w^2 + w_c^2); the simulation agrees within
/// 2 % (the blade's reaction and the actuator pole make up the rest). With the thesis's 0.12 rad/s
/// that is 0.0375 rad, the thesis's "0.037 rad".
#[test]
fn root_tracking_matches_first_order_closed_form() {
    let mut s = Scenario::default();
    s.actuator.kinetic_friction_limit_root_nm = 100.0;
    s.controller.designs.smith_thesis.outer_gain = 0.0;
    let system = s.closed_loop();
    let wc = analyze_loop(&system, LoopKind::Inner)
        .crossover_rad_s
        .expect("crossover");
    assert!(
        (wc - 0.12).abs() < 0.006,
        "crossover {wc} (thesis 0.12 rad/s)"
    );
    let reference = s.reference();
    let mut opts = s.run_options();
    opts.duration_s = 1800.0;
    let rec = run_ideal(&system, &reference, &opts).record;
    let sim = summarise(&rec, &reference).root_tracking_error_rad;
    let w = reference.omega_rad_s;
    let closed = reference.amplitude_rad * w / (w * w + wc * wc).sqrt();
    assert!((sim / closed - 1.0).abs() < 0.02, "{sim} vs {closed}");
    assert!((closed - 0.037).abs() < 0.002);
}

/// Inner loop (thesis Fig. 3.13): crossover 0.12 rad/s, phase margin about 90 deg, infinite gain
/// margin. Nyquist's count agrees with the eigenvalues for the default outer loop (stable) and for
/// a lag that destabilises a higher mode (pole 0.01, zero 0.05 rad/s).
#[test]
fn margins_agree_with_eigenvalue_stability() {
    let system = Scenario::default().closed_loop();
    let inner = analyze_loop(&system, LoopKind::Inner);
    assert!((inner.phase_margin_deg.expect("pm") - 90.0).abs() < 2.0);
    assert!(inner.gain_margin_infinite);
    assert_eq!(
        inner.nyquist_unstable_poles,
        inner.eigen_unstable_poles as i64
    );
    let outer = analyze_loop(&system, LoopKind::Outer);
    assert_eq!(outer.eigen_unstable_poles, 0);
    assert_eq!(outer.nyquist_unstable_poles, 0);
    let mut bad = Scenario::default();
    bad.controller.designs.smith_thesis.lag_zero_rad_s = 0.05;
    bad.controller.designs.smith_thesis.lag_pole_rad_s = 0.01;
    let unstable = analyze_loop(&bad.closed_loop(), LoopKind::Outer);
    assert!(unstable.eigen_unstable_poles > 0);
    assert_eq!(
        unstable.nyquist_unstable_poles,
        unstable.eigen_unstable_poles as i64
    );
}
