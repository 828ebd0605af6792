//! The blade's inverse depth at every pixel, from its edges (see the module above).

use crate::camera::MountedCamera;
use crate::geometry::DeformedBlade;

/// Spans sampled along each edge for the depth field (uniform in 1/r).
const DEPTH_SAMPLES: usize = 128;

/// The blade's inverse depth over the frame's rows: per row the leading and trailing edges'
/// columns and inverse depths (1/m) where they cross it.
#[derive(Debug, Clone, Default)]
pub(super) struct DepthField {
    pub(super) rows: Vec<[f64; 4]>,
    /// The smallest and largest inverse depth sampled (1/m).
    pub(super) range: (f64, f64),
}

impl DepthField {
    /// The field of `blade` seen by `camera`, the edges sampled from `near_m` to `far_m` of span.
    /// None when no edge crosses any row of the frame.
    pub(super) fn new(
        camera: &MountedCamera,
        blade: &DeformedBlade,
        near_m: f64,
        far_m: f64,
    ) -> Option<Self> {
        let h = camera.model.height_px as usize;
        let rot = camera.mount.camera_from_blade_rotation();
        let origin = camera.mount.camera_in_blade();
        let half = blade.chord_m / 2.0;
        let (a, b) = (1.0 / near_m, 1.0 / far_m);
        let mut range = (f64::INFINITY, f64::NEG_INFINITY);
        let mut edge = |s_m: f64| -> Vec<Option<(f64, f64)>> {
            let samples: Vec<(f64, f64, f64)> = (0..=DEPTH_SAMPLES)
                .filter_map(|k| {
                    let r = 1.0 / (a + (b - a) * k as f64 / DEPTH_SAMPLES as f64);
                    let c = rot * (blade.point_in_blade(r, s_m) - origin);
                    // Behind the camera (or NaN): no pixel.
                    if c.z.is_nan() || c.z <= 0.0 {
                        return None;
                    }
                    let p = camera
                        .model
                        .project_unbounded(&nalgebra::Point3::from(c))
                        .ok()?;
                    Some((p.x, p.y, 1.0 / c.z))
                })
                .collect();
            let mut rows: Vec<Option<(f64, f64)>> = vec![None; h];
            for pair in samples.windows(2) {
                let ((ua, va, wa), (ub, vb, wb)) = (pair[0], pair[1]);
                range = (range.0.min(wa).min(wb), range.1.max(wa).max(wb));
                let (lo, hi) = (va.min(vb), va.max(vb));
                let first = lo.ceil().max(0.0);
                let last = hi.floor().min(h as f64 - 1.0);
                if first.is_nan() || last.is_nan() || first > last {
                    continue;
                }
                let first = first as usize;
                for (i, slot) in rows[first..=last as usize].iter_mut().enumerate() {
                    if slot.is_none() {
                        let v = (first + i) as f64;
                        let t = if vb != va { (v - va) / (vb - va) } else { 0.0 };
                        *slot = Some((ua + t * (ub - ua), wa + t * (wb - wa)));
                    }
                }
            }
            rows
        };
        let lead = fill_nearest(edge(half))?;
        let trail = fill_nearest(edge(-half))?;
        let rows = lead
            .iter()
            .zip(&trail)
            .map(|(&(ul, wl), &(ut, wt))| [ul, wl, ut, wt])
            .collect();
        range.0.is_finite().then_some(Self { rows, range })
    }

    /// Row `v`'s edges (the last row's beyond the frame).
    #[inline]
    pub(super) fn row(&self, v: usize) -> RowDepth {
        let [ul, wl, ut, wt] = self.rows[v.min(self.rows.len() - 1)];
        RowDepth { ul, wl, ut, wt }
    }
}

/// One row of the depth field: the two edges' columns and inverse depths.
#[derive(Debug, Clone, Copy)]
pub(super) struct RowDepth {
    ul: f64,
    wl: f64,
    ut: f64,
    wt: f64,
}

impl RowDepth {
    /// The inverse depth (1/m) of the blade at column `u`: interpolated along the row between
    /// the two edges (the nearer edge's beyond them).
    #[inline]
    pub(super) fn inverse_depth(&self, u: f64) -> f64 {
        if (self.ut - self.ul).abs() < 1e-9 {
            return 0.5 * (self.wl + self.wt);
        }
        let t = ((u - self.ul) / (self.ut - self.ul)).clamp(0.0, 1.0);
        self.wl + t * (self.wt - self.wl)
    }
}

/// Rows no edge crosses take the nearest crossed row's values; None when no row is crossed.
fn fill_nearest(rows: Vec<Option<(f64, f64)>>) -> Option<Vec<(f64, f64)>> {
    let first = rows.iter().position(Option::is_some)?;
    let mut last = rows[first]?;
    let mut out: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| {
            if let Some(v) = *r {
                last = v;
            }
            last
        })
        .collect();
    for v in out.iter_mut().take(first) {
        *v = rows[first]?;
    }
    Some(out)
}
