//! Does the measurement's sigma hold on frames our renderer did not make the usual way? COUNT
//! frames per pixel filter (the renderer's exact-area pixel, then `render::filtered` with a box,
//! Blackman-Harris 1.5 px, Mitchell-Netravali and Gaussian reconstruction filter over 4 x 4
//! sub-pixels), collective and cyclic profiles of amplitude uniform in +/-AMP_DEG, each measured
//! at the sensing station and at every visible rung (`--all-stations`). Per population: valid
//! frames, RMS error, and the 99th percentile of |error| / sigma for the noise's sigma and for the
//! total (noise and model shares). Run:
//! `cargo run --release --example sigma_off_renderer -- COUNT AMP_DEG [PSF_PX [NOISE [ESTIMATOR]]]`
//! (defaults 100 20, the scenario's PSF, noise on, the scenario's estimator; ESTIMATOR
//! `edge-fit` or `intensity-fit`).
//! docs/validation/measurement.md, "A sigma that holds off our renderer", quotes its table.

mod common;
use heliotwist::experiment::accuracy::population_blade;
use heliotwist::render::filtered::{render_filtered, PixelFilter};
use heliotwist::render::render_frame;
use heliotwist::scenario::Scenario;
use rayon::prelude::*;

/// One station's outcome: error (deg), noise sigma (deg), total sigma (deg).
type Outcome = (f64, f64, f64);

fn percentile(mut v: Vec<f64>, q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() as f64 - 1.0) * q).round() as usize]
}

fn main() {
    let arg = common::arg;
    let (count, amplitude_deg, psf) = (arg(1, 100.0) as u64, arg(2, 20.0), arg(3, -1.0));
    let mut s = Scenario::default();
    if psf >= 0.0 {
        s.render.psf_sigma_px = psf;
    }
    // The frames are rendered through the scenario's own mount: known exactly (the mount's
    // share is tested by the frames of a yawed or shifted camera, tests/systematic.rs).
    let mut measurer = s.measurer().expect("default scenario");
    measurer.config.mount_uncertainty = Default::default();
    if let Some(word) = std::env::args().nth(5) {
        use heliotwist::validate::Named;
        measurer.config.estimator =
            heliotwist::measure::TwistEstimator::from_word("ESTIMATOR", &word).unwrap_or_else(
                |e| {
                    eprintln!("{e}");
                    std::process::exit(2)
                },
            );
    }
    let camera = measurer.camera.clone();
    let station = measurer.station_m;
    let stations = s.rung_stations();
    let geometry = s.blade_geometry();
    // NOISE = 0 renders noiseless frames: the error left is the model's alone.
    let scene = s.scene(measurer.max_dn, arg(4, 1.0) != 0.0);
    let filters: Vec<Option<PixelFilter>> = std::iter::once(None)
        .chain(
            [
                PixelFilter::Box,
                PixelFilter::BlackmanHarris,
                PixelFilter::Mitchell,
                PixelFilter::Gaussian,
            ]
            .map(Some),
        )
        .collect();
    println!("| pixel filter | where | valid | RMS error (deg) | mean sigma (deg) | mean model share (deg) | 99 % of abs(err)/sigma | 99 % of abs(err)/total sigma | share > 3 total sigma |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for filter in filters {
        let results: Vec<(Option<Outcome>, Vec<Outcome>)> = (0..count)
            .into_par_iter()
            .map(|k| {
                let blade = population_blade(&geometry, k, amplitude_deg, 0.0);
                let seed = 9000 + k;
                let frame = match filter {
                    None => render_frame(&camera, &blade, &scene, station, seed),
                    Some(f) => render_filtered(&camera, &blade, &scene, station, seed, f, 4)
                        .expect("supersample 4 is allowed"),
                };
                let at_station = measurer.measure(&frame, None).ok().map(|m| {
                    (
                        (m.differential_twist_rad - blade.twist_at(station)).to_degrees(),
                        m.sigma_rad.to_degrees(),
                        m.total_sigma_rad().to_degrees(),
                    )
                });
                let along: Vec<Outcome> = measurer
                    .measure_stations(&frame, &stations)
                    .into_iter()
                    .filter_map(|r| {
                        Some((
                            r.differential_twist_deg? - blade.twist_at(r.station_m).to_degrees(),
                            r.sigma_deg?,
                            r.total_sigma_deg?,
                        ))
                    })
                    .collect();
                (at_station, along)
            })
            .collect();
        let name = filter.map_or("exact area (ours)", |f| {
            heliotwist::validate::Named::word(f)
        });
        let station_outcomes: Vec<Outcome> = results.iter().filter_map(|r| r.0).collect();
        let along: Vec<Outcome> = results.iter().flat_map(|r| r.1.clone()).collect();
        for (place, v, n) in [
            ("station", station_outcomes, count as usize),
            ("all rungs", along, 0),
        ] {
            let rms = (v.iter().map(|o| o.0 * o.0).sum::<f64>() / v.len().max(1) as f64).sqrt();
            let mean_sigma = v.iter().map(|o| o.1).sum::<f64>() / v.len().max(1) as f64;
            let mean_share = v
                .iter()
                .map(|o| (o.2 * o.2 - o.1 * o.1).max(0.0).sqrt())
                .sum::<f64>()
                / v.len().max(1) as f64;
            let z: Vec<f64> = v.iter().map(|o| (o.0 / o.1).abs()).collect();
            let zt: Vec<f64> = v.iter().map(|o| (o.0 / o.2).abs()).collect();
            let over = zt.iter().filter(|&&z| z > 3.0).count() as f64 / zt.len().max(1) as f64;
            let valid = if n > 0 {
                format!("{}/{n}", v.len())
            } else {
                format!("{}", v.len())
            };
            println!(
                "| {name} | {place} | {valid} | {rms:.4} | {mean_sigma:.4} | {mean_share:.4} | {:.2} | {:.2} | {:.1} % |",
                percentile(z, 0.99),
                percentile(zt, 0.99),
                100.0 * over
            );
        }
    }
}
