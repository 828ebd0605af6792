//! The root controllers (issue 12) against independent values and the requirements: the
//! recommended design's damping with stiction, over the material damping and tip mass; ERA's modes
//! against the linear loop's eigenvalues; a stuck root's damping against the clamped blade's; the
//! wave speed against the hand calculation; the static twist against a long simulation.

mod common;

use common::{damping_scenario, ideal_report};
use heliotwist::actuator::StictionKind;
use heliotwist::control::designs::ControllerKind;
use heliotwist::experiment::compare::{case, static_tip_per_root_pitch};
use heliotwist::experiment::simulate::{simulate, SensorChoice};
use heliotwist::scenario::{FreeDecayStart, Scenario};

/// The bar: at least 2 % first-mode damping with LuGre stiction (ideal sensor), and with
/// d = 2e-7 and 2e-5 and tip mass 0.2 kg (each design made on its blade); tip mass 0 slackens the
/// tip's membrane, and says so. (The image-sensed run is in docs/validation.md:
/// it takes 30 s.)
#[test]
fn recommended_design_reaches_two_percent_with_stiction() {
    let base = damping_scenario();
    assert_eq!(base.actuator.stiction, StictionKind::Lugre);
    let mut cases = vec![("nominal", base.clone())];
    for d in [2e-7, 2e-5] {
        let mut s = base.clone();
        s.blade.damping_n_m2_s_per_rad = d;
        cases.push(("material damping", s));
    }
    let mut s = base.clone();
    s.blade.tip_mass_kg = 0.2;
    cases.push(("tip mass", s));
    // Without a tip mass the tip element's tension is tiny (its slack limit 0.257 deg/m,
    // tests/truth_plant.rs): the maneuver slackens it a little, which the report says instead of
    // giving figures the ladder no longer holds.
    let mut s = base.clone();
    s.blade.tip_mass_kg = 0.0;
    s.simulation.free_decay_tip_amplitude_deg = 5.0;
    let r = ideal_report(&s);
    let slack = r.membrane_slack.expect("the tip element goes slack");
    assert!(
        r.stable && slack.element == 19 && slack.peak_ratio < 2.0,
        "{slack:?}"
    );
    assert!(r.first_mode_damping_ratio.is_none());
    for (name, s) in cases {
        let r = ideal_report(&s);
        assert!(r.stable, "{name}: {:?}", r.warnings);
        let z = r.first_mode_damping_ratio.expect("identified");
        assert!(z >= 0.02, "{name}: first-mode damping {z}");
    }
}

/// Where the loop is linear (viscous friction, ideal sensor), ERA's first three modes from a
/// tip-twist release agree with the eigenvalues of the linearised loop within 10 % (the issue's
/// tolerance; ERA reads a 6000 s record at 1 s, so its error is far smaller in practice).
#[test]
fn era_agrees_with_eigenvalues_on_a_linear_loop() {
    let s = case(
        &Scenario::default(),
        ControllerKind::WaveAbsorbing,
        StictionKind::Off,
    );
    let r = ideal_report(&s);
    let system = s.closed_loop();
    let mut eig: Vec<(f64, f64)> = system
        .closed_loop_eigenvalues()
        .iter()
        .filter(|z| z.im > 1e-4 && -z.re / z.norm() < 0.5)
        .map(|z| (z.im, -z.re / z.norm()))
        .collect();
    eig.sort_by(|a, b| a.0.total_cmp(&b.0));
    let identified = [
        r.first_mode_damping_ratio,
        r.second_mode_damping_ratio,
        r.third_mode_damping_ratio,
    ];
    // The report's six modes: the first three are the same figures, and all six agree with the
    // eigenvalues (measured 2026-12-17: within 0.9 / 0.8 / 2.2 / 2.7 / 2.8 / 4.5 %).
    assert_eq!(r.mode_damping_ratios.len(), 6);
    assert_eq!(r.mode_damping_ratios[..3], identified);
    for (k, z) in r.mode_damping_ratios.iter().enumerate() {
        let z = z.expect("identified");
        let (_, z_eig) = eig[k];
        assert!(
            (z / z_eig - 1.0).abs() < 0.1,
            "mode {}: ERA {z}, eig {z_eig}",
            k + 1
        );
    }
}

/// A torque-source design with micro-newton-metre gains against the gearhead's friction: the root
/// does not move, so the blade decays as a clamped-root blade, with the material damping alone
/// (the blade module's clamped-root mode, an eigenvalue problem with no actuator in it).
#[test]
fn a_stuck_root_leaves_the_clamped_blade_damping() {
    let s = case(
        &Scenario::default(),
        ControllerKind::GuerrantPdFf,
        StictionKind::Lugre,
    );
    let r = ideal_report(&s);
    let clamped = s.ladder().clamped_root_modes(1).expect("modes")[0].damping_ratio;
    let z = r.first_mode_damping_ratio.expect("identified");
    assert!(
        (z / clamped - 1.0).abs() < 0.1,
        "ERA {z}, clamped {clamped}"
    );
}

/// CONTROL-NOTES's hand calculation for the Table 2.1 blade with a 100 g tip mass: root tension
/// 0.093 N, G = T c^2 / 12, I = rho t c^3 / 12, sqrt(G / I) = 5.7 m/s.
#[test]
fn wave_speed_matches_the_hand_calculation() {
    let s = Scenario::default();
    let b = s.blade_params();
    let tension: f64 = 0.093;
    let g = tension * b.chord_m.powi(2) / 12.0;
    let i = b.density_kg_m3 * b.thickness_m * b.chord_m.powi(3) / 12.0;
    let hand = (g / i).sqrt();
    assert!((b.root_wave_speed_m_s() / hand - 1.0).abs() < 0.01);
    assert!((s.wave_rate_per_s() - hand / 52.63).abs() < 0.002);
}

/// The static tip twist per radian of held root pitch (a linear solve) against the tip at the end
/// of a 12000 s collective run of the inner loop alone, settled to within 1 % by a material damping
/// 1000 times the thesis's.
#[test]
fn static_tip_twist_matches_a_long_run() {
    let mut s = Scenario::default();
    s.controller.designs.smith_thesis.outer_gain = 0.0;
    s.maneuver.kind = heliotwist::control::ManeuverKind::Collective;
    s.blade.damping_n_m2_s_per_rad = 2e-3;
    s.simulation.duration_s = 12_000.0;
    s.simulation.free_decay_duration_s = 100.0;
    s.simulation.free_decay_start = FreeDecayStart::TipTwist;
    s.validate().expect("valid scenario");
    let run = simulate(&s, SensorChoice::Ideal, None, &mut |_| {}).expect("runs");
    let rec = &run.records.maneuver;
    let tip = *rec.theta_tip_rad.last().expect("recorded");
    let root = *rec.theta_1_rad.last().expect("recorded");
    let ratio = static_tip_per_root_pitch(&s.ladder());
    assert!(
        (tip / root / ratio - 1.0).abs() < 0.01,
        "{} vs {ratio}",
        tip / root
    );
}

/// The LQG design stabilises every mode of the nominal loop it was designed on.
#[test]
fn lqg_stabilises_its_design_model() {
    let mut s = Scenario::default();
    s.controller.kind = ControllerKind::Lqg;
    s.validate().expect("valid scenario");
    let e = s.closed_loop().closed_loop_eigenvalues();
    assert!(e.iter().all(|z| z.re < 0.0), "{e:?}");
}
