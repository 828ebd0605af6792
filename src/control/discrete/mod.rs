//! An outer loop designed in discrete time at the camera's frame rate, for the camera as it is: a
//! latency, lost frames, a sigma per frame, and frames that are valid but wrong.
//!
//! The design model is the inner-loop-closed plant `x' = A x + B theta_cmd`, `y = C x`
//! ([`InnerLoopPlant`]), sampled at the frame period T on the grid of the controller's updates.
//! A frame exposed at `j T` arrives `d = m T + delta` later (`0 <= delta < T`); the controller
//! updates when it arrives, at `t_k = k T + delta`, and holds its command until the next. Between
//! updates the plant moves by the exact zero-order-hold step, and the frame in flight is a chain
//! of scalar states:
//!
//! * `delta > 0`: the frame arriving at `t_{k+1+m}` was exposed at `t_{k+1} - delta`, when
//!   `y = C Phi(T - delta) x_k + C Gamma(T - delta) v_k` (v the held command); `w_1` stores it and
//!   m more states carry it to the update that reads it (a chain of m + 1);
//! * `delta = 0`: `w_1 = C x_k`, carried m - 1 more (a chain of m; none when d = 0: `y_k = C x_k`).
//!
//! Each frame may read several stations (the differential twist at each, the first the plant's
//! own output), each with its chain. With an optional constant bias on each station's
//! measurement (a random walk, so a mount that is slightly off is estimated, not fed back as
//! twist), the model state is `xi = [x, w (every station's chain), b (every station's bias)]`,
//! `xi_{k+1} = F xi_k + g v_k`, `y_k = H xi_k + noise` (one row of H per station). A station
//! where a mode has a node does not see it: a second station where it has none makes every low
//! mode observable (docs/validation.md).
//!
//! * The regulator is the discrete LQR of `sum_k (x' Q x + u^2) T` (Q the blade's energy matrix
//!   times a weight) on the plant's part: the delay chain and the bias carry no cost and take no
//!   gain, so `u_k = -k . (xi_hat_k - xi_ref(t_k))`, `xi_ref` the model's own response to the
//!   reference: for a sine maneuver its steady forced response (the phasor
//!   `(e^{j w T} I - F)^-1 g e^{j w T / 2}`), for a held pitch the equilibrium `xi_eq theta_ref`.
//!   A sine starts from a blade at rest, not on its forced response: the reference state blends
//!   from the equilibrium into the forced response over the first quarter period (a smoothstep),
//!   so the first frames do not kick the root by the forced response's whole rate.
//!   The outer loop is silent when the blade does what the maneuver makes it do, and acts on
//!   what is left: the waves.
//! * The estimator is a time-varying Kalman filter ([`DiscreteFilter`]): a lost frame is a pure
//!   prediction (no update, the covariance grows); a frame is weighted by its own sigma; a frame
//!   whose innovation is beyond `gate_sigmas` of its predicted spread is gated (taken as lost and
//!   counted), except after [`MAX_CONSECUTIVE_GATED`] gated frames in a row, when the next is
//!   taken whatever it says (a filter that has lost the blade must not gate it for ever).
//!
//! Both Riccati equations are solved by the structure-preserving doubling algorithm (Chu, Fan,
//! Lin and Wang 2004), quadratically convergent: `A_{k+1} = A_k W^-1 A_k`,
//! `G_{k+1} = G_k + A_k W^-1 G_k A_k'`, `H_{k+1} = H_k + A_k' H_k W^-1 A_k`, `W = I + G_k H_k`.
//!
//! [`SampledLoop`] is the loop's exact linear model at the update instants (plant, frame chain,
//! estimator with its steady-state gain), whose eigenvalues give each mode's damping.

use nalgebra::{DMatrix, DVector};

mod filter;
mod held;
pub mod margins;
mod rolloff;
mod sampled;

pub use filter::{DiscreteFilter, FilterStats, Reading, Update};
pub use held::{HeldCollective, OperatingPoint};
pub use rolloff::CommandFilter;
pub use sampled::SampledLoop;

use super::plant::InnerLoopPlant;

/// After this many gated frames in a row the next is taken whatever it says.
pub const MAX_CONSECUTIVE_GATED: usize = 3;

/// Why a frame design failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DiscreteError {
    /// The doubling iteration met a singular matrix or did not converge.
    #[error("the frame design's {which} Riccati equation has no stabilising solution: {why}")]
    Riccati {
        /// Which equation (regulator or filter).
        which: &'static str,
        /// What went wrong.
        why: String,
    },
    /// The plant has no static equilibrium under a held command.
    #[error("the inner-loop plant has no static equilibrium (its state matrix is singular)")]
    NoEquilibrium,
    /// A weight or timing out of range.
    #[error("{field} = {value} is not allowed: {allowed}")]
    Input {
        /// The weight's name.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
}

/// The frame design's weights and the camera it is made for (`[controller] frame_*`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscreteWeights {
    /// Weight on the blade's twist energy, per J (per rad^2 of command).
    pub energy_weight_per_j: f64,
    /// A white torque's spectral density on every rung (N^2 m^2 s).
    pub process_noise_nm2_s: f64,
    /// The camera's 1-sigma noise per frame (rad), for frames that report no sigma of their own.
    pub sensor_noise_rad: f64,
    /// The frame period T (s).
    pub period_s: f64,
    /// The latency from exposure to the controller in the design model (s).
    pub delay_s: f64,
    /// The measurement bias's random walk per frame (rad, 1 sigma); 0: no bias state.
    pub bias_walk_rad: f64,
    /// The innovation gate (sigmas of the predicted spread).
    pub gate_sigmas: f64,
    /// The command roll-off between the held command and the inner loop; None: the staircase
    /// goes to the inner loop as it is.
    pub command_filter: Option<CommandFilter>,
    /// Where the model is linearised: None about zero pitch (the ladder's linear propeller
    /// moment), or about a held collective with the exact moment ([`HeldCollective`]).
    pub linearised_at: Option<HeldCollective>,
}

/// A designed frame law: the model on the update grid, the regulator and the steady-state filter.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteLaw {
    /// The frame period T (s).
    pub period_s: f64,
    /// The design latency d (s).
    pub delay_s: f64,
    /// States of the plant's part (2 (N + 1)).
    pub plant_states: usize,
    /// Stations read per frame (the first is the plant's own output).
    pub stations: usize,
    /// Length of each station's frame chain.
    pub chain: usize,
    /// Whether the last `stations` states are the measurements' biases.
    pub has_bias: bool,
    /// The model's transition F.
    pub f: DMatrix<f64>,
    /// Its input column g (per rad of held theta_cmd).
    pub g: DVector<f64>,
    /// Its measurement rows H, one per station.
    pub h: DMatrix<f64>,
    /// The regulator's gain (zero on the chain and the bias).
    pub k: DVector<f64>,
    /// The model's equilibrium per unit of held command.
    pub xi_eq: DVector<f64>,
    /// The process noise per frame.
    pub qd: DMatrix<f64>,
    /// The nominal measurement variance (rad^2).
    pub r_nominal: f64,
    /// The steady-state prior covariance of the filter (the filter's start).
    pub p_steady: DMatrix<f64>,
    /// The steady-state Kalman gain M (states x stations; for the sampled loop).
    pub gain_steady: DMatrix<f64>,
    /// The innovation gate (sigmas).
    pub gate_sigmas: f64,
    /// The command roll-off the model carries (its states after the plant's); None: none.
    pub command_filter: Option<CommandFilter>,
    /// With a roll-off, the model's input column for the reference, which reaches the inner loop
    /// unfiltered (`g` is then the filtered command's); None: the reference and the command
    /// share `g`.
    pub g_ref: Option<DVector<f64>>,
    /// With the model linearised about a held collective, its exact states at rest from zero to
    /// the collective; None: the linear model's `xi_eq` per unit pitch.
    pub operating_point: Option<OperatingPoint>,
}

impl DiscreteLaw {
    /// The model state at rest under a held pitch (rad): `xi_eq * pitch`, or the operating
    /// point's exact rest.
    pub fn held_state(&self, pitch_rad: f64) -> DVector<f64> {
        match &self.operating_point {
            Some(op) => op.state_at(pitch_rad, &self.xi_eq),
            None => &self.xi_eq * pitch_rad,
        }
    }

    /// With an operating point, what the prediction adds so that the exact rest under a held
    /// pitch is the model's fixed point: `xi* - F xi* - g_ref pitch` (None: the linear model's
    /// rest is its own, nothing to add).
    pub fn held_offset(&self, pitch_rad: f64) -> Option<DVector<f64>> {
        let op = self.operating_point.as_ref()?;
        let xi = op.state_at(pitch_rad, &self.xi_eq);
        let g_ref = self.g_ref.as_ref().unwrap_or(&self.g);
        Some(&xi - &self.f * &xi - g_ref * pitch_rad)
    }
}

/// Exact zero-order-hold discretisation of `xdot = A x + B w` over `h`: `(Phi, Gamma)`.
pub fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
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

/// The covariance a white noise of intensity W on `xdot = A x` adds over `h` (Van Loan 1978):
/// `exp([[-A, W], [0, A']] h) = [[., F12], [0, F22]]`, `Qd = F22' F12`.
pub fn noise_over(a: &DMatrix<f64>, w: &DMatrix<f64>, h: f64) -> DMatrix<f64> {
    let n = a.nrows();
    let mut m = DMatrix::zeros(2 * n, 2 * n);
    m.view_mut((0, 0), (n, n)).copy_from(&(-a * h));
    m.view_mut((0, n), (n, n)).copy_from(&(w * h));
    m.view_mut((n, n), (n, n)).copy_from(&(a.transpose() * h));
    let e = m.exp();
    let q = e.view((n, n), (n, n)).transpose() * e.view((0, n), (n, n));
    (&q + q.transpose()) * 0.5
}

/// The stabilising solution X of `X = A' X A - A' X B (R + B' X B)^-1 B' X A + Q` for
/// `G = B R^-1 B'`, by the doubling algorithm.
pub fn dare(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    which: &'static str,
) -> Result<DMatrix<f64>, DiscreteError> {
    let n = a.nrows();
    let fail = |why: String| DiscreteError::Riccati { which, why };
    let eye = DMatrix::<f64>::identity(n, n);
    let (mut ak, mut gk, mut hk) = (a.clone(), g.clone(), q.clone());
    for iter in 0..100 {
        let w = &eye + &gk * &hk;
        let lu = w.lu();
        let wa = lu
            .solve(&ak)
            .ok_or_else(|| fail(format!("singular I + G H at step {iter}")))?;
        let wg = lu
            .solve(&gk)
            .ok_or_else(|| fail(format!("singular I + G H at step {iter}")))?;
        let h_next = &hk + ak.transpose() * &hk * &wa;
        let g_next = &gk + &ak * &wg * ak.transpose();
        let a_next = &ak * &wa;
        let change = (&h_next - &hk).norm() / h_next.norm().max(f64::MIN_POSITIVE);
        (ak, gk, hk) = (a_next, (&g_next + g_next.transpose()) * 0.5, h_next);
        hk = (&hk + hk.transpose()) * 0.5;
        if hk.iter().any(|v| !v.is_finite()) {
            return Err(fail(format!("non-finite iterate at step {iter}")));
        }
        if change < 1e-13 {
            return Ok(hk);
        }
    }
    Err(fail("no convergence in 100 doublings".into()))
}

/// The frame chain's timing: (m, delta) with `d = m T + delta`, `0 <= delta < T` (a delta within
/// 1e-9 T of 0 or T is taken as a whole number of frames).
pub fn split_delay(delay_s: f64, period_s: f64) -> (usize, f64) {
    let frames = delay_s / period_s;
    let mut m = frames.floor();
    let mut delta = delay_s - m * period_s;
    if delta > period_s * (1.0 - 1e-9) {
        m += 1.0;
        delta = 0.0;
    }
    if delta < period_s * 1e-9 {
        delta = 0.0;
    }
    (m.max(0.0) as usize, delta)
}

/// The sampled model of a plant read at `outputs` (one row per station, each a differential
/// twist), each with its frame chain (and a bias state each): `(F, g, H, chain)`, the states
/// `[x, chain of station 1, .., chain of station s, biases]`.
pub fn frame_model(
    plant: &InnerLoopPlant,
    outputs: &[DVector<f64>],
    period_s: f64,
    delay_s: f64,
    with_bias: bool,
) -> (DMatrix<f64>, DVector<f64>, DMatrix<f64>, usize) {
    let np = plant.a.nrows();
    let stations = outputs.len();
    let b = DMatrix::from_column_slice(np, 1, plant.b.as_slice());
    let (phi, gamma) = zoh(&plant.a, &b, period_s);
    let (m, delta) = split_delay(delay_s, period_s);
    let chain = if delta > 0.0 { m + 1 } else { m };
    let partial = (delta > 0.0).then(|| zoh(&plant.a, &b, period_s - delta));
    let n = np + stations * chain + if with_bias { stations } else { 0 };
    let mut f = DMatrix::zeros(n, n);
    f.view_mut((0, 0), (np, np)).copy_from(&phi);
    let mut g = DVector::zeros(n);
    g.rows_mut(0, np).copy_from(&gamma.column(0));
    let mut h = DMatrix::zeros(stations, n);
    for (j, c) in outputs.iter().enumerate() {
        let (ex, eu) = match &partial {
            Some((p2, g2)) => (p2.transpose() * c, c.dot(&g2.column(0))),
            None => (c.clone(), 0.0),
        };
        let first = np + j * chain;
        if chain > 0 {
            for i in 0..np {
                f[(first, i)] = ex[i];
            }
            g[first] = eu;
            for i in 1..chain {
                f[(first + i, first + i - 1)] = 1.0;
            }
            h[(j, first + chain - 1)] = 1.0;
        } else {
            for i in 0..np {
                h[(j, i)] = c[i];
            }
        }
        if with_bias {
            let bias = np + stations * chain + j;
            f[(bias, bias)] = 1.0;
            h[(j, bias)] = 1.0;
        }
    }
    (f, g, h, chain)
}

/// The model state (`n` states) at rest with the plant at `x`: the plant's part, each station's
/// chain holding its static twist, no bias.
fn model_rest(x: &DVector<f64>, outputs: &[DVector<f64>], chain: usize, n: usize) -> DVector<f64> {
    let np = x.len();
    let mut xi = DVector::zeros(n);
    xi.rows_mut(0, np).copy_from(x);
    for (j, c) in outputs.iter().enumerate() {
        let y = c.dot(x);
        for i in 0..chain {
            xi[np + j * chain + i] = y;
        }
    }
    xi
}

/// The weights and timing in range.
fn check(weights: &DiscreteWeights) -> Result<(), DiscreteError> {
    let w = weights;
    let checks: [(&'static str, f64, bool, &'static str); 7] = [
        (
            "energy_weight_per_j",
            w.energy_weight_per_j,
            w.energy_weight_per_j > 0.0,
            "a positive weight",
        ),
        (
            "process_noise_nm2_s",
            w.process_noise_nm2_s,
            w.process_noise_nm2_s > 0.0,
            "a positive density",
        ),
        (
            "sensor_noise",
            w.sensor_noise_rad,
            w.sensor_noise_rad > 0.0,
            "a positive sigma",
        ),
        (
            "period_s",
            w.period_s,
            w.period_s > 0.0,
            "a positive period",
        ),
        (
            "delay_s",
            w.delay_s,
            w.delay_s >= 0.0 && w.delay_s <= 20.0 * w.period_s,
            "0 to 20 frame periods",
        ),
        (
            "bias_walk",
            w.bias_walk_rad,
            w.bias_walk_rad >= 0.0,
            "0 (no bias state) or more",
        ),
        (
            "gate_sigmas",
            w.gate_sigmas,
            w.gate_sigmas > 1.0,
            "more than 1 sigma",
        ),
    ];
    for (field, value, ok, allowed) in checks {
        if !(ok && value.is_finite()) {
            return Err(DiscreteError::Input {
                field,
                value,
                allowed,
            });
        }
    }
    Ok(())
}

/// Design the frame law on `plant` for `weights`, reading the plant's own output (`plant.c`, the
/// first station) and the differential twists `extra_outputs` (further stations, each a row on
/// the plant's state).
pub fn design(
    plant: &InnerLoopPlant,
    extra_outputs: &[DVector<f64>],
    weights: &DiscreteWeights,
) -> Result<DiscreteLaw, DiscreteError> {
    check(weights)?;
    let w = weights;
    let t = w.period_s;
    let held = w.linearised_at.filter(|h| h.collective_rad != 0.0);
    let tangent = held.map(|h| h.tangent(plant)).transpose()?;
    let zero_pitch = plant;
    let base = tangent.as_ref().unwrap_or(plant);
    let (filtered, b_ref) = match &w.command_filter {
        Some(cf) => {
            let (p, b_ref) = cf.augment(base);
            (Some(p), Some(b_ref))
        }
        None => (None, None),
    };
    let plant = filtered.as_ref().unwrap_or(base);
    let pad = |v: &DVector<f64>| match &w.command_filter {
        Some(cf) => cf.pad(v),
        None => v.clone(),
    };
    let pad_square = |m: DMatrix<f64>| match &w.command_filter {
        Some(cf) => cf.pad_square(&m),
        None => m,
    };
    let np = plant.a.nrows();
    let with_bias = w.bias_walk_rad > 0.0;
    let mut outputs = vec![plant.c.clone()];
    outputs.extend(extra_outputs.iter().map(pad));
    let stations = outputs.len();
    let (f, g, h, chain) = frame_model(plant, &outputs, t, w.delay_s, with_bias);
    let n = f.nrows();
    // Regulator on the plant's part.
    let phi = f.view((0, 0), (np, np)).into_owned();
    let gamma = g.rows(0, np).into_owned();
    let q = pad_square(base.energy_matrix()) * (w.energy_weight_per_j * t);
    let r = t;
    let gg = &gamma * gamma.transpose() / r;
    let x = dare(&phi, &gg, &q, "regulator")?;
    let denom = r + gamma.dot(&(&x * &gamma));
    let kx: DVector<f64> = (phi.transpose() * (&x * &gamma)) / denom;
    let mut k = DVector::zeros(n);
    k.rows_mut(0, np).copy_from(&kx);
    // Equilibrium per unit of held reference (no command): x = -A^-1 B, the chain holds its
    // static y.
    let x_eq = plant
        .a
        .clone()
        .lu()
        .solve(b_ref.as_ref().unwrap_or(&plant.b))
        .map(|v| -v)
        .ok_or(DiscreteError::NoEquilibrium)?;
    let xi_eq = model_rest(&x_eq, &outputs, chain, n);
    // Process noise: the rungs' torque over a frame; the chain's first state a small part of the
    // measurement's (its exposure falls inside the interval); the bias's walk.
    let mut qd = DMatrix::zeros(n, n);
    let wc = pad_square(base.torque_noise_covariance(w.process_noise_nm2_s));
    let qx = noise_over(&plant.a, &wc, t);
    qd.view_mut((0, 0), (np, np)).copy_from(&qx);
    let r_nominal = w.sensor_noise_rad * w.sensor_noise_rad;
    for i in np..np + stations * chain {
        qd[(i, i)] = 1e-6 * r_nominal;
    }
    if with_bias {
        for i in np + stations * chain..n {
            qd[(i, i)] = w.bias_walk_rad * w.bias_walk_rad;
        }
    }
    // Filter: the prior covariance solves the dual equation; the steady gain
    // M = P H' (H P H' + R)^-1.
    let hh = h.transpose() * &h / r_nominal;
    let p = dare(&f.transpose(), &hh, &qd, "filter")?;
    let s = &h * &p * h.transpose() + DMatrix::<f64>::identity(stations, stations) * r_nominal;
    let gain_steady = (&p * h.transpose())
        * s.try_inverse().ok_or_else(|| DiscreteError::Riccati {
            which: "filter",
            why: "singular innovation covariance".into(),
        })?;
    // The exact rests under held pitches, as model states (the roll-off at rest).
    let operating_point = held
        .map(|h| h.table(zero_pitch, |x| model_rest(&pad(x), &outputs, chain, n)))
        .transpose()?;
    Ok(DiscreteLaw {
        period_s: t,
        delay_s: w.delay_s,
        plant_states: np,
        stations,
        chain,
        has_bias: with_bias,
        f,
        g,
        h,
        k,
        xi_eq,
        qd,
        r_nominal,
        p_steady: p,
        gain_steady,
        gate_sigmas: w.gate_sigmas,
        command_filter: w.command_filter,
        g_ref: b_ref.map(|b| {
            // The reference's column: the plant's ZOH response to it, and the frame chain's.
            let by_reference = InnerLoopPlant { b, ..plant.clone() };
            frame_model(&by_reference, &outputs, t, w.delay_s, with_bias).1
        }),
        operating_point,
    })
}
