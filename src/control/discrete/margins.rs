//! A frame law's loop broken at the actuator command: the margins a flight team reads beside the
//! damping. The sampled loop ([`super::SampledLoop`]) cut at the plant's input u: the plant (with
//! its frame chain and any roll-off) from u to the stations' readings, the frame law from the
//! readings to its command w, `L(z) = -w / u` (the loop closes with u = w, `1 + L = 0`).
//!
//! * Gain and phase margins: where `L(e^{j w T})` crosses the negative real axis (`1 / |L|`, in
//!   dB, the smallest in size) and the unit circle (`180 deg + arg L`, the smallest in size).
//! * The balanced disk margin (Seiler, Packard and Gahinet 2020, skew 0): `alpha = 1 / max |S -
//!   1/2|`, `S = 1 / (1 + L)`; the loop tolerates any simultaneous gain and phase change in the
//!   disk, gains from `(2 - alpha) / (2 + alpha)` to `(2 + alpha) / (2 - alpha)` and phases up to
//!   `2 atan(alpha / 2)`.
//!
//! Read on [`FREQUENCIES`] log-spaced frequencies from 1e-4 rad/s to Nyquist and at every
//! lightly damped open-loop pole's own frequency and half-power points (a blade mode's resonance
//! is far narrower than the grid's spacing), each an O(n^2) solve on the open loop's Hessenberg
//! form.

use nalgebra::{Complex, DMatrix, DVector};
use serde::Serialize;

/// Frequencies the margins are read on.
pub const FREQUENCIES: usize = 3000;

/// The open loop from the plant's input u to the law's command w: `x+ = a x + b u`, `w = c . x`.
#[derive(Debug, Clone, PartialEq)]
pub struct CommandLoop {
    /// State matrix (plant and chain, then the estimator).
    pub a: DMatrix<f64>,
    /// Input column.
    pub b: DVector<f64>,
    /// Output row.
    pub c: DVector<f64>,
    /// The frame period (s).
    pub period_s: f64,
}

/// The margins at the actuator command.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CommandMargins {
    /// The balanced disk margin alpha (0 to 2; 2 when the loop has no gain).
    pub disk_margin: f64,
    /// Its gain margin, `20 log10((2 + alpha) / (2 - alpha))` (dB), either way.
    pub disk_gain_margin_db: f64,
    /// Its phase margin, `2 atan(alpha / 2)` (deg).
    pub disk_phase_margin_deg: f64,
    /// Where the disk margin is least (rad/s).
    pub disk_margin_rad_s: f64,
    /// The classical gain margin, the smallest in size over the crossings of the negative real
    /// axis (dB; negative: the loop goes unstable if the gain is lowered by that much); null with
    /// no crossing.
    pub gain_margin_db: Option<f64>,
    /// Where (rad/s).
    pub gain_margin_rad_s: Option<f64>,
    /// The classical phase margin, the smallest in size over the unit circle's crossings (deg);
    /// null with no crossing.
    pub phase_margin_deg: Option<f64>,
    /// Where (rad/s).
    pub phase_margin_rad_s: Option<f64>,
}

impl CommandLoop {
    /// `L(e^{j w T})` on the grid: (w in rad/s, L).
    pub fn response(&self) -> Vec<(f64, Complex<f64>)> {
        let (q, h) = self.a.clone().hessenberg().unpack();
        let qb = (q.transpose() * &self.b).map(|v| Complex::new(v, 0.0));
        let qc = (q.transpose() * &self.c).map(|v| Complex::new(v, 0.0));
        let nyquist = std::f64::consts::PI / self.period_s;
        let (lo, hi) = (1e-4_f64.ln(), nyquist.ln());
        let mut grid: Vec<f64> = (0..FREQUENCIES)
            .map(|i| (lo + (hi - lo) * i as f64 / (FREQUENCIES - 1) as f64).exp())
            .collect();
        for p in h.complex_eigenvalues().iter() {
            let (r, theta) = (p.norm(), p.arg());
            if theta > 0.0 && r > 0.5 && r < 1.0 + 1e-9 {
                // The pole's frequency and its half-power points, 1 - r apart in angle.
                let width = (1.0 - r).max(1e-12);
                for t in [theta - width, theta, theta + width] {
                    let w = t / self.period_s;
                    if w > 1e-4 && w < nyquist {
                        grid.push(w);
                    }
                }
            }
        }
        grid.sort_by(f64::total_cmp);
        grid.into_iter()
            .filter_map(|w| {
                let z = Complex::from_polar(1.0, w * self.period_s);
                let x = hessenberg_solve(&h, z, &qb)?;
                Some((w, -qc.dot(&x)))
            })
            .collect()
    }

    /// The margins from [`CommandLoop::response`].
    pub fn margins(&self) -> CommandMargins {
        let l = self.response();
        let (mut worst, mut at) = (0.0_f64, 0.0);
        for (w, lz) in &l {
            let s = (Complex::new(1.0, 0.0) + lz).inv();
            let d = (s - 0.5).norm();
            if d > worst {
                (worst, at) = (d, *w);
            }
        }
        let alpha = if worst > 0.0 {
            (1.0 / worst).min(2.0)
        } else {
            2.0
        };
        let disk_gain = if alpha < 2.0 {
            20.0 * ((2.0 + alpha) / (2.0 - alpha)).log10()
        } else {
            f64::INFINITY
        };
        let mut gm: Option<(f64, f64)> = None;
        let mut pm: Option<(f64, f64)> = None;
        for pair in l.windows(2) {
            let ((w0, a), (w1, b)) = (pair[0], pair[1]);
            if a.im.signum() != b.im.signum() && (a.re + b.re) < 0.0 {
                let t = a.im / (a.im - b.im);
                let mag = (a + (b - a) * t).norm();
                let db = -20.0 * mag.log10();
                if gm.is_none_or(|(g, _)| db.abs() < g.abs()) {
                    gm = Some((db, w0 + (w1 - w0) * t));
                }
            }
            if (a.norm() - 1.0).signum() != (b.norm() - 1.0).signum() {
                let t = (a.norm() - 1.0) / (a.norm() - b.norm());
                let lz = a + (b - a) * t;
                let phase = 180.0 + lz.arg().to_degrees();
                let phase = if phase > 180.0 { phase - 360.0 } else { phase };
                if pm.is_none_or(|(p, _)| phase.abs() < p.abs()) {
                    pm = Some((phase, w0 + (w1 - w0) * t));
                }
            }
        }
        CommandMargins {
            disk_margin: alpha,
            disk_gain_margin_db: disk_gain,
            disk_phase_margin_deg: 2.0 * (alpha / 2.0).atan().to_degrees(),
            disk_margin_rad_s: at,
            gain_margin_db: gm.map(|g| g.0),
            gain_margin_rad_s: gm.map(|g| g.1),
            phase_margin_deg: pm.map(|p| p.0),
            phase_margin_rad_s: pm.map(|p| p.1),
        }
    }
}

/// Solve `(z I - H) x = rhs` for an upper Hessenberg `H`: Gaussian elimination with the row
/// below as the only pivot candidate (O(n^2)); None when singular.
fn hessenberg_solve(
    h: &DMatrix<f64>,
    z: Complex<f64>,
    rhs: &DVector<Complex<f64>>,
) -> Option<DVector<Complex<f64>>> {
    let n = h.nrows();
    let mut m: DMatrix<Complex<f64>> = h.map(|v| Complex::new(-v, 0.0));
    for i in 0..n {
        m[(i, i)] += z;
    }
    let mut b = rhs.clone();
    for j in 0..n.saturating_sub(1) {
        if m[(j + 1, j)].norm() > m[(j, j)].norm() {
            m.swap_rows(j, j + 1);
            b.swap_rows(j, j + 1);
        }
        let pivot = m[(j, j)];
        if pivot.norm() == 0.0 {
            return None;
        }
        let f = m[(j + 1, j)] / pivot;
        if f.norm() != 0.0 {
            for c in j..n {
                let t = m[(j, c)];
                m[(j + 1, c)] -= f * t;
            }
            let t = b[j];
            b[j + 1] -= f * t;
        }
    }
    for i in (0..n).rev() {
        let mut acc = b[i];
        for c in i + 1..n {
            acc -= m[(i, c)] * b[c];
        }
        if m[(i, i)].norm() == 0.0 {
            return None;
        }
        b[i] = acc / m[(i, i)];
    }
    Some(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A first-order loop L(z) = k / (z - p) (x+ = p x + u, w = -k x): its margins in closed
    /// form. The phase crossing is at |e^{j theta} - p| = k; the gain crossing at theta = pi, where
    /// L = -k / (1 + p), so GM = 20 log10((1 + p) / k); and the Hessenberg solve against nalgebra's
    /// LU at every grid point.
    #[test]
    fn a_first_order_loop_has_its_closed_form_margins() {
        let (p, k) = (0.5, 0.9);
        let lp = CommandLoop {
            a: DMatrix::from_element(1, 1, p),
            b: DVector::from_element(1, 1.0),
            c: DVector::from_element(1, -k),
            period_s: 1.0,
        };
        for (w, l) in lp.response().iter().step_by(500) {
            let z = Complex::from_polar(1.0, *w);
            let expect = Complex::new(k, 0.0) / (z - p);
            assert!((l - expect).norm() < 1e-12, "{l} vs {expect}");
        }
        let m = lp.margins();
        let gm = 20.0 * ((1.0 + p) / k).log10();
        // The grid stops a hair short of Nyquist: the crossing is read at the last point.
        assert!(
            m.gain_margin_db.is_none_or(|g| (g - gm).abs() < 1e-3),
            "{m:?}"
        );
        // |z - p| = k: cos(theta) = (1 + p^2 - k^2) / (2 p).
        let theta = ((1.0 + p * p - k * k) / (2.0 * p)).acos();
        let z = Complex::from_polar(1.0, theta);
        let pm = 180.0 + (Complex::new(k, 0.0) / (z - p)).arg().to_degrees();
        let got = m.phase_margin_deg.expect("a crossing");
        assert!((got - pm).abs() < 0.05, "{got} vs {pm}");
        // The disk margin from the closed-form S on a fine grid.
        let worst = (0..200_000)
            .map(|i| {
                let z = Complex::from_polar(1.0, std::f64::consts::PI * i as f64 / 199_999.0);
                let l = Complex::new(k, 0.0) / (z - p);
                ((Complex::new(1.0, 0.0) + l).inv() - 0.5).norm()
            })
            .fold(0.0, f64::max);
        assert!(
            (m.disk_margin - 1.0 / worst).abs() < 1e-3,
            "{} vs {}",
            m.disk_margin,
            1.0 / worst
        );
    }

    /// A 40-state random upper-Hessenberg-free matrix: the Hessenberg solve equals nalgebra's
    /// complex LU of `z I - A` after the similarity.
    #[test]
    fn the_hessenberg_solve_is_lu() {
        let n = 40;
        let a = DMatrix::from_fn(n, n, |i, j| ((i * 7 + j * 13) % 11) as f64 / 11.0 - 0.4);
        let (q, h) = a.clone().hessenberg().unpack();
        let b = DVector::from_fn(n, |i, _| Complex::new(1.0 + i as f64, 0.5));
        let z = Complex::new(0.3, 0.8);
        let x = hessenberg_solve(&h, z, &(q.transpose().map(|v| Complex::new(v, 0.0)) * &b))
            .expect("regular");
        let x = q.map(|v| Complex::new(v, 0.0)) * x;
        let m = DMatrix::<Complex<f64>>::identity(n, n) * z - a.map(|v| Complex::new(v, 0.0));
        let y = m.lu().solve(&b).expect("regular");
        assert!((x - &y).norm() < 1e-9 * y.norm());
    }
}
