//! The records made from the scenario's blade: its root held, released from a twist in its first
//! two clamped modes, propagated exactly (`x(t + dt) = exp(A dt) x(t)`), and the truth they are
//! checked against (the eigenvalues of the same state matrix).

use nalgebra::DMatrix;
use serde::Serialize;

use crate::identify::series::{Channel, Record};
use crate::render::noise::Rng;
use crate::scenario::Scenario;

/// How the records are made from the scenario's blade.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DecayOptions {
    /// Spans of the sampled rungs (m); each is read at the nearest rung.
    pub spans_m: Vec<f64>,
    /// Sample rate (Hz), the camera's frame rate.
    pub rate_hz: f64,
    /// Record length (s).
    pub duration_s: f64,
    /// Each sample's 1-sigma noise (deg).
    pub noise_deg: f64,
    /// Share of the samples lost (0 to 1).
    pub loss: f64,
    /// The release: the first two clamped modes' peak twists (deg).
    pub initial_deg: [f64; 2],
    /// Seed of the first record's noise; record i uses seed + i.
    pub seed: u64,
}

/// One mode of the truth: an eigenvalue of the clamped blade's state matrix.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrueMode {
    /// Undamped natural frequency |lambda| / 2 pi (Hz).
    pub freq_hz: f64,
    /// Damping ratio -Re(lambda) / |lambda|.
    pub damping_ratio: f64,
}

/// The clamped-root blade's state matrix `[[0, I], [-M^-1 K, -M^-1 C]]` (rungs 2 .. N + 1) and its
/// first two clamped mode shapes.
fn clamped_system(scenario: &Scenario) -> (DMatrix<f64>, Vec<Vec<f64>>) {
    let ladder = scenario.ladder();
    let k = ladder.clamped_root_stiffness();
    let n = k.nrows();
    let c = ladder.clamped_root_damping();
    let j = &ladder.rung_inertia_kg_m2[1..];
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
        for col in 0..n {
            a[(n + i, col)] = -k[(i, col)] / j[i];
            a[(n + i, n + col)] = -c[(i, col)] / j[i];
        }
    }
    let shapes = ladder
        .clamped_root_modes(2)
        .map(|m| m.into_iter().map(|m| m.shape[..].to_vec()).collect())
        .unwrap_or_default();
    (a, shapes)
}

/// The truth: the clamped blade's modes, by frequency.
pub fn true_modes(scenario: &Scenario) -> Vec<TrueMode> {
    let (a, _) = clamped_system(scenario);
    let mut modes: Vec<TrueMode> = a
        .complex_eigenvalues()
        .iter()
        .filter(|z| z.im > 0.0)
        .map(|z| TrueMode {
            freq_hz: z.norm() / (2.0 * std::f64::consts::PI),
            damping_ratio: -z.re / z.norm(),
        })
        .collect();
    modes.sort_by(|p, q| p.freq_hz.total_cmp(&q.freq_hz));
    modes
}

/// The noiseless free decay of every rung, by the exact discretisation `x(t + dt) = exp(A dt)
/// x(t)`: the sample times, and at each the rung angles and rates (rad, rad/s; root first, held
/// at 0), `visit`ed one sample at a time so a long record need not be kept whole.
pub fn visit_free_decay(
    scenario: &Scenario,
    opts: &DecayOptions,
    mut visit: impl FnMut(f64, &[f64], &[f64]),
) {
    let (a, shapes) = clamped_system(scenario);
    let n = a.nrows() / 2;
    let mut x = nalgebra::DVector::zeros(2 * n);
    for (shape, amp) in shapes.iter().zip(opts.initial_deg) {
        for i in 0..n {
            x[i] += amp.to_radians() * shape[i];
        }
    }
    let dt = 1.0 / opts.rate_hz;
    let phi = (&a * dt).exp();
    let steps = (opts.duration_s * opts.rate_hz).round() as usize + 1;
    let (mut angles, mut rates) = (vec![0.0; n + 1], vec![0.0; n + 1]);
    for step in 0..steps {
        angles[1..].copy_from_slice(x.rows(0, n).as_slice());
        rates[1..].copy_from_slice(x.rows(n, n).as_slice());
        visit(step as f64 * dt, &angles, &rates);
        x = &phi * x;
    }
}

/// The 0-based rung (of the whole ladder, root 0) nearest each span, never the root.
pub fn rung_indices(scenario: &Scenario, spans_m: &[f64]) -> Vec<usize> {
    let n = scenario.blade.elements;
    let dx = scenario.blade.span_m / n as f64;
    spans_m
        .iter()
        .map(|x| ((x / dx).round() as usize).clamp(1, n))
        .collect()
}

/// The noiseless free decay at the spans (rad), each channel a span ([`visit_free_decay`]).
pub fn free_decay(scenario: &Scenario, opts: &DecayOptions) -> (Vec<f64>, Vec<Vec<f64>>) {
    let rungs = rung_indices(scenario, &opts.spans_m);
    let mut t = Vec::new();
    let mut channels = vec![Vec::new(); rungs.len()];
    visit_free_decay(scenario, opts, |time, angles, _| {
        t.push(time);
        for (ch, &r) in channels.iter_mut().zip(&rungs) {
            ch.push(angles[r]);
        }
    });
    (t, channels)
}

/// The scenario's free decay, noiseless, at the spans of its options: records are drawn from it.
#[derive(Debug, Clone)]
pub struct FreeDecay {
    /// Sample times (s).
    pub t_s: Vec<f64>,
    /// The twist at each span (rad).
    pub clean: Vec<Vec<f64>>,
    /// The channels' names.
    pub names: Vec<String>,
    /// How it was made.
    pub options: DecayOptions,
}

impl FreeDecay {
    /// The free decay of `scenario`'s blade as `options` say.
    pub fn new(scenario: &Scenario, options: &DecayOptions) -> Self {
        let (t_s, clean) = free_decay(scenario, options);
        Self {
            t_s,
            clean,
            names: channel_names(scenario, &options.spans_m),
            options: options.clone(),
        }
    }

    /// Record `index`: the free decay with its own noise and losses.
    pub fn record(&self, index: u64) -> Record {
        noisy_record(&self.t_s, &self.clean, &self.names, &self.options, index)
    }
}

/// Record `index` of the free decay: the noiseless series with its own noise and losses.
pub fn noisy_record(
    t: &[f64],
    clean: &[Vec<f64>],
    names: &[String],
    opts: &DecayOptions,
    index: u64,
) -> Record {
    let mut rng = Rng::new(opts.seed.wrapping_add(index));
    let sigma = opts.noise_deg.to_radians();
    Record {
        t_s: t.to_vec(),
        channels: clean
            .iter()
            .zip(names)
            .map(|(values, name)| Channel {
                name: name.clone(),
                values: values
                    .iter()
                    .map(|v| {
                        let lost = rng.uniform() < opts.loss;
                        let noisy = v + sigma * rng.normal();
                        if lost {
                            f64::NAN
                        } else {
                            noisy
                        }
                    })
                    .collect(),
                sigma: Some(vec![sigma; values.len()]),
            })
            .collect(),
    }
}

/// The channels' names for `spans_m`: the rung each is read at.
pub fn channel_names(scenario: &Scenario, spans_m: &[f64]) -> Vec<String> {
    rung_indices(scenario, spans_m)
        .iter()
        .map(|r| format!("rung_{}_rad", r + 1))
        .collect()
}
