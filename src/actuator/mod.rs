//! The root actuator: the MAXON EC32 with its 531:1 gear head, current-controlled (thesis Section 3.2,
//! Table 3.1, Eqs. 3.1-3.5, Fig. 3.9), and its friction models.
//!
//! Everything is referred to the root (the gear's output shaft, rung 1): the armature inertia appears
//! as `N^2 J_a`, the motor's viscous friction as `N^2 B_m`, the motor torque as `k_tau N I`. The
//! motor is current-controlled, so the current is the input and the winding's electrical dynamics do
//! not enter; the voltage `V = R_m I + k_tau N thetadot_1` (back-EMF constant = torque constant in SI)
//! gives the electrical power `V I` of Eq. 3.6.
//!
//! Friction (`FrictionModel`), a family with its parameters at the root:
//! * `SaturatedViscous` (default, thesis Fig. 3.9): `N^2 B_m thetadot_1`, clipped to the kinetic limit.
//! * `StaticMap` (Coulomb + viscous + Stribeck, Armstrong-Helouvry et al. 1994):
//!   `F = g(v) sign(v) + N^2 B_m v` while sliding, `g(v) = F_c + (F_s - F_c) exp(-(v / v_s)^2)`;
//!   below the stick velocity the root sticks while the torque applied to it stays within the
//!   breakaway torque `F_s` (Karnopp's stick-slip model; the simulation evaluates the applied torque).
//! * `LuGre` (off by default, the thesis's future work): Canudas de Wit et al.'s bristle model,
//!   `F = sigma_0 z + sigma_1 zdot + N^2 B_m v`, `zdot = v - sigma_0 |v| z / g(v)`,
//!   `g(v) = F_c + (F_s - F_c) exp(-(v / v_s)^2)`, which sticks below the breakaway torque F_s.
//!
//! The actuator owns the friction step: the simulation calls [`Actuator::begin_friction_step`]
//! before each linear sub-step and [`Actuator::end_friction_step`] after it, and decides nothing
//! about sticking itself; the friction compensation's observer runs the same model
//! ([`Actuator::advance_friction`]) on its own state.

use serde::{Deserialize, Serialize};

/// The motor and gear head as the data sheet gives them, motor side (Table 3.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorGear {
    /// Terminal resistance R_m (ohm).
    pub terminal_resistance_ohm: f64,
    /// Torque constant k_tau (N m/A), motor side.
    pub torque_constant_nm_per_a: f64,
    /// Gear ratio N (motor turns per root turn).
    pub gear_ratio: f64,
    /// Rotor (armature) inertia J_a (kg m^2), motor side.
    pub rotor_inertia_kg_m2: f64,
    /// Viscous friction B_m (N m s/rad), motor side.
    pub viscous_friction_motor_nm_s_per_rad: f64,
}

/// The motor's electrical limits: the drive clips the commanded current to these.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorLimits {
    /// Largest current magnitude the drive delivers (A): the winding's thermal limit.
    pub max_current_a: f64,
    /// Supply voltage (V): the terminal voltage `R I + k_tau N thetadot` stays within +/- this.
    pub supply_voltage_v: f64,
}

/// Static-friction model of the root actuator, as a scenario names it (`[actuator] stiction`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StictionKind {
    /// No stiction: viscous friction saturating at the kinetic limit (thesis Fig. 3.9).
    Off,
    /// The Coulomb + viscous + Stribeck static map with stick-slip.
    Stribeck,
    /// The LuGre bristle model with a Stribeck curve (the thesis's future work).
    Lugre,
}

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

impl LuGre {
    /// The steady sliding friction g(v) = F_c + (F_s - F_c) exp(-(v / v_s)^2) (N m).
    pub fn sliding_nm(&self, v: f64) -> f64 {
        self.coulomb_nm
            + (self.static_nm - self.coulomb_nm) * (-(v / self.stribeck_rad_s).powi(2)).exp()
    }
}

/// Coulomb + viscous + Stribeck static map with stiction (parameters at the root).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticMap {
    /// Coulomb (kinetic) friction F_c (N m).
    pub coulomb_nm: f64,
    /// Breakaway (static) friction F_s (N m).
    pub static_nm: f64,
    /// Stribeck velocity v_s (rad/s).
    pub stribeck_rad_s: f64,
    /// Below this root rate the root can stick (rad/s).
    pub stick_velocity_rad_s: f64,
}

impl StaticMap {
    /// The sliding friction magnitude g(v) (N m).
    pub fn sliding_nm(&self, v: f64) -> f64 {
        self.coulomb_nm
            + (self.static_nm - self.coulomb_nm) * (-(v / self.stribeck_rad_s).powi(2)).exp()
    }
}

/// Which friction law acts at the root.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FrictionModel {
    /// Viscous, saturating at +/- the kinetic limit (N m).
    SaturatedViscous {
        /// Kinetic friction limit (N m).
        limit_nm: f64,
    },
    /// Coulomb + viscous + Stribeck, with stick-slip.
    StaticMap(StaticMap),
    /// The LuGre bristle model.
    LuGre(LuGre),
}

impl FrictionModel {
    /// The scenario name (`saturated-viscous`, `stribeck`, `lugre`).
    pub fn name(&self) -> &'static str {
        match self {
            Self::SaturatedViscous { .. } => "saturated-viscous",
            Self::StaticMap(_) => "stribeck",
            Self::LuGre(_) => "lugre",
        }
    }

    /// The same law with every torque (and the bristle stiffness and damping) times `scale`: a
    /// model that over- or under-estimates the real friction, for an observer's model error.
    pub fn scaled(&self, scale: f64) -> Self {
        match *self {
            Self::SaturatedViscous { limit_nm } => Self::SaturatedViscous {
                limit_nm: limit_nm * scale,
            },
            Self::StaticMap(p) => Self::StaticMap(StaticMap {
                coulomb_nm: p.coulomb_nm * scale,
                static_nm: p.static_nm * scale,
                ..p
            }),
            Self::LuGre(p) => Self::LuGre(LuGre {
                coulomb_nm: p.coulomb_nm * scale,
                static_nm: p.static_nm * scale,
                sigma0_nm_per_rad: p.sigma0_nm_per_rad * scale,
                sigma1_nm_s_per_rad: p.sigma1_nm_s_per_rad * scale,
                ..p
            }),
        }
    }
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
    /// The drive's current and voltage limits.
    pub limits: MotorLimits,
}

/// Internal state of the friction model: the LuGre bristle deflection; for the static map, whether
/// the root is stuck and the friction torque holding it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrictionState {
    /// Bristle deflection z (rad).
    pub bristle_rad: f64,
    /// Static map: the root is stuck.
    pub stuck: bool,
    /// Static map: the friction's nonlinear part last applied (N m, opposing +v when positive).
    pub held_nonlinear_nm: f64,
}

/// The root's angle (rad) and rate (rad/s), as the friction step takes and returns them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RootMotion {
    /// Root angle theta_1 (rad).
    pub angle_rad: f64,
    /// Root rate theta_1' (rad/s).
    pub rate_rad_s: f64,
}

/// The static map's friction for one sub-step.
#[derive(Debug, Clone, Copy, PartialEq)]
struct StickSlip {
    /// The nonlinear friction torque (N m), opposing positive motion when positive.
    nonlinear_nm: f64,
    /// Whether the root sticks.
    stuck: bool,
}

impl Actuator {
    /// The motor and gear referred to the root (inertia and viscous friction times N^2), with a
    /// friction law at the root.
    pub fn referred_to_root(
        motor: &MotorGear,
        friction: FrictionModel,
        limits: MotorLimits,
    ) -> Self {
        let n2 = motor.gear_ratio * motor.gear_ratio;
        Self {
            resistance_ohm: motor.terminal_resistance_ohm,
            torque_constant_nm_per_a: motor.torque_constant_nm_per_a,
            gear_ratio: motor.gear_ratio,
            reflected_inertia_kg_m2: n2 * motor.rotor_inertia_kg_m2,
            root_viscous_nm_s_per_rad: n2 * motor.viscous_friction_motor_nm_s_per_rad,
            friction,
            limits,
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

    /// The current the drive delivers for a commanded `current_a` at root rate `root_rate_rad_s`:
    /// clipped to the current limit and to what the supply voltage can push against the back-EMF.
    pub fn limit_current(&self, current_a: f64, root_rate_rad_s: f64) -> f64 {
        let back_emf = self.torque_constant_nm_per_a * self.gear_ratio * root_rate_rad_s;
        let v = self.limits.supply_voltage_v;
        let by_voltage_hi = (v - back_emf) / self.resistance_ohm;
        let by_voltage_lo = (-v - back_emf) / self.resistance_ohm;
        let i_max = self.limits.max_current_a;
        current_a.clamp(-i_max, i_max).clamp(
            by_voltage_lo.min(by_voltage_hi),
            by_voltage_hi.max(by_voltage_lo),
        )
    }

    /// Whether the root is stuck: for LuGre, the bristles carry less than 90 % of the sliding
    /// friction `g(v)` (the contact deflects elastically instead of slipping); the viscous law never
    /// sticks.
    pub fn is_stuck(&self, v: f64, state: &FrictionState) -> bool {
        match self.friction {
            FrictionModel::SaturatedViscous { .. } => false,
            FrictionModel::StaticMap(_) => state.stuck,
            FrictionModel::LuGre(p) => {
                p.sigma0_nm_per_rad * state.bristle_rad.abs() < 0.9 * p.sliding_nm(v)
            }
        }
    }

    /// The friction torque opposing motion at root rate `v` (N m), and, for LuGre, the bristle rate.
    pub fn friction_torque_nm(&self, v: f64, state: &FrictionState) -> f64 {
        match self.friction {
            FrictionModel::SaturatedViscous { limit_nm } => {
                (self.root_viscous_nm_s_per_rad * v).clamp(-limit_nm, limit_nm)
            }
            FrictionModel::StaticMap(_) => {
                state.held_nonlinear_nm + self.root_viscous_nm_s_per_rad * v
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

    /// The static map at root rate `v` with `applied_nm` the torque the motor and the blade put on
    /// the root (friction aside): stuck while `|v|` is below the stick velocity and the applied torque
    /// (less the viscous term) is within the breakaway torque, the friction then balancing it; else
    /// sliding (or breaking away) at `g(v)` against the motion (or the applied torque).
    fn stick_slip(&self, p: &StaticMap, v: f64, applied_nm: f64) -> StickSlip {
        let net = applied_nm - self.root_viscous_nm_s_per_rad * v;
        if v.abs() < p.stick_velocity_rad_s {
            if net.abs() <= p.static_nm {
                return StickSlip {
                    nonlinear_nm: net,
                    stuck: true,
                };
            }
            return StickSlip {
                nonlinear_nm: p.sliding_nm(v) * net.signum(),
                stuck: false,
            };
        }
        StickSlip {
            nonlinear_nm: p.sliding_nm(v) * v.signum(),
            stuck: false,
        }
    }

    /// The friction state at the start of a run with the root at rate `v`: a static map's root at
    /// rest starts stuck; the bristles of LuGre start relaxed.
    pub fn initial_friction(&self, v: f64) -> FrictionState {
        FrictionState {
            stuck: matches!(self.friction, FrictionModel::StaticMap(p) if v.abs() < p.stick_velocity_rad_s),
            ..FrictionState::default()
        }
    }

    /// The friction step, before a sub-step: the friction for the sub-step ahead from the root's
    /// rate `v`, the current the drive delivers and the blade's torque on the root. The static
    /// map decides here whether the root sticks and which torque holds or opposes it, held over
    /// the sub-step (Karnopp); the other laws are functions of the rate and their own state, and
    /// decide nothing ahead.
    pub fn begin_friction_step(
        &self,
        state: &mut FrictionState,
        v: f64,
        current_a: f64,
        blade_load_nm: f64,
    ) {
        if let FrictionModel::StaticMap(p) = self.friction {
            // The torque on the root but friction's: the motor's less the blade's reaction.
            let applied = self.root_torque_per_amp() * current_a - blade_load_nm;
            let slip = self.stick_slip(&p, v, applied);
            state.stuck = slip.stuck;
            state.held_nonlinear_nm = slip.nonlinear_nm;
        }
    }

    /// The friction step, after a sub-step of `dt` that began with the root at `before`: the
    /// root's motion as the friction lets it be, from the linear step's `after`, and the
    /// friction's own state advanced. The static map holds a stuck root's angle (Karnopp) and
    /// stops a rate that crossed zero within the sub-step (the next sub-step decides between
    /// sticking and breaking away); LuGre's bristles advance at the sub-step's starting rate.
    pub fn end_friction_step(
        &self,
        state: &mut FrictionState,
        before: RootMotion,
        after: RootMotion,
        dt: f64,
    ) -> RootMotion {
        let mut motion = after;
        if let FrictionModel::StaticMap(_) = self.friction {
            if state.stuck {
                motion = RootMotion {
                    angle_rad: before.angle_rad,
                    rate_rad_s: 0.0,
                };
            } else if after.rate_rad_s * before.rate_rad_s < 0.0 {
                motion.rate_rad_s = 0.0;
            }
        }
        self.advance_friction(state, before.rate_rad_s, dt);
        motion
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
            // Sliding friction held over 5 ms; a zero crossing of the root rate ends in a stick.
            FrictionModel::StaticMap(_) => Some(5e-3),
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
    p.sigma0_nm_per_rad * v.abs() / p.sliding_nm(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table 3.1's EC32 with the unit choices of docs/validation.md.
    fn ec32(friction: FrictionModel) -> Actuator {
        Actuator::referred_to_root(
            &MotorGear {
                terminal_resistance_ohm: 13.7,
                torque_constant_nm_per_a: 0.05,
                gear_ratio: 531.0,
                rotor_inertia_kg_m2: 1.6e-5,
                viscous_friction_motor_nm_s_per_rad: 7.85e-4,
            },
            friction,
            MotorLimits {
                max_current_a: 1.0,
                supply_voltage_v: 24.0,
            },
        )
    }

    /// The drive's limits: 1 A at rest; at 0.5 rad/s of root rate the back-EMF is
    /// 0.05 x 531 x 0.5 = 13.3 V, leaving (24 - 13.3) / 13.7 = 0.78 A forward and the full 1 A back.
    #[test]
    fn current_and_voltage_limits() {
        let a = ec32(FrictionModel::SaturatedViscous { limit_nm: 0.9 });
        assert_eq!(a.limit_current(5.0, 0.0), 1.0);
        assert_eq!(a.limit_current(-5.0, 0.0), -1.0);
        assert_eq!(a.limit_current(0.3, 0.0), 0.3);
        let fwd = (24.0 - 0.05 * 531.0 * 0.5) / 13.7;
        assert!((a.limit_current(5.0, 0.5) - fwd).abs() < 1e-12);
        assert_eq!(a.limit_current(-5.0, 0.5), -1.0);
    }

    /// Table 3.1 prints the mechanical time constant J_a / B_m as 20 ms: the gear's N^2 cancels in
    /// the ratio of the root-referred values.
    #[test]
    fn mechanical_time_constant_is_table_3_1s() {
        let a = ec32(FrictionModel::SaturatedViscous { limit_nm: 0.9 });
        let tau = a.reflected_inertia_kg_m2 / a.root_viscous_nm_s_per_rad;
        assert!((tau - 0.020).abs() < 0.5e-3, "{tau}");
    }

    /// Below the limit the friction is N^2 B_m v (531^2 x 7.85e-4 x 1e-3 = 0.2213 N m); above it,
    /// the limit with the velocity's sign.
    #[test]
    fn saturated_viscous_friction() {
        let a = ec32(FrictionModel::SaturatedViscous { limit_nm: 0.9 });
        let s = FrictionState::default();
        assert!((a.friction_torque_nm(1e-3, &s) - 0.2213).abs() < 1e-3);
        assert_eq!(a.friction_torque_nm(1.0, &s), 0.9);
        assert_eq!(a.friction_torque_nm(-1.0, &s), -0.9);
    }

    /// LuGre at steady sliding: z -> v / rate, so F -> g(v) sign(v) + N^2 B_m v (the Stribeck curve,
    /// evaluated here from its own formula, not from the model's code).
    #[test]
    fn lugre_steady_state_is_the_stribeck_curve() {
        let p = LuGre {
            coulomb_nm: 0.9,
            static_nm: 1.2,
            stribeck_rad_s: 1e-3,
            sigma0_nm_per_rad: 1e3,
            sigma1_nm_s_per_rad: 30.0,
        };
        let a = ec32(FrictionModel::LuGre(p));
        for v in [-0.01, -1e-3, 5e-4, 2e-3, 0.02] {
            let mut s = FrictionState::default();
            for _ in 0..20_000 {
                a.advance_friction(&mut s, v, 0.01);
            }
            let g = 0.9 + (1.2 - 0.9) * (-(v / 1e-3f64).powi(2)).exp();
            let expected = g * v.signum() + a.root_viscous_nm_s_per_rad * v;
            assert!(
                (a.friction_torque_nm(v, &s) - expected).abs() < 1e-9,
                "v={v}"
            );
        }
    }
}
