//! The untold-scallop test on a population of frames: COUNT frames of the default scenario with
//! the edges rendered sagging DEPTH_MM between the rungs, collective and cyclic profiles of
//! amplitude uniform in +/-AMP_DEG, measured without a prior by a measurer that assumes straight
//! edges (or, with `told`, the rendered depth), with the scallop gate lifted so every frame gives
//! a number. Prints the distribution of |z| (`Quality::scallop_z`), the RMS error and the RMS of
//! error / sigma. Run: `cargo run --release --example scallop_test -- COUNT DEPTH_MM [told] [AMP_DEG]`
//! (defaults 300 0 - 30). docs/validation/measurement.md, "Harder scenes", has the table.
use heliotwist::geometry::{DeformedBlade, TwistProfile};
use heliotwist::render::noise::Rng;
use heliotwist::render::render_frame;
use heliotwist::scenario::Scenario;
use rayon::prelude::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let num = |i: usize, default: f64| args.get(i).and_then(|a| a.parse().ok()).unwrap_or(default);
    let (count, depth_mm) = (num(1, 300.0) as u64, num(2, 0.0));
    let told = args.get(3).is_some_and(|a| a == "told");
    let amplitude_deg = num(4, 30.0);
    let mut s = Scenario::default();
    s.render.edge_scallop_m = depth_mm * 1e-3;
    let renderer_side = s.measurer().expect("scenario");
    let mut measurer = renderer_side.clone();
    if !told {
        measurer.config.edge_scallop_m = 0.0;
    }
    measurer.config.max_scallop_z = f64::INFINITY;
    let (camera, station) = (renderer_side.camera.clone(), renderer_side.station_m);
    let geometry = s.blade_geometry();
    let scene = s.scene(renderer_side.max_dn, true);
    // (z, error deg, error / sigma)
    let mut out: Vec<(f64, f64, f64)> = (0..count)
        .into_par_iter()
        .filter_map(|k| {
            let mut rng = Rng::new(0x5CE1E ^ k);
            let profile = if k % 2 == 0 {
                TwistProfile::Collective
            } else {
                TwistProfile::Cyclic
            };
            let amplitude = (amplitude_deg * (2.0 * rng.uniform() - 1.0)).to_radians();
            let blade = DeformedBlade::from_profile(&geometry, profile, amplitude);
            let truth = blade.twist_at(station);
            let frame = render_frame(&camera, &blade, &scene, station, 1000 + k);
            let m = measurer.measure(&frame, None).ok()?;
            let error = m.differential_twist_rad - truth;
            Some((m.quality.scallop_z, error.to_degrees(), error / m.sigma_rad))
        })
        .collect();
    if out.is_empty() {
        println!("no valid frames");
        return;
    }
    out.sort_by(|a, b| a.0.abs().total_cmp(&b.0.abs()));
    let n = out.len() as f64;
    let quantile = |f: f64| out[((out.len() - 1) as f64 * f).round() as usize].0.abs();
    let rms = |f: &dyn Fn(&(f64, f64, f64)) -> f64| {
        (out.iter().map(|o| f(o).powi(2)).sum::<f64>() / n).sqrt()
    };
    println!(
        "{depth_mm} mm {}, +/-{amplitude_deg} deg: {}/{count} valid; |z| median {:.2}, 90 % {:.2}, 99 % {:.2}, largest {:.2}; mean z {:+.2}; RMS error {:.4} deg, RMS error / sigma {:.2}",
        if told { "told" } else { "untold" },
        out.len(),
        quantile(0.5),
        quantile(0.9),
        quantile(0.99),
        quantile(1.0),
        out.iter().map(|o| o.0).sum::<f64>() / n,
        rms(&|o| o.1),
        rms(&|o| o.2),
    );
}
