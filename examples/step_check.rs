//! Step-halving study of the closed-loop integrator: how much the root and tip twist histories move
//! when the step is halved, with the outer loop on or off and the friction saturating or not.
//!
//! Run: `cargo run --release --example step_check`
use heliotwist::scenario::Scenario;
use heliotwist::sim::{run_ideal, RunOptions};

fn main() {
    for (outer, limit) in [(0.0, 0.9), (0.0, 100.0), (0.4, 100.0), (0.4, 0.9)] {
        let mut s = Scenario::default();
        s.controller.designs.smith_thesis.outer_gain = outer;
        s.actuator.kinetic_friction_limit_root_nm = limit;
        let system = s.closed_loop();
        let reference = s.reference();
        let mut prev: Option<heliotwist::sim::Record> = None;
        for h in [0.1, 0.05, 0.025, 0.0125] {
            let opts = RunOptions {
                duration_s: 1500.0,
                step_s: h,
                delay_s: 0.0,
            };
            let rec = run_ideal(&system, &reference, &opts).record;
            if let Some(p) = &prev {
                let worst = p
                    .t_s
                    .iter()
                    .enumerate()
                    .map(|(i, _)| {
                        (p.theta_tip_rad[i] - rec.theta_tip_rad[2 * i])
                            .abs()
                            .max((p.theta_1_rad[i] - rec.theta_1_rad[2 * i]).abs())
                    })
                    .fold(0.0, f64::max);
                println!(
                    "outer {outer} limit {limit}: h {} -> {h}: max change {worst:.3e} rad",
                    2.0 * h
                );
            }
            prev = Some(rec);
        }
    }
}
