//! `heliotwist identify`: a free decay's modes identified from time series, with their uncertainty.
//!
//! The records are read (CSV: [`crate::identify::series`]) or made here from the scenario's blade:
//! its root held, released from a twist in its first two clamped modes, the twist at the chosen
//! spans sampled at `rate_hz` with Gaussian noise of `noise_deg` and a share of the samples lost,
//! as a camera's frames would give it (its truth: the eigenvalues of the clamped blade's state
//! matrix). ERA's realizations from order 2 to `max_order` give the stabilisation diagram; the poles
//! stable at the top order (within 1 % in frequency and 20 % in damping of the order below) start
//! the weighted nonlinear fit of every record together ([`crate::identify::fit`]), which reports
//! each mode's frequency, damping and shape with its sigma. A Monte Carlo of `records` noise draws,
//! each identified alone, says how often the 95 % intervals hold the truth.

use serde::Serialize;

use crate::identify::era::Realization;
use crate::identify::fit::{fit_modes, FitError, FittedMode, ModalFit, ModeGuess};
use crate::identify::series::Record;

mod decay;
mod frames;

pub use decay::{
    channel_names, free_decay, noisy_record, true_modes, DecayOptions, FreeDecay, TrueMode,
};
pub use frames::{frames_record, FrameOutput};

/// One pole of the stabilisation diagram.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DiagramPole {
    /// Model order (states).
    pub order: usize,
    /// Undamped natural frequency (Hz).
    pub freq_hz: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// Within 1 % in frequency and 20 % in damping of a pole at the order below.
    pub stable: bool,
}

/// A fitted mode beside its truth, when the records were made here.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeReport {
    /// The fit.
    #[serde(flatten)]
    pub fitted: FittedMode,
    /// The eigenvalue nearest in frequency (simulated records only).
    pub truth: Option<TrueMode>,
    /// (fitted - true) / true frequency.
    pub freq_error: Option<f64>,
    /// (fitted - true) / true damping ratio.
    pub damping_error: Option<f64>,
    /// |fitted - true| in the frequency's sigmas.
    pub freq_error_sigmas: Option<f64>,
    /// |fitted - true| in the damping's sigmas.
    pub damping_error_sigmas: Option<f64>,
}

/// What `identify` reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IdentifyReport {
    /// Records fitted together.
    pub records: usize,
    /// The channels' names (of the first record).
    pub channels: Vec<String>,
    /// The stabilisation diagram of the first record.
    pub diagram: Vec<DiagramPole>,
    /// The modes fitted, by frequency.
    pub modes: Vec<ModeReport>,
    /// The fit's samples, chi^2 per degree of freedom, iterations and sigmas.
    pub fit: FitSummary,
}

/// The fit's own figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitSummary {
    /// Samples fitted.
    pub samples: usize,
    /// Weighted residual sum of squares per degree of freedom.
    pub chi2_per_dof: f64,
    /// Iterations.
    pub iterations: usize,
    /// Each record's channels' sigma as used.
    pub channel_sigma: Vec<Vec<f64>>,
}

/// How the modes are found.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IdentifyOptions {
    /// Highest ERA order of the stabilisation diagram (even).
    pub max_order: usize,
    /// Hankel block rows.
    pub block_rows: usize,
    /// At most this many modes are fitted (the strongest stable ones).
    pub max_modes: usize,
    /// Poles weaker than this share of the strongest are left out.
    pub min_relative_amplitude: f64,
    /// A fitted mode is kept when its amplitude in some channel is at least this many of its
    /// sigmas (a 5-sigma detection), else dropped and the rest refitted.
    pub min_snr: f64,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        Self {
            max_order: 24,
            block_rows: 40,
            max_modes: 4,
            min_relative_amplitude: 0.01,
            min_snr: 5.0,
        }
    }
}

/// ERA's stabilisation diagram of `record` and the stable poles at its top order (module doc).
pub fn stabilisation(
    record: &Record,
    opts: &IdentifyOptions,
) -> (Vec<DiagramPole>, Vec<ModeGuess>) {
    // ERA needs every sample: a lost one is filled from its neighbours (the fit does not use it).
    let outputs: Vec<Vec<f64>> = record.channels.iter().map(|c| filled(&c.values)).collect();
    let refs: Vec<&[f64]> = outputs.iter().map(Vec::as_slice).collect();
    let dt = record.t_s.get(1).map_or(1.0, |t1| t1 - record.t_s[0]);
    let Some(real) = Realization::new(&record.t_s, &refs, dt, opts.block_rows) else {
        return (Vec::new(), Vec::new());
    };
    let mut diagram = Vec::new();
    let mut below: Vec<(f64, f64, f64)> = Vec::new();
    let mut top: Vec<(f64, f64, f64, bool)> = Vec::new();
    for order in (2..=opts.max_order).step_by(2) {
        let modes = real
            .modes(order, opts.min_relative_amplitude)
            .unwrap_or_default();
        let mut here = Vec::new();
        for m in &modes {
            let wn = m.freq_rad_s / (1.0 - m.damping_ratio.powi(2)).max(1e-12).sqrt();
            let stable = m.damping_ratio > 0.0
                && below.iter().any(|(w, z, _)| {
                    (wn / w - 1.0).abs() < 0.01 && (m.damping_ratio / z - 1.0).abs() < 0.2
                });
            diagram.push(DiagramPole {
                order,
                freq_hz: wn / (2.0 * std::f64::consts::PI),
                damping_ratio: m.damping_ratio,
                stable,
            });
            here.push((wn, m.damping_ratio, m.relative_amplitude));
            if order == opts.max_order - opts.max_order % 2 {
                top.push((wn, m.damping_ratio, m.relative_amplitude, stable));
            }
        }
        below = here;
    }
    let mut stable: Vec<_> = top.into_iter().filter(|p| p.3).collect();
    stable.sort_by(|a, b| b.2.total_cmp(&a.2));
    stable.truncate(opts.max_modes);
    stable.sort_by(|a, b| a.0.total_cmp(&b.0));
    let guesses = stable
        .iter()
        .map(|(wn, z, _, _)| ModeGuess {
            decay_per_s: z * wn,
            damped_rad_s: wn * (1.0 - z * z).max(0.0).sqrt(),
        })
        .collect();
    (diagram, guesses)
}

fn filled(values: &[f64]) -> Vec<f64> {
    let mut last = values
        .iter()
        .copied()
        .find(|v| v.is_finite())
        .unwrap_or(0.0);
    values
        .iter()
        .map(|v| {
            if v.is_finite() {
                last = *v;
            }
            last
        })
        .collect()
}

/// Identify `records` together: the diagram of the first, the fit of all (module doc); `truth`, when
/// known, is set beside each mode.
pub fn identify(
    records: &[Record],
    opts: &IdentifyOptions,
    truth: Option<&[TrueMode]>,
) -> Result<IdentifyReport, FitError> {
    let first = records.first().ok_or(FitError::NoModes)?;
    let (diagram, mut guesses) = stabilisation(first, opts);
    // A stable pole the records do not carry (noise that happened to hold still across orders) has
    // no significant amplitude in any channel: dropped, and the rest refitted.
    let fit: ModalFit = loop {
        let fit = fit_modes(records, &guesses)?;
        let keep: Vec<bool> = fit.modes.iter().map(|m| significant(m, opts)).collect();
        if keep.iter().all(|k| *k) {
            break fit;
        }
        guesses = guesses
            .iter()
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|(g, _)| *g)
            .collect();
    };
    let modes = fit.modes.iter().map(|m| beside_truth(m, truth)).collect();
    Ok(IdentifyReport {
        records: records.len(),
        channels: first.channels.iter().map(|c| c.name.clone()).collect(),
        diagram,
        modes,
        fit: FitSummary {
            samples: fit.samples,
            chi2_per_dof: fit.chi2_per_dof,
            iterations: fit.iterations,
            channel_sigma: fit.channel_sigma,
        },
    })
}

/// A mode whose amplitude is at least `min_snr` of its sigmas in some channel.
fn significant(m: &FittedMode, opts: &IdentifyOptions) -> bool {
    m.shape
        .iter()
        .zip(&m.shape_sigma)
        .any(|(a, s)| a.abs() >= opts.min_snr * s)
}

fn beside_truth(m: &FittedMode, truth: Option<&[TrueMode]>) -> ModeReport {
    let t = truth.and_then(|modes| {
        modes
            .iter()
            .min_by(|a, b| {
                (a.freq_hz / m.freq_hz - 1.0)
                    .abs()
                    .total_cmp(&(b.freq_hz / m.freq_hz - 1.0).abs())
            })
            .copied()
    });
    ModeReport {
        fitted: m.clone(),
        truth: t,
        freq_error: t.map(|t| m.freq_hz / t.freq_hz - 1.0),
        damping_error: t.map(|t| m.damping_ratio / t.damping_ratio - 1.0),
        freq_error_sigmas: t.map(|t| (m.freq_hz - t.freq_hz).abs() / m.freq_sigma_hz),
        damping_error_sigmas: t
            .map(|t| (m.damping_ratio - t.damping_ratio).abs() / m.damping_sigma),
    }
}

/// The Monte Carlo of `count` records, each identified alone: for each of the first `modes` true
/// modes, how often its 95 % intervals (1.96 sigma) hold the truth, and the worst errors (`make`
/// reports its own progress).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Coverage {
    /// Records drawn.
    pub records: usize,
    /// Records whose identification found the mode (within 5 % of its frequency).
    pub found: Vec<usize>,
    /// Share of found records whose 95 % frequency interval holds the truth, per mode.
    pub freq_coverage: Vec<f64>,
    /// The same for the damping ratio.
    pub damping_coverage: Vec<f64>,
    /// Largest |frequency error| (relative), per mode.
    pub max_freq_error: Vec<f64>,
    /// Largest |damping error| (relative), per mode.
    pub max_damping_error: Vec<f64>,
    /// The mean reported sigma over the spread of the estimates (1 when the sigma is right), per
    /// mode: frequency, damping.
    pub sigma_ratio: Vec<(f64, f64)>,
}

/// Run the Monte Carlo (see [`Coverage`]); `make` reports its own progress.
/// `make(i)` makes record i (None: it could not be made, counted as not found).
pub fn monte_carlo(
    make: &dyn Fn(u64) -> Option<Record>,
    opts: &IdentifyOptions,
    truth: &[TrueMode],
    modes: usize,
    count: usize,
) -> Coverage {
    let results: Vec<Vec<Option<ModeReport>>> = (0..count)
        .map(|i| {
            let report = make(i as u64).and_then(|r| identify(&[r], opts, Some(truth)).ok());
            truth[..modes]
                .iter()
                .map(|tm| {
                    report.as_ref().and_then(|r| {
                        r.modes
                            .iter()
                            .find(|m| (m.fitted.freq_hz / tm.freq_hz - 1.0).abs() < 0.05)
                            .cloned()
                    })
                })
                .collect()
        })
        .collect();
    let per_mode =
        |k: usize| -> Vec<&ModeReport> { results.iter().filter_map(|r| r[k].as_ref()).collect() };
    let share = |v: &[&ModeReport], f: &dyn Fn(&ModeReport) -> Option<f64>| {
        v.iter().filter(|m| f(m).is_some_and(|s| s <= 1.96)).count() as f64 / v.len().max(1) as f64
    };
    let spread = |x: Vec<f64>| {
        let n = x.len().max(2) as f64;
        let mean = x.iter().sum::<f64>() / n;
        (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    };
    let mut cov = Coverage {
        records: count,
        found: Vec::new(),
        freq_coverage: Vec::new(),
        damping_coverage: Vec::new(),
        max_freq_error: Vec::new(),
        max_damping_error: Vec::new(),
        sigma_ratio: Vec::new(),
    };
    for k in 0..modes {
        let v = per_mode(k);
        cov.found.push(v.len());
        cov.freq_coverage.push(share(&v, &|m| m.freq_error_sigmas));
        cov.damping_coverage
            .push(share(&v, &|m| m.damping_error_sigmas));
        cov.max_freq_error.push(
            v.iter()
                .filter_map(|m| m.freq_error)
                .map(f64::abs)
                .fold(0.0, f64::max),
        );
        cov.max_damping_error.push(
            v.iter()
                .filter_map(|m| m.damping_error)
                .map(f64::abs)
                .fold(0.0, f64::max),
        );
        let mean_sigma = |f: &dyn Fn(&ModeReport) -> f64| {
            v.iter().map(|m| f(m)).sum::<f64>() / v.len().max(1) as f64
        };
        cov.sigma_ratio.push((
            mean_sigma(&|m| m.fitted.freq_sigma_hz)
                / spread(v.iter().map(|m| m.fitted.freq_hz).collect()),
            mean_sigma(&|m| m.fitted.damping_sigma)
                / spread(v.iter().map(|m| m.fitted.damping_ratio).collect()),
        ));
    }
    cov
}
