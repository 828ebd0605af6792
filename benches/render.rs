//! One full noisy 2048 x 1536 frame of the default scenario (20 deg collective twist), and its parts:
//! the noiseless blade window (polygons, exact coverage, PSF) alone. Run: `cargo bench --bench render`.
#![allow(missing_docs)] // criterion's macros generate undocumented public functions

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use heliotwist::geometry::TwistProfile;
use heliotwist::render::{render_signal, Frame, Renderer};
use heliotwist::scenario::Scenario;

fn render(c: &mut Criterion) {
    let s = Scenario::default();
    let camera = s.mounted_camera().expect("camera");
    let scene = s.scene(1023, true);
    let blade = s.deformed_blade(TwistProfile::Collective, 20f64.to_radians());
    let station = s.station_m();
    let mut seed = 0u64;
    let mut renderer = Renderer::new();
    let mut frame = Frame::new(2048, 1536);
    c.bench_function("render_frame_noisy_full", |b| {
        b.iter(|| {
            seed += 1;
            renderer.render_into(&camera, &blade, &scene, station, seed, &mut frame);
            black_box(&frame);
        })
    });
    c.bench_function("render_signal_window_only", |b| {
        b.iter(|| black_box(render_signal(&camera, &blade, &scene, station)))
    });
}

criterion_group!(benches, render);
criterion_main!(benches);
