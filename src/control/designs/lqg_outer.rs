//! `lqg` (new): an LQG outer loop designed on the inner-loop-closed model, with the camera's rate,
//! noise and delay in the design model ([`crate::control::lqg`]).

use serde::{Deserialize, Serialize};

use super::{key, no_design, Design, DesignPlant};
use crate::control::law::RootLaw;
use crate::control::lqg::{self, LqgError, LqgWeights};
use crate::validate::{check_positive, check_range, InvalidValue};

/// `[controller.lqg]`: the inner loop and the LQG weights.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LqgTable {
    /// Its inner-loop gain k_i (A/rad).
    pub inner_gain_a_per_rad: f64,
    /// Weight on the blade's twist energy (1/J per rad^2 of command).
    pub energy_weight_per_j: f64,
    /// Process noise, a torque on every rung (N^2 m^2 s).
    pub process_noise_nm2_s: f64,
    /// The camera's measurement noise in the design model (deg, 1 sigma per frame).
    pub sensor_noise_deg: f64,
    /// The sensor delay in the design model (s), a first-order Pade; 0: none. A camera at rate f
    /// with transport delay D is seen as 1 / (2 f) + D.
    pub model_delay_s: f64,
}

impl Default for LqgTable {
    /// A slow Kalman filter the 1 Hz camera can follow, the camera's measured noise per frame.
    fn default() -> Self {
        Self {
            inner_gain_a_per_rad: 10.0,
            energy_weight_per_j: 1e4,
            process_noise_nm2_s: 1e-16,
            sensor_noise_deg: 0.006,
            model_delay_s: 0.0,
        }
    }
}

impl LqgTable {
    /// The design on `plant`'s inner loop ([`lqg::design_on_plant`]).
    pub fn design(&self, plant: &dyn DesignPlant) -> Result<RootLaw, LqgError> {
        let ki = self.inner_gain_a_per_rad;
        let (inner, _) = plant.inner_loop_design(ki);
        let outer = lqg::design_on_plant(
            &inner,
            &LqgWeights {
                energy_weight_per_j: self.energy_weight_per_j,
                process_noise_nm2_s: self.process_noise_nm2_s,
                sensor_noise_rad: self.sensor_noise_deg.to_radians(),
                sample_rate_hz: plant.camera_rate_hz(),
                model_delay_s: self.model_delay_s,
            },
        )?;
        Ok(RootLaw::Position {
            inner_gain_a_per_rad: ki,
            outer,
        })
    }
}

impl Design for LqgTable {
    fn validate(&self, table: &str) -> Result<(), InvalidValue> {
        check_positive(
            &key(table, "inner_gain_a_per_rad"),
            self.inner_gain_a_per_rad,
        )?;
        check_positive(&key(table, "energy_weight_per_j"), self.energy_weight_per_j)?;
        check_positive(&key(table, "process_noise_nm2_s"), self.process_noise_nm2_s)?;
        check_positive(&key(table, "sensor_noise_deg"), self.sensor_noise_deg)?;
        check_range(
            &key(table, "model_delay_s"),
            self.model_delay_s,
            0.0,
            60.0,
            "(s)",
        )
    }

    fn law(&self, plant: &dyn DesignPlant, table: &str) -> Result<RootLaw, InvalidValue> {
        self.design(plant)
            .map_err(|e| no_design(table, self.energy_weight_per_j, "LQG", e))
    }

    const MAY_NOT_EXIST: bool = true;
}
