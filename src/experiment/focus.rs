//! Where to focus the lens: for each focus distance and each station, the blur disc there, the
//! Cramer-Rao bound of the station's twist through that blur (`measure::crlb`, rendered with each
//! pixel's own defocus), and the twist measured on rendered frames; the focus that serves every
//! station best (`heliotwist resolution --focus`).
//!
//! The recommendation is the focus whose worst station is closest to what that station would get
//! from its own best focus: it minimises `max_s bound(f, s) / min_f' bound(f', s)` over the focus
//! grid.

use rayon::prelude::*;
use serde::Serialize;

use crate::geometry::{DeformedBlade, TwistProfile, PHYSICAL_SOLAR_PRESSURE_1AU_PA};
use crate::measure::Prior;
use crate::render::noise::Rng;
use crate::render::{Frame, Renderer};
use crate::scenario::{FocusDistance, Scenario, ScenarioError};

/// What the study covers.
#[derive(Debug, Clone)]
pub struct FocusPlan {
    /// The focus distances tried.
    pub focus: Vec<FocusDistance>,
    /// The stations (rungs of the dynamics model, 1 = root).
    pub rungs: Vec<usize>,
    /// Frames measured per focus and station (0: the bound alone).
    pub frames: usize,
    /// The collective twist (deg) the bound is taken at.
    pub twist_deg: f64,
    /// The frames' first seed.
    pub seed: u64,
}

/// One station at one focus.
#[derive(Debug, Clone, Serialize)]
pub struct FocusCell {
    /// Rung (1 = root).
    pub rung: usize,
    /// Span (m).
    pub station_m: f64,
    /// The blur disc's diameter at the station's centreline (px).
    pub disc_px: f64,
    /// The bound of the station's twist (deg), the shape and the coning as nuisance; null when
    /// the station's edges are not in the frame.
    pub crlb_deg: Option<f64>,
    /// RMS error of the measured twist over the valid frames (deg).
    pub measured_rms_deg: Option<f64>,
    /// Mean error (deg).
    pub measured_bias_deg: Option<f64>,
    /// Valid measurements of `frames`.
    pub valid: usize,
    /// Frames measured.
    pub frames: usize,
    /// The RMS over the bound.
    pub rms_over_bound: Option<f64>,
}

/// One focus distance: every station.
#[derive(Debug, Clone, Serialize)]
pub struct FocusRow {
    /// "infinity" or the distance in m.
    pub focus: String,
    /// The distance (m); null at infinity.
    pub focus_m: Option<f64>,
    /// The stations.
    pub cells: Vec<FocusCell>,
}

/// A station's own best focus.
#[derive(Debug, Clone, Serialize)]
pub struct StationBest {
    /// Rung (1 = root).
    pub rung: usize,
    /// Span (m).
    pub station_m: f64,
    /// The focus with the station's least bound.
    pub focus: String,
    /// That bound (deg).
    pub crlb_deg: f64,
}

/// The focus recommended for all the stations.
#[derive(Debug, Clone, Serialize)]
pub struct FocusRecommendation {
    /// "infinity" or the distance in m.
    pub focus: String,
    /// The distance (m); null at infinity.
    pub focus_m: Option<f64>,
    /// Each station's bound at this focus over its own best focus's, in the order of `stations`.
    pub ratio_to_best: Vec<f64>,
    /// The largest of them.
    pub worst_ratio: f64,
}

/// The study.
#[derive(Debug, Clone, Serialize)]
pub struct FocusStudy {
    /// The camera file's name.
    pub camera: String,
    /// The lens's f-number.
    pub f_number: f64,
    /// Its hyperfocal distance for a one-pixel disc (m).
    pub hyperfocal_m: f64,
    /// The collective (deg) the bound is taken at.
    pub twist_deg: f64,
    /// The rows, one per focus.
    pub rows: Vec<FocusRow>,
    /// Each station's own best focus.
    pub stations: Vec<StationBest>,
    /// The recommendation; null when some station has no bound at any focus.
    pub recommended: Option<FocusRecommendation>,
}

/// Run the study on `scenario`'s camera (its lens's f-number and everything else as the
/// scenario says), calling `progress` after each focus and station.
pub fn focus_study(
    scenario: &Scenario,
    plan: &FocusPlan,
    progress: impl Fn() + Sync,
) -> Result<FocusStudy, ScenarioError> {
    let mut probe = scenario.clone();
    probe.camera.focus_distance_m = Some(FocusDistance::Infinity);
    let camera = probe.mounted_camera()?;
    let aperture = probe.aperture().ok_or_else(|| {
        crate::validate::InvalidValue::new(
            "camera.f_number",
            "none",
            "an f-number: the camera file gives none (set [camera] f_number)",
        )
    })?;
    let mut rows = Vec::with_capacity(plan.focus.len());
    for &focus in &plan.focus {
        let mut cells = Vec::with_capacity(plan.rungs.len());
        for &rung in &plan.rungs {
            let mut s = scenario.clone();
            s.camera.focus_distance_m = Some(focus);
            s.sensing.station_rung = rung;
            cells.push(cell(&s, plan)?);
            progress();
        }
        rows.push(FocusRow {
            focus: focus.to_string(),
            focus_m: match focus {
                FocusDistance::Metres(m) => Some(m),
                FocusDistance::Infinity => None,
            },
            cells,
        });
    }
    let stations: Vec<StationBest> = plan
        .rungs
        .iter()
        .enumerate()
        .filter_map(|(k, &rung)| {
            let (row, bound) = rows
                .iter()
                .filter_map(|r| Some((r, r.cells[k].crlb_deg?)))
                .min_by(|a, b| a.1.total_cmp(&b.1))?;
            Some(StationBest {
                rung,
                station_m: row.cells[k].station_m,
                focus: row.focus.clone(),
                crlb_deg: bound,
            })
        })
        .collect();
    let recommended = (stations.len() == plan.rungs.len())
        .then(|| {
            rows.iter()
                .filter_map(|r| {
                    let ratio: Option<Vec<f64>> = r
                        .cells
                        .iter()
                        .zip(&stations)
                        .map(|(c, best)| Some(c.crlb_deg? / best.crlb_deg))
                        .collect();
                    let ratio = ratio?;
                    let worst = ratio.iter().cloned().fold(0.0, f64::max);
                    Some(FocusRecommendation {
                        focus: r.focus.clone(),
                        focus_m: r.focus_m,
                        ratio_to_best: ratio,
                        worst_ratio: worst,
                    })
                })
                .min_by(|a, b| a.worst_ratio.total_cmp(&b.worst_ratio))
        })
        .flatten();
    Ok(FocusStudy {
        camera: camera.model.name.clone(),
        f_number: aperture.f_number,
        hyperfocal_m: aperture.hyperfocal_m(&camera.model),
        twist_deg: plan.twist_deg,
        rows,
        stations,
        recommended,
    })
}

/// One station at one focus (the scenario holds both).
fn cell(s: &Scenario, plan: &FocusPlan) -> Result<FocusCell, ScenarioError> {
    let camera = s.mounted_camera()?;
    let station = s.station_m();
    let aperture = s
        .aperture()
        .expect("the study sets a focus and checked the f-number");
    let flat = s.deformed_blade(TwistProfile::Collective, 0.0);
    let depth = camera
        .mount
        .point_in_camera(&flat.point_in_blade(station, 0.0))
        .z;
    let bound = super::accuracy::twist_bound(s, plan.twist_deg)?;
    let measurer = s.measurer()?;
    let scene = s.scene(measurer.max_dn, true);
    let geometry = s.blade_geometry();
    let (w, h) = (camera.model.width_px, camera.model.height_px);
    let errors: Vec<Option<f64>> = (0..plan.frames as u64)
        .into_par_iter()
        .map_init(
            || (Renderer::new(), Frame::new(w, h)),
            |(renderer, frame), k| {
                let seed = plan.seed + k;
                let mut rng = Rng::new(seed ^ 0x5DEE_CE66_D1CE_4E5B);
                let profile = if k % 2 == 0 {
                    TwistProfile::Collective
                } else {
                    TwistProfile::Cyclic
                };
                let amplitude = (plan.twist_deg * (2.0 * rng.uniform() - 1.0)).to_radians();
                let pressure = PHYSICAL_SOLAR_PRESSURE_1AU_PA * rng.uniform();
                let blade = DeformedBlade::from_profile(
                    &geometry.with_solar_pressure(pressure),
                    profile,
                    amplitude,
                );
                let truth = blade.twist_at(station);
                // The loop's case: a prior near the truth, only the windows it reads rendered.
                let prior = Prior::new(
                    truth + (2.0 * rng.uniform() - 1.0) * 0.5f64.to_radians(),
                    pressure * (0.98 + 0.04 * rng.uniform()),
                );
                let windowed = measurer.read_rects(prior).and_then(|rects| {
                    renderer
                        .render_window_into(&camera, &blade, &scene, station, seed, &rects, frame);
                    measurer.measure_within(frame, prior, &rects)
                });
                let result = windowed.unwrap_or_else(|| {
                    renderer.render_into(&camera, &blade, &scene, station, seed, frame);
                    measurer.measure(frame, Some(prior))
                });
                result
                    .ok()
                    .map(|m| (m.differential_twist_rad - truth).to_degrees())
            },
        )
        .collect();
    let valid: Vec<f64> = errors.into_iter().flatten().collect();
    let n = valid.len();
    let rms = (n > 0).then(|| (valid.iter().map(|e| e * e).sum::<f64>() / n as f64).sqrt());
    let crlb_deg = bound.map(|b| b.sigma_rad.to_degrees());
    Ok(FocusCell {
        rung: s.sensing.station_rung,
        station_m: station,
        disc_px: 2.0 * aperture.disc_radius_px(&camera.model, depth),
        crlb_deg,
        measured_rms_deg: rms,
        measured_bias_deg: (n > 0).then(|| valid.iter().sum::<f64>() / n as f64),
        valid: n,
        frames: plan.frames,
        rms_over_bound: rms.zip(crlb_deg).map(|(r, b)| r / b),
    })
}

impl FocusStudy {
    /// The study as a table.
    pub fn to_table(&self) -> String {
        let mut out = format!(
            "Focus study: {} (f/{}, hyperfocal {:.0} m for a one-pixel disc); Cramer-Rao bound at {} deg collective, RMS of the measured twist\n",
            self.camera, self.f_number, self.hyperfocal_m, self.twist_deg
        );
        out.push_str(&format!("{:>10}", "focus"));
        for c in self.rows.first().map(|r| r.cells.as_slice()).unwrap_or(&[]) {
            out.push_str(&format!(
                " | rung {:>2} ({:5.1} m): disc px  bound deg    RMS deg  RMS/bound",
                c.rung, c.station_m
            ));
        }
        out.push('\n');
        let f = |v: Option<f64>, p: usize| v.map_or("-".to_string(), |v| format!("{v:.p$}"));
        for r in &self.rows {
            out.push_str(&format!("{:>10}", r.focus));
            for c in &r.cells {
                out.push_str(&format!(
                    " | {:>20.2} {:>10} {:>10} {:>10}",
                    c.disc_px,
                    f(c.crlb_deg, 5),
                    f(c.measured_rms_deg, 5),
                    f(c.rms_over_bound, 2)
                ));
            }
            out.push('\n');
        }
        for s in &self.stations {
            out.push_str(&format!(
                "rung {} ({:.1} m) alone: best at {} ({:.5} deg)\n",
                s.rung, s.station_m, s.focus, s.crlb_deg
            ));
        }
        match &self.recommended {
            Some(r) => out.push_str(&format!(
                "recommended focus: {} (each station's bound within {:.0} % of its own best: {})\n",
                r.focus,
                100.0 * (r.worst_ratio - 1.0),
                r.ratio_to_best
                    .iter()
                    .map(|x| format!("{x:.3}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
            None => out.push_str("no recommendation: some station has no bound at any focus\n"),
        }
        out
    }
}
