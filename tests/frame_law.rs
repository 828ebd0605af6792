//! The outer loop designed at the camera's frames (`frame-lqg`, issue 24) against independent
//! values: the discrete regulator against the continuous LQR it tends to as the frame shortens;
//! the filter's prediction through a lost frame against a Runge-Kutta integration of the
//! continuous plant; the innovation gate on an injected error and a clean frame; the simulation
//! against the sampled loop's own transition matrix; the goals with latency and loss.

mod common;

use common::{damping_scenario, ideal_report};
use heliotwist::control::discrete::{
    self, DiscreteFilter, DiscreteWeights, Reading, MAX_CONSECUTIVE_GATED,
};
use heliotwist::control::lqg;
use heliotwist::control::plant::InnerLoopPlant;
use heliotwist::control::{ManeuverKind, Reference};
use heliotwist::scenario::Scenario;
use heliotwist::sim::{run, RunOptions};
use nalgebra::{DMatrix, DVector};

/// The frame law without a command roll-off, reading rungs 6 and 12 at the weights it had before
/// the truth plant (energy 5e4): the discrete design's mechanics, which the roll-off's states
/// would only blur (its own checks are the sampled-loop test below and tests/truth_plant.rs).
fn plain_frame_scenario() -> Scenario {
    let mut s = damping_scenario();
    let f = &mut s.controller.designs.frame_lqg;
    f.rolloff_order = 0;
    f.energy_weight_per_j = 5e4;
    s.sensing.extra_station_rungs = vec![12];
    s
}

fn plant() -> InnerLoopPlant {
    let s = plain_frame_scenario();
    s.inner_loop_plant(s.controller.designs.frame_lqg.inner_gain_a_per_rad)
}

fn weights(period_s: f64, delay_s: f64) -> DiscreteWeights {
    let s = plain_frame_scenario();
    DiscreteWeights {
        period_s,
        delay_s,
        ..s.frame_weights()
    }
}

/// The differential twist at 0-based rung `i` as a row on the plant's state.
fn station_row(p: &InnerLoopPlant, i: usize) -> DVector<f64> {
    let mut c = DVector::zeros(p.a.nrows());
    c[i] += 1.0;
    c[0] -= 1.0;
    c
}

fn hold() -> Reference {
    Reference::per_rev(ManeuverKind::Collective, 0.0, 0.0, 0.0, 0.5, 0.0349)
}

/// The discrete LQR of `sum (x'Q x + u^2) T` tends to the continuous LQR `R^-1 B' P` (the
/// sign-function CARE of `control::lqg`, another algorithm) as T shrinks, at first order in T
/// once T is short against the inner loop's fast pole (a few ms at k_i = 30 A/rad; at a 1 s frame
/// the two designs are different laws, as they should be): within 5 % at T = 0.1 ms, and a tenth
/// of the error at T = 1 ms (ratio 7 to 13: first order; 0.29 and 0.034 with damping.toml's
/// weights when written).
#[test]
fn the_discrete_regulator_tends_to_the_continuous_one() {
    let p = plant();
    let np = p.a.nrows();
    let q = p.energy_matrix()
        * plain_frame_scenario()
            .controller
            .designs
            .frame_lqg
            .energy_weight_per_j;
    let g = &p.b * p.b.transpose();
    let pc = lqg::care(&p.a, &g, &q, "test").expect("continuous LQR");
    let kc: DVector<f64> = &pc * &p.b;
    let error = |t: f64| {
        let law = discrete::design(&p, &[], &weights(t, 0.0)).expect("design");
        let kd = law.k.rows(0, np).into_owned();
        (&kd - &kc).norm() / kc.norm()
    };
    let (coarse, fine) = (error(1e-3), error(1e-4));
    assert!(fine < 0.05, "T = 0.1 ms: relative gain error {fine}");
    let ratio = coarse / fine;
    assert!((7.0..13.0).contains(&ratio), "{coarse} / {fine} = {ratio}");
}

/// Classic fourth-order Runge-Kutta of `x' = A x + B v` (v held) over `t` in `steps`.
fn rk4(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    x: &DVector<f64>,
    v: f64,
    t: f64,
    steps: usize,
) -> DVector<f64> {
    let h = t / steps as f64;
    let f = |x: &DVector<f64>| a * x + b * v;
    let mut x = x.clone();
    for _ in 0..steps {
        let k1 = f(&x);
        let k2 = f(&(&x + &k1 * (0.5 * h)));
        let k3 = f(&(&x + &k2 * (0.5 * h)));
        let k4 = f(&(&x + &k3 * h));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    x
}

/// Through a lost frame the filter predicts with the exact discretised model: from a prior with
/// the blade in motion, the next prior's plant part is the continuous plant integrated over one
/// frame under the command it set (RK4, 4000 steps: its error is ~1e-12 of the state), and the
/// first chain state is the differential twist at the next frame's exposure, `T - delta` into
/// the interval (latency 1.3 frames: delta = 0.3 T). Tolerance 1e-7 relative: far above RK4's
/// and the matrix exponential's error, far below any modelling slip (a wrong delta moves the
/// chain state by ~1e-2 relative).
#[test]
fn a_lost_frame_is_predicted_by_the_exact_model() {
    let p = plant();
    let np = p.a.nrows();
    let (t, d) = (1.0, 1.3);
    // Two stations: the plant's own (rung 6) and rung 12's differential twist.
    let c2 = station_row(&p, 11);
    let law = discrete::design(&p, std::slice::from_ref(&c2), &weights(t, d)).expect("design");
    assert_eq!((law.chain, law.stations), (2, 2));
    let reference = hold();
    let mut filter = DiscreteFilter::new(&law, &reference);
    // Put the blade in motion: a few measured frames of a twisting blade.
    for k in 0..5 {
        let y = |a: f64| Reading::Measured {
            y_rad: a * (k as f64 * 0.3).sin(),
            sigma_rad: None,
        };
        filter.update(&[y(0.01), y(0.03)], k as f64 * t);
    }
    let before = filter.prior().clone();
    let update = filter.update(&[Reading::Lost, Reading::Lost], 5.0 * t);
    let after = filter.prior();
    let x0 = before.rows(0, np).into_owned();
    let expect = rk4(&p.a, &p.b, &x0, update.u_rad, t, 4000);
    let got = after.rows(0, np).into_owned();
    let rel = (&got - &expect).norm() / expect.norm();
    assert!(rel < 1e-7, "plant part: relative error {rel}");
    let at_exposure = rk4(&p.a, &p.b, &x0, update.u_rad, t - 0.3, 4000);
    // Each station's chain: its first state the twist at the next exposure, then moved on.
    for (j, c) in [&p.c, &c2].into_iter().enumerate() {
        let first = np + 2 * j;
        let y = c.dot(&at_exposure);
        assert!(
            (after[first] - y).abs() < 1e-7 * y.abs().max(1e-6),
            "station {j} chain: {} against {y}",
            after[first]
        );
        assert_eq!(after[first + 1], before[first]);
    }
    // The biases are held.
    assert_eq!(after[np + 4], before[np + 4]);
    assert_eq!(after[np + 5], before[np + 5]);
    assert_eq!(filter.stats.lost, 2);
}

/// The gate: a frame off by 10 sigma of its predicted spread is gated (counted, the estimate
/// unchanged by it), a frame 1 sigma off is taken; after `MAX_CONSECUTIVE_GATED` gated frames in a
/// row the next is taken whatever it says.
#[test]
fn the_gate_rejects_an_injected_error_and_takes_a_clean_frame() {
    let p = plant();
    let law = discrete::design(&p, &[], &weights(1.0, 1.0)).expect("design");
    let reference = hold();
    let mut filter = DiscreteFilter::new(&law, &reference);
    let h = law.h.row(0).transpose();
    let spread = |f: &DiscreteFilter| {
        let ph = f.prior_covariance() * &h;
        (h.dot(&ph) + law.r_nominal).sqrt()
    };
    let predicted = |f: &DiscreteFilter| h.dot(f.prior());
    let mut t = 0.0;
    let s = spread(&filter);
    let clean = filter.update(
        &[Reading::Measured {
            y_rad: predicted(&filter) + s,
            sigma_rad: None,
        }],
        t,
    );
    assert_eq!(clean.gated, 0);
    assert!((clean.innovation_rad - s).abs() < 1e-15);
    for k in 0..MAX_CONSECUTIVE_GATED {
        t += 1.0;
        let s = spread(&filter);
        let wrong = filter.update(
            &[Reading::Measured {
                y_rad: predicted(&filter) + 10.0 * s,
                sigma_rad: None,
            }],
            t,
        );
        assert_eq!(wrong.gated, 1, "frame {k}");
    }
    assert_eq!(filter.stats.gated, MAX_CONSECUTIVE_GATED);
    t += 1.0;
    let s = spread(&filter);
    let taken = filter.update(
        &[Reading::Measured {
            y_rad: predicted(&filter) + 10.0 * s,
            sigma_rad: None,
        }],
        t,
    );
    assert_eq!(taken.gated, 0, "the fourth in a row is taken");
    // A frame's own sigma widens the gate: 10 of the nominal spread is 1 of a 10x sigma.
    t += 1.0;
    let s = spread(&filter);
    let own = filter.update(
        &[Reading::Measured {
            y_rad: predicted(&filter) + 10.0 * s,
            sigma_rad: Some(10.0 * s),
        }],
        t,
    );
    assert_eq!(own.gated, 0);
}

/// The simulation's event loop against the sampled loop's transition matrix: a linear plant
/// (viscous friction far below its limit, no compensation), an ideal 1 Hz sensor with a one-frame
/// latency, a free decay from a 1 mrad tip twist (small enough that the drive never clips);
/// theta_1 and the tip at each frame match `A^k z0` within 1e-12 rad (1e-9 of the twist) over
/// 300 frames (the simulation integrates the continuous loop in 0.05 s steps, the matrix is one
/// exact step per frame: both exact, so only rounding; it was 5e-17 rad when written).
#[test]
fn the_simulation_follows_the_sampled_loop() {
    let mut s = damping_scenario();
    s.actuator.stiction = heliotwist::actuator::StictionKind::Off;
    s.actuator.kinetic_friction_limit_root_nm = 1e6;
    s.controller.friction_compensation = heliotwist::control::CompensationKind::None;
    s.controller.designs.frame_lqg.bias_walk_deg = 0.0;
    s.faults.loss_probability = 0.0;
    s.sensing.delay_s = 1.0;
    s.validate().expect("valid");
    let system = s.closed_loop();
    let sampled = system.sampled_loop().expect("a frame law");
    let x0 = system.released_tip_state(1e-3);
    let n = system.rungs();
    let mut z = DVector::zeros(sampled.a.nrows());
    z.rows_mut(0, 2 * n).copy_from(&x0.rows(0, 2 * n));
    let mut sensor = s.ideal_sensor();
    let out = run(
        &system,
        &hold(),
        &mut sensor,
        &RunOptions {
            duration_s: 300.0,
            step_s: 0.05,
            delay_s: 1.0,
        },
        Some(&x0),
        &mut |_| {},
    );
    let rec = out.record;
    let mut worst: f64 = 0.0;
    for k in 0..300 {
        let i = (k as f64 / 0.05).round() as usize;
        assert!((rec.t_s[i] - k as f64).abs() < 1e-9);
        worst = worst
            .max((rec.theta_1_rad[i] - z[0]).abs())
            .max((rec.theta_tip_rad[i] - z[n - 1]).abs());
        z = &sampled.a * &z;
    }
    assert!(worst < 1e-12, "largest difference {worst} rad");
    assert!(sampled.spectral_radius() < 1.0);
}

/// The goal on `scenarios/damping.toml` (LuGre stiction and the observer, 1 s latency, a
/// quarter of the frames lost; ideal sensor here, the camera's run is in docs/validation.md):
/// stable, modes 1-3 each at least 10 %, the free decay settled within 3 revolutions, half-p
/// tracking no worse than the thesis's 0.034 rad, the current within the 1 A drive, the root's
/// offset per degree of bias at most 1 deg/deg.
#[test]
fn the_recommended_design_meets_the_goal_with_latency_and_loss() {
    let r = ideal_report(&damping_scenario());
    assert!(r.stable, "{:?}", r.warnings);
    for (i, z) in r.mode_damping_ratios.iter().take(3).enumerate() {
        let z = z.expect("identified");
        assert!(z >= 0.10, "mode {}: {z}", i + 1);
    }
    let settle = r.free_decay_settling_time_revs.expect("settles");
    assert!(settle <= 3.0, "{settle} rev");
    assert!(r.summary.root_tracking_error_rad <= 0.034);
    assert!(r.summary.peak_motor_current_a <= 1.0);
    let bias = r.root_offset_per_bias.expect("an equilibrium");
    assert!(bias.abs() <= 1.0, "{bias}");
}

/// 1 % of the frames off by 0.5 deg: those frames are gated (at least 90 % of them: a wrong frame
/// can fall within 4 sigma of a prediction that is itself off), and the first mode's damping stays
/// within 10 % of the clean run's.
#[test]
fn wrong_frames_are_gated_and_leave_the_damping() {
    let clean = ideal_report(&damping_scenario());
    let mut s = damping_scenario();
    s.faults.wrong_frame_probability = 0.01;
    s.faults.wrong_frame_error_deg = 0.5;
    let r = ideal_report(&s);
    assert!(r.stable, "{:?}", r.warnings);
    let wrong = r.faults.frames_wrong as f64;
    assert!(wrong > 20.0, "{wrong} wrong frames");
    assert!(
        r.sensor_stats.frames_gated as f64 >= 0.9 * wrong,
        "{} gated of {wrong}",
        r.sensor_stats.frames_gated
    );
    let (z0, z) = (
        clean.first_mode_damping_ratio.expect("clean"),
        r.first_mode_damping_ratio.expect("wrong frames"),
    );
    assert!((z - z0).abs() <= 0.1 * z0, "{z} against {z0}");
}

/// Why two stations: on `scenarios/damping.toml`'s blade the sensing rung 6 sits near a node of
/// a mode at about 9.5 /rev, which the one-station design can neither see nor damp (its sampled
/// loop leaves it below 1 %); with rung 12 read as well, every oscillatory eigenvalue of the
/// sampled loop below 12 /rev is damped at least 10 %. (python-control's eigenvalues of the
/// same loop, `scripts/check_frame_eigenvalues.py`, agree to 4e-6: docs/validation.md.)
#[test]
fn a_second_station_sees_the_mode_the_first_misses() {
    let least_below_12_per_rev = |s: &Scenario| {
        s.validate().expect("valid");
        let spin = s.blade_params().spin_rate_rad_s;
        s.closed_loop()
            .closed_loop_eigenvalues()
            .into_iter()
            .filter(|z| z.im > 1e-9 && z.im / spin < 12.0)
            .map(|z| -z.re / z.norm())
            .fold(f64::INFINITY, f64::min)
    };
    let two = plain_frame_scenario();
    assert_eq!(two.sensing.extra_station_rungs, vec![12]);
    let mut one = two.clone();
    one.sensing.extra_station_rungs.clear();
    let (z1, z2) = (least_below_12_per_rev(&one), least_below_12_per_rev(&two));
    assert!(z1 < 0.01, "one station: least damping {z1}");
    assert!(z2 >= 0.10, "two stations: least damping {z2}");
}

/// A pipeline faster than the design's latency: each frame waits for its slot (its exposure time
/// plus the design's 1 s), so the run with a 0.3 s pipeline is the 1 s run to the bit.
#[test]
fn an_early_frame_waits_for_its_slot() {
    let mut s = damping_scenario();
    s.simulation.duration_s = 600.0;
    s.simulation.free_decay_duration_s = 300.0;
    s.controller.designs.frame_lqg.model_delay_s = Some(1.0);
    let slot = ideal_report(&s);
    s.sensing.delay_s = 0.3;
    let early = ideal_report(&s);
    assert_eq!(
        slot.summary.root_tracking_error_rad,
        early.summary.root_tracking_error_rad
    );
    assert_eq!(slot.mode_damping_ratios, early.mode_damping_ratios);
}

/// The image sensor measures the further station in the same frame: for a blade twisted
/// linearly along the span, rung 12's differential twist within 0.01 deg of the truth (five times
/// the pipeline's measured RMS error) in each of five frames, windowed after the first.
#[test]
fn the_image_sensor_reads_the_second_station() {
    use heliotwist::sensing::{BladeSnapshot, Sensor};
    let s = plain_frame_scenario();
    let mut sensor = s.image_sensor(7, 0.0).expect("image sensor");
    let ladder = s.ladder();
    let spans = ladder.rung_span_m.clone();
    let tip = *spans.last().expect("rungs");
    let rates = vec![0.0; spans.len()];
    for k in 0..5 {
        let twist = (3.0 + 0.2 * k as f64).to_radians();
        let angles: Vec<f64> = spans.iter().map(|x| twist * x / tip).collect();
        let snap = BladeSnapshot {
            rung_angle_rad: &angles,
            rung_rate_rad_s: &rates,
            rung_span_m: &spans,
            station_index: s.sensing.station_rung - 1,
            extra_station_indices: &[11],
        };
        let m = sensor.measure(k as f64, &snap);
        let extra = m.extra.first().expect("a second station");
        let got = extra.twist_rad.expect("measured");
        let truth = angles[11] - angles[0];
        assert!(
            (got - truth).abs().to_degrees() < 0.01,
            "frame {k}: {} deg against {} deg",
            got.to_degrees(),
            truth.to_degrees()
        );
        assert!(extra.sigma_rad.is_some_and(|s| s > 0.0));
    }
}
