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
//! * Sensors implement [`DifferentialTwistSensor`]: they receive the blade state and time and return a
//!   measurement, possibly invalid. Sampling and delay are the simulation's, common to every sensor.

use serde::Serialize;

use crate::scenario::{ControllerSection, ManeuverKind, ManeuverSection};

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
}

impl Reference {
    /// Build from the scenario's `[maneuver]` and the spin rate.
    pub fn from_section(m: &ManeuverSection, spin_rate_rad_s: f64) -> Self {
        Self {
            kind: m.kind,
            amplitude_rad: m.amplitude_deg.to_radians(),
            omega_rad_s: m.frequency_per_rev * spin_rate_rad_s,
            phase_rad: m.phase_deg.to_radians(),
            ramp_s: m.ramp_revs * 2.0 * std::f64::consts::PI / spin_rate_rad_s,
        }
    }

    /// theta_ref at time t (rad). Half-p and cyclic: `A sin(omega t + phase)`; collective: a linear
    /// ramp from 0 to A over the ramp time, then held (MacNeal's half-revolution ramp).
    pub fn theta_ref(&self, t: f64) -> f64 {
        match self.kind {
            ManeuverKind::HalfP | ManeuverKind::Cyclic => {
                self.amplitude_rad * (self.omega_rad_s * t + self.phase_rad).sin()
            }
            ManeuverKind::Collective => self.amplitude_rad * (t / self.ramp_s).clamp(0.0, 1.0),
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
    /// From the scenario's `[controller]`.
    pub fn from_section(c: &ControllerSection) -> Self {
        Self {
            gain: c.outer_gain,
            zero_rad_s: c.lag_zero_rad_s,
            pole_rad_s: c.lag_pole_rad_s,
        }
    }

    /// Feed-through `K_o p / z`.
    pub fn d(&self) -> f64 {
        self.gain * self.pole_rad_s / self.zero_rad_s
    }

    /// State-to-output gain `K_o (1 - p / z)`.
    pub fn c(&self) -> f64 {
        self.gain * (1.0 - self.pole_rad_s / self.zero_rad_s)
    }

    /// Frequency response at s = j omega.
    pub fn response(&self, omega_rad_s: f64) -> nalgebra::Complex<f64> {
        let s = nalgebra::Complex::new(0.0, omega_rad_s);
        (s / self.zero_rad_s + 1.0) / (s / self.pole_rad_s + 1.0) * self.gain
    }
}

/// What a sensor sees of the blade at one instant.
#[derive(Debug, Clone, Copy)]
pub struct BladeSnapshot<'a> {
    /// Absolute rung angles theta_n (rad), root first.
    pub rung_angle_rad: &'a [f64],
    /// Rung rates (rad/s).
    pub rung_rate_rad_s: &'a [f64],
    /// Span positions of the rungs (m).
    pub rung_span_m: &'a [f64],
    /// Index (0-based) of the sensing rung.
    pub station_index: usize,
}

impl BladeSnapshot<'_> {
    /// The true differential twist theta_station - theta_1 (rad).
    pub fn true_differential_twist_rad(&self) -> f64 {
        self.rung_angle_rad[self.station_index] - self.rung_angle_rad[0]
    }
}

/// One measurement of the differential twist.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Measurement {
    /// The estimate (rad), or `None` when the sensor could not measure.
    pub differential_twist_rad: Option<f64>,
}

/// A sensor for the outer loop: receives the blade state and time, returns a measurement.
/// The image-based sensor (render a frame, measure it) implements this too.
pub trait DifferentialTwistSensor {
    /// Short name for reports (`ideal`, `quantized`, `image`).
    fn name(&self) -> &str;
    /// Measure at time `t_s`.
    fn measure(&mut self, t_s: f64, blade: &BladeSnapshot<'_>) -> Measurement;
}

/// The true differential twist.
#[derive(Debug, Clone, Copy, Default)]
pub struct IdealSensor;

impl DifferentialTwistSensor for IdealSensor {
    fn name(&self) -> &str {
        "ideal"
    }
    fn measure(&mut self, _t_s: f64, blade: &BladeSnapshot<'_>) -> Measurement {
        Measurement {
            differential_twist_rad: Some(blade.true_differential_twist_rad()),
        }
    }
}

/// The true differential twist rounded to a whole number of steps (the thesis's 0.71 deg pixel).
#[derive(Debug, Clone, Copy)]
pub struct QuantizedSensor {
    /// Quantiser step (rad).
    pub step_rad: f64,
}

impl DifferentialTwistSensor for QuantizedSensor {
    fn name(&self) -> &str {
        "quantized"
    }
    fn measure(&mut self, _t_s: f64, blade: &BladeSnapshot<'_>) -> Measurement {
        let y = blade.true_differential_twist_rad();
        Measurement {
            differential_twist_rad: Some((y / self.step_rad).round() * self.step_rad),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    #[test]
    fn half_p_reference_is_the_thesis_sine() {
        let s = Scenario::default();
        let r = Reference::from_section(&s.maneuver, s.blade_params().spin_rate_rad_s);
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
            let ss = lag.d() + lag.c() * lag.pole_rad_s / (s + lag.pole_rad_s);
            assert!((ss - lag.response(w)).norm() < 1e-12);
        }
    }

    #[test]
    fn quantizer_rounds_to_steps() {
        let angles = [0.0, 0.0, 0.02];
        let rates = [0.0; 3];
        let spans = [0.0, 1.0, 2.0];
        let snap = BladeSnapshot {
            rung_angle_rad: &angles,
            rung_rate_rad_s: &rates,
            rung_span_m: &spans,
            station_index: 2,
        };
        let mut q = QuantizedSensor { step_rad: 0.0124 };
        assert_eq!(q.measure(0.0, &snap).differential_twist_rad, Some(0.0248));
    }
}
