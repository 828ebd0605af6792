//! The root controllers compared on one plant (thesis ch. 1 and Figs. 3.1-3.3, plus two new ones),
//! each turned into a [`RootLaw`]. Sources:
//!
//! * `smith-thesis`: Smith (2015) Figs. 3.4, 3.16: a position loop `I = k_i (theta_cmd - theta_1)`
//!   and the outer loop `theta_cmd = theta_ref + K_o (s/z + 1)/(s/p + 1) y`.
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
//! * `wave-absorbing` (new): a position source whose command integrates the proximal differential
//!   twist, `u' = g y_f - l u`, `y_f` the twist through a first-order low-pass `w_f / (s + w_f)`. With
//!   `g = c / L` (wave speed over the station's span) the root turns as a wave arriving there would
//!   turn a blade that continued inboard: the wave is absorbed, not reflected (MacNeal's dashpot,
//!   Guerrant's impedance matching and O'Connor's wave-based control rest on this).
//! * `lqg` (new): an LQG outer loop designed on the inner-loop-closed model ([`super::lqg`]).
//! * `frame-lqg` (new): an LQG outer loop designed in discrete time at the camera's frame rate with
//!   the latency in the model, a Kalman filter that predicts through a lost frame, weighs each
//!   frame by its own sigma, gates a frame that is valid but wrong, and estimates a measurement
//!   bias ([`super::frame`]).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::law::{
    LinearLaw, OuterLaw, RootLaw, LAW_INPUTS, V_REF, V_REF_RATE, V_ROOT, V_ROOT_RATE,
};
use super::LagCompensator;

/// Which root controller, as a scenario names it (`[controller] kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// Smith (2015): position loop + lag outer loop on the proximal differential twist.
    #[default]
    SmithThesis,
    /// MacNeal: passive spring and dashpot from a position source (thesis Fig. 1.3).
    MacnealPassive,
    /// Guerrant: PD + feed-forward on a torque source (thesis Eq. 1.1).
    GuerrantPdFf,
    /// Blomquist: two actuators in series through a spiral spring (thesis Fig. 1.7).
    BlomquistDual,
    /// A position source that integrates the proximal differential twist (wave absorption).
    WaveAbsorbing,
    /// An LQG outer loop on the inner-loop-closed model, with the camera in the design model.
    Lqg,
    /// An LQG outer loop in discrete time at the camera's frames, latency in the model.
    FrameLqg,
}

impl crate::validate::Named for ControllerKind {
    const NAMES: &'static [(&'static str, Self)] = &[
        ("macneal-passive", Self::MacnealPassive),
        ("guerrant-pd-ff", Self::GuerrantPdFf),
        ("blomquist-dual", Self::BlomquistDual),
        ("smith-thesis", Self::SmithThesis),
        ("wave-absorbing", Self::WaveAbsorbing),
        ("lqg", Self::Lqg),
        ("frame-lqg", Self::FrameLqg),
    ];
}

impl ControllerKind {
    /// Every design, in the comparison's order.
    pub const ALL: [Self; 7] = [
        Self::MacnealPassive,
        Self::GuerrantPdFf,
        Self::BlomquistDual,
        Self::SmithThesis,
        Self::WaveAbsorbing,
        Self::Lqg,
        Self::FrameLqg,
    ];

    /// The scenario name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::SmithThesis => "smith-thesis",
            Self::MacnealPassive => "macneal-passive",
            Self::GuerrantPdFf => "guerrant-pd-ff",
            Self::BlomquistDual => "blomquist-dual",
            Self::WaveAbsorbing => "wave-absorbing",
            Self::Lqg => "lqg",
            Self::FrameLqg => "frame-lqg",
        }
    }

    /// Whether the design has no motor of its own at the root (the passive mechanism).
    pub fn is_passive(&self) -> bool {
        *self == Self::MacnealPassive
    }

    /// Whether the design is a position source under the inner loop (so the friction compensation
    /// and the inner/outer loop analyses apply).
    pub fn is_position_source(&self) -> bool {
        matches!(
            self,
            Self::SmithThesis | Self::WaveAbsorbing | Self::Lqg | Self::FrameLqg
        )
    }
}

/// Smith's design: the inner loop and the lag outer loop `u = K_o (s/z + 1)/(s/p + 1) y`.
pub fn smith_thesis(inner_gain_a_per_rad: f64, lag: &LagCompensator) -> RootLaw {
    let p = lag.pole_rad_s;
    RootLaw::Position {
        inner_gain_a_per_rad,
        outer: OuterLaw {
            a: DMatrix::from_element(1, 1, -p),
            b_y: DVector::from_element(1, p),
            b_r: DVector::zeros(1),
            c: DVector::from_element(1, lag.state_gain()),
            d: lag.feedthrough(),
            d_r: 0.0,
        },
    }
}

/// The wave-absorbing design's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WaveAbsorbing {
    /// Inner-loop gain k_i (A/rad).
    pub inner_gain_a_per_rad: f64,
    /// Integral gain g on the differential twist (1/s); c / L absorbs the waves.
    pub gain_per_s: f64,
    /// Low-pass corner w_f on the sensed twist (rad/s); 0: no filter.
    pub filter_rad_s: f64,
    /// Number of first-order low-pass stages (w_f / (s + w_f))^order, 1 to 3.
    pub filter_order: usize,
    /// Leak l of the integrator (rad/s), so a sensor bias does not walk the root away.
    pub leak_rad_s: f64,
    /// The static differential twist a held root pitch causes, per rad of pitch (kappa, the inner
    /// loop's DC gain from theta_cmd to y; negative: the propeller moment untwists the blade
    /// outboard). The law works on `y - kappa theta_ref`, so a maneuver's own static twist is not
    /// taken for a wave (a feed-forward: the loop's eigenvalues do not change).
    pub reference_twist_per_rad: f64,
}

impl WaveAbsorbing {
    /// The law: states [y_f1 .. y_fk, u] (k = filter order; none when w_f = 0).
    pub fn law(&self) -> RootLaw {
        let k = if self.filter_rad_s > 0.0 {
            self.filter_order.max(1)
        } else {
            0
        };
        let wf = self.filter_rad_s;
        let n = k + 1;
        let mut a = DMatrix::zeros(n, n);
        let mut b_y = DVector::zeros(n);
        for i in 0..k {
            a[(i, i)] = -wf;
            if i == 0 {
                b_y[0] = wf;
            } else {
                a[(i, i - 1)] = wf;
            }
        }
        // u' = g (filtered y) - l u.
        a[(k, k)] = -self.leak_rad_s;
        if k == 0 {
            b_y[0] = self.gain_per_s;
        } else {
            a[(k, k - 1)] = self.gain_per_s;
        }
        // The first stage sees y - kappa theta_ref.
        let b_r = &b_y * (-self.reference_twist_per_rad);
        let mut c = DVector::zeros(n);
        c[k] = 1.0;
        RootLaw::Position {
            inner_gain_a_per_rad: self.inner_gain_a_per_rad,
            outer: OuterLaw {
                a,
                b_y,
                b_r,
                c,
                d: 0.0,
                d_r: 0.0,
            },
        }
    }
}

/// Guerrant's Eq. 1.1 gains (N m/rad, N m s/rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GuerrantPdFf {
    /// Proportional gain K_p.
    pub kp_nm_per_rad: f64,
    /// Derivative gain K_d.
    pub kd_nm_s_per_rad: f64,
    /// Feed-forward gain K_ff.
    pub kff_nm_per_rad: f64,
}

impl GuerrantPdFf {
    /// The law for a motor of `torque_per_amp` (N m/A at the root): current = M / (k_tau N).
    pub fn law(&self, torque_per_amp: f64) -> RootLaw {
        let k = 1.0 / torque_per_amp;
        let mut d = [0.0; LAW_INPUTS];
        d[V_REF] = (self.kp_nm_per_rad + self.kff_nm_per_rad) * k;
        d[V_REF_RATE] = self.kd_nm_s_per_rad * k;
        d[V_ROOT] = -self.kp_nm_per_rad * k;
        d[V_ROOT_RATE] = -self.kd_nm_s_per_rad * k;
        RootLaw::General(LinearLaw::static_gain(d))
    }
}

/// MacNeal's passive spring and dashpot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MacNealPassive {
    /// Control stiffness K_d (N m/rad).
    pub stiffness_nm_per_rad: f64,
    /// Control damping B_d (N m s/rad).
    pub damping_nm_s_per_rad: f64,
}

impl MacNealPassive {
    /// The torque law (the passive mechanism's "command" is the torque itself).
    pub fn law(&self) -> RootLaw {
        let mut d = [0.0; LAW_INPUTS];
        d[V_REF] = self.stiffness_nm_per_rad;
        d[V_REF_RATE] = self.damping_nm_s_per_rad;
        d[V_ROOT] = -self.stiffness_nm_per_rad;
        d[V_ROOT_RATE] = -self.damping_nm_s_per_rad;
        RootLaw::General(LinearLaw::static_gain(d))
    }
}

/// Blomquist's dual actuator: spring, coupler and the secondary actuator's PD law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BlomquistDual {
    /// Spiral spring K_s between the main actuator and the coupler (N m/rad).
    pub spring_nm_per_rad: f64,
    /// Coupler inertia J_c (kg m^2).
    pub coupler_inertia_kg_m2: f64,
    /// Secondary actuator's stiffness on the relative angle theta_1 - theta_c (N m/rad).
    pub secondary_kp_nm_per_rad: f64,
    /// Secondary actuator's damping on the relative rate (N m s/rad).
    pub secondary_kd_nm_s_per_rad: f64,
}

impl BlomquistDual {
    /// The law: states [theta_c, theta_c'] (the coupler), command the secondary motor's current
    /// for a motor of `torque_per_amp` at the root.
    pub fn law(&self, torque_per_amp: f64) -> RootLaw {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Smith's law is the lag compensator: its outer response equals the lag's transfer function.
    #[test]
    fn smith_outer_is_the_lag() {
        let lag = LagCompensator {
            gain: 0.4,
            zero_rad_s: 0.2,
            pole_rad_s: 0.001,
        };
        let law = smith_thesis(1.0, &lag);
        for w in [1e-4, 0.01, 0.05, 1.0] {
            assert!(
                (law.outer().expect("a position design").response(w) - lag.response(w)).norm()
                    < 1e-12
            );
        }
    }

    /// The wave law with a second-order filter is g w_f^2 / ((s + w_f)^2 (s + l)) (closed form).
    #[test]
    fn wave_response_is_filtered_integrator() {
        let w = WaveAbsorbing {
            inner_gain_a_per_rad: 1.0,
            gain_per_s: 0.1,
            filter_rad_s: 0.3,
            filter_order: 2,
            leak_rad_s: 0.001,
            reference_twist_per_rad: -0.2,
        };
        let law = w.law();
        for om in [0.01, 0.05, 0.5] {
            let s = nalgebra::Complex::new(0.0, om);
            let expect = 0.1 * 0.09 / ((s + 0.3) * (s + 0.3) * (s + 0.001));
            assert!((law.outer().expect("a position design").response(om) - expect).norm() < 1e-12);
        }
    }

    /// Guerrant's law at the root: M = K_p (r - t1) + K_d (r' - t1') + K_ff r, divided by k_tau N.
    #[test]
    fn guerrant_is_eq_1_1() {
        let g = GuerrantPdFf {
            kp_nm_per_rad: 2.0,
            kd_nm_s_per_rad: 3.0,
            kff_nm_per_rad: 5.0,
        }
        .law(10.0)
        .linear();
        let (r, rd, t1, t1d) = (0.3, 0.02, 0.1, -0.01);
        let m = 2.0 * (r - t1) + 3.0 * (rd - t1d) + 5.0 * r;
        assert!((g.command(&[], &[r, rd, 0.7, t1, t1d]) - m / 10.0).abs() < 1e-15);
    }
}
