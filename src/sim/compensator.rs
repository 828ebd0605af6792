//! The inner loop's friction compensation at run time: the integral state, the friction observer's
//! bristle estimate, the dither phase. Each gives an extra motor current, added to the proportional
//! loop's before the drive's current and voltage limits.

use crate::actuator::{Actuator, FrictionModel, FrictionState};
use crate::control::FrictionCompensation;

/// The running state of a [`FrictionCompensation`].
#[derive(Debug, Clone)]
pub struct Compensator {
    kind: FrictionCompensation,
    /// Integral of the root error (rad s).
    integral_rad_s: f64,
    /// The observer's bristle state.
    observed: FrictionState,
    /// The friction model the observer runs (the actuator's, scaled by its model error).
    model: Actuator,
}

impl Compensator {
    /// A compensator at rest for the actuator `act`.
    pub fn new(kind: FrictionCompensation, act: &Actuator) -> Self {
        let scale = match kind {
            FrictionCompensation::Observer { model_scale, .. } => model_scale,
            _ => 1.0,
        };
        Self {
            kind,
            integral_rad_s: 0.0,
            observed: FrictionState::default(),
            model: Actuator {
                friction: act.friction.scaled(scale),
                ..*act
            },
        }
    }

    /// The extra current (A) at time `t_s`, root rate `v` (rad/s, the motor's encoder) and root
    /// error `error_rad = theta_cmd - theta_1`.
    pub fn current_a(&self, act: &Actuator, t_s: f64, v: f64) -> f64 {
        match self.kind {
            FrictionCompensation::None => 0.0,
            FrictionCompensation::Integral { gain_a_per_rad_s } => {
                gain_a_per_rad_s * self.integral_rad_s
            }
            FrictionCompensation::Observer { .. } => {
                let model = &self.model;
                let estimate = match model.friction {
                    // A static map has no state to observe: feed forward the sliding friction while
                    // the root slides; at a stick the direction of the friction is unknown.
                    FrictionModel::StaticMap(p) if v.abs() >= p.stick_velocity_rad_s => {
                        p.sliding_nm(v) * v.signum()
                    }
                    FrictionModel::StaticMap(_) => 0.0,
                    _ => model.nonlinear_friction_nm(v, &self.observed),
                };
                estimate / act.root_torque_per_amp()
            }
            FrictionCompensation::Dither {
                amplitude_a,
                frequency_hz,
            } => amplitude_a * (2.0 * std::f64::consts::PI * frequency_hz * t_s).sin(),
        }
    }

    /// Advance over `dt` at root rate `v` and root error `error_rad`. `saturated`: the drive
    /// clipped the current, so the integral is frozen (conditional integration, the anti-windup).
    pub fn advance(&mut self, v: f64, error_rad: f64, dt: f64, saturated: bool) {
        match self.kind {
            FrictionCompensation::Integral { .. } if !saturated => {
                self.integral_rad_s += error_rad * dt;
            }
            FrictionCompensation::Observer {
                correction_gain_per_s,
                ..
            } => {
                self.model.advance_friction(&mut self.observed, v, dt);
                // Canudas de Wit et al.'s correction -k e, with e = theta_1 - theta_cmd.
                self.observed.bristle_rad += correction_gain_per_s * error_rad * dt;
            }
            _ => {}
        }
    }

    /// The shortest sub-step this compensation needs (s): a dither period over 16.
    pub fn max_substep_s(&self) -> Option<f64> {
        match self.kind {
            FrictionCompensation::Dither { frequency_hz, .. } if frequency_hz > 0.0 => {
                Some(1.0 / (16.0 * frequency_hz))
            }
            _ => None,
        }
    }
}
