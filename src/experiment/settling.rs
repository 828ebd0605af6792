//! How a run settles: when the tip twist enters and stays within a band (after the collective's
//! ramp to a held pitch, or after a free decay's release), the static twist a held pitch causes,
//! and the free decay's blade modes among those ERA identifies.

use crate::blade::LadderModel;
use crate::identify::era::IdentifiedMode;
use crate::sim::Record;

/// When the tip twist enters and stays within `fraction` of `target` (s from the start); None if it
/// is outside at the end of the record.
pub fn settling_time_s(rec: &Record, target: f64, fraction: f64) -> Option<f64> {
    settling_time_within_s(rec, target, fraction * target.abs())
}

/// When the tip twist enters and stays within `band` (rad) of `target` (s from the start); None if
/// it is outside at the end of the record.
pub fn settling_time_within_s(rec: &Record, target: f64, band: f64) -> Option<f64> {
    let last_out = rec
        .t_s
        .iter()
        .zip(&rec.theta_tip_rad)
        .rposition(|(_, tip)| (tip - target).abs() > band || tip.is_nan());
    match last_out {
        None => rec.t_s.first().copied(),
        Some(i) if i + 1 >= rec.t_s.len() => None,
        Some(i) => Some(rec.t_s[i + 1]),
    }
}

/// The tip's static twist per radian of root pitch: `K theta = 0` on rungs 2..N+1 with theta_1 = 1.
pub fn static_tip_per_root_pitch(ladder: &LadderModel) -> f64 {
    let k = ladder.stiffness();
    let m = ladder.rungs() - 1;
    let kk = ladder.clamped_root_stiffness();
    // The root's pull on rung 2: -k_off[0] theta_1 on the right-hand side.
    let mut rhs = nalgebra::DVector::zeros(m);
    rhs[0] = -k.off[0];
    kk.lu().solve(&rhs).map_or(0.0, |theta| theta[m - 1])
}

/// The settling after a ramp to a held pitch (s): the tip within 5 % of its final value (its mean
/// over the last `period_s`), from the maneuver's start. None when the root never got to the
/// pitch (the final tip twist below 5 % of the static twist the held pitch gives,
/// `static_tip_rad`) or the tip is outside the band at the end.
pub fn held_pitch_settling_s(rec: &Record, period_s: f64, static_tip_rad: f64) -> Option<f64> {
    let t_end = rec.t_s.last().copied().unwrap_or(0.0);
    let tail: Vec<f64> = rec
        .t_s
        .iter()
        .zip(&rec.theta_tip_rad)
        .filter(|(t, _)| **t >= t_end - period_s)
        .map(|(_, y)| *y)
        .collect();
    let final_tip = tail.iter().sum::<f64>() / tail.len().max(1) as f64;
    let moved = final_tip.abs() >= 0.05 * static_tip_rad.abs();
    moved
        .then(|| settling_time_s(rec, final_tip, 0.05))
        .flatten()
}

/// The free decay's settling (s): the tip twist within 5 % of its value at the release, for good.
pub fn free_decay_settling_s(rec: &Record) -> Option<f64> {
    let start = rec.theta_tip_rad.first().copied()?;
    settling_time_within_s(rec, 0.0, 0.05 * start.abs())
}

/// The free decay's settling from every rung (s): each rung's differential twist within
/// `fraction` of the largest initial departure from where it comes to rest (its mean over the
/// record's last `period_s`), for good; read once a second. None if some rung is outside at the
/// end.
pub fn all_rungs_settling_s(rec: &Record, period_s: f64, fraction: f64) -> Option<f64> {
    let first = rec.rung_twist_rad.first()?;
    let end = *rec.rung_twist_t_s.last()?;
    let tail: Vec<&Vec<f32>> = rec
        .rung_twist_t_s
        .iter()
        .zip(&rec.rung_twist_rad)
        .filter(|(t, _)| **t >= end - period_s)
        .map(|(_, v)| v)
        .collect();
    let target: Vec<f64> = (0..first.len())
        .map(|i| tail.iter().map(|v| f64::from(v[i])).sum::<f64>() / tail.len() as f64)
        .collect();
    let departure = |twist: &[f32]| {
        twist
            .iter()
            .zip(&target)
            .map(|(v, t)| (f64::from(*v) - t).abs())
            .fold(0.0_f64, |a, b| if b.is_nan() { f64::NAN } else { a.max(b) })
    };
    let band = fraction * departure(first);
    let last_out = rec.rung_twist_rad.iter().rposition(|twist| {
        let d = departure(twist);
        d > band || d.is_nan()
    });
    match last_out {
        None => rec.rung_twist_t_s.first().copied(),
        Some(i) if i + 1 >= rec.rung_twist_t_s.len() => None,
        Some(i) => Some(rec.rung_twist_t_s[i + 1]),
    }
}

/// How many blade modes the report identifies.
pub const REPORTED_MODES: usize = 6;

/// The frequency windows of the first [`REPORTED_MODES`] blade modes (rad/s, `[lo, hi)`): between
/// the midpoints of the blade's clamped-root mode frequencies, the first from 0.6 times the first
/// clamped mode; None when the modes cannot be computed.
pub fn mode_bands(ladder: &LadderModel) -> Option<Vec<(f64, f64)>> {
    let clamped = ladder.clamped_root_modes(REPORTED_MODES + 1).ok()?;
    let w: Vec<f64> = clamped.iter().map(|m| m.omega_rad_s).collect();
    Some(
        (0..REPORTED_MODES.min(w.len()))
            .map(|k| {
                let lo = if k == 0 {
                    0.6 * w[0]
                } else {
                    0.5 * (w[k - 1] + w[k])
                };
                let hi = w
                    .get(k + 1)
                    .map_or(f64::INFINITY, |next| 0.5 * (w[k] + next));
                (lo, hi)
            })
            .collect(),
    )
}

/// The first [`REPORTED_MODES`] blade modes among ERA's: mode k is the strongest identified mode
/// whose frequency lies in the k-th of [`mode_bands`]. Controller modes and stick-slip artefacts
/// lie outside or are weaker; a window with no mode gives None.
pub fn pick_blade_modes(
    identified: &[IdentifiedMode],
    ladder: &LadderModel,
) -> Vec<Option<IdentifiedMode>> {
    let Some(bands) = mode_bands(ladder) else {
        return vec![None; REPORTED_MODES];
    };
    bands
        .iter()
        .map(|&(lo, hi)| {
            identified
                .iter()
                .filter(|m| m.freq_rad_s >= lo && m.freq_rad_s < hi)
                .max_by(|a, b| a.relative_amplitude.total_cmp(&b.relative_amplitude))
                .copied()
        })
        .collect()
}

/// Whether a free decay grows: the largest |tip twist| over its last quarter above 1.5 times that
/// over its first (a stable decay, however lightly damped, only shrinks; 1.5 leaves room for a
/// quantised or image-sensed loop's bounded limit cycle).
pub fn decay_grows(tip_rad: &[f64]) -> bool {
    let q = tip_rad.len() / 4;
    if q == 0 {
        return false;
    }
    let peak = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let (first, last) = (peak(&tip_rad[..q]), peak(&tip_rad[tip_rad.len() - q..]));
    last.is_nan() || last > 1.5 * first
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A record that leaves the 5 % band for the last time at t = 3 settles at the next sample; one
    /// that ends outside does not settle.
    #[test]
    fn settling_time_from_the_last_excursion() {
        let mut rec = Record {
            t_s: vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0],
            theta_tip_rad: vec![0.0, 1.2, 0.9, 1.06, 1.01, 0.99],
            ..Default::default()
        };
        assert_eq!(settling_time_s(&rec, 1.0, 0.05), Some(4.0));
        rec.theta_tip_rad[5] = 1.2;
        assert_eq!(settling_time_s(&rec, 1.0, 0.05), None);
    }

    /// A decay e^(-t / 10) from 1 is within 5 % for good from t = 10 ln 20 = 29.96 s: the first
    /// sample after, 30 s, on a 1 s grid; a decay that ends at 10 % has not settled; a NaN tip is
    /// outside any band.
    #[test]
    fn a_free_decay_settles_at_its_e_folding_time_times_ln_20() {
        let t: Vec<f64> = (0..=100).map(f64::from).collect();
        let mut rec = Record {
            theta_tip_rad: t.iter().map(|t| (-t / 10.0).exp()).collect(),
            t_s: t,
            ..Default::default()
        };
        assert_eq!(free_decay_settling_s(&rec), Some(30.0));
        rec.theta_tip_rad[100] = 0.1;
        assert_eq!(free_decay_settling_s(&rec), None);
        rec.theta_tip_rad[100] = f64::NAN;
        assert_eq!(free_decay_settling_s(&rec), None);
    }
}
