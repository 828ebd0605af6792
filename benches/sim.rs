//! The closed-loop simulation: the thesis's 100-minute half-p run with the ideal sensor (120 000
//! steps of 0.05 s), and a 60 s run to show the per-step cost; the frame law's design and one
//! update of its filter (`scenarios/damping.toml`: two stations, 1 s latency, 45 states).
//! Run: `cargo bench --bench sim`.
#![allow(missing_docs)] // criterion's macros generate undocumented public functions

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use heliotwist::scenario::Scenario;
use heliotwist::sim::{run_ideal, RunOptions};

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
            b.iter(|| black_box(run_ideal(&system, &reference, &opts)))
        });
    }
    group.finish();
}

fn frame_law(c: &mut Criterion) {
    use heliotwist::control::discrete::{DiscreteFilter, Reading};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/damping.toml");
    let s = Scenario::load(&path).expect("damping.toml");
    let mut group = c.benchmark_group("frame_law");
    group.sample_size(10);
    group.bench_function("design", |b| {
        b.iter(|| black_box(s.frame_design().expect("design")))
    });
    let law = s.frame_design().expect("design");
    let law = law.frame().expect("a frame law").clone();
    let reference = s.reference();
    let mut filter = DiscreteFilter::new(&law, &reference);
    let mut k = 0u64;
    group.bench_function("filter_update_two_stations", |b| {
        b.iter(|| {
            k += 1;
            let y = 1e-3 * (k as f64 * 0.1).sin();
            let frames = [
                Reading::Measured {
                    y_rad: y,
                    sigma_rad: Some(4e-5),
                },
                Reading::Measured {
                    y_rad: 2.0 * y,
                    sigma_rad: Some(4e-5),
                },
            ];
            black_box(filter.update(&frames, k as f64))
        })
    });
    group.finish();
}

criterion_group!(benches, sim, frame_law);
criterion_main!(benches);
