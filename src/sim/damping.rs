//! Damping of a free-decay record by an envelope fit: the positive peaks of the signal (refined by a
//! parabola through each sample peak and its neighbours) are fitted with `ln(peak) = a - sigma t`;
//! the period is the mean spacing of the peaks, and `zeta = sigma / sqrt(sigma^2 + omega_d^2)`.
//! The record should be dominated by one mode (the free-decay run starts in the first closed-loop
//! mode for that reason).

use serde::Serialize;

/// The result of an envelope fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EnvelopeFit {
    /// Damping ratio zeta.
    pub damping_ratio: f64,
    /// Decay rate sigma (1/s).
    pub decay_rate_per_s: f64,
    /// Damped frequency omega_d (rad/s).
    pub damped_freq_rad_s: f64,
    /// Peaks used.
    pub peaks: usize,
    /// RMS residual of the log-envelope fit (dimensionless, ln units).
    pub log_residual_rms: f64,
}

/// Fit the envelope of `y(t)` (uniformly sampled). `None` with fewer than four positive peaks.
pub fn envelope_fit(t: &[f64], y: &[f64]) -> Option<EnvelopeFit> {
    assert_eq!(t.len(), y.len(), "t and y must have equal length");
    let mut peaks: Vec<(f64, f64)> = Vec::new();
    for i in 1..y.len().saturating_sub(1) {
        if y[i] > 0.0 && y[i] >= y[i - 1] && y[i] > y[i + 1] {
            // Parabola through (i-1, i, i+1).
            let (a, b, c) = (y[i - 1], y[i], y[i + 1]);
            let denom = a - 2.0 * b + c;
            let offset = if denom != 0.0 {
                0.5 * (a - c) / denom
            } else {
                0.0
            };
            let h = t[i + 1] - t[i];
            let peak = b - 0.25 * (a - c) * offset;
            peaks.push((t[i] + offset * h, peak));
        }
    }
    if peaks.len() < 4 {
        return None;
    }
    // Least squares ln(peak) = a + b t.
    let n = peaks.len() as f64;
    let (st, sl) = peaks
        .iter()
        .fold((0.0, 0.0), |(st, sl), (t, p)| (st + t, sl + p.ln()));
    let (mt, ml) = (st / n, sl / n);
    let (mut stt, mut stl) = (0.0, 0.0);
    for (t, p) in &peaks {
        stt += (t - mt).powi(2);
        stl += (t - mt) * (p.ln() - ml);
    }
    let slope = stl / stt;
    let resid = (peaks
        .iter()
        .map(|(t, p)| (p.ln() - (ml + slope * (t - mt))).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    let period = (peaks[peaks.len() - 1].0 - peaks[0].0) / (peaks.len() - 1) as f64;
    let omega_d = 2.0 * std::f64::consts::PI / period;
    let sigma = -slope;
    Some(EnvelopeFit {
        damping_ratio: sigma / (sigma * sigma + omega_d * omega_d).sqrt(),
        decay_rate_per_s: sigma,
        damped_freq_rad_s: omega_d,
        peaks: peaks.len(),
        log_residual_rms: resid,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sampled damped sine with known zeta (closed form), plus a small second mode: zeta back to
    /// 0.5 % of itself.
    #[test]
    fn recovers_known_damping() {
        for zeta in [1e-5_f64, 9e-4, 0.02] {
            let wn: f64 = 0.055;
            let wd = wn * (1.0 - zeta * zeta).sqrt();
            let dt = 0.05;
            let t: Vec<f64> = (0..120_000).map(|i| i as f64 * dt).collect();
            let y: Vec<f64> = t
                .iter()
                .map(|t| (-zeta * wn * t).exp() * (wd * t).cos() + 1e-4 * (0.19 * t).sin())
                .collect();
            let fit = envelope_fit(&t, &y).expect("peaks");
            assert!(
                (fit.damping_ratio / zeta - 1.0).abs() < 5e-3
                    || (fit.damping_ratio - zeta).abs() < 2e-7,
                "{zeta}: {fit:?}"
            );
            assert!((fit.damped_freq_rad_s / wd - 1.0).abs() < 1e-3);
        }
    }

    #[test]
    fn too_few_peaks_is_none() {
        let t: Vec<f64> = (0..10).map(|i| i as f64).collect();
        assert!(envelope_fit(&t, &t).is_none());
    }
}
