//! Modal damping identified from a free-decay record by the Eigensystem Realization Algorithm
//! (Juang and Pappa 1985): the recorded outputs (root, station and tip twist), decimated to a
//! sample time `dt`, fill a block Hankel matrix `H0 = [y_(i+j)]` and its shift `H1`; the SVD
//! `H0 = U S V'` truncated to `order` gives `A = S^-1/2 U' H1 V S^-1/2`, whose eigenvalues z give the
//! modes `lambda = ln(z) / dt`. A free decay from any initial state is the impulse response of that
//! state, so one record suffices; modes are kept when their initial amplitude in the outputs is a
//! visible share of the largest (spurious, noise-fitting modes are weak).

use nalgebra::{Complex, DMatrix};
use serde::Serialize;

/// One identified mode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IdentifiedMode {
    /// Damped frequency (rad/s).
    pub freq_rad_s: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// The mode's initial amplitude in the outputs, relative to the largest mode's (0 to 1).
    pub relative_amplitude: f64,
}

/// Options of an identification.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EraOptions {
    /// Sample time the record is decimated to (s).
    pub dt_s: f64,
    /// Model order (states) kept from the SVD.
    pub order: usize,
    /// Block rows of the Hankel matrix.
    pub block_rows: usize,
    /// Modes below this relative amplitude are dropped.
    pub min_relative_amplitude: f64,
}

impl Default for EraOptions {
    fn default() -> Self {
        Self {
            dt_s: 1.0,
            order: 24,
            block_rows: 60,
            min_relative_amplitude: 0.02,
        }
    }
}

/// Identify the oscillatory modes of `outputs` (each a channel sampled at `t`), sorted by frequency;
/// None when the record is too short for the Hankel matrix or has no signal.
pub fn era_modes(t: &[f64], outputs: &[&[f64]], opts: &EraOptions) -> Option<Vec<IdentifiedMode>> {
    let realization = Realization::new(t, outputs, opts.dt_s, opts.block_rows)?;
    realization.modes(opts.order, opts.min_relative_amplitude)
}

/// The SVD of a record's Hankel matrix, from which a realization of any order is read: one SVD
/// serves every order of a stabilisation diagram.
pub struct Realization {
    u: DMatrix<f64>,
    v_t: DMatrix<f64>,
    s: nalgebra::DVector<f64>,
    h1: DMatrix<f64>,
    channels: usize,
    dt: f64,
}

impl Realization {
    /// The Hankel matrices of `outputs` decimated to `dt_s` with `block_rows` block rows and their
    /// SVD; None when the record is too short or has no signal.
    pub fn new(t: &[f64], outputs: &[&[f64]], dt_s: f64, block_rows: usize) -> Option<Self> {
        let h = t.get(1)? - t[0];
        let every = ((dt_s / h).round() as usize).max(1);
        let dt = every as f64 * h;
        let samples = t.len() / every;
        let m = outputs.len();
        let rows = block_rows;
        if samples < 2 * rows + 2 || m == 0 {
            return None;
        }
        let cols = samples - rows - 1;
        let y = |k: usize, ch: usize| outputs[ch][k * every];
        let hankel =
            |shift: usize| DMatrix::from_fn(rows * m, cols, |r, c| y(r / m + c + shift, r % m));
        let h0 = hankel(0);
        let h1 = hankel(1);
        let svd = h0.svd(true, true);
        let (u, v_t) = (svd.u?, svd.v_t?);
        let s = svd.singular_values;
        if s[0] <= 0.0 || !s[0].is_finite() {
            return None;
        }
        Some(Self {
            u,
            v_t,
            s,
            h1,
            channels: m,
            dt,
        })
    }

    /// The sample time the record was decimated to (s).
    pub fn dt_s(&self) -> f64 {
        self.dt
    }

    /// The modes of the realization of `order` states, sorted by frequency, those below
    /// `min_relative_amplitude` of the strongest dropped; None when fewer than 2 states carry signal.
    pub fn modes(&self, order: usize, min_relative_amplitude: f64) -> Option<Vec<IdentifiedMode>> {
        let (u, v_t, s, h1, m, dt) = (
            &self.u,
            &self.v_t,
            &self.s,
            &self.h1,
            self.channels,
            self.dt,
        );
        let order = order.min(s.iter().filter(|x| **x > 1e-12 * s[0]).count());
        if order < 2 {
            return None;
        }
        let ur = u.columns(0, order);
        let vr = v_t.rows(0, order).transpose();
        let s_isqrt = DMatrix::from_diagonal(&s.rows(0, order).map(|x| 1.0 / x.sqrt()));
        let s_sqrt = DMatrix::from_diagonal(&s.rows(0, order).map(|x| x.sqrt()));
        let a = &s_isqrt * ur.transpose() * h1 * &vr * &s_isqrt;
        // Output matrix (first block row of U S^1/2) and initial state (first column of S^1/2 V').
        let c = ur.rows(0, m) * &s_sqrt;
        let x0 = &s_sqrt * vr.transpose().columns(0, 1);
        Some(modes_of(&a, &c, &x0, dt, min_relative_amplitude))
    }
}

/// The oscillatory modes of the realization `(a, c, x0)` at sample time `dt`: each eigenvalue of
/// positive imaginary part, its amplitude in the outputs from the initial state.
fn modes_of(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
    x0: &DMatrix<f64>,
    dt: f64,
    min_relative_amplitude: f64,
) -> Vec<IdentifiedMode> {
    let order = a.nrows();
    let eig = a.clone().map(|x| Complex::new(x, 0.0));
    let z = a.clone().complex_eigenvalues();
    // Each mode's amplitude: project x0 on the eigenvector (inverse iteration) and map to outputs.
    let mut modes = Vec::new();
    for zi in z.iter().filter(|z| z.im > 1e-9) {
        let lambda = zi.ln() / dt;
        let shifted =
            &eig - DMatrix::<Complex<f64>>::identity(order, order) * (*zi * (1.0 + 1e-10));
        let lu = shifted.lu();
        let mut vec = nalgebra::DVector::from_element(order, Complex::new(1.0, 0.0));
        let mut ok = true;
        for _ in 0..3 {
            match lu.solve(&vec) {
                Some(next) => {
                    let norm = next.norm();
                    vec = next / Complex::new(norm, 0.0);
                }
                None => ok = false,
            }
        }
        if !ok {
            continue;
        }
        // Left eigenvector of the same eigenvalue, for the projection of x0.
        let shifted_t = eig.transpose()
            - DMatrix::<Complex<f64>>::identity(order, order) * (*zi * (1.0 + 1e-10));
        let lu_t = shifted_t.lu();
        let mut w = nalgebra::DVector::from_element(order, Complex::new(1.0, 0.0));
        for _ in 0..3 {
            if let Some(next) = lu_t.solve(&w) {
                let norm = next.norm();
                w = next / Complex::new(norm, 0.0);
            }
        }
        let x0c = x0.map(|x| Complex::new(x, 0.0));
        let wv: Complex<f64> = w.iter().zip(vec.iter()).map(|(a, b)| a * b).sum();
        let coeff: Complex<f64> = w
            .iter()
            .zip(x0c.iter())
            .map(|(a, b)| a * b)
            .sum::<Complex<f64>>()
            / wv;
        let cv = c.map(|x| Complex::new(x, 0.0)) * &vec;
        let amplitude = 2.0 * coeff.norm() * cv.norm();
        modes.push(IdentifiedMode {
            freq_rad_s: lambda.im,
            damping_ratio: -lambda.re / lambda.norm(),
            relative_amplitude: amplitude,
        });
    }
    let top = modes
        .iter()
        .map(|m| m.relative_amplitude)
        .fold(0.0, f64::max);
    if top <= 0.0 {
        return Vec::new();
    }
    for mode in &mut modes {
        mode.relative_amplitude /= top;
    }
    modes.retain(|m| m.relative_amplitude >= min_relative_amplitude && m.damping_ratio.is_finite());
    modes.sort_by(|a, b| a.freq_rad_s.total_cmp(&b.freq_rad_s));
    modes
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three damped sines of known frequency and damping (closed form), seen in two channels with
    /// different mixes: ERA returns each within 1 % of its damping.
    #[test]
    fn recovers_three_modes() {
        let modes = [(0.055, 0.05), (0.12, 0.01), (0.19, 0.002)];
        let h = 0.05;
        let t: Vec<f64> = (0..120_000).map(|i| i as f64 * h).collect();
        let channel = |mix: [f64; 3]| -> Vec<f64> {
            t.iter()
                .map(|t| {
                    modes
                        .iter()
                        .zip(mix)
                        .map(|((wd, z), a)| {
                            let wn = wd / (1.0_f64 - z * z).sqrt();
                            a * (-z * wn * t).exp() * (wd * t + 0.3).cos()
                        })
                        .sum()
                })
                .collect()
        };
        let (a, b) = (channel([1.0, 0.5, 0.3]), channel([0.4, -0.8, 0.6]));
        let found = era_modes(&t, &[&a, &b], &EraOptions::default()).expect("modes");
        for (wd, z) in modes {
            let m = found
                .iter()
                .min_by(|p, q| {
                    (p.freq_rad_s - wd)
                        .abs()
                        .total_cmp(&(q.freq_rad_s - wd).abs())
                })
                .expect("at least one mode");
            assert!((m.freq_rad_s / wd - 1.0).abs() < 1e-3, "{found:?}");
            assert!((m.damping_ratio / z - 1.0).abs() < 0.01, "{z}: {found:?}");
        }
    }
}
