//! Measuring one default frame (20 deg collective, default noise): with the last estimate as the
//! prior (the region-of-interest path a tracking loop takes; again with the textbook sigma of the
//! closed loop's measurer, and with the intensity fit after the edge fit), and with no prior
//! (the whole-region search first). Run:
//! `cargo bench --bench measure`.
#![allow(missing_docs)] // criterion's macros generate undocumented public functions

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use heliotwist::geometry::TwistProfile;
use heliotwist::render::render_frame;
use heliotwist::scenario::Scenario;

fn measure(c: &mut Criterion) {
    let s = Scenario::default();
    let camera = s.mounted_camera().expect("camera");
    let blade = s.deformed_blade(TwistProfile::Collective, 20f64.to_radians());
    let frame = render_frame(&camera, &blade, &s.scene(1023, true), s.station_m(), 9);
    let m = s.measurer().expect("measurer");
    let prior = m.measure(&frame, None).expect("valid").as_prior();
    c.bench_function("measure_with_prior_roi", |b| {
        b.iter(|| black_box(m.measure(&frame, Some(prior))))
    });
    // The closed loop's measurer: the same, its sigma the textbook one instead of propagated
    // from the pixels' noise (the difference is what the propagation costs).
    let textbook = s.loop_measurer().expect("measurer");
    c.bench_function("measure_with_prior_roi_textbook_sigma", |b| {
        b.iter(|| black_box(textbook.measure(&frame, Some(prior))))
    });
    // The same with the intensity fit after the edge fit (`twist_estimator = "intensity-fit"`):
    // the difference is the fit's cost.
    let mut intensity = m.clone();
    intensity.config.estimator = heliotwist::measure::TwistEstimator::IntensityFit;
    c.bench_function("measure_with_prior_roi_intensity_fit", |b| {
        b.iter(|| black_box(intensity.measure(&frame, Some(prior))))
    });
    c.bench_function("measure_without_prior_search", |b| {
        b.iter(|| black_box(m.measure(&frame, None)))
    });
    // What `measure --json` and the Python module's `measure` do after reading the frame: the
    // measurement and its report as JSON text (python/: the same call, plus the frame's copy).
    c.bench_function("measure_report_json", |b| {
        b.iter(|| {
            let (_, report) = m.report(&frame, None, None);
            black_box(serde_json::to_string(&report).expect("JSON"))
        })
    });
}

criterion_group!(benches, measure);
criterion_main!(benches);
