//! Where the twist's error comes from, and what the reported sigma is made of: each of COUNT blades
//! (collective and cyclic profiles alternately, amplitude uniform in +/-AMP_DEG, the scenario's
//! coning or, with CONING > 0, one from a solar pressure uniform in [0, CONING] x the 1 AU
//! pressure) is rendered once without noise and SEEDS times with the sensor's noise, and every
//! frame is measured without a prior. The noiseless frame's error is the deterministic part (the
//! edge locator, the renderer, the model); a noisy frame's error minus it is the noise's part.
//! `PSF=<px>` overrides the scenario's PSF. Run:
//! `cargo run --release --example error_budget -- COUNT AMP_DEG CONING SEEDS` (defaults 200 30 0 4).
//! docs/validation/measurement.md, "Honest uncertainty", has the table.

mod common;
use heliotwist::experiment::accuracy::population_blade;
use heliotwist::render::render_frame;
use heliotwist::scenario::Scenario;
use rayon::prelude::*;

/// One blade: the profile, the noiseless frame's (error, sigma), the noisy frames' (error, sigma).
struct Blade {
    cyclic: bool,
    quiet: Option<(f64, f64)>,
    noisy: Vec<(f64, f64)>,
}

/// The rejections' reasons, by name.
static REJECTED: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());

fn main() {
    let arg = common::arg;
    let (count, amplitude_deg, coning, seeds) = (
        arg(1, 200.0) as u64,
        arg(2, 30.0),
        arg(3, 0.0),
        arg(4, 4.0) as u64,
    );
    let s = Scenario::default();
    let measurer = s.measurer().expect("default scenario");
    let camera = measurer.camera.clone();
    let station = measurer.station_m;
    let geometry = s.blade_geometry();
    let mut scene = s.scene(measurer.max_dn, true);
    if let Some(psf) = std::env::var("PSF").ok().and_then(|v| v.parse().ok()) {
        scene.psf_sigma_px = psf;
    }
    let mut quiet = scene;
    quiet.noise = false;
    let blades: Vec<Blade> = (0..count)
        .into_par_iter()
        .map(|k| {
            let cyclic = !k.is_multiple_of(2);
            let blade = population_blade(&geometry, k, amplitude_deg, coning);
            let truth = blade.twist_at(station);
            let measure = |scene, seed| {
                let frame = render_frame(&camera, &blade, scene, station, seed);
                match measurer.measure(&frame, None) {
                    Ok(m) => Some((m.differential_twist_rad - truth, m.sigma_rad)),
                    Err(r) => {
                        let reason = format!("{:?}", r.reason);
                        let name = reason
                            .split([' ', '{', '('])
                            .next()
                            .unwrap_or("")
                            .to_string();
                        REJECTED.lock().expect("lock").push(name);
                        None
                    }
                }
            };
            let quiet = measure(&quiet, 1);
            let noisy = (0..seeds)
                .filter_map(|j| measure(&scene, 5000 + k * 16 + j))
                .collect();
            Blade {
                cyclic,
                quiet,
                noisy,
            }
        })
        .collect();
    let rms = |v: Vec<f64>| {
        let n = v.len().max(1) as f64;
        (v.iter().map(|x| x * x).sum::<f64>() / n)
            .sqrt()
            .to_degrees()
    };
    let noisy = || blades.iter().flat_map(|b| b.noisy.iter());
    let frames = noisy().count();
    let z2 = noisy().map(|(e, s)| (e / s).powi(2)).sum::<f64>() / frames.max(1) as f64;
    let deterministic = |cyclic: Option<bool>| {
        rms(blades
            .iter()
            .filter(|b| cyclic.is_none_or(|c| b.cyclic == c))
            .filter_map(|b| b.quiet.map(|q| q.0))
            .collect())
    };
    println!(
        "+/-{amplitude_deg} deg, coning {}, PSF {} px: {} blades x {seeds} noisy frames ({frames} valid), {} noiseless frames valid",
        if coning > 0.0 {
            format!("0-{coning} x 1 AU")
        } else {
            "the scenario's".to_string()
        },
        scene.psf_sigma_px,
        blades.len(),
        blades.iter().filter(|b| b.quiet.is_some()).count()
    );
    println!(
        "  deterministic error RMS {:.4} deg (collective {:.4}, cyclic {:.4}); noise part {:.4} deg; total {:.4} deg",
        deterministic(None),
        deterministic(Some(false)),
        deterministic(Some(true)),
        rms(blades
            .iter()
            .filter_map(|b| b.quiet.map(|q| (b, q.0)))
            .flat_map(|(b, q)| b.noisy.iter().map(move |(e, _)| e - q))
            .collect()),
        rms(noisy().map(|(e, _)| *e).collect()),
    );
    println!(
        "  reported sigma: noisy frames {:.4} deg, noiseless frames {:.4} deg; z-score mean square {z2:.3} (sampling error {:.3})",
        rms(noisy().map(|(_, s)| *s).collect()),
        rms(blades.iter().filter_map(|b| b.quiet.map(|q| q.1)).collect()),
        (2.0 / frames.max(1) as f64).sqrt()
    );
    let mut reasons = REJECTED.lock().expect("lock").clone();
    reasons.sort();
    let mut counted: Vec<(String, usize)> = Vec::new();
    for r in reasons {
        match counted.last_mut() {
            Some((name, n)) if *name == r => *n += 1,
            _ => counted.push((r, 1)),
        }
    }
    if !counted.is_empty() {
        println!("  rejected (noiseless and noisy frames): {counted:?}");
    }
}
