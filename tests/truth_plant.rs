//! The truth plant `[plant]` apart from the design model `[blade]` (issue 32), against values the
//! project did not make: the large-amplitude pendulum's period (a complete elliptic integral), a
//! truth plant equal to the design model against no `[plant]` at all, the design left alone by
//! `[plant]`, a finer truth's eigenvalues against a ladder built by hand, the encoder's counts.

mod common;

use common::damping_scenario;
use heliotwist::actuator::FrictionModel;
use heliotwist::control::law::{OuterLaw, RootLaw};
use heliotwist::control::{ManeuverKind, Reference};
use heliotwist::experiment::simulate::{simulate, SensorChoice};
use heliotwist::scenario::Scenario;
use heliotwist::sim::{run_ideal, PropellerMoment, RunOptions};
use nalgebra::DVector;

/// A blade held by nothing (no motor gain, no friction, no reflected inertia), every rung at
/// `theta0_rad`: a uniform twist strains no membrane, so each rung is the pendulum
/// `theta'' = -Omega^2 sin(theta) cos(theta)`; with `phi = 2 theta` that is `phi'' = -Omega^2
/// sin(phi)`, of period `4 K(sin(theta0)) / Omega` (K the complete elliptic integral of the first
/// kind). Returns the simulated period over the linear one, `2 pi / Omega`.
fn free_pendulum_period_ratio(theta0_rad: f64, propeller: PropellerMoment) -> f64 {
    let mut s = Scenario::default();
    s.plant.propeller_moment = propeller;
    s.blade.damping_n_m2_s_per_rad = 0.0;
    let mut system = s.closed_loop_with_law(RootLaw::Position {
        inner_gain_a_per_rad: 0.0,
        outer: OuterLaw::off(),
    });
    system.actuator.reflected_inertia_kg_m2 = 0.0;
    system.actuator.root_viscous_nm_s_per_rad = 0.0;
    system.actuator.friction = FrictionModel::SaturatedViscous { limit_nm: 1e9 };
    let n = system.rungs();
    let mut x0 = DVector::zeros(system.states());
    for i in 0..n {
        x0[i] = theta0_rad;
    }
    let spin = system.ladder.params.spin_rate_rad_s;
    let period_lin = 2.0 * std::f64::consts::PI / spin;
    let opts = RunOptions {
        duration_s: 2.2 * period_lin,
        step_s: 0.5,
        delay_s: 0.0,
    };
    let hold = Reference::per_rev(ManeuverKind::Collective, 0.0, 0.5, 0.0, 1.0, spin);
    let out = heliotwist::sim::run(
        &system,
        &hold,
        &mut heliotwist::sensing::IdealSensor::default(),
        &opts,
        Some(&x0),
        &mut |_| {},
    );
    // Downward zero crossings of the tip's pitch, interpolated: one period apart.
    let (t, th) = (&out.record.t_s, &out.record.theta_tip_rad);
    let crossings: Vec<f64> = (1..t.len())
        .filter(|&k| th[k - 1] > 0.0 && th[k] <= 0.0)
        .map(|k| t[k - 1] + (t[k] - t[k - 1]) * th[k - 1] / (th[k - 1] - th[k]))
        .collect();
    assert!(crossings.len() >= 2, "{crossings:?}");
    (crossings[1] - crossings[0]) / period_lin
}

/// The complete elliptic integral of the first kind K(k), by the arithmetic-geometric mean
/// (K = pi / (2 AGM(1, sqrt(1 - k^2)))).
fn elliptic_k(k: f64) -> f64 {
    let (mut a, mut b) = (1.0_f64, (1.0 - k * k).sqrt());
    for _ in 0..30 {
        (a, b) = (0.5 * (a + b), (a * b).sqrt());
    }
    std::f64::consts::PI / (2.0 * a)
}

/// At 45 deg the exact moment lengthens the period by 4 K(sin 45 deg) / (2 pi) = 1.18034; the
/// linear moment keeps it at 1. Tolerance 2e-3: the crossings are interpolated on a 0.5 s step of
/// a 180 s period (and the kick's splitting error is second order in the step).
#[test]
fn the_exact_propeller_moment_is_the_pendulum() {
    let theta0 = std::f64::consts::FRAC_PI_4;
    let expected = 4.0 * elliptic_k(theta0.sin()) / (2.0 * std::f64::consts::PI);
    assert!((expected - 1.18034).abs() < 1e-4, "{expected}");
    let nonlinear = free_pendulum_period_ratio(theta0, PropellerMoment::Nonlinear);
    assert!(
        (nonlinear / expected - 1.0).abs() < 2e-3,
        "{nonlinear} vs {expected}"
    );
    let linear = free_pendulum_period_ratio(theta0, PropellerMoment::Linear);
    assert!((linear - 1.0).abs() < 2e-3, "{linear}");
    // At 2 deg the two agree (the period's excess is theta0^2 / 4 ~ 3e-4 of the crossing's 2e-3).
    let small = free_pendulum_period_ratio(2f64.to_radians(), PropellerMoment::Nonlinear);
    assert!((small - 1.0).abs() < 2e-3, "{small}");
}

/// A `[plant]` that states `[blade]`'s own values is the design model: the report's figures are
/// those of no `[plant]`, bit for bit (thesis scenario, ideal sensor, a shortened run).
#[test]
fn a_truth_plant_equal_to_the_model_changes_nothing() {
    let mut base = Scenario::default();
    base.simulation.duration_s = 1500.0;
    base.simulation.free_decay_duration_s = 3000.0;
    let mut same = base.clone();
    same.plant.elements = Some(base.blade.elements);
    same.plant.spin_rate_rpm = Some(base.blade.spin_rate_rpm);
    same.plant.tip_mass_kg = Some(base.blade.tip_mass_kg);
    same.plant.damping_n_m2_s_per_rad = Some(base.blade.damping_n_m2_s_per_rad);
    let a = simulate(&base, SensorChoice::Ideal, None, &mut |_| {})
        .expect("runs")
        .report;
    let b = simulate(&same, SensorChoice::Ideal, None, &mut |_| {})
        .expect("runs")
        .report;
    assert!(a.truth_plant.is_none() && b.truth_plant.is_some());
    assert_eq!(a.summary, b.summary);
    assert_eq!(a.first_mode_damping_ratio, b.first_mode_damping_ratio);
    assert_eq!(a.mode_damping_ratios, b.mode_damping_ratios);
    assert_eq!(a.membrane, b.membrane);
}

/// The design is made on `[blade]` whatever `[plant]` says: the frame law of
/// `scenarios/damping.toml` is the same matrices with a 95-element truth; the loop it closes is
/// the truth's (stations moved to the truth's rungs at the same spans: 6 -> 26, 12 -> 56).
#[test]
fn the_design_reads_the_blade_and_the_loop_the_plant() {
    let s = damping_scenario();
    let mut t = s.clone();
    t.plant.elements = Some(95);
    t.validate().expect("valid");
    assert_eq!(s.root_law(), t.root_law());
    let truth = t.closed_loop();
    assert_eq!(truth.rungs(), 96);
    assert_eq!(truth.station_index, 25);
    // Rungs 4, 8, 12, 16 of 19 elements are rungs 16, 36, 56, 76 of 95 (0-based 15 ...).
    assert_eq!(s.sensing.extra_station_rungs, vec![4, 8, 12, 16]);
    assert_eq!(truth.extra_station_indices, vec![15, 35, 55, 75]);
    let spans = &truth.ladder.rung_span_m;
    assert!((spans[25] - s.station_m()).abs() < 1e-9);
}

/// The sampled loop of `s`'s frozen law on a 95-element truth, two ways: through `[plant]`, and
/// closed by hand on a 95-element ladder built here from `[blade]` (LadderModel, not the
/// scenario's `[plant]`), the stations at the same spans. Returns both spectral radii.
fn on_95_elements(s: &Scenario) -> (f64, f64) {
    let mut t = s.clone();
    t.plant.elements = Some(95);
    let from_plant = t.closed_loop().sampled_loop().expect("a frame law");
    let mut by_hand = s.closed_loop_with_law(s.root_law());
    let mut fine = s.blade_params();
    fine.elements = 95;
    by_hand.ladder = heliotwist::blade::LadderModel::new(&fine);
    by_hand.station_index = 25;
    by_hand.extra_station_indices = s
        .sensing
        .extra_station_rungs
        .iter()
        .map(|r| (r - 1) * 5)
        .collect();
    let hand = by_hand.sampled_loop().expect("a frame law");
    (from_plant.spectral_radius(), hand.spectral_radius())
}

/// A finer truth is the hand-built loop (spectral radii equal to 1e-9). The frame law as it was
/// (no roll-off, rungs 6 and 12, energy weight 5e4) is unstable on it (issue 32's table: 1.0739;
/// python-control's own ZOH in scripts/check_frame_eigenvalues.py finds 1.073921); the
/// recommended design, rolled off, holds (0.99984 here and in python-control). The threshold
/// 1 - 1e-6: a stable loop's slowest pole is the bias walk and the root's (|z| ~ 0.9998).
#[test]
fn the_recommended_law_holds_on_a_finer_truth_where_the_plain_one_does_not() {
    let recommended = damping_scenario();
    let mut plain = recommended.clone();
    plain.controller.designs.frame_lqg.rolloff_order = 0;
    plain.controller.designs.frame_lqg.energy_weight_per_j = 5e4;
    plain.sensing.extra_station_rungs = vec![12];
    let (a, b) = on_95_elements(&plain);
    assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    assert!(
        (a - 1.073921).abs() < 1e-5,
        "the plain law on 95 elements: {a}"
    );
    let (a, b) = on_95_elements(&recommended);
    assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    assert!(a < 1.0 - 1e-6, "the recommended law on 95 elements: {a}");
}

/// The encoder reads whole counts below the angle; with 2^14 counts on a 531:1 gear one count is
/// 2 pi / (16384 x 531) = 7.22e-7 rad at the root, and the thesis loop's figures move by less
/// than that count's share of the motion (the held-pitch error within 1e-3 of its own).
#[test]
fn the_encoder_counts_and_barely_moves_the_thesis_loop() {
    let mut s = Scenario::default();
    s.simulation.duration_s = 1500.0;
    let exact = run_ideal(&s.closed_loop(), &s.reference(), &s.run_options());
    s.plant.encoder_counts_per_rev = 1 << 14;
    s.validate().expect("valid");
    let system = s.closed_loop();
    let enc = system.effects.encoder.expect("an encoder");
    assert!(
        (enc.root_quantum_rad - 7.2225e-7).abs() < 1e-10,
        "{}",
        enc.root_quantum_rad
    );
    assert_eq!(
        enc.read(2.5 * enc.root_quantum_rad),
        2.0 * enc.root_quantum_rad
    );
    assert_eq!(enc.read(-0.5 * enc.root_quantum_rad), -enc.root_quantum_rad);
    let counted = run_ideal(&system, &s.reference(), &s.run_options());
    let last = |r: &heliotwist::sim::RunOutput| *r.record.theta_tip_rad.last().expect("a record");
    assert!(counted.diverged_at_s.is_none());
    assert!(
        (last(&counted) - last(&exact)).abs() < 1e-3 * last(&exact).abs().max(1e-3),
        "{} vs {}",
        last(&counted),
        last(&exact)
    );
    // A coarse encoder (64 counts: 1.8e-4 rad at the root) is seen.
    s.plant.encoder_counts_per_rev = 64;
    let coarse = run_ideal(&s.closed_loop(), &s.reference(), &s.run_options());
    assert_ne!(last(&coarse), last(&exact));
}

/// `[plant]`'s values are checked, each named; an unknown key is refused.
#[test]
fn bad_plant_values_name_their_key() {
    for (text, key) in [
        ("[plant]\nelements = 1\n", "plant.elements"),
        ("[plant]\nspin_rate_rpm = -0.3\n", "plant.spin_rate_rpm"),
        ("[plant]\ntip_mass_kg = -0.1\n", "plant.tip_mass_kg"),
        ("[plant]\nloss_factor = 2.0\n", "plant.loss_factor"),
        (
            "[plant]\nencoder_counts_per_rev = 2\n",
            "plant.encoder_counts_per_rev",
        ),
        (
            "[plant]\ndamping = \"structural\"\nelements = 2000\n",
            "plant.elements",
        ),
        ("[blade]\nmodulus_gpa = 0.0\n", "blade.modulus_gpa"),
    ] {
        let err = Scenario::from_toml_str(text).expect_err(text).to_string();
        assert!(err.contains(key), "{text}: {err}");
    }
    let err = Scenario::from_toml_str("[plant]\nelement = 95\n")
        .expect_err("unknown key")
        .to_string();
    assert!(err.contains("element"), "{err}");
}

/// Without a tip mass the tension at the tip is what the last element's own film carries:
/// F = Omega^2 rho h c (R^2 - (a^2 + a b + b^2) / 3) / 2 over the element from a = 18 R / 19 to
/// b = R, 3.544e-3 N, so its slack limit is sqrt(24 F / (E h c)) / c = 4.49e-3 rad/m = 0.2573 deg/m
/// (worked by hand from the module's closed form). The thesis loop's free decay from a 10 deg
/// tip twist passes it at once: the report says where and when, and gives no damping figure.
#[test]
fn a_slack_membrane_is_reported_and_withholds_the_figures() {
    let mut s = Scenario::default();
    s.blade.tip_mass_kg = 0.0;
    s.simulation.duration_s = 600.0;
    s.simulation.free_decay_duration_s = 1200.0;
    s.simulation.free_decay_start = heliotwist::scenario::FreeDecayStart::TipTwist;
    let r = simulate(&s, SensorChoice::Ideal, None, &mut |_| {})
        .expect("runs")
        .report;
    let slack = r.membrane_slack.expect("the tip element goes slack");
    assert_eq!(slack.element, 19);
    assert_eq!(slack.first_slack_s, Some(0.0));
    assert!(
        (slack.limit_deg_per_m - 0.2573).abs() < 5e-4,
        "{}",
        slack.limit_deg_per_m
    );
    assert!(
        r.first_mode_damping_ratio.is_none() && r.mode_damping_ratios.iter().all(Option::is_none)
    );
    assert!(
        r.warnings.iter().any(|w| w.starts_with("membrane_slack")),
        "{:?}",
        r.warnings
    );
    // The same blade from a 5 deg twist (0.225 deg/m at the tip) stays taut and is reported.
    s.simulation.free_decay_tip_amplitude_deg = 5.0;
    let r = simulate(&s, SensorChoice::Ideal, None, &mut |_| {})
        .expect("runs")
        .report;
    assert!(r.membrane_slack.is_none(), "{:?}", r.membrane_slack);
    assert!(r.membrane_free_decay.peak_ratio < 1.0 && r.membrane_free_decay.peak_ratio > 0.5);
}

/// The verdict reads the latency the run had: the plain frame law (no roll-off, rungs 6 and 12,
/// energy weight 5e4) designed for 1 s and run with 2 s has no unstable eigenvalue at its design
/// latency but 14 at the true one, and the time domain agrees (the free decay grows, the run is
/// not stable). The recommended design, rolled off, holds at 2 s (and its eigenvalues say so).
#[test]
fn the_eigenvalues_are_read_at_the_true_latency() {
    let mut plain = damping_scenario();
    let f = &mut plain.controller.designs.frame_lqg;
    f.rolloff_order = 0;
    f.energy_weight_per_j = 5e4;
    f.model_delay_s = Some(1.0);
    plain.sensing.extra_station_rungs = vec![12];
    plain.sensing.delay_s = 2.0;
    let system = plain.closed_loop();
    let unstable = |d: Option<f64>| {
        system
            .closed_loop_eigenvalues_at(d)
            .iter()
            .filter(|z| z.re > 0.0)
            .count()
    };
    assert_eq!(unstable(None), 0);
    assert!(unstable(Some(2.0)) > 0);
    let r = simulate(&plain, SensorChoice::Ideal, None, &mut |_| {})
        .expect("runs")
        .report;
    assert!(!r.stable && r.unstable_eigen_modes == unstable(Some(2.0)));
    assert!(
        r.warnings.iter().any(|w| w.contains("free decay grows")),
        "{:?}",
        r.warnings
    );
    let mut recommended = damping_scenario();
    recommended.controller.designs.frame_lqg.model_delay_s = Some(1.0);
    recommended.sensing.delay_s = 2.0;
    let r = simulate(&recommended, SensorChoice::Ideal, None, &mut |_| {})
        .expect("runs")
        .report;
    assert!(r.stable && r.unstable_eigen_modes == 0, "{:?}", r.warnings);
}

/// The loop cut at the command closes back into the sampled loop: `A_open + b c'` is the
/// sampled loop's transition to round-off, so the margins read the loop the eigenvalues read.
/// (Their values against python-control's `disk_margins` on its own cut of its own loop:
/// scripts/check_frame_eigenvalues.py, docs/validation/control.md.)
#[test]
fn the_command_loop_closes_into_the_sampled_loop() {
    let mut s = damping_scenario();
    s.plant.elements = Some(38);
    let sampled = s.closed_loop().sampled_loop().expect("a frame law");
    let c = &sampled.command;
    let closed = &c.a + &c.b * c.c.transpose();
    let gap = (&closed - &sampled.a).amax();
    assert!(gap < 1e-12 * sampled.a.amax(), "{gap}");
    let m = c.margins();
    assert!(m.disk_margin > 0.0 && m.disk_margin < 2.0, "{m:?}");
    assert!(
        m.phase_margin_deg.is_some() && m.gain_margin_db.is_some(),
        "{m:?}"
    );
}

/// ERA's modes matched to the loop's eigenvalues in the report: on the thesis loop (linear:
/// viscous friction, the ideal sensor at every step), released from a tip twist, each of the
/// first three identified modes lies within 1 % of its frequency from an eigenvalue (ERA reads
/// a 3000 s record of lightly damped modes exactly; the tolerance for ERA is 10 %).
#[test]
fn identified_modes_are_matched_to_eigenvalues() {
    let mut s = Scenario::default();
    s.simulation.duration_s = 600.0;
    s.simulation.free_decay_duration_s = 3000.0;
    s.simulation.free_decay_start = heliotwist::scenario::FreeDecayStart::TipTwist;
    let r = simulate(&s, SensorChoice::Ideal, None, &mut |_| {})
        .expect("runs")
        .report;
    assert!(r.mode_matches.len() >= 3, "{:?}", r.mode_matches);
    let mut by_strength = r.identified_modes.clone();
    by_strength.sort_by(|a, b| b.relative_amplitude.total_cmp(&a.relative_amplitude));
    for mode in by_strength.iter().take(3) {
        let m = r
            .mode_matches
            .iter()
            .find(|m| m.era_freq_rad_s == mode.freq_rad_s)
            .expect("matched");
        assert!(m.distance_rad_s < 0.01 * m.era_freq_rad_s, "{m:?}");
    }
}
