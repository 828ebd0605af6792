//! How honest the reported sigma is on different populations of frames: the z-scores'
//! (error / sigma) mean square over COUNT frames of the default scenario, collective and cyclic
//! profiles of amplitude uniform in +/-AMP_DEG, the coning either the scenario's or (CONING > 0)
//! from a solar pressure uniform in [0, CONING] x the physical 1 AU pressure, measured without a
//! prior. Run: `cargo run --release --example sigma_populations -- COUNT AMP_DEG CONING`
//! (defaults 400 30 0). docs/validation/measurement.md, "Honest uncertainty", lists the populations studied.

mod common;
use heliotwist::experiment::accuracy::population_blade;
use heliotwist::render::render_frame;
use heliotwist::scenario::Scenario;
use rayon::prelude::*;

fn main() {
    let arg = common::arg;
    let (count, amplitude_deg, coning) = (arg(1, 400.0) as u64, arg(2, 30.0), arg(3, 0.0));
    let s = Scenario::default();
    let measurer = s.measurer().expect("default scenario");
    let camera = measurer.camera.clone();
    let station = measurer.station_m;
    let geometry = s.blade_geometry();
    let scene = s.scene(measurer.max_dn, true);
    let outcomes: Vec<Option<(f64, f64)>> = (0..count)
        .into_par_iter()
        .map(|k| {
            let blade = population_blade(&geometry, k, amplitude_deg, coning);
            let truth = blade.twist_at(station);
            let frame = render_frame(&camera, &blade, &scene, station, 5000 + k);
            let m = measurer.measure(&frame, None).ok()?;
            let error = m.differential_twist_rad - truth;
            Some((error / m.sigma_rad, error.to_degrees()))
        })
        .collect();
    let valid: Vec<(f64, f64)> = outcomes.into_iter().flatten().collect();
    let n = valid.len().max(1) as f64;
    let z2 = valid.iter().map(|(z, _)| z * z).sum::<f64>() / n;
    let rms = (valid.iter().map(|(_, e)| e * e).sum::<f64>() / n).sqrt();
    println!(
        "+/-{amplitude_deg} deg, coning {}: {}/{count} valid, z-score mean square {z2:.3} (sampling error {:.3}), RMS error {rms:.4} deg",
        if coning > 0.0 { format!("0-{coning} x 1 AU") } else { "the scenario's".to_string() },
        valid.len(),
        (2.0 / n).sqrt()
    );
}
