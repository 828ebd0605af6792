//! The closed-loop simulation: blade, actuator, friction, inner and outer loops, and a sensor, with a
//! fixed step (thesis Figs. 3.11 and 3.16).
//!
//! # How it integrates
//!
//! Everything linear is in one continuous state space `xdot = A x + B w` with state
//! `x = [theta (N+1), thetadot (N+1), xc]` (xc the root law's states: the lag compensator's,
//! the wave law's integrator and filter, the LQG's estimator) and five inputs
//! `w = [theta_ref, y, tau_nl, i_extra, theta_ref']`: the reference, the held sensor measurement,
//! the friction's nonlinear part, the current the compensation adds and the drive's clipping
//! takes away, and the reference's rate. The root rung carries the reflected armature inertia and the viscous friction
//! `N^2 B_m`; the inner loop's current `k_i (theta_cmd - theta_1)` becomes a stiffness and an input.
//! Each step applies the exact zero-order-hold discretisation `x+ = Phi x + Gamma w`
//! (`Phi = e^{A h}`, from the matrix exponential of the augmented `[[A, B], [0, 0]] h`), so the stiff
//! actuator pole (20 ms) and the slow blade modes are both exact. The reference is held at its
//! mid-step value (second order in h). The saturated friction switches between two exact
//! discretisations: with the viscous term while `|N^2 B_m thetadot_1|` is below the kinetic limit,
//! and without it, plus the constant limit torque, while it is above; the friction is continuous in
//! the velocity, so the switch cannot chatter. LuGre's bristle force is held over sub-steps short
//! enough to resolve the bristle spring. The viscous friction is never explicit. Sticking is the
//! actuator's to decide: [`stepper`] calls its friction step before and after each sub-step.
//!
//! A sensor is sampled at its own rate ([`crate::sensing::Sensor::sample_rate_hz`]; every step when it has none),
//! its measurement delayed by [`RunOptions::delay_s`] (any value: a delivery inside a sub-step
//! splits it into two exact parts) and held; an invalid measurement holds the last valid one and
//! is counted. A frame law ([`RootLaw::Discrete`]) takes each delivery instead, valid or not, into its
//! filter ([`crate::control::discrete::DiscreteFilter`]), and the continuous loop holds its command.

pub mod compensator;
pub mod damping;
pub mod effects;
pub mod record;
pub mod stepper;
pub mod summary;

use nalgebra::{Complex, DMatrix, DVector};
use serde::Serialize;

use crate::actuator::Actuator;
use crate::blade::LadderModel;
use crate::control::discrete::SampledLoop;
use crate::control::law::{OuterLaw, RootLaw, V_REF, V_REF_RATE, V_ROOT, V_ROOT_RATE, V_Y};
use crate::control::plant::InnerLoopPlant;
use crate::control::FrictionCompensation;
pub use effects::{Encoder, MembraneCheck, PlantEffects, PropellerMoment};
pub use record::{Record, SimulationRecords};
pub use stepper::{run, run_ideal, RunOptions, RunOutput};
pub use summary::{summarise, RunSummary};

/// Why a simulation cannot run.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The closed loop has no lightly damped oscillatory mode to excite in a free-decay run.
    #[error("the closed loop has no oscillatory mode to excite")]
    NoOscillatoryMode,
}

impl SimError {
    /// The closed loop the user's scenario builds has no mode to excite: the run's, not a value
    /// out of range.
    pub fn kind(&self) -> crate::validate::ErrorKind {
        crate::validate::ErrorKind::Run
    }
}

/// Index of each input in `w`.
const IN_REF: usize = 0;
const IN_Y: usize = 1;
const IN_TAU: usize = 2;
const IN_CUR: usize = 3;
const IN_REF_RATE: usize = 4;
/// With an encoder: the error of the root angle it reads, and of its rate (into the law's states).
const IN_ROOT_ERR: usize = 5;
const IN_RATE_ERR: usize = 6;
/// Inputs of the linear model (with an encoder, two more: [`IN_ROOT_ERR`], [`IN_RATE_ERR`]).
const INPUTS: usize = 5;

/// The blade, the actuator and the two loops, with their linear model.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    /// The membrane ladder (blade only).
    pub ladder: LadderModel,
    /// The actuator at the root.
    pub actuator: Actuator,
    /// The root law (the design: Smith's inner and outer loops, or another).
    pub law: RootLaw,
    /// 0-based index of the sensing rung.
    pub station_index: usize,
    /// 0-based indices of further stations a frame law reads in each frame (empty: one station).
    pub extra_station_indices: Vec<usize>,
    /// Friction compensation in the inner loop.
    pub compensation: FrictionCompensation,
    /// What the truth plant adds to the linear loop (none: [`PlantEffects::default`]).
    pub effects: PlantEffects,
}

/// Counters of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SensorStats {
    /// Measurements requested.
    pub samples: usize,
    /// Measurements that came back invalid (the last valid value was held).
    pub invalid: usize,
    /// Valid measurements a frame law's innovation gate rejected (taken as lost).
    pub frames_gated: usize,
}

impl ClosedLoop {
    /// Number of rungs.
    pub fn rungs(&self) -> usize {
        self.ladder.rungs()
    }

    /// Root-rung inertia including the reflected armature (kg m^2).
    pub fn root_inertia_kg_m2(&self) -> f64 {
        self.ladder.rung_inertia_kg_m2[0] + self.actuator.reflected_inertia_kg_m2
    }

    /// Blade + actuator with viscous friction: `xdot = A x + b I` for motor current I, x = [theta, thetadot].
    pub fn plant(&self) -> PlantModel {
        let (a, b) = self.plant_with(true);
        PlantModel { a, b_current: b }
    }

    /// The plant with or without the root's viscous friction term (without: for steps during which
    /// the friction is saturated at its kinetic limit and so does not depend on the velocity).
    fn plant_with(&self, root_viscous: bool) -> (DMatrix<f64>, DVector<f64>) {
        let n = self.rungs();
        let mut j = self.ladder.rung_inertia_kg_m2.clone();
        j[0] += self.actuator.reflected_inertia_kg_m2;
        let mut a = self.ladder.state_matrix(&j);
        if root_viscous {
            a[(n, n)] -= self.actuator.root_viscous_nm_s_per_rad / j[0];
        }
        let mut b = DVector::zeros(2 * n);
        b[n] = self.actuator.root_torque_per_amp() / j[0];
        (a, b)
    }

    /// The linear closed loop for simulation: `xdot = A x + B w`, x = [theta, thetadot, xc] (xc the
    /// law's states), w = [theta_ref, y, tau_nl, i_extra, theta_ref'] (i_extra: compensation and the
    /// drive's clipping).
    pub fn linear_model(&self) -> LoopModel {
        let (a, b) = self.linear_model_with(true);
        LoopModel { a, b }
    }

    /// States of the closed loop: 2 (N + 1) blade and root, plus the law's.
    pub fn states(&self) -> usize {
        2 * self.rungs() + self.law.linear().states()
    }

    /// Inputs of the linear model: five, and two more with an encoder.
    fn inputs(&self) -> usize {
        if self.effects.encoder.is_some() {
            INPUTS + 2
        } else {
            INPUTS
        }
    }

    fn linear_model_with(&self, root_viscous: bool) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = self.rungs();
        let (ap, bp) = self.plant_with(root_viscous);
        let law = self.law.linear();
        let nc = law.states();
        let m = 2 * n + nc;
        let mut a = DMatrix::zeros(m, m);
        a.view_mut((0, 0), (2 * n, 2 * n)).copy_from(&ap);
        let mut b = DMatrix::zeros(m, self.inputs());
        // The command I = c xc + d v enters through the plant's current input.
        for r in 0..2 * n {
            a[(r, 0)] += bp[r] * law.d[V_ROOT];
            a[(r, n)] += bp[r] * law.d[V_ROOT_RATE];
            for j in 0..nc {
                a[(r, 2 * n + j)] += bp[r] * law.c[j];
            }
            b[(r, IN_REF)] = bp[r] * law.d[V_REF];
            b[(r, IN_REF_RATE)] = bp[r] * law.d[V_REF_RATE];
            b[(r, IN_Y)] = bp[r] * law.d[V_Y];
            b[(r, IN_CUR)] = bp[r];
        }
        // The law's own states.
        for i in 0..nc {
            for j in 0..nc {
                a[(2 * n + i, 2 * n + j)] = law.a[(i, j)];
            }
            a[(2 * n + i, 0)] += law.b[(i, V_ROOT)];
            a[(2 * n + i, n)] += law.b[(i, V_ROOT_RATE)];
            b[(2 * n + i, IN_REF)] = law.b[(i, V_REF)];
            b[(2 * n + i, IN_REF_RATE)] = law.b[(i, V_REF_RATE)];
            b[(2 * n + i, IN_Y)] = law.b[(i, V_Y)];
            if self.effects.encoder.is_some() {
                b[(2 * n + i, IN_ROOT_ERR)] = law.b[(i, V_ROOT)];
                b[(2 * n + i, IN_RATE_ERR)] = law.b[(i, V_ROOT_RATE)];
            }
        }
        b[(n, IN_TAU)] = 1.0 / self.root_inertia_kg_m2();
        (a, b)
    }

    /// The design plant of an inner loop of gain `ki` alone on this blade and actuator (no outer
    /// loop): from theta_cmd to the differential twist, with the ladder's stiffness and inertias.
    pub fn inner_loop_plant(&self, ki: f64) -> InnerLoopPlant {
        let mut inner = self.clone();
        inner.law = RootLaw::Position {
            inner_gain_a_per_rad: ki,
            outer: OuterLaw::off(),
        };
        let model = inner.linear_model();
        let k = inner.ladder.stiffness();
        InnerLoopPlant {
            b: model.b.column(0).into_owned(),
            a: model.a,
            c: inner.differential_output(),
            stiffness_diag_nm_per_rad: k.diag.clone(),
            stiffness_off_nm_per_rad: k.off.clone(),
            root_inertia_kg_m2: inner.root_inertia_kg_m2(),
            rung_inertia_kg_m2: inner.ladder.rung_inertia_kg_m2.clone(),
        }
    }

    /// A frame law's loop at its update instants on this blade, with the law's design latency
    /// (None for a continuous law).
    pub fn sampled_loop(&self) -> Option<SampledLoop> {
        self.sampled_loop_at(self.law.frame()?.delay_s)
    }

    /// The same at a camera latency of `delay_s` (a frame earlier than the law's slot waits for
    /// it, so the loop sees the larger of the two: [`stepper::effective_delay_s`]).
    pub fn sampled_loop_at(&self, delay_s: f64) -> Option<SampledLoop> {
        let RootLaw::Discrete {
            inner_gain_a_per_rad,
            law,
        } = &self.law
        else {
            return None;
        };
        // The stations' rows on the plant's state alone (the law's own states, a roll-off's,
        // are the sampled loop's to add).
        let plant_states = 2 * self.rungs();
        let outputs: Vec<DVector<f64>> = std::iter::once(self.differential_output())
            .chain(self.extra_station_outputs())
            .map(|c| c.rows(0, plant_states).into_owned())
            .collect();
        Some(law.sampled_loop(
            &self.sampled_inner_plant(*inner_gain_a_per_rad),
            &outputs,
            stepper::effective_delay_s(self, delay_s),
        ))
    }

    /// The truth's inner loop of gain `ki` as a frame law's sampled loop runs on it: about zero
    /// pitch, or its [`Self::held_collective_tangent`].
    pub fn sampled_inner_plant(&self, ki: f64) -> InnerLoopPlant {
        self.held_collective_tangent(ki)
            .unwrap_or_else(|| self.inner_loop_plant(ki))
    }

    /// For a frame law made about a held collective on a truth with the exact propeller moment,
    /// the truth's inner loop of gain `ki` linearised about its own rest at that collective; None
    /// otherwise (or when it has no rest there).
    pub fn held_collective_tangent(&self, ki: f64) -> Option<InnerLoopPlant> {
        let op = self.law.frame()?.operating_point.as_ref()?;
        if self.effects.propeller != PropellerMoment::Nonlinear {
            return None;
        }
        let spin = self.ladder.params.spin_rate_rad_s;
        let inner = self.inner_loop_plant(ki);
        let x = inner.held_pitch_equilibrium(spin, op.collective_rad)?;
        Some(inner.tangent_about(spin, &x))
    }

    /// Row vectors picking the differential twist at each further station from x.
    pub fn extra_station_outputs(&self) -> Vec<DVector<f64>> {
        self.extra_station_indices
            .iter()
            .map(|&i| self.differential_output_at(i))
            .collect()
    }

    /// Row vector picking the differential twist theta_station - theta_1 from x.
    pub fn differential_output(&self) -> DVector<f64> {
        self.differential_output_at(self.station_index)
    }

    /// Row vector picking theta_i - theta_1 (rung index i, 0-based) from x.
    fn differential_output_at(&self, i: usize) -> DVector<f64> {
        let mut c = DVector::zeros(self.states());
        c[i] += 1.0;
        c[0] -= 1.0;
        c
    }

    /// The closed loop with an ideal, continuous sensor (y = C_d x): the matrix whose eigenvalues give
    /// the linearised damping.
    pub fn ideal_closed_loop(&self) -> DMatrix<f64> {
        let LoopModel { a, b } = self.linear_model();
        let cd = self.differential_output();
        a + b.column(IN_Y) * cd.transpose()
    }

    /// The root's static angle per unit of a constant bias b on the measurement (rad/rad), from
    /// the ideal closed loop: `A_cl x + B_y b = 0`, theta_1 = x_1. None when `A_cl` is singular
    /// (no static equilibrium under a bias: the root walks away). A wave law without its leak
    /// has one: its integrator holds the measured twist at zero, so the root pitches until the
    /// static twist it causes cancels the bias.
    pub fn root_offset_per_bias(&self) -> Option<f64> {
        if let Some(sampled) = self.sampled_loop() {
            return sampled.root_offset_per_bias();
        }
        let a = self.ideal_closed_loop();
        let by: DVector<f64> = -self.linear_model().b.column(IN_Y);
        let lu = a.lu();
        if !lu.is_invertible() {
            return None;
        }
        lu.solve(&by).map(|x| x[0]).filter(|v| v.is_finite())
    }

    /// Eigenvalues of the ideal closed loop (rad/s), sorted by imaginary part; for a frame law,
    /// the sampled loop's equivalents `ln(z) / T` ([`SampledLoop::equivalent_eigenvalues`]) at its
    /// design latency.
    pub fn closed_loop_eigenvalues(&self) -> Vec<Complex<f64>> {
        self.closed_loop_eigenvalues_at(None)
    }

    /// The same with a frame law's loop at the camera latency `delay_s` (None: the design's): a
    /// run's verdict reads the latency it ran with.
    pub fn closed_loop_eigenvalues_at(&self, delay_s: Option<f64>) -> Vec<Complex<f64>> {
        let sampled = match (self.law.frame(), delay_s) {
            (Some(_), Some(d)) => self.sampled_loop_at(d),
            _ => self.sampled_loop(),
        };
        if let Some(sampled) = sampled {
            return sampled.equivalent_eigenvalues();
        }
        let mut e: Vec<Complex<f64>> = self
            .ideal_closed_loop()
            .complex_eigenvalues()
            .iter()
            .copied()
            .collect();
        e.sort_by(|a, b| a.im.total_cmp(&b.im).then(a.re.total_cmp(&b.re)));
        e
    }

    /// The first blade mode of the ideal closed loop: the oscillatory eigenvalue with the smallest
    /// positive imaginary part.
    pub fn first_mode(&self) -> Option<Complex<f64>> {
        self.closed_loop_eigenvalues()
            .into_iter()
            .filter(|z| z.im > 1e-4)
            .min_by(|a, b| a.im.total_cmp(&b.im))
    }

    /// Damping ratio of the first closed-loop mode, -Re / |lambda|.
    pub fn first_mode_damping_eig(&self) -> Option<f64> {
        self.first_mode().map(|z| -z.re / z.norm())
    }

    /// A real initial state that excites (almost only) the first closed-loop mode: the real part of
    /// its eigenvector (complex inverse iteration), scaled to `tip_amplitude_rad` at the tip.
    pub fn first_mode_state(&self, tip_amplitude_rad: f64) -> Result<DVector<f64>, SimError> {
        if self.law.frame().is_some() {
            // A frame law's loop is sampled: the blade's own first mode under the inner loop
            // (the continuous part has no states of its own).
            let mut inner = self.clone();
            inner.law = self.law.without_outer_loop();
            // The law's own states (a command roll-off's) start at rest.
            let x = inner.first_mode_state(tip_amplitude_rad)?;
            let mut full = DVector::zeros(self.states());
            full.rows_mut(0, x.len()).copy_from(&x);
            return Ok(full);
        }
        let lambda = self.first_mode().ok_or(SimError::NoOscillatoryMode)?;
        let a = self.ideal_closed_loop().map(|v| Complex::new(v, 0.0));
        let m = a.nrows();
        let shifted = a - DMatrix::<Complex<f64>>::identity(m, m) * (lambda * (1.0 + 1e-10));
        let lu = shifted.lu();
        let mut v = DVector::from_fn(m, |i, _| Complex::new(1.0 + 0.01 * i as f64, 0.0));
        for _ in 0..3 {
            v = lu.solve(&v).ok_or(SimError::NoOscillatoryMode)?;
            let norm = v.norm();
            v /= Complex::new(norm, 0.0);
        }
        let tip = self.rungs() - 1;
        // Rotate the phase so the tip's component is real and positive, then take the real part.
        let phase = v[tip] / v[tip].norm();
        let real = v.map(|z| (z / phase).re);
        Ok(real * (tip_amplitude_rad / (v[tip].norm())))
    }
}

impl ClosedLoop {
    /// The rung angles of the blade at rest with its root held at `root_rad` (rad, root first):
    /// `K_cc theta_c = -K_c1 root - r(theta_c)`, the ladder's stiffness with the root clamped
    /// and, with the exact propeller moment, its residual r over the linear one (fixed-point
    /// iteration: r is third order in the pitch and small against K).
    pub fn held_root_shape(&self, root_rad: f64) -> Vec<f64> {
        let lu = self.ladder.clamped_root_stiffness().lu();
        let m = self.rungs() - 1;
        let (j, spin) = (
            &self.ladder.rung_inertia_kg_m2,
            self.ladder.params.spin_rate_rad_s,
        );
        let exact = self.effects.propeller == PropellerMoment::Nonlinear;
        let pull = -self.ladder.stiffness().off[0] * root_rad;
        let mut rest = DVector::zeros(m);
        for _ in 0..if exact { 200 } else { 1 } {
            let mut rhs = DVector::zeros(m);
            rhs[0] = pull;
            if exact {
                for i in 0..m {
                    rhs[i] +=
                        crate::blade::membrane::propeller_residual_nm(j[i + 1], spin, rest[i]);
                }
            }
            let next = lu.solve(&rhs).unwrap_or_else(|| DVector::zeros(m));
            let change = (&next - &rest).amax();
            rest = next;
            if change < 1e-13 {
                break;
            }
        }
        std::iter::once(root_rad)
            .chain(rest.iter().copied())
            .collect()
    }

    /// A blade released from a static twist: the twist a tip torque holds against the blade's
    /// stiffness with the root clamped at zero, scaled to `tip_amplitude_rad` at the tip; rates and
    /// the law's states zero. It excites every mode (no eigenvector of any loop).
    pub fn released_tip_state(&self, tip_amplitude_rad: f64) -> DVector<f64> {
        let n = self.rungs();
        let m = n - 1;
        let kk = self.ladder.clamped_root_stiffness();
        let mut rhs = DVector::zeros(m);
        rhs[m - 1] = 1.0;
        let theta = kk.lu().solve(&rhs).unwrap_or_else(|| DVector::zeros(m));
        let scale = if theta[m - 1] != 0.0 {
            tip_amplitude_rad / theta[m - 1]
        } else {
            0.0
        };
        let mut x = DVector::zeros(self.states());
        for i in 0..m {
            x[i + 1] = theta[i] * scale;
        }
        x
    }
}

/// The blade and actuator, current in: `xdot = A x + b_current I`, x = [theta, thetadot].
#[derive(Debug, Clone, PartialEq)]
pub struct PlantModel {
    /// State matrix A.
    pub a: DMatrix<f64>,
    /// Input vector for the motor current (1/A per s^2 on the root rate row).
    pub b_current: DVector<f64>,
}

/// The closed loop's linear part: `xdot = A x + B w`, x = [theta, thetadot, xc],
/// w = [theta_ref, y, tau_nl, i_extra, theta_ref'].
#[derive(Debug, Clone, PartialEq)]
pub struct LoopModel {
    /// State matrix A.
    pub a: DMatrix<f64>,
    /// Input matrix B (columns: reference, held measurement, nonlinear friction torque, extra
    /// current, reference rate).
    pub b: DMatrix<f64>,
}

/// Whether the loop is linear for the given sensor and friction (so eigenvalues describe it): an
/// ideal sensor sampled at every step, without delay, and friction that never sticks.
pub fn loop_is_linear(
    system: &ClosedLoop,
    sensor: &dyn crate::sensing::Sensor,
    opts: &RunOptions,
) -> bool {
    sensor.kind() == crate::sensing::SensorKind::Ideal
        && sensor.sample_rate_hz().is_none_or(|r| r <= 0.0)
        && opts.delay_s == 0.0
        && matches!(
            system.actuator.friction,
            crate::actuator::FrictionModel::SaturatedViscous { .. }
        )
        && system.compensation == FrictionCompensation::None
}
