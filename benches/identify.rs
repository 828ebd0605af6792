//! The identification of a 17-minute, 4-channel free decay at 10 Hz (the lab's record): ERA's
//! diagram from one SVD and the weighted fit of two modes.

#![allow(missing_docs)] // criterion's macros generate undocumented public functions

use criterion::{criterion_group, criterion_main, Criterion};
use heliotwist::experiment::identify::{identify, IdentifyOptions};
use heliotwist::identify::series::{Channel, Record};
use heliotwist::render::noise::Rng;

fn record() -> Record {
    let t: Vec<f64> = (0..10_201).map(|i| i as f64 * 0.1).collect();
    let mut rng = Rng::new(3);
    let modes: [(f64, f64); 2] = [(0.3156, 5e-5), (4.9477, 8.9e-4)];
    let channels = (0..4)
        .map(|c| {
            let mix = [0.01 * (1.0 + c as f64), 0.003 * (2.0 - c as f64)];
            let values = t
                .iter()
                .map(|&t| {
                    modes
                        .iter()
                        .zip(mix)
                        .map(|((f, z), a)| {
                            let wn = 2.0 * std::f64::consts::PI * f;
                            a * (-z * wn * t).exp() * (wn * t).cos()
                        })
                        .sum::<f64>()
                        + 1.7e-4 * rng.normal()
                })
                .collect();
            Channel {
                name: format!("c{c}"),
                values,
                sigma: Some(vec![1.7e-4; t.len()]),
            }
        })
        .collect();
    Record { t_s: t, channels }
}

fn bench(c: &mut Criterion) {
    let r = record();
    let mut group = c.benchmark_group("identify");
    group.sample_size(10);
    group.bench_function("lab_17min_4ch_10hz", |b| {
        b.iter(|| {
            identify(std::slice::from_ref(&r), &IdentifyOptions::default(), None).expect("fits")
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
