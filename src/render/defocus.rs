//! The lens's depth of field: each part of the blade blurred by its own range.
//!
//! A thin lens of focal length f and f-number N focused at z_f images a point at depth z (along
//! the optical axis) as a disc of diameter `b = (f^2 / N) |1/z - 1/z_f|` on the sensor; in pixels
//! its radius is `R = fx (f / N) |1/z - 1/z_f| / 2` (fx the focal length in px, f / N the
//! aperture's diameter). Diffraction adds an Airy core, taken as a Gaussian of
//! `sigma = 0.42 lambda N` (Zhang, Zerubia and Olivo-Marin 2007, Appl. Opt. 46(10): 1819), which
//! the renderer adds in quadrature to the scene's `psf_sigma_px` (the rest of the optics' and the
//! sensor's blur).
//!
//! # The depth of every pixel
//!
//! The blade's edges are sampled along the span (uniform in 1/r); each image row gets the
//! leading and trailing edges' columns and inverse depths where they cross it, and a pixel between
//! them the inverse depth interpolated linearly along the row. For a plane, 1/z is affine in the
//! image coordinates, so this is exact for a blade at one pitch, and close for a blade whose twist
//! and coning change slowly over the chord's image (a twisted blade's two edges at one row lie at
//! very different spans: at 15 deg of pitch the factor is about 3, so a per-row depth would not do).
//!
//! # The disc through the Gaussian
//!
//! Each source pixel's signal (its exact area coverage, [`super::raster`]) is spread by its own
//! PSF: the disc (exactly, not a Gaussian stand-in) convolved with the Gaussian core, sampled at
//! the pixel centres and normalised, as the renderer without an aperture spreads the same signal
//! by its sampled Gaussian (with no disc the kernel is that Gaussian). The disc's chordwise
//! integral through the Gaussian is in closed form, the other by Gauss-Legendre
//! ([`compute_kernel`]); kernels are cached per radius on a grid of 1/128 px (1/256 of the radius
//! beyond 2 px). This is a scatter, so it is the source's depth that sets the blur, as in a lens.
//! The Gaussian's sampling is the reason `psf_sigma_px` must stay at 0.3 px or more with a focus.
//!
//! Each pixel sums its sources in row-major order whatever the window, so a window of the frame
//! comes out bit for bit as the whole frame's pixels; a window takes the sources within the reach
//! of the discs near its own rows ([`Defocus::reach_over_rows`]), not the whole blade's widest.

use std::cell::RefCell;
use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use super::psf::Sparse;
use crate::camera::MountedCamera;
use crate::geometry::DeformedBlade;

/// The lens's aperture and focus (scene `aperture`; scenario `[camera] f_number`,
/// `focus_distance_m`, `wavelength_nm`). Without one the camera is a pinhole with the scene's
/// Gaussian PSF everywhere.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Aperture {
    /// The lens's f-number N (focal length over the aperture's diameter).
    pub f_number: f64,
    /// The inverse of the focus distance (1/m): 0 is focused at infinity.
    pub focus_per_m: f64,
    /// The light's wavelength for the diffraction core (nm).
    pub wavelength_nm: f64,
}

impl Aperture {
    /// The focus distance (m; infinite at infinity).
    pub fn focus_distance_m(&self) -> f64 {
        if self.focus_per_m > 0.0 {
            1.0 / self.focus_per_m
        } else {
            f64::INFINITY
        }
    }

    /// Px of disc radius per 1/m of inverse depth off the focus: `fx (f / N) / 2`.
    pub fn radius_px_per_inverse_m(&self, camera: &crate::camera::CameraModel) -> f64 {
        0.5 * camera.fx * (camera.focal_length_mm * 1e-3) / self.f_number
    }

    /// The defocus disc's radius (px) of a point at `depth_m` along the optical axis.
    pub fn disc_radius_px(&self, camera: &crate::camera::CameraModel, depth_m: f64) -> f64 {
        self.radius_px_per_inverse_m(camera) * (1.0 / depth_m - self.focus_per_m).abs()
    }

    /// The diffraction core's Gaussian sigma (px): `0.42 lambda N` over the pixel pitch.
    pub fn diffraction_sigma_px(&self, camera: &crate::camera::CameraModel) -> f64 {
        0.42 * self.wavelength_nm * 1e-3 * self.f_number / camera.pixel_pitch_um
    }

    /// The hyperfocal distance (m) for a circle of confusion of one pixel: `f^2 / (N p)`.
    pub fn hyperfocal_m(&self, camera: &crate::camera::CameraModel) -> f64 {
        let f = camera.focal_length_mm * 1e-3;
        f * f / (self.f_number * camera.pixel_pitch_um * 1e-6)
    }
}

/// Spans sampled along each edge for the depth field (uniform in 1/r).
const DEPTH_SAMPLES: usize = 128;

/// The blade's inverse depth over the frame's rows: per row the leading and trailing edges'
/// columns and inverse depths (1/m) where they cross it.
#[derive(Debug, Clone, Default)]
pub(super) struct DepthField {
    rows: Vec<[f64; 4]>,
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
                    if !(c.z > 0.0) {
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
                if !(first <= last) {
                    continue;
                }
                for v in first as usize..=last as usize {
                    if rows[v].is_none() {
                        let t = if vb != va {
                            (v as f64 - va) / (vb - va)
                        } else {
                            0.0
                        };
                        rows[v] = Some((ua + t * (ub - ua), wa + t * (wb - wa)));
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

/// The radius grid of the cached kernels: steps of 1/128 px up to 2 px, then steps of 1/256 in
/// the logarithm (a radius rounded by at most 0.2 %).
const LINEAR_GRID_PX: f64 = 2.0;

/// A PSF kernel (the disc through the Gaussian): half-size `m` (entries -m..=m each way),
/// row-major, and each row's non-zero columns.
#[derive(Debug)]
pub(super) struct PsfKernel {
    pub(super) m: usize,
    pub(super) weights: Vec<f64>,
    pub(super) rows: Vec<(usize, usize)>,
}

thread_local! {
    /// Kernels computed so far, per Gaussian sigma (its bits), indexed by [`grid_index`].
    static KERNELS: RefCell<HashMap<u64, Vec<Option<PsfKernel>>>> = RefCell::new(HashMap::new());
}

/// The index of the grid radius nearest `radius_px`: 128 per px up to 2 px, then 256 per unit
/// of the logarithm.
fn grid_index(radius_px: f64) -> usize {
    let r = radius_px.max(0.0);
    if r <= LINEAR_GRID_PX {
        (r * 128.0).round() as usize
    } else {
        256 + ((r / LINEAR_GRID_PX).ln() * 256.0).round() as usize
    }
}

/// The grid radius of an index (px).
fn grid_radius(index: usize) -> f64 {
    if index <= 256 {
        index as f64 / 128.0
    } else {
        LINEAR_GRID_PX * ((index - 256) as f64 / 256.0).exp()
    }
}

/// The grid radius nearest `radius_px`.
fn on_grid(radius_px: f64) -> f64 {
    grid_radius(grid_index(radius_px))
}

/// Run `f` with this thread's kernels of the Gaussian `sigma_px` (computed as asked for).
fn with_kernels<T>(sigma_px: f64, f: impl FnOnce(&mut Vec<Option<PsfKernel>>) -> T) -> T {
    KERNELS.with(|cache| f(cache.borrow_mut().entry(sigma_px.to_bits()).or_default()))
}

/// The kernel of grid index `index` from `table`, computed on first use.
fn kernel_at(table: &mut Vec<Option<PsfKernel>>, index: usize, sigma_px: f64) -> &PsfKernel {
    if table.len() <= index {
        table.resize_with(index + 1, || None);
    }
    table[index].get_or_insert_with(|| compute_kernel(grid_radius(index), sigma_px))
}

/// 16-point Gauss-Legendre nodes (positive half) and weights on [-1, 1].
const GL_NODES: [f64; 8] = [
    0.095_012_509_837_637_44,
    0.281_603_550_779_258_9,
    0.458_016_777_657_227_4,
    0.617_876_244_402_643_8,
    0.755_404_408_355_003,
    0.865_631_202_387_831_8,
    0.944_575_023_073_232_6,
    0.989_400_934_991_649_9,
];
const GL_WEIGHTS: [f64; 8] = [
    0.189_450_610_455_068_5,
    0.182_603_415_044_923_6,
    0.169_156_519_395_002_5,
    0.149_595_988_816_576_7,
    0.124_628_971_255_533_9,
    0.095_158_511_682_492_78,
    0.062_253_523_938_647_89,
    0.027_152_459_411_754_1,
];

/// The Gaussian's reach in sigmas beyond the disc's rim (the kernel is zero farther from its
/// centre than `R + 3 sigma`): the renderer's separable PSF stops at 3 sigma too.
const SIGMAS: f64 = 3.0;

/// The disc of radius `r` (px) through the Gaussian of `sigma` (px), sampled at the pixel
/// centres and normalised to a sum of 1. Each entry is `(1 / pi r^2) int_{-r}^{r} g(i - u)
/// [Phi((j + s(u)) / sigma) - Phi((j - s(u)) / sigma)] du` (s the disc's half-height at u, g
/// and Phi the Gaussian's density and distribution): the chordwise integral in closed form, the
/// other by Gauss-Legendre in the angle (u = r sin phi, smooth where the circle turns) over the
/// Gaussian's reach of i, two panels of 16 points; deeper than 6 sigma inside the rim the entry is
/// the disc's own density. Without a disc it is the sampled Gaussian;
/// without a Gaussian the disc's area over each pixel would be needed instead, which the
/// scenario does not allow (`render.psf_sigma_px` at least 0.3 px with a focus).
pub(super) fn compute_kernel(r: f64, sigma: f64) -> PsfKernel {
    compute_kernel_with(r, sigma, 2)
}

/// [`compute_kernel`] with `panels` panels of 16 points.
fn compute_kernel_with(r: f64, sigma: f64, panels: usize) -> PsfKernel {
    let m = (r + SIGMAS * sigma).ceil() as usize;
    let n = 2 * m + 1;
    let mut weights = vec![0.0; n * n];
    let sqrt2 = std::f64::consts::SQRT_2;
    let norm_pdf = |x: f64| (-0.5 * (x / sigma).powi(2)).exp();
    let reach = r + SIGMAS * sigma;
    for jj in 0..n {
        let j = jj as f64 - m as f64;
        for ii in 0..n {
            let i = ii as f64 - m as f64;
            if i.hypot(j) > reach {
                continue;
            }
            let w = if r < 1e-6 {
                norm_pdf(i) * norm_pdf(j)
            } else if i.hypot(j) + 6.0 * sigma < r {
                // Deep inside the disc the Gaussian's whole mass is in it: sigma sqrt(2 pi) of
                // the integral below, to 1e-8.
                sigma * (2.0 * std::f64::consts::PI).sqrt()
            } else {
                // Phi((j + s) / sigma) - Phi((j - s) / sigma), as erfc for accuracy in the tails.
                let band = |s: f64| {
                    0.5 * (libm::erfc((j - s) / (sigma * sqrt2))
                        - libm::erfc((j + s) / (sigma * sqrt2)))
                };
                let lo = (i - 6.0 * sigma).max(-r);
                let hi = (i + 6.0 * sigma).min(r);
                if lo >= hi {
                    continue;
                }
                let (p0, p1) = (
                    (lo / r).clamp(-1.0, 1.0).asin(),
                    (hi / r).clamp(-1.0, 1.0).asin(),
                );
                let mut acc = 0.0;
                let panel = (p1 - p0) / panels as f64;
                for k in 0..panels {
                    let a = p0 + panel * k as f64;
                    let (mid, half) = (a + 0.5 * panel, 0.5 * panel);
                    for (node, weight) in GL_NODES.iter().zip(&GL_WEIGHTS) {
                        for phi in [mid - half * node, mid + half * node] {
                            let (sp, cp) = phi.sin_cos();
                            let (u, s) = (r * sp, r * cp);
                            acc += weight * half * r * cp * norm_pdf(i - u) * band(s);
                        }
                    }
                }
                acc
            };
            weights[jj * n + ii] = w;
        }
    }
    let sum: f64 = weights.iter().sum();
    weights.iter_mut().for_each(|w| *w /= sum);
    let rows = weights
        .chunks(n)
        .map(|line| {
            let first = line.iter().position(|&w| w != 0.0).unwrap_or(n);
            let last = line
                .iter()
                .rposition(|&w| w != 0.0)
                .map_or(first, |l| l + 1);
            (first, last.max(first))
        })
        .collect();
    PsfKernel { m, weights, rows }
}

/// The defocus of one frame: the depth field, the disc's scale and the focus.
#[derive(Debug, Clone)]
pub(super) struct Defocus {
    pub(super) field: DepthField,
    /// Px of radius per 1/m off the focus.
    pub(super) radius_per_inverse_m: f64,
    /// 1 / focus distance (1/m).
    pub(super) focus_per_m: f64,
    /// The Gaussian the disc goes through (px).
    pub(super) sigma_px: f64,
    /// The largest kernel half-size any source of the blade takes (px).
    pub(super) reach: usize,
}

impl Defocus {
    /// The defocus of `blade` seen through `aperture`, the blade sampled from `near_m` to
    /// `far_m` of span; None when the depth field cannot be built (no edge in the frame).
    pub(super) fn new(
        camera: &MountedCamera,
        blade: &DeformedBlade,
        aperture: &Aperture,
        sigma_px: f64,
        near_m: f64,
        far_m: f64,
    ) -> Option<Self> {
        let field = DepthField::new(camera, blade, near_m, far_m)?;
        let k = aperture.radius_px_per_inverse_m(&camera.model);
        let f = aperture.focus_per_m;
        let r_max = k * (field.range.0 - f).abs().max((field.range.1 - f).abs());
        Some(Self {
            field,
            radius_per_inverse_m: k,
            focus_per_m: f,
            sigma_px,
            reach: (on_grid(r_max) + SIGMAS * sigma_px).ceil() as usize,
        })
    }

    /// The kernel half-size (px) that reaches every pixel of rows `r0..r1` (frame rows) from
    /// any source of the blade near them: grown until the sources within that reach need no more.
    pub(super) fn reach_over_rows(&self, r0: i64, r1: i64) -> usize {
        let rows = &self.field.rows;
        let last = rows.len() as i64 - 1;
        let reach_of = |a: i64, b: i64| {
            let (a, b) = (a.clamp(0, last) as usize, b.clamp(0, last) as usize);
            let f = self.focus_per_m;
            let worst = rows[a..=b]
                .iter()
                .map(|r| (r[1] - f).abs().max((r[3] - f).abs()))
                .fold(0.0, f64::max);
            ((on_grid(self.radius_per_inverse_m * worst) + SIGMAS * self.sigma_px).ceil() as usize)
                .min(self.reach)
        };
        let mut m = reach_of(r0, r1 - 1);
        loop {
            let next = reach_of(r0 - m as i64, r1 - 1 + m as i64);
            if next <= m {
                return m;
            }
            m = next;
        }
    }

    /// Spread `src` (a `w` x `h` window at frame column `x0`, row `y0`, each row non-zero only
    /// within `spans`) by each source pixel's PSF into `out`, only onto the window's pixels in
    /// `dest` (columns, rows: window coordinates), `acc` the accumulator; `spans` becomes the
    /// result's support. Each pixel's sum takes its sources in row-major order, the same order
    /// whatever the window, so a window's pixels are the whole frame's bit for bit.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn spread(
        &self,
        src: &Sparse,
        out: &mut Sparse,
        acc: &mut Vec<f64>,
        (x0, y0): (i64, i64),
        (w, h): (usize, usize),
        dest: ((usize, usize), (usize, usize)),
        spans: &mut [(usize, usize)],
    ) {
        let ((c0, c1), (r0, r1)) = dest;
        acc.clear();
        acc.resize(w * h, 0.0);
        with_kernels(self.sigma_px, |table| {
            for (row, &(a, b)) in spans.iter().enumerate().take(h) {
                let v = y0 + row as i64;
                if a >= b || v < 0 {
                    continue;
                }
                let depth = self.field.row(v as usize);
                for col in a..b {
                    let s = src.get(row, col);
                    if s == 0.0 {
                        continue;
                    }
                    let w_inv = depth.inverse_depth((x0 + col as i64) as f64);
                    let radius = self.radius_per_inverse_m * (w_inv - self.focus_per_m).abs();
                    let k = kernel_at(table, grid_index(radius), self.sigma_px);
                    let m = k.m;
                    let n = 2 * m + 1;
                    if col >= c0 + m && col + m < c1 && row >= r0 + m && row + m < r1 {
                        // The whole kernel lands inside `dest`.
                        let corner = (row - m) * w + col - m;
                        for (j, &(a, b)) in k.rows.iter().enumerate() {
                            let base = corner + j * w;
                            let line = &k.weights[j * n + a..j * n + b];
                            for (d, &wt) in acc[base + a..base + b].iter_mut().zip(line) {
                                *d += s * wt;
                            }
                        }
                        continue;
                    }
                    // The kernel's rows and columns that land inside `dest`.
                    let (j0, j1) = (
                        (r0 + m).saturating_sub(row),
                        (r1 + m).saturating_sub(row).min(n),
                    );
                    let (i0, i1) = (
                        (c0 + m).saturating_sub(col),
                        (c1 + m).saturating_sub(col).min(n),
                    );
                    if i0 >= i1 {
                        continue;
                    }
                    for j in j0..j1 {
                        let (a, b) = k.rows[j];
                        let (a, b) = (a.max(i0), b.min(i1));
                        if a >= b {
                            continue;
                        }
                        let base = (row + j - m) * w + col - m;
                        let line = &k.weights[j * n + a..j * n + b];
                        for (d, &wt) in acc[base + a..base + b].iter_mut().zip(line) {
                            *d += s * wt;
                        }
                    }
                }
            }
        });
        out.prepare(w, h);
        let reach = self.reach;
        let old: Vec<(usize, usize)> = spans.to_vec();
        for (row, span_out) in spans.iter_mut().enumerate().take(h) {
            *span_out = (0, 0);
            if row < r0 || row >= r1 {
                continue;
            }
            let (q0, q1) = (row.saturating_sub(reach), (row + reach + 1).min(h));
            let (mut a, mut b) = (usize::MAX, 0usize);
            for &(sa, sb) in &old[q0..q1] {
                if sa < sb {
                    a = a.min(sa.saturating_sub(reach));
                    b = b.max(sb + reach);
                }
            }
            let (a, b) = (a.max(c0), b.min(c1));
            if a >= b {
                continue;
            }
            out.row(row, a, b)
                .copy_from_slice(&acc[row * w + a..row * w + b]);
            *span_out = (a, b);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The kernel sums to one and is symmetric; each entry is the disc through the Gaussian,
    /// checked against a brute-force average of the Gaussian over 1.6 million points of the disc
    /// (to 1e-4 of the peak: the count's own resolution at the disc's rim is about 6e-5) and
    /// against the same quadrature on eight panels (to 1e-10: converged); without a disc it is the sampled Gaussian;
    /// for wide discs its variance is the disc's R^2 / 4 plus the Gaussian's sigma^2, to 1 %.
    /// The radius grid: a grid radius is its own nearest, the rounding stays within half a step
    /// (1/256 px up to 2 px, 0.2 % beyond), and a frame's sources share a few hundred kernels.
    #[test]
    fn radii_round_to_a_grid() {
        let mut distinct = std::collections::BTreeSet::new();
        for k in 0..200_000 {
            let r = k as f64 * 15.0 / 200_000.0;
            let g = on_grid(r);
            assert_eq!(on_grid(g), g, "r = {r}");
            assert!(
                (g - r).abs() <= (0.5 / 128.0f64).max(0.002 * r),
                "r = {r}: {g}"
            );
            distinct.insert(g.to_bits());
        }
        assert!(distinct.len() < 1000, "{} kernels", distinct.len());
    }

    #[test]
    fn the_kernel_is_the_disc_through_the_gaussian() {
        let sigma = 0.52;
        for r in [0.0, 0.3, 0.77, 2.0, 3.3, 12.0] {
            let k = compute_kernel(r, sigma);
            let n = 2 * k.m + 1;
            let sum: f64 = k.weights.iter().sum();
            assert!((sum - 1.0).abs() < 1e-12);
            let mut var_x = 0.0;
            for j in 0..n {
                for i in 0..n {
                    let w = k.weights[j * n + i];
                    assert!(
                        (w - k.weights[i * n + j]).abs() < 1e-9,
                        "transpose at r = {r}: {w} vs {}",
                        k.weights[i * n + j]
                    );
                    assert!(
                        (w - k.weights[j * n + (n - 1 - i)]).abs() < 1e-12,
                        "mirror at r = {r}"
                    );
                    let x = i as f64 - k.m as f64;
                    var_x += w * x * x;
                }
            }
            if r >= 2.0 {
                let expected = r * r / 4.0 + sigma * sigma;
                assert!(
                    (var_x / expected - 1.0).abs() < 0.01,
                    "r = {r}: variance {var_x} against {expected}"
                );
            }
        }
        // Without a disc: the sampled Gaussian within 3 sigma of the centre, normalised.
        let g0 = compute_kernel(0.0, sigma);
        let g = |i: i32, j: i32| {
            let (x, y) = (i as f64, j as f64);
            if x.hypot(y) > 3.0 * sigma {
                0.0
            } else {
                (-0.5 * (x * x + y * y) / (sigma * sigma)).exp()
            }
        };
        let total: f64 = (-2..=2).flat_map(|j| (-2..=2).map(move |i| g(i, j))).sum();
        for j in -2..=2i32 {
            for i in -2..=2i32 {
                let e = g(i, j) / total;
                assert!((g0.weights[((j + 2) * 5 + i + 2) as usize] - e).abs() < 1e-15);
            }
        }
        for r in [0.3, 2.3, 4.5] {
            let k = compute_kernel(r, sigma);
            let n = 2 * k.m + 1;
            let g = 1264;
            let mut brute = vec![0.0; n * n];
            for p in 0..g {
                for q in 0..g {
                    let x = -r + 2.0 * r * (p as f64 + 0.5) / g as f64;
                    let y = -r + 2.0 * r * (q as f64 + 0.5) / g as f64;
                    if x * x + y * y > r * r {
                        continue;
                    }
                    for j in 0..n {
                        let dy = j as f64 - k.m as f64 - y;
                        let wy = (-0.5 * (dy / sigma).powi(2)).exp();
                        for i in 0..n {
                            let dx = i as f64 - k.m as f64 - x;
                            brute[j * n + i] += wy * (-0.5 * (dx / sigma).powi(2)).exp();
                        }
                    }
                }
            }
            // The kernel stops at R + 3 sigma: the brute force over the same support.
            for (b, e) in brute.iter_mut().zip(&k.weights) {
                if *e == 0.0 {
                    *b = 0.0;
                }
            }
            let total: f64 = brute.iter().sum();
            let peak = k.weights.iter().cloned().fold(0.0, f64::max);
            let fine = compute_kernel_with(r, sigma, 8);
            for ((e, b), f) in k.weights.iter().zip(&brute).zip(&fine.weights) {
                assert!(
                    (e - b / total).abs() < 1e-4 * peak,
                    "r = {r}: {e} against {}",
                    b / total
                );
                assert!(
                    (e - f).abs() < 1e-10,
                    "r = {r}: {e} against eight panels' {f}"
                );
            }
        }
    }
}
