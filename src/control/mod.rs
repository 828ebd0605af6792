//! Maneuvers, the inner and outer control loops, and the outer loop's sensor models (thesis Section
//! 3.2-3.3, Figs. 3.4, 3.11, 3.16; ch. 4's quantiser).
//!
//! * Inner loop: the motor current is `I = k_i (theta_cmd - theta_1)`, a high-gain position loop that
//!   swamps the root friction and makes the root a position source.
//! * Outer loop: `theta_cmd = theta_ref + u`, `u = K_o C(s) y`, where `y` is the sensed differential
//!   twist `theta_station - theta_1` and `C(s) = (s / z + 1) / (s / p + 1)` a lag compensator
//!   (p < z). The root thus follows the blade's outboard twist a little, lagged: it softens the
//!   root's impedance so waves reaching the root are absorbed rather than reflected. In the usual
//!   negative-feedback convention the outer loop gain is `L(s) = -K_o C(s) P(s)`, with `P` the
//!   transfer from `theta_cmd` to `y` with the inner loop closed.
//! * The outer loop's sensors (ideal, quantised, image) are in [`crate::sensing`].

pub mod designs;
pub mod discrete;
pub mod law;
pub mod lqg;
pub mod plant;

use serde::{Deserialize, Serialize};

/// The three reference maneuvers of the thesis (Section 3.2, after MacNeal).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ManeuverKind {
    /// A sine at half the spin rate (the thesis's default).
    #[serde(rename = "half-p")]
    HalfP,
    /// A ramp to a held pitch.
    #[serde(rename = "collective")]
    Collective,
    /// A sine at the spin rate.
    #[serde(rename = "cyclic")]
    Cyclic,
}

/// How the inner loop fights the root's friction, as a scenario names it
/// (`[controller] friction_compensation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CompensationKind {
    /// None: the thesis's proportional inner loop alone.
    #[default]
    None,
    /// Integral action on the root error, with conditional-integration anti-windup.
    Integral,
    /// A friction observer (the actuator's own friction model run on the measured root rate, after
    /// Canudas de Wit et al. 1995) whose estimate is fed forward as current.
    Observer,
    /// A sinusoidal dither current that keeps the contact from sticking.
    Dither,
}

/// Friction compensation in the inner loop, with its parameters. The current it asks for is added
/// to the proportional loop's `k_i (theta_cmd - theta_1)` before the drive's limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum FrictionCompensation {
    /// None.
    None,
    /// `I += k_I * integral of (theta_cmd - theta_1) dt`, frozen while the drive saturates.
    Integral {
        /// Integral gain (A per rad s).
        gain_a_per_rad_s: f64,
    },
    /// `I += F_hat / (k_tau N)`, `F_hat` the friction model's nonlinear torque on an observed
    /// bristle state `z_hat' = v - sigma_0 |v| / g(v) z_hat - k (theta_1 - theta_cmd)`.
    Observer {
        /// The observer's correction gain k on the root error (1/s); 0 runs the model open loop.
        correction_gain_per_s: f64,
        /// The observer's friction model is the actuator's with every torque times this (1: an
        /// exact model; 0.8: it under-estimates the friction by 20 %).
        model_scale: f64,
    },
    /// `I += A sin(2 pi f t)`.
    Dither {
        /// Amplitude (A).
        amplitude_a: f64,
        /// Frequency (Hz).
        frequency_hz: f64,
    },
}

impl FrictionCompensation {
    /// The scenario name of the kind (`none`, `integral`, `observer`, `dither`).
    pub fn name(&self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Integral { .. } => "integral",
            Self::Observer { .. } => "observer",
            Self::Dither { .. } => "dither",
        }
    }
}

/// The reference pitch theta_ref(t) of a maneuver.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Reference {
    /// Which maneuver.
    #[serde(skip)]
    pub kind: ManeuverKind,
    /// Amplitude (rad).
    pub amplitude_rad: f64,
    /// Angular frequency of the sine maneuvers (rad/s).
    pub omega_rad_s: f64,
    /// Phase (rad).
    pub phase_rad: f64,
    /// Ramp time of the collective (s).
    pub ramp_s: f64,
    /// A held collective pitch under the maneuver (rad), ramped in over `ramp_s`; 0 for none.
    pub collective_rad: f64,
    /// A collective held from the start, without its ramp (a free decay about a held pitch).
    pub held_from_start: bool,
}

impl Reference {
    /// A maneuver given per revolution of a blade spinning at `spin_rate_rad_s`: the sine's
    /// frequency in cycles per revolution and the collective's ramp in revolutions.
    pub fn per_rev(
        kind: ManeuverKind,
        amplitude_rad: f64,
        frequency_per_rev: f64,
        phase_rad: f64,
        ramp_revs: f64,
        spin_rate_rad_s: f64,
    ) -> Self {
        Self {
            kind,
            amplitude_rad,
            omega_rad_s: frequency_per_rev * spin_rate_rad_s,
            phase_rad,
            ramp_s: ramp_revs * 2.0 * std::f64::consts::PI / spin_rate_rad_s,
            collective_rad: 0.0,
            held_from_start: false,
        }
    }

    /// Hold the root at the maneuver's held collective (the free-decay runs): at zero without
    /// one, else at `collective_rad` from the start.
    pub fn hold(&self) -> Self {
        Self {
            kind: ManeuverKind::Collective,
            amplitude_rad: self.collective_rad,
            collective_rad: 0.0,
            held_from_start: self.collective_rad != 0.0,
            ..*self
        }
    }

    /// The pitch the blade is held at from the start (rad): a [`Reference::hold`] at a held
    /// collective's; 0 for any maneuver, which starts from rest at zero.
    pub fn initial_pitch_rad(&self) -> f64 {
        if self.kind == ManeuverKind::Collective && self.held_from_start {
            self.amplitude_rad
        } else {
            0.0
        }
    }

    /// The same maneuver about a held collective pitch `collective_rad`, ramped in over the ramp
    /// time.
    pub fn with_collective(self, collective_rad: f64) -> Self {
        Self {
            collective_rad,
            ..self
        }
    }

    /// The held collective's part of theta_ref at t (rad).
    pub fn collective_at(&self, t: f64) -> f64 {
        if self.collective_rad == 0.0 {
            return 0.0;
        }
        self.collective_rad * (t / self.ramp_s).clamp(0.0, 1.0)
    }

    /// theta_ref at time t (rad). Half-p and cyclic: `A sin(omega t + phase)`; collective: a linear
    /// ramp from 0 to A over the ramp time, then held (MacNeal's half-revolution ramp).
    pub fn theta_ref(&self, t: f64) -> f64 {
        let maneuver = match self.kind {
            ManeuverKind::HalfP | ManeuverKind::Cyclic => {
                self.amplitude_rad * (self.omega_rad_s * t + self.phase_rad).sin()
            }
            ManeuverKind::Collective if self.held_from_start => self.amplitude_rad,
            ManeuverKind::Collective => self.amplitude_rad * (t / self.ramp_s).clamp(0.0, 1.0),
        };
        if self.collective_rad == 0.0 {
            maneuver
        } else {
            maneuver + self.collective_at(t)
        }
    }

    /// theta_ref'(t) (rad/s), for laws with a rate feed-forward (Guerrant's, MacNeal's dashpot).
    pub fn theta_ref_rate(&self, t: f64) -> f64 {
        let ramp = if self.collective_rad != 0.0 && t > 0.0 && t < self.ramp_s {
            self.collective_rad / self.ramp_s
        } else {
            0.0
        };
        ramp + match self.kind {
            ManeuverKind::HalfP | ManeuverKind::Cyclic => {
                self.amplitude_rad
                    * self.omega_rad_s
                    * (self.omega_rad_s * t + self.phase_rad).cos()
            }
            ManeuverKind::Collective if !self.held_from_start && t > 0.0 && t < self.ramp_s => {
                self.amplitude_rad / self.ramp_s
            }
            ManeuverKind::Collective => 0.0,
        }
    }

    /// The period over which a steady-state amplitude is measured (s): one sine period, or the ramp
    /// time for the collective.
    pub fn period_s(&self) -> f64 {
        match self.kind {
            ManeuverKind::HalfP | ManeuverKind::Cyclic => {
                2.0 * std::f64::consts::PI / self.omega_rad_s
            }
            ManeuverKind::Collective => self.ramp_s,
        }
    }
}

/// The outer-loop compensator `K_o (s / z + 1) / (s / p + 1)` as a first-order state space:
/// `qdot = p (y - q)`, `u = K_o (p/z y + (1 - p/z) q)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LagCompensator {
    /// Gain K_o (dimensionless).
    pub gain: f64,
    /// Zero z (rad/s).
    pub zero_rad_s: f64,
    /// Pole p (rad/s).
    pub pole_rad_s: f64,
}

impl LagCompensator {
    /// Feed-through `K_o p / z` (the state space's D).
    pub fn feedthrough(&self) -> f64 {
        self.gain * self.pole_rad_s / self.zero_rad_s
    }

    /// State-to-output gain `K_o (1 - p / z)` (the state space's C).
    pub fn state_gain(&self) -> f64 {
        self.gain * (1.0 - self.pole_rad_s / self.zero_rad_s)
    }

    /// Frequency response at s = j omega.
    pub fn response(&self, omega_rad_s: f64) -> nalgebra::Complex<f64> {
        let s = nalgebra::Complex::new(0.0, omega_rad_s);
        (s / self.zero_rad_s + 1.0) / (s / self.pole_rad_s + 1.0) * self.gain
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table 2.1's 1/3 rpm is 2 pi / 180 rad/s; half-p runs at half of it.
    #[test]
    fn half_p_reference_is_the_thesis_sine() {
        let spin = std::f64::consts::PI / 90.0;
        let r = Reference::per_rev(ManeuverKind::HalfP, 15f64.to_radians(), 0.5, 0.0, 0.5, spin);
        assert!((r.omega_rad_s - 0.017453).abs() < 1e-6); // Omega / 2
        assert!((r.amplitude_rad - 0.2618).abs() < 1e-4); // 15 deg
        assert!((r.theta_ref(r.period_s() / 4.0) - r.amplitude_rad).abs() < 1e-12);
    }

    /// The state-space form reproduces the transfer function (K(s/z+1)/(s/p+1)) at any frequency.
    #[test]
    fn lag_state_space_matches_transfer_function() {
        let lag = LagCompensator {
            gain: 0.4,
            zero_rad_s: 0.05,
            pole_rad_s: 0.01,
        };
        for w in [1e-4, 0.01, 0.05, 1.0] {
            let s = nalgebra::Complex::new(0.0, w);
            let ss = lag.feedthrough() + lag.state_gain() * lag.pole_rad_s / (s + lag.pole_rad_s);
            assert!((ss - lag.response(w)).norm() < 1e-12);
        }
    }
}
