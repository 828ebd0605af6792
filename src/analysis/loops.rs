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

pub use super::export::{
    export_continuous, export_frame_law, export_state_space, ExportKind, ExportedCommandFilter,
    ExportedDiscreteLaw, ExportedHeldCollective, ExportedStateSpace,
};
use crate::control::law::OuterLaw;
use crate::sim::ClosedLoop;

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
