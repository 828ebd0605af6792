//! The closed form of a uniform ribbon hanging in gravity, to check the ladder under
//! [`super::Tension::Gravity`] against.
//!
//! With `s` the distance up from the free end, the ribbon's tension is `F = g (m s + M)` (`m` its
//! line density, `M` the tip weight), its twist stiffness `K = F c^2 / 12`, its twist inertia per
//! metre `m c^2 / 12`. Free twist `theta = Theta(s) e^(i w t)` obeys `(K Theta')' + w^2 (m c^2 / 12)
//! Theta = 0`, that is `g ((s + s0) Theta')' + w^2 Theta = 0` with `s0 = M / m`: Bessel's equation of
//! order 0 in `u = 2 w sqrt((s + s0) / g)`, so `Theta = A J0(u) + B Y0(u)`.
//!
//! - Without a tip weight (`s0 = 0`) the solution bounded at the free end is `J0`, and the clamped
//!   root (`s = R`) gives `w_n = (j_0,n / 2) sqrt(g / R)`, `j_0,n` the zeros of `J0`: the hanging
//!   chain's frequencies (Bernoulli, Euler), because the ribbon's ratio of twist stiffness to twist
//!   inertia is the chain's ratio of tension to mass.
//! - With a tip weight of twist inertia `J_t` the free end's balance is
//!   `-w^2 J_t Theta(0) = K(0) Theta'(0)`, and with `Theta(R) = 0` the two conditions on `(A, B)` give
//!   a determinant in `w` whose zeros are the modes.
//!
//! The ribbon's flap (sideways swing) obeys the same equation with `M` for `J_t / (c^2 / 12)`: the
//! flap frequencies are the twist ones of a tip weight whose radius of gyration is `c / sqrt(12)`.
//!
//! Bessel functions by their power series below `x = 20` (round-off there below 1e-8) and by
//! Hankel's asymptotic expansion above (below 1e-15); the tests check them against tabulated values.

use std::f64::consts::PI;

/// Euler's constant gamma.
const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;

/// Below this argument the power series, above it the asymptotic expansion.
const SERIES_LIMIT: f64 = 20.0;

/// `(J0(x), J1(x), Y0(x), Y1(x))` for `x > 0`.
pub fn bessel_01(x: f64) -> (f64, f64, f64, f64) {
    if x <= SERIES_LIMIT {
        series(x)
    } else {
        asymptotic(x)
    }
}

fn series(x: f64) -> (f64, f64, f64, f64) {
    let q = x * x / 4.0;
    let (mut j0, mut j1s, mut y0s, mut y1s) = (0.0, 0.0, 0.0, 0.0);
    // term_k = (-q)^k / (k!)^2; J1 = (x/2) sum (-q)^k / (k! (k+1)!).
    let mut term = 1.0_f64;
    let mut harmonic = 0.0_f64; // H_k
    for k in 0..200 {
        let kf = k as f64;
        if k > 0 {
            term *= -q / (kf * kf);
            harmonic += 1.0 / kf;
        }
        let term1 = term / (kf + 1.0);
        j0 += term;
        j1s += term1;
        // Y0's sum: sum_{k>=1} (-1)^(k+1) H_k q^k / (k!)^2 = -sum H_k term_k.
        y0s -= harmonic * term;
        // Y1's sum: sum (-1)^k (psi(k+1) + psi(k+2)) q^k / (k! (k+1)!), psi(n+1) = H_n - gamma.
        y1s += (2.0 * harmonic + 1.0 / (kf + 1.0) - 2.0 * EULER_GAMMA) * term1;
        if k > 2 && term.abs() < 1e-18 * j0.abs().max(1e-300) && kf > q {
            break;
        }
    }
    let j1 = 0.5 * x * j1s;
    let log = (0.5 * x).ln();
    let y0 = 2.0 / PI * ((log + EULER_GAMMA) * j0 + y0s);
    let y1 = -2.0 / (PI * x) + 2.0 / PI * log * j1 - 0.5 * x / PI * y1s;
    (j0, j1, y0, y1)
}

/// Hankel's expansion: `J_n = sqrt(2 / (pi x)) (P cos chi - Q sin chi)`, `Y_n = sqrt(2 / (pi x))
/// (P sin chi + Q cos chi)`, `chi = x - (2n + 1) pi / 4`, with `mu = 4 n^2` and
/// `P = sum (-1)^k a_2k / x^2k`, `Q = sum (-1)^k a_(2k+1) / x^(2k+1)`,
/// `a_k = prod_{i=1..k} (mu - (2i - 1)^2) / (k! 8^k)`.
fn asymptotic(x: f64) -> (f64, f64, f64, f64) {
    let pq = |n: f64| {
        let mu = 4.0 * n * n;
        let (mut p, mut q) = (0.0, 0.0);
        let mut a = 1.0_f64; // a_k / x^k
        let mut last = f64::INFINITY;
        for k in 0..60 {
            if k > 0 {
                let kf = k as f64;
                a *= (mu - (2.0 * kf - 1.0).powi(2)) / (kf * 8.0 * x);
            }
            if a.abs() > last {
                break; // the series is asymptotic: stop at its smallest term
            }
            last = a.abs();
            let sign = if (k / 2) % 2 == 0 { 1.0 } else { -1.0 };
            if k % 2 == 0 {
                p += sign * a;
            } else {
                q += sign * a;
            }
        }
        (p, q)
    };
    let amp = (2.0 / (PI * x)).sqrt();
    let (p0, q0) = pq(0.0);
    let (p1, q1) = pq(1.0);
    let chi0 = x - PI / 4.0;
    let chi1 = x - 3.0 * PI / 4.0;
    (
        amp * (p0 * chi0.cos() - q0 * chi0.sin()),
        amp * (p1 * chi1.cos() - q1 * chi1.sin()),
        amp * (p0 * chi0.sin() + q0 * chi0.cos()),
        amp * (p1 * chi1.sin() + q1 * chi1.cos()),
    )
}

/// A uniform ribbon hanging from a clamped root with a weight at its free end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HangingRibbon {
    /// Length R from the clamp to the free end (m).
    pub span_m: f64,
    /// Chord c (m).
    pub chord_m: f64,
    /// Line density m = rho h c (kg/m).
    pub line_density_kg_m: f64,
    /// The weight at the free end M (kg), 0 allowed.
    pub tip_mass_kg: f64,
    /// The tip weight's twist inertia J_t (kg m^2), 0 allowed.
    pub tip_inertia_kg_m2: f64,
    /// Gravitational acceleration g (m/s^2).
    pub g_m_s2: f64,
}

impl HangingRibbon {
    /// The lowest `count` twist frequencies (rad/s) of the closed form (module doc).
    pub fn twist_omegas_rad_s(&self, count: usize) -> Vec<f64> {
        let g = self.g_m_s2;
        let r = self.span_m;
        let s0 = self.tip_mass_kg / self.line_density_kg_m;
        let det = |w: f64| -> f64 {
            let u1 = 2.0 * w * ((s0 + r) / g).sqrt();
            if s0 == 0.0 {
                return bessel_01(u1).0;
            }
            let u0 = 2.0 * w * (s0 / g).sqrt();
            let (j0a, j1a, y0a, y1a) = bessel_01(u0);
            let (j0b, _, y0b, _) = bessel_01(u1);
            let k0 = g * self.tip_mass_kg * self.chord_m.powi(2) / 12.0;
            let du = w / (g * s0).sqrt();
            let jt = self.tip_inertia_kg_m2;
            // -w^2 J_t Theta(0) - K(0) Theta'(0) = 0, Theta'(u) = -(A J1 + B Y1) du/ds.
            let row_a = -w * w * jt * j0a + k0 * du * j1a;
            let row_b = -w * w * jt * y0a + k0 * du * y1a;
            row_a * y0b - row_b * j0b
        };
        // Scan in steps far below the modes' spacing (pi sqrt(g) / (sqrt(s0 + R) - sqrt(s0)) in w)
        // and bisect each sign change.
        let spacing = PI * g.sqrt() / ((s0 + r).sqrt() - s0.sqrt());
        let step = spacing / 200.0;
        let mut out = Vec::new();
        let mut w = step * 1e-3;
        let mut f = det(w);
        while out.len() < count && w < spacing * (count as f64 + 3.0) * 10.0 {
            let w2 = w + step;
            let f2 = det(w2);
            if f == 0.0 || f.signum() != f2.signum() {
                let (mut lo, mut hi, mut flo) = (w, w2, f);
                for _ in 0..100 {
                    let mid = 0.5 * (lo + hi);
                    let fm = det(mid);
                    if fm.signum() == flo.signum() {
                        lo = mid;
                        flo = fm;
                    } else {
                        hi = mid;
                    }
                }
                out.push(0.5 * (lo + hi));
            }
            w = w2;
            f = f2;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Abramowitz and Stegun Table 9.1 (x = 1, 5, 10), both sides of the series' limit.
    #[test]
    fn bessel_matches_tables() {
        let table = [
            (
                1.0,
                0.765_197_686_557_966_6,
                0.440_050_585_744_933_5,
                0.088_256_964_215_676_96,
                -0.781_212_821_300_288_7,
            ),
            (
                5.0,
                -0.177_596_771_314_338_3,
                -0.327_579_137_591_465_2,
                -0.308_517_625_249_033_8,
                0.147_863_143_391_226_8,
            ),
            (
                10.0,
                -0.245_935_764_451_348_3,
                0.043_472_746_168_861_44,
                0.055_671_167_283_599_39,
                0.249_015_424_206_953_9,
            ),
        ];
        for (x, j0, j1, y0, y1) in table {
            let got = bessel_01(x);
            for (a, b) in [(got.0, j0), (got.1, j1), (got.2, y0), (got.3, y1)] {
                assert!((a - b).abs() < 1e-12, "x = {x}: {a} vs {b}");
            }
        }
        // The series and the expansion agree where they meet.
        let (a, b) = (series(SERIES_LIMIT), asymptotic(SERIES_LIMIT));
        for (u, v) in [(a.0, b.0), (a.1, b.1), (a.2, b.2), (a.3, b.3)] {
            assert!((u - v).abs() < 1e-8, "{u} vs {v}");
        }
    }

    /// The zeros of J0 (A and S Table 9.5) are the ribbon's frequencies without a tip weight.
    #[test]
    fn no_tip_weight_gives_the_zeros_of_j0() {
        let ribbon = HangingRibbon {
            span_m: 1.0,
            chord_m: 0.0254,
            line_density_kg_m: 4e-4,
            tip_mass_kg: 0.0,
            tip_inertia_kg_m2: 0.0,
            g_m_s2: 4.0, // sqrt(g / R) / 2 = 1: w_n = j_0,n
        };
        let w = ribbon.twist_omegas_rad_s(3);
        for (got, zero) in w.iter().zip([
            2.404_825_557_695_773,
            5.520_078_110_286_311,
            8.653_727_912_911_013,
        ]) {
            assert!((got - zero).abs() < 1e-9, "{got} vs {zero}");
        }
    }
}
