//! One full noisy 2048 x 1536 frame of the default scenario (20 deg collective twist), and its parts:
//! the noiseless blade window (polygons, exact coverage, PSF) alone; and the closed loop's case,
//! the station's two edge windows, through the pinhole and through the lens focused at 60 m and at
//! infinity (each pixel's own defocus). Run: `cargo bench --bench render`.
#![allow(missing_docs)] // criterion's macros generate undocumented public functions

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use heliotwist::geometry::TwistProfile;
use heliotwist::measure::Prior;
use heliotwist::render::{render_signal, Aperture, Frame, Renderer};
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
    // The loop's windows at 2 deg of collective.
    let small = s.deformed_blade(TwistProfile::Collective, 2f64.to_radians());
    let measurer = s.measurer().expect("measurer");
    let prior = Prior::new(small.twist_at(station), small.coning.solar_pressure_pa);
    let rects = measurer.read_rects(prior).expect("the station's windows");
    for (name, focus) in [
        ("render_station_windows_pinhole", None),
        ("render_station_windows_focus_60m", Some(1.0 / 60.0)),
        ("render_station_windows_focus_infinity", Some(0.0)),
    ] {
        let mut scene = scene;
        scene.aperture = focus.map(|f| Aperture {
            f_number: 1.9,
            focus_per_m: f,
            wavelength_nm: 550.0,
        });
        c.bench_function(name, |b| {
            b.iter(|| {
                seed += 1;
                renderer
                    .render_window_into(&camera, &small, &scene, station, seed, &rects, &mut frame);
                black_box(&frame);
            })
        });
    }
}

criterion_group!(benches, render);
criterion_main!(benches);
