//! Reading a frame: the one bilinear sampler of the measurement (frames and gradient windows
//! alike), a profile's samples, the median, and the read limit of a windowed measurement. A leaf
//! of `measure/`: it knows pixels, not the blade.

use nalgebra::{Point2, Vector2};

use crate::render::Rect;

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
fn bilinear_cell(width: usize, height: usize, u: f64, v: f64) -> (usize, f64, f64) {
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

/// The median of `v` (0 when empty); `v` is left partly ordered.
pub(crate) fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    // The element a full sort would put at len / 2, found in linear time (the slice is left
    // partly ordered).
    let mid = v.len() / 2;
    *v.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// The pixels a windowed measurement may read, and whether it tried to read others.
#[derive(Debug)]
pub(super) struct ReadLimit {
    pub(super) rects: Vec<Rect>,
    pub(super) escaped: std::cell::Cell<bool>,
}

impl ReadLimit {
    /// Whether the straight profile from `a` to `b` reads only pixels of one rectangle (a
    /// bilinear sample at p reads floor(p) and its right and lower neighbours).
    pub(super) fn holds(&self, a: &Point2<f64>, b: &Point2<f64>) -> bool {
        self.rects.iter().any(|r| {
            [a, b]
                .iter()
                .all(|p| r.contains(p.x, p.y) && r.contains(p.x + 1.0, p.y + 1.0))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
