//! The blade hanging in 1 g (`[blade] tension = "gravity"`) against values the ladder did not make:
//! the zeros of J0 (the hanging chain's closed form), the Bessel frequency equation of a ribbon with
//! a tip weight, the thesis's ground test (0.53 Hz by FEM, 0.534 Hz identified), and the spinning
//! blade's own tip mass.

use std::path::Path;
use std::process::Command;

use heliotwist::blade::hanging::HangingRibbon;
use heliotwist::blade::report::{flap_twin, ModesReport};
use heliotwist::blade::{BladeParams, LadderModel, PointMass, Tension};
use heliotwist::scenario::Scenario;

const G: f64 = 9.80665;

/// The thesis's Mylar blade's size (34.75 in x 1 in) with a 12.7 um film: a ribbon hanging in 1 g.
fn hanging(elements: usize, tip_weight: Option<(f64, f64)>) -> BladeParams {
    BladeParams {
        elements,
        spin_rate_rad_s: 0.0,
        span_m: 0.88265,
        chord_m: 0.0254,
        tip_mass_kg: 0.0,
        thickness_m: 12.7e-6,
        density_kg_m3: 1390.0,
        damping_n_m2_s_per_rad: 0.0,
        tension: Tension::Gravity { g_m_s2: G },
        point_masses: tip_weight
            .map(|(mass_kg, gyration_radius_m)| PointMass {
                span_m: 0.88265,
                mass_kg,
                gyration_radius_m,
            })
            .into_iter()
            .collect(),
    }
}

fn clamped_hz(p: &BladeParams, count: usize) -> Vec<f64> {
    LadderModel::new(p)
        .clamped_root_modes(count)
        .expect("modes")
        .iter()
        .map(|m| m.freq_hz)
        .collect()
}

/// Without a tip weight the ribbon is a hanging chain in twist: `w_n = (j_0,n / 2) sqrt(g / R)`
/// with j_0,n the zeros of J0 (Abramowitz and Stegun Table 9.5). Issue 33's goal: within 0.5 % at
/// 100+ elements. The ladder's error falls as 1/N^2 (checked at 400), so 0.5 % is not luck.
#[test]
fn a_bare_ribbon_hangs_as_a_chain() {
    let zeros = [
        2.404_825_557_695_773,
        5.520_078_110_286_311,
        8.653_727_912_911_013,
    ];
    let r = 0.88265;
    let exact: Vec<f64> = zeros
        .iter()
        .map(|j| j / 2.0 * (G / r).sqrt() / (2.0 * std::f64::consts::PI))
        .collect();
    for (n, tol) in [(100, 5e-3), (400, 5e-4)] {
        let got = clamped_hz(&hanging(n, None), 3);
        for (k, (f, e)) in got.iter().zip(&exact).enumerate() {
            assert!(
                (f / e - 1.0).abs() < tol,
                "N = {n}, mode {}: {f} Hz vs {e} Hz",
                k + 1
            );
        }
    }
}

/// With a tip weight (5 g on the edges, r = c / 2; and on the axis, r = 0) against the Bessel
/// frequency equation ([`HangingRibbon`], its functions checked against tables in its unit tests):
/// the first three modes within 0.5 % at 100 elements.
#[test]
fn a_ribbon_with_a_tip_weight_meets_the_bessel_equation() {
    for radius in [0.0127, 0.0] {
        let p = hanging(100, Some((5e-3, radius)));
        let ribbon = HangingRibbon {
            span_m: p.span_m,
            chord_m: p.chord_m,
            line_density_kg_m: p.line_density_kg_m(),
            tip_mass_kg: 5e-3,
            tip_inertia_kg_m2: 5e-3 * radius * radius,
            g_m_s2: G,
        };
        let exact: Vec<f64> = ribbon
            .twist_omegas_rad_s(3)
            .iter()
            .map(|w| w / (2.0 * std::f64::consts::PI))
            .collect();
        assert_eq!(exact.len(), 3);
        let got = clamped_hz(&p, 3);
        for (k, (f, e)) in got.iter().zip(&exact).enumerate() {
            assert!(
                (f / e - 1.0).abs() < 5e-3,
                "r = {radius}, mode {}: {f} Hz vs {e} Hz",
                k + 1
            );
        }
        // The report lists the same closed form beside the ladder.
        let report = ModesReport::compute(&LadderModel::new(&p), 3).expect("modes");
        assert_eq!(report.hanging_closed_form_hz, exact);
    }
}

/// A heavy tip weight with the film's radius of gyration is a pendulum in flap and in twist alike:
/// the flap twin's first mode tends to `sqrt(g / L) / 2 pi` as the film's mass becomes negligible
/// (a 1 kg weight on 0.4 g of film: within 0.1 %).
#[test]
fn a_heavy_tip_weight_is_a_pendulum() {
    let p = hanging(100, Some((1.0, 0.0127)));
    let flap = flap_twin(&LadderModel::new(&p))
        .clamped_root_modes(1)
        .expect("modes")[0]
        .freq_hz;
    let pendulum = (G / p.span_m).sqrt() / (2.0 * std::f64::consts::PI);
    assert!((flap / pendulum - 1.0).abs() < 1e-3, "{flap} vs {pendulum}");
}

/// A point mass on the axis at the tip of a spinning blade is the tip mass: the same stiffness and
/// inertia to round-off (the two laws of tension were written separately).
#[test]
fn a_point_mass_at_the_tip_is_the_tip_mass() {
    let thesis = BladeParams::thesis();
    let as_point = BladeParams {
        tip_mass_kg: 0.0,
        point_masses: vec![PointMass {
            span_m: thesis.span_m,
            mass_kg: thesis.tip_mass_kg,
            gyration_radius_m: 0.0,
        }],
        ..thesis.clone()
    };
    let (a, b) = (LadderModel::new(&thesis), LadderModel::new(&as_point));
    for (x, y) in a
        .cent_stiffness_nm_per_rad
        .iter()
        .zip(&b.cent_stiffness_nm_per_rad)
    {
        assert!((x - y).abs() <= 1e-12 * x.abs(), "{x} vs {y}");
    }
    assert_eq!(a.rung_inertia_kg_m2, b.rung_inertia_kg_m2);
}

/// The lab scenario (scenarios/lab-hanging-blade.toml, the thesis's Mylar blade): its flap mode
/// against the thesis's 0.534 Hz identified (Table 2.4's text) within 5 %, with no value fitted to
/// it; its first twist mode is the weights' own (they sit on the edges): below the flap.
#[test]
fn the_lab_blade_flaps_at_the_thesis_frequency() {
    let s = Scenario::load(Path::new("scenarios/lab-hanging-blade.toml")).expect("loads");
    let model = s.ladder();
    let report = ModesReport::compute(&model, 2).expect("modes");
    let flap = report.hanging_first_flap_hz.expect("hanging");
    assert!((flap / 0.534 - 1.0).abs() < 0.05, "flap {flap} Hz");
    let twist = report.clamped_root_modes[0].freq_hz;
    assert!(twist < 0.8 * flap, "twist {twist} Hz, flap {flap} Hz");
    assert!(report.clamped_root_modes[0].freq_per_rev.is_none());
    // Its damping is a fit to the thesis's 0.005 %: said in the file, and held here.
    let zeta = report.clamped_root_modes[0].damping_ratio;
    assert!((zeta / 5e-5 - 1.0).abs() < 0.01, "{zeta}");
}

/// Bad input names its key: a hanging blade that spins, a point mass off the blade, and a command
/// that needs the spinning blade.
#[test]
fn hanging_blade_input_is_checked() {
    let base = std::fs::read_to_string("scenarios/lab-hanging-blade.toml").expect("reads");
    let spinning = base.replace("spin_rate_rpm = 0 ", "spin_rate_rpm = 0.5 ");
    let e = Scenario::from_toml_str(&spinning).expect_err("spins");
    assert!(e.to_string().contains("blade.spin_rate_rpm"), "{e}");
    let off = base.replace("span_m = 0.87265", "span_m = 0.9");
    let e = Scenario::from_toml_str(&off).expect_err("off the blade");
    assert!(
        e.to_string().contains("blade.point_masses[4].span_m"),
        "{e}"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_heliotwist"))
        .args(["--config", "scenarios/lab-hanging-blade.toml", "simulate"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("blade.tension"), "{err}");
    let out = Command::new(env!("CARGO_BIN_EXE_heliotwist"))
        .args([
            "--config",
            "scenarios/lab-hanging-blade.toml",
            "modes",
            "--json",
        ])
        .output()
        .expect("runs");
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert!(v["clamped_root_modes"][0]["freq_per_rev"].is_null());
    assert!(v["spin_period_s"].is_null());
}
