//! The root actuator: the MAXON EC32 with its 531:1 gear head, current-controlled (thesis Section 3.2,
//! Table 3.1, Eqs. 3.1-3.5, Fig. 3.9), and its friction models.
//!
//! Everything is referred to the root (the gear's output shaft, rung 1): the armature inertia appears
//! as `N^2 J_a`, the motor's viscous friction as `N^2 B_m`, the motor torque as `k_tau N I`. The
//! motor is current-controlled, so the current is the input and the winding's electrical dynamics do
//! not enter; the voltage `V = R_m I + k_tau N thetadot_1` (back-EMF constant = torque constant in SI)
//! gives the electrical power `V I` of Eq. 3.6.
//!
//! Friction (`FrictionModel`):
//! * `SaturatedViscous` (default, thesis Fig. 3.9): `N^2 B_m thetadot_1`, clipped to the kinetic limit.
//! * `LuGre` (off by default, the thesis's future work): Canudas de Wit et al.'s bristle model,
//!   `F = sigma_0 z + sigma_1 zdot + N^2 B_m v`, `zdot = v - sigma_0 |v| z / g(v)`,
//!   `g(v) = F_c + (F_s - F_c) exp(-(v / v_s)^2)`, which sticks below the breakaway torque F_s.

use crate::scenario::{ActuatorSection, StictionKind};

/// LuGre parameters at the root.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LuGre {
    /// Coulomb (kinetic) friction F_c (N m).
    pub coulomb_nm: f64,
    /// Breakaway (static) friction F_s (N m).
    pub static_nm: f64,
    /// Stribeck velocity v_s (rad/s).
    pub stribeck_rad_s: f64,
    /// Bristle stiffness sigma_0 (N m/rad).
    pub sigma0_nm_per_rad: f64,
    /// Bristle damping sigma_1 (N m s/rad).
    pub sigma1_nm_s_per_rad: f64,
}

/// Which friction law acts at the root.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FrictionModel {
    /// Viscous, saturating at +/- the kinetic limit (N m).
    SaturatedViscous {
        /// Kinetic friction limit (N m).
        limit_nm: f64,
    },
    /// The LuGre bristle model.
    LuGre(LuGre),
}

/// The actuator, referred to the root.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuator {
    /// Terminal resistance (ohm).
    pub resistance_ohm: f64,
    /// Torque constant k_tau (N m/A), motor side.
    pub torque_constant_nm_per_a: f64,
    /// Gear ratio N.
    pub gear_ratio: f64,
    /// Armature inertia reflected to the root, N^2 J_a (kg m^2).
    pub reflected_inertia_kg_m2: f64,
    /// Viscous friction at the root, N^2 B_m (N m s/rad).
    pub root_viscous_nm_s_per_rad: f64,
    /// The friction law.
    pub friction: FrictionModel,
}

/// Internal state of the friction model (the LuGre bristle deflection; unused otherwise).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrictionState {
    /// Bristle deflection z (rad).
    pub bristle_rad: f64,
}

impl Actuator {
    /// Build from the scenario's `[actuator]` section.
    pub fn from_section(a: &ActuatorSection) -> Self {
        let n2 = a.gear_ratio * a.gear_ratio;
        let friction = match a.stiction {
            StictionKind::Off => FrictionModel::SaturatedViscous {
                limit_nm: a.kinetic_friction_limit_root_nm,
            },
            StictionKind::Lugre => FrictionModel::LuGre(LuGre {
                coulomb_nm: a.kinetic_friction_limit_root_nm,
                static_nm: a.static_friction_root_nm,
                stribeck_rad_s: a.stribeck_velocity_rad_s,
                sigma0_nm_per_rad: a.bristle_stiffness_nm_per_rad,
                sigma1_nm_s_per_rad: a.bristle_damping_nm_s_per_rad,
            }),
        };
        Self {
            resistance_ohm: a.terminal_resistance_ohm,
            torque_constant_nm_per_a: a.torque_constant_nm_per_a,
            gear_ratio: a.gear_ratio,
            reflected_inertia_kg_m2: n2 * a.rotor_inertia_kg_m2,
            root_viscous_nm_s_per_rad: n2 * a.viscous_friction_motor_nm_s_per_rad,
            friction,
        }
    }

    /// Motor torque at the root for a current (N m): k_tau N I.
    pub fn root_torque_per_amp(&self) -> f64 {
        self.torque_constant_nm_per_a * self.gear_ratio
    }

    /// Terminal voltage for a current and root rate (V): R I + k_tau N thetadot.
    pub fn voltage_v(&self, current_a: f64, root_rate_rad_s: f64) -> f64 {
        self.resistance_ohm * current_a
            + self.torque_constant_nm_per_a * self.gear_ratio * root_rate_rad_s
    }

    /// The friction torque opposing motion at root rate `v` (N m), and, for LuGre, the bristle rate.
    pub fn friction_torque_nm(&self, v: f64, state: &FrictionState) -> f64 {
        match self.friction {
            FrictionModel::SaturatedViscous { limit_nm } => {
                (self.root_viscous_nm_s_per_rad * v).clamp(-limit_nm, limit_nm)
            }
            FrictionModel::LuGre(p) => {
                let zdot = v - lugre_rate(&p, v) * state.bristle_rad;
                p.sigma0_nm_per_rad * state.bristle_rad
                    + p.sigma1_nm_s_per_rad * zdot
                    + self.root_viscous_nm_s_per_rad * v
            }
        }
    }

    /// The part of the friction that is not the linear viscous term `N^2 B_m v` (N m), which the
    /// simulation's exact linear step already contains.
    pub fn nonlinear_friction_nm(&self, v: f64, state: &FrictionState) -> f64 {
        self.friction_torque_nm(v, state) - self.root_viscous_nm_s_per_rad * v
    }

    /// Advance the friction state over `dt` at constant root rate `v` (exact for the LuGre bristle
    /// equation, which is linear in z when v is held).
    pub fn advance_friction(&self, state: &mut FrictionState, v: f64, dt: f64) {
        if let FrictionModel::LuGre(p) = self.friction {
            let a = lugre_rate(&p, v);
            let z = state.bristle_rad;
            state.bristle_rad = if a > 0.0 {
                let z_ss = v / a;
                z_ss + (z - z_ss) * (-a * dt).exp()
            } else {
                z + v * dt
            };
        }
    }

    /// The sub-step the friction model needs for a stable explicit coupling (s): the LuGre bristle
    /// spring on the root inertia must be resolved; the saturated viscous law needs none.
    pub fn max_substep_s(&self, root_inertia_kg_m2: f64) -> Option<f64> {
        match self.friction {
            FrictionModel::SaturatedViscous { .. } => None,
            FrictionModel::LuGre(p) => {
                let omega = (p.sigma0_nm_per_rad / root_inertia_kg_m2).sqrt();
                let damping_rate = p.sigma1_nm_s_per_rad / root_inertia_kg_m2;
                Some((0.2 / omega).min(0.5 / damping_rate.max(1e-12)))
            }
        }
    }
}

/// sigma_0 |v| / g(v): the LuGre bristle relaxation rate (1/s).
fn lugre_rate(p: &LuGre, v: f64) -> f64 {
    let g = p.coulomb_nm + (p.static_nm - p.coulomb_nm) * (-(v / p.stribeck_rad_s).powi(2)).exp();
    p.sigma0_nm_per_rad * v.abs() / g
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    /// Root-referred values from Table 3.1 with the scenario's units (closed forms).
    #[test]
    fn referred_to_the_root() {
        let a = Actuator::from_section(&Scenario::default().actuator);
        assert!((a.reflected_inertia_kg_m2 - 531.0f64.powi(2) * 1.6e-5).abs() < 1e-9);
        assert!((a.root_viscous_nm_s_per_rad - 531.0f64.powi(2) * 7.85e-4).abs() < 1e-9);
        assert!((a.root_torque_per_amp() - 0.05 * 531.0).abs() < 1e-12);
        // Table 3.1's mechanical time constant J_a / B_m = 20 ms.
        assert!((a.reflected_inertia_kg_m2 / a.root_viscous_nm_s_per_rad - 0.0204).abs() < 1e-3);
    }

    #[test]
    fn saturated_viscous_friction() {
        let a = Actuator::from_section(&Scenario::default().actuator);
        let s = FrictionState::default();
        assert!((a.friction_torque_nm(1e-3, &s) - 0.2213).abs() < 1e-3);
        assert_eq!(a.friction_torque_nm(1.0, &s), 0.9);
        assert_eq!(a.friction_torque_nm(-1.0, &s), -0.9);
    }

    /// LuGre at steady sliding: z -> v / rate, so F -> g(v) sign(v) + N^2 B_m v (the Stribeck curve).
    #[test]
    fn lugre_steady_state_is_the_stribeck_curve() {
        let mut sc = Scenario::default();
        sc.actuator.stiction = StictionKind::Lugre;
        let a = Actuator::from_section(&sc.actuator);
        for v in [-0.01, -1e-3, 5e-4, 2e-3, 0.02] {
            let mut s = FrictionState::default();
            for _ in 0..20_000 {
                a.advance_friction(&mut s, v, 0.01);
            }
            let p = match a.friction {
                FrictionModel::LuGre(p) => p,
                FrictionModel::SaturatedViscous { .. } => unreachable!("lugre configured"),
            };
            let g = p.coulomb_nm
                + (p.static_nm - p.coulomb_nm) * (-(v / p.stribeck_rad_s).powi(2)).exp();
            let expected = g * v.signum() + a.root_viscous_nm_s_per_rad * v;
            assert!(
                (a.friction_torque_nm(v, &s) - expected).abs() < 1e-9,
                "v={v}"
            );
        }
    }
}
