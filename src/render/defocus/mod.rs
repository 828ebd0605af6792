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
//! (`kernel::compute_kernel`); kernels are cached per radius on a grid of 1/128 px (1/256 of the radius
//! beyond 2 px). This is a scatter, so it is the source's depth that sets the blur, as in a lens.
//! The Gaussian's sampling is the reason `psf_sigma_px` must stay at 0.3 px or more with a focus.
//!
//! Each pixel sums its sources in row-major order whatever the window, so a window of the frame
//! comes out bit for bit as the whole frame's pixels; a window takes the sources within the reach
//! of the discs near its own rows (`Defocus::reach_over_rows`), not the whole blade's widest.

mod depth;
mod kernel;

use serde::{Deserialize, Serialize};

use super::psf::Sparse;
use crate::camera::MountedCamera;
use crate::geometry::DeformedBlade;
use depth::DepthField;
use kernel::{grid_index, kernel_at, on_grid, with_kernels, SIGMAS};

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

/// The defocus of one frame: the depth field, the disc's scale and the focus.
#[derive(Debug, Clone)]
pub(super) struct Defocus {
    field: DepthField,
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
