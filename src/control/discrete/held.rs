//! The design model linearised about a held collective (`[controller.frame-lqg] linearised_about =
//! "held-collective"`): a blade pitched to 35 deg feels the propeller moment's tangent
//! `J Omega^2 cos 2 theta` (0.34 J Omega^2 there), not the ladder's `J Omega^2`, and rests in the
//! exact moment's static shape, not the linear one. The design is made on the tangent of the
//! exact moment at the maneuver's commanded collective (what a flight system knows: its own
//! command and the spin), and the filter works about the exact equilibria: the model state at rest
//! under each held pitch from zero to the collective ([`OperatingPoint`]), so a held pitch is not
//! read as a wave to damp.

use nalgebra::DVector;

use super::DiscreteError;
use crate::control::plant::InnerLoopPlant;

/// Where the design model is linearised: about a held collective, with the exact propeller moment
/// at the spin the design believes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldCollective {
    /// The held collective pitch (rad).
    pub collective_rad: f64,
    /// The spin the design believes (rad/s).
    pub spin_rate_rad_s: f64,
}

/// Intervals in the table of equilibria from zero to the held collective.
const TABLE_INTERVALS: usize = 32;

/// The model's states at rest under held pitches from zero to the collective, exact in the
/// propeller moment.
#[derive(Debug, Clone, PartialEq)]
pub struct OperatingPoint {
    /// The collective the model is linearised about (rad).
    pub collective_rad: f64,
    /// The spin the design believes (rad/s).
    pub spin_rate_rad_s: f64,
    /// The held pitches of the table (rad), evenly from 0 to the collective.
    pub pitch_rad: Vec<f64>,
    /// The model state at rest under each.
    pub xi: Vec<DVector<f64>>,
}

impl HeldCollective {
    /// The plant at rest under the held pitch `pitch_rad` with the exact moment.
    fn equilibrium(
        &self,
        plant: &InnerLoopPlant,
        pitch_rad: f64,
    ) -> Result<DVector<f64>, DiscreteError> {
        plant
            .held_pitch_equilibrium(self.spin_rate_rad_s, pitch_rad)
            .ok_or(DiscreteError::NoEquilibrium)
    }

    /// The plant's tangent about its exact rest at the collective.
    pub fn tangent(&self, plant: &InnerLoopPlant) -> Result<InnerLoopPlant, DiscreteError> {
        let x = self.equilibrium(plant, self.collective_rad)?;
        Ok(plant.tangent_about(self.spin_rate_rad_s, &x))
    }

    /// The table of the plant's exact rest states, each made a model state by `model_state`.
    pub fn table(
        &self,
        plant: &InnerLoopPlant,
        model_state: impl Fn(&DVector<f64>) -> DVector<f64>,
    ) -> Result<OperatingPoint, DiscreteError> {
        let pitch_rad: Vec<f64> = (0..=TABLE_INTERVALS)
            .map(|k| self.collective_rad * k as f64 / TABLE_INTERVALS as f64)
            .collect();
        let xi = pitch_rad
            .iter()
            .map(|&p| self.equilibrium(plant, p).map(|x| model_state(&x)))
            .collect::<Result<_, _>>()?;
        Ok(OperatingPoint {
            collective_rad: self.collective_rad,
            spin_rate_rad_s: self.spin_rate_rad_s,
            pitch_rad,
            xi,
        })
    }
}

impl OperatingPoint {
    /// The model state at rest under a held pitch: the table's, linearly between its entries;
    /// beyond it, its end continued along `xi_eq` (the tangent's equilibrium per unit pitch).
    pub fn state_at(&self, pitch_rad: f64, xi_eq: &DVector<f64>) -> DVector<f64> {
        let last = self.pitch_rad.len() - 1;
        let u = pitch_rad / self.collective_rad * last as f64;
        if u <= 0.0 {
            return &self.xi[0] + xi_eq * pitch_rad;
        }
        if u >= last as f64 {
            return &self.xi[last] + xi_eq * (pitch_rad - self.collective_rad);
        }
        let k = (u.floor() as usize).min(last - 1);
        let s = u - k as f64;
        &self.xi[k] * (1.0 - s) + &self.xi[k + 1] * s
    }
}
