//! What a truth plant adds to the linear loop ([`PlantEffects`]): the exact propeller moment, the
//! inner loop's encoder, and the membrane's slack check every run makes ([`MembraneCheck`]).
//!
//! * **Propeller moment.** With [`PropellerMoment::Nonlinear`], each rung's
//!   `-J Omega^2 sin(theta) cos(theta)` replaces the ladder's `-J Omega^2 theta`: the difference
//!   ([`crate::blade::membrane::propeller_residual_nm`], third order in the pitch) is applied as
//!   two half kicks on the rung rates around each exact linear sub-step (Strang splitting: second
//!   order in the sub-step).
//! * **Encoder.** The inner loop reads the root angle in counts of `root_quantum_rad` and a rate
//!   filtered from their differences; the law's command is made from those, while the linear
//!   model's is from the exact state, and the difference enters as the extra current (and, for a
//!   law whose own states read the root, as two further inputs of the loop).
//! * **Membrane.** The largest twist rate between neighbouring rungs against each element's slack
//!   limit (`crate::blade::membrane`), at every recorded instant.

use serde::Serialize;

/// The propeller (tennis-racquet) moment's form.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PropellerMoment {
    /// The ladder's `-J Omega^2 theta`.
    #[default]
    Linear,
    /// `-J Omega^2 sin(theta) cos(theta)` of each rung's absolute pitch.
    Nonlinear,
}

impl crate::validate::Named for PropellerMoment {
    const NAMES: &'static [(&'static str, Self)] =
        &[("linear", Self::Linear), ("nonlinear", Self::Nonlinear)];
}

/// The inner loop's root encoder.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Encoder {
    /// One count at the root (rad): 2 pi / (counts per motor turn x gear ratio).
    pub root_quantum_rad: f64,
    /// The rate estimate's time constant (s).
    pub rate_filter_s: f64,
}

impl Encoder {
    /// The angle the encoder reads (rad): the count below `angle_rad`, times the quantum.
    pub fn read(&self, angle_rad: f64) -> f64 {
        (angle_rad / self.root_quantum_rad).floor() * self.root_quantum_rad
    }
}

/// What the truth plant adds to the linear loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlantEffects {
    /// The propeller moment's form.
    pub propeller: PropellerMoment,
    /// The inner loop's encoder; None reads the exact root angle and rate.
    pub encoder: Option<Encoder>,
    /// The film's Young's modulus (Pa), for the slack check.
    pub modulus_pa: f64,
}

/// Mylar's modulus, 4 GPa: the `blade.modulus_gpa` default.
pub const MYLAR_MODULUS_GPA: f64 = 4.0;

impl Default for PlantEffects {
    /// The linear ladder with the exact root angle, a Mylar film.
    fn default() -> Self {
        Self {
            propeller: PropellerMoment::Linear,
            encoder: None,
            modulus_pa: MYLAR_MODULUS_GPA * 1e9,
        }
    }
}

/// The membrane's slack check of a run: the largest ratio of an element's twist rate to its slack
/// limit, where and when.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct MembraneCheck {
    /// The largest |twist rate| / slack limit over elements and instants (>= 1: slack).
    pub peak_ratio: f64,
    /// The element where it was reached (1 = the root element).
    pub element: usize,
    /// Its span, the element's centre (m).
    pub span_m: f64,
    /// When (s).
    pub t_s: f64,
    /// The twist rate there (deg/m).
    pub twist_rate_deg_per_m: f64,
    /// The slack limit there (deg/m).
    pub limit_deg_per_m: f64,
    /// The first instant the membrane went slack anywhere (s); None if it never did.
    pub first_slack_s: Option<f64>,
}

impl MembraneCheck {
    /// Whether the membrane went slack at some instant.
    pub fn slack(&self) -> bool {
        self.first_slack_s.is_some()
    }

    /// Take the twist of the rungs `theta` (rad) at `t_s`, with element length `dx_m` and the
    /// elements' limits `limits_rad_per_m`.
    pub fn observe(&mut self, theta: &[f64], dx_m: f64, limits_rad_per_m: &[f64], t_s: f64) {
        for (e, limit) in limits_rad_per_m.iter().enumerate() {
            let rate = (theta[e + 1] - theta[e]) / dx_m;
            let ratio = rate.abs() / limit;
            if ratio > self.peak_ratio {
                *self = Self {
                    peak_ratio: ratio,
                    element: e + 1,
                    span_m: (e as f64 + 0.5) * dx_m,
                    t_s,
                    twist_rate_deg_per_m: rate.to_degrees(),
                    limit_deg_per_m: limit.to_degrees(),
                    first_slack_s: self.first_slack_s,
                };
            }
            if ratio >= 1.0 && self.first_slack_s.is_none() {
                self.first_slack_s = Some(t_s);
            }
        }
    }
}

/// The encoder's running readings: the angle in counts and the filtered rate.
#[derive(Debug, Clone, Copy)]
pub(super) struct EncoderState {
    encoder: Encoder,
    /// The angle last read (rad).
    pub angle_rad: f64,
    /// The rate estimate (rad/s).
    pub rate_rad_s: f64,
}

impl EncoderState {
    /// Reading the root at rest at `angle_rad`, moving at `rate_rad_s`.
    pub fn new(encoder: Encoder, angle_rad: f64, rate_rad_s: f64) -> Self {
        Self {
            encoder,
            angle_rad: encoder.read(angle_rad),
            rate_rad_s,
        }
    }

    /// Read the root's true angle after `dt_s`: the new count, and the rate filtered from the
    /// difference (first order, the time constant `rate_filter_s`).
    pub fn advance(&mut self, angle_rad: f64, dt_s: f64) {
        let read = self.encoder.read(angle_rad);
        let raw = (read - self.angle_rad) / dt_s;
        let alpha = dt_s / (self.encoder.rate_filter_s + dt_s);
        self.rate_rad_s += alpha * (raw - self.rate_rad_s);
        self.angle_rad = read;
    }
}

/// The exact propeller moment's kick: the residual over the linear moment, on each rung's rate.
#[derive(Debug, Clone)]
pub(super) struct PropellerKick {
    /// Each rung's blade inertia (kg m^2): the propeller moment's.
    pub blade_inertia_kg_m2: Vec<f64>,
    /// Each rung's inertia in the loop (the root's with the reflected armature) (kg m^2).
    pub loop_inertia_kg_m2: Vec<f64>,
    /// The true spin rate (rad/s).
    pub spin_rate_rad_s: f64,
}

impl PropellerKick {
    /// The kick of `system`'s truth plant, if its propeller moment is the exact one.
    pub fn of(system: &super::ClosedLoop) -> Option<Self> {
        if system.effects.propeller != PropellerMoment::Nonlinear {
            return None;
        }
        let mut loop_inertia = system.ladder.rung_inertia_kg_m2.clone();
        loop_inertia[0] = system.root_inertia_kg_m2();
        Some(Self {
            blade_inertia_kg_m2: system.ladder.rung_inertia_kg_m2.clone(),
            loop_inertia_kg_m2: loop_inertia,
            spin_rate_rad_s: system.ladder.params.spin_rate_rad_s,
        })
    }

    /// Add the rate the residual moment gives over `dt_s` to the rung rates of `x`
    /// (`x = [theta (n), thetadot (n), ...]`).
    pub fn apply(&self, x: &mut nalgebra::DVector<f64>, dt_s: f64) {
        let n = self.blade_inertia_kg_m2.len();
        for i in 0..n {
            let r = crate::blade::membrane::propeller_residual_nm(
                self.blade_inertia_kg_m2[i],
                self.spin_rate_rad_s,
                x[i],
            );
            x[n + i] += dt_s * r / self.loop_inertia_kg_m2[i];
        }
    }
}
