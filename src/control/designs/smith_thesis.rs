//! `smith-thesis`: Smith (2015) Figs. 3.4, 3.16: a position loop `I = k_i (theta_cmd - theta_1)`
//! and the outer loop `theta_cmd = theta_ref + K_o (s/z + 1)/(s/p + 1) y`.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::{key, Design, DesignPlant};
use crate::control::law::{OuterLaw, RootLaw};
use crate::control::LagCompensator;
use crate::validate::{check_non_negative, check_positive, InvalidValue};

/// Default lag compensator zero (rad/s); see docs/validation.md for how it was chosen.
pub const LAG_ZERO_DEFAULT: f64 = 0.2;
/// Default lag compensator pole (rad/s).
pub const LAG_POLE_DEFAULT: f64 = 0.001;

/// `[controller.smith-thesis]`: the thesis's inner position loop and lag outer loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SmithThesisTable {
    /// Inner-loop gain: motor current per radian of root tracking error (A/rad).
    pub inner_gain_a_per_rad: f64,
    /// Outer-loop gain on the differential twist (dimensionless); zero switches the outer loop off.
    pub outer_gain: f64,
    /// Lag compensator zero (rad/s): C(s) = (s / zero + 1) / (s / pole + 1), pole < zero.
    pub lag_zero_rad_s: f64,
    /// Lag compensator pole (rad/s).
    pub lag_pole_rad_s: f64,
}

impl Default for SmithThesisTable {
    /// The thesis's unity inner gain and 0.4 outer gain; the lag's corners are not in the thesis
    /// (these reproduce its 0.09 % with every mode stable: `cargo run --example lag_design`).
    fn default() -> Self {
        Self {
            inner_gain_a_per_rad: 1.0,
            outer_gain: 0.4,
            lag_zero_rad_s: LAG_ZERO_DEFAULT,
            lag_pole_rad_s: LAG_POLE_DEFAULT,
        }
    }
}

impl SmithThesisTable {
    /// The outer loop's lag compensator.
    pub fn lag_compensator(&self) -> LagCompensator {
        LagCompensator {
            gain: self.outer_gain,
            zero_rad_s: self.lag_zero_rad_s,
            pole_rad_s: self.lag_pole_rad_s,
        }
    }
}

impl Design for SmithThesisTable {
    fn validate(&self, table: &str) -> Result<(), InvalidValue> {
        check_positive(
            &key(table, "inner_gain_a_per_rad"),
            self.inner_gain_a_per_rad,
        )?;
        check_non_negative(&key(table, "outer_gain"), self.outer_gain)?;
        check_positive(&key(table, "lag_zero_rad_s"), self.lag_zero_rad_s)?;
        check_positive(&key(table, "lag_pole_rad_s"), self.lag_pole_rad_s)?;
        if self.lag_pole_rad_s >= self.lag_zero_rad_s {
            return Err(InvalidValue::new(
                key(table, "lag_pole_rad_s"),
                self.lag_pole_rad_s,
                format!(
                    "a pole below {} = {} (a lag compensator)",
                    key(table, "lag_zero_rad_s"),
                    self.lag_zero_rad_s
                ),
            ));
        }
        Ok(())
    }

    fn law(&self, _: &dyn DesignPlant, _: &str) -> Result<RootLaw, InvalidValue> {
        Ok(smith_thesis(
            self.inner_gain_a_per_rad,
            &self.lag_compensator(),
        ))
    }

    fn switch_outer_loop_off(&mut self) -> bool {
        self.outer_gain = 0.0;
        true
    }
}

/// Smith's design: the inner loop and the lag outer loop `u = K_o (s/z + 1)/(s/p + 1) y`.
pub fn smith_thesis(inner_gain_a_per_rad: f64, lag: &LagCompensator) -> RootLaw {
    let p = lag.pole_rad_s;
    RootLaw::Position {
        inner_gain_a_per_rad,
        outer: OuterLaw {
            a: DMatrix::from_element(1, 1, -p),
            b_y: DVector::from_element(1, p),
            b_r: DVector::zeros(1),
            c: DVector::from_element(1, lag.state_gain()),
            d: lag.feedthrough(),
            d_r: 0.0,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Smith's law is the lag compensator: its outer response equals the lag's transfer function.
    #[test]
    fn smith_outer_is_the_lag() {
        let lag = LagCompensator {
            gain: 0.4,
            zero_rad_s: 0.2,
            pole_rad_s: 0.001,
        };
        let law = smith_thesis(1.0, &lag);
        for w in [1e-4, 0.01, 0.05, 1.0] {
            assert!(
                (law.outer().expect("a position design").response(w) - lag.response(w)).norm()
                    < 1e-12
            );
        }
    }
}
