//! The linearised loop's poles read against the truth's own blade modes, with no identification
//! between: the least damped pole in each blade mode's band (the bands ERA's modes are read in,
//! [`super::settling::mode_bands`]), and the poles below 40 /rev less damped than 0.5 % or than
//! the truth's own open-loop damping there, whichever is less (issue 32: a design must not take
//! damping from the modes it does not know).
//!
//! The poles are the simulation's (`ClosedLoop::closed_loop_eigenvalues_at`): a frame law's sampled
//! loop on the truth at the run's latency (about its rest at a held collective for a law made
//! there), a continuous law's ideal closed loop. ERA on a heavily damped loop's free decay can
//! miss its poles by tens of per cent (docs/validation/control.md); these figures do not depend on
//! it, and hold only as far as the loop is linear.

use nalgebra::{Complex, DMatrix};
use serde::Serialize;

use super::settling::mode_bands;
use crate::blade::LadderModel;

/// The poles checked against the open loop lie below this (cycles per revolution).
pub const LIGHT_POLE_LIMIT_PER_REV: f64 = 40.0;

/// The damping floor a pole below the limit must reach, unless its open-loop mode has less.
pub const LIGHT_POLE_FLOOR: f64 = 0.005;

/// A pole within this share of its open-loop mode's damping is that mode untouched by the loop
/// (the difference is the eigen-solver's rounding), not a mode the loop took damping from.
const UNTOUCHED_SHARE: f64 = 1e-3;

/// A pole of the loop less damped than it is allowed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LightPole {
    /// Its frequency |s| (rad/s).
    pub freq_rad_s: f64,
    /// Its damping ratio.
    pub damping_ratio: f64,
    /// The least of the floor and the open-loop damping of the truth's mode nearest in frequency.
    pub allowed_damping_ratio: f64,
}

/// The check of every oscillatory pole below [`LIGHT_POLE_LIMIT_PER_REV`].
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct LightPoles {
    /// The limit (rad/s).
    pub below_rad_s: f64,
    /// Poles checked.
    pub checked: usize,
    /// The least ratio of a pole's damping to what it is allowed (1 or more: every pole holds).
    pub least_ratio: Option<f64>,
    /// The poles that fall short, in frequency order.
    pub short: Vec<LightPole>,
}

/// The damping ratio of a pole s, `-Re s / |s|`.
fn damping(s: &Complex<f64>) -> f64 {
    -s.re / s.norm()
}

/// The least damped oscillatory pole in each blade mode's band; None for a band without one.
pub fn band_damping(eigenvalues: &[Complex<f64>], ladder: &LadderModel) -> Vec<Option<f64>> {
    let Some(bands) = mode_bands(ladder) else {
        return Vec::new();
    };
    bands
        .iter()
        .map(|&(lo, hi)| {
            eigenvalues
                .iter()
                .filter(|s| s.im > 0.0 && s.norm() >= lo && s.norm() < hi)
                .map(damping)
                .min_by(f64::total_cmp)
        })
        .collect()
}

/// The clamped-root ladder's own poles (rad/s; the upper half plane): its stiffness, inertia and
/// every damping it has (a structural loss factor's too).
fn open_loop_poles(ladder: &LadderModel) -> Vec<Complex<f64>> {
    let (k, c) = (
        ladder.clamped_root_stiffness(),
        ladder.clamped_root_damping(),
    );
    let m = k.nrows();
    let mut a = DMatrix::zeros(2 * m, 2 * m);
    for i in 0..m {
        let j = ladder.rung_inertia_kg_m2[i + 1];
        a[(i, m + i)] = 1.0;
        for col in 0..m {
            a[(m + i, col)] = -k[(i, col)] / j;
            a[(m + i, m + col)] = -c[(i, col)] / j;
        }
    }
    a.complex_eigenvalues()
        .iter()
        .copied()
        .filter(|s| s.im > 0.0)
        .collect()
}

/// Every oscillatory pole below [`LIGHT_POLE_LIMIT_PER_REV`] (at `spin_rad_s`) against the least
/// of [`LIGHT_POLE_FLOOR`] and the open-loop damping of the truth's clamped mode nearest it in
/// frequency. A sampled loop's poles above the frame rate's Nyquist frequency fold below it, with
/// the folded frequency's damping ratio (their decay per frame is exact).
pub fn light_poles(
    eigenvalues: &[Complex<f64>],
    ladder: &LadderModel,
    spin_rad_s: f64,
) -> LightPoles {
    let below = LIGHT_POLE_LIMIT_PER_REV * spin_rad_s;
    let open = open_loop_poles(ladder);
    let mut out = LightPoles {
        below_rad_s: below,
        ..LightPoles::default()
    };
    for s in eigenvalues
        .iter()
        .filter(|s| s.im > 0.0 && s.norm() < below)
    {
        let nearest = open.iter().min_by(|a, b| {
            (a.norm() - s.norm())
                .abs()
                .total_cmp(&(b.norm() - s.norm()).abs())
        });
        let allowed = nearest.map_or(LIGHT_POLE_FLOOR, |o| damping(o).min(LIGHT_POLE_FLOOR));
        let zeta = damping(s);
        out.checked += 1;
        let ratio = zeta / allowed;
        out.least_ratio = Some(out.least_ratio.map_or(ratio, |r: f64| r.min(ratio)));
        if zeta < allowed * (1.0 - UNTOUCHED_SHARE) {
            out.short.push(LightPole {
                freq_rad_s: s.norm(),
                damping_ratio: zeta,
                allowed_damping_ratio: allowed,
            });
        }
    }
    out.short
        .sort_by(|a, b| a.freq_rad_s.total_cmp(&b.freq_rad_s));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blade::BladeParams;

    /// The pole of damping ratio `zeta` at |s| = `w`.
    fn pole(w: f64, zeta: f64) -> Complex<f64> {
        Complex::new(-zeta * w, w * (1.0 - zeta * zeta).sqrt())
    }

    /// Poles placed by hand among the thesis ladder's clamped modes: one of 30 % at mode 1, two
    /// in mode 2's band (20 %, 8 %: the least counts), none in mode 3's, one of 2 % at mode 4.
    #[test]
    fn each_band_takes_its_least_damped_pole() {
        let ladder = LadderModel::new(&BladeParams::thesis());
        let spin = ladder.params.spin_rate_rad_s;
        let w: Vec<f64> = ladder
            .clamped_root_modes(4)
            .expect("modes")
            .iter()
            .map(|m| m.omega_rad_s)
            .collect();
        let poles = [
            pole(w[0], 0.3),
            pole(w[1] * 0.9, 0.2),
            pole(w[1] * 1.1, 0.08),
            pole(w[3], 0.02),
            pole(w[0], 0.3).conj(),
        ];
        let bands = band_damping(&poles, &ladder);
        assert!((bands[0].expect("mode 1") - 0.3).abs() < 1e-12);
        assert!((bands[1].expect("mode 2") - 0.08).abs() < 1e-12);
        assert_eq!(bands[2], None);
        assert!((bands[3].expect("mode 4") - 0.02).abs() < 1e-12);
        // The open loop's own first modes (0.0009-0.007 %, far below the 0.5 % floor) hold as
        // they are; the same mode with half its damping falls short; a pole at 41 /rev is not
        // checked.
        let mut sorted = open_loop_poles(&ladder);
        sorted.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
        let check = light_poles(&sorted[..3], &ladder, spin);
        assert_eq!((check.checked, check.short.len()), (3, 0));
        assert!((check.least_ratio.expect("checked") - 1.0).abs() < 1e-9);
        let halved = Complex::new(0.5 * sorted[1].re, sorted[1].im);
        let far = pole(41.0 * spin, 1e-6);
        let check = light_poles(&[sorted[0], halved, far], &ladder, spin);
        assert_eq!(check.checked, 2);
        assert_eq!(check.short.len(), 1);
        assert!((check.short[0].damping_ratio / damping(&sorted[1]) - 0.5).abs() < 1e-3);
    }

    /// The open loop's poles are the ladder's clamped modes: frequencies within 1e-6 of the
    /// symmetric eigen-solver's, damping within 1 % of the first-order `phi' C phi / (2 omega)`.
    #[test]
    fn open_loop_poles_are_the_clamped_modes() {
        let ladder = LadderModel::new(&BladeParams::thesis());
        let modes = ladder.clamped_root_modes(5).expect("modes");
        let mut open = open_loop_poles(&ladder);
        open.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
        for (m, s) in modes.iter().zip(&open) {
            assert!(
                (s.norm() / m.omega_rad_s - 1.0).abs() < 1e-6,
                "{s} vs {}",
                m.omega_rad_s
            );
            assert!(
                (damping(s) / m.damping_ratio - 1.0).abs() < 1e-2,
                "{} vs {}",
                damping(s),
                m.damping_ratio
            );
        }
    }
}
