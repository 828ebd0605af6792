//! Sub-pixel edge points across a predicted edge, and the robust line that drops outliers.

use nalgebra::{Point2, Vector2};

use super::model::Measurer;
use super::sample::{inside_frame, median, sample_profile, ReadLimit};
use super::types::{Edge, Params, PROFILE_STEP_PX};
use crate::cv::fit_line_px;
use crate::render::Frame;

/// The straight line one edge's profiles are laid along: the predicted station point, the unit
/// image tangent toward increasing span, and the outward unit normal the profiles run along
/// ([`Measurer::outward_normal`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct EdgeLine {
    pub(super) origin: Point2<f64>,
    pub(super) tangent: Vector2<f64>,
    pub(super) normal: Vector2<f64>,
}

/// What the edge locator found along one edge: the kept points (in profile order) with their
/// steps and blurs, and how many profiles were sampled and how many of those were saturated on
/// the blade's side.
#[derive(Debug, Clone, Default)]
pub(super) struct EdgePoints {
    /// Sub-pixel edge points (px), before the outlier lines.
    pub(super) points: Vec<Point2<f64>>,
    /// Each kept point's step across the edge (DN, magnitude).
    pub(super) steps_dn: Vec<f64>,
    /// The kept points' blurs (Gaussian sigma, px) where the profile gave one.
    pub(super) blur_px: Vec<f64>,
    /// Profiles sampled inside the frame.
    pub(super) profiles: usize,
    /// Of those, profiles whose blade side is at the sensor's largest value.
    pub(super) saturated: usize,
}

/// One profile's edge point, before the edge-wide filters.
struct Candidate {
    point: Point2<f64>,
    step_dn: f64,
    blur_px: f64,
    /// Its profile's index along the edge.
    index: i64,
}

impl Measurer {
    /// Sub-pixel edge points along one predicted edge: profiles along `line.normal` every
    /// `spacing_px` along `line.tangent` from `line.origin`, then the edge-wide filters
    /// ([`keep_consistent`]).
    pub(super) fn edge_points(
        &self,
        frame: &Frame,
        edge: Edge,
        line: &EdgeLine,
        params: &Params,
        limit: Option<&ReadLimit>,
    ) -> EdgePoints {
        let (candidates, profiles, saturated) = self.locate(frame, edge, line, params, limit);
        let keep = keep_consistent(&candidates, self.config.spacing_px);
        let kept = || {
            candidates
                .iter()
                .zip(&keep)
                .filter(|(_, &k)| k)
                .map(|(c, _)| c)
        };
        EdgePoints {
            points: kept().map(|c| c.point).collect(),
            steps_dn: kept().map(|c| c.step_dn).collect(),
            blur_px: kept()
                .map(|c| c.blur_px)
                .filter(|b| b.is_finite())
                .collect(),
            profiles,
            saturated,
        }
    }

    /// Every profile's edge point along one edge (those with a clear step and a peak), with the
    /// count of profiles sampled and of those saturated.
    fn locate(
        &self,
        frame: &Frame,
        edge: Edge,
        line: &EdgeLine,
        params: &Params,
        limit: Option<&ReadLimit>,
    ) -> (Vec<Candidate>, usize, usize) {
        let cfg = &self.config;
        let EdgeLine {
            origin: q0,
            tangent,
            normal,
        } = *line;
        let window_px = self.window_px(edge, params);
        let steps = (window_px / cfg.spacing_px).round() as i64;
        let n_prof = (2.0 * cfg.profile_half_px / PROFILE_STEP_PX).round() as usize + 1;
        let mut profile = vec![0.0; n_prof];
        let mut grad = vec![0.0; n_prof];
        let mut out = Vec::with_capacity(2 * steps as usize + 1);
        let (mut profiles, mut saturated) = (0, 0);
        let max = self.max_dn as f64;
        let (width, height) = (frame.width() as usize, frame.height() as usize);
        let raw = frame.as_raw();
        let taus: Vec<f64> = (0..n_prof)
            .map(|i| -cfg.profile_half_px + PROFILE_STEP_PX * i as f64)
            .collect();
        for k in -steps..=steps {
            let c = q0 + tangent * (k as f64 * cfg.spacing_px);
            // The profile is a straight segment: it lies inside the frame (and inside the read
            // limit) when both its ends do.
            let (first, last) = (c + normal * taus[0], c + normal * taus[n_prof - 1]);
            if let Some(l) = limit.filter(|l| !l.holds(&first, &last)) {
                l.escaped.set(true);
            }
            if !(inside_frame(&first, width, height) && inside_frame(&last, width, height)) {
                continue;
            }
            sample_profile(raw, width, height, c, normal, &taus, &mut profile);
            profiles += 1;
            if profile[0] >= max - 0.5 {
                saturated += 1;
            }
            // A step of S DN blurred over ~1.2 px peaks near S / (sqrt(2 pi) 0.6) ~ 0.66 S per px.
            let (step, imax, gmax) = profile_gradient(&profile, &mut grad);
            let step = step.abs();
            if gmax < 0.3 * cfg.min_contrast_dn || step < cfg.min_contrast_dn {
                continue;
            }
            // The background level beyond the edge: a second edge in the profile's outer quarter
            // (a limb or a body just beyond the blade) pulls the peak. (The blade's side may hold
            // an edge tape's inner boundary, which the peak's three-sample refinement ignores.)
            if !flat(&profile[3 * n_prof / 4..], step) {
                continue;
            }
            // A step of the other polarity between the blade's side and the peak (a dark gap,
            // then something brighter beyond it: a glint or a bright body just outside the edge)
            // makes the peak that body's far boundary, not the blade's edge: a saturated streak
            // 3 px outside the edge was otherwise taken for it (-1.9 deg, valid). An edge tape's
            // inner boundary is such a step too, at about 0.35 of the edge's.
            let inner_end = imax.saturating_sub(4).max(1);
            let opposite = grad[1..inner_end].iter().fold(0.0f64, |a, &g| a.min(g));
            if opposite < -OPPOSITE_STEP_FRACTION * gmax {
                continue;
            }
            // The gradient's peak, refined by a Gaussian fitted to the samples within +/-1.5 px of
            // it (exact for a Gaussian-blurred step; `gaussian_peak`).
            if imax < 2 || imax + 2 >= n_prof {
                continue;
            }
            let Some((imax, offset)) = centred_peak(&grad, imax) else {
                continue;
            };
            // The blur: the step's 75 % and 25 % crossings either side of the peak are
            // 1.349 sigma apart for a Gaussian-blurred step (its quartiles).
            let blur_px =
                quartile_width(&profile, imax, PROFILE_STEP_PX).map_or(f64::NAN, |w| w / 1.349);
            let tau = -cfg.profile_half_px + PROFILE_STEP_PX * (imax as f64 + offset);
            out.push(Candidate {
                point: c + normal * tau,
                step_dn: step,
                blur_px,
                index: k,
            });
        }
        (out, profiles, saturated)
    }
}

/// Which of an edge's candidate points to keep: not much weaker or blurrier than the edge's
/// median, and in runs of at least 4 px along the edge (profiles `spacing_px` apart).
fn keep_consistent(candidates: &[Candidate], spacing_px: f64) -> Vec<bool> {
    // A point whose step is well below the edge's median was found where something else
    // crosses the profile (an occluder's boundary, a limb): its position is pulled. Steps
    // along a clean edge vary by the noise, ~5 %.
    let mut steps: Vec<f64> = candidates.iter().map(|c| c.step_dn).collect();
    let typical = median(&mut steps);
    // And a point much blurrier than the edge's own sharpness lies on something softer behind
    // the edge (a limb, a defocused body): the blade's edge has one blur all along.
    let mut finite: Vec<f64> = candidates
        .iter()
        .map(|c| c.blur_px)
        .filter(|b| b.is_finite())
        .collect();
    let sharpness = median(&mut finite);
    let strong: Vec<bool> = candidates
        .iter()
        .map(|c| {
            c.step_dn >= MIN_STEP_FRACTION * typical
                && (c.blur_px.is_nan() || c.blur_px <= MAX_BLUR_RATIO * sharpness)
        })
        .collect();
    // Runs of consecutive points (gaps of at most 2 px along the edge); a run shorter than
    // 4 px is what an occluder or a star leaves between its boundaries, found at those
    // boundaries as often as at the edge, and far from the others it has the leverage to
    // bend the fit. Along a clean edge the points form one run.
    let mut keep = strong.clone();
    let mut start = 0;
    let cut_gap = (2.0 / spacing_px).round() as i64;
    let min_run = (4.0 / spacing_px).round() as usize;
    let idx: Vec<(usize, i64)> = candidates
        .iter()
        .enumerate()
        .filter(|&(i, _)| strong[i])
        .map(|(i, c)| (i, c.index))
        .collect();
    for j in 1..=idx.len() {
        if j == idx.len() || idx[j].1 - idx[j - 1].1 > cut_gap {
            if j - start < min_run {
                for &(i, _) in &idx[start..j] {
                    keep[i] = false;
                }
            }
            start = j;
        }
    }
    keep
}

/// A profile's step from the blade (its first quarter, tau < 0) to what lies beyond it (its last
/// quarter): positive for a lit blade on the sky, negative for a blade darker than its
/// background (the sunlit Earth behind it); the gradient along the step's sign into `grad`,
/// g = -sign(step) dI/dtau by central differences ([`PROFILE_STEP_PX`] samples), so the edge is its peak
/// whichever side is brighter; and that peak's sample and value.
pub(super) fn profile_gradient(profile: &[f64], grad: &mut [f64]) -> (f64, usize, f64) {
    let n = profile.len();
    let step = profile[..n / 4].iter().sum::<f64>() / (n / 4) as f64
        - profile[3 * n / 4..].iter().sum::<f64>() / (n - 3 * n / 4) as f64;
    let polarity = if step < 0.0 { -1.0 } else { 1.0 };
    for i in 1..n - 1 {
        grad[i] = -polarity * (profile[i + 1] - profile[i - 1]) / (2.0 * PROFILE_STEP_PX);
    }
    grad[0] = 0.0;
    grad[n - 1] = 0.0;
    let (imax, gmax) = grad
        .iter()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |(bi, bv), (i, &g)| {
            if g > bv {
                (i, g)
            } else {
                (bi, bv)
            }
        });
    (step, imax, gmax)
}

/// Gradient samples either side of the peak that [`gaussian_peak`] fits ([`PROFILE_STEP_PX`] each).
pub(super) const PEAK_HALF_SAMPLES: usize = 6;

/// The gradient's peak by [`gaussian_peak`] on a window centred on the peak itself: from the
/// largest sample `imax`, the window moves to the sample nearest the fitted peak until that is
/// its centre (at most twice). Returns the window's centre and the offset from it (samples). At
/// a wide blur noise moves the largest sample by a sample or two, and where the window sits
/// changes the fitted peak of a gradient that is not quite Gaussian; the fitted peak moves far
/// less.
pub(super) fn centred_peak(g: &[f64], imax: usize) -> Option<(usize, f64)> {
    // The logarithms of the samples the windows can reach (two moves of one sample), each taken
    // once.
    const REACH: usize = PEAK_HALF_SAMPLES + 2;
    let lo = imax.saturating_sub(REACH);
    let mut logs = [f64::NAN; 2 * REACH + 1];
    let mut ln = |i: usize| {
        let l = &mut logs[i - lo];
        if l.is_nan() {
            *l = g[i].ln();
        }
        *l
    };
    let mut centre = imax;
    let mut offset = gaussian_peak(g, &mut ln, centre, PEAK_HALF_SAMPLES)?;
    for _ in 0..2 {
        let next = (centre as f64 + offset).round() as usize;
        if next == centre || next < 2 || next + 2 >= g.len() {
            break;
        }
        let Some(o) = gaussian_peak(g, &mut ln, next, PEAK_HALF_SAMPLES) else {
            break;
        };
        (centre, offset) = (next, o);
    }
    Some((centre, offset))
}

/// The half-width (samples) [`gaussian_peak`] fits around `imax`: up to `h`, narrowed to the
/// widest whose samples are all positive and inside. None when not even one sample either side
/// holds, or the peak itself is not positive.
pub(super) fn peak_window(g: &[f64], imax: usize, h: usize) -> Option<usize> {
    let h = (1..=h)
        .take_while(|&k| imax >= k && imax + k < g.len() && g[imax - k] > 0.0 && g[imax + k] > 0.0)
        .last()?;
    (g[imax] > 0.0).then_some(h)
}

/// The peak of a sampled Gaussian-like bump near sample `imax`: a parabola fitted to the
/// logarithms of the `2 h + 1` samples around it, each weighted by its value squared (the
/// logarithm's noise falls as 1 / g). Exact for a Gaussian; over +/-1.5 px it averages the
/// staircase that bilinear sampling leaves in a sharp edge's gradient, which the three samples
/// at the peak alone follow (docs/validation/measurement.md, "Where the error comes from"). Where the profile
/// ends or the gradient is not positive within `h` samples (the other edge or an occluder close
/// by), the window narrows to the widest that holds, down to the three samples at the peak.
/// `None` when not even those hold or the fit has no maximum. The offset is in samples, within
/// +/-1.
/// `ln(i)` gives sample i's logarithm (a cache's, when the window moves and most of its samples
/// stay).
pub(super) fn gaussian_peak(
    g: &[f64],
    mut ln: impl FnMut(usize) -> f64,
    imax: usize,
    h: usize,
) -> Option<f64> {
    let h = peak_window(g, imax, h)?;
    let (mut s0, mut s1, mut s2, mut s3, mut s4) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut t0, mut t1, mut t2) = (0.0, 0.0, 0.0);
    for (i, &v) in g[imax - h..=imax + h].iter().enumerate() {
        let x = i as f64 - h as f64;
        let (w, l) = (v * v, ln(imax - h + i));
        let (wx, wx2) = (w * x, w * x * x);
        s0 += w;
        s1 += wx;
        s2 += wx2;
        s3 += wx2 * x;
        s4 += wx2 * x * x;
        t0 += w * l;
        t1 += wx * l;
        t2 += wx2 * l;
    }
    // The normal equations [s0 s1 s2; s1 s2 s3; s2 s3 s4] (a, b, c) = (t0, t1, t2) by Cramer's
    // rule: the peak -b / 2c needs only b and c, whose determinants share the denominator.
    let det = s0 * (s2 * s4 - s3 * s3) - s1 * (s1 * s4 - s2 * s3) + s2 * (s1 * s3 - s2 * s2);
    let b = s0 * (t1 * s4 - s3 * t2) - t0 * (s1 * s4 - s2 * s3) + s2 * (s1 * t2 - t1 * s2);
    let c = s0 * (s2 * t2 - t1 * s3) - s1 * (s1 * t2 - t1 * s2) + t0 * (s1 * s3 - s2 * s2);
    // c / det < 0: a maximum (det > 0 for three or more distinct abscissae).
    (det > 0.0 && c < 0.0).then(|| (-b / (2.0 * c)).clamp(-1.0, 1.0))
}

/// The distance (px) between where a profile sampled every `h` px, falling or rising from the
/// blade's level (its first quarter's mean) to the background's (its last quarter's), passes 75 %
/// and 25 % of the way, searched outward from the gradient's peak at `peak`.
pub(super) fn quartile_width(profile: &[f64], peak: usize, h: f64) -> Option<f64> {
    let n = profile.len();
    let blade = profile[..n / 4].iter().sum::<f64>() / (n / 4) as f64;
    let beyond = profile[3 * n / 4..].iter().sum::<f64>() / (n - 3 * n / 4) as f64;
    let span = blade - beyond;
    if span == 0.0 {
        return None;
    }
    let level = |i: usize| (profile[i] - beyond) / span;
    // The fraction of the step left at sample i, from 1 on the blade to 0 beyond.
    let crossing = |target: f64, toward_blade: bool| -> Option<f64> {
        let mut i = peak;
        loop {
            let j = if toward_blade {
                i.checked_sub(1)?
            } else {
                i + 1
            };
            if j >= n {
                return None;
            }
            let (a, b) = (level(i), level(j));
            if (a - target) * (b - target) <= 0.0 && a != b {
                let t = (target - a) / (b - a);
                return Some(h * (i as f64 + t * (j as f64 - i as f64)));
            }
            i = j;
        }
    };
    Some(crossing(0.25, false)? - crossing(0.75, true)?)
}

/// Whether a profile's outer quarter is level: its two halves' means within a tenth of the step
/// (a clean edge blurred by up to 1 px leaves under 1 % of its step there).
fn flat(quarter: &[f64], step: f64) -> bool {
    let h = quarter.len() / 2;
    if h == 0 {
        return true;
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    (mean(&quarter[..h]) - mean(&quarter[h..])).abs() < 0.1 * step
}

/// A profile whose gradient has a step of the other polarity, between its blade side and its
/// peak, steeper than this fraction of the peak's is dropped (see `locate`).
const OPPOSITE_STEP_FRACTION: f64 = 0.5;

/// Edge points blurred more than this multiple of their edge's median blur are dropped.
const MAX_BLUR_RATIO: f64 = 1.8;

/// Edge points whose step is below this fraction of their edge's median step are dropped.
const MIN_STEP_FRACTION: f64 = 0.7;

/// Points more than 1.5 px from a robust line through them are dropped (OpenCV fitLine).
pub(super) fn reject_outliers(points: Vec<Point2<f64>>) -> Vec<Point2<f64>> {
    if points.len() < 3 {
        return points;
    }
    match fit_line_px(&points) {
        Ok(line) => {
            let keep: Vec<Point2<f64>> = points
                .iter()
                .copied()
                .filter(|p| line.distance_px(p).abs() < 1.5)
                .collect();
            // A second pass on the inliers, tighter.
            match fit_line_px(&keep) {
                Ok(l2) if keep.len() >= 3 => keep
                    .into_iter()
                    .filter(|p| l2.distance_px(p).abs() < 1.0)
                    .collect(),
                _ => keep,
            }
        }
        Err(_) => points,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sampled Gaussian's peak is recovered exactly (the logarithm of a Gaussian is a
    /// parabola, so the weighted fit has no error to weigh), for widths from the sharp edge's
    /// to a 2 px blur's and peaks anywhere between samples; where a sample within the window is
    /// not positive the window narrows and the peak is still exact; an empty side is None.
    #[test]
    fn gaussian_peak_is_exact_for_a_gaussian() {
        for sigma in [2.4, 4.0, 8.0] {
            for mu in [20.0, 20.37, 20.5, 19.81] {
                let mut g: Vec<f64> = (0..41)
                    .map(|i| 300.0 * (-0.5 * ((i as f64 - mu) / sigma).powi(2)).exp())
                    .collect();
                let imax = mu.round() as usize;
                let offset = gaussian_peak(&g, |i| g[i].ln(), imax, 6).expect("peak");
                assert!(
                    (imax as f64 + offset - mu).abs() < 1e-9,
                    "{sigma} {mu}: {offset}"
                );
                g[imax + 4] = -1.0;
                let narrowed = gaussian_peak(&g, |i| g[i].ln(), imax, 6).expect("narrowed");
                assert!(
                    (imax as f64 + narrowed - mu).abs() < 1e-9,
                    "{sigma} {mu}: {narrowed}"
                );
                g[imax + 1] = 0.0;
                assert_eq!(gaussian_peak(&g, |i| g[i].ln(), imax, 6), None);
            }
        }
    }
}
