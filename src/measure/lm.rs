//! A small Levenberg-Marquardt solver over five parameters (the measurement's geometry fit).

use nalgebra::{Matrix5, Vector5};

/// The result of [`levenberg_marquardt`].
#[derive(Debug, Clone)]
pub struct LmResult<P> {
    /// The parameters at the end.
    pub params: P,
    /// RMS of the residuals there (infinite when the residual count changed under a probe).
    pub rms: f64,
    /// Iterations used.
    pub iterations: usize,
    /// The residuals at `params` (empty when the fit could not evaluate them).
    pub residuals: Vec<f64>,
    /// `J^T J` of the last Jacobian computed (at the end, or one converged step before it), in
    /// the step's units: its inverse times the residual variance is the parameters' covariance.
    pub normal_matrix: Matrix5<f64>,
    /// The Jacobian rows (step units) behind `normal_matrix`, one per residual; empty when the
    /// fit has none.
    pub jacobian: Vec<Vector5<f64>>,
}

/// A step that improves the cost by less than this fraction of it ends the fit. For a least-squares
/// fit of n residuals of standard deviation s, a Gauss-Newton step's improvement is at least
/// `(d theta / sigma_theta)^2 s^2`, so the step that triggers the stop moved the twist by at most
/// `sqrt(1e-6 (n - 5))` of its standard error (0.015 with the measurement's ~240 edge points), and
/// the step not taken is smaller again by the iteration's contraction (1e-2 to 1e-3 in the loop's
/// fits): the twist is converged to ~1e-4 of its own uncertainty. (At 1e-10, the loop's fits took
/// a third iteration - five more residual evaluations - for steps of 1e-9 rad.)
pub const RELATIVE_STOP: f64 = 1e-6;

/// The number of parameters the solver fits (the size of its step, `Vector5`).
const PARAMETERS: usize = 5;

/// Levenberg-Marquardt with a forward-difference Jacobian over five parameters.
///
/// `apply(p, d)` moves the parameters by the step `d` (it may clamp or scale them; `probe[j]` is
/// the finite-difference step of coordinate `j` in `d`'s units); `residuals(p)` returns the residual
/// vector and its sum of squares. Stops after 30 iterations, when a step improves the cost by less
/// than [`RELATIVE_STOP`] of itself, or when no damping of the step improves it.
pub fn levenberg_marquardt<P: Copy>(
    start: P,
    probe: [f64; 5],
    apply: impl Fn(&P, &Vector5<f64>) -> P,
    residuals: impl Fn(&P) -> (Vec<f64>, f64),
) -> LmResult<P> {
    levenberg_marquardt_with_jacobian(
        start,
        &apply,
        |p| {
            let (r, cost) = residuals(p);
            (r, cost, ())
        },
        |p, r, _| {
            let mut jac: Vec<Vector5<f64>> = vec![Vector5::zeros(); r.len()];
            for (j, e) in probe.iter().enumerate() {
                let mut d = Vector5::zeros();
                d[j] = *e;
                let (rq, _) = residuals(&apply(p, &d));
                if rq.len() != r.len() {
                    return None;
                }
                for (row, (a, b)) in jac.iter_mut().zip(rq.iter().zip(r)) {
                    row[j] = (a - b) / e;
                }
            }
            Some(jac)
        },
    )
}

/// Levenberg-Marquardt over five parameters with the Jacobian from the caller.
///
/// `residuals(p)` returns the residuals, their sum of squares, and whatever the caller's
/// `jacobian(p, residuals, aux)` needs from that evaluation to return one row of derivatives (in
/// the step's units) per residual, or None when it cannot (the fit then ends with an infinite
/// RMS). Stopping as [`levenberg_marquardt`].
pub fn levenberg_marquardt_with_jacobian<P: Copy, A>(
    start: P,
    apply: impl Fn(&P, &Vector5<f64>) -> P,
    residuals: impl Fn(&P) -> (Vec<f64>, f64, A),
    jacobian: impl Fn(&P, &[f64], &A) -> Option<Vec<Vector5<f64>>>,
) -> LmResult<P> {
    let mut p = start;
    let mut lambda = 1e-3;
    let (mut r, mut cost, mut aux) = residuals(&p);
    let mut iterations = 0;
    let rms = |cost: f64, n: usize| (cost / n.max(1) as f64).sqrt();
    let mut normal_matrix = Matrix5::zeros();
    let mut last_jacobian = Vec::new();
    for _ in 0..30 {
        iterations += 1;
        let Some(jac) = jacobian(&p, &r, &aux).filter(|j| j.len() == r.len()) else {
            return LmResult {
                params: p,
                rms: f64::INFINITY,
                iterations,
                residuals: Vec::new(),
                normal_matrix,
                jacobian: Vec::new(),
            };
        };
        let mut jtj = Matrix5::zeros();
        let mut jtr = Vector5::zeros();
        for (jv, res) in jac.iter().zip(&r) {
            jtj += jv * jv.transpose();
            jtr += jv * *res;
        }
        normal_matrix = jtj;
        last_jacobian = jac;
        let mut improved = false;
        for _ in 0..8 {
            let mut a = jtj;
            for d in 0..PARAMETERS {
                a[(d, d)] = a[(d, d)] * (1.0 + lambda) + 1e-12;
            }
            let Some(step) = a.lu().solve(&(-jtr)) else {
                break;
            };
            let q = apply(&p, &step);
            let (rq, cq, aq) = residuals(&q);
            if rq.len() == r.len() && cq < cost {
                let converged = (cost - cq) < RELATIVE_STOP * cost.max(1e-30);
                p = q;
                r = rq;
                cost = cq;
                aux = aq;
                lambda = (lambda * 0.3).max(1e-9);
                improved = !converged;
                break;
            }
            lambda *= 10.0;
        }
        // Ended: no step improved the cost, or the one taken improved it by less than the stop.
        if !improved {
            break;
        }
    }
    LmResult {
        params: p,
        rms: rms(cost, r.len()),
        iterations,
        residuals: r,
        normal_matrix,
        jacobian: last_jacobian,
    }
}

impl<P> LmResult<P> {
    /// The standard error of parameter `j` (in the step's units) from `n` residuals: the residual
    /// variance over n - 5 degrees of freedom times the diagonal of `(J^T J)^-1`, the textbook
    /// covariance of a least-squares fit. None when the normal matrix is singular.
    pub fn sigma(&self, j: usize, n: usize) -> Option<f64> {
        let n = n as f64;
        let variance = self.rms * self.rms * n / (n - PARAMETERS as f64).max(1.0);
        let var = self.normal_matrix.try_inverse()?[(j, j)] * variance;
        (var.is_finite() && var >= 0.0).then(|| var.sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y = A exp(-k x) + B x + C + D x^2 sampled without noise: the fit recovers the five coefficients to
    /// 1e-7 (the finite-difference Jacobian sets the tolerance: with no noise the cost falls by orders of
    /// magnitude per step, so the relative stop is never what ends it), from a
    /// start 30-50 % off.
    #[test]
    fn recovers_a_closed_form_curve() {
        let truth = Vector5::new(2.0, 0.7, -0.3, 0.5, 0.04);
        let xs: Vec<f64> = (0..40).map(|i| i as f64 * 0.1).collect();
        let model =
            |p: &Vector5<f64>, x: f64| p[0] * (-p[1] * x).exp() + p[2] * x + p[3] + p[4] * x * x;
        let ys: Vec<f64> = xs.iter().map(|&x| model(&truth, x)).collect();
        let residuals = |p: &Vector5<f64>| {
            let r: Vec<f64> = xs.iter().zip(&ys).map(|(&x, y)| model(p, x) - y).collect();
            let cost = r.iter().map(|v| v * v).sum();
            (r, cost)
        };
        let fit = levenberg_marquardt(
            Vector5::new(3.0, 1.0, -0.2, 0.3, 0.06),
            [1e-7; 5],
            |p, d| p + d,
            residuals,
        );
        assert!((fit.params - truth).abs().max() < 1e-7, "{:?}", fit.params);
        assert!(fit.rms < 1e-9);
    }
}
