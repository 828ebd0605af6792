//! The closed-loop simulation: blade, actuator, friction, inner and outer loops, and a sensor, with a
//! fixed step (thesis Figs. 3.11 and 3.16).
//!
//! # How it integrates
//!
//! Everything linear is in one continuous state space `xdot = A x + B w` with state
//! `x = [theta (N+1), thetadot (N+1), q]` (q the lag compensator's state) and inputs
//! `w = [theta_ref, y, tau_nl]`: the reference, the held sensor measurement and the friction's
//! nonlinear part. The root rung carries the reflected armature inertia and the viscous friction
//! `N^2 B_m`; the inner loop's current `k_i (theta_cmd - theta_1)` becomes a stiffness and an input.
//! Each step applies the exact zero-order-hold discretisation `x+ = Phi x + Gamma w`
//! (`Phi = e^{A h}`, from the matrix exponential of the augmented `[[A, B], [0, 0]] h`), so the stiff
//! actuator pole (20 ms) and the slow blade modes are both exact. The reference is held at its
//! mid-step value (second order in h). The saturated friction switches between two exact
//! discretisations: with the viscous term while `|N^2 B_m thetadot_1|` is below the kinetic limit,
//! and without it, plus the constant limit torque, while it is above; the friction is continuous in
//! the velocity, so the switch cannot chatter. LuGre's bristle force is held over sub-steps short
//! enough to resolve the bristle spring. The viscous friction is never explicit.
//!
//! A sensor is sampled at its own rate ([`Sensor::sample_rate_hz`]; every step when it has none),
//! its measurement delayed by [`RunOptions::delay_s`] and held; an invalid measurement holds the
//! last valid one and is counted.

pub mod compensator;
pub mod damping;
pub mod identify;
pub mod record;
pub mod summary;

use std::collections::VecDeque;

use nalgebra::{Complex, DMatrix, DVector};
use serde::Serialize;

use crate::actuator::{Actuator, FrictionModel, FrictionState};
use crate::blade::LadderModel;
use crate::control::law::{RootLaw, V_REF, V_REF_RATE, V_ROOT, V_ROOT_RATE, V_Y};
use crate::control::{FrictionCompensation, Reference};
use crate::sensing::{BladeSnapshot, Sensor, SensorKind};
use compensator::Compensator;
pub use record::{Record, SimulationRecords};
pub use summary::{summarise, RunSummary};

/// Why a simulation cannot run.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The closed loop has no lightly damped oscillatory mode to excite in a free-decay run.
    #[error("the closed loop has no oscillatory mode to excite")]
    NoOscillatoryMode,
    /// The state became non-finite (an unstable loop).
    #[error("the simulation diverged at t = {t_s} s (unstable loop)")]
    Diverged {
        /// When.
        t_s: f64,
    },
}

/// Index of each input in `w`.
const IN_REF: usize = 0;
const IN_Y: usize = 1;
const IN_TAU: usize = 2;
const IN_CUR: usize = 3;
const IN_REF_RATE: usize = 4;
/// Inputs of the linear model.
const INPUTS: usize = 5;
/// A twist beyond this (rad) is no blade the linear model describes: the run has diverged.
const DIVERGED_RAD: f64 = 100.0;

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
    /// Friction compensation in the inner loop.
    pub compensation: FrictionCompensation,
}

/// Counters of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SensorStats {
    /// Measurements requested.
    pub samples: usize,
    /// Measurements that came back invalid (the last valid value was held).
    pub invalid: usize,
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

    fn linear_model_with(&self, root_viscous: bool) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = self.rungs();
        let (ap, bp) = self.plant_with(root_viscous);
        let law = self.law.linear();
        let nc = law.states();
        let m = 2 * n + nc;
        let mut a = DMatrix::zeros(m, m);
        a.view_mut((0, 0), (2 * n, 2 * n)).copy_from(&ap);
        let mut b = DMatrix::zeros(m, INPUTS);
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
        }
        b[(n, IN_TAU)] = 1.0 / self.root_inertia_kg_m2();
        (a, b)
    }

    /// Row vector picking the differential twist theta_station - theta_1 from x.
    pub fn differential_output(&self) -> DVector<f64> {
        let mut c = DVector::zeros(self.states());
        c[self.station_index] += 1.0;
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

    /// Eigenvalues of the ideal closed loop (rad/s), sorted by imaginary part.
    pub fn closed_loop_eigenvalues(&self) -> Vec<Complex<f64>> {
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

/// One run's time histories and its sensor's counters.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The time histories (up to the divergence, if the run diverged).
    pub record: Record,
    /// Samples taken, invalid samples.
    pub stats: SensorStats,
    /// Share of the recorded instants at which the root was stuck (0 to 1).
    pub stick_fraction: f64,
    /// When the twist passed 100 rad or became non-finite (s): the loop is unstable.
    pub diverged_at_s: Option<f64>,
}

/// Exact zero-order-hold discretisation of `xdot = A x + B w` over `h`: `x+ = Phi x + Gamma w`.
fn discretise(a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut aug = DMatrix::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * h));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * h));
    let e = aug.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

/// Sub-steps of a step in which the friction enters or leaves saturation.
const FINE: usize = 16;

/// The exact discretisations for one step length: with the viscous friction, and without it.
struct Discrete {
    h: f64,
    phi: DMatrix<f64>,
    gamma: DMatrix<f64>,
    phi_sat: DMatrix<f64>,
    gamma_sat: DMatrix<f64>,
}

impl Discrete {
    fn new(system: &ClosedLoop, h: f64, with_saturated: bool) -> Self {
        let (a, b) = system.linear_model_with(true);
        let (phi, gamma) = discretise(&a, &b, h);
        let (phi_sat, gamma_sat) = if with_saturated {
            let (a, b) = system.linear_model_with(false);
            discretise(&a, &b, h)
        } else {
            (phi.clone(), gamma.clone())
        };
        Self {
            h,
            phi,
            gamma,
            phi_sat,
            gamma_sat,
        }
    }
}

/// Options of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    /// Simulated time (s).
    pub duration_s: f64,
    /// Integration step (s).
    pub step_s: f64,
    /// Measurement delay (s), whatever the sensor.
    pub delay_s: f64,
}

/// Run the closed loop from `x0` (None: at rest) following `reference`, sensing with `sensor`.
/// `progress` is called with the completed fraction now and then.
pub fn run(
    system: &ClosedLoop,
    reference: &Reference,
    sensor: &mut dyn Sensor,
    opts: &RunOptions,
    x0: Option<&DVector<f64>>,
    progress: &mut dyn FnMut(f64),
) -> Result<RunOutput, SimError> {
    let started = std::time::Instant::now();
    let n = system.rungs();
    let h = opts.step_s;
    let mut comp = Compensator::new(system.compensation, &system.actuator);
    let substep_limit = [
        system.actuator.max_substep_s(system.root_inertia_kg_m2()),
        comp.max_substep_s(),
    ]
    .into_iter()
    .flatten()
    .reduce(f64::min);
    let substeps = substep_limit.map_or(1, |dt| (h / dt).ceil().max(1.0) as usize);
    let hs = h / substeps as f64;
    // Two exact discretisations: with the viscous friction (friction below its limit, or LuGre,
    // whose viscous term is linear too) and without it (friction saturated: a constant torque).
    let saturation_limit = match system.actuator.friction {
        FrictionModel::SaturatedViscous { limit_nm } => Some(limit_nm),
        FrictionModel::StaticMap(_) | FrictionModel::LuGre(_) => None,
    };
    let static_map = match system.actuator.friction {
        FrictionModel::StaticMap(p) => Some(p),
        _ => None,
    };
    let coarse = Discrete::new(system, hs, saturation_limit.is_some());
    let fine = Discrete::new(system, hs / FINE as f64, saturation_limit.is_some());
    let root_viscous = system.actuator.root_viscous_nm_s_per_rad;
    let law = system.law.linear();
    let inner_gain = system.law.inner_gain();
    let mut x = x0
        .cloned()
        .unwrap_or_else(|| DVector::zeros(system.states()));
    let steps = (opts.duration_s / h).round() as usize;
    let sample_every = match sensor.sample_rate_hz() {
        Some(rate) if rate > 0.0 => ((1.0 / rate) / h).round().max(1.0) as usize,
        _ => 1,
    };
    let ladder = &system.ladder;
    let k = ladder.stiffness();
    let c = ladder.damping();
    // The blade's torque on the root rung (stiffness and damping to rung 2).
    let blade_load = |x: &DVector<f64>| {
        k.diag[0] * x[0] + k.off[0] * x[1] + c.diag[0] * x[n] + c.off[0] * x[n + 1]
    };
    let act = &system.actuator;
    // The law's command and the root error the compensation works on (a position design's
    // theta_cmd - theta_1; theta_ref - theta_1 for any other law).
    let command = |x: &DVector<f64>, t: f64, y: f64| {
        let v = [
            reference.theta_ref(t),
            reference.theta_ref_rate(t),
            y,
            x[0],
            x[n],
        ];
        let i = law.command(&x.as_slice()[2 * n..], &v);
        let error = inner_gain.map_or(v[V_REF] - x[0], |ki| i / ki);
        (i, error)
    };
    let mut fstate = FrictionState::default();
    if let Some(p) = static_map {
        // A root at rest starts stuck.
        fstate.stuck = x[n].abs() < p.stick_velocity_rad_s;
    }
    let mut pending: VecDeque<(f64, Option<f64>)> = VecDeque::new();
    let mut stats = SensorStats::default();
    let mut rec = Record::default();
    // The held measurement starts at the true value of the initial state.
    let mut y_hold = x[system.station_index] - x[0];
    let mut w = DVector::zeros(INPUTS);
    let mut stuck = 0usize;
    let mut diverged_at_s = None;
    let mut tmp = DVector::zeros(x.len());
    let report_every = (steps / 100).max(1);
    for step in 0..=steps {
        let t = step as f64 * h;
        if step % sample_every == 0 {
            let snapshot = BladeSnapshot {
                rung_angle_rad: &x.as_slice()[..n],
                rung_rate_rad_s: &x.as_slice()[n..2 * n],
                rung_span_m: &ladder.rung_span_m,
                station_index: system.station_index,
            };
            let m = sensor.measure(t, &snapshot);
            stats.samples += 1;
            pending.push_back((t + opts.delay_s, m.differential_twist_rad));
        }
        while pending.front().is_some_and(|(due, _)| *due <= t + 1e-9) {
            if let Some((_, value)) = pending.pop_front() {
                match value {
                    Some(v) if v.is_finite() => y_hold = v,
                    _ => stats.invalid += 1,
                }
            }
        }
        // Record the state at t.
        let theta_ref = reference.theta_ref(t);
        let v = x[n];
        let current = act.limit_current(command(&x, t, y_hold).0 + comp.current_a(act, t, v), v);
        stuck += act.is_stuck(v, &fstate) as usize;
        let friction = act.friction_torque_nm(v, &fstate);
        let motor = act.root_torque_per_amp() * current;
        let accel = (motor - friction - blade_load(&x)) / system.root_inertia_kg_m2();
        let voltage = act.voltage_v(current, v);
        rec.t_s.push(t);
        rec.theta_ref_rad.push(theta_ref);
        rec.theta_1_rad.push(x[0]);
        rec.theta_station_rad.push(x[system.station_index]);
        rec.theta_tip_rad.push(x[n - 1]);
        rec.differential_twist_true_rad
            .push(x[system.station_index] - x[0]);
        rec.differential_twist_measured_rad.push(y_hold);
        rec.current_a.push(current);
        rec.voltage_v.push(voltage);
        rec.power_w.push(voltage * current);
        rec.friction_nm.push(friction);
        rec.root_torque_nm
            .push(motor - friction - act.reflected_inertia_kg_m2 * accel);
        if step == steps {
            break;
        }
        for sub in 0..substeps {
            let ts = t + sub as f64 * hs;
            let v = x[n];
            // The compensation's current and the drive's clipping, held over the sub-step.
            let (linear, error) = command(&x, ts, y_hold);
            let wanted = linear + comp.current_a(act, ts, v);
            let delivered = act.limit_current(wanted, v);
            w[IN_CUR] = delivered - linear;
            if let Some(p) = static_map {
                // The torque on the root but friction's: the motor's less the blade's reaction.
                let applied = act.root_torque_per_amp() * delivered - blade_load(&x);
                let slip = act.stick_slip(&p, v, applied);
                fstate.stuck = slip.stuck;
                fstate.held_nonlinear_nm = slip.nonlinear_nm;
            }
            let regime =
                |v: f64| saturation_limit.filter(|limit| (root_viscous * v).abs() > *limit);
            let start_regime = regime(v);
            let trial = |x: &DVector<f64>,
                         out: &mut DVector<f64>,
                         w: &mut DVector<f64>,
                         d: &Discrete,
                         t0: f64,
                         v: f64| {
                w[IN_REF] = reference.theta_ref(t0 + 0.5 * d.h);
                w[IN_REF_RATE] = reference.theta_ref_rate(t0 + 0.5 * d.h);
                w[IN_Y] = y_hold;
                let (p, g) = match regime(v) {
                    Some(limit) => {
                        w[IN_TAU] = -limit * v.signum();
                        (&d.phi_sat, &d.gamma_sat)
                    }
                    None => {
                        w[IN_TAU] = -act.nonlinear_friction_nm(v, &fstate);
                        (&d.phi, &d.gamma)
                    }
                };
                p.mul_to(x, out);
                out.gemv(1.0, g, w, 1.0);
            };
            trial(&x, &mut tmp, &mut w, &coarse, ts, v);
            if saturation_limit.is_some() && regime(tmp[n]) != start_regime {
                // The friction entered or left saturation during the step: redo it in fine sub-steps,
                // each in its own regime, so the switch is located to h / FINE.
                let mut xf = x.clone();
                let mut tf = DVector::zeros(xf.len());
                for k in 0..FINE {
                    let vk = xf[n];
                    trial(&xf, &mut tf, &mut w, &fine, ts + k as f64 * fine.h, vk);
                    std::mem::swap(&mut xf, &mut tf);
                }
                tmp.copy_from(&xf);
            }
            let root_before = x[0];
            std::mem::swap(&mut x, &mut tmp);
            if static_map.is_some() {
                if fstate.stuck {
                    // Stuck: the root holds its angle (Karnopp), whatever the blade does.
                    x[0] = root_before;
                    x[n] = 0.0;
                } else if x[n] * v < 0.0 {
                    // The root rate crossed zero within the sub-step: the root stops there, and the
                    // next sub-step decides between sticking and breaking away.
                    x[n] = 0.0;
                }
            }
            act.advance_friction(&mut fstate, v, hs);
            comp.advance(v, error, hs, delivered != wanted);
        }
        if !(x[0].abs() < DIVERGED_RAD && x[n - 1].abs() < DIVERGED_RAD) {
            diverged_at_s = Some(t + h);
            break;
        }
        if step % report_every == 0 {
            progress(step as f64 / steps as f64);
        }
    }
    progress(1.0);
    rec.wall_s = started.elapsed().as_secs_f64();
    Ok(RunOutput {
        stick_fraction: stuck as f64 / rec.t_s.len().max(1) as f64,
        record: rec,
        stats,
        diverged_at_s,
    })
}

/// Whether the loop is linear for the given sensor and friction (so eigenvalues describe it): an
/// ideal sensor sampled at every step, without delay, and friction that never sticks.
pub fn loop_is_linear(system: &ClosedLoop, sensor: &dyn Sensor, opts: &RunOptions) -> bool {
    sensor.kind() == SensorKind::Ideal
        && sensor.sample_rate_hz().is_none_or(|r| r <= 0.0)
        && opts.delay_s == 0.0
        && matches!(
            system.actuator.friction,
            FrictionModel::SaturatedViscous { .. }
        )
        && system.compensation == FrictionCompensation::None
}
