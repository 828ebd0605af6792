//! The figures of a maneuver run: tracking, power, current, friction and root torque peaks.

use serde::Serialize;

use super::Record;
use crate::control::{ManeuverKind, Reference};

/// The summary figures of a maneuver run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RunSummary {
    /// Steady-state amplitude of theta_ref - theta_1 over the last reference period (rad); for the
    /// collective, the largest |theta_ref - theta_1| over the last ramp time (the held offset).
    pub root_tracking_error_rad: f64,
    /// Mean electrical power V I (W), Eq. 3.6: net, regeneration credited.
    pub avg_power_w: f64,
    /// Mean power drawn from the bus, max(V I, 0) (W): no credit for regeneration.
    pub avg_power_drawn_w: f64,
    /// Largest |motor current| (A).
    pub peak_motor_current_a: f64,
    /// Largest |friction torque| at the root (N m).
    pub peak_friction_torque_nm: f64,
    /// Largest |torque on the blade| at the root (N m).
    pub peak_root_torque_nm: f64,
}

/// Summarise a maneuver record.
pub fn summarise(rec: &Record, reference: &Reference) -> RunSummary {
    let t_end = rec.t_s.last().copied().unwrap_or(0.0);
    let window_start = (t_end - reference.period_s()).max(0.0);
    let err: Vec<f64> = rec
        .t_s
        .iter()
        .zip(rec.theta_ref_rad.iter().zip(&rec.theta_1_rad))
        .filter(|(t, _)| **t >= window_start)
        .map(|(_, (r, y))| r - y)
        .collect();
    let (lo, hi) = err
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), e| {
            (lo.min(*e), hi.max(*e))
        });
    let peak = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let tracking = match reference.kind {
        // A held pitch: the steady offset is the error.
        ManeuverKind::Collective => err.iter().fold(0.0_f64, |m, e| m.max(e.abs())),
        ManeuverKind::HalfP | ManeuverKind::Cyclic => 0.5 * (hi - lo),
    };
    RunSummary {
        root_tracking_error_rad: if err.is_empty() { 0.0 } else { tracking },
        avg_power_w: rec.power_w.iter().sum::<f64>() / rec.power_w.len().max(1) as f64,
        avg_power_drawn_w: rec.power_w.iter().map(|p| p.max(0.0)).sum::<f64>()
            / rec.power_w.len().max(1) as f64,
        peak_motor_current_a: peak(&rec.current_a),
        peak_friction_torque_nm: peak(&rec.friction_nm),
        peak_root_torque_nm: peak(&rec.root_torque_nm),
    }
}
