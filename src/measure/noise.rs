//! The twist's standard error from the pixels' noise.
//!
//! An edge point is a function of the pixels its profile samples: bilinear samples every 0.25 px
//! across the edge, central differences, and the weighted log-parabola peak of
//! [`super::edges::gaussian_peak`]. Linearised, its offset along the profile is a weighted sum of
//! those pixels' errors ([`Measurer::locator_weights`]); the fit's twist is a weighted sum of the
//! points' offsets (the first row of the least-squares influence `(J^T J)^-1 J^T`); so the twist's
//! error is a weighted sum of independent pixel errors, whose variances the sensor's noise model
//! gives at each pixel's own value (shot noise, read noise, and the 1/12 DN^2 of rounding).
//!
//! This is what the textbook covariance (the residuals' variance times `(J^T J)^-1`) gets wrong
//! both ways: profiles 0.5 px apart share pixels, so the points' errors are correlated and a wide
//! blur's few independent pixels make the twist noisier than the residuals' scatter says; and at
//! a sharp edge the residuals are mostly the locator's deterministic pattern, which it counts as
//! noise (docs/validation.md, "Honest uncertainty").

use nalgebra::{Matrix3, Point2, Vector2, Vector3};

use super::edges::{
    bilinear_cell, centred_peak, inside_frame, peak_window, profile_gradient, sample_profile,
    PEAK_HALF_SAMPLES,
};
use super::lm::LmResult;
use super::measurer::{Measurer, Params};
use crate::render::Frame;

/// One edge's points with the origin and outward unit normal of the profile line they were
/// sampled on.
pub(super) struct SampledEdge<'a> {
    pub(super) points: &'a [Point2<f64>],
    pub(super) origin: Point2<f64>,
    pub(super) normal: Vector2<f64>,
}

impl Measurer {
    /// The standard error (rad) of the fit's twist from the pixels' noise, for the points of
    /// `edges` (leading, trailing: the fit's residual order). None when the fit's normal matrix
    /// is singular, its Jacobian is not the points', or a point's profile no longer holds a peak.
    pub(super) fn twist_sigma_from_pixels(
        &self,
        frame: &Frame,
        edges: [SampledEdge<'_>; 2],
        fit: &LmResult<Params>,
    ) -> Option<f64> {
        let inverse = fit.normal_matrix.try_inverse()?;
        if fit.jacobian.len() != edges[0].points.len() + edges[1].points.len() {
            return None;
        }
        let width = frame.width() as usize;
        let raw = frame.as_raw();
        let sensor = &self.config.sensor;
        let pixel_variance =
            |k: usize| sensor.variance_dn2(raw[k] as f64 - sensor.dark_offset_dn) + 1.0 / 12.0;
        let mut rows = fit.jacobian.iter();
        let (mut variance, mut weights, mut pairs) = (0.0, Vec::new(), Vec::new());
        for edge in edges {
            pairs.clear();
            for p in edge.points {
                // The twist's change per unit of this point's residual (rad/px). A residual is
                // the point's distance along the model curve's normal, within a degree of the
                // profile's, so the point's offset along its profile moves it one for one.
                let influence = (inverse * rows.next()?)[0];
                weights.clear();
                if !self.locator_weights(frame, edge.origin, edge.normal, p, &mut weights) {
                    return None;
                }
                pairs.extend(weights.iter().map(|&(k, w)| (k, influence * w)));
            }
            variance += weighted_variance(&pairs, width, pixel_variance);
        }
        (variance.is_finite() && variance >= 0.0).then(|| variance.sqrt())
    }

    /// The edge point `p`'s offset along its profile (px) as a linear function of the pixels the
    /// profile samples: `(pixel index, d offset / d value)` pairs pushed onto `out` (a pixel may
    /// appear more than once). The profile is the one `edge_points` sampled through `p` on the
    /// line from `origin` with unit normal `normal`. False when it no longer holds a peak there.
    pub(super) fn locator_weights(
        &self,
        frame: &Frame,
        origin: Point2<f64>,
        normal: Vector2<f64>,
        p: &Point2<f64>,
        out: &mut Vec<(usize, f64)>,
    ) -> bool {
        let half = self.config.profile_half_px;
        let n = (2.0 * half / 0.25).round() as usize + 1;
        let taus: Vec<f64> = (0..n).map(|i| -half + 0.25 * i as f64).collect();
        let c = p - normal * (p - origin).dot(&normal);
        let (width, height) = (frame.width() as usize, frame.height() as usize);
        let (first, last) = (c + normal * taus[0], c + normal * taus[n - 1]);
        if n < 5 || !(inside_frame(&first, width, height) && inside_frame(&last, width, height)) {
            return false;
        }
        let (mut profile, mut grad) = (vec![0.0; n], vec![0.0; n]);
        sample_profile(
            frame.as_raw(),
            width,
            height,
            c,
            normal,
            &taus,
            &mut profile,
        );
        let (step, imax, _) = profile_gradient(&profile, &mut grad);
        let Some((imax, _)) = centred_peak(&grad, imax) else {
            return false;
        };
        let Some((h, d)) = peak_sensitivity(&grad, imax, PEAK_HALF_SAMPLES) else {
            return false;
        };
        // d[i] is d offset / d grad[imax - h + i] (samples per unit gradient); the window keeps
        // off the profile's ends (their gradient is zero), so j - 1 and j + 1 stay inside.
        let at = |i: usize| {
            i.checked_sub(imax - h)
                .and_then(|k| d.get(k))
                .copied()
                .unwrap_or(0.0)
        };
        // grad[i] = -polarity (profile[i + 1] - profile[i - 1]) / 0.5, and the offset is in
        // samples of 0.25 px: d tau / d profile[j] = 0.25 (-2 polarity) (d[j - 1] - d[j + 1]).
        let polarity = if step < 0.0 { -1.0 } else { 1.0 };
        for (j, tau) in taus
            .iter()
            .enumerate()
            .take(imax + h + 2)
            .skip(imax - h - 1)
        {
            let w = -0.5 * polarity * (at(j.wrapping_sub(1)) - at(j + 1));
            if w == 0.0 {
                continue;
            }
            let q = c + normal * *tau;
            let (k, fx, fy) = bilinear_cell(width, height, q.x, q.y);
            out.extend([
                (k, w * (1.0 - fx) * (1.0 - fy)),
                (k + 1, w * fx * (1.0 - fy)),
                (k + width, w * (1.0 - fx) * fy),
                (k + width + 1, w * fx * fy),
            ]);
        }
        true
    }
}

/// The derivatives of [`super::edges::gaussian_peak`]'s offset (samples) with respect to each
/// gradient sample it fits: the half-width `h` used and `2 h + 1` values from `imax - h`. The
/// fit's parameters are `M^-1 A^T W ln g` with `W = g^2`, so a sample's change moves them by
/// `M^-1 a_i (g_i + 2 g_i r_i)` per unit (the first term through the logarithm, the second through
/// the weight, `r_i` the sample's log residual), and the peak `-b / 2c` follows. Zero where the
/// offset is clamped at a sample's distance (it then does not move).
fn peak_sensitivity(g: &[f64], imax: usize, h: usize) -> Option<(usize, Vec<f64>)> {
    let h = peak_window(g, imax, h)?;
    let row = |i: usize| {
        let x = i as f64 - h as f64;
        Vector3::new(1.0, x, x * x)
    };
    let samples = &g[imax - h..=imax + h];
    let mut m = Matrix3::zeros();
    let mut rhs = Vector3::zeros();
    for (i, &v) in samples.iter().enumerate() {
        let a = row(i);
        m += v * v * a * a.transpose();
        rhs += v * v * v.ln() * a;
    }
    let inverse = m.try_inverse()?;
    let theta = inverse * rhs;
    let (b, c) = (theta[1], theta[2]);
    if c >= 0.0 || c.is_nan() {
        return None;
    }
    if (b / (2.0 * c)).abs() >= 1.0 {
        return Some((h, vec![0.0; 2 * h + 1]));
    }
    let per_theta = Vector3::new(0.0, -0.5 / c, 0.5 * b / (c * c));
    let d = samples
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let a = row(i);
            let r = v.ln() - a.dot(&theta);
            per_theta.dot(&(inverse * a)) * v * (1.0 + 2.0 * r)
        })
        .collect();
    Some((h, d))
}

/// `sum_p var(p) (sum of the weights at p)^2` over `(pixel index, weight)` pairs of a
/// `width`-wide frame: the variance of the weighted sum of independent pixels, the weights of a
/// pixel that appears more than once added first (on a dense window around the pixels).
fn weighted_variance(pairs: &[(usize, f64)], width: usize, var: impl Fn(usize) -> f64) -> f64 {
    let Some(&(first, _)) = pairs.first() else {
        return 0.0;
    };
    let (mut x0, mut y0) = (first % width, first / width);
    let (mut x1, mut y1) = (x0, y0);
    for &(k, _) in pairs {
        let (x, y) = (k % width, k / width);
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    let w = x1 - x0 + 1;
    let mut sums = vec![0.0; w * (y1 - y0 + 1)];
    for &(k, v) in pairs {
        sums[(k / width - y0) * w + k % width - x0] += v;
    }
    sums.iter()
        .enumerate()
        .filter(|(_, s)| **s != 0.0)
        .map(|(i, s)| s * s * var((i / w + y0) * width + i % w + x0))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::super::edges::gaussian_peak;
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
                let fd = (gaussian_peak(&up, imax, PEAK_HALF_SAMPLES).expect("up")
                    - gaussian_peak(&down, imax, PEAK_HALF_SAMPLES).expect("down"))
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
        assert!(m.locator_weights(&frame, origin, normal, &p, &mut pairs));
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

    /// A weighted sum's variance: repeated pixels add their weights before squaring.
    #[test]
    fn weighted_variance_adds_repeated_pixels_first() {
        let pairs = [(5, 1.0), (17, 2.0), (5, 0.5), (30, -1.0)];
        let var = |k: usize| k as f64;
        let expected = 1.5f64.powi(2) * 5.0 + 4.0 * 17.0 + 30.0;
        assert!((weighted_variance(&pairs, 12, var) - expected).abs() < 1e-12);
        assert_eq!(weighted_variance(&[], 12, var), 0.0);
    }
}
