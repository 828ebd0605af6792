//! `wave-absorbing` (new): a position source whose command integrates the proximal differential
//! twist, `u' = g y_f - l u`, `y_f` the twist through a first-order low-pass `w_f / (s + w_f)`. With
//! `g = c / L` (wave speed over the station's span) the root turns as a wave arriving there would
//! turn a blade that continued inboard: the wave is absorbed, not reflected (MacNeal's dashpot,
//! Guerrant's impedance matching and O'Connor's wave-based control rest on this).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::{key, Design, DesignPlant};
use crate::control::law::{OuterLaw, RootLaw};
use crate::validate::{check_non_negative, check_positive, check_range, InvalidValue};

/// `[controller.wave-absorbing]`: the gain and the filter in units of c / L (the root's wave speed
/// over the sensing station's span: 5.75 / 52.63 = 0.109 1/s for the thesis's blade and rung 6).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WaveTable {
    /// Its inner-loop gain k_i (A/rad).
    pub inner_gain_a_per_rad: f64,
    /// The integral gain as a fraction of c / L: g = fraction c / L; 1 absorbs fully.
    pub gain_fraction: f64,
    /// The low-pass corner on the sensed twist, as a multiple of c / L; 0 = none.
    pub filter_fraction: f64,
    /// Low-pass stages (1 to 3).
    pub filter_order: usize,
    /// The integrator's leak (rad/s).
    pub leak_rad_s: f64,
}

impl Default for WaveTable {
    /// The values docs/validation.md chose (`plans/wave-design.toml` sweeps the two fractions).
    fn default() -> Self {
        Self {
            inner_gain_a_per_rad: 30.0,
            gain_fraction: 0.55,
            filter_fraction: 0.46,
            filter_order: 1,
            leak_rad_s: 1e-3,
        }
    }
}

impl Design for WaveTable {
    fn validate(&self, table: &str) -> Result<(), InvalidValue> {
        check_positive(
            &key(table, "inner_gain_a_per_rad"),
            self.inner_gain_a_per_rad,
        )?;
        check_range(
            &key(table, "gain_fraction"),
            self.gain_fraction,
            0.0,
            10.0,
            "(times c / L)",
        )?;
        check_range(
            &key(table, "filter_fraction"),
            self.filter_fraction,
            0.0,
            100.0,
            "(times c / L; 0 = no filter)",
        )?;
        if !(1..=3).contains(&self.filter_order) {
            return Err(InvalidValue::new(
                key(table, "filter_order"),
                self.filter_order,
                "1, 2 or 3 low-pass stages",
            ));
        }
        check_non_negative(&key(table, "leak_rad_s"), self.leak_rad_s)
    }

    fn law(&self, plant: &dyn DesignPlant, _: &str) -> Result<RootLaw, InvalidValue> {
        let rate = plant.wave_rate_per_s();
        let (inner, _) = plant.inner_loop_design(self.inner_gain_a_per_rad);
        Ok(WaveAbsorbing {
            inner_gain_a_per_rad: self.inner_gain_a_per_rad,
            gain_per_s: self.gain_fraction * rate,
            filter_rad_s: self.filter_fraction * rate,
            filter_order: self.filter_order,
            leak_rad_s: self.leak_rad_s,
            reference_twist_per_rad: inner.static_twist_per_root_pitch(),
        }
        .law())
    }

    fn switch_outer_loop_off(&mut self) -> bool {
        self.gain_fraction = 0.0;
        true
    }
}

/// The wave-absorbing design's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WaveAbsorbing {
    /// Inner-loop gain k_i (A/rad).
    pub inner_gain_a_per_rad: f64,
    /// Integral gain g on the differential twist (1/s); c / L absorbs the waves.
    pub gain_per_s: f64,
    /// Low-pass corner w_f on the sensed twist (rad/s); 0: no filter.
    pub filter_rad_s: f64,
    /// Number of first-order low-pass stages (w_f / (s + w_f))^order, 1 to 3.
    pub filter_order: usize,
    /// Leak l of the integrator (rad/s), so a sensor bias does not walk the root away.
    pub leak_rad_s: f64,
    /// The static differential twist a held root pitch causes, per rad of pitch (kappa, the inner
    /// loop's DC gain from theta_cmd to y; negative: the propeller moment untwists the blade
    /// outboard). The law works on `y - kappa theta_ref`, so a maneuver's own static twist is not
    /// taken for a wave (a feed-forward: the loop's eigenvalues do not change).
    pub reference_twist_per_rad: f64,
}

impl WaveAbsorbing {
    /// The law: states [y_f1 .. y_fk, u] (k = filter order; none when w_f = 0).
    pub fn law(&self) -> RootLaw {
        let k = if self.filter_rad_s > 0.0 {
            self.filter_order.max(1)
        } else {
            0
        };
        let wf = self.filter_rad_s;
        let n = k + 1;
        let mut a = DMatrix::zeros(n, n);
        let mut b_y = DVector::zeros(n);
        for i in 0..k {
            a[(i, i)] = -wf;
            if i == 0 {
                b_y[0] = wf;
            } else {
                a[(i, i - 1)] = wf;
            }
        }
        // u' = g (filtered y) - l u.
        a[(k, k)] = -self.leak_rad_s;
        if k == 0 {
            b_y[0] = self.gain_per_s;
        } else {
            a[(k, k - 1)] = self.gain_per_s;
        }
        // The first stage sees y - kappa theta_ref.
        let b_r = &b_y * (-self.reference_twist_per_rad);
        let mut c = DVector::zeros(n);
        c[k] = 1.0;
        RootLaw::Position {
            inner_gain_a_per_rad: self.inner_gain_a_per_rad,
            outer: OuterLaw {
                a,
                b_y,
                b_r,
                c,
                d: 0.0,
                d_r: 0.0,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The wave law with a second-order filter is g w_f^2 / ((s + w_f)^2 (s + l)) (closed form).
    #[test]
    fn wave_response_is_filtered_integrator() {
        let w = WaveAbsorbing {
            inner_gain_a_per_rad: 1.0,
            gain_per_s: 0.1,
            filter_rad_s: 0.3,
            filter_order: 2,
            leak_rad_s: 0.001,
            reference_twist_per_rad: -0.2,
        };
        let law = w.law();
        for om in [0.01, 0.05, 0.5] {
            let s = nalgebra::Complex::new(0.0, om);
            let expect = 0.1 * 0.09 / ((s + 0.3) * (s + 0.3) * (s + 0.001));
            assert!((law.outer().expect("a position design").response(om) - expect).norm() < 1e-12);
        }
    }
}
