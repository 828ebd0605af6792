//! The historical designs of thesis ch. 1, the anchors `compare` runs under their authors'
//! idealisation too:
//!
//! * `macneal-passive`: MacNeal (1967) via thesis Fig. 1.3 / 3.1: a spring `K_d` and dashpot `B_d`
//!   in parallel between an ideal position source at theta_ref and the blade root, the root carrying
//!   its holder's inertia and the mount's friction (thesis Fig. 3.1's `B_fric`). Torque on the root:
//!   `K_d (theta_ref - theta_1) + B_d (theta_ref' - theta_1')`.
//! * `guerrant-pd-ff`: Guerrant (2005) via thesis Eq. 1.1, Table 1.3: a torque source with
//!   `M = K_p (theta_ref - theta_1) + K_d (theta_ref' - theta_1') + K_ff theta_ref`, here the geared
//!   motor (`I = M / (k_tau N)`) with its inertia and friction.
//! * `blomquist-dual`: Blomquist (1990) via thesis Fig. 1.7 / 3.3: a main actuator (an ideal position
//!   source at theta_ref, as Blomquist's 10:1 servo is taken to be), a spiral spring `K_s` to a
//!   coupler of inertia `J_c`, and the secondary actuator (the scenario's geared motor, with its
//!   friction) between coupler and blade root, driven by a PD law on their relative angle; its
//!   reaction acts on the coupler.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::{key, Design, DesignPlant};
use crate::control::law::{LinearLaw, RootLaw, LAW_INPUTS, V_REF, V_REF_RATE, V_ROOT, V_ROOT_RATE};
use crate::validate::{check_non_negative, check_positive, InvalidValue};

/// `[controller.macneal-passive]`: MacNeal's passive spring and dashpot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MacNealTable {
    /// Control stiffness K_d (N m/rad).
    pub stiffness_nm_per_rad: f64,
    /// Control damping B_d (N m s/rad).
    pub damping_nm_s_per_rad: f64,
    /// Inertia of the blade holder the spring and dashpot drive (kg m^2).
    pub holder_inertia_kg_m2: f64,
}

impl Default for MacNealTable {
    /// Not in the thesis: Guerrant's matched K_p (Table 1.3), the root's wave impedance as B_d.
    fn default() -> Self {
        Self {
            stiffness_nm_per_rad: 2.62e-5,
            damping_nm_s_per_rad: 9e-4,
            holder_inertia_kg_m2: 0.05,
        }
    }
}

impl MacNealTable {
    /// The torque law (the passive mechanism's "command" is the torque itself).
    pub fn torque_law(&self) -> RootLaw {
        let mut d = [0.0; LAW_INPUTS];
        d[V_REF] = self.stiffness_nm_per_rad;
        d[V_REF_RATE] = self.damping_nm_s_per_rad;
        d[V_ROOT] = -self.stiffness_nm_per_rad;
        d[V_ROOT_RATE] = -self.damping_nm_s_per_rad;
        RootLaw::General(LinearLaw::static_gain(d))
    }
}

impl Design for MacNealTable {
    fn validate(&self, table: &str) -> Result<(), InvalidValue> {
        check_non_negative(
            &key(table, "stiffness_nm_per_rad"),
            self.stiffness_nm_per_rad,
        )?;
        check_non_negative(
            &key(table, "damping_nm_s_per_rad"),
            self.damping_nm_s_per_rad,
        )?;
        check_positive(
            &key(table, "holder_inertia_kg_m2"),
            self.holder_inertia_kg_m2,
        )
    }

    fn law(&self, _: &dyn DesignPlant, _: &str) -> Result<RootLaw, InvalidValue> {
        Ok(self.torque_law())
    }

    fn passive_holder_inertia_kg_m2(&self) -> Option<f64> {
        Some(self.holder_inertia_kg_m2)
    }

    const ANCHOR: bool = true;
}

/// `[controller.guerrant-pd-ff]`: Guerrant's Eq. 1.1 gains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GuerrantTable {
    /// Proportional gain K_p (N m/rad).
    pub kp_nm_per_rad: f64,
    /// Derivative gain K_d (N m s/rad).
    pub kd_nm_s_per_rad: f64,
    /// Feed-forward gain K_ff (N m/rad).
    pub kff_nm_per_rad: f64,
}

impl Default for GuerrantTable {
    /// Thesis Table 1.3, half-p (the collective's K_p = K_ff = 2.62e-5, which `compare` uses).
    fn default() -> Self {
        Self {
            kp_nm_per_rad: 2.12e-5,
            kd_nm_s_per_rad: 9e-4,
            kff_nm_per_rad: 2.12e-5,
        }
    }
}

impl GuerrantTable {
    /// The law for a motor of `torque_per_amp` (N m/A at the root): current = M / (k_tau N).
    pub fn current_law(&self, torque_per_amp: f64) -> RootLaw {
        let k = 1.0 / torque_per_amp;
        let mut d = [0.0; LAW_INPUTS];
        d[V_REF] = (self.kp_nm_per_rad + self.kff_nm_per_rad) * k;
        d[V_REF_RATE] = self.kd_nm_s_per_rad * k;
        d[V_ROOT] = -self.kp_nm_per_rad * k;
        d[V_ROOT_RATE] = -self.kd_nm_s_per_rad * k;
        RootLaw::General(LinearLaw::static_gain(d))
    }
}

impl Design for GuerrantTable {
    fn validate(&self, table: &str) -> Result<(), InvalidValue> {
        check_non_negative(&key(table, "kp_nm_per_rad"), self.kp_nm_per_rad)?;
        check_non_negative(&key(table, "kd_nm_s_per_rad"), self.kd_nm_s_per_rad)?;
        check_non_negative(&key(table, "kff_nm_per_rad"), self.kff_nm_per_rad)
    }

    fn law(&self, plant: &dyn DesignPlant, _: &str) -> Result<RootLaw, InvalidValue> {
        Ok(self.current_law(plant.root_torque_per_amp()))
    }

    const ANCHOR: bool = true;
}

/// `[controller.blomquist-dual]`: Blomquist's dual actuator: spring, coupler and the secondary
/// actuator's PD law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BlomquistTable {
    /// Spiral spring K_s between the main actuator and the coupler (N m/rad).
    pub spring_nm_per_rad: f64,
    /// Coupler inertia J_c (kg m^2).
    pub coupler_inertia_kg_m2: f64,
    /// Secondary actuator's stiffness on the relative angle theta_1 - theta_c (N m/rad).
    pub secondary_kp_nm_per_rad: f64,
    /// Secondary actuator's damping on the relative rate (N m s/rad).
    pub secondary_kd_nm_s_per_rad: f64,
}

impl Default for BlomquistTable {
    /// Not in the thesis (Blomquist's values are not given): a spring stiff against the blade, the
    /// secondary impedance-matched as Guerrant's.
    fn default() -> Self {
        Self {
            spring_nm_per_rad: 1.0,
            coupler_inertia_kg_m2: 0.01,
            secondary_kp_nm_per_rad: 2.62e-5,
            secondary_kd_nm_s_per_rad: 9e-4,
        }
    }
}

impl BlomquistTable {
    /// The law: states [theta_c, theta_c'] (the coupler), command the secondary motor's current
    /// for a motor of `torque_per_amp` at the root.
    pub fn current_law(&self, torque_per_amp: f64) -> RootLaw {
        let (ks, jc) = (self.spring_nm_per_rad, self.coupler_inertia_kg_m2);
        let (kp, kd) = (self.secondary_kp_nm_per_rad, self.secondary_kd_nm_s_per_rad);
        // Secondary torque on the blade: tau_2 = -kp (theta_1 - theta_c) - kd (theta_1' - theta_c').
        // Coupler: J_c theta_c'' = K_s (theta_ref - theta_c) - tau_2.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -(ks + kp) / jc, -kd / jc]);
        let mut b = DMatrix::zeros(2, LAW_INPUTS);
        b[(1, V_REF)] = ks / jc;
        b[(1, V_ROOT)] = kp / jc;
        b[(1, V_ROOT_RATE)] = kd / jc;
        let k = 1.0 / torque_per_amp;
        let mut d = [0.0; LAW_INPUTS];
        d[V_ROOT] = -kp * k;
        d[V_ROOT_RATE] = -kd * k;
        RootLaw::General(LinearLaw {
            a,
            b,
            c: DVector::from_column_slice(&[kp * k, kd * k]),
            d,
        })
    }
}

impl Design for BlomquistTable {
    fn validate(&self, table: &str) -> Result<(), InvalidValue> {
        check_positive(&key(table, "spring_nm_per_rad"), self.spring_nm_per_rad)?;
        check_positive(
            &key(table, "coupler_inertia_kg_m2"),
            self.coupler_inertia_kg_m2,
        )?;
        check_non_negative(
            &key(table, "secondary_kp_nm_per_rad"),
            self.secondary_kp_nm_per_rad,
        )?;
        check_non_negative(
            &key(table, "secondary_kd_nm_s_per_rad"),
            self.secondary_kd_nm_s_per_rad,
        )
    }

    fn law(&self, plant: &dyn DesignPlant, _: &str) -> Result<RootLaw, InvalidValue> {
        Ok(self.current_law(plant.root_torque_per_amp()))
    }

    const ANCHOR: bool = true;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Guerrant's law at the root: M = K_p (r - t1) + K_d (r' - t1') + K_ff r, divided by k_tau N.
    #[test]
    fn guerrant_is_eq_1_1() {
        let g = GuerrantTable {
            kp_nm_per_rad: 2.0,
            kd_nm_s_per_rad: 3.0,
            kff_nm_per_rad: 5.0,
        }
        .current_law(10.0)
        .linear();
        let (r, rd, t1, t1d) = (0.3, 0.02, 0.1, -0.01);
        let m = 2.0 * (r - t1) + 3.0 * (rd - t1d) + 5.0 * r;
        assert!((g.command(&[], &[r, rd, 0.7, t1, t1d]) - m / 10.0).abs() < 1e-15);
    }
}
