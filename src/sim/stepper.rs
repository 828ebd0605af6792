//! The fixed-step run of a [`ClosedLoop`]: each step samples the sensor, delivers the
//! measurements that are due, records the state, and advances the loop in sub-steps, each an
//! exact zero-order-hold step of the linear model between the actuator's two friction steps
//! ([`Actuator::begin_friction_step`], [`Actuator::end_friction_step`]). The method is in the
//! module doc of [`super`].

use std::collections::VecDeque;

use nalgebra::{DMatrix, DVector};

use super::compensator::Compensator;
use super::effects::{EncoderState, MembraneCheck, PropellerKick};
use super::{
    ClosedLoop, Record, SensorStats, IN_CUR, IN_RATE_ERR, IN_REF, IN_REF_RATE, IN_ROOT_ERR, IN_TAU,
    IN_Y,
};
use crate::actuator::{Actuator, FrictionModel, FrictionState, RootMotion};
use crate::control::discrete::{DiscreteFilter, Reading};
use crate::control::law::{LinearLaw, V_REF};
use crate::control::Reference;
use crate::sensing::{BladeSnapshot, Measurement, Sensor};

/// A twist beyond this (rad) is no blade the linear model describes: the run has diverged.
const DIVERGED_RAD: f64 = 100.0;

/// One run's time histories and its sensor's counters.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The time histories (up to the divergence, if the run diverged).
    pub record: Record,
    /// Samples taken, invalid samples.
    pub stats: SensorStats,
    /// Share of the recorded instants at which the root was stuck (0 to 1).
    pub stick_fraction: f64,
    /// When the twist passed 100 rad or became non-finite (s): the loop is unstable. A diverged
    /// run is a result, not an error: its record up to then is kept, and reports say it
    /// diverged instead of giving a damping figure.
    pub diverged_at_s: Option<f64>,
    /// The membrane's slack check over the recorded instants.
    pub membrane: MembraneCheck,
}

use crate::control::discrete::zoh as discretise;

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

/// [`run`] with the ideal sensor sampling at every step, from rest and without a progress
/// callback: the run most tests, benches and studies of the loop itself make.
pub fn run_ideal(system: &ClosedLoop, reference: &Reference, opts: &RunOptions) -> RunOutput {
    run(
        system,
        reference,
        &mut crate::sensing::IdealSensor::default(),
        opts,
        None,
        &mut |_| {},
    )
}

/// Run the closed loop from `x0` (None: at rest) following `reference`, sensing with `sensor`.
/// `progress` is called with the completed fraction now and then. A run that diverges stops
/// there and says when ([`RunOutput::diverged_at_s`]).
pub fn run(
    system: &ClosedLoop,
    reference: &Reference,
    sensor: &mut dyn Sensor,
    opts: &RunOptions,
    x0: Option<&DVector<f64>>,
    progress: &mut dyn FnMut(f64),
) -> RunOutput {
    let started = std::time::Instant::now();
    let mut stepper = Stepper::new(system, reference, opts, x0);
    let h = opts.step_s;
    let steps = (opts.duration_s / h).round() as usize;
    let sample_every = match sensor.sample_rate_hz() {
        Some(rate) if rate > 0.0 => ((1.0 / rate) / h).round().max(1.0) as usize,
        _ => 1,
    };
    let report_every = (steps / 100).max(1);
    let mut diverged_at_s = None;
    for step in 0..=steps {
        let t = step as f64 * h;
        if step % sample_every == 0 {
            stepper.sample(sensor, t);
        }
        stepper.deliver_due(t);
        stepper.record(t);
        if step == steps {
            break;
        }
        for sub in 0..stepper.substeps {
            let ts = t + sub as f64 * stepper.hs;
            if sub > 0 {
                stepper.deliver_due(ts);
            }
            stepper.substep(ts);
        }
        if stepper.diverged() {
            diverged_at_s = Some(t + h);
            break;
        }
        if step % report_every == 0 {
            progress(step as f64 / steps as f64);
        }
    }
    progress(1.0);
    let mut record = stepper.rec;
    record.wall_s = started.elapsed().as_secs_f64();
    RunOutput {
        stick_fraction: stepper.stuck as f64 / record.t_s.len().max(1) as f64,
        record,
        stats: stepper.stats,
        diverged_at_s,
        membrane: stepper.membrane,
    }
}

/// The blade's torque on the root rung (N m): stiffness and damping to rung 2, the first row of
/// the ladder's tridiagonal K and C.
#[derive(Debug, Clone, Copy)]
struct BladeLoad {
    k: [f64; 2],
    c: [f64; 2],
}

/// A run's fixed parts (the loop, its discretisations, the sub-step) and its running state (the
/// loop's state, the friction's and the compensation's, the measurements in flight, the record).
struct Stepper<'a> {
    system: &'a ClosedLoop,
    act: &'a Actuator,
    reference: &'a Reference,
    law: LinearLaw,
    inner_gain: Option<f64>,
    delay_s: f64,
    /// Rungs.
    n: usize,
    substeps: usize,
    /// The sub-step (s).
    hs: f64,
    coarse: Discrete,
    fine: Discrete,
    /// A delay that is not a whole number of sub-steps delivers each measurement at the same
    /// point inside a sub-step: the two parts' exact discretisations (before, after).
    partial: Option<(Discrete, Discrete)>,
    /// The saturated viscous law's kinetic limit (N m); None for the laws that never saturate.
    saturation_limit: Option<f64>,
    blade_load: BladeLoad,
    x: DVector<f64>,
    tmp: DVector<f64>,
    w: DVector<f64>,
    friction: FrictionState,
    comp: Compensator,
    /// Measurements taken and not yet delivered: (when due, the measurement).
    pending: VecDeque<(f64, Measurement)>,
    /// The measurement the law sees, held until the next valid one arrives; for a frame law, the
    /// command it set at the last frame.
    y_hold: f64,
    /// The last valid measurement (for the record).
    y_seen: f64,
    /// A frame law's filter.
    frame: Option<DiscreteFilter<'a>>,
    stats: SensorStats,
    rec: Record,
    /// Recorded instants at which the root was stuck.
    stuck: usize,
    /// The truth plant's encoder readings, if it has one.
    encoder: Option<EncoderState>,
    /// The exact propeller moment's kick, if the truth plant has it.
    kick: Option<PropellerKick>,
    /// Each element's slack limit (rad/m) and the check so far.
    slack_limits: Vec<f64>,
    membrane: MembraneCheck,
}

impl<'a> Stepper<'a> {
    fn new(
        system: &'a ClosedLoop,
        reference: &'a Reference,
        opts: &RunOptions,
        x0: Option<&DVector<f64>>,
    ) -> Self {
        let n = system.rungs();
        let h = opts.step_s;
        let act = &system.actuator;
        let comp = Compensator::new(system.compensation, act);
        let substep_limit = [
            act.max_substep_s(system.root_inertia_kg_m2()),
            comp.max_substep_s(),
        ]
        .into_iter()
        .flatten()
        .reduce(f64::min);
        let substeps = substep_limit.map_or(1, |dt| (h / dt).ceil().max(1.0) as usize);
        let hs = h / substeps as f64;
        // Two exact discretisations: with the viscous friction (friction below its limit, or
        // LuGre, whose viscous term is linear too) and without it (friction saturated: a
        // constant torque).
        let saturation_limit = match act.friction {
            FrictionModel::SaturatedViscous { limit_nm } => Some(limit_nm),
            FrictionModel::StaticMap(_) | FrictionModel::LuGre(_) => None,
        };
        let coarse = Discrete::new(system, hs, saturation_limit.is_some());
        let fine = Discrete::new(system, hs / FINE as f64, saturation_limit.is_some());
        let delay_s = effective_delay_s(system, opts.delay_s);
        let partial = delivery_offset_s(delay_s, hs).map(|before| {
            (
                Discrete::new(system, before, saturation_limit.is_some()),
                Discrete::new(system, hs - before, saturation_limit.is_some()),
            )
        });
        let (k, c) = (system.ladder.stiffness(), system.ladder.damping());
        let x = x0
            .cloned()
            .unwrap_or_else(|| DVector::zeros(system.states()));
        let effects = &system.effects;
        Self {
            system,
            act,
            reference,
            law: system.law.linear(),
            inner_gain: system.law.inner_gain(),
            delay_s,
            n,
            substeps,
            hs,
            coarse,
            fine,
            partial,
            saturation_limit,
            blade_load: BladeLoad {
                k: [k.diag[0], k.off[0]],
                c: [c.diag[0], c.off[0]],
            },
            tmp: DVector::zeros(x.len()),
            w: DVector::zeros(system.inputs()),
            friction: act.initial_friction(x[n]),
            comp,
            pending: VecDeque::new(),
            // The held measurement starts at the true value of the initial state; a frame law's
            // command at zero.
            y_hold: if system.law.frame().is_some() {
                0.0
            } else {
                x[system.station_index] - x[0]
            },
            y_seen: x[system.station_index] - x[0],
            frame: system
                .law
                .frame()
                .map(|law| DiscreteFilter::new(law, reference)),
            stats: SensorStats::default(),
            rec: Record::default(),
            stuck: 0,
            encoder: effects.encoder.map(|e| EncoderState::new(e, x[0], x[n])),
            kick: PropellerKick::of(system),
            slack_limits: system.ladder.slack_twist_rate_rad_per_m(effects.modulus_pa),
            membrane: MembraneCheck::default(),
            x,
        }
    }

    /// The blade's torque on the root rung at state `x` (N m).
    fn blade_load_nm(&self, x: &DVector<f64>) -> f64 {
        let (n, BladeLoad { k, c }) = (self.n, self.blade_load);
        k[0] * x[0] + k[1] * x[1] + c[0] * x[n] + c[1] * x[n + 1]
    }

    /// The law's command current at `t` for the held measurement `y`, and the root error the
    /// compensation works on (a position design's theta_cmd - theta_1; theta_ref - theta_1 for
    /// any other law).
    fn command(&self, x: &DVector<f64>, t: f64, y: f64) -> (f64, f64) {
        let n = self.n;
        self.command_reading(x, t, y, (x[0], x[n]))
    }

    /// What the inner loop reads of the root: the encoder's angle and rate, or the exact ones.
    fn root_reading(&self) -> (f64, f64) {
        match &self.encoder {
            Some(e) => (e.angle_rad, e.rate_rad_s),
            None => (self.x[0], self.x[self.n]),
        }
    }

    /// [`Stepper::command`] with the root read as `root` (angle, rate).
    fn command_reading(&self, x: &DVector<f64>, t: f64, y: f64, root: (f64, f64)) -> (f64, f64) {
        let n = self.n;
        let v = [
            self.reference.theta_ref(t),
            self.reference.theta_ref_rate(t),
            y,
            root.0,
            root.1,
        ];
        let i = self.law.command(&x.as_slice()[2 * n..], &v);
        let error = self.inner_gain.map_or(v[V_REF] - x[0], |ki| i / ki);
        (i, error)
    }

    /// Take the sensor's measurement of the blade at `t`; it is delivered `delay_s` later.
    fn sample(&mut self, sensor: &mut dyn Sensor, t: f64) {
        let (x, n) = (&self.x, self.n);
        let snapshot = BladeSnapshot {
            rung_angle_rad: &x.as_slice()[..n],
            rung_rate_rad_s: &x.as_slice()[n..2 * n],
            rung_span_m: &self.system.ladder.rung_span_m,
            station_index: self.system.station_index,
            extra_station_indices: &self.system.extra_station_indices,
        };
        let m = sensor.measure(t, &snapshot);
        self.stats.samples += 1;
        self.pending.push_back((t + self.delay_s, m));
    }

    /// Deliver the measurements due by `t`: a valid one replaces the held value, an invalid one
    /// is counted and the last valid value held. A frame law's filter takes each, valid or not,
    /// and the held value is the command it sets.
    fn deliver_due(&mut self, t: f64) {
        while self
            .pending
            .front()
            .is_some_and(|(due, _)| *due <= t + 1e-9)
        {
            let Some((due, m)) = self.pending.pop_front() else {
                break;
            };
            let valid = m.differential_twist_rad.filter(|v| v.is_finite());
            match valid {
                Some(v) => self.y_seen = v,
                None => self.stats.invalid += 1,
            }
            match self.frame.as_mut() {
                Some(filter) => {
                    let reading = |y: Option<f64>, sigma_rad: Option<f64>| match y {
                        Some(y_rad) if y_rad.is_finite() => Reading::Measured { y_rad, sigma_rad },
                        _ => Reading::Lost,
                    };
                    let mut frames = vec![reading(valid, m.sigma_rad)];
                    frames.extend(m.extra.iter().map(|s| reading(s.twist_rad, s.sigma_rad)));
                    let update = filter.update(&frames, due);
                    self.stats.frames_gated += (update.gated > 0) as usize;
                    self.y_hold = update.u_rad;
                }
                None => {
                    if let Some(v) = valid {
                        self.y_hold = v;
                    }
                }
            }
        }
    }

    /// Record the state at `t` with the current, voltage, power and torques it implies.
    fn record(&mut self, t: f64) {
        let (x, n, act) = (&self.x, self.n, self.act);
        let v = x[n];
        let read = self.root_reading();
        let current = act.limit_current(
            self.command_reading(x, t, self.y_hold, read).0 + self.comp.current_a(act, t, read.1),
            v,
        );
        let dx = self.system.ladder.element_length_m;
        self.membrane
            .observe(&x.as_slice()[..n], dx, &self.slack_limits, t);
        if self
            .rec
            .rung_twist_t_s
            .last()
            .is_none_or(|last| t - last >= 1.0 - 1e-9)
        {
            self.rec.rung_twist_t_s.push(t);
            let twist = (1..n).map(|i| (x[i] - x[0]) as f32).collect();
            self.rec.rung_twist_rad.push(twist);
        }
        self.stuck += act.is_stuck(v, &self.friction) as usize;
        let friction = act.friction_torque_nm(v, &self.friction);
        let motor = act.root_torque_per_amp() * current;
        let accel = (motor - friction - self.blade_load_nm(x)) / self.system.root_inertia_kg_m2();
        let voltage = act.voltage_v(current, v);
        let station = self.system.station_index;
        let rec = &mut self.rec;
        rec.t_s.push(t);
        rec.theta_ref_rad.push(self.reference.theta_ref(t));
        rec.theta_1_rad.push(x[0]);
        rec.theta_station_rad.push(x[station]);
        rec.theta_tip_rad.push(x[n - 1]);
        rec.differential_twist_true_rad.push(x[station] - x[0]);
        rec.differential_twist_measured_rad.push(self.y_seen);
        rec.current_a.push(current);
        rec.voltage_v.push(voltage);
        rec.power_w.push(voltage * current);
        rec.friction_nm.push(friction);
        rec.root_torque_nm
            .push(motor - friction - act.reflected_inertia_kg_m2 * accel);
    }

    /// One sub-step from `ts`: the drive's current, the actuator's friction step before, the
    /// exact linear step, the friction step after, and the compensation's update.
    fn substep(&mut self, ts: f64) {
        let (n, act) = (self.n, self.act);
        if let Some(kick) = &self.kick {
            kick.apply(&mut self.x, 0.5 * self.hs);
        }
        let v = self.x[n];
        // The compensation's current and the drive's clipping, held over the sub-step; the law
        // and the compensation read the root as the encoder does, the linear model exactly.
        let read = self.root_reading();
        let (linear, exact_error) = self.command(&self.x, ts, self.y_hold);
        let (commanded, error) = match self.encoder {
            Some(_) => self.command_reading(&self.x, ts, self.y_hold, read),
            None => (linear, exact_error),
        };
        let wanted = commanded + self.comp.current_a(act, ts, read.1);
        let delivered = act.limit_current(wanted, v);
        let load = self.blade_load_nm(&self.x);
        act.begin_friction_step(&mut self.friction, v, delivered, load);
        let mut w = std::mem::replace(&mut self.w, DVector::zeros(0));
        let mut next = std::mem::replace(&mut self.tmp, DVector::zeros(0));
        w[IN_CUR] = delivered - linear;
        if self.encoder.is_some() {
            w[IN_ROOT_ERR] = read.0 - self.x[0];
            w[IN_RATE_ERR] = read.1 - v;
        }
        if self.partial.is_some() && self.due_inside(ts) {
            self.split_step(&mut w, &mut next, ts, v);
        } else {
            self.linear_step(&mut w, &mut next, ts, v);
        }
        let before = RootMotion {
            angle_rad: self.x[0],
            rate_rad_s: v,
        };
        std::mem::swap(&mut self.x, &mut next);
        (self.w, self.tmp) = (w, next);
        let after = RootMotion {
            angle_rad: self.x[0],
            rate_rad_s: self.x[n],
        };
        let motion = act.end_friction_step(&mut self.friction, before, after, self.hs);
        (self.x[0], self.x[n]) = (motion.angle_rad, motion.rate_rad_s);
        if let Some(kick) = &self.kick {
            kick.apply(&mut self.x, 0.5 * self.hs);
        }
        self.comp
            .advance(read.1, error, self.hs, delivered != wanted);
        if let Some(e) = self.encoder.as_mut() {
            e.advance(self.x[0], self.hs);
        }
    }

    /// Whether a measurement falls due strictly inside the sub-step from `ts`.
    fn due_inside(&self, ts: f64) -> bool {
        self.pending
            .front()
            .is_some_and(|(due, _)| *due > ts + 1e-9 && *due < ts + self.hs - 1e-9)
    }

    /// The sub-step from `ts` in two exact parts around the delivery inside it: the held
    /// measurement before, the new one after (the current, its clipping and the friction held
    /// over the whole sub-step as in any other; a saturation switch inside it is located to the
    /// part, not to a sixteenth).
    fn split_step(&mut self, w: &mut DVector<f64>, next: &mut DVector<f64>, ts: f64, v: f64) {
        let Some((first, _)) = &self.partial else {
            return self.linear_step(w, next, ts, v);
        };
        let before_h = first.h;
        let mut mid = DVector::zeros(self.x.len());
        self.exact_step(first, &self.x, &mut mid, w, ts, v);
        self.deliver_due(ts + before_h);
        if let Some((_, second)) = &self.partial {
            self.exact_step(second, &mid, next, w, ts + before_h, v);
        }
    }

    /// The kinetic limit when the saturated viscous friction is saturated at root rate `v`.
    fn saturated(&self, v: f64) -> Option<f64> {
        self.saturation_limit
            .filter(|limit| (self.act.root_viscous_nm_s_per_rad * v).abs() > *limit)
    }

    /// The exact linear step from the loop's state into `next` over the sub-step from `ts` at
    /// root rate `v`; where the friction enters or leaves saturation within it, redone in
    /// [`FINE`] steps, each in its own regime, so the switch is located to a sixteenth.
    fn linear_step(&self, w: &mut DVector<f64>, next: &mut DVector<f64>, ts: f64, v: f64) {
        let n = self.n;
        self.exact_step(&self.coarse, &self.x, next, w, ts, v);
        if self.saturation_limit.is_some() && self.saturated(next[n]) != self.saturated(v) {
            let mut xf = self.x.clone();
            let mut tf = DVector::zeros(xf.len());
            for k in 0..FINE {
                let vk = xf[n];
                let t0 = ts + k as f64 * self.fine.h;
                self.exact_step(&self.fine, &xf, &mut tf, w, t0, vk);
                std::mem::swap(&mut xf, &mut tf);
            }
            next.copy_from(&xf);
        }
    }

    /// `out = Phi x + Gamma w` over `d.h` from `t0` with the reference at mid-step, the held
    /// measurement and the friction's nonlinear part at rate `v` (its kinetic limit and the
    /// saturated discretisation where it is saturated).
    fn exact_step(
        &self,
        d: &Discrete,
        x: &DVector<f64>,
        out: &mut DVector<f64>,
        w: &mut DVector<f64>,
        t0: f64,
        v: f64,
    ) {
        w[IN_REF] = self.reference.theta_ref(t0 + 0.5 * d.h);
        w[IN_REF_RATE] = self.reference.theta_ref_rate(t0 + 0.5 * d.h);
        w[IN_Y] = self.y_hold;
        let (p, g) = match self.saturated(v) {
            Some(limit) => {
                w[IN_TAU] = -limit * v.signum();
                (&d.phi_sat, &d.gamma_sat)
            }
            None => {
                w[IN_TAU] = -self.act.nonlinear_friction_nm(v, &self.friction);
                (&d.phi, &d.gamma)
            }
        };
        p.mul_to(x, out);
        out.gemv(1.0, g, w, 1.0);
    }

    /// Whether the root or the tip has passed [`DIVERGED_RAD`] or become non-finite.
    fn diverged(&self) -> bool {
        !(self.x[0].abs() < DIVERGED_RAD && self.x[self.n - 1].abs() < DIVERGED_RAD)
    }
}

/// When a measurement taken `delay_s` ago reaches the law: at once, or, for a frame law, at the
/// latency it was designed for if it arrived earlier (each frame carries its exposure time, so a
/// frame that comes early waits in a buffer until its slot: the design's latency holds for any
/// pipeline at least as fast). A frame later than its slot is taken when it arrives.
pub fn effective_delay_s(system: &ClosedLoop, delay_s: f64) -> f64 {
    match system.law.frame() {
        Some(law) => delay_s.max(law.delay_s),
        None => delay_s,
    }
}

/// Where inside a sub-step of `hs` a measurement delayed by `delay_s` arrives (s from the
/// sub-step's start): None when the delay is a whole number of sub-steps (to 1e-6 of one), so
/// deliveries fall on sub-step boundaries. Samples are taken at step boundaries, so the offset is
/// the same for every measurement.
fn delivery_offset_s(delay_s: f64, hs: f64) -> Option<f64> {
    if !(delay_s > 0.0 && hs > 0.0) {
        return None;
    }
    let substeps = delay_s / hs;
    let fraction = substeps - substeps.floor();
    (fraction > 1e-6 && fraction < 1.0 - 1e-6).then_some(fraction * hs)
}
