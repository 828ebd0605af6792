//! A small Levenberg-Marquardt solver over four parameters (the measurement's geometry fit).

use nalgebra::{Matrix4, Vector4};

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
    pub normal_matrix: Matrix4<f64>,
    /// The Jacobian rows (step units) behind `normal_matrix`, one per residual; empty when the
    /// fit has none.
    pub jacobian: Vec<Vector4<f64>>,
}

/// A step that improves the cost by less than this fraction of it ends the fit. For a least-squares
/// fit of n residuals of standard deviation s, a Gauss-Newton step's improvement is at least
/// `(d theta / sigma_theta)^2 s^2`, so the step that triggers the stop moved the twist by at most
/// `sqrt(1e-6 (n - 4))` of its standard error (0.015 with the measurement's ~240 edge points), and
/// the step not taken is smaller again by the iteration's contraction (1e-2 to 1e-3 in the loop's
/// fits): the twist is converged to ~1e-4 of its own uncertainty. (At 1e-10, the loop's fits took
/// a third iteration - five more residual evaluations - for steps of 1e-9 rad.)
pub const RELATIVE_STOP: f64 = 1e-6;

/// Levenberg-Marquardt with a forward-difference Jacobian over four parameters.
///
/// `apply(p, d)` moves the parameters by the step `d` (it may clamp or scale them; `probe[j]` is
/// the finite-difference step of coordinate `j` in `d`'s units); `residuals(p)` returns the residual
/// vector and its sum of squares. Stops after 30 iterations, when a step improves the cost by less
/// than [`RELATIVE_STOP`] of itself, or when no damping of the step improves it.
pub fn levenberg_marquardt<P: Copy>(
    start: P,
    probe: [f64; 4],
    apply: impl Fn(&P, &Vector4<f64>) -> P,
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
            let mut jac: Vec<Vector4<f64>> = vec![Vector4::zeros(); r.len()];
            for (j, e) in probe.iter().enumerate() {
                let mut d = Vector4::zeros();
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

/// Levenberg-Marquardt over four parameters with the Jacobian from the caller.
///
/// `residuals(p)` returns the residuals, their sum of squares, and whatever the caller's
/// `jacobian(p, residuals, aux)` needs from that evaluation to return one row of derivatives (in
/// the step's units) per residual, or None when it cannot (the fit then ends with an infinite
/// RMS). Stopping as [`levenberg_marquardt`].
pub fn levenberg_marquardt_with_jacobian<P: Copy, A>(
    start: P,
    apply: impl Fn(&P, &Vector4<f64>) -> P,
    residuals: impl Fn(&P) -> (Vec<f64>, f64, A),
    jacobian: impl Fn(&P, &[f64], &A) -> Option<Vec<Vector4<f64>>>,
) -> LmResult<P> {
    let mut p = start;
    let mut lambda = 1e-3;
    let (mut r, mut cost, mut aux) = residuals(&p);
    let mut iterations = 0;
    let rms = |cost: f64, n: usize| (cost / n.max(1) as f64).sqrt();
    let mut normal_matrix = Matrix4::zeros();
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
        let mut jtj = Matrix4::zeros();
        let mut jtr = Vector4::zeros();
        for (jv, res) in jac.iter().zip(&r) {
            jtj += jv * jv.transpose();
            jtr += jv * *res;
        }
        normal_matrix = jtj;
        last_jacobian = jac;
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
            let (rq, cq, aq) = residuals(&q);
            if rq.len() == r.len() && cq < cost {
                let converged = (cost - cq) < RELATIVE_STOP * cost.max(1e-30);
                p = q;
                r = rq;
                cost = cq;
                aux = aq;
                lambda = (lambda * 0.3).max(1e-9);
                improved = true;
                if converged {
                    return LmResult {
                        params: p,
                        rms: rms(cost, r.len()),
                        iterations,
                        residuals: r,
                        normal_matrix,
                        jacobian: last_jacobian,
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
        residuals: r,
        normal_matrix,
        jacobian: last_jacobian,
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

    /// The standard error of parameter `j` allowing for residuals of unequal variance and
    /// correlated with their neighbours: the sandwich `A^-1 M A^-1` with `A = J^T J` and `M` the
    /// Newey-West estimate `sum_i sum_l w_l J_i r_i r_{i+l} J_{i+l}^T` over pairs up to `L` rows
    /// apart within each of `runs` (consecutive rows along one edge), Bartlett weights
    /// `w_l = 1 - l / (L + 1)`, times n / (n - 4). `L` is `lag(run length)`: [`newey_west_lag`]
    /// for the usual rule, `|_| 0` for White's heteroscedasticity-consistent estimate. None when
    /// the normal matrix is singular or the Jacobian does not match the residuals.
    pub fn sigma_correlated(
        &self,
        j: usize,
        runs: &[std::ops::Range<usize>],
        lag: impl Fn(usize) -> usize,
    ) -> Option<f64> {
        let (r, jac) = (&self.residuals, &self.jacobian);
        if r.len() != jac.len() || r.len() <= 4 || j >= 4 {
            return None;
        }
        // Only row j of A^-1 enters: var_j = a^T M a with a = A^-1 e_j, so each row reduces to
        // the scalar u_i = (a . J_i) r_i.
        let a = self.normal_matrix.try_inverse()?.column(j).into_owned();
        let u: Vec<f64> = jac.iter().zip(r).map(|(ji, ri)| a.dot(ji) * ri).collect();
        let mut var = 0.0;
        for run in runs {
            let u = u.get(run.clone())?;
            let lag = lag(u.len());
            for l in 0..=lag.min(u.len().saturating_sub(1)) {
                let w = if l == 0 {
                    1.0
                } else {
                    2.0 * (1.0 - l as f64 / (lag + 1) as f64)
                };
                var += w * u.iter().zip(&u[l..]).map(|(x, y)| x * y).sum::<f64>();
            }
        }
        let n = r.len() as f64;
        let var = var * n / (n - 4.0);
        (var.is_finite() && var >= 0.0).then(|| var.sqrt())
    }
}

/// The Newey-West bandwidth rule of thumb for the Bartlett kernel, `floor(4 (n / 100)^(2/9))`
/// (Newey and West 1994, "Automatic lag selection in covariance matrix estimation"): 4 for the
/// 100-270 points of one edge.
pub fn newey_west_lag(n: usize) -> usize {
    (4.0 * (n as f64 / 100.0).powf(2.0 / 9.0)).floor() as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y = A exp(-k x) + B x + C sampled without noise: the fit recovers the four coefficients to
    /// 1e-7 (the finite-difference Jacobian sets the tolerance: with no noise the cost falls by orders of
    /// magnitude per step, so the relative stop is never what ends it), from a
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

    /// A cubic fitted to 200 points whose noise is a moving average z_i + 0.8 z_(i-1) (correlation
    /// rho = 0.8 / 1.64 = 0.49 between neighbours, none beyond): the textbook covariance, which
    /// assumes independent residuals, is low by the long-run factor 1 + 2 rho = 1.98 (asserted
    /// below 0.6 of the observed variance); the Newey-West estimate at lag 4 keeps the Bartlett
    /// weight 2 (1 - 1/5) = 1.6 of the lag-1 term's 2, so its expectation is
    /// (1 + 1.6 rho) / (1 + 2 rho) = 0.90 of the truth. Over 2000 draws the mean estimate is
    /// within 0.08 of that (the observed variance's sampling error is 3 %, and the residuals of
    /// a 4-parameter fit are a little smaller than the noise).
    #[test]
    fn newey_west_sigma_follows_correlated_noise() {
        let xs: Vec<f64> = (0..200).map(|i| i as f64 / 100.0 - 1.0).collect();
        let model = |p: &Vector4<f64>, x: f64| p[0] + p[1] * x + p[2] * x * x + p[3] * x * x * x;
        // xorshift64* and Box-Muller, independent of the crate's generators.
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut uniform = || {
            state ^= state >> 12;
            state ^= state << 25;
            state ^= state >> 27;
            ((state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let mut normal = || {
            let (a, b) = (uniform(), uniform());
            (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
        };
        let (mut est, mut hac, mut textbook) = (Vec::new(), 0.0, 0.0);
        let draws = 2000;
        for _ in 0..draws {
            let z: Vec<f64> = (0..=xs.len()).map(|_| normal()).collect();
            let ys: Vec<f64> = (0..xs.len()).map(|i| z[i + 1] + 0.8 * z[i]).collect();
            let residuals = |p: &Vector4<f64>| {
                let r: Vec<f64> = xs.iter().zip(&ys).map(|(&x, y)| model(p, x) - y).collect();
                let cost = r.iter().map(|v| v * v).sum();
                (r, cost)
            };
            let fit = levenberg_marquardt(Vector4::zeros(), [1e-6; 4], |p, d| p + d, residuals);
            est.push(fit.params[0]);
            let s = fit
                .sigma_correlated(0, &[0..xs.len()], newey_west_lag)
                .expect("sigma");
            hac += s * s / draws as f64;
            let t = fit.sigma(0, xs.len()).expect("sigma");
            textbook += t * t / draws as f64;
        }
        let mean = est.iter().sum::<f64>() / draws as f64;
        let observed = est.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (draws - 1) as f64;
        assert_eq!(newey_west_lag(xs.len()), 4);
        let rho = 0.8 / (1.0 + 0.8 * 0.8);
        let expected = (1.0 + 2.0 * (1.0 - 1.0 / 5.0) * rho) / (1.0 + 2.0 * rho);
        assert!(
            (hac / observed - expected).abs() < 0.08,
            "Newey-West {hac} vs observed {observed}: {} (expected {expected})",
            hac / observed
        );
        assert!(
            textbook / observed < 0.6,
            "textbook {textbook} vs observed {observed}"
        );
    }
}
