//! The frame design linearised about a held collective (`[controller.frame-lqg] linearised_about
//! = "held-collective"`, issue 32), against what the design code did not make: its rest state
//! against the simulator's own static shape of the exact propeller moment (a fixed-point solve on
//! the clamped ladder, not Newton on the inner-loop plant), its tangent against a central
//! difference of `blade::membrane`'s exact moment, the zero-collective law against the plain one
//! bit for bit, and the design's tracking and settling on the nonlinear truth at 35 deg.

mod common;

use common::damping_scenario;
use heliotwist::blade::membrane::propeller_moment_nm;
use heliotwist::control::designs::frame_lqg::LinearisedAbout;
use heliotwist::scenario::Scenario;
use heliotwist::sim::PropellerMoment;

/// `scenarios/damping.toml` (19 elements, the design's own blade as the truth) with the exact
/// propeller moment and a half-p of 15 deg about a held collective of `collective_deg`, its frame
/// law linearised about `about`; a 3 deg tip release for the free decay (10 deg slackens the outer
/// membrane at 35 deg), 3000 s runs.
fn at_collective(collective_deg: f64, about: LinearisedAbout) -> Scenario {
    let mut s = damping_scenario();
    s.maneuver.collective_deg = collective_deg;
    s.plant.propeller_moment = PropellerMoment::Nonlinear;
    s.controller.designs.frame_lqg.linearised_about = about;
    s.simulation.free_decay_tip_amplitude_deg = 3.0;
    s.simulation.duration_s = 3000.0;
    s.simulation.free_decay_duration_s = 3000.0;
    s.validate().expect("valid scenario");
    s
}

/// The design's rest under a held 35 deg (Newton on the inner-loop plant with the exact moment)
/// is the simulator's static shape for the same root pitch (`ClosedLoop::held_root_shape`: a
/// fixed-point iteration on the clamped ladder's stiffness) to 1e-10 rad, with every rate zero;
/// the linear ladder's shape is 0.5 deg and more off at the tip, so the check tells them apart.
#[test]
fn the_rest_is_the_simulators_static_shape() {
    let s = at_collective(35.0, LinearisedAbout::HeldCollective);
    let inner = s.inner_loop_plant(30.0);
    let spin = s.ladder().params.spin_rate_rad_s;
    let theta_ref = 35f64.to_radians();
    let x = inner
        .held_pitch_equilibrium(spin, theta_ref)
        .expect("a rest exists at 35 deg");
    let n = inner.rungs();
    let shape = s.closed_loop().held_root_shape(x[0]);
    for i in 1..n {
        assert!(
            (x[i] - shape[i]).abs() < 1e-10,
            "rung {i}: {} vs {}",
            x[i],
            shape[i]
        );
        assert!(x[n + i].abs() < 1e-12, "rung {i}'s rate {}", x[n + i]);
    }
    // The root sits within a milliradian of the command (the inner loop's 30 A/rad holds it).
    assert!((x[0] - theta_ref).abs() < 1e-3, "root {}", x[0]);
    let linear = -inner
        .a
        .clone()
        .lu()
        .solve(&(&inner.b * theta_ref))
        .expect("regular");
    let tip_gap_deg = (x[n - 1] - linear[n - 1]).abs().to_degrees();
    assert!(
        tip_gap_deg > 0.5,
        "exact and linear tips {tip_gap_deg} deg apart"
    );
}

/// The tangent's state matrix is the linear plant's with each rung's `J Omega^2` replaced by the
/// slope of the exact moment at its rest pitch (`-dM/dtheta`, a central difference of
/// `propeller_moment_nm` with a 1e-6 rad step: truncation 1e-12 relative, round-off 1e-10), on the
/// rate rows over the loop's inertia (the root's with the armature); every other entry unchanged.
#[test]
fn the_tangent_is_the_exact_moments_slope() {
    let s = at_collective(35.0, LinearisedAbout::HeldCollective);
    let inner = s.inner_loop_plant(30.0);
    let spin = s.ladder().params.spin_rate_rad_s;
    let x = inner
        .held_pitch_equilibrium(spin, 35f64.to_radians())
        .expect("rest");
    let tangent = inner.tangent_about(spin, &x);
    let n = inner.rungs();
    let mut changed = 0;
    for r in 0..2 * n {
        for c in 0..2 * n {
            let (lin, tan) = (inner.a[(r, c)], tangent.a[(r, c)]);
            if r >= n && c == r - n {
                let i = c;
                let j = inner.rung_inertia_kg_m2[i];
                let loop_j = if i == 0 { inner.root_inertia_kg_m2 } else { j };
                let h = 1e-6;
                let slope = (propeller_moment_nm(j, spin, x[i] + h)
                    - propeller_moment_nm(j, spin, x[i] - h))
                    / (2.0 * h);
                let expected = lin + (j * spin * spin + slope) / loop_j;
                assert!(
                    (tan - expected).abs() <= 1e-8 * expected.abs().max(lin.abs()),
                    "rung {i}: {tan} vs {expected}"
                );
                changed += (tan != lin) as usize;
            } else {
                assert_eq!(tan, lin, "entry ({r}, {c})");
            }
        }
    }
    assert_eq!(changed, n, "every rung's stiffness changes at 35 deg");
}

/// With no held collective there is nothing to linearise about: the law is the plain one, bit
/// for bit (so `linearised_about` changes no figure of a scenario without a collective).
#[test]
fn no_collective_gives_the_plain_law() {
    let mut s = damping_scenario();
    s.controller.designs.frame_lqg.linearised_about = LinearisedAbout::ZeroPitch;
    let plain = s.root_law();
    s.controller.designs.frame_lqg.linearised_about = LinearisedAbout::HeldCollective;
    assert_eq!(s.root_law(), plain);
}

/// On the nonlinear truth at 35 deg the law linearised there tracks the half-p within the
/// thesis's 0.034 rad and the free decay settles within 1.5 rev at every rung (the issue's
/// goals); the law made about zero pitch, which takes the blade's rest for the linear one and
/// its propeller stiffness for 2.9 times the tangent's, does neither (measured on the CLI's
/// 6000 s runs: 0.042 rad, 13.7 rev; made about the collective: 0.015 rad, 0.74 rev).
#[test]
fn the_held_collective_law_tracks_and_settles_on_the_exact_moment() {
    let held = common::ideal_report(&at_collective(35.0, LinearisedAbout::HeldCollective));
    assert!(held.stable, "{:?}", held.warnings);
    assert!(
        held.summary.root_tracking_error_rad <= 0.034,
        "tracking {}",
        held.summary.root_tracking_error_rad
    );
    let settled = held.free_decay_settling_all_rungs_revs.expect("settles");
    assert!(settled <= 1.5, "settled in {settled} rev");
    let zero = common::ideal_report(&at_collective(35.0, LinearisedAbout::ZeroPitch));
    assert!(zero.stable, "{:?}", zero.warnings);
    assert!(
        zero.summary.root_tracking_error_rad > 0.034
            || zero
                .free_decay_settling_all_rungs_revs
                .is_none_or(|r| r > 1.5),
        "the plain law meets both: {} rad, {:?} rev",
        zero.summary.root_tracking_error_rad,
        zero.free_decay_settling_all_rungs_revs
    );
}
