//! Modes refined on the records themselves, with their covariance.
//!
//! Each channel `c` of record `r` is modelled as damped sines sharing every record's decay rates
//! `s_k` and damped frequencies `w_k`, each record with its own amplitudes and offset:
//!
//! ```text
//! y_rc(t) = d_rc + sum_k exp(-s_k t) (a_rck cos(w_k t) + b_rck sin(w_k t)),   t from the record's start
//! ```
//!
//! fitted by Levenberg-Marquardt on the residuals weighted by `1 / sigma^2` of each sample (ERA gives
//! the start). At the optimum the covariance of every parameter is `(J' W J)^-1`, `J` the model's
//! Jacobian: the frequency and damping's sigmas propagated from the samples' (first order, the
//! Cramer-Rao bound of this model under Gaussian noise). Each mode's undamped frequency
//! `wn = sqrt(s^2 + w^2)` and damping ratio `zeta = s / wn` carry theirs by the same linearisation.
//! A channel without sigmas is fitted once at unit weight, and its sigma set to its residual's RMS.
//!
//! Several records merged are one fit: their information adds, each weighted by its own sigmas.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::series::Record;

/// A mode to start from (from ERA): its decay rate and damped frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeGuess {
    /// Decay rate `zeta wn` (1/s).
    pub decay_per_s: f64,
    /// Damped frequency (rad/s).
    pub damped_rad_s: f64,
}

/// One mode as fitted, with its 1-sigma uncertainties.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FittedMode {
    /// Undamped natural frequency (Hz).
    pub freq_hz: f64,
    /// Its 1-sigma (Hz).
    pub freq_sigma_hz: f64,
    /// Damping ratio (1 = critical).
    pub damping_ratio: f64,
    /// Its 1-sigma.
    pub damping_sigma: f64,
    /// The mode's amplitude in each channel of the first record at its start (the channel's unit),
    /// signed by its phase against the strongest channel: the mode shape at the channels.
    pub shape: Vec<f64>,
    /// Each shape entry's 1-sigma.
    pub shape_sigma: Vec<f64>,
}

/// The fit of every record together.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModalFit {
    /// The modes, in the order of the guesses.
    pub modes: Vec<FittedMode>,
    /// Samples fitted (all channels, all records; missing ones not counted).
    pub samples: usize,
    /// Weighted residual sum of squares per degree of freedom: near 1 when the sigmas are right and
    /// the model holds (every significant mode included).
    pub chi2_per_dof: f64,
    /// Levenberg-Marquardt iterations taken.
    pub iterations: usize,
    /// Each channel's sigma as used (the given one's median, or the residual's RMS where none was
    /// given), per record, per channel.
    pub channel_sigma: Vec<Vec<f64>>,
}

/// Why a fit cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// Nothing to fit.
    #[error("no mode to fit: ERA found no stable mode above the amplitude threshold (a record needs more than twice the Hankel block rows in samples, and a mode 5 sigmas above its noise)")]
    NoModes,
    /// Fewer samples than parameters.
    #[error("{samples} samples for {parameters} parameters")]
    TooFewSamples {
        /// Samples available.
        samples: usize,
        /// Parameters in the model.
        parameters: usize,
    },
    /// The normal matrix is singular (two modes at one frequency, or a mode with no amplitude).
    #[error(
        "the fit's normal matrix is singular: two modes too close, or a mode not in the records"
    )]
    Singular,
}

impl FitError {
    /// A fit that cannot be made is the input's (the records or the modes asked for).
    pub fn kind(&self) -> crate::validate::ErrorKind {
        crate::validate::ErrorKind::UserInput
    }
}

/// Fit `guesses` to `records` (module doc).
pub fn fit_modes(records: &[Record], guesses: &[ModeGuess]) -> Result<ModalFit, FitError> {
    if guesses.is_empty() {
        return Err(FitError::NoModes);
    }
    // Sigmas: given, or found from a first fit at unit weight.
    let given: Vec<Vec<Option<&Vec<f64>>>> = records
        .iter()
        .map(|r| r.channels.iter().map(|c| c.sigma.as_ref()).collect())
        .collect();
    let unit: Vec<Vec<f64>> = records
        .iter()
        .map(|r| vec![1.0; r.channels.len()])
        .collect();
    let needs_residual = given.iter().flatten().any(Option::is_none);
    let mut problem = Problem::new(records, guesses, &unit)?;
    let mut iterations = problem.solve();
    let mut channel_sigma = unit;
    if needs_residual {
        let rms = problem.residual_rms();
        for (r, rec) in given.iter().enumerate() {
            for (c, g) in rec.iter().enumerate() {
                if g.is_none() {
                    channel_sigma[r][c] = rms[r][c].max(f64::MIN_POSITIVE);
                }
            }
        }
        problem.fallback_sigma = channel_sigma.clone();
        iterations += problem.solve();
    }
    for (r, rec) in given.iter().enumerate() {
        for (c, g) in rec.iter().enumerate() {
            if let Some(s) = g {
                channel_sigma[r][c] = median(s);
            }
        }
    }
    let (normal, _, chi2) = problem.normal_equations(&problem.params);
    let dof = problem.samples.saturating_sub(problem.params.len()).max(1);
    let cov = normal.cholesky().ok_or(FitError::Singular)?.inverse();
    let modes = (0..guesses.len()).map(|k| problem.mode(k, &cov)).collect();
    Ok(ModalFit {
        modes,
        samples: problem.samples,
        chi2_per_dof: chi2 / dof as f64,
        iterations,
        channel_sigma,
    })
}

fn median(values: &[f64]) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The least-squares problem: the records, the parameter layout and the current parameters.
struct Problem<'a> {
    records: &'a [Record],
    modes: usize,
    /// Start of each (record, channel)'s linear block in `params`.
    blocks: Vec<Vec<usize>>,
    params: DVector<f64>,
    samples: usize,
    fallback_sigma: Vec<Vec<f64>>,
}

impl<'a> Problem<'a> {
    fn new(
        records: &'a [Record],
        guesses: &[ModeGuess],
        fallback_sigma: &[Vec<f64>],
    ) -> Result<Self, FitError> {
        let k = guesses.len();
        let per = 2 * k + 1;
        let mut next = 2 * k;
        let blocks: Vec<Vec<usize>> = records
            .iter()
            .map(|r| {
                r.channels
                    .iter()
                    .map(|_| {
                        let at = next;
                        next += per;
                        at
                    })
                    .collect()
            })
            .collect();
        let mut params = DVector::zeros(next);
        for (i, g) in guesses.iter().enumerate() {
            params[2 * i] = g.decay_per_s;
            params[2 * i + 1] = g.damped_rad_s;
        }
        let samples = records
            .iter()
            .flat_map(|r| r.channels.iter())
            .map(|c| c.values.iter().filter(|v| v.is_finite()).count())
            .sum();
        if samples <= next {
            return Err(FitError::TooFewSamples {
                samples,
                parameters: next,
            });
        }
        let mut p = Self {
            records,
            modes: k,
            blocks,
            params,
            samples,
            fallback_sigma: fallback_sigma.to_vec(),
        };
        p.solve_linear();
        Ok(p)
    }

    /// The basis at time `t`: `exp(-s t) cos(w t)`, `exp(-s t) sin(w t)` per mode.
    fn basis(&self, p: &DVector<f64>, t: f64, out: &mut [(f64, f64)]) {
        for (k, o) in out.iter_mut().enumerate() {
            let e = (-p[2 * k] * t).exp();
            let (sn, cs) = (p[2 * k + 1] * t).sin_cos();
            *o = (e * cs, e * sn);
        }
    }

    fn weight(&self, r: usize, c: usize, i: usize) -> Option<f64> {
        let ch = &self.records[r].channels[c];
        if !ch.values[i].is_finite() {
            return None;
        }
        let s = match &ch.sigma {
            Some(s) => s[i],
            None => self.fallback_sigma[r][c],
        };
        (s.is_finite() && s > 0.0).then(|| 1.0 / (s * s))
    }

    /// Each (record, channel)'s amplitudes and offset by weighted linear least squares at the
    /// current decay rates and frequencies (the start of the nonlinear fit).
    fn solve_linear(&mut self) {
        let k = self.modes;
        let per = 2 * k + 1;
        let mut basis = vec![(0.0, 0.0); k];
        for (r, rec) in self.records.iter().enumerate() {
            let t0 = rec.t_s[0];
            for (c, ch) in rec.channels.iter().enumerate() {
                let mut n = DMatrix::<f64>::zeros(per, per);
                let mut g = DVector::<f64>::zeros(per);
                let mut row = vec![0.0; per];
                for (i, &t) in rec.t_s.iter().enumerate() {
                    let Some(w) = self.weight(r, c, i) else {
                        continue;
                    };
                    self.basis(&self.params, t - t0, &mut basis);
                    for (m, (bc, bs)) in basis.iter().enumerate() {
                        row[2 * m] = *bc;
                        row[2 * m + 1] = *bs;
                    }
                    row[2 * k] = 1.0;
                    for a in 0..per {
                        g[a] += w * row[a] * ch.values[i];
                        for b in 0..per {
                            n[(a, b)] += w * row[a] * row[b];
                        }
                    }
                }
                if let Some(x) = n.cholesky().map(|ch| ch.solve(&g)) {
                    let at = self.blocks[r][c];
                    self.params.rows_mut(at, per).copy_from(&x);
                }
            }
        }
    }

    /// `J' W J`, `J' W res` and the weighted residual sum of squares at `p`.
    fn normal_equations(&self, p: &DVector<f64>) -> (DMatrix<f64>, DVector<f64>, f64) {
        let k = self.modes;
        let n_par = p.len();
        let mut normal = DMatrix::<f64>::zeros(n_par, n_par);
        let mut grad = DVector::<f64>::zeros(n_par);
        let mut chi2 = 0.0;
        let mut basis = vec![(0.0, 0.0); k];
        let mut idx = vec![0usize; 4 * k + 1];
        let mut jac = vec![0.0; 4 * k + 1];
        for (r, rec) in self.records.iter().enumerate() {
            let t0 = rec.t_s[0];
            for (c, ch) in rec.channels.iter().enumerate() {
                let at = self.blocks[r][c];
                for (i, &t_abs) in rec.t_s.iter().enumerate() {
                    let Some(w) = self.weight(r, c, i) else {
                        continue;
                    };
                    let t = t_abs - t0;
                    self.basis(p, t, &mut basis);
                    let mut model = p[at + 2 * k];
                    for (m, (bc, bs)) in basis.iter().enumerate() {
                        let (a, b) = (p[at + 2 * m], p[at + 2 * m + 1]);
                        model += a * bc + b * bs;
                        // d/ds = -t (a bc + b bs); d/dw = t (-a bs + b bc).
                        idx[2 * m] = 2 * m;
                        jac[2 * m] = -t * (a * bc + b * bs);
                        idx[2 * m + 1] = 2 * m + 1;
                        jac[2 * m + 1] = t * (b * bc - a * bs);
                        idx[2 * k + 2 * m] = at + 2 * m;
                        jac[2 * k + 2 * m] = *bc;
                        idx[2 * k + 2 * m + 1] = at + 2 * m + 1;
                        jac[2 * k + 2 * m + 1] = *bs;
                    }
                    idx[4 * k] = at + 2 * k;
                    jac[4 * k] = 1.0;
                    let res = ch.values[i] - model;
                    chi2 += w * res * res;
                    for a in 0..idx.len() {
                        grad[idx[a]] += w * jac[a] * res;
                        for b in 0..idx.len() {
                            normal[(idx[a], idx[b])] += w * jac[a] * jac[b];
                        }
                    }
                }
            }
        }
        (normal, grad, chi2)
    }

    /// Levenberg-Marquardt from the current parameters, on the diagonally scaled normal matrix;
    /// returns the iterations taken.
    fn solve(&mut self) -> usize {
        let mut lambda = 1e-3;
        let (mut normal, mut grad, mut chi2) = self.normal_equations(&self.params);
        for it in 1..=200 {
            let scale: DVector<f64> = normal
                .diagonal()
                .map(|d| if d > 0.0 { d.sqrt() } else { 1.0 });
            let mut scaled = normal.clone();
            for a in 0..scaled.nrows() {
                for b in 0..scaled.ncols() {
                    scaled[(a, b)] /= scale[a] * scale[b];
                }
                scaled[(a, a)] += lambda;
            }
            let Some(chol) = scaled.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let step = chol
                .solve(&grad.component_div(&scale))
                .component_div(&scale);
            let trial = &self.params + &step;
            let (n2, g2, c2) = self.normal_equations(&trial);
            if c2 <= chi2 {
                let converged = (chi2 - c2) <= 1e-12 * chi2.max(1e-300);
                self.params = trial;
                (normal, grad, chi2) = (n2, g2, c2);
                lambda = (lambda / 3.0).max(1e-12);
                if converged {
                    return it;
                }
            } else {
                lambda *= 4.0;
                if lambda > 1e12 {
                    return it;
                }
            }
        }
        200
    }

    /// Each (record, channel)'s residual RMS at the current parameters.
    fn residual_rms(&self) -> Vec<Vec<f64>> {
        let k = self.modes;
        let mut basis = vec![(0.0, 0.0); k];
        self.records
            .iter()
            .enumerate()
            .map(|(r, rec)| {
                let t0 = rec.t_s[0];
                rec.channels
                    .iter()
                    .enumerate()
                    .map(|(c, ch)| {
                        let at = self.blocks[r][c];
                        let (mut sum, mut n) = (0.0, 0usize);
                        for (i, &t) in rec.t_s.iter().enumerate() {
                            if !ch.values[i].is_finite() {
                                continue;
                            }
                            self.basis(&self.params, t - t0, &mut basis);
                            let mut model = self.params[at + 2 * k];
                            for (m, (bc, bs)) in basis.iter().enumerate() {
                                model +=
                                    self.params[at + 2 * m] * bc + self.params[at + 2 * m + 1] * bs;
                            }
                            sum += (ch.values[i] - model).powi(2);
                            n += 1;
                        }
                        (sum / n.max(1) as f64).sqrt()
                    })
                    .collect()
            })
            .collect()
    }

    /// Mode `k`'s frequency, damping and shape with their sigmas from the covariance `cov`.
    fn mode(&self, k: usize, cov: &DMatrix<f64>) -> FittedMode {
        let p = &self.params;
        let (s, w) = (p[2 * k], p[2 * k + 1].abs());
        let wn = (s * s + w * w).sqrt();
        let var = |ga: f64, gb: f64| {
            let (i, j) = (2 * k, 2 * k + 1);
            ga * ga * cov[(i, i)] + 2.0 * ga * gb * cov[(i, j)] + gb * gb * cov[(j, j)]
        };
        let two_pi = 2.0 * std::f64::consts::PI;
        let freq_sigma = var(s / wn, w / wn).max(0.0).sqrt() / two_pi;
        let zeta_sigma = var(w * w / wn.powi(3), -s * w / wn.powi(3)).max(0.0).sqrt();
        // Shape in the first record: |a - i b| signed by the phase against the strongest channel.
        let blocks = &self.blocks[0];
        let amp: Vec<(f64, f64)> = blocks
            .iter()
            .map(|&at| (p[at + 2 * k], p[at + 2 * k + 1]))
            .collect();
        let strongest = amp
            .iter()
            .enumerate()
            .max_by(|x, y| x.1 .0.hypot(x.1 .1).total_cmp(&y.1 .0.hypot(y.1 .1)))
            .map_or(0, |(i, _)| i);
        let reference = amp[strongest].1.atan2(amp[strongest].0);
        let (shape, shape_sigma) = blocks
            .iter()
            .zip(&amp)
            .map(|(&at, &(a, b))| {
                let m = a.hypot(b);
                let sign = if (b.atan2(a) - reference).cos() >= 0.0 {
                    1.0
                } else {
                    -1.0
                };
                let (i, j) = (at + 2 * k, at + 2 * k + 1);
                let (ga, gb) = if m > 0.0 { (a / m, b / m) } else { (1.0, 0.0) };
                let v = ga * ga * cov[(i, i)] + 2.0 * ga * gb * cov[(i, j)] + gb * gb * cov[(j, j)];
                (sign * m, v.max(0.0).sqrt())
            })
            .unzip();
        FittedMode {
            freq_hz: wn / two_pi,
            freq_sigma_hz: freq_sigma,
            damping_ratio: s / wn,
            damping_sigma: zeta_sigma,
            shape,
            shape_sigma,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::series::Channel;

    /// Two damped sines of known frequency and damping, without noise: the fit returns them to
    /// 1e-9 from a start 1 % off (the model is exact, so only convergence is tested here; the
    /// uncertainty's coverage is tests/identify.rs's).
    #[test]
    fn an_exact_record_is_fitted_exactly() {
        let truth: [(f64, f64); 2] = [(0.3, 2e-3), (1.7, 5e-4)];
        let t: Vec<f64> = (0..3000).map(|i| i as f64 * 0.1).collect();
        let signal = |mix: [f64; 2], phase: f64| -> Vec<f64> {
            t.iter()
                .map(|&t| {
                    truth
                        .iter()
                        .zip(mix)
                        .map(|((f, z), a)| {
                            let wn = 2.0 * std::f64::consts::PI * f;
                            let wd = wn * (1.0 - z * z).sqrt();
                            a * (-z * wn * t).exp() * (wd * t + phase).cos()
                        })
                        .sum::<f64>()
                        + 1e-3
                })
                .collect()
        };
        let channel = |name: &str, values: Vec<f64>| Channel {
            name: name.into(),
            sigma: Some(vec![1e-4; values.len()]),
            values,
        };
        let record = Record {
            t_s: t.clone(),
            channels: vec![
                channel("a", signal([1.0, 0.3], 0.2)),
                channel("b", signal([-0.5, 0.8], 0.2)),
            ],
        };
        let guesses: Vec<ModeGuess> = truth
            .iter()
            .map(|(f, z)| {
                let wn = 2.0 * std::f64::consts::PI * f * 1.01;
                ModeGuess {
                    decay_per_s: z * wn * 1.2,
                    damped_rad_s: wn,
                }
            })
            .collect();
        let fit = fit_modes(&[record], &guesses).expect("fits");
        for (m, (f, z)) in fit.modes.iter().zip(truth) {
            assert!((m.freq_hz / f - 1.0).abs() < 1e-9, "{m:?}");
            assert!((m.damping_ratio / z - 1.0).abs() < 1e-6, "{m:?}");
        }
        // The shapes carry the mixes' signs and ratios.
        let s = &fit.modes[0].shape;
        assert!((s[1] / s[0] + 0.5).abs() < 1e-6, "{s:?}");
        assert!(fit.chi2_per_dof < 1e-6);
    }
}
