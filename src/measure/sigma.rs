//! The twist's standard error from the pixels' noise.
//!
//! An edge point is a function of the pixels its profile samples: bilinear samples every 0.25 px
//! across the edge, central differences, and the weighted log-parabola peak of
//! `edges::gaussian_peak`. Linearised, its offset along the profile is a weighted sum of
//! those pixels' errors (`Measurer::locator_weights`); the fit's twist is a weighted sum of the
//! points' offsets (the first row of the least-squares influence `(J^T J)^-1 J^T`); so the twist's
//! error is a weighted sum of independent pixel errors, whose variances the sensor's noise model
//! gives at each pixel's own value (shot noise, read noise, and the 1/12 DN^2 of rounding).
//!
//! This is what the textbook covariance (the residuals' variance times `(J^T J)^-1`) gets wrong
//! both ways: profiles 0.5 px apart share pixels, so the points' errors are correlated and a wide
//! blur's few independent pixels make the twist noisier than the residuals' scatter says; and at
//! a sharp edge the residuals are mostly the locator's deterministic pattern, which it counts as
//! noise (docs/validation/measurement.md, "Honest uncertainty").

use nalgebra::{Matrix3, Point2, Vector2, Vector3};

use super::edges::{peak_window, PEAK_HALF_SAMPLES};
use super::estimate::Systematic;
use super::lm::LmResult;
use super::model::Measurer;
use super::sample::{inside_frame, sample_profile};
use super::types::{Params, SigmaMethod, PROFILE_STEP_PX};
use crate::render::Frame;

/// One edge's points with the origin and outward unit normal of the profile line they were
/// sampled on.
pub(super) struct SampledEdge<'a> {
    pub(super) points: &'a [Point2<f64>],
    pub(super) origin: Point2<f64>,
    pub(super) normal: Vector2<f64>,
}

/// Each residual's share of the fit's twist (rad per px of residual): the first row of the
/// least-squares influence `(J^T J)^-1 J^T`, one value per point in the fit's residual order.
/// None when the normal matrix is singular.
pub(super) fn twist_influence(fit: &LmResult<Params>) -> Option<Vec<f64>> {
    let row = fit.normal_matrix.try_inverse()?.row(0).into_owned();
    Some(
        fit.jacobian
            .iter()
            .map(|j| row.dot(&j.transpose()))
            .collect(),
    )
}

/// Where the peak fit's 2 H + 3 samples (H = `PEAK_HALF_SAMPLES`) of the profile through edge
/// point `p` lie, the profile's line running from `origin` with unit normal `normal` and its
/// samples every 0.25 px from `-half_px`: the profile's centre on the line, the point's offset
/// along the profile, the sample nearest the point (the peak window's centre, as
/// `edges::centred_peak` leaves it) and the first of the 2 H + 3 samples' offsets.
pub(super) struct PeakSamples {
    pub(super) centre_px: Point2<f64>,
    pub(super) along: f64,
    pub(super) peak: f64,
    pub(super) start: f64,
}

impl PeakSamples {
    pub(super) fn new(
        origin: Point2<f64>,
        normal: Vector2<f64>,
        p: &Point2<f64>,
        half_px: f64,
    ) -> Self {
        let along = (p - origin).dot(&normal);
        let peak = ((along + half_px) / PROFILE_STEP_PX).round();
        Self {
            centre_px: p - normal * along,
            along,
            peak,
            start: -half_px + PROFILE_STEP_PX * (peak - (PEAK_HALF_SAMPLES + 1) as f64),
        }
    }
}

/// The twist's uncertainty and correction from one set of the points' shares.
pub(super) struct Shares {
    /// The noise's standard error (rad).
    pub(super) sigma: f64,
    /// The change that removes the locator's phase bias (rad).
    pub(super) locking: f64,
    /// The model's share (rad), zero when the config leaves it out.
    pub(super) systematic: Systematic,
}

impl Measurer {
    /// The twist's standard error (rad), its model share and the change (rad) that takes the
    /// locator's pixel-phase bias out of it, as the config asks: the sigma propagated from the pixels' noise
    /// ([`SigmaMethod::FromPixels`]) or the textbook covariance from the residuals' scatter (asked
    /// for, or where the propagation cannot be formed); the correction from `measure::locking`,
    /// or none. Both from the points' shares of the twist, computed once.
    pub(super) fn sigma_and_locking(
        &self,
        frame: &Frame,
        edges: &[SampledEdge<'_>; 2],
        fit: &LmResult<Params>,
        spans: &[Vec<f64>; 2],
        blur_px: f64,
    ) -> Shares {
        let from_pixels = self.config.sigma == SigmaMethod::FromPixels;
        let correct = self.config.correct_locking;
        let systematic = self.config.systematic;
        let influence = (from_pixels || correct || systematic)
            .then(|| twist_influence(fit))
            .flatten();
        let propagated = influence
            .as_deref()
            .filter(|_| from_pixels)
            .and_then(|u| self.twist_sigma_from_pixels(frame, edges, u));
        let points = edges[0].points.len() + edges[1].points.len();
        let sigma = propagated
            .or_else(|| fit.sigma(0, points))
            .unwrap_or(f64::NAN);
        let locking = influence
            .as_deref()
            .filter(|_| correct)
            .and_then(|u| self.locking_correction(edges, u, blur_px));
        let systematic = influence
            .as_deref()
            .filter(|_| systematic)
            .map_or(Some(Systematic::default()), |u| {
                self.systematic(edges, fit, spans, u, blur_px, locking)
            })
            .unwrap_or(Systematic::UNKNOWN);
        let locking = locking.unwrap_or(0.0);
        Shares {
            sigma,
            locking,
            systematic,
        }
    }

    /// The standard error (rad) of the fit's twist from the pixels' noise, for the points of
    /// `edges` (leading, trailing: the fit's residual order) and their shares of the twist,
    /// `influence` ([`twist_influence`]). None when the shares are not the points', or a point's
    /// profile no longer holds a peak.
    pub(super) fn twist_sigma_from_pixels(
        &self,
        frame: &Frame,
        edges: &[SampledEdge<'_>; 2],
        influence: &[f64],
    ) -> Option<f64> {
        if influence.len() != edges[0].points.len() + edges[1].points.len() {
            return None;
        }
        let raw = frame.as_raw();
        let width = frame.width() as usize;
        let sensor = &self.config.sensor;
        let pixel_variance = |x: usize, y: usize| {
            sensor.variance_dn2(raw[y * width + x] as f64 - sensor.dark_offset_dn) + 1.0 / 12.0
        };
        // A profile's samples reach (PEAK_HALF_SAMPLES + 1) samples of 0.25 px past its peak, and
        // a bilinear sample the next pixel.
        let reach = PROFILE_STEP_PX * (PEAK_HALF_SAMPLES + 2) as f64 + 1.0;
        let mut shares = influence.iter();
        let mut scratch = Profile::new(self.config.profile_half_px);
        let mut variance = 0.0;
        for edge in edges {
            let mut sums = PixelSums::around(edge.points, reach)?;
            for p in edge.points {
                // The twist's change per unit of this point's residual (rad/px). A residual is
                // the point's distance along the model curve's normal, within a degree of the
                // profile's, so the point's offset along its profile moves it one for one.
                let influence = *shares.next()?;
                let mut inside = true;
                let found = self.locator_weights(
                    frame,
                    edge.origin,
                    edge.normal,
                    p,
                    &mut scratch,
                    |x, y, w| inside &= sums.add(x, y, influence * w),
                );
                if !(found && inside) {
                    return None;
                }
            }
            variance += sums.variance(pixel_variance);
        }
        (variance.is_finite() && variance >= 0.0).then(|| variance.sqrt())
    }

    /// The edge point `p`'s offset along its profile (px) as a linear function of the pixels the
    /// profile samples: `visit(x, y, d offset / d value)` for each pixel a sample touches (a pixel
    /// may come more than once). The profile is the one `edge_points` sampled through `p` on the
    /// line from `origin` with unit normal `normal`, of which only the samples the peak's fit
    /// reads are taken again: the fit's window is centred on the sample nearest the point
    /// ([`super::edges::centred_peak`]). False when the profile no longer holds a peak there.
    pub(super) fn locator_weights(
        &self,
        frame: &Frame,
        origin: Point2<f64>,
        normal: Vector2<f64>,
        p: &Point2<f64>,
        scratch: &mut Profile,
        mut visit: impl FnMut(usize, usize, f64),
    ) -> bool {
        const H: usize = PEAK_HALF_SAMPLES;
        let Profile {
            taus,
            profile,
            grad,
        } = scratch;
        let half = self.config.profile_half_px;
        // The peak's sample, and the 2 H + 3 samples around it whose differences the fit reads.
        let PeakSamples {
            centre_px: c,
            peak: centre,
            start,
            ..
        } = PeakSamples::new(origin, normal, p, half);
        let n = 2 * H + 3;
        if !(centre >= (H + 1) as f64 && centre + (H + 1) as f64 <= 2.0 * half / PROFILE_STEP_PX) {
            return false;
        }
        for (i, t) in taus[..n].iter_mut().enumerate() {
            *t = start + PROFILE_STEP_PX * i as f64;
        }
        let (width, height) = (frame.width() as usize, frame.height() as usize);
        let (first, last) = (c + normal * taus[0], c + normal * taus[n - 1]);
        if !(inside_frame(&first, width, height) && inside_frame(&last, width, height)) {
            return false;
        }
        sample_profile(
            frame.as_raw(),
            width,
            height,
            c,
            normal,
            &taus[..n],
            &mut profile[..n],
        );
        // The step's sign across these +/-1.75 px (that of the whole profile for any edge point
        // the locator kept: its peak lies between), and the gradient along it.
        let polarity = if profile[0] < profile[n - 1] {
            -1.0
        } else {
            1.0
        };
        for i in 1..n - 1 {
            grad[i] = -polarity * (profile[i + 1] - profile[i - 1]) / (2.0 * PROFILE_STEP_PX);
        }
        (grad[0], grad[n - 1]) = (0.0, 0.0);
        let Some((h, d)) = peak_sensitivity(&grad[..n], H + 1, H) else {
            return false;
        };
        // d[i] is d offset / d grad[H + 1 - h + i] (samples per unit gradient).
        let at = |i: usize| {
            i.checked_sub(H + 1 - h)
                .and_then(|k| d.get(k))
                .copied()
                .unwrap_or(0.0)
        };
        // grad[i] = -polarity (profile[i + 1] - profile[i - 1]) / (2 s), and the offset is in
        // samples of s = PROFILE_STEP_PX: d tau / d profile[j] = s (-polarity / (2 s))
        // (d[j - 1] - d[j + 1]), whatever the step.
        for (j, tau) in taus[..n].iter().enumerate() {
            let w = -0.5 * polarity * (at(j.wrapping_sub(1)) - at(j + 1));
            if w == 0.0 {
                continue;
            }
            let q = c + normal * *tau;
            // The sample's cell (inside the frame, so truncation is the floor) and fractions.
            let (x, y) = (
                (q.x as usize).min(width - 2),
                (q.y as usize).min(height - 2),
            );
            let (fx, fy) = (q.x - x as f64, q.y - y as f64);
            visit(x, y, w * (1.0 - fx) * (1.0 - fy));
            visit(x + 1, y, w * fx * (1.0 - fy));
            visit(x, y + 1, w * (1.0 - fx) * fy);
            visit(x + 1, y + 1, w * fx * fy);
        }
        true
    }
}

/// Buffers for a profile's sample positions (px along the normal), values and gradient, reused
/// from point to point.
pub(super) struct Profile {
    taus: Vec<f64>,
    profile: Vec<f64>,
    grad: Vec<f64>,
}

impl Profile {
    /// The profile of `edge_points`: samples every 0.25 px over +/-`half_px`.
    pub(super) fn new(half_px: f64) -> Self {
        let n = (2.0 * half_px / PROFILE_STEP_PX).round() as usize + 1;
        Self {
            taus: (0..n)
                .map(|i| -half_px + PROFILE_STEP_PX * i as f64)
                .collect(),
            profile: vec![0.0; n],
            grad: vec![0.0; n],
        }
    }
}

/// Sums of weights per pixel over a dense window of the frame.
struct PixelSums {
    x0: usize,
    y0: usize,
    width: usize,
    height: usize,
    sums: Vec<f64>,
}

impl PixelSums {
    /// The window holding every pixel within `reach` px of the points; None for no points.
    fn around(points: &[Point2<f64>], reach: f64) -> Option<Self> {
        let first = points.first()?;
        let (mut lo, mut hi) = (*first, *first);
        for p in points {
            (lo.x, lo.y, hi.x, hi.y) = (lo.x.min(p.x), lo.y.min(p.y), hi.x.max(p.x), hi.y.max(p.y));
        }
        let (x0, y0) = (
            (lo.x - reach).max(0.0) as usize,
            (lo.y - reach).max(0.0) as usize,
        );
        let (x1, y1) = (
            (hi.x + reach).max(0.0) as usize,
            (hi.y + reach).max(0.0) as usize,
        );
        let (width, height) = (x1 - x0 + 2, y1 - y0 + 2);
        Some(Self {
            x0,
            y0,
            width,
            height,
            sums: vec![0.0; width * height],
        })
    }

    /// Add `v` at pixel (x, y); false (nothing added) outside the window.
    fn add(&mut self, x: usize, y: usize, v: f64) -> bool {
        let (i, j) = (x.wrapping_sub(self.x0), y.wrapping_sub(self.y0));
        if i >= self.width || j >= self.height {
            return false;
        }
        self.sums[j * self.width + i] += v;
        true
    }

    /// `sum var(x, y) sum(x, y)^2`: the variance of the weighted sum of independent pixels.
    fn variance(&self, var: impl Fn(usize, usize) -> f64) -> f64 {
        let mut total = 0.0;
        for (j, row) in self.sums.chunks(self.width).enumerate() {
            for (i, &s) in row.iter().enumerate() {
                if s != 0.0 {
                    total += s * s * var(self.x0 + i, self.y0 + j);
                }
            }
        }
        total
    }
}

/// The derivatives of `edges::gaussian_peak`'s offset (samples) with respect to each gradient
/// sample it fits: the half-width `h` used and `2 h + 1` values from `imax - h` (the rest of the
/// array zero). The fit's parameters are `M^-1 A^T W ln g` with `W = g^2`, so a sample's change
/// moves them by `M^-1 a_i (g_i + 2 g_i r_i)` per unit (the first term through the logarithm, the
/// second through the weight, `r_i` the sample's log residual), and the peak `-b / 2c` follows.
/// Zero where the offset is clamped at a sample's distance (it then does not move).
fn peak_sensitivity(
    g: &[f64],
    imax: usize,
    h: usize,
) -> Option<(usize, [f64; 2 * PEAK_HALF_SAMPLES + 1])> {
    let h = peak_window(g, imax, h.min(PEAK_HALF_SAMPLES))?;
    let row = |i: usize| {
        let x = i as f64 - h as f64;
        Vector3::new(1.0, x, x * x)
    };
    let samples = &g[imax - h..=imax + h];
    let mut logs = [0.0; 2 * PEAK_HALF_SAMPLES + 1];
    let mut m = Matrix3::zeros();
    let mut rhs = Vector3::zeros();
    for (i, &v) in samples.iter().enumerate() {
        let a = row(i);
        logs[i] = v.ln();
        m += v * v * a * a.transpose();
        rhs += v * v * logs[i] * a;
    }
    let inverse = m.try_inverse()?;
    let theta = inverse * rhs;
    let (b, c) = (theta[1], theta[2]);
    if c >= 0.0 || c.is_nan() {
        return None;
    }
    let mut d = [0.0; 2 * PEAK_HALF_SAMPLES + 1];
    if (b / (2.0 * c)).abs() >= 1.0 {
        return Some((h, d));
    }
    let per_theta = inverse * Vector3::new(0.0, -0.5 / c, 0.5 * b / (c * c));
    for (i, &v) in samples.iter().enumerate() {
        let a = row(i);
        let r = logs[i] - a.dot(&theta);
        d[i] = per_theta.dot(&a) * v * (1.0 + 2.0 * r);
    }
    Some((h, d))
}

#[cfg(test)]
mod tests {
    use super::super::edges::{centred_peak, gaussian_peak, profile_gradient};
    use super::*;

    /// The peak's derivatives against central differences of `gaussian_peak` itself, on a
    /// blurred step's gradient with a pixel-grid ripple and noise (so the log residuals, and the
    /// weights' share, are not zero), at full and narrowed windows: to 1e-6 relative to the
    /// largest (the differences' own error at a 1e-4 step is ~1e-8).
    #[test]
    fn peak_sensitivity_matches_differences() {
        let mut rng = crate::render::noise::Rng::new(7);
        for (mu, sigma, cut) in [(20.3, 2.2, None), (19.8, 4.0, None), (20.1, 3.0, Some(24))] {
            let mut g: Vec<f64> = (0..41)
                .map(|i| {
                    let x = i as f64;
                    400.0
                        * (-0.5 * ((x - mu) / sigma).powi(2)).exp()
                        * (1.0 + 0.03 * (std::f64::consts::PI * x / 2.0).sin())
                        + 2.0 * rng.normal()
                })
                .collect();
            if let Some(k) = cut {
                g[k] = -1.0;
            }
            let imax = mu.round() as usize;
            let (h, d) = peak_sensitivity(&g, imax, PEAK_HALF_SAMPLES).expect("peak");
            assert_eq!(h, if cut.is_some() { 3 } else { 6 });
            let largest = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (i, &di) in d.iter().enumerate() {
                let k = imax - h + i;
                let eps = 1e-4;
                let (mut up, mut down) = (g.clone(), g.clone());
                up[k] += eps;
                down[k] -= eps;
                let fd = (gaussian_peak(&up, |i| up[i].ln(), imax, PEAK_HALF_SAMPLES).expect("up")
                    - gaussian_peak(&down, |i| down[i].ln(), imax, PEAK_HALF_SAMPLES)
                        .expect("down"))
                    / (2.0 * eps);
                assert!((di - fd).abs() < 1e-6 * largest, "{mu} {k}: {di} vs {fd}");
            }
        }
    }

    /// An edge point's pixel weights against re-locating the point with each pixel moved by
    /// +/-1 DN, on a slanted, blurred step with a fixed texture (so the gradient is not a clean
    /// Gaussian and the weights' share counts): to 1 % of the largest weight (a 1 DN change in a
    /// 580 DN step leaves second-order terms of ~1e-3 of it; measured: within 0.2 %).
    #[test]
    fn locator_weights_match_moved_pixels() {
        let m = crate::measure::thesis_measurer();
        let (w, h) = (48u32, 48u32);
        let angle = 17f64.to_radians();
        let normal = Vector2::new(angle.cos(), angle.sin());
        let origin = Point2::new(23.3, 24.1);
        let mut frame = Frame::new(w, h);
        for (x, y, px) in frame.enumerate_pixels_mut() {
            let d = (Point2::new(x as f64, y as f64) - origin).dot(&normal);
            let texture = 3.0 * ((x * 7 + y * 13) % 5) as f64 / 4.0;
            let v = 20.0 + 580.0 * 0.5 * libm::erfc(d / (0.8 * std::f64::consts::SQRT_2)) + texture;
            px.0[0] = v.round() as u16;
        }
        let half = m.config.profile_half_px;
        let locate = |frame: &Frame| {
            let n = (2.0 * half / 0.25).round() as usize + 1;
            let taus: Vec<f64> = (0..n).map(|i| -half + 0.25 * i as f64).collect();
            let (mut profile, mut grad) = (vec![0.0; n], vec![0.0; n]);
            let raw = frame.as_raw();
            sample_profile(
                raw,
                w as usize,
                h as usize,
                origin,
                normal,
                &taus,
                &mut profile,
            );
            let (_, imax, _) = profile_gradient(&profile, &mut grad);
            let (imax, offset) = centred_peak(&grad, imax).expect("peak");
            -half + 0.25 * (imax as f64 + offset)
        };
        let p = origin + normal * locate(&frame);
        let mut pairs = Vec::new();
        let mut scratch = Profile::new(half);
        assert!(
            m.locator_weights(&frame, origin, normal, &p, &mut scratch, |x, y, v| {
                pairs.push((y * w as usize + x, v))
            })
        );
        pairs.sort_by_key(|&(k, _)| k);
        let mut summed: Vec<(usize, f64)> = Vec::new();
        for (k, v) in pairs {
            match summed.last_mut() {
                Some((j, s)) if *j == k => *s += v,
                _ => summed.push((k, v)),
            }
        }
        let largest = summed.iter().fold(0.0f64, |a, (_, v)| a.max(v.abs()));
        assert!(largest > 0.0 && summed.len() > 8, "{summed:?}");
        for (k, weight) in summed {
            let moved = |by: i32| {
                let mut f = frame.clone();
                let v = &mut f.as_mut()[k];
                *v = (*v as i32 + by) as u16;
                locate(&f)
            };
            let fd = (moved(1) - moved(-1)) / 2.0;
            assert!(
                (fd - weight).abs() < 0.01 * largest,
                "pixel {k}: {weight} vs {fd}"
            );
        }
    }

    /// A weighted sum's variance: repeated pixels add their weights before squaring; a pixel
    /// outside the window is refused.
    #[test]
    fn pixel_sums_add_repeated_pixels_first() {
        let points = [Point2::new(10.0, 20.0), Point2::new(14.5, 22.0)];
        let mut sums = PixelSums::around(&points, 2.0).expect("window");
        for (x, y, v) in [(8, 18, 1.0), (16, 24, 2.0), (8, 18, 0.5), (12, 21, -1.0)] {
            assert!(sums.add(x, y, v));
        }
        assert!(!sums.add(7, 18, 1.0) && !sums.add(8, 30, 1.0));
        let var = |x: usize, y: usize| (x + 100 * y) as f64;
        let expected = 1.5f64.powi(2) * 1808.0 + 4.0 * 2416.0 + 2112.0;
        assert!((sums.variance(var) - expected).abs() < 1e-9);
        assert!(PixelSums::around(&[], 2.0).is_none());
    }
}
