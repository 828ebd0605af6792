//! The state-space matrices for export, with named states, for any control toolbox: the plant,
//! the inner and outer loops (`export-state-space --loop plant|inner|outer`), and a frame law's
//! discrete matrices with its sampled loop (`--loop frame`).

use nalgebra::DMatrix;
use serde::Serialize;

use crate::sim::ClosedLoop;
use crate::validate::InvalidValue;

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
            let (mut a, b) = (model.a, model.b);
            let mut name = "inner loop closed";
            // A frame law made about a held collective, on the exact moment: the truth's tangent
            // about its rest there, the plant its `--loop frame` closed loop runs on.
            if let crate::control::law::RootLaw::Discrete {
                inner_gain_a_per_rad,
                ..
            } = &system.law
            {
                if let Some(tangent) = system.held_collective_tangent(*inner_gain_a_per_rad) {
                    a = tangent.a;
                    name = "inner loop closed, linearised about the held collective's rest";
                }
            }
            (
                name,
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
