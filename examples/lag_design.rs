//! How the outer loop's lag compensator defaults were chosen: sweep the lag zero and pole at the
//! thesis's gain of 0.4 and print the first closed-loop mode's damping (from the linearised loop's
//! eigenvalues) and the least-damped mode of all, so a design keeps every mode stable.
//!
//! Run: `cargo run --release --example lag_design`

use heliotwist::scenario::Scenario;

fn main() {
    let mut s = Scenario::default();
    s.controller.designs.smith_thesis.outer_gain = 0.0;
    let inner = s.closed_loop();
    let z0 = inner.first_mode_damping_eig().unwrap_or(f64::NAN);
    println!(
        "inner loop only: first mode {:?} rad/s, zeta = {:.5} %",
        inner.first_mode(),
        100.0 * z0
    );
    for gain in [0.4] {
        s.controller.designs.smith_thesis.outer_gain = gain;
        println!("\nouter gain {gain}: zeta_1 (%) [min zeta over all modes (%)]");
        let zeros = [0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 1.0];
        print!("{:>10}", "pole\\zero");
        for z in zeros {
            print!("{z:>22}");
        }
        println!();
        for pole in [0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05] {
            print!("{pole:>10}");
            for zero in zeros {
                if pole >= zero {
                    print!("{:>22}", "-");
                    continue;
                }
                s.controller.designs.smith_thesis.lag_zero_rad_s = zero;
                s.controller.designs.smith_thesis.lag_pole_rad_s = pole;
                let cl = s.closed_loop();
                let z1 = cl.first_mode_damping_eig().unwrap_or(f64::NAN);
                let worst = cl
                    .closed_loop_eigenvalues()
                    .iter()
                    .map(|e| -e.re / e.norm())
                    .fold(f64::INFINITY, f64::min);
                print!("{:>12.4} [{:>7.4}]", 100.0 * z1, 100.0 * worst);
            }
            println!();
        }
    }
}
