//! An LQG outer loop for a position-source root, designed on the inner-loop-closed model with the
//! camera in the design model: its sample-and-hold and transport delay as a first-order Pade
//! delay of `T_s / 2 + delay`, its noise as the Kalman filter's measurement noise.
//!
//! Both Riccati equations are solved with the matrix sign function of the Hamiltonian (Roberts
//! 1971, with Byers's determinant scaling): `sign(H)` splits the stable invariant subspace, spanned
//! by `[I; P]`, so `[S12; S22 + I] P = -[S11 + I; S21]` gives the stabilising solution.

use nalgebra::{DMatrix, DVector};

use super::law::OuterLaw;
use super::plant::InnerLoopPlant;

/// Why an LQG design failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LqgError {
    /// The sign iteration met a singular matrix or did not converge.
    #[error("the Riccati equation ({which}) has no stabilising solution: {why}")]
    Riccati {
        /// Which equation (regulator or filter).
        which: &'static str,
        /// What went wrong.
        why: String,
    },
}

/// The design model and weights.
#[derive(Debug, Clone, PartialEq)]
pub struct LqgDesign {
    /// Inner-loop-closed plant: `x' = a x + b theta_cmd`.
    pub a: DMatrix<f64>,
    /// Its input column (theta_cmd).
    pub b: DVector<f64>,
    /// Its output row (y = theta_station - theta_1).
    pub c: DVector<f64>,
    /// State weight Q (x' Q x; e.g. the blade's energy matrix times a weight).
    pub q: DMatrix<f64>,
    /// Weight on u^2 (1/rad^2).
    pub r: f64,
    /// Process noise covariance W (on x').
    pub w: DMatrix<f64>,
    /// Measurement noise spectral density V (rad^2 s): sigma^2 T_s for a sampled sensor.
    pub v: f64,
    /// The sensor's delay in the design model (s): T_s / 2 + transport delay; 0 for none.
    pub delay_s: f64,
}

/// The LQG outer loop's weights, as a scenario gives them (`[controller] lqg_*`, `[sensing]
/// camera_rate_hz`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LqgWeights {
    /// Weight on the blade's twist energy, per J (per rad^2 of command).
    pub energy_weight_per_j: f64,
    /// A white torque's spectral density on every rung (N^2 m^2 s).
    pub process_noise_nm2_s: f64,
    /// The camera's 1-sigma noise per frame (rad).
    pub sensor_noise_rad: f64,
    /// The camera's frame rate (Hz).
    pub sample_rate_hz: f64,
    /// The sensor's delay in the design model (s; first-order Pade); 0 for none.
    pub model_delay_s: f64,
}

/// The LQG outer loop on an inner-loop plant: the blade's energy
/// ([`InnerLoopPlant::energy_matrix`]) times the energy weight as the state weight, unit weight
/// on the command, a white torque on every rung as the process noise, and the camera's noise as
/// the Kalman filter's measurement noise density, `sigma^2 / rate`.
pub fn design_on_plant(plant: &InnerLoopPlant, weights: &LqgWeights) -> Result<OuterLaw, LqgError> {
    let sigma = weights.sensor_noise_rad;
    design(&LqgDesign {
        a: plant.a.clone(),
        b: plant.b.clone(),
        c: plant.c.clone(),
        q: plant.energy_matrix() * weights.energy_weight_per_j,
        r: 1.0,
        w: plant.torque_noise_covariance(weights.process_noise_nm2_s),
        v: sigma * sigma / weights.sample_rate_hz,
        delay_s: weights.model_delay_s,
    })
}

/// The stabilising solution of `A' P + P A - P G P + Q = 0` (G = B R^-1 B'), by the sign function.
pub fn care(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    which: &'static str,
) -> Result<DMatrix<f64>, LqgError> {
    let n = a.nrows();
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let fail = |why: String| LqgError::Riccati { which, why };
    let mut z = h;
    for iter in 0..200 {
        let lu = z.clone().lu();
        // Byers's scaling: |det Z|^(-1/(2n)), from the LU's diagonal in logs.
        let det_log: f64 = lu.u().diagonal().iter().map(|d| d.abs().ln()).sum();
        let inv = lu
            .try_inverse()
            .ok_or_else(|| fail(format!("singular iterate at step {iter}")))?;
        let c = (-det_log / (2 * n) as f64).exp();
        let c = if c.is_finite() && c > 0.0 { c } else { 1.0 };
        let next = (&z * c + inv / c) * 0.5;
        let change = (&next - &z).norm() / next.norm();
        z = next;
        if change < 1e-12 {
            break;
        }
        if iter == 199 {
            return Err(fail(format!("no convergence (last change {change:.1e})")));
        }
    }
    let eye = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&z.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&(z.view((n, n), (n, n)) + &eye));
    let mut rhs = DMatrix::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(z.view((0, 0), (n, n)) + &eye)));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-z.view((n, 0), (n, n))));
    let p = lhs
        .svd(true, true)
        .solve(&rhs, 1e-14)
        .map_err(|e| fail(e.to_string()))?;
    let p = (&p + p.transpose()) * 0.5;
    if p.iter().any(|v| !v.is_finite()) {
        return Err(fail("non-finite solution".into()));
    }
    Ok(p)
}

/// The LQG outer loop `u = K(s) y` for the design: states `x_hat` of the (delay-augmented) model,
/// `x_hat' = A x_hat + B (theta_ref + u) + L (y - C x_hat)`, `u = -K x_hat`.
pub fn design(d: &LqgDesign) -> Result<OuterLaw, LqgError> {
    let n = d.a.nrows();
    // Augment with the Pade delay z' = (2/tau)(C x - z), y_delayed = 2 z - C x.
    let (a, b, c, q, w) = if d.delay_s > 0.0 {
        let k = 2.0 / d.delay_s;
        let mut a = DMatrix::zeros(n + 1, n + 1);
        a.view_mut((0, 0), (n, n)).copy_from(&d.a);
        for j in 0..n {
            a[(n, j)] = k * d.c[j];
        }
        a[(n, n)] = -k;
        let mut b = DVector::zeros(n + 1);
        b.rows_mut(0, n).copy_from(&d.b);
        let mut c = DVector::zeros(n + 1);
        c.rows_mut(0, n).copy_from(&(-&d.c));
        c[n] = 2.0;
        let mut q = DMatrix::zeros(n + 1, n + 1);
        q.view_mut((0, 0), (n, n)).copy_from(&d.q);
        let mut w = DMatrix::zeros(n + 1, n + 1);
        w.view_mut((0, 0), (n, n)).copy_from(&d.w);
        (a, b, c, q, w)
    } else {
        (
            d.a.clone(),
            d.b.clone(),
            d.c.clone(),
            d.q.clone(),
            d.w.clone(),
        )
    };
    let g = &b * b.transpose() / d.r;
    let p = care(&a, &g, &q, "regulator")?;
    let k: DVector<f64> = (b.transpose() * &p).transpose() / d.r;
    let gf = &c * c.transpose() / d.v;
    let pf = care(&a.transpose(), &gf, &w, "filter")?;
    let l: DVector<f64> = &pf * &c / d.v;
    let ac = &a - &b * k.transpose() - &l * c.transpose();
    // Reference scaling: the loop's DC gain from theta_ref to the root with the plain reference
    // is g0 = 1 + u/theta_ref; scaling the reference by 1 / g0 makes the held root follow it.
    let n_all = a.nrows();
    let mut big = DMatrix::zeros(2 * n_all, 2 * n_all);
    big.view_mut((0, 0), (n_all, n_all)).copy_from(&a);
    big.view_mut((0, n_all), (n_all, n_all))
        .copy_from(&(-(&b * k.transpose())));
    big.view_mut((n_all, 0), (n_all, n_all))
        .copy_from(&(&l * c.transpose()));
    big.view_mut((n_all, n_all), (n_all, n_all)).copy_from(&ac);
    let mut rhs = DVector::zeros(2 * n_all);
    rhs.rows_mut(0, n_all).copy_from(&b);
    rhs.rows_mut(n_all, n_all).copy_from(&b);
    // x_dc = -big^-1 rhs theta_ref; u = -k x_hat; the plant input is theta_ref + u.
    let d_r = match big.lu().solve(&rhs) {
        Some(x) => {
            let u_per_ref = k.dot(&x.rows(n_all, n_all));
            let g0 = 1.0 + u_per_ref;
            if g0.abs() > 1e-6 {
                1.0 / g0 - 1.0
            } else {
                0.0
            }
        }
        None => 0.0,
    };
    Ok(OuterLaw {
        a: ac,
        b_y: l,
        b_r: b * (1.0 + d_r),
        c: -k,
        d: 0.0,
        d_r,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scalar CARE has the closed form P = (a + sqrt(a^2 + g q)) / g.
    #[test]
    fn scalar_care_closed_form() {
        for (a, g, q) in [(-0.5, 2.0, 3.0), (0.7, 1.0, 0.1), (0.0, 4.0, 1.0)] {
            let p = care(
                &DMatrix::from_element(1, 1, a),
                &DMatrix::from_element(1, 1, g),
                &DMatrix::from_element(1, 1, q),
                "test",
            )
            .expect("solvable");
            let expect = (a + (a * a + g * q).sqrt()) / g;
            assert!((p[(0, 0)] - expect).abs() < 1e-10, "{a} {g} {q}: {p}");
        }
    }

    /// A lightly damped oscillator: the residual of the Riccati equation vanishes and the closed
    /// loop A - G P is stable.
    #[test]
    fn oscillator_care_residual_and_stability() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -0.0025, -1e-6]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let g = &b * b.transpose() * 10.0;
        let q = DMatrix::identity(2, 2);
        let p = care(&a, &g, &q, "test").expect("solvable");
        let resid = a.transpose() * &p + &p * &a - &p * &g * &p + &q;
        assert!(resid.norm() < 1e-9 * p.norm(), "{resid}");
        let closed = &a - &g * &p;
        assert!(closed.complex_eigenvalues().iter().all(|z| z.re < 0.0));
    }
}
