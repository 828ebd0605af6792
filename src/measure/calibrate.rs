//! Mount calibration: the camera's roll about its optical axis, estimated from a frame of a settled
//! (untwisted) blade.
//!
//! A roll of a few arc-minutes biases the twist tenfold beyond the measurement's noise (a 0.05 deg
//! roll gives -0.07 deg), and it is visible in every frame: rolling the camera turns the whole image
//! about the principal point, so the blade's two edge curves, from 8 m to the tip, lean. Along every
//! image row that crosses the blade the edges are located to sub-pixel precision (gradient peak of
//! the row, refined by a parabola through the logarithms of the three samples around it); the
//! projected edge curves of an untwisted, coned blade are then fitted to them by Gauss-Newton over
//! two parameters, the roll and the solar pressure behind the coning, through the same camera model
//! the renderer and the measurement use. The fit's covariance gives the roll's standard error.

use nalgebra::{Matrix2, Point2, Vector2};
use serde::Serialize;

use crate::camera::MountedCamera;
use crate::geometry::Coning;
use crate::render::Frame;

/// The roll found in one frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RollEstimate {
    /// The camera's roll on its mount (deg).
    pub roll_deg: f64,
    /// Its standard error from the fit's covariance (deg).
    pub sigma_deg: f64,
    /// The solar pressure of the fitted coning (Pa).
    pub solar_pressure_pa: f64,
    /// Image rows in which both edges were found.
    pub rows: usize,
    /// RMS horizontal residual of the edge points (px).
    pub residual_px: f64,
}

/// The roll of several frames together.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CombinedRoll {
    /// The inverse-variance mean of the frames' rolls (deg).
    pub roll_deg: f64,
    /// Its standard error (deg): the larger of the fits' (`1 / sqrt(sum w)`) and the frames'
    /// scatter about the mean (the standard error of the mean of their spread), so frames that
    /// disagree by more than their fits say are not averaged into false precision.
    pub sigma_deg: f64,
}

impl CombinedRoll {
    /// The inverse-variance mean of `estimates` (weights `1 / sigma^2`, a sigma below 1e-9 deg
    /// taken as 1e-9); None for no estimate.
    pub fn of(estimates: &[RollEstimate]) -> Option<Self> {
        if estimates.is_empty() {
            return None;
        }
        let w: Vec<f64> = estimates
            .iter()
            .map(|e| 1.0 / e.sigma_deg.max(1e-9).powi(2))
            .collect();
        let sum_w: f64 = w.iter().sum();
        let roll = estimates
            .iter()
            .zip(&w)
            .map(|(e, w)| e.roll_deg * w)
            .sum::<f64>()
            / sum_w;
        let n = estimates.len() as f64;
        let scatter = if estimates.len() > 1 {
            (estimates
                .iter()
                .map(|e| (e.roll_deg - roll).powi(2))
                .sum::<f64>()
                / (n - 1.0)
                / n)
                .sqrt()
        } else {
            0.0
        };
        Some(Self {
            roll_deg: roll,
            sigma_deg: (1.0 / sum_w.sqrt()).max(scatter),
        })
    }
}

/// Why a frame gives no roll.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    /// The frame's size is not the camera's.
    #[error("frame is {width} x {height} px; the camera is {expected_width} x {expected_height}")]
    WrongSize {
        /// Frame width.
        width: u32,
        /// Frame height.
        height: u32,
        /// Camera width.
        expected_width: u32,
        /// Camera height.
        expected_height: u32,
    },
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

/// Estimates the roll of `camera` (its mount's own roll is the starting point) from frames of an
/// untwisted blade of chord `chord_m` coned as `coning` (its solar pressure is the first guess).
#[derive(Debug, Clone)]
pub struct RollCalibrator {
    /// The camera; its mount's roll is replaced by the estimate.
    pub camera: MountedCamera,
    /// Chord (m).
    pub chord_m: f64,
    /// Coning template.
    pub coning: Coning,
    /// Nearest span used (m).
    pub near_span_m: f64,
    /// Half-width of the search for each edge around its predicted position (px).
    pub search_half_px: f64,
    /// Smallest step across an edge that counts (DN).
    pub min_contrast_dn: f64,
}

/// Samples along each edge curve.
const CURVE_SAMPLES: usize = 1500;

impl RollCalibrator {
    /// A calibrator for the camera and blade.
    pub fn new(camera: MountedCamera, chord_m: f64, coning: Coning) -> Self {
        Self {
            camera,
            chord_m,
            coning,
            near_span_m: 8.0,
            search_half_px: 25.0,
            min_contrast_dn: 60.0,
        }
    }

    /// The leading (right) and trailing (left) edge curves in pixels for roll and pressure.
    fn curves(&self, roll_rad: f64, pressure_pa: f64) -> [Vec<Point2<f64>>; 2] {
        let mut cam = self.camera.clone();
        cam.mount.roll_rad = roll_rad;
        let coning = Coning {
            solar_pressure_pa: pressure_pa,
            ..self.coning
        };
        let (a, b) = (1.0 / self.near_span_m, 1.0 / coning.span_m);
        let curve = |s_m: f64| {
            (0..=CURVE_SAMPLES)
                .filter_map(|k| {
                    let r = 1.0 / (a + (b - a) * k as f64 / CURVE_SAMPLES as f64);
                    cam.pixel_from_blade_unbounded(&coning.section_point(r, s_m, 0.0))
                        .ok()
                })
                .collect()
        };
        [curve(self.chord_m / 2.0), curve(-self.chord_m / 2.0)]
    }

    /// Estimate the roll from a frame of an untwisted blade.
    pub fn estimate(&self, frame: &Frame) -> Result<RollEstimate, CalibrationError> {
        let model = &self.camera.model;
        if frame.dimensions() != (model.width_px, model.height_px) {
            return Err(CalibrationError::WrongSize {
                width: frame.width(),
                height: frame.height(),
                expected_width: model.width_px,
                expected_height: model.height_px,
            });
        }
        let start = (self.camera.mount.roll_rad, self.coning.solar_pressure_pa);
        let [right, left] = self.curves(start.0, start.1);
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
        if rows.len() < 50 {
            return Err(CalibrationError::TooFewRows { rows: rows.len() });
        }
        // Gauss-Newton on (roll, pressure / 1e-6).
        let residuals = |roll: f64, p_scaled: f64| -> Option<Vec<f64>> {
            let [r, l] = self.curves(roll, (p_scaled * 1e-6).max(0.0));
            let mut out = Vec::with_capacity(2 * rows.len());
            for (v, ur, ul) in &rows {
                out.push(ur - u_at_row(&r, *v)?);
                out.push(ul - u_at_row(&l, *v)?);
            }
            Some(out)
        };
        let mut x = Vector2::new(start.0, start.1 * 1e6);
        let mut res = residuals(x[0], x[1]).ok_or(CalibrationError::FitFailed {
            residual_px: f64::NAN,
        })?;
        let mut jtj = Matrix2::zeros();
        for _ in 0..10 {
            let probe = [1e-5, 1e-3];
            let mut cols = Vec::new();
            for (j, h) in probe.iter().enumerate() {
                let mut xp = x;
                xp[j] += h;
                let rp = residuals(xp[0], xp[1]).ok_or(CalibrationError::FitFailed {
                    residual_px: f64::NAN,
                })?;
                cols.push(
                    rp.iter()
                        .zip(&res)
                        .map(|(a, b)| (a - b) / h)
                        .collect::<Vec<_>>(),
                );
            }
            jtj = Matrix2::zeros();
            let mut jtr = Vector2::zeros();
            for i in 0..res.len() {
                let g = Vector2::new(cols[0][i], cols[1][i]);
                jtj += g * g.transpose();
                jtr += g * res[i];
            }
            let Some(step) = jtj.lu().solve(&(-jtr)) else {
                break;
            };
            x += step;
            x[1] = x[1].max(0.0);
            res = residuals(x[0], x[1]).ok_or(CalibrationError::FitFailed {
                residual_px: f64::NAN,
            })?;
            if step[0].abs() < 1e-9 && step[1].abs() < 1e-6 {
                break;
            }
        }
        let n = res.len() as f64;
        let rms = (res.iter().map(|r| r * r).sum::<f64>() / n).sqrt();
        if rms.is_nan() || rms >= 1.0 {
            return Err(CalibrationError::FitFailed { residual_px: rms });
        }
        let variance = rms * rms * n / (n - 2.0);
        let cov = jtj.try_inverse().unwrap_or_else(Matrix2::zeros) * variance;
        Ok(RollEstimate {
            roll_deg: x[0].to_degrees(),
            sigma_deg: cov[(0, 0)].max(0.0).sqrt().to_degrees(),
            solar_pressure_pa: x[1] * 1e-6,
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

    fn estimate(roll_deg: f64, sigma_deg: f64) -> RollEstimate {
        RollEstimate {
            roll_deg,
            sigma_deg,
            solar_pressure_pa: 0.0,
            rows: 100,
            residual_px: 0.1,
        }
    }

    /// Two frames of sigmas 1 and 2: weights 1 and 1/4, mean (1 * 0 + 0.25 * 1) / 1.25 = 0.2,
    /// the fits' sigma 1 / sqrt(1.25) = 0.894; their scatter about 0.2,
    /// sqrt((0.04 + 0.64) / 1 / 2) = 0.583, is smaller, so the fits' sigma stands. Frames that
    /// disagree by 10 sigma take the scatter instead.
    #[test]
    fn the_combined_roll_is_the_inverse_variance_mean() {
        let c = CombinedRoll::of(&[estimate(0.0, 1.0), estimate(1.0, 2.0)]).expect("two");
        assert!((c.roll_deg - 0.2).abs() < 1e-12);
        assert!((c.sigma_deg - 1.25f64.sqrt().recip()).abs() < 1e-12);
        let c = CombinedRoll::of(&[estimate(0.0, 0.01), estimate(0.2, 0.01)]).expect("two");
        assert!((c.roll_deg - 0.1).abs() < 1e-12);
        // Scatter sqrt((0.01 + 0.01) / 1 / 2) = 0.1 against the fits' 0.01 / sqrt(2).
        assert!((c.sigma_deg - 0.1).abs() < 1e-12);
        assert_eq!(CombinedRoll::of(&[]), None);
    }
}
