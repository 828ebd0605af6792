//! The geometry fit: a small Levenberg-Marquardt solver over four parameters, and the residuals
//! that tie the measurer's edge points to the projected model of the blade near the station.

use nalgebra::{Matrix4, Point2, Vector2, Vector4};

use super::measurer::{Edge, Measurer, Params, PRESSURE_SCALE};

/// The result of [`levenberg_marquardt`].
#[derive(Debug, Clone, Copy)]
pub struct LmResult<P> {
    /// The parameters at the end.
    pub params: P,
    /// RMS of the residuals there (infinite when the residual count changed under a probe).
    pub rms: f64,
    /// Iterations used.
    pub iterations: usize,
    /// `J^T J` of the last Jacobian computed (at the end, or one converged step before it), in
    /// the step's units: its inverse times the residual variance is the parameters' covariance.
    pub normal_matrix: Matrix4<f64>,
}

/// Levenberg-Marquardt with a forward-difference Jacobian over four parameters.
///
/// `apply(p, d)` moves the parameters by the step `d` (it may clamp or scale them; `probe[j]` is
/// the finite-difference step of coordinate `j` in `d`'s units); `residuals(p)` returns the residual
/// vector and its sum of squares. Stops after 30 iterations, when a step improves the cost by less
/// than 1e-10 of itself, or when no damping of the step improves it.
pub fn levenberg_marquardt<P: Copy>(
    start: P,
    probe: [f64; 4],
    apply: impl Fn(&P, &Vector4<f64>) -> P,
    residuals: impl Fn(&P) -> (Vec<f64>, f64),
) -> LmResult<P> {
    let mut p = start;
    let mut lambda = 1e-3;
    let (mut r, mut cost) = residuals(&p);
    let mut iterations = 0;
    let rms = |cost: f64, n: usize| (cost / n.max(1) as f64).sqrt();
    let mut normal_matrix = Matrix4::zeros();
    for _ in 0..30 {
        iterations += 1;
        let mut jac: Vec<Vector4<f64>> = vec![Vector4::zeros(); r.len()];
        for (j, e) in probe.iter().enumerate() {
            let mut d = Vector4::zeros();
            d[j] = *e;
            let (rq, _) = residuals(&apply(&p, &d));
            if rq.len() != r.len() {
                return LmResult {
                    params: p,
                    rms: f64::INFINITY,
                    iterations,
                    normal_matrix,
                };
            }
            for (row, (a, b)) in jac.iter_mut().zip(rq.iter().zip(&r)) {
                row[j] = (a - b) / e;
            }
        }
        let mut jtj = Matrix4::zeros();
        let mut jtr = Vector4::zeros();
        for (jv, res) in jac.iter().zip(&r) {
            jtj += jv * jv.transpose();
            jtr += jv * *res;
        }
        normal_matrix = jtj;
        let mut improved = false;
        for _ in 0..8 {
            let mut a = jtj;
            for d in 0..4 {
                a[(d, d)] = a[(d, d)] * (1.0 + lambda) + 1e-12;
            }
            let Some(step) = a.lu().solve(&(-jtr)) else {
                break;
            };
            let q = apply(&p, &step);
            let (rq, cq) = residuals(&q);
            if rq.len() == r.len() && cq < cost {
                let converged = (cost - cq) < 1e-10 * cost.max(1e-30);
                p = q;
                r = rq;
                cost = cq;
                lambda = (lambda * 0.3).max(1e-9);
                improved = true;
                if converged {
                    return LmResult {
                        params: p,
                        rms: rms(cost, r.len()),
                        iterations,
                        normal_matrix,
                    };
                }
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    LmResult {
        params: p,
        rms: rms(cost, r.len()),
        iterations,
        normal_matrix,
    }
}

impl<P> LmResult<P> {
    /// The standard error of parameter `j` (in the step's units) from `n` residuals: the residual
    /// variance over n - 4 degrees of freedom times the diagonal of `(J^T J)^-1`, the textbook
    /// covariance of a least-squares fit. None when the normal matrix is singular.
    pub fn sigma(&self, j: usize, n: usize) -> Option<f64> {
        let n = n as f64;
        let variance = self.rms * self.rms * n / (n - 4.0).max(1.0);
        let var = self.normal_matrix.try_inverse()?[(j, j)] * variance;
        (var.is_finite() && var >= 0.0).then(|| var.sqrt())
    }
}

impl Measurer {
    /// Levenberg-Marquardt on (theta, gradient, curvature, pressure) over the normal distances of
    /// both edges' points to the projected model curves. The twist's span curvature matters: over
    /// the +/-18 m of span the edge windows cover, a 45 deg collective bends 0.36 deg away from its
    /// tangent.
    pub(super) fn fit(
        &self,
        le: &[Point2<f64>],
        te: &[Point2<f64>],
        start: Params,
    ) -> LmResult<Params> {
        let apply = |p: &Params, d: &Vector4<f64>| Params {
            theta: p.theta + d[0],
            gradient: p.gradient + d[1],
            curvature: p.curvature + d[2],
            pressure: (p.pressure + d[3] * PRESSURE_SCALE).max(0.0),
        };
        levenberg_marquardt(start, [1e-6, 1e-7, 1e-8, 1e-3], apply, |p| {
            self.residuals(le, te, p)
        })
    }

    /// Normal distances of the points to the model's projected edge curves, and their squared sum.
    fn residuals(&self, le: &[Point2<f64>], te: &[Point2<f64>], p: &Params) -> (Vec<f64>, f64) {
        let mut out = Vec::with_capacity(le.len() + te.len());
        for (edge, pts) in [(Edge::Leading, le), (Edge::Trailing, te)] {
            // The curve near the station as a polyline in span covering the sampled window and a
            // margin; each point's distance is to the segment it projects onto (1.5 px segments,
            // straight to 1e-4 px).
            let window_px = self.window_px(edge, p);
            let half = self.span_for_px(edge, p, window_px + 10.0);
            let n = ((2.0 * (window_px + 10.0)) / 1.5).ceil() as usize;
            let spans = self.span_samples(half, n);
            let curve: Option<Vec<Point2<f64>>> =
                spans.iter().map(|&r| self.edge_px(edge, r, p)).collect();
            let Some(curve) = curve else {
                return (Vec::new(), f64::INFINITY);
            };
            let mut hint = None;
            for q in pts {
                let (d, idx) = distance_to_polyline(&curve, q, hint);
                hint = Some(idx);
                out.push(d);
            }
        }
        let cost = out.iter().map(|r| r * r).sum();
        (out, cost)
    }
}

/// Signed distance from q to a polyline (by the nearest segment's left normal) and that segment's
/// index. With a hint (the previous point's segment; the points run along the curve) only nearby
/// segments are searched.
fn distance_to_polyline(
    curve: &[Point2<f64>],
    q: &Point2<f64>,
    hint: Option<usize>,
) -> (f64, usize) {
    let mut best = f64::INFINITY;
    let mut signed = f64::INFINITY;
    let mut best_idx = 0;
    let segments = curve.len().saturating_sub(1);
    let range = match hint {
        Some(h) => h.saturating_sub(3)..(h + 4).min(segments),
        None => 0..segments,
    };
    for i in range {
        let (a, b) = (curve[i], curve[i + 1]);
        let d = b - a;
        let len2 = d.norm_squared();
        if len2 == 0.0 {
            continue;
        }
        let t = ((q - a).dot(&d) / len2).clamp(0.0, 1.0);
        let foot = a + d * t;
        let dist = (q - foot).norm();
        if dist < best {
            best = dist;
            best_idx = i;
            let n = Vector2::new(-d.y, d.x) / len2.sqrt();
            signed = (q - a).dot(&n);
        }
    }
    (signed, best_idx)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y = A exp(-k x) + B x + C sampled without noise: the fit recovers the four coefficients to
    /// 1e-7 (the finite-difference Jacobian and the 1e-10 relative stop set the tolerance), from a
    /// start 30-50 % off.
    #[test]
    fn recovers_a_closed_form_curve() {
        let truth = Vector4::new(2.0, 0.7, -0.3, 0.5);
        let xs: Vec<f64> = (0..40).map(|i| i as f64 * 0.1).collect();
        let model = |p: &Vector4<f64>, x: f64| p[0] * (-p[1] * x).exp() + p[2] * x + p[3];
        let ys: Vec<f64> = xs.iter().map(|&x| model(&truth, x)).collect();
        let residuals = |p: &Vector4<f64>| {
            let r: Vec<f64> = xs.iter().zip(&ys).map(|(&x, y)| model(p, x) - y).collect();
            let cost = r.iter().map(|v| v * v).sum();
            (r, cost)
        };
        let fit = levenberg_marquardt(
            Vector4::new(3.0, 1.0, -0.2, 0.3),
            [1e-7; 4],
            |p, d| p + d,
            residuals,
        );
        assert!((fit.params - truth).abs().max() < 1e-7, "{:?}", fit.params);
        assert!(fit.rms < 1e-9);
    }

    /// The signed distance to a polyline is the distance to the nearest segment, positive on the
    /// left of the direction of travel.
    #[test]
    fn polyline_distance() {
        let curve = [
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(2.0, 1.0),
        ];
        let (d, i) = distance_to_polyline(&curve, &Point2::new(0.5, 0.25), None);
        assert!((d - 0.25).abs() < 1e-12 && i == 0);
        let (d, i) = distance_to_polyline(&curve, &Point2::new(2.0, 0.0), None);
        assert!((d + 0.5f64.sqrt()).abs() < 1e-12 && i == 1, "{d} {i}");
    }
}
