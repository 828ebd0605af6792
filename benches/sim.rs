//! The closed-loop simulation: the thesis's 100-minute half-p run with the ideal sensor (120 000
//! steps of 0.05 s), and a 60 s run to show the per-step cost. Run: `cargo bench --bench sim`.
#![allow(missing_docs)] // criterion's macros generate undocumented public functions

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use heliotwist::scenario::Scenario;
use heliotwist::sensing::IdealSensor;
use heliotwist::sim::{run, RunOptions};

fn sim(c: &mut Criterion) {
    let s = Scenario::default();
    let system = s.closed_loop();
    let reference = s.reference();
    let mut group = c.benchmark_group("closed_loop");
    group.sample_size(10);
    for duration in [60.0, 6000.0] {
        let opts = RunOptions {
            duration_s: duration,
            ..s.run_options()
        };
        group.bench_function(format!("half_p_{duration}s_ideal"), |b| {
            b.iter(|| {
                black_box(run(
                    &system,
                    &reference,
                    &mut IdealSensor::default(),
                    &opts,
                    None,
                    &mut |_| {},
                ))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, sim);
criterion_main!(benches);
