//! The scene table in docs/validation.md: the measurement on scenes harder than the renderer's
//! default - stars, the sunlit Earth behind the blade (the blade darker than its background), a
//! limb across the station (the edge's polarity changing along it), a Sun glint beside it, part of
//! the station occluded, a PSF from 0.5 to 3 px that the measurement is not told, lens distortion
//! and an edge scallop between rungs, each known and not told. Each row: frames valid, RMS and bias
//! of the valid estimates, the largest error, the z-scores' RMS, the residuals' structure
//! (`Quality::residual_structure`), and how many valid estimates were more than 0.05 deg off
//! ("wrong": the measurement's stated accuracy is 0.03 deg over the span).
//!
//! Backgrounds are composited physically: the renderer draws the blade noiseless, its coverage
//! (signal / membrane signal, clipped to 1) says how much of the background it hides, and the sum
//! then gets the sensor's shot and read noise (`SensorNoise::sample`). Frames: collective and
//! cyclic twist profiles, amplitude uniform in +/-30 deg, measured with no prior (the whole-region
//! search first, the hardest start).
//!
//! Run: `cargo run --release --example scene_table [FRAMES_PER_ROW [ESTIMATOR]]` (default 40,
//! the edge fit; `intensity-fit`: the intensity fit after it, told the default scene's
//! appearance and what a row says is known, not the row's PSF, backdrop or stars).
use heliotwist::geometry::{DeformedBlade, TwistProfile};
use heliotwist::measure::{IntensityModel, Measurer, TwistEstimator};
use heliotwist::render::noise::Rng;
use heliotwist::render::{render_frame, Frame, Scene};
use heliotwist::scenario::Scenario;
use heliotwist::validate::Named;
use rayon::prelude::*;

/// What lies behind and in front of the blade, added to the noiseless render.
#[derive(Clone, Copy)]
enum Backdrop {
    /// The renderer's own frame (sky, its stars), noise from the renderer.
    Plain,
    /// A uniform background of this many DN (the sunlit Earth filling the view).
    Uniform(f64),
    /// A limb through the station's image: DN below the line through the station point at this
    /// angle to the image rows (deg), sky above.
    Limb(f64, f64),
    /// A saturating disc of this radius (px), centred this far (px) to the right of the leading
    /// edge's image at the station.
    Glint(f64, f64),
    /// An unlit bar in front of the blade crossing the leading edge square to it, covering the
    /// edge from the station toward the tip along this fraction of its 30 px sampled half-stretch
    /// (and 40 px either side of the edge).
    Occluder(f64),
    /// This many stars (400 DN peak, 0.8 px sigma) behind and beside the blade within 60 px of
    /// the station (the membrane hides those behind it).
    Stars(usize),
}

/// What the measurement's model leaves out of the scene it measures.
#[derive(Clone, Copy, PartialEq)]
enum Untold {
    Nothing,
    /// The camera file's lens distortion.
    Distortion,
    /// The edges' scallop between rungs.
    Scallop,
}

/// A frame's truth and its estimate with sigma (rad), or the rejection.
type Outcome = (f64, Result<(f64, f64, f64), String>);

struct Row {
    label: String,
    scenario: Scenario,
    backdrop: Backdrop,
    /// What the measurement is not told.
    untold: Untold,
}

fn run(row: &Row, n: usize, estimator: TwistEstimator) -> String {
    let s = &row.scenario;
    let render_measurer = s.measurer().expect("scenario");
    let mut measurer = render_measurer.clone();
    measurer.config.estimator = estimator;
    // The appearance the intensity fit is told: the default scene's, with the row's scallop
    // when the row says it is known.
    let mut told = Scenario::default().scene(measurer.max_dn, true);
    match row.untold {
        Untold::Nothing => told.edge_scallop_m = s.render.edge_scallop_m,
        Untold::Distortion => measurer.camera.model.distortion = Default::default(),
        Untold::Scallop => measurer.config.edge_scallop_m = 0.0,
    }
    measurer.appearance = Some(IntensityModel::new(
        told,
        &s.blade_geometry(),
        render_measurer.station_m,
    ));
    let camera = render_measurer.camera.clone();
    let station = render_measurer.station_m;
    let geometry = s.blade_geometry();
    let plain = matches!(row.backdrop, Backdrop::Plain);
    let scene: Scene = s.scene(render_measurer.max_dn, plain);
    let results: Vec<Outcome> = (0..n as u64)
        .into_par_iter()
        .map(|k| {
            let mut rng = Rng::new(0x5CE1E ^ k);
            let profile = if k % 2 == 0 {
                TwistProfile::Collective
            } else {
                TwistProfile::Cyclic
            };
            let amplitude = (-30.0 + 60.0 * rng.uniform()).to_radians();
            let blade = DeformedBlade::from_profile(&geometry, profile, amplitude);
            let truth = blade.twist_at(station);
            let mut frame = render_frame(&camera, &blade, &scene, station, 1000 + k);
            if !plain {
                composite(
                    &mut frame,
                    &scene,
                    row.backdrop,
                    &render_measurer,
                    &blade,
                    &mut rng,
                );
            }
            let result = measurer
                .measure(&frame, None)
                .map(|m| {
                    (
                        m.differential_twist_rad,
                        m.sigma_rad,
                        m.quality.residual_structure,
                    )
                })
                .map_err(|r| r.reason.to_string());
            (truth, result)
        })
        .collect();
    let errors: Vec<f64> = results
        .iter()
        .filter_map(|(t, r)| r.as_ref().ok().map(|(e, _, _)| (e - t).to_degrees()))
        .collect();
    let z: Vec<f64> = results
        .iter()
        .filter_map(|(t, r)| r.as_ref().ok().map(|(e, sigma, _)| (e - t) / sigma))
        .collect();
    let mut residuals: Vec<f64> = results
        .iter()
        .filter_map(|(_, r)| r.as_ref().ok().map(|(_, _, res)| *res))
        .collect();
    residuals.sort_by(f64::total_cmp);
    let residual = match (residuals.get(residuals.len() / 2), residuals.last()) {
        (Some(m), Some(x)) => format!("{m:.2} / {x:.2}"),
        _ => "-".to_string(),
    };
    let z_rms = (z.iter().map(|v| v * v).sum::<f64>() / z.len().max(1) as f64).sqrt();
    let valid = errors.len();
    let m = valid.max(1) as f64;
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / m).sqrt();
    let bias = errors.iter().sum::<f64>() / m;
    let max = errors.iter().fold(0.0f64, |a, e| a.max(e.abs()));
    let wrong = errors.iter().filter(|e| e.abs() > 0.05).count();
    let mut reasons: Vec<String> = results
        .iter()
        .filter_map(|(_, r)| {
            r.as_ref().err().map(|e| {
                e.split(|c: char| c.is_ascii_digit())
                    .next()
                    .unwrap_or(e)
                    .trim()
                    .to_string()
            })
        })
        .collect();
    reasons.sort();
    reasons.dedup();
    let (rms, bias, max, z_rms) = if valid > 0 {
        (
            format!("{rms:.4}"),
            format!("{bias:+.4}"),
            format!("{max:.4}"),
            format!("{z_rms:.2}"),
        )
    } else {
        ("-".into(), "-".into(), "-".into(), "-".into())
    };
    format!(
        "| {} | {valid}/{n} | {rms} | {bias} | {max} | {z_rms} | {residual} | {wrong} | {} |",
        row.label,
        if reasons.is_empty() {
            "-".to_string()
        } else {
            reasons.join("; ")
        }
    )
}

/// Add the backdrop to a noiseless frame and the sensor's noise to the sum.
fn composite(
    frame: &mut Frame,
    scene: &Scene,
    backdrop: Backdrop,
    measurer: &Measurer,
    blade: &DeformedBlade,
    rng: &mut Rng,
) {
    let sensor = scene.sensor;
    let membrane = scene.membrane_dn();
    let edges = measurer
        .camera
        .edge_pixels(&blade.edges_at(measurer.station_m));
    let (le, te) = (
        edges.leading_edge_px.expect("station in view"),
        edges.trailing_edge_px.expect("station in view"),
    );
    let centre = nalgebra::Point2::new(0.5 * (le.x + te.x), 0.5 * (le.y + te.y));
    // The leading edge's image direction toward the tip.
    let tip = {
        let far = measurer
            .camera
            .pixel_from_blade_unbounded(&blade.edges_at(measurer.station_m + 1.0).leading)
            .expect("in front");
        (far - le).normalize()
    };
    let stars: Vec<(f64, f64)> = match backdrop {
        Backdrop::Stars(n) => (0..n)
            .map(|_| {
                (
                    centre.x + 120.0 * (rng.uniform() - 0.5) * 2.0,
                    centre.y + 60.0 * (rng.uniform() - 0.5) * 2.0,
                )
            })
            .collect(),
        _ => Vec::new(),
    };
    let w = frame.width() as usize;
    let data: &mut [u16] = frame;
    for (i, px) in data.iter_mut().enumerate() {
        let (u, v) = ((i % w) as f64, (i / w) as f64);
        let blade_signal = (*px as f64 - sensor.dark_offset_dn).max(0.0);
        let coverage = (blade_signal / membrane).min(1.0);
        let behind = match backdrop {
            Backdrop::Plain => 0.0,
            Backdrop::Uniform(dn) => dn,
            Backdrop::Limb(dn, angle_deg) => {
                let (s, c) = angle_deg.to_radians().sin_cos();
                // Below the line through the station centre (larger v: toward the frame's bottom).
                let d = -(u - centre.x) * s + (v - centre.y) * c;
                dn * (0.5 + 0.5 * (d / 3.0).tanh())
            }
            Backdrop::Glint(radius, offset) => {
                let d = ((u - (le.x + offset)).powi(2) + (v - le.y).powi(2)).sqrt();
                if d < radius {
                    5000.0
                } else {
                    0.0
                }
            }
            Backdrop::Occluder(_) => 0.0,
            Backdrop::Stars(_) => stars
                .iter()
                .map(|(su, sv)| 400.0 * (-0.5 * ((u - su).powi(2) + (v - sv).powi(2)) / 0.64).exp())
                .sum(),
        };
        let mut signal = blade_signal + behind * (1.0 - coverage);
        if let Backdrop::Occluder(fraction) = backdrop {
            let d = nalgebra::Vector2::new(u - le.x, v - le.y);
            let along = d.dot(&tip);
            let across = d.x * tip.y - d.y * tip.x;
            if (0.0..=fraction * 30.0).contains(&along) && across.abs() < 40.0 {
                signal = 0.0;
            }
        }
        *px = sensor.sample(signal, rng);
    }
}

fn main() {
    let n = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(40);
    let estimator = std::env::args()
        .nth(2)
        .map_or(TwistEstimator::EdgeFit, |w| {
            TwistEstimator::from_word("ESTIMATOR", &w).unwrap_or_else(|e| {
                eprintln!("{e}");
                std::process::exit(2)
            })
        });
    let base = Scenario::default;
    let with = |f: &dyn Fn(&mut Scenario)| {
        let mut s = base();
        f(&mut s);
        s
    };
    let mut rows = vec![Row {
        label: "default scene".into(),
        scenario: base(),
        backdrop: Backdrop::Plain,
        untold: Untold::Nothing,
    }];
    rows.push(Row {
        label: "200 stars in the frame (the renderer's, none behind the blade)".into(),
        scenario: with(&|s| s.render.stars = 200),
        backdrop: Backdrop::Plain,
        untold: Untold::Nothing,
    });
    rows.push(Row {
        label: "30 stars within 60 px of the station, behind and beside the edges".into(),
        scenario: base(),
        backdrop: Backdrop::Stars(30),
        untold: Untold::Nothing,
    });
    for dn in [300.0, 900.0] {
        rows.push(Row {
            label: format!("sunlit Earth behind, {dn} DN (membrane 580)"),
            scenario: base(),
            backdrop: Backdrop::Uniform(dn),
            untold: Untold::Nothing,
        });
    }
    rows.push(Row {
        label: "Earth limb (900 DN) across the station, 20 deg".into(),
        scenario: base(),
        backdrop: Backdrop::Limb(900.0, 20.0),
        untold: Untold::Nothing,
    });
    rows.push(Row {
        label: "Sun glint (saturated, r 20 px) 40 px beside the leading edge".into(),
        scenario: base(),
        backdrop: Backdrop::Glint(20.0, 40.0),
        untold: Untold::Nothing,
    });
    for fraction in [0.3, 1.0] {
        rows.push(Row {
            label: format!(
                "unlit bar across the leading edge, its first {:.0} px from the station tipward",
                fraction * 30.0
            ),
            scenario: base(),
            backdrop: Backdrop::Occluder(fraction),
            untold: Untold::Nothing,
        });
    }
    for psf in [0.5, 1.0, 1.5, 2.0, 3.0] {
        rows.push(Row {
            label: format!("PSF sigma {psf} px (not told)"),
            scenario: with(&|s| s.render.psf_sigma_px = psf),
            backdrop: Backdrop::Plain,
            untold: Untold::Nothing,
        });
    }
    let distorted = |s: &mut Scenario| {
        s.camera.model = "camera-models/nanocam-c1u-distorted.toml".into();
    };
    rows.push(Row {
        label: "lens distortion of camera-models/nanocam-c1u-distorted.toml, known".into(),
        scenario: with(&distorted),
        backdrop: Backdrop::Plain,
        untold: Untold::Nothing,
    });
    rows.push(Row {
        label: "the same distortion, not told".into(),
        scenario: with(&distorted),
        backdrop: Backdrop::Plain,
        untold: Untold::Distortion,
    });
    for depth_mm in [3.0, 10.0] {
        rows.push(Row {
            label: format!("edge scallop {depth_mm} mm between rungs, modelled"),
            scenario: with(&|s| s.render.edge_scallop_m = depth_mm * 1e-3),
            backdrop: Backdrop::Plain,
            untold: Untold::Nothing,
        });
        rows.push(Row {
            label: format!("edge scallop {depth_mm} mm, not told"),
            scenario: with(&|s| s.render.edge_scallop_m = depth_mm * 1e-3),
            backdrop: Backdrop::Plain,
            untold: Untold::Scallop,
        });
    }
    println!(
        "| scene | valid | RMS (deg) | bias (deg) | max (deg) | RMS of error / sigma | residual structure (median / max) | wrong (> 0.05 deg) | rejections |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for row in &rows {
        println!("{}", run(row, n, estimator));
    }
}
