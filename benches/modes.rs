//! Assembling the membrane ladder and computing its lowest ten clamped-root modes (eigenvalues by
//! tridiagonal QL, vectors by inverse iteration). Run: `cargo bench --bench modes`.

#![allow(missing_docs)] // criterion's macros generate undocumented public functions

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use heliotwist::blade::{BladeParams, LadderModel};

fn modes(c: &mut Criterion) {
    let mut group = c.benchmark_group("assemble_and_clamped_modes");
    for n in [19usize, 200, 1000, 2000] {
        let params = BladeParams {
            elements: n,
            ..BladeParams::thesis()
        };
        group.bench_with_input(BenchmarkId::from_parameter(n), &params, |b, p| {
            b.iter(|| {
                let model = LadderModel::new(black_box(p));
                black_box(model.clamped_root_modes(10).expect("modes"))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, modes);
criterion_main!(benches);
