//! The edge fit and the intensity fit beside the Cramer-Rao bound: COUNT frames of the default
//! scene (collective and cyclic profiles of amplitude uniform in +/-AMP_DEG, the scenario's
//! coning), each measured by the edge fit and then by the intensity fit from it
//! (`measure::intensity`); per estimator the RMS error, the mean reported sigma, the z-scores'
//! mean square and the time a frame takes, and the bound at the population's mean twist. With
//! FILTER (box, blackman-harris, mitchell, gaussian) the frames are made by `render::filtered`
//! instead (4 x 4 sub-pixels): what the intensity fit does on pixels another model made. Run:
//! `cargo run --release --example intensity_fit -- COUNT AMP_DEG [PSF_PX [FILTER]]` (defaults
//! 200 45, the scenario's PSF, the renderer's own pixel). docs/validation/measurement.md, "The resolution
//! limit", quotes its table.
use std::time::Instant;

use heliotwist::experiment::accuracy::population_blade;
use heliotwist::geometry::{DeformedBlade, TwistProfile};
use heliotwist::measure::crlb::twist_bound;
use heliotwist::measure::intensity::IntensityModel;
use heliotwist::render::filtered::{render_filtered, PixelFilter};
use heliotwist::render::render_frame;
use heliotwist::scenario::Scenario;
use rayon::prelude::*;

/// One frame: the true twist, the edge fit's (estimate, sigma, seconds), the intensity fit's.
type Row = (f64, Option<Est>, Option<Est>);

/// An estimate, its sigma (rad), the seconds it took, and the fit's reduced chi^2 (NaN: none).
type Est = (f64, f64, f64, f64);

fn summary(name: &str, truth: &[f64], est: &[Option<Est>], bound_deg: f64) {
    let pairs: Vec<(f64, f64, f64, f64)> = truth
        .iter()
        .zip(est)
        .filter_map(|(t, e)| e.map(|(v, s, dt, c)| ((v - t).to_degrees(), s.to_degrees(), dt, c)))
        .collect();
    let n = pairs.len().max(1) as f64;
    let rms = (pairs.iter().map(|p| p.0 * p.0).sum::<f64>() / n).sqrt();
    let sigma = pairs.iter().map(|p| p.1).sum::<f64>() / n;
    let z2 = pairs.iter().map(|p| (p.0 / p.1).powi(2)).sum::<f64>() / n;
    let bias = pairs.iter().map(|p| p.0).sum::<f64>() / n;
    let ms = 1e3 * pairs.iter().map(|p| p.2).sum::<f64>() / n;
    let chi2 = pairs.iter().map(|p| p.3).sum::<f64>() / n;
    let chi2 = if chi2.is_nan() {
        "-".to_string()
    } else {
        format!("{chi2:.3}")
    };
    println!(
        "| {name} | {} | {rms:.5} | {:.2} | {bias:+.5} | {sigma:.5} | {z2:.2} | {chi2} | {ms:.2} |",
        pairs.len(),
        rms / bound_deg
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, default: f64| args.get(i).and_then(|a| a.parse().ok()).unwrap_or(default);
    let (count, amplitude_deg, psf) = (arg(1, 200.0) as u64, arg(2, 45.0), arg(3, -1.0));
    let filter = match args.get(4).map(String::as_str) {
        None => None,
        Some("box") => Some(PixelFilter::Box),
        Some("blackman-harris") => Some(PixelFilter::BlackmanHarris),
        Some("mitchell") => Some(PixelFilter::Mitchell),
        Some("gaussian") => Some(PixelFilter::Gaussian),
        Some(other) => {
            eprintln!("FILTER: {other:?} is not one of box, blackman-harris, mitchell, gaussian");
            std::process::exit(2);
        }
    };
    let mut s = Scenario::default();
    if psf >= 0.0 {
        s.render.psf_sigma_px = psf;
    }
    let mut measurer = s.measurer().expect("default scenario");
    measurer.config.mount_uncertainty = Default::default();
    let camera = measurer.camera.clone();
    let station = measurer.station_m;
    let geometry = s.blade_geometry();
    let scene = s.scene(measurer.max_dn, true);
    let model = IntensityModel::new(scene, &geometry, station);
    let rows: Vec<Row> = (0..count)
        .into_par_iter()
        .map(|k| {
            let blade = population_blade(&geometry, k, amplitude_deg, 0.0);
            let seed = 7000 + k;
            let frame = match filter {
                None => render_frame(&camera, &blade, &scene, station, seed),
                Some(f) => render_filtered(&camera, &blade, &scene, station, seed, f, 4)
                    .expect("supersample 4 is allowed"),
            };
            let t0 = Instant::now();
            let edge = measurer.measure(&frame, None).ok();
            let t1 = Instant::now();
            let fit = edge
                .as_ref()
                .and_then(|m| measurer.intensity_fit(&frame, m, &model).ok());
            let t2 = Instant::now();
            (
                blade.twist_at(station),
                edge.map(|m| {
                    (
                        m.differential_twist_rad,
                        m.sigma_rad,
                        (t1 - t0).as_secs_f64(),
                        f64::NAN,
                    )
                }),
                fit.map(|f| {
                    (
                        f.differential_twist_rad,
                        f.sigma_rad,
                        (t2 - t1).as_secs_f64(),
                        f.reduced_chi2,
                    )
                }),
            )
        })
        .collect();
    // The bound at a collective of the population's RMS twist (it changes by 4 % from 0 to
    // 45 deg: docs/validation.md).
    let truth: Vec<f64> = rows.iter().map(|r| r.0).collect();
    let rms_twist = (truth.iter().map(|t| t * t).sum::<f64>() / truth.len().max(1) as f64).sqrt();
    let blade = DeformedBlade::from_profile(&geometry, TwistProfile::Collective, rms_twist);
    let prior =
        heliotwist::measure::Prior::new(blade.twist_at(station), blade.coning.solar_pressure_pa);
    let band = measurer.read_band(prior).expect("the station is in view");
    let bound = twist_bound(&camera, &blade, &scene, station, &band).expect("a bound");
    let bound_deg = bound.sigma_rad.to_degrees();
    println!(
        "{count} frames, amplitude +/-{amplitude_deg} deg, PSF {} px, pixels: {}; bound {bound_deg:.5} deg at {:.1} deg collective",
        scene.psf_sigma_px,
        args.get(4).map(String::as_str).unwrap_or("the renderer's"),
        rms_twist.to_degrees()
    );
    println!("| estimator | valid | RMS error (deg) | RMS / bound | mean error (deg) | mean sigma (deg) | z^2 mean | reduced chi^2 | ms a frame |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    let edge: Vec<_> = rows.iter().map(|r| r.1).collect();
    let fit: Vec<_> = rows.iter().map(|r| r.2).collect();
    summary("edge fit", &truth, &edge, bound_deg);
    summary(
        "intensity fit (after the edge fit)",
        &truth,
        &fit,
        bound_deg,
    );
}
