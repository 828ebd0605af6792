//! Loop analysis (thesis Figs. 3.12, 3.13, 3.17, 3.18): frequency responses, crossover, phase and
//! gain margins, a Nyquist encirclement count checked against the closed loop's eigenvalues, and the
//! state-space matrices for export.
//!
//! * Inner loop gain `L_i(s) = k_i G(s)`, `G = theta_1 / I` of blade + actuator (viscous friction).
//! * Outer loop gain, broken at the differential-twist measurement with the inner loop closed:
//!   `L_o(s) = -K_o C(s) P(s)`, `P = y / theta_cmd`. The outer loop feeds `y` back positively
//!   (`theta_cmd = theta_ref + u`), so with the minus sign `L_o` is in the usual negative-feedback
//!   form: the closed loop is `1 / (1 + L_o)` and the critical point is -1.
//!
//! Lightly damped modes make resonances far narrower than any log grid (width ~ zeta omega ~ 1e-6
//! rad/s), so the frequency grid adds, around every open-loop pole `sigma + j omega_p`, points
//! `omega_p + |sigma| tan(phi)` for phi across (-90, 90) deg: each resonance circle is traced.

use nalgebra::{Complex, DMatrix, DVector};
use serde::Serialize;

use crate::control::law::OuterLaw;
use crate::sim::ClosedLoop;
use crate::validate::InvalidValue;

/// Which loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LoopKind {
    /// The inner position loop.
    Inner,
    /// The outer differential-twist loop (inner loop closed).
    Outer,
}

impl crate::validate::Named for LoopKind {
    const NAMES: &'static [(&'static str, Self)] =
        &[("inner", Self::Inner), ("outer", Self::Outer)];
}

/// A single-input single-output transfer function `c^T (sI - A)^-1 b` with a scalar multiplier
/// `k(s)` evaluated on the imaginary axis.
struct Siso<'a> {
    a: DMatrix<Complex<f64>>,
    b: DVector<Complex<f64>>,
    c: DVector<Complex<f64>>,
    gain: Box<dyn Fn(f64) -> Complex<f64> + 'a>,
}

impl Siso<'_> {
    fn at(&self, omega: f64) -> Complex<f64> {
        let n = self.a.nrows();
        let m = DMatrix::<Complex<f64>>::identity(n, n) * Complex::new(0.0, omega) - &self.a;
        let x = m
            .lu()
            .solve(&self.b)
            .unwrap_or_else(|| DVector::from_element(n, Complex::new(f64::NAN, 0.0)));
        self.c.dot(&x) * (self.gain)(omega)
    }
}

fn to_c(m: &DMatrix<f64>) -> DMatrix<Complex<f64>> {
    m.map(|v| Complex::new(v, 0.0))
}

fn to_cv(v: &DVector<f64>) -> DVector<Complex<f64>> {
    v.map(|x| Complex::new(x, 0.0))
}

/// One point of a frequency response.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FreqPoint {
    /// Frequency (rad/s).
    pub omega_rad_s: f64,
    /// Real part of L(j omega).
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl FreqPoint {
    /// |L| in dB.
    pub fn magnitude_db(&self) -> f64 {
        20.0 * self.re.hypot(self.im).log10()
    }
    /// Phase of L (deg, in (-180, 180]).
    pub fn phase_deg(&self) -> f64 {
        self.im.atan2(self.re).to_degrees()
    }
}

/// A gain crossover (|L| = 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Crossover {
    /// Frequency (rad/s).
    pub omega_rad_s: f64,
    /// Phase margin there: the phase distance to the critical point, 180 - |angle L| with the angle
    /// in (-180, 180] (deg). Whether the loop is stable is Nyquist's count, not this number's sign.
    pub phase_margin_deg: f64,
}

/// The loop analysis report.
#[derive(Debug, Clone, Serialize)]
pub struct LoopReport {
    /// Which loop.
    #[serde(rename = "loop")]
    pub kind: LoopKind,
    /// Crossover with the smallest phase margin (rad/s); null if |L| never reaches 1.
    pub crossover_rad_s: Option<f64>,
    /// The smallest phase margin over all crossovers (deg).
    pub phase_margin_deg: Option<f64>,
    /// The smallest gain margin over all phase crossovers (dB); null when infinite.
    pub gain_margin_db: Option<f64>,
    /// Whether the gain margin is infinite (the phase never crosses -180 deg with |L| finite).
    pub gain_margin_infinite: bool,
    /// Every gain crossover.
    pub crossovers: Vec<Crossover>,
    /// Open-loop poles in the right half plane.
    pub open_loop_unstable_poles: usize,
    /// Nyquist: clockwise encirclements of -1 by L(j omega), omega from -inf to inf.
    pub nyquist_encirclements: i64,
    /// Closed-loop right-half-plane poles predicted by Nyquist (open-loop RHP poles + encirclements).
    pub nyquist_unstable_poles: i64,
    /// Closed-loop right-half-plane eigenvalues counted directly.
    pub eigen_unstable_poles: usize,
    /// Closed-loop eigenvalues (rad/s), as [re, im] pairs.
    pub closed_loop_eigenvalues: Vec<[f64; 2]>,
    /// The frequency response on the analysis grid.
    #[serde(skip)]
    pub response: Vec<FreqPoint>,
}

fn count_rhp(eigs: &[Complex<f64>]) -> usize {
    eigs.iter().filter(|z| z.re > 1e-12).count()
}

/// The open-loop state space (A, b, c) and gain of a loop.
fn open_loop<'a>(system: &'a ClosedLoop, kind: LoopKind) -> (Siso<'a>, DMatrix<f64>, DMatrix<f64>) {
    match kind {
        LoopKind::Inner => {
            let plant = system.plant();
            let (a, b) = (plant.a, plant.b_current);
            let mut c = DVector::zeros(a.nrows());
            c[0] = 1.0;
            // A general (non-position) law has no inner position loop: the analysis is of the plant.
            let ki = system.law.inner_gain().unwrap_or(0.0);
            // Closed inner loop: A - b k_i c^T.
            let closed = &a - &b * c.transpose() * ki;
            (
                Siso {
                    a: to_c(&a),
                    b: to_cv(&b),
                    c: to_cv(&c),
                    gain: Box::new(move |_| Complex::new(ki, 0.0)),
                },
                a,
                closed,
            )
        }
        LoopKind::Outer => {
            let mut inner_only = system.clone();
            inner_only.law = system.law.without_outer_loop();
            let model = inner_only.linear_model();
            let (a_full, b_full) = (model.a, model.b);
            // The blade and root states (the inner loop alone has no law states).
            let n = 2 * system.rungs();
            let a = a_full.view((0, 0), (n, n)).into_owned();
            let b: DVector<f64> = b_full.view((0, 0), (n, 1)).column(0).into_owned();
            let c: DVector<f64> = system.differential_output().rows(0, n).into_owned();
            let outer = system.law.outer().cloned().unwrap_or_else(OuterLaw::off);
            (
                Siso {
                    a: to_c(&a),
                    b: to_cv(&b),
                    c: to_cv(&c),
                    gain: Box::new(move |w| -outer.response(w)),
                },
                a,
                system.ideal_closed_loop(),
            )
        }
    }
}

/// The analysis grid: a log grid plus points tracing every lightly damped resonance.
fn grid(open_loop_a: &DMatrix<f64>) -> Vec<f64> {
    // From omega = 0 (the friction's very slow pole sits near 1e-7 rad/s) to well past the actuator.
    let mut w: Vec<f64> = std::iter::once(0.0)
        .chain((0..=4000).map(|i| 10f64.powf(-10.0 + 14.0 * i as f64 / 4000.0)))
        .collect();
    for p in open_loop_a
        .complex_eigenvalues()
        .iter()
        .filter(|z| z.im > 0.0)
    {
        let sigma = p.re.abs().max(1e-12);
        for k in 0..400 {
            let phi = (-89.9 + 179.8 * k as f64 / 399.0).to_radians();
            let x = p.im + sigma * phi.tan();
            if x > 0.0 {
                w.push(x);
            }
        }
    }
    w.sort_by(f64::total_cmp);
    w.dedup();
    w
}

/// Analyse a loop.
pub fn analyze_loop(system: &ClosedLoop, kind: LoopKind) -> LoopReport {
    let (siso, a_open, a_closed) = open_loop(system, kind);
    let omegas = grid(&a_open);
    let response: Vec<FreqPoint> = omegas
        .iter()
        .map(|&w| {
            let l = siso.at(w);
            FreqPoint {
                omega_rad_s: w,
                re: l.re,
                im: l.im,
            }
        })
        .collect();
    // Gain crossovers, refined by bisection on |L| - 1.
    let mag = |w: f64| siso.at(w).norm();
    let mut crossovers = Vec::new();
    let mut phase_crossings = Vec::new();
    for pair in response.windows(2) {
        let (p, q) = (pair[0], pair[1]);
        let (mp, mq) = (p.re.hypot(p.im), q.re.hypot(q.im));
        if (mp - 1.0) * (mq - 1.0) < 0.0 {
            let (mut lo, mut hi) = (p.omega_rad_s, q.omega_rad_s);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if (mag(lo) - 1.0) * (mag(mid) - 1.0) <= 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            let w = 0.5 * (lo + hi);
            let l = siso.at(w);
            // The phase distance from the critical point: 180 - |angle L| (angle in (-180, 180]).
            let pm = 180.0 - l.im.atan2(l.re).to_degrees().abs();
            crossovers.push(Crossover {
                omega_rad_s: w,
                phase_margin_deg: pm,
            });
        }
        // Phase crossover: L crosses the negative real axis.
        if p.im * q.im < 0.0 && (p.re + q.re) < 0.0 {
            let t = p.im / (p.im - q.im);
            let re = p.re + t * (q.re - p.re);
            if re < 0.0 {
                phase_crossings.push(-re);
            }
        }
    }
    let worst = crossovers
        .iter()
        .copied()
        .min_by(|a, b| a.phase_margin_deg.total_cmp(&b.phase_margin_deg));
    let gm = phase_crossings
        .iter()
        .map(|m| -20.0 * m.log10())
        .min_by(f64::total_cmp);
    // Nyquist: winding of 1 + L over omega in [0, inf), doubled by conjugate symmetry.
    let mut winding = 0.0;
    for pair in response.windows(2) {
        let a = Complex::new(1.0 + pair[0].re, pair[0].im);
        let b = Complex::new(1.0 + pair[1].re, pair[1].im);
        winding += (b / a).arg();
    }
    let ccw_turns = (2.0 * winding / (2.0 * std::f64::consts::PI)).round() as i64;
    let open_eigs: Vec<Complex<f64>> = a_open.complex_eigenvalues().iter().copied().collect();
    let closed_eigs: Vec<Complex<f64>> = a_closed.complex_eigenvalues().iter().copied().collect();
    let p = count_rhp(&open_eigs);
    LoopReport {
        kind,
        crossover_rad_s: worst.map(|c| c.omega_rad_s),
        phase_margin_deg: worst.map(|c| c.phase_margin_deg),
        gain_margin_db: gm,
        gain_margin_infinite: gm.is_none(),
        crossovers,
        open_loop_unstable_poles: p,
        nyquist_encirclements: -ccw_turns,
        nyquist_unstable_poles: p as i64 - ccw_turns,
        eigen_unstable_poles: count_rhp(&closed_eigs),
        closed_loop_eigenvalues: closed_eigs.iter().map(|z| [z.re, z.im]).collect(),
        response,
    }
}

impl LoopReport {
    /// A readable summary.
    pub fn to_table(&self) -> String {
        let name = match self.kind {
            LoopKind::Inner => "inner (position) loop, L = k_i theta_1/I",
            LoopKind::Outer => "outer (differential-twist) loop, L = -K_o C(s) y/theta_cmd",
        };
        let mut out = format!("{name}\n");
        match (self.crossover_rad_s, self.phase_margin_deg) {
            (Some(w), Some(pm)) => out.push_str(&format!(
                "crossover {w:.4} rad/s, phase margin {pm:.1} deg (smallest of {} crossovers)\n",
                self.crossovers.len()
            )),
            _ => out.push_str("no gain crossover\n"),
        }
        match self.gain_margin_db {
            Some(gm) => out.push_str(&format!("gain margin {gm:.1} dB\n")),
            None => out.push_str("gain margin infinite\n"),
        }
        out.push_str(&format!(
            "Nyquist: {} open-loop RHP poles, {} clockwise encirclements -> {} closed-loop RHP poles; eigenvalues: {}\n",
            self.open_loop_unstable_poles, self.nyquist_encirclements, self.nyquist_unstable_poles, self.eigen_unstable_poles
        ));
        let mut slow: Vec<&[f64; 2]> = self
            .closed_loop_eigenvalues
            .iter()
            .filter(|e| e[1] > 0.0)
            .collect();
        slow.sort_by(|a, b| a[1].total_cmp(&b[1]));
        out.push_str("lowest closed-loop modes (rad/s, damping %):\n");
        for e in slow.iter().take(5) {
            let n = e[0].hypot(e[1]);
            out.push_str(&format!(
                "  {:>10.6} + {:>9.6} j   zeta {:.5} %\n",
                e[0],
                e[1],
                -100.0 * e[0] / n
            ));
        }
        out
    }
}

/// A named state-space model for export.
#[derive(Debug, Clone, Serialize)]
pub struct ExportedStateSpace {
    /// Which system.
    pub system: String,
    /// Names of the states.
    pub states: Vec<String>,
    /// Names of the inputs.
    pub inputs: Vec<String>,
    /// Names of the outputs.
    pub outputs: Vec<String>,
    /// A, row-major.
    pub a: Vec<Vec<f64>>,
    /// B, row-major.
    pub b: Vec<Vec<f64>>,
    /// C, row-major.
    pub c: Vec<Vec<f64>>,
    /// D, row-major.
    pub d: Vec<Vec<f64>>,
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

/// A frame law's discrete matrices and its sampled loop, for a check with another toolbox:
/// discretise `--loop inner`'s (A, B, C) at `period_s` with the frame chain of `delay_s`, close
/// the loop with `f, g, h, k, gain` and compare the eigenvalues with `closed_loop_eigenvalues_z`.
#[derive(Debug, Clone, Serialize)]
pub struct ExportedDiscreteLaw {
    /// Frame period T (s).
    pub period_s: f64,
    /// Design latency d (s).
    pub delay_s: f64,
    /// Whole frames m of the latency.
    pub delay_frames: usize,
    /// Its remainder delta (s).
    pub delay_remainder_s: f64,
    /// The plant's states (2 (N + 1)).
    pub plant_states: usize,
    /// The stations read per frame, 0-based rungs (the differential twist theta_i - theta_1 of each).
    pub station_indices: Vec<usize>,
    /// Length of each station's frame chain.
    pub chain: usize,
    /// Whether the model's last state is the measurement bias.
    pub has_bias: bool,
    /// The model's transition F, row-major.
    pub f: Vec<Vec<f64>>,
    /// Its input column g.
    pub g: Vec<f64>,
    /// Its measurement rows H, one per station, row-major.
    pub h: Vec<Vec<f64>>,
    /// The regulator's gain k (u = -k . xi_hat).
    pub k: Vec<f64>,
    /// The steady-state Kalman gain M (states x stations), row-major.
    pub gain: Vec<Vec<f64>>,
    /// The sampled loop's transition (plant and chain, then the estimator's prior), row-major.
    pub closed_loop: Vec<Vec<f64>>,
    /// Its eigenvalues z, [re, im].
    pub closed_loop_eigenvalues_z: Vec<[f64; 2]>,
    /// The command roll-off between the held command u and the inner loop,
    /// `theta_cmd = theta_ref + (w / (s + w))^order u`: its `order` and corner `rate_rad_s`
    /// (null: none, `theta_cmd = theta_ref + u`). With one, the model's states are the plant's,
    /// then the filter's `order` states (`f_1' = w (u - f_1)`, `f_i' = w (f_{i-1} - f_i)`, the
    /// plant driven by the last), then the chain and the bias; `plant_states` counts both, `g`
    /// is the command's column and `g_ref` the reference's.
    pub command_filter: Option<ExportedCommandFilter>,
    /// The model's input column for the reference (null without a roll-off: it is `g`).
    pub g_ref: Option<Vec<f64>>,
    /// The loop's margins at the actuator command (`control::discrete::margins`).
    pub command_margins: crate::control::discrete::margins::CommandMargins,
    /// Where the design model is linearised (null: about zero pitch, the ladder's linear
    /// propeller moment). With a held collective, `f`, `g`, `h` are the tangent of the exact
    /// moment `-J Omega^2 sin(theta) cos(theta)` about the model's rest there, the filter predicts
    /// `xi' = f xi + g_ref r + g u + (xi* - f xi* - g_ref p)` with `xi*` the model's exact rest under
    /// the held pitch p (`rest_state_at_collective` at the collective), and `closed_loop` is the
    /// truth's loop linearised about its own rest at the collective.
    pub linearised_about: Option<ExportedHeldCollective>,
}

/// A frame law's held collective, as exported.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExportedHeldCollective {
    /// The held collective (rad).
    pub collective_rad: f64,
    /// The spin the design believes (rad/s).
    pub spin_rate_rad_s: f64,
    /// The model's exact rest state under it (the model's states, as `f`'s).
    pub rest_state_at_collective: Vec<f64>,
}

/// A frame law's command roll-off, as exported.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ExportedCommandFilter {
    /// Lags in cascade.
    pub order: usize,
    /// Each lag's corner (rad/s).
    pub rate_rad_s: f64,
}

/// A frame law's export (None for a continuous law).
pub fn export_frame_law(system: &ClosedLoop) -> Option<ExportedDiscreteLaw> {
    let law = system.law.frame()?;
    let sampled = system.sampled_loop()?;
    let (m, delta) = crate::control::discrete::split_delay(law.delay_s, law.period_s);
    let v = |d: &nalgebra::DVector<f64>| d.iter().copied().collect::<Vec<f64>>();
    Some(ExportedDiscreteLaw {
        period_s: law.period_s,
        delay_s: law.delay_s,
        delay_frames: m,
        delay_remainder_s: delta,
        plant_states: law.plant_states,
        station_indices: std::iter::once(system.station_index)
            .chain(system.extra_station_indices.iter().copied())
            .collect(),
        chain: law.chain,
        has_bias: law.has_bias,
        f: rows(&law.f),
        g: v(&law.g),
        h: rows(&law.h),
        k: v(&law.k),
        gain: rows(&law.gain_steady),
        closed_loop: rows(&sampled.a),
        closed_loop_eigenvalues_z: sampled
            .eigenvalues_z()
            .iter()
            .map(|z| [z.re, z.im])
            .collect(),
        command_filter: law.command_filter.map(|c| ExportedCommandFilter {
            order: c.order,
            rate_rad_s: c.rate_rad_s,
        }),
        g_ref: law.g_ref.as_ref().map(v),
        command_margins: sampled.command.margins(),
        linearised_about: law
            .operating_point
            .as_ref()
            .map(|op| ExportedHeldCollective {
                collective_rad: op.collective_rad,
                spin_rate_rad_s: op.spin_rate_rad_s,
                rest_state_at_collective: v(&law.held_state(op.collective_rad)),
            }),
    })
}

/// Which matrices to export.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportKind {
    /// Blade + actuator: input motor current.
    Plant,
    /// Inner loop closed: input theta_cmd.
    Inner,
    /// Both loops closed, ideal continuous sensor: input theta_ref.
    Outer,
    /// A frame law's discrete matrices and sampled loop ([`export_frame_law`]).
    Frame,
}

impl crate::validate::Named for ExportKind {
    const NAMES: &'static [(&'static str, Self)] = &[
        ("plant", Self::Plant),
        ("inner", Self::Inner),
        ("outer", Self::Outer),
        ("frame", Self::Frame),
    ];
}

/// [`export_state_space`] where the system has those matrices: `Frame` is
/// [`export_frame_law`]'s, and a frame law's loop is sampled at the camera's frames, so it has no
/// continuous outer-loop matrix. The error names `loop`, the value and what is allowed.
pub fn export_continuous(
    system: &ClosedLoop,
    kind: ExportKind,
) -> Result<ExportedStateSpace, InvalidValue> {
    use crate::validate::Named as _;
    let refuse = |allowed: &str| Err(InvalidValue::new("loop", kind.word(), allowed));
    match kind {
        ExportKind::Frame => refuse(
            "plant, inner or outer for (A, B, C, D): a frame law's discrete matrices and sampled loop are --loop frame's JSON",
        ),
        ExportKind::Outer if system.law.frame().is_some() => refuse(
            "plant or inner for controller.kind = \"frame-lqg\": it is sampled at the camera's frames and its loop has no continuous matrix (--loop frame exports it)",
        ),
        _ => Ok(export_state_space(system, kind)),
    }
}

/// Export a system's matrices with named states, inputs and outputs. Outputs are theta_1,
/// theta_station, thetadot_1, theta_tip and the differential twist.
pub fn export_state_space(system: &ClosedLoop, kind: ExportKind) -> ExportedStateSpace {
    let n = system.rungs();
    let mut states: Vec<String> = (1..=n).map(|i| format!("theta_{i}_rad")).collect();
    states.extend((1..=n).map(|i| format!("theta_{i}_dot_rad_s")));
    let outputs = [
        "theta_1_rad",
        "theta_station_rad",
        "theta_1_dot_rad_s",
        "theta_tip_rad",
        "differential_twist_rad",
    ];
    let out_matrix = |m: usize| {
        let mut c = DMatrix::zeros(5, m);
        c[(0, 0)] = 1.0;
        c[(1, system.station_index)] = 1.0;
        c[(2, n)] = 1.0;
        c[(3, n - 1)] = 1.0;
        c[(4, system.station_index)] = 1.0;
        c[(4, 0)] = -1.0;
        c
    };
    let (name, a, b, input) = match kind {
        ExportKind::Plant => {
            let plant = system.plant();
            let (a, b) = (plant.a, plant.b_current);
            (
                "plant (blade + actuator)",
                a,
                DMatrix::from_column_slice(2 * n, 1, b.as_slice()),
                "current_a",
            )
        }
        ExportKind::Inner => {
            let mut inner_only = system.clone();
            inner_only.law = system.law.without_outer_loop();
            let model = inner_only.linear_model();
            let (a, b) = (model.a, model.b);
            (
                "inner loop closed",
                a.view((0, 0), (2 * n, 2 * n)).into_owned(),
                b.view((0, 0), (2 * n, 1)).into_owned(),
                "theta_cmd_rad",
            )
        }
        ExportKind::Outer | ExportKind::Frame => {
            states.extend((0..system.law.linear().states()).map(|k| format!("law_state_{k}")));
            let b = system.linear_model().b;
            (
                "both loops closed (ideal sensor)",
                system.ideal_closed_loop(),
                b.columns(0, 1).into_owned(),
                "theta_ref_rad",
            )
        }
    };
    let c = out_matrix(a.nrows());
    ExportedStateSpace {
        system: name.to_string(),
        states,
        inputs: vec![input.to_string()],
        outputs: outputs.iter().map(|s| s.to_string()).collect(),
        a: rows(&a),
        b: rows(&b),
        c: rows(&c),
        d: vec![vec![0.0]; 5],
    }
}

/// Poles and zeros of the blade plant theta_1 / M_root (Eqs. 2.13-2.16, no actuator): the poles are
/// the free blade's eigenvalues, the zeros the root-clamped blade's (thesis Fig. 3.12).
pub fn blade_poles_and_zeros(system: &ClosedLoop) -> PolesAndZeros {
    let ladder = &system.ladder;
    let n = ladder.rungs();
    let Ok(ss) = ladder.state_space(n) else {
        return PolesAndZeros::default();
    };
    let poles = ss.a.complex_eigenvalues().iter().copied().collect();
    // Clamped: delete rung 1 (rows/columns 0 and n of A).
    let full = ss.a;
    let keep: Vec<usize> = (0..2 * n).filter(|&i| i != 0 && i != n).collect();
    let reduced = DMatrix::from_fn(keep.len(), keep.len(), |i, j| full[(keep[i], keep[j])]);
    let zeros = reduced.complex_eigenvalues().iter().copied().collect();
    PolesAndZeros { poles, zeros }
}

/// The poles and zeros of a transfer function (rad/s).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PolesAndZeros {
    /// Poles.
    pub poles: Vec<Complex<f64>>,
    /// Zeros.
    pub zeros: Vec<Complex<f64>>,
}
