//! `frame-lqg` (new): an LQG outer loop designed in discrete time at the camera's frame rate with
//! the latency in the model, a Kalman filter that predicts through a lost frame, weighs each frame
//! by its own sigma, gates a frame that is valid but wrong, and estimates a measurement bias
//! ([`crate::control::discrete`]).

use serde::{Deserialize, Serialize};

use super::{key, no_design, Design, DesignPlant};
use crate::control::discrete::{
    self, CommandFilter, DiscreteError, DiscreteWeights, HeldCollective,
};
use crate::control::law::RootLaw;
use crate::validate::{check_positive, check_range, InvalidValue};

/// `[controller.frame-lqg]`: the inner loop, the weights and the filter's gate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrameLqgTable {
    /// Its inner-loop gain k_i (A/rad).
    pub inner_gain_a_per_rad: f64,
    /// Weight on the blade's twist energy (1/J per rad^2 of command).
    pub energy_weight_per_j: f64,
    /// Process noise, a torque on every rung (N^2 m^2 s).
    pub process_noise_nm2_s: f64,
    /// The camera's noise per frame for a frame that reports no sigma (deg, 1 sigma).
    pub sensor_noise_deg: f64,
    /// The latency in the design model (s); absent: `sensing.delay_s`, the camera's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model_delay_s: Option<f64>,
    /// The measurement bias's random walk per frame (deg, 1 sigma); 0: no bias state.
    pub bias_walk_deg: f64,
    /// The innovation gate (sigmas of the predicted spread).
    pub gate_sigmas: f64,
    /// The command roll-off's lags in cascade between the held command and the inner loop
    /// (0: none, the staircase as it is).
    pub rolloff_order: usize,
    /// Each lag's corner (rad/s).
    pub rolloff_rad_s: f64,
    /// Where the design model is linearised: `zero-pitch` (the ladder's linear propeller moment)
    /// or `held-collective` (the exact moment's tangent and rest at `maneuver.collective_deg`,
    /// the pitch the maneuver commands; [`discrete::HeldCollective`]).
    pub linearised_about: LinearisedAbout,
}

/// Where the frame design's model is linearised (`linearised_about`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LinearisedAbout {
    /// Zero pitch: the ladder as it is (`J Omega^2` on every rung).
    #[default]
    ZeroPitch,
    /// The maneuver's held collective, with the exact propeller moment.
    HeldCollective,
}

impl Default for FrameLqgTable {
    /// The design as first recommended (no roll-off, energy weight 5e4; `scenarios/damping.toml`
    /// holds the current recommendation: a roll-off, 5e5, five stations).
    fn default() -> Self {
        Self {
            inner_gain_a_per_rad: 30.0,
            energy_weight_per_j: 5e4,
            process_noise_nm2_s: 1e-14,
            sensor_noise_deg: 0.006,
            model_delay_s: None,
            bias_walk_deg: 1e-4,
            gate_sigmas: 4.0,
            rolloff_order: 0,
            rolloff_rad_s: 0.25,
            linearised_about: LinearisedAbout::ZeroPitch,
        }
    }
}

impl FrameLqgTable {
    /// The weights and the camera the law is made for: the frame period `1 / camera_rate_hz`,
    /// the latency `model_delay_s` or the camera's, the model about zero pitch or the held
    /// collective.
    pub fn weights(&self, plant: &dyn DesignPlant) -> DiscreteWeights {
        DiscreteWeights {
            energy_weight_per_j: self.energy_weight_per_j,
            process_noise_nm2_s: self.process_noise_nm2_s,
            sensor_noise_rad: self.sensor_noise_deg.to_radians(),
            period_s: 1.0 / plant.camera_rate_hz(),
            delay_s: self.model_delay_s.unwrap_or_else(|| plant.camera_delay_s()),
            bias_walk_rad: self.bias_walk_deg.to_radians(),
            gate_sigmas: self.gate_sigmas,
            command_filter: (self.rolloff_order > 0).then_some(CommandFilter {
                order: self.rolloff_order,
                rate_rad_s: self.rolloff_rad_s,
            }),
            linearised_at: match self.linearised_about {
                LinearisedAbout::ZeroPitch => None,
                LinearisedAbout::HeldCollective => Some(HeldCollective {
                    collective_rad: plant.held_collective_rad(),
                    spin_rate_rad_s: plant.spin_rate_rad_s(),
                }),
            },
        }
    }

    /// The design on `plant`'s inner loop ([`discrete::design`]).
    pub fn design(&self, plant: &dyn DesignPlant) -> Result<RootLaw, DiscreteError> {
        let ki = self.inner_gain_a_per_rad;
        let (inner, extra_outputs) = plant.inner_loop_design(ki);
        let law = discrete::design(&inner, &extra_outputs, &self.weights(plant))?;
        Ok(RootLaw::Discrete {
            inner_gain_a_per_rad: ki,
            law: Box::new(law),
        })
    }
}

/// The most lags a roll-off takes.
pub const MAX_ROLLOFF_ORDER: usize = 12;

impl Design for FrameLqgTable {
    fn validate(&self, table: &str) -> Result<(), InvalidValue> {
        check_positive(
            &key(table, "inner_gain_a_per_rad"),
            self.inner_gain_a_per_rad,
        )?;
        check_positive(&key(table, "energy_weight_per_j"), self.energy_weight_per_j)?;
        check_positive(&key(table, "process_noise_nm2_s"), self.process_noise_nm2_s)?;
        check_positive(&key(table, "sensor_noise_deg"), self.sensor_noise_deg)?;
        if let Some(d) = self.model_delay_s {
            check_range(
                &key(table, "model_delay_s"),
                d,
                0.0,
                20.0,
                "(s; leave it out for sensing.delay_s)",
            )?;
        }
        check_range(
            &key(table, "bias_walk_deg"),
            self.bias_walk_deg,
            0.0,
            1.0,
            "(deg per frame; 0: no bias state)",
        )?;
        check_range(
            &key(table, "gate_sigmas"),
            self.gate_sigmas,
            1.5,
            1e6,
            "(sigmas)",
        )?;
        if self.rolloff_order > MAX_ROLLOFF_ORDER {
            return Err(InvalidValue::new(
                key(table, "rolloff_order"),
                self.rolloff_order,
                format!("0 (no roll-off) to {MAX_ROLLOFF_ORDER} lags"),
            ));
        }
        check_positive(&key(table, "rolloff_rad_s"), self.rolloff_rad_s)
    }

    fn law(&self, plant: &dyn DesignPlant, table: &str) -> Result<RootLaw, InvalidValue> {
        self.design(plant)
            .map_err(|e| no_design(table, self.energy_weight_per_j, "frame", e))
    }

    const MAY_NOT_EXIST: bool = true;
    const READS_FRAMES: bool = true;
}
