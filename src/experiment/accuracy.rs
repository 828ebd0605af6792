//! The measured resolution: a Monte Carlo of freshly rendered frames over twist (-45 to 45 deg),
//! collective- and cyclic-like profiles and random coning, each measured and compared with its
//! truth (`heliotwist resolution --measured`).

use rayon::prelude::*;
use serde::Serialize;

use crate::geometry::{BladeGeometry, DeformedBlade, TwistProfile, PHYSICAL_SOLAR_PRESSURE_1AU_PA};
use crate::measure::Prior;
use crate::render::noise::Rng;
use crate::render::{Frame, Renderer};
use crate::scenario::{Scenario, ScenarioError};

/// How the prior is chosen for each frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PriorMode {
    /// No prior: the pipeline starts from no twist and the scenario's coning, and searches.
    None,
    /// The truth perturbed by up to 2 deg and 2 % of the coning: a tracking loop's situation.
    NearTruth,
}

/// One frame's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trial {
    /// True differential twist (deg).
    pub true_deg: f64,
    /// Estimate (deg), if valid.
    pub estimate_deg: Option<f64>,
    /// Its standard error from the fit (deg), if valid.
    pub sigma_deg: Option<f64>,
    /// Whether the fallback search ran.
    pub fallback: bool,
    /// Why the frame was invalid.
    pub reason: Option<String>,
    /// Fit residual (px).
    pub residual_px: f64,
    /// Edge points used.
    pub edge_points: usize,
}

/// Monte Carlo summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AccuracyReport {
    /// Frames rendered.
    pub count: usize,
    /// Frames measured valid.
    pub valid: usize,
    /// RMS of estimate - truth over the valid frames (deg).
    pub measured_rms_deg: f64,
    /// Mean of estimate - truth (deg).
    pub measured_bias_deg: f64,
    /// Largest |estimate - truth| (deg).
    pub max_abs_error_deg: f64,
    /// Frames that needed the fallback search.
    pub fallbacks: usize,
    /// Variance of the z-scores (estimate - truth) / sigma over the valid frames: 1 when the
    /// reported uncertainty is honest.
    pub z_score_variance: f64,
    /// Mean reported sigma (deg).
    pub mean_sigma_deg: f64,
    /// How priors were chosen.
    pub prior: PriorMode,
    /// Every trial.
    #[serde(skip)]
    pub trials: Vec<Trial>,
}

/// Blade `k` of a study population: collective profiles for even `k`, cyclic for odd, the
/// amplitude uniform in +/-`amplitude_deg`, and the coning either `geometry`'s (`coning` 0) or
/// one from a solar pressure uniform in [0, `coning`] x the physical 1 AU pressure; the same
/// blade for the same `k` in every study (`examples/sigma_populations.rs`,
/// `examples/error_budget.rs`).
pub fn population_blade(
    geometry: &BladeGeometry,
    k: u64,
    amplitude_deg: f64,
    coning: f64,
) -> DeformedBlade {
    let mut rng = Rng::new(0x77E1E ^ k);
    let profile = if k.is_multiple_of(2) {
        TwistProfile::Collective
    } else {
        TwistProfile::Cyclic
    };
    let amplitude = (amplitude_deg * (2.0 * rng.uniform() - 1.0)).to_radians();
    let g = if coning > 0.0 {
        geometry.with_solar_pressure(PHYSICAL_SOLAR_PRESSURE_1AU_PA * coning * rng.uniform())
    } else {
        *geometry
    };
    DeformedBlade::from_profile(&g, profile, amplitude)
}

/// Render and measure `count` frames (seeded by `seed + k`), on all cores.
pub fn monte_carlo(
    scenario: &Scenario,
    count: usize,
    seed: u64,
    prior: PriorMode,
) -> Result<AccuracyReport, ScenarioError> {
    let measurer = scenario.measurer()?;
    let camera = &measurer.camera;
    let scene = scenario.scene(measurer.max_dn, true);
    let geometry = scenario.blade_geometry();
    let station = measurer.station_m;
    let trials: Vec<Trial> = (0..count as u64)
        .into_par_iter()
        .map_init(
            || {
                (
                    Renderer::new(),
                    Frame::new(camera.model.width_px, camera.model.height_px),
                )
            },
            |(renderer, frame), k| {
                let mut rng = Rng::new((seed + k) ^ 0xA076_1D64_78BD_642F);
                let profile = if k % 2 == 0 {
                    TwistProfile::Collective
                } else {
                    TwistProfile::Cyclic
                };
                let amplitude = (-45.0 + 90.0 * rng.uniform()).to_radians();
                let pressure = PHYSICAL_SOLAR_PRESSURE_1AU_PA * rng.uniform();
                let blade = DeformedBlade::from_profile(
                    &geometry.with_solar_pressure(pressure),
                    profile,
                    amplitude,
                );
                renderer.render_into(camera, &blade, &scene, station, seed + k, frame);
                let truth = blade.twist_at(station);
                let p = match prior {
                    PriorMode::None => None,
                    PriorMode::NearTruth => Some(Prior::new(
                        truth + (2.0 * rng.uniform() - 1.0) * 2f64.to_radians(),
                        pressure * (0.98 + 0.04 * rng.uniform()),
                    )),
                };
                let result = measurer.measure(frame, p);
                let quality = match &result {
                    Ok(m) => m.quality,
                    Err(r) => r.quality,
                };
                Trial {
                    true_deg: truth.to_degrees(),
                    estimate_deg: result
                        .as_ref()
                        .ok()
                        .map(|m| m.differential_twist_rad.to_degrees()),
                    sigma_deg: result.as_ref().ok().map(|m| m.sigma_rad.to_degrees()),
                    fallback: quality.fallback_used,
                    reason: result.as_ref().err().map(|r| r.reason.to_string()),
                    residual_px: quality.fit_residual_px,
                    edge_points: quality.edge_points,
                }
            },
        )
        .collect();
    let errors: Vec<f64> = trials
        .iter()
        .filter_map(|t| t.estimate_deg.map(|e| e - t.true_deg))
        .collect();
    let n = errors.len().max(1) as f64;
    Ok(AccuracyReport {
        count,
        valid: errors.len(),
        measured_rms_deg: (errors.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
        measured_bias_deg: errors.iter().sum::<f64>() / n,
        max_abs_error_deg: errors.iter().fold(0.0, |m, e| m.max(e.abs())),
        fallbacks: trials.iter().filter(|t| t.fallback).count(),
        z_score_variance: {
            let z: Vec<f64> = trials
                .iter()
                .filter_map(|t| Some((t.estimate_deg? - t.true_deg) / t.sigma_deg?))
                .collect();
            z.iter().map(|v| v * v).sum::<f64>() / z.len().max(1) as f64
        },
        mean_sigma_deg: {
            let s: Vec<f64> = trials.iter().filter_map(|t| t.sigma_deg).collect();
            s.iter().sum::<f64>() / s.len().max(1) as f64
        },
        prior,
        trials,
    })
}

/// The Cramer-Rao bound of the station's twist ([`crate::measure::crlb`]) for a static collective
/// of `twist_deg` in the scenario's scene, over the pixels the scenario's measurer reads; `None`
/// when the station's edges are not in the frame.
pub fn twist_bound(
    scenario: &Scenario,
    twist_deg: f64,
) -> Result<Option<crate::measure::crlb::TwistBound>, ScenarioError> {
    let camera = scenario.mounted_camera()?;
    let measurer = scenario.measurer()?;
    let blade = scenario.deformed_blade(TwistProfile::Collective, twist_deg.to_radians());
    let station = scenario.station_m();
    let prior = Prior::new(blade.twist_at(station), blade.coning.solar_pressure_pa);
    let Some(band) = measurer.read_band(prior) else {
        return Ok(None);
    };
    let scene = scenario.scene(camera.model.max_dn(), true);
    Ok(crate::measure::crlb::twist_bound(
        &camera, &blade, &scene, station, &band,
    ))
}
