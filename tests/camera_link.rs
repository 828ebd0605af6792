//! The camera pipeline between the sensor and the loop (issue 24): the faults of `[faults]` and
//! `sensing.bias_deg` through a whole simulation, the root's static offset per degree of bias
//! against a long run, and the report's settling and mode figures against independent values.

use heliotwist::actuator::StictionKind;
use heliotwist::control::designs::ControllerKind;
use heliotwist::experiment::compare::case;
use heliotwist::experiment::simulate::{simulate, SensorChoice, SimulationRun};
use heliotwist::scenario::{FreeDecayStart, Scenario};

fn run(s: &Scenario) -> SimulationRun {
    s.validate().expect("valid scenario");
    simulate(s, SensorChoice::Ideal, None, &mut |_| {}).expect("runs")
}

/// A 1 Hz ideal sensor behind a quarter of the frames lost, a 60 s outage and 2 % wrong frames:
/// the share lost (outage aside) within 4 binomial standard deviations of 0.25, exactly 60 frames
/// in the outage, the loop's invalid count the link's losses, the wrong frames' share within 4
/// standard deviations of 0.02.
#[test]
fn faults_reach_the_loop_at_their_rates() {
    let mut s = Scenario::default();
    s.sensing.sample_rate_hz = 1.0;
    s.simulation.duration_s = 3000.0;
    s.simulation.free_decay_duration_s = 200.0;
    s.faults.loss_probability = 0.25;
    s.faults.outage_start_s = 1000.0;
    s.faults.outage_length_s = 60.0;
    s.faults.wrong_frame_probability = 0.02;
    let r = run(&s).report;
    let f = r.faults;
    assert_eq!(f.frames_in_outage, 60);
    assert_eq!(r.sensor_stats.invalid, f.frames_lost);
    let outside = (r.sensor_stats.samples - 60) as f64;
    let lost_outside = (f.frames_lost - f.frames_in_outage) as f64;
    // The outage's frames draw a loss too but count as the outage's: about a quarter of them.
    let share = lost_outside / outside;
    let sd = (0.25 * 0.75 / outside).sqrt();
    assert!((share - 0.25).abs() < 4.0 * sd + 60.0 / outside, "{share}");
    let arrived = (r.sensor_stats.samples - f.frames_lost) as f64;
    let wrong = f.frames_wrong as f64 / arrived;
    assert!(
        (wrong - 0.02).abs() < 4.0 * (0.02 * 0.98 / arrived).sqrt(),
        "{wrong}"
    );
}

/// The root's static offset per degree of bias, from the linearised loop, against a 3000 s run
/// of the wave law (leak 0.01 rad/s, so it settles) with no maneuver and a 0.5 deg bias: the root
/// ends at the predicted angle within 0.1 % (the run has settled to 1e-5 of it; the ZOH and the
/// step's delay change nothing static).
#[test]
fn the_root_offset_per_bias_matches_a_long_run() {
    let mut s = case(
        &Scenario::default(),
        ControllerKind::WaveAbsorbing,
        StictionKind::Off,
    );
    s.controller.designs.wave_absorbing.leak_rad_s = 0.01;
    s.maneuver.amplitude_deg = 0.0;
    s.sensing.bias_deg = 0.5;
    s.simulation.duration_s = 3000.0;
    s.simulation.free_decay_duration_s = 100.0;
    let out = run(&s);
    let predicted = out
        .report
        .root_offset_per_bias
        .expect("a leaky integrator settles");
    let theta_1 = &out.records.maneuver.theta_1_rad;
    let end = theta_1[theta_1.len() - 1].to_degrees();
    let earlier = theta_1[theta_1.len() - 2000].to_degrees();
    assert!(
        (end - earlier).abs() < 1e-4 * end.abs(),
        "not settled: {earlier} {end}"
    );
    assert!(
        (end / 0.5 / predicted - 1.0).abs() < 1e-3,
        "run {} deg/deg, predicted {predicted}",
        end / 0.5
    );
    // Without the leak the integrator holds the measured twist at zero: the root pitches until
    // the static twist it causes cancels the bias, -theta_1 / y per unit command of the inner
    // loop's DC response (x = -A^-1 b on the plant alone, no outer loop).
    s.controller.designs.wave_absorbing.leak_rad_s = 0.0;
    let plant = s.inner_loop_plant(s.controller.designs.wave_absorbing.inner_gain_a_per_rad);
    let x = plant
        .a
        .clone()
        .lu()
        .solve(&(-&plant.b))
        .expect("inner loop invertible");
    let expected = -x[0] / plant.c.dot(&x);
    let got = s
        .closed_loop()
        .root_offset_per_bias()
        .expect("an equilibrium");
    assert!(
        (got / expected - 1.0).abs() < 1e-9,
        "{got} against {expected}"
    );
}

/// The free decay's settling against its envelope: the wave law's first mode (stiction off)
/// decays at zeta omega; a start on that mode alone is within 5 % of its start from
/// ln(20) / (zeta omega) on (to within a period, where the envelope's last peak above the band
/// falls).
#[test]
fn free_decay_settling_follows_the_first_modes_envelope() {
    let mut s = case(
        &Scenario::default(),
        ControllerKind::WaveAbsorbing,
        StictionKind::Off,
    );
    s.simulation.free_decay_start = FreeDecayStart::FirstMode;
    s.simulation.duration_s = 100.0;
    s.simulation.free_decay_duration_s = 3000.0;
    let r = run(&s).report;
    let z = s.closed_loop().first_mode().expect("a first mode");
    let spin = s.blade_params().spin_rate_rad_s;
    let period_revs = spin / z.im;
    let expected_revs = 20f64.ln() / (-z.re) * spin / std::f64::consts::TAU;
    let got = r.free_decay_settling_time_revs.expect("settles");
    assert!(
        (got - expected_revs).abs() < period_revs,
        "{got} revs against {expected_revs} (a period is {period_revs} revs)"
    );
}

/// A delay that is not a whole number of steps (0.33 s at 0.05 s steps, a 1 Hz sensor) reaches
/// the loop when it is due: the run agrees with one at 0.01 s steps, where 0.33 s is a whole
/// number of steps and no step is split, to 3.4e-6 of the tip's excursion (2e-5 held; the
/// reference's mid-step hold is the two runs' only difference, second order in the step);
/// delivering at the next step instead (0.35 s, what the loop did before) is 8.3e-4 off, 245
/// times further (30 held).
#[test]
fn a_fractional_delay_is_delivered_when_due() {
    let base = {
        let mut s = case(
            &Scenario::default(),
            ControllerKind::WaveAbsorbing,
            StictionKind::Off,
        );
        s.sensing.sample_rate_hz = 1.0;
        s.simulation.duration_s = 1500.0;
        s.simulation.free_decay_duration_s = 10.0;
        s
    };
    let tip = |delay_s: f64, step_s: f64| {
        let mut s = base.clone();
        s.sensing.delay_s = delay_s;
        s.simulation.step_s = step_s;
        let rec = run(&s).records.maneuver;
        // The tip at whole seconds.
        let every = (1.0 / step_s).round() as usize;
        rec.theta_tip_rad
            .iter()
            .step_by(every)
            .copied()
            .collect::<Vec<f64>>()
    };
    let (coarse, fine, late) = (tip(0.33, 0.05), tip(0.33, 0.01), tip(0.35, 0.01));
    let scale = fine.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let gap = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
            / scale
    };
    let (split, next_step) = (gap(&coarse, &fine), gap(&late, &fine));
    assert!(split < 2e-5, "split {split}");
    assert!(
        next_step > 30.0 * split,
        "split {split}, next step {next_step}"
    );
}
