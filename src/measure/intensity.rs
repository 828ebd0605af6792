//! The intensity fit (issue 25, item 6): the station's twist from the pixels' intensities
//! themselves, the estimator the Cramer-Rao bound ([`super::crlb`]) assumes.
//!
//! The edge fit ([`super::pipeline`]) reduces each profile to one sub-pixel point and fits the
//! model's edge curves to those points; it reaches 1.5-1.6 times the bound, because a point from
//! a +/-1.5 px gradient-peak fit weighs the edge's blurred profile otherwise than the noise does.
//! This fit starts from the edge fit's parameters and compares every pixel the measurement
//! reads (within 6 px of either edge over the edge fit's span, [`Measurer::read_band`]) with
//! the blade rendered there by the renderer's own exact-coverage, pixel-integrated, PSF-blurred
//! model ([`crate::render::Renderer::signal_within`]): the pixel's mean is
//! `dark + b + a S_p(theta, g, k, t, p_n; sigma_psf)`, the edge fit's five geometric parameters
//! with three nuisance ones (the PSF's sigma, a gain `a` on the blade's signal, an offset `b` on
//! the background), weighted by the sensor's noise model (`a S / gain + read^2 + 1/12`).
//! Gauss-Newton: the rendered columns of the Jacobian by central differences at the start and
//! again after the first step (the largest: the photometry moves there), the chord iteration
//! after that, each iteration's residuals rendered afresh; pixels more than [`GATE_SIGMAS`]
//! from the model after the first step (a star, a hot pixel) are left out. Its sigma is
//! `sqrt((F^-1)_00)` of the information it used, widened by the root of the reduced chi^2 when
//! that is above 1 (pixels the model does not quite describe: another pixel filter).
//!
//! It needs what the edge fit does not: the blade's appearance ([`IntensityModel`]: the scene's
//! signals, edge tapes, batten, scallop, the sensor's noise), which is why it is an option
//! (`[sensing] twist_estimator = "intensity-fit"`), not the default; the frames it has been
//! checked on are in docs/validation/measurement.md, "The resolution limit".

use nalgebra::{Point2, SMatrix, SVector};

use super::estimate::{
    IntensityFailure, IntensityFit, IntensityOutcome, Systematic, TwistMeasurement,
};
use super::model::Measurer;
use super::reads::ReadBand;
use super::sample::ReadLimit;
pub use super::types::IntensityModel;
use super::types::{Params, TwistEstimator, PRESSURE_SCALE};
use crate::geometry::DeformedBlade;
use crate::render::noise::SensorNoise;
use crate::render::{Frame, Rect, Renderer};

/// The fit's parameters: the five geometric ones of the edge fit (the pressure in units of
/// [`PRESSURE_SCALE`]), the response correction's side weight, and the photometric gain and
/// offset.
const N: usize = 8;
/// The rendered (geometric) parameters come first.
const GEOMETRIC: usize = 5;
/// Where the response correction, the gain and the offset sit in the parameters.
const SIDE: usize = 5;
const GAIN: usize = 6;
const OFFSET: usize = 7;

/// Finite-difference steps of the rendered parameters: twist (rad), gradient (rad/m),
/// curvature (rad/m^2), third derivative (rad/m^3), pressure (units of `PRESSURE_SCALE` Pa): the
/// bound's ([`super::crlb`]).
const STEPS: [f64; GEOMETRIC] = [1e-4, 1e-5, 1e-6, 1e-7, 1e-8 / PRESSURE_SCALE];

/// The twist's last step at convergence (rad): 6e-7 deg, 1/2000 of the noise.
const CONVERGED_RAD: f64 = 1e-8;

/// A pixel further than this many of its own standard deviations from the model after the first
/// step is left out (a star, a hot pixel): at 5, one noise pixel in 1.7 million.
pub const GATE_SIGMAS: f64 = 5.0;

/// Iterations at most; the twist settles to 1e-9 rad in two or three.
const MAX_ITERATIONS: usize = 10;

/// The largest move of the twist from the edge fit's the intensity fit is believed for (rad,
/// 0.05 deg: 20 times the edge fit's noise at the default scene). A larger one means the pixels
/// are not the model's (another blade appearance, a PSF the scene does not have).
pub const MAX_MOVE_RAD: f64 = 0.05 * std::f64::consts::PI / 180.0;

/// The pixels the fit reads: the frame's values, rectangle after rectangle, row-major (the order
/// of [`Renderer::signal_within`]).
fn frame_values(frame: &Frame, rects: &[Rect]) -> Vec<f64> {
    let (w, h) = frame.dimensions();
    let data = frame.as_raw();
    rects
        .iter()
        .flat_map(|r| {
            let r = r.clipped(w, h);
            (r.y0..r.y0 + r.height).flat_map(move |v| {
                (r.x0..r.x0 + r.width).map(move |u| f64::from(data[(v * w + u) as usize]))
            })
        })
        .collect()
}

impl Measurer {
    /// The measurement `edge_fit` made by the edge fit, as `config.estimator` has it: as it is
    /// for the edge fit; for the intensity fit, its twist and sigma when the fit is made and
    /// believed, the edge fit's otherwise, with the outcome in `intensity`. The mount's share of
    /// the model's error stays (the geometry is the edge fit's); the pixel model's share, the
    /// edge locator's, gives way to the fit's own reduced chi^2 in its sigma. Reading within a
    /// `limit` (the closed loop's windows) that does not hold the fit's pixels marks the limit
    /// escaped: the caller renders the whole frame and measures again.
    pub(super) fn estimate_twist(
        &self,
        frame: &Frame,
        edge_fit: TwistMeasurement,
        limit: Option<&ReadLimit>,
    ) -> TwistMeasurement {
        if self.config.estimator == TwistEstimator::EdgeFit {
            return edge_fit;
        }
        let outcome = match &self.appearance {
            None => Err(IntensityFailure::NoAppearance),
            Some(model) => {
                if let (Some(limit), Some(band)) = (limit, self.read_band(edge_fit.as_prior())) {
                    let held = band.rects.iter().all(|b| {
                        limit.rects.iter().any(|r| {
                            b.x0 >= r.x0
                                && b.y0 >= r.y0
                                && b.x0 + b.width <= r.x0 + r.width
                                && b.y0 + b.height <= r.y0 + r.height
                        })
                    });
                    if !held {
                        limit.escaped.set(true);
                        return edge_fit;
                    }
                }
                self.intensity_fit(frame, &edge_fit, model)
            }
        };
        match outcome {
            Ok(fit) => {
                let systematic = Systematic {
                    pixel_model_rad: 0.0,
                    ..edge_fit.systematic
                };
                TwistMeasurement {
                    differential_twist_rad: fit.differential_twist_rad,
                    sigma_rad: fit.sigma_rad,
                    systematic_sigma_rad: systematic.total_rad(),
                    systematic,
                    intensity: Some(IntensityOutcome::Fitted(fit)),
                    ..edge_fit
                }
            }
            Err(e) => TwistMeasurement {
                intensity: Some(IntensityOutcome::Failed(e)),
                ..edge_fit
            },
        }
    }

    /// The blade of the fit's geometric parameters `x` (twist, gradient, curvature, third
    /// derivative, scaled pressure): each rung's twist from the local cubic (as the bound's,
    /// [`super::crlb`]; the band's pixels see only the fit's span, and a cubic held constant
    /// beyond some reach would bend the edges where the rectangles still see them).
    fn intensity_blade(&self, model: &IntensityModel, x: &[f64]) -> DeformedBlade {
        let p = Params {
            theta: x[0],
            gradient: x[1],
            curvature: x[2],
            third: x[3],
            pressure: x[4] * PRESSURE_SCALE,
        };
        DeformedBlade {
            rung_span_m: model.rung_span_m.clone(),
            twist_rad: model
                .rung_span_m
                .iter()
                .map(|r| p.twist_at(r - self.station_m))
                .collect(),
            chord_m: self.chord_m,
            coning: self.coning_for(p.pressure),
        }
    }

    /// The intensity fit of `frame` from the edge fit's measurement `start`, with the blade's
    /// appearance `model` (see the module's doc).
    pub fn intensity_fit(
        &self,
        frame: &Frame,
        start: &TwistMeasurement,
        model: &IntensityModel,
    ) -> Result<IntensityFit, IntensityFailure> {
        let band = self
            .read_band(start.as_prior())
            .ok_or(IntensityFailure::OutOfView)?;
        let rects = band.rects;
        let y = frame_values(frame, &rects);
        let sensor = model.scene.sensor;
        let mut renderer = Renderer::new();
        let mut render = |x: &[f64; N], out: &mut Vec<f64>| {
            let blade = self.intensity_blade(model, x);
            renderer.signal_within(
                &self.camera,
                &blade,
                &model.scene,
                model.batten_station_m,
                &rects,
                out,
            );
        };
        let x = [
            start.differential_twist_rad,
            start.twist_gradient_rad_per_m,
            start.twist_curvature_rad_per_m2,
            start.twist_third_derivative_rad_per_m3,
            start.solar_pressure_pa / PRESSURE_SCALE,
            0.0,
            1.0,
            0.0,
        ];
        let saturated = f64::from(sensor.max_dn);
        let covered = gaps_left_out(&band, start);
        let keep: Vec<bool> = y
            .iter()
            .zip(&band.read)
            .zip(&covered)
            .map(|((&v, &read), &covered)| read && covered && v < saturated)
            .collect();
        let problem = Problem {
            y: &y,
            keep: &keep,
            sensor: &sensor,
            rects: &rects,
        };
        let fit = problem.solve(x, &mut render)?;
        let Solution {
            x,
            sigma_rad,
            used,
            iterations,
            ..
        } = fit;
        let reduced_chi2 = fit.reduced_chi2();
        let moved = x[0] - start.differential_twist_rad;
        if moved.abs() > MAX_MOVE_RAD {
            return Err(IntensityFailure::Moved {
                moved_deg: moved.to_degrees(),
                allowed_deg: MAX_MOVE_RAD.to_degrees(),
            });
        }
        Ok(IntensityFit {
            differential_twist_rad: x[0],
            sigma_rad: sigma_rad * reduced_chi2.max(1.0).sqrt(),
            information_sigma_rad: sigma_rad,
            edge_fit_twist_rad: start.differential_twist_rad,
            response_side_weight: x[SIDE],
            gain: x[GAIN],
            background_dn: x[OFFSET],
            pixels: used,
            excluded_pixels: band.count() - used,
            reduced_chi2,
            iterations,
        })
    }
}

/// Per band pixel: false where it lies along a gap of the edge fit's points wider than
/// [`GAP_PX`] (where the edge fit found something across the edge - an occluder, a star, a
/// glint's halo - and left its points out), true elsewhere. Where the points run without such a
/// gap, as on a clean frame, every pixel is kept.
fn gaps_left_out(band: &ReadBand, edge_fit: &TwistMeasurement) -> Vec<bool> {
    let arcs: Vec<Vec<f64>> = [
        &edge_fit.leading_edge_points_px,
        &edge_fit.trailing_edge_points_px,
    ]
    .iter()
    .enumerate()
    .map(|(k, points)| {
        let mut a: Vec<f64> = points.iter().filter_map(|p| band.along(k, *p)).collect();
        a.sort_by(f64::total_cmp);
        a
    })
    .collect();
    let gaps: Vec<Vec<(f64, f64)>> = arcs
        .iter()
        .map(|a| {
            a.windows(2)
                .filter(|w| w[1] - w[0] > GAP_PX)
                .map(|w| (w[0] + 1.0, w[1] - 1.0))
                .collect()
        })
        .collect();
    band.pixels()
        .zip(
            band.rects
                .iter()
                .enumerate()
                .flat_map(|(k, r)| std::iter::repeat_n(k, (r.width * r.height) as usize)),
        )
        .map(|(((u, v), read), k)| {
            if !read || gaps[k].is_empty() {
                return true;
            }
            let Some(a) = band.along(k, Point2::new(f64::from(u), f64::from(v))) else {
                return true;
            };
            !gaps[k].iter().any(|&(lo, hi)| a > lo && a < hi)
        })
        .collect()
}

/// A run of the edge fit's points (0.5 px apart) broken by more than this (px of arc) is a gap
/// the intensity fit leaves out too.
pub const GAP_PX: f64 = 2.0;

/// The pixels a fit compares: the frame's values, which of them are read, the noise model, and
/// the rectangles they lie in (for the response correction).
struct Problem<'a> {
    y: &'a [f64],
    keep: &'a [bool],
    sensor: &'a SensorNoise,
    rects: &'a [Rect],
}

/// A converged fit: the parameters, the twist's sigma from the information, the chi^2 over
/// the pixels used, and the iterations.
#[derive(Debug, Clone, Copy)]
struct Solution {
    x: [f64; N],
    sigma_rad: f64,
    chi2: f64,
    used: usize,
    iterations: usize,
}

impl Solution {
    /// The chi^2 per degree of freedom.
    fn reduced_chi2(&self) -> f64 {
        self.chi2 / (self.used.saturating_sub(N)).max(1) as f64
    }
}

impl Problem<'_> {
    /// Gauss-Newton from `x`: the rendered columns at the start and once more after the first
    /// step (the largest: the photometric offset and gain move there), the chord iteration after
    /// that; the gate once, from the first step's residuals.
    fn solve(
        &self,
        mut x: [f64; N],
        render: &mut impl FnMut(&[f64; N], &mut Vec<f64>),
    ) -> Result<Solution, IntensityFailure> {
        let (y, sensor) = (self.y, self.sensor);
        let mut keep = self.keep.to_vec();
        let (mut rendered, mut raw) = (Vec::new(), Vec::new());
        for iteration in 1..=MAX_ITERATIONS {
            if iteration <= 2 {
                rendered = rendered_columns(&x, render);
            }
            render(&x, &mut raw);
            // The response correction on the signal and on the rendered columns; its own column.
            let a = x[SIDE];
            let signal = respond(&raw, self.rects, a, false);
            let side = respond(&raw, self.rects, a, true);
            let columns: Vec<Vec<f64>> = rendered
                .iter()
                .map(|c| respond(c, self.rects, a, false))
                .collect();
            if iteration == 2 {
                for (i, k) in keep.iter_mut().enumerate() {
                    let (r, w) = residual(&x, sensor, signal[i], y[i]);
                    if r.abs() * w.sqrt() > GATE_SIGMAS {
                        *k = false;
                    }
                }
            }
            let (mut info, mut grad) = (SMatrix::<f64, N, N>::zeros(), SVector::<f64, N>::zeros());
            let (mut chi2, mut used) = (0.0, 0usize);
            for i in (0..y.len()).filter(|&i| keep[i]) {
                let (r, w) = residual(&x, sensor, signal[i], y[i]);
                let mut j = SVector::<f64, N>::zeros();
                for (k, c) in columns.iter().enumerate() {
                    j[k] = x[GAIN] * c[i];
                }
                j[SIDE] = x[GAIN] * side[i];
                j[GAIN] = signal[i];
                j[OFFSET] = 1.0;
                info += j * j.transpose() * w;
                grad += j * (w * r);
                chi2 += w * r * r;
                used += 1;
            }
            let cov = info.try_inverse().ok_or(IntensityFailure::Singular)?;
            let step = cov * grad;
            if !(step.iter().all(|v| v.is_finite()) && cov[(0, 0)] > 0.0) {
                return Err(IntensityFailure::Singular);
            }
            if iteration > 2 && step[0].abs() < CONVERGED_RAD {
                return Ok(Solution {
                    x,
                    sigma_rad: cov[(0, 0)].sqrt(),
                    chi2,
                    used,
                    iterations: iteration,
                });
            }
            for (v, d) in x.iter_mut().zip(step.iter()) {
                *v += d;
            }
        }
        Err(IntensityFailure::NotConverged {
            iterations: MAX_ITERATIONS,
        })
    }
}

/// The response correction: each rectangle's image (rectangle after rectangle, row-major)
/// through the separable kernel `[a, 1 - 2a, a]` along the rows and the columns (zero beyond
/// the rectangle: the band's pixels lie 4 px or more inside it), or with `derivative` its
/// derivative with respect to `a` (`[1, -2, 1]` along one axis times the kernel along the
/// other, both ways). `a` = 0 leaves the renderer's pixel and PSF as they are; `a` > 0 blurs
/// (the kernel's variance is 2a px^2 per axis), `a` < 0 sharpens (a pixel response narrower
/// than the box, as a Blackman-Harris filter's).
fn respond(image: &[f64], rects: &[Rect], a: f64, derivative: bool) -> Vec<f64> {
    let kernel = [a, 1.0 - 2.0 * a, a];
    let second = [1.0, -2.0, 1.0];
    let mut out = Vec::with_capacity(image.len());
    let mut start = 0;
    for r in rects {
        let (w, h) = (r.width as usize, r.height as usize);
        let img = &image[start..start + w * h];
        start += w * h;
        let rows = |k: &[f64; 3], src: &[f64]| pass3(src, w, h, k, false);
        let columns = |k: &[f64; 3], src: &[f64]| pass3(src, w, h, k, true);
        if derivative {
            let a1 = columns(&kernel, &rows(&second, img));
            let a2 = columns(&second, &rows(&kernel, img));
            out.extend(a1.iter().zip(&a2).map(|(p, q)| p + q));
        } else if a == 0.0 {
            out.extend_from_slice(img);
        } else {
            out.extend(columns(&kernel, &rows(&kernel, img)));
        }
    }
    out
}

/// A `w` x `h` row-major image through the 3-tap kernel `k` along its rows (or, `vertical`, its
/// columns), zero beyond its sides.
fn pass3(src: &[f64], w: usize, h: usize, k: &[f64; 3], vertical: bool) -> Vec<f64> {
    let (n, stride) = if vertical { (h, w) } else { (w, 1) };
    let mut dst = vec![0.0; w * h];
    for v in 0..h {
        for u in 0..w {
            let (i, pos) = (v * w + u, if vertical { v } else { u });
            let before = if pos > 0 { src[i - stride] } else { 0.0 };
            let after = if pos + 1 < n { src[i + stride] } else { 0.0 };
            dst[i] = k[0] * before + k[1] * src[i] + k[2] * after;
        }
    }
    dst
}

/// The Jacobian's rendered columns dS/dx_k of the geometric parameters at `x`, by central
/// differences. (Forward differences from the signal at `x`, five renders fewer, took the 99 %
/// point of |error| / sigma along the span from 2.3-2.6 to 3.3-4.8 on Mitchell- and
/// Gaussian-filtered frames: their error in the columns, half a step of the second derivative,
/// is a percent of the twist's at a 0.5 px edge, and the chord iteration's fixed point moves with
/// it where the residuals are not noise.)
fn rendered_columns(
    x: &[f64; N],
    render: &mut impl FnMut(&[f64; N], &mut Vec<f64>),
) -> Vec<Vec<f64>> {
    let (mut plus, mut minus) = (Vec::new(), Vec::new());
    let mut columns = Vec::with_capacity(GEOMETRIC);
    for (k, h) in STEPS.iter().enumerate() {
        let (mut xp, mut xm) = (*x, *x);
        xp[k] += h;
        xm[k] -= h;
        render(&xp, &mut plus);
        render(&xm, &mut minus);
        columns.push(
            plus.iter()
                .zip(&minus)
                .map(|(a, b)| (a - b) / (2.0 * h))
                .collect(),
        );
    }
    columns
}

/// A pixel's residual (DN) from the model at `x` and its weight (1 / variance, DN^-2): the
/// sensor's shot noise on the modelled signal, its read noise and the 1 DN rounding.
fn residual(x: &[f64; N], sensor: &SensorNoise, signal: f64, value: f64) -> (f64, f64) {
    // The whole signal above dark, the background's included (a sunlit Earth behind the blade
    // is an offset, and the blade then a negative gain on its own signal when it is darker).
    let s = x[OFFSET] + x[GAIN] * signal;
    let mean = sensor.dark_offset_dn + s;
    let var = sensor.variance_dn2(s) + 1.0 / 12.0;
    (value - mean, 1.0 / var)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The response correction against the 3 x 3 kernel written out (the outer product of
    /// [a, 1 - 2a, a] with itself, zero beyond the rectangle), and its derivative against a
    /// central difference in `a`.
    #[test]
    fn the_response_correction_is_the_separable_kernel_and_its_derivative() {
        let rects = [
            Rect {
                x0: 3,
                y0: 1,
                width: 5,
                height: 4,
            },
            Rect {
                x0: 0,
                y0: 0,
                width: 3,
                height: 6,
            },
        ];
        let image: Vec<f64> = (0..38)
            .map(|i| ((i * 37 % 11) as f64).sin() * 100.0)
            .collect();
        let a = 0.13;
        let got = respond(&image, &rects, a, false);
        let k = [a, 1.0 - 2.0 * a, a];
        let mut start = 0;
        for r in &rects {
            let (w, h) = (r.width as i64, r.height as i64);
            for v in 0..h {
                for u in 0..w {
                    let mut want = 0.0;
                    for dv in -1..=1 {
                        for du in -1..=1 {
                            let (x, y) = (u + du, v + dv);
                            if x >= 0 && y >= 0 && x < w && y < h {
                                want += k[(du + 1) as usize]
                                    * k[(dv + 1) as usize]
                                    * image[start + (y * w + x) as usize];
                            }
                        }
                    }
                    let i = start + (v * w + u) as usize;
                    assert!(
                        (got[i] - want).abs() < 1e-9,
                        "pixel {i}: {} vs {want}",
                        got[i]
                    );
                }
            }
            start += (w * h) as usize;
        }
        let h = 1e-6;
        let (plus, minus) = (
            respond(&image, &rects, a + h, false),
            respond(&image, &rects, a - h, false),
        );
        let derivative = respond(&image, &rects, a, true);
        for i in 0..image.len() {
            let fd = (plus[i] - minus[i]) / (2.0 * h);
            assert!(
                (derivative[i] - fd).abs() < 1e-5,
                "pixel {i}: {} vs {fd}",
                derivative[i]
            );
        }
    }
}
