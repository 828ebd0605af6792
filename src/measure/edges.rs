//! Sub-pixel edge points across a predicted edge, and the robust line that drops outliers.

use nalgebra::{Point2, Vector2};

use super::cv::fit_line_px;
use super::measurer::{Edge, Measurer, Params};
use crate::render::Frame;

impl Measurer {
    /// Sub-pixel edge points along one predicted edge: profiles along `normal` (its
    /// [`Measurer::outward_normal`]) every `spacing_px` along `tangent` from `q0`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn edge_points(
        &self,
        frame: &Frame,
        edge: Edge,
        q0: Point2<f64>,
        tangent: Vector2<f64>,
        normal: Vector2<f64>,
        params: &Params,
        contrasts: &mut Vec<f64>,
        blur: &mut Vec<f64>,
        saturated: &mut (usize, usize),
        limit: Option<&super::window::ReadLimit>,
    ) -> Vec<Point2<f64>> {
        let cfg = &self.config;
        let window_px = self.window_px(edge, params);
        let steps = (window_px / cfg.spacing_px).round() as i64;
        let n_prof = (2.0 * cfg.profile_half_px / 0.25).round() as usize + 1;
        let mut profile = vec![0.0; n_prof];
        let mut grad = vec![0.0; n_prof];
        let mut out = Vec::with_capacity(2 * steps as usize + 1);
        let mut step_dn = Vec::with_capacity(2 * steps as usize + 1);
        let mut profile_index = Vec::with_capacity(2 * steps as usize + 1);
        let mut point_blur = Vec::with_capacity(2 * steps as usize + 1);
        let max = self.max_dn as f64;
        let (width, height) = (frame.width() as usize, frame.height() as usize);
        let raw = frame.as_raw();
        let taus: Vec<f64> = (0..n_prof)
            .map(|i| -cfg.profile_half_px + 0.25 * i as f64)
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
            saturated.1 += 1;
            if profile[0] >= max - 0.5 {
                saturated.0 += 1;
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
            point_blur.push(quartile_width(&profile, imax, 0.25).map_or(f64::NAN, |w| w / 1.349));
            let tau = -cfg.profile_half_px + 0.25 * (imax as f64 + offset);
            step_dn.push(step);
            profile_index.push(k);
            out.push(c + normal * tau);
        }
        // A point whose step is well below the edge's median was found where something else
        // crosses the profile (an occluder's boundary, a limb): its position is pulled. Steps
        // along a clean edge vary by the noise, ~5 %.
        let mut sorted = step_dn.clone();
        let typical = median(&mut sorted);
        // And a point much blurrier than the edge's own sharpness lies on something softer behind
        // the edge (a limb, a defocused body): the blade's edge has one blur all along.
        let mut finite: Vec<f64> = point_blur
            .iter()
            .copied()
            .filter(|b| b.is_finite())
            .collect();
        let sharpness = median(&mut finite);
        let strong: Vec<bool> = step_dn
            .iter()
            .zip(&point_blur)
            .map(|(&step, &b)| {
                step >= MIN_STEP_FRACTION * typical
                    && (b.is_nan() || b <= MAX_BLUR_RATIO * sharpness)
            })
            .collect();
        // Runs of consecutive points (gaps of at most 2 px along the edge); a run shorter than
        // 4 px is what an occluder or a star leaves between its boundaries, found at those
        // boundaries as often as at the edge, and far from the others it has the leverage to
        // bend the fit. Along a clean edge the points form one run.
        let mut keep = strong.clone();
        let mut start = 0;
        let cut_gap = (2.0 / cfg.spacing_px).round() as i64;
        let min_run = (4.0 / cfg.spacing_px).round() as usize;
        let idx: Vec<(usize, i64)> = profile_index
            .iter()
            .enumerate()
            .filter(|&(i, _)| strong[i])
            .map(|(i, &k)| (i, k))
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
        let kept: Vec<Point2<f64>> = out
            .into_iter()
            .zip(&keep)
            .filter(|(_, &k)| k)
            .map(|(p, _)| p)
            .collect();
        contrasts.extend(
            step_dn
                .iter()
                .zip(&keep)
                .filter(|(_, &k)| k)
                .map(|(s, _)| s),
        );
        blur.extend(
            point_blur
                .iter()
                .zip(&keep)
                .filter(|(b, &k)| k && b.is_finite())
                .map(|(b, _)| b),
        );
        kept
    }
}

impl Measurer {
    /// The unit normal to an edge's profile line through `q0` along `tangent`, pointing away from
    /// the other edge (out of the blade).
    pub(super) fn outward_normal(
        &self,
        edge: Edge,
        q0: Point2<f64>,
        tangent: Vector2<f64>,
        params: &Params,
    ) -> Vector2<f64> {
        let other = match edge {
            Edge::Leading => self.edge_px(Edge::Trailing, self.station_m, params),
            Edge::Trailing => self.edge_px(Edge::Leading, self.station_m, params),
        };
        let normal = Vector2::new(-tangent.y, tangent.x);
        match other {
            Some(o) if normal.dot(&(q0 - o)) < 0.0 => -normal,
            _ => normal,
        }
    }
}

/// A profile's step from the blade (its first quarter, tau < 0) to what lies beyond it (its last
/// quarter): positive for a lit blade on the sky, negative for a blade darker than its
/// background (the sunlit Earth behind it); the gradient along the step's sign into `grad`,
/// g = -sign(step) dI/dtau by central differences (0.25 px samples), so the edge is its peak
/// whichever side is brighter; and that peak's sample and value.
pub(super) fn profile_gradient(profile: &[f64], grad: &mut [f64]) -> (f64, usize, f64) {
    let n = profile.len();
    let step = profile[..n / 4].iter().sum::<f64>() / (n / 4) as f64
        - profile[3 * n / 4..].iter().sum::<f64>() / (n - 3 * n / 4) as f64;
    let polarity = if step < 0.0 { -1.0 } else { 1.0 };
    for i in 1..n - 1 {
        grad[i] = -polarity * (profile[i + 1] - profile[i - 1]) / 0.5;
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

/// Gradient samples either side of the peak that [`gaussian_peak`] fits (0.25 px each).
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
/// at the peak alone follow (docs/validation.md, "Where the error comes from"). Where the profile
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

/// Edge points blurred more than this multiple of their edge's median blur are dropped.
const MAX_BLUR_RATIO: f64 = 1.8;

/// Edge points whose step is below this fraction of their edge's median step are dropped.
const MIN_STEP_FRACTION: f64 = 0.7;

/// Whether `p` lies in `[0, width - 1] x [0, height - 1]`, where [`bilinear`] samples.
pub(super) fn inside_frame(p: &Point2<f64>, width: usize, height: usize) -> bool {
    width >= 2
        && height >= 2
        && p.x >= 0.0
        && p.y >= 0.0
        && p.x <= (width - 1) as f64
        && p.y <= (height - 1) as f64
}

/// The profile's samples at `c + normal * tau` for each `tau`, every point inside the frame. Its
/// own function, so its tight loop keeps its values in registers.
#[inline(never)]
pub(super) fn sample_profile(
    raw: &[u16],
    width: usize,
    height: usize,
    c: Point2<f64>,
    normal: Vector2<f64>,
    taus: &[f64],
    profile: &mut [f64],
) {
    // In phases, so the arithmetic one vectorises: the samples' cells and fractions, then the
    // four pixels of each cell (the bilinear sample's two halves).
    const CHUNK: usize = 64;
    for (taus, profile) in taus.chunks(CHUNK).zip(profile.chunks_mut(CHUNK)) {
        let mut cells = [(0usize, 0.0f64, 0.0f64); CHUNK];
        for (cell, &tau) in cells.iter_mut().zip(taus) {
            let p = c + normal * tau;
            *cell = bilinear_cell(width, height, p.x, p.y);
        }
        for (v, &(k, fx, fy)) in profile.iter_mut().zip(&cells) {
            *v = bilinear_blend(raw, width, k, fx, fy);
        }
    }
}

/// [`bilinear`] at a point known to be inside (see [`inside_frame`]): the same value, without the
/// checks (truncation is the floor for non-negative coordinates). What `sample_profile` computes
/// per sample, kept whole for the test against [`bilinear`].
#[cfg(test)]
fn bilinear_inside(values: &[u16], width: usize, height: usize, u: f64, v: f64) -> f64 {
    let (k, fx, fy) = bilinear_cell(width, height, u, v);
    bilinear_blend(values, width, k, fx, fy)
}

/// The cell of a point known to be inside: its top-left pixel's index and the fractions across
/// it. Through i32 (a frame is far narrower than 2^31 px): a cheaper conversion than to usize.
#[inline]
pub(super) fn bilinear_cell(width: usize, height: usize, u: f64, v: f64) -> (usize, f64, f64) {
    let (x, y) = (
        (u as i32).min(width as i32 - 2),
        (v as i32).min(height as i32 - 2),
    );
    (y as usize * width + x as usize, u - x as f64, v - y as f64)
}

/// The bilinear blend of the cell at index `k` with fractions (fx, fy).
#[inline]
fn bilinear_blend(values: &[u16], width: usize, k: usize, fx: f64, fy: f64) -> f64 {
    let (top, bottom) = (&values[k..k + 2], &values[k + width..k + width + 2]);
    let (a, b) = (top[0] as f64, top[1] as f64);
    let (c, d) = (bottom[0] as f64, bottom[1] as f64);
    (1.0 - fy) * ((1.0 - fx) * a + fx * b) + fy * ((1.0 - fx) * c + fx * d)
}

/// Bilinear sample of a row-major `width` x `height` image at (u, v) in pixel coordinates (pixel
/// centres at integers); `None` outside `[0, width - 1] x [0, height - 1]`. The one sampler of the
/// crate's measurement: frames (u16) and gradient windows (f32) alike.
pub fn bilinear<T: Copy + Into<f64>>(
    values: &[T],
    width: usize,
    height: usize,
    u: f64,
    v: f64,
) -> Option<f64> {
    if width < 2 || height < 2 || values.len() < width * height {
        return None;
    }
    if !(u >= 0.0 && v >= 0.0 && u <= (width - 1) as f64 && v <= (height - 1) as f64) {
        return None;
    }
    let (x, y) = (
        (u.floor() as usize).min(width - 2),
        (v.floor() as usize).min(height - 2),
    );
    let (fx, fy) = (u - x as f64, v - y as f64);
    let at = |c: usize, r: usize| values[r * width + c].into();
    Some(
        (1.0 - fy) * ((1.0 - fx) * at(x, y) + fx * at(x + 1, y))
            + fy * ((1.0 - fx) * at(x, y + 1) + fx * at(x + 1, y + 1)),
    )
}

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

pub(super) fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    // The element a full sort would put at len / 2, found in linear time (the slice is left
    // partly ordered).
    let mid = v.len() / 2;
    *v.select_nth_unstable_by(mid, f64::total_cmp).1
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

    /// A linear ramp is reproduced exactly at any interior point, and the borders are inclusive.
    #[test]
    fn bilinear_is_exact_on_a_plane() {
        let (w, h) = (5, 4);
        let img: Vec<u16> = (0..w * h)
            .map(|i| (3 * (i % w) + 7 * (i / w)) as u16)
            .collect();
        for (u, v) in [(0.0, 0.0), (1.25, 2.5), (4.0, 3.0), (3.999, 0.001)] {
            let got = bilinear(&img, w, h, u, v).expect("inside");
            assert!((got - (3.0 * u + 7.0 * v)).abs() < 1e-9, "{u},{v}: {got}");
        }
        for (u, v) in [
            (0.0, 0.0),
            (1.25, 2.5),
            (4.0, 3.0),
            (3.999, 0.001),
            (2.0, 1.7),
        ] {
            let checked = bilinear(&img, w, h, u, v).expect("inside");
            assert!(inside_frame(&Point2::new(u, v), w, h));
            assert_eq!(bilinear_inside(&img, w, h, u, v), checked, "{u},{v}");
        }
        assert!(!inside_frame(&Point2::new(4.01, 1.0), w, h));
        assert!(bilinear(&img, w, h, -0.01, 1.0).is_none());
        assert!(bilinear(&img, w, h, 1.0, 3.01).is_none());
    }
}
