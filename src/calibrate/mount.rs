//! Mount calibration: the camera's roll, yaw and tilt on its mount, estimated from a frame of a
//! blade in a known state (settled and untwisted, or a known static twist).
//!
//! A roll of a few arc-minutes biases the twist tenfold beyond the measurement's noise (a 0.05 deg
//! roll gives -0.07 deg), and it is visible in every frame: rolling the camera turns the whole image
//! about the principal point, so the blade's two edge curves, from 8 m to the tip, lean. Along every
//! image row that crosses the blade the edges are located to sub-pixel precision (gradient peak of
//! the row, refined by a parabola through the logarithms of the three samples around it); the
//! projected edge curves of an untwisted, coned blade are then fitted to them by Gauss-Newton over
//! the roll, the yaw, the tilt and the solar pressure behind the coning, through the same camera
//! model the renderer and the measurement use. The fit's covariance gives each one's standard error
//! and their correlations.
//!
//! # What one frame tells and what it cannot
//!
//! * A yaw moves the whole image sideways: the two edges, converging toward the vanishing point
//!   with opposite slopes, move apart at every row exactly as a twist growing from the root moves
//!   them. So the yaw is found only against a known twist (the reference frame's), and a frame's
//!   twist only against a known yaw: calibrate on a reference, then measure.
//! * The principal point is not fitted: a principal point off by d px sideways is, to first
//!   order, the same image as a yaw of atan(d / fx), and d px vertically the same as a tilt of
//!   atan(d / fy). The fitted yaw and tilt carry the lens calibration's principal-point error with
//!   them, which is what the twist needs.
//! * Tilt and coning both move the edges vertically; the fit separates them by their different
//!   growth along the span, and its covariance says how well.

use nalgebra::{DMatrix, DVector, Point2};
use serde::Serialize;

use crate::camera::MountedCamera;
use crate::geometry::{Coning, TwistProfile};
use crate::measure::WrongSize;
use crate::render::Frame;

/// The mount found in one frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MountEstimate {
    /// The camera's roll on its mount (deg).
    pub roll_deg: f64,
    /// Its standard error from the fit's covariance (deg); 0 when held.
    pub roll_sigma_deg: f64,
    /// The camera's yaw on its mount (deg).
    pub yaw_deg: f64,
    /// Its standard error (deg); 0 when held.
    pub yaw_sigma_deg: f64,
    /// The mount's tilt (deg).
    pub tilt_deg: f64,
    /// Its standard error (deg); 0 when held.
    pub tilt_sigma_deg: f64,
    /// Correlation coefficients of (roll, yaw, tilt, solar pressure), row by row (0 for a held
    /// parameter).
    pub correlation: [[f64; 4]; 4],
    /// The solar pressure of the fitted coning (Pa).
    pub solar_pressure_pa: f64,
    /// Image rows in which both edges were found.
    pub rows: usize,
    /// RMS horizontal residual of the edge points (px).
    pub residual_px: f64,
}

/// One value of several frames together.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Combined {
    /// The inverse-variance mean of the frames' values (deg).
    pub value_deg: f64,
    /// Its standard error (deg): the larger of the fits' (`1 / sqrt(sum w)`) and the frames'
    /// scatter about the mean (the standard error of the mean of their spread), so frames that
    /// disagree by more than their fits say are not averaged into false precision.
    pub sigma_deg: f64,
}

impl Combined {
    /// The inverse-variance mean of `(value, sigma)` pairs (weights `1 / sigma^2`, a sigma below
    /// 1e-9 deg taken as 1e-9); None for none.
    pub fn of(estimates: &[(f64, f64)]) -> Option<Self> {
        if estimates.is_empty() {
            return None;
        }
        let w: Vec<f64> = estimates
            .iter()
            .map(|(_, s)| 1.0 / s.max(1e-9).powi(2))
            .collect();
        let sum_w: f64 = w.iter().sum();
        let mean = estimates
            .iter()
            .zip(&w)
            .map(|((v, _), w)| v * w)
            .sum::<f64>()
            / sum_w;
        let n = estimates.len() as f64;
        let scatter = if estimates.len() > 1 {
            (estimates
                .iter()
                .map(|(v, _)| (v - mean).powi(2))
                .sum::<f64>()
                / (n - 1.0)
                / n)
                .sqrt()
        } else {
            0.0
        };
        Some(Self {
            value_deg: mean,
            sigma_deg: (1.0 / sum_w.sqrt()).max(scatter),
        })
    }
}

/// Which mount parameters a calibration fits (the others held at the camera's values).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct MountFit {
    /// Fit the roll.
    pub roll: bool,
    /// Fit the yaw (needs the reference's twist to be known: see the module doc).
    pub yaw: bool,
    /// Fit the tilt.
    pub tilt: bool,
}

impl Default for MountFit {
    fn default() -> Self {
        Self {
            roll: true,
            yaw: true,
            tilt: true,
        }
    }
}

/// The reference frame's known twist: a static profile and its amplitude (as `render --profile
/// --twist-deg` draws it); untwisted by default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ReferenceTwist {
    /// The profile's shape.
    pub profile: TwistProfile,
    /// Its amplitude (rad).
    pub amplitude_rad: f64,
}

/// Why a frame gives no mount.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    /// The frame's size is not the camera's.
    #[error(transparent)]
    WrongSize(WrongSize),
    /// Too few rows with both edges: no blade, or not where the camera model puts it.
    #[error("both blade edges found in only {rows} image rows (need 50): no blade in view, or far from where the model puts it")]
    TooFewRows {
        /// Rows found.
        rows: usize,
    },
    /// The fit did not converge.
    #[error("the edge fit did not converge (RMS residual {residual_px:.2} px)")]
    FitFailed {
        /// RMS residual (px).
        residual_px: f64,
    },
}

/// Estimates the mount of `camera` (its mount is the starting point) from frames of a blade of
/// chord `chord_m` coned as `coning` (its solar pressure is the first guess) and twisted as
/// `reference` (untwisted by default).
#[derive(Debug, Clone)]
pub struct MountCalibrator {
    /// The camera; its mount's fitted parameters are replaced by the estimate.
    pub camera: MountedCamera,
    /// What is fitted.
    pub fit: MountFit,
    /// The reference frames' known twist.
    pub reference: ReferenceTwist,
    /// Chord (m).
    pub chord_m: f64,
    /// Coning template.
    pub coning: Coning,
    /// Nearest span used (m).
    pub near_span_m: f64,
    /// How each row's edge is located: the gradient's peak (a sharp edge) or, for a defocused
    /// lens, its centroid.
    pub locator: RowLocator,
    /// With a defocused lens: the scene and blade the frames were made in, to take out what the
    /// row locator reads off a noiseless render of the reference at the starting mount (the
    /// disc's change along the edge moves each row's edge by a fraction of a pixel;
    /// [`MountCalibrator::for_scene`]).
    pub row_bias: Option<(crate::render::Scene, crate::geometry::BladeGeometry)>,
    /// Half-width of the search for each edge around its predicted position (px).
    pub search_half_px: f64,
    /// Smallest step across an edge that counts (DN).
    pub min_contrast_dn: f64,
}

/// Samples along each edge curve.
const CURVE_SAMPLES: usize = 1500;

/// How a row's edge is located.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowLocator {
    /// The gradient's peak, by a parabola through the log of its three largest samples: exact for
    /// a Gaussian-blurred step (the pinhole camera's frames).
    GradientPeak,
    /// The gradient's centroid over its lobe (where it stays above a tenth of its peak, and a
    /// pixel more): any symmetric blur, as a lens's defocus disc is, puts it on the edge; the
    /// peak of a disc's flat-topped gradient does not say where it is.
    Centroid,
}

/// The mount parameters of the fit's vector: roll, yaw, tilt (rad) and solar pressure (uPa).
type MountVector = [f64; 4];

/// Finite-difference steps of the four parameters.
const PROBE: MountVector = [1e-5, 1e-6, 1e-5, 1e-3];

impl MountCalibrator {
    /// A calibrator for the camera and blade: roll, yaw and tilt fitted, an untwisted reference.
    pub fn new(camera: MountedCamera, chord_m: f64, coning: Coning) -> Self {
        Self {
            camera,
            fit: MountFit::default(),
            reference: ReferenceTwist {
                profile: TwistProfile::Uniform,
                amplitude_rad: 0.0,
            },
            chord_m,
            coning,
            near_span_m: 8.0,
            locator: RowLocator::GradientPeak,
            row_bias: None,
            search_half_px: 25.0,
            min_contrast_dn: 60.0,
        }
    }

    /// For frames of `scene` (blade `geometry`): with a lens focus in the scene (its `aperture`),
    /// each row's edge by the gradient's centroid, less what the locator reads off a noiseless
    /// render of the reference ([`MountCalibrator::row_bias`]); a pinhole scene leaves the
    /// calibrator as it is.
    pub fn for_scene(
        mut self,
        scene: &crate::render::Scene,
        geometry: &crate::geometry::BladeGeometry,
    ) -> Self {
        if scene.aperture.is_some() {
            self.locator = RowLocator::Centroid;
            self.row_bias = Some((*scene, *geometry));
        }
        self
    }

    /// The leading (right) and trailing (left) edge curves in pixels for a mount and pressure.
    fn curves(&self, x: &MountVector) -> [Vec<Point2<f64>>; 2] {
        let mut cam = self.camera.clone();
        cam.mount.roll_rad = x[0];
        cam.mount.yaw_rad = x[1];
        cam.mount.tilt_rad = x[2];
        let coning = Coning {
            solar_pressure_pa: (x[3] * 1e-6).max(0.0),
            ..self.coning
        };
        let twist = |r: f64| {
            self.reference
                .profile
                .twist_rad(r / coning.span_m, self.reference.amplitude_rad)
        };
        let (a, b) = (1.0 / self.near_span_m, 1.0 / coning.span_m);
        let curve = |s_m: f64| {
            (0..=CURVE_SAMPLES)
                .filter_map(|k| {
                    let r = 1.0 / (a + (b - a) * k as f64 / CURVE_SAMPLES as f64);
                    cam.pixel_from_blade_unbounded(&coning.section_point(r, s_m, twist(r)))
                        .ok()
                })
                .collect()
        };
        [curve(self.chord_m / 2.0), curve(-self.chord_m / 2.0)]
    }

    /// Estimate the mount from a frame of the reference blade.
    pub fn estimate(&self, frame: &Frame) -> Result<MountEstimate, CalibrationError> {
        let model = &self.camera.model;
        if let Some(wrong) = WrongSize::check(frame.dimensions(), (model.width_px, model.height_px))
        {
            return Err(CalibrationError::WrongSize(wrong));
        }
        let m = &self.camera.mount;
        let start: MountVector = [
            m.roll_rad,
            m.yaw_rad,
            m.tilt_rad,
            self.coning.solar_pressure_pa * 1e6,
        ];
        // The edges are searched for near where the current mount puts them, so a mount far from
        // the nominal one (a tilt of 0.05 deg is 10 px) is found in passes: fit, search again
        // around the fitted curves, refit, until the rows no longer change.
        let bias = self.locator_bias(&start);
        let mut x = start;
        let mut estimate = None;
        for _ in 0..4 {
            let mut rows = self.edge_rows(frame, &x);
            if let Some(bias) = &bias {
                rows = rows
                    .into_iter()
                    .filter_map(|(v, r, l)| {
                        let (br, bl) = bias.get(&(v as u32))?;
                        Some((v, r - br, l - bl))
                    })
                    .collect();
            }
            if rows.len() < 50 {
                return Err(CalibrationError::TooFewRows { rows: rows.len() });
            }
            let e = self.fit_rows(&rows, x)?;
            let next: MountVector = [
                e.roll_deg.to_radians(),
                e.yaw_deg.to_radians(),
                e.tilt_deg.to_radians(),
                e.solar_pressure_pa * 1e6,
            ];
            let moved_px = (next[1] - x[1]).abs().max((next[2] - x[2]).abs()) * model.fx
                + (next[0] - x[0]).abs() * model.width_px as f64;
            x = next;
            estimate = Some(e);
            if moved_px < 0.5 {
                break;
            }
        }
        estimate.ok_or(CalibrationError::TooFewRows { rows: 0 })
    }

    /// Per row, what the locator reads off a noiseless render of the reference blade through
    /// mount `x` beyond the model's edge curves (right, left; px); none without `row_bias`.
    fn locator_bias(&self, x: &MountVector) -> Option<std::collections::HashMap<u32, (f64, f64)>> {
        let (scene, geometry) = self.row_bias.as_ref()?;
        let mut camera = self.camera.clone();
        camera.mount.roll_rad = x[0];
        camera.mount.yaw_rad = x[1];
        camera.mount.tilt_rad = x[2];
        let blade = crate::geometry::DeformedBlade::from_profile(
            &geometry.with_solar_pressure(x[3] * 1e-6),
            self.reference.profile,
            self.reference.amplitude_rad,
        );
        let scene = crate::render::Scene {
            noise: false,
            stars: 0,
            ..*scene
        };
        // The reference has no station: put the batten beyond the tip.
        let render =
            crate::render::render_frame(&camera, &blade, &scene, 2.0 * geometry.coning.span_m, 0);
        let [right, left] = self.curves(x);
        Some(
            self.edge_rows(&render, x)
                .into_iter()
                .filter_map(|(v, r, l)| {
                    Some((
                        v as u32,
                        (r - u_at_row(&right, v)?, l - u_at_row(&left, v)?),
                    ))
                })
                .collect(),
        )
    }

    /// The rows crossing both edge curves of mount `x` and the sub-pixel edges found in each
    /// within the search window: (v, right edge u, left edge u).
    fn edge_rows(&self, frame: &Frame, x: &MountVector) -> Vec<(f64, f64, f64)> {
        let model = &self.camera.model;
        let [right, left] = self.curves(x);
        // Rows well inside both curves' extent, so a fit's small changes of roll and coning still
        // cross every one of them.
        let extent = |c: &[Point2<f64>]| {
            c.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                    (a.min(p.y), b.max(p.y))
                })
        };
        let ((r0, r1), (l0, l1)) = (extent(&right), extent(&left));
        let (v_lo, v_hi) = (r0.max(l0) + 10.0, r1.min(l1) - 10.0);
        let mut rows = Vec::new();
        for v in 0..model.height_px {
            let vf = v as f64;
            if vf < v_lo || vf > v_hi {
                continue;
            }
            let (Some(ur), Some(ul)) = (u_at_row(&right, vf), u_at_row(&left, vf)) else {
                continue;
            };
            if ur - ul < 8.0 {
                continue;
            }
            let found_r = self.edge_in_row(frame, v, ur, -1.0);
            let found_l = self.edge_in_row(frame, v, ul, 1.0);
            if let (Some(r), Some(l)) = (found_r, found_l) {
                rows.push((vf, r, l));
            }
        }
        rows
    }

    /// Gauss-Newton over the fitted parameters (and always the pressure) on the rows' edges.
    fn fit_rows(
        &self,
        rows: &[(f64, f64, f64)],
        start: MountVector,
    ) -> Result<MountEstimate, CalibrationError> {
        self.fit_rows_once(rows, start, false)
    }

    /// [`MountCalibrator::fit_rows`]; `refit` once the outlying rows are out.
    fn fit_rows_once(
        &self,
        rows: &[(f64, f64, f64)],
        start: MountVector,
        refit: bool,
    ) -> Result<MountEstimate, CalibrationError> {
        let failed = |residual_px: f64| CalibrationError::FitFailed { residual_px };
        let residuals = |x: &MountVector| -> Option<Vec<f64>> {
            let [r, l] = self.curves(x);
            let mut out = Vec::with_capacity(2 * rows.len());
            for (v, ur, ul) in rows {
                out.push(ur - u_at_row(&r, *v)?);
                out.push(ul - u_at_row(&l, *v)?);
            }
            Some(out)
        };
        let free: Vec<usize> = [self.fit.roll, self.fit.yaw, self.fit.tilt, true]
            .iter()
            .enumerate()
            .filter_map(|(i, f)| f.then_some(i))
            .collect();
        let k = free.len();
        let mut x = start;
        let mut res = residuals(&x).ok_or(failed(f64::NAN))?;
        let mut jtj = DMatrix::<f64>::zeros(k, k);
        for _ in 0..12 {
            let mut jac = DMatrix::<f64>::zeros(res.len(), k);
            for (c, &j) in free.iter().enumerate() {
                let mut xp = x;
                xp[j] += PROBE[j];
                let rp = residuals(&xp).ok_or(failed(f64::NAN))?;
                for (i, (a, b)) in rp.iter().zip(&res).enumerate() {
                    jac[(i, c)] = (a - b) / PROBE[j];
                }
            }
            jtj = jac.transpose() * &jac;
            let jtr = jac.transpose() * DVector::from_column_slice(&res);
            let Some(step) = jtj.clone().lu().solve(&(-jtr)) else {
                break;
            };
            for (c, &j) in free.iter().enumerate() {
                x[j] += step[c];
            }
            x[3] = x[3].max(0.0);
            res = residuals(&x).ok_or(failed(f64::NAN))?;
            let small = free
                .iter()
                .enumerate()
                .all(|(c, &j)| step[c].abs() < PROBE[j] * 1e-3);
            if small {
                break;
            }
        }
        let n = res.len() as f64;
        if self.locator == RowLocator::Centroid && !refit {
            // A defocused near blade's rows are noisy (a 26 px disc's gradient is a few DN a
            // pixel): rows off by more than 4 robust sigmas (1.4826 median absolute residual,
            // at least 0.5 px) are left out and the fit is made again once.
            let mut abs: Vec<f64> = res.iter().map(|r| r.abs()).collect();
            abs.sort_by(f64::total_cmp);
            let limit = (4.0 * 1.4826 * abs[abs.len() / 2]).max(0.5);
            let kept: Vec<(f64, f64, f64)> = rows
                .iter()
                .enumerate()
                .filter(|(k, _)| res[2 * k].abs() <= limit && res[2 * k + 1].abs() <= limit)
                .map(|(_, r)| *r)
                .collect();
            if kept.len() < rows.len() && kept.len() >= 50 {
                return self.fit_rows_once(&kept, x, true);
            }
        }
        let rms = (res.iter().map(|r| r * r).sum::<f64>() / n).sqrt();
        if rms.is_nan() || rms >= 1.0 {
            return Err(failed(rms));
        }
        let variance = rms * rms * n / (n - k as f64);
        let cov = jtj.try_inverse().unwrap_or_else(|| DMatrix::zeros(k, k)) * variance;
        let mut sigma = [0.0; 4];
        let mut correlation = [[0.0; 4]; 4];
        for (a, &i) in free.iter().enumerate() {
            sigma[i] = cov[(a, a)].max(0.0).sqrt();
            for (b, &j) in free.iter().enumerate() {
                let d = (cov[(a, a)] * cov[(b, b)]).sqrt();
                correlation[i][j] = if d > 0.0 { cov[(a, b)] / d } else { 0.0 };
            }
        }
        Ok(MountEstimate {
            roll_deg: x[0].to_degrees(),
            roll_sigma_deg: sigma[0].to_degrees(),
            yaw_deg: x[1].to_degrees(),
            yaw_sigma_deg: sigma[1].to_degrees(),
            tilt_deg: x[2].to_degrees(),
            tilt_sigma_deg: sigma[2].to_degrees(),
            correlation,
            solar_pressure_pa: x[3] * 1e-6,
            rows: rows.len(),
            residual_px: rms,
        })
    }

    /// The sub-pixel column of an edge in row `v` near `u_pred`: the extremum of the row's
    /// gradient with `sign` (+1: intensity rising with u, the left edge; -1: falling, the right).
    fn edge_in_row(&self, frame: &Frame, v: u32, u_pred: f64, sign: f64) -> Option<f64> {
        let w = frame.width() as i64;
        let lo = (u_pred - self.search_half_px).floor() as i64;
        let hi = (u_pred + self.search_half_px).ceil() as i64;
        if lo < 2 || hi > w - 3 {
            return None;
        }
        let row = &frame.as_raw()[(v as usize) * w as usize..(v as usize + 1) * w as usize];
        let at = |u: i64| row[u as usize] as f64;
        let grad = |u: i64| sign * (at(u + 1) - at(u - 1)) / 2.0;
        let (best, gmax) = (lo..=hi)
            .map(|u| (u, grad(u)))
            .fold(
                (lo, f64::NEG_INFINITY),
                |b, c| if c.1 > b.1 { c } else { b },
            );
        // The step across the edge: the mean 3 to 6 px either side.
        let side = |d: i64| (3..=6).map(|k| at(best + d * k)).sum::<f64>() / 4.0;
        if best - 7 < 0 || best + 7 >= w || sign * (side(1) - side(-1)) < self.min_contrast_dn {
            return None;
        }
        if self.locator == RowLocator::Centroid {
            // The lobe may reach past the search window (a 26 px disc at 8 m).
            let floor = 0.1 * gmax;
            let (mut a, mut b) = (best, best);
            while a - 1 > (best - 40).max(2) && grad(a - 1) > floor {
                a -= 1;
            }
            while b + 1 < (best + 40).min(w - 3) && grad(b + 1) > floor {
                b += 1;
            }
            let (a, b) = ((a - 1).max(2), (b + 1).min(w - 3));
            let (mut sum, mut moment) = (0.0, 0.0);
            for u in a..=b {
                let g = grad(u).max(0.0);
                sum += g;
                moment += g * u as f64;
            }
            return (sum > 0.0).then(|| moment / sum);
        }
        let (ga, gb, gc) = (grad(best - 1), gmax, grad(best + 1));
        if ga <= 0.0 || gc <= 0.0 {
            return None;
        }
        let (la, lb, lc) = (ga.ln(), gb.ln(), gc.ln());
        let denom = la - 2.0 * lb + lc;
        if denom >= 0.0 {
            return None;
        }
        Some(best as f64 + (0.5 * (la - lc) / denom).clamp(-0.5, 0.5))
    }
}

/// The column at which a polyline (monotonic in v) crosses row `v`, by linear interpolation.
fn u_at_row(curve: &[Point2<f64>], v: f64) -> Option<f64> {
    curve.windows(2).find_map(|s| {
        let (a, b) = (s[0], s[1]);
        let (lo, hi) = (a.y.min(b.y), a.y.max(b.y));
        (v >= lo && v <= hi && hi > lo).then(|| a.x + (b.x - a.x) * (v - a.y) / (b.y - a.y))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two frames of sigmas 1 and 2: weights 1 and 1/4, mean (1 * 0 + 0.25 * 1) / 1.25 = 0.2,
    /// the fits' sigma 1 / sqrt(1.25) = 0.894; their scatter about 0.2,
    /// sqrt((0.04 + 0.64) / 1 / 2) = 0.583, is smaller, so the fits' sigma stands. Frames that
    /// disagree by 10 sigma take the scatter instead.
    #[test]
    fn the_combined_value_is_the_inverse_variance_mean() {
        let c = Combined::of(&[(0.0, 1.0), (1.0, 2.0)]).expect("two");
        assert!((c.value_deg - 0.2).abs() < 1e-12);
        assert!((c.sigma_deg - 1.25f64.sqrt().recip()).abs() < 1e-12);
        let c = Combined::of(&[(0.0, 0.01), (0.2, 0.01)]).expect("two");
        assert!((c.value_deg - 0.1).abs() < 1e-12);
        // Scatter sqrt((0.01 + 0.01) / 1 / 2) = 0.1 against the fits' 0.01 / sqrt(2).
        assert!((c.sigma_deg - 0.1).abs() < 1e-12);
        assert_eq!(Combined::of(&[]), None);
    }
}
