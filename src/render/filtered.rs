//! Frames made another way: the blade's signal on a supersampled grid, blurred by the optics
//! there, and each pixel reconstructed from its neighbourhood by a path tracer's pixel filter.
//!
//! The renderer of [`super::renderer`] integrates the blade's exact coverage over each pixel's
//! square (an ideal box pixel), then blurs by the Gaussian PSF. A path tracer instead sums radiance
//! samples weighted by a reconstruction filter centred on the pixel: a box, a Blackman-Harris
//! window 1.5 px wide (Blender's Cycles default), Mitchell-Netravali with B = C = 1/3 over a radius
//! of 2 px (pbrt's), a truncated Gaussian (pbrt's, sigma 0.5 px over a radius of 1.5 px). The
//! measurement knows none of these: it assumes a box pixel and measures the blur. Frames from here
//! test what the measurement's sigma claims on frames whose pixel response it did not assume.
//!
//! The samples: the camera scaled `supersample` times (every pixel `s x s` sub-pixels, the
//! principal point moved with the grid, the distortion unchanged in normalised coordinates), the
//! blade's exact coverage of each sub-pixel, blurred there by the PSF scaled with it. A pixel's
//! value is the filter-weighted mean of the sub-pixels whose centres fall in its support, then the
//! sensor's noise (its own counter-based stream) and rounding. No stars and no fixed pattern.

use super::frame::Frame;
use super::noise::{counter_bits, normal_from_bits};
use super::scene::Scene;
use super::Renderer;
use crate::camera::MountedCamera;
use crate::geometry::DeformedBlade;
use crate::validate::Named;

/// A path tracer's pixel reconstruction filter (separable: the weight of an offset (x, y) px is
/// `w(x) w(y)`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PixelFilter {
    /// Every sub-pixel inside the pixel's square weighs the same (the renderer's own pixel,
    /// sampled instead of integrated).
    Box,
    /// Blackman-Harris window 1.5 px wide (Cycles).
    BlackmanHarris,
    /// Mitchell-Netravali, B = C = 1/3, radius 2 px (pbrt); negative lobes.
    Mitchell,
    /// Gaussian, sigma 0.5 px, truncated at 1.5 px and shifted to zero there (pbrt).
    Gaussian,
}

impl Named for PixelFilter {
    const NAMES: &'static [(&'static str, Self)] = &[
        ("box", Self::Box),
        ("blackman-harris", Self::BlackmanHarris),
        ("mitchell", Self::Mitchell),
        ("gaussian", Self::Gaussian),
    ];
}

impl PixelFilter {
    /// The filter's half-width (px): beyond it the weight is zero.
    pub fn radius_px(self) -> f64 {
        match self {
            Self::Box => 0.5,
            Self::BlackmanHarris => 0.75,
            Self::Mitchell => 2.0,
            Self::Gaussian => 1.5,
        }
    }

    /// The one-dimensional weight at an offset of `x` px from the pixel's centre.
    pub fn weight(self, x: f64) -> f64 {
        let r = self.radius_px();
        if x.abs() > r {
            return 0.0;
        }
        match self {
            Self::Box => 1.0,
            Self::BlackmanHarris => {
                let t = std::f64::consts::TAU * (x / (2.0 * r) + 0.5);
                0.35875 - 0.48829 * t.cos() + 0.14128 * (2.0 * t).cos() - 0.01168 * (3.0 * t).cos()
            }
            Self::Mitchell => {
                // Mitchell1D on [-2, 2] (pbrt: the offset scaled by 2 / radius).
                let (b, c) = (1.0 / 3.0, 1.0 / 3.0);
                let t = (2.0 * x / r).abs();
                if t > 1.0 {
                    ((-b - 6.0 * c) * t.powi(3)
                        + (6.0 * b + 30.0 * c) * t * t
                        + (-12.0 * b - 48.0 * c) * t
                        + (8.0 * b + 24.0 * c))
                        / 6.0
                } else {
                    ((12.0 - 9.0 * b - 6.0 * c) * t.powi(3)
                        + (-18.0 + 12.0 * b + 6.0 * c) * t * t
                        + (6.0 - 2.0 * b))
                        / 6.0
                }
            }
            Self::Gaussian => {
                let g = |x: f64| (-0.5 * x * x / 0.25).exp();
                (g(x) - g(r)).max(0.0)
            }
        }
    }
}

/// Why a filtered frame cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FilteredError {
    /// The supersampling factor is outside 1..=16.
    #[error("supersample = {0}: allowed 1 to 16 sub-pixels per pixel side")]
    Supersample(usize),
}

/// The camera with every pixel split into `s x s` sub-pixels (sub-pixel centres at integers, as
/// every pixel grid here).
fn supersampled(camera: &MountedCamera, s: f64) -> MountedCamera {
    let mut fine = camera.clone();
    let m = &mut fine.model;
    m.fx *= s;
    m.fy *= s;
    m.cx = (m.cx + 0.5) * s - 0.5;
    m.cy = (m.cy + 0.5) * s - 0.5;
    m.width_px = (m.width_px as f64 * s) as u32;
    m.height_px = (m.height_px as f64 * s) as u32;
    m.pixel_pitch_um /= s;
    fine
}

/// Render a frame of the blade as a path tracer with `filter` would (see the module's doc), from
/// `supersample x supersample` sub-pixels per pixel; the noise keyed by `seed`.
pub fn render_filtered(
    camera: &MountedCamera,
    blade: &DeformedBlade,
    scene: &Scene,
    station_m: f64,
    seed: u64,
    filter: PixelFilter,
    supersample: usize,
) -> Result<Frame, FilteredError> {
    if !(1..=16).contains(&supersample) {
        return Err(FilteredError::Supersample(supersample));
    }
    let s = supersample as f64;
    let (w, h) = (camera.model.width_px, camera.model.height_px);
    let mut frame = Frame::new(w, h);
    let mut fine_scene = *scene;
    fine_scene.psf_sigma_px *= s;
    let signal = Renderer::new().signal(&supersampled(camera, s), blade, &fine_scene, station_m);
    // Each pixel's signal (DN above dark), zero where no sub-pixel of the blade reaches.
    let mut dn = vec![0.0; w as usize * h as usize];
    if let Some(win) = signal {
        // The sub-pixels along one axis that a pixel's filter reaches, with their weights: offsets
        // (sub-pixel centre - pixel centre) in px are (k - (s - 1) / 2) / s for k in the range.
        let reach = (filter.radius_px() * s + s / 2.0).ceil() as i64;
        let taps: Vec<(i64, f64)> = (-reach..reach + s as i64)
            .map(|k| (k, filter.weight((k as f64 - (s - 1.0) / 2.0) / s)))
            .filter(|&(_, wt)| wt != 0.0)
            .collect();
        let norm: f64 = taps.iter().map(|t| t.1).sum::<f64>().powi(2);
        let sub = |x: i64, y: i64| -> f64 {
            let (c, r) = (x - win.x0, y - win.y0);
            if c < 0 || r < 0 || c >= win.width as i64 || r >= win.height as i64 {
                return 0.0;
            }
            win.signal[r as usize * win.width + c as usize]
        };
        // The pixels whose support meets the window.
        let px_range = |lo: i64, n: usize, max: u32| {
            let a = ((lo - reach - s as i64) as f64 / s).floor().max(0.0) as i64;
            let b = (((lo + n as i64 + reach) as f64 / s).ceil() as i64).min(max as i64);
            a..b
        };
        for v in px_range(win.y0, win.height, h) {
            for u in px_range(win.x0, win.width, w) {
                let (fx0, fy0) = (u * supersample as i64, v * supersample as i64);
                let mut acc = 0.0;
                for &(ky, wy) in &taps {
                    for &(kx, wx) in &taps {
                        acc += wx * wy * sub(fx0 + kx, fy0 + ky);
                    }
                }
                dn[v as usize * w as usize + u as usize] = acc / norm;
            }
        }
    }
    let sensor = scene.sensor;
    for (i, (px, &signal)) in frame.iter_mut().zip(&dn).enumerate() {
        *px = if scene.noise {
            sensor.sample_with(
                signal,
                normal_from_bits(counter_bits(seed, STREAM_FILTERED, i as u64)),
            )
        } else {
            sensor.quantise(sensor.dark_offset_dn + signal)
        };
    }
    Ok(frame)
}

/// The noise stream of a filtered frame (the renderer's own are 1 to 3).
const STREAM_FILTERED: u64 = 4;

#[cfg(test)]
mod tests {
    use super::*;

    /// Each filter's weights over a fine grid of offsets integrate to what its closed form does:
    /// the box to 1, Blackman-Harris to 0.35875 of its width (the window's mean), Mitchell to 1
    /// (a cubic partition of unity over its scaled support), the shifted Gaussian to its
    /// truncated integral less the shift.
    #[test]
    fn filters_integrate_to_their_closed_forms() {
        let integral = |f: PixelFilter| {
            let n = 200_000;
            let r = f.radius_px();
            let dx = 2.0 * r / n as f64;
            (0..n)
                .map(|i| f.weight(-r + (i as f64 + 0.5) * dx) * dx)
                .sum::<f64>()
        };
        assert!((integral(PixelFilter::Box) - 1.0).abs() < 1e-9);
        assert!((integral(PixelFilter::BlackmanHarris) - 0.35875 * 1.5).abs() < 1e-9);
        // Mitchell's 1-D kernel integrates to 1 over [-2, 2] in its own units; scaled by r / 2.
        assert!((integral(PixelFilter::Mitchell) - 1.0).abs() < 1e-9);
        let erf_part =
            0.5 * (2.0 * std::f64::consts::PI).sqrt() * libm_erf(1.5 / (0.5 * 2f64.sqrt()));
        let shift = (-0.5 * 2.25 / 0.25f64).exp() * 3.0;
        assert!((integral(PixelFilter::Gaussian) - (erf_part - shift)).abs() < 1e-6);
    }

    /// erf by its series (enough terms for |x| < 3).
    fn libm_erf(x: f64) -> f64 {
        let mut sum = 0.0;
        let mut term = x;
        for n in 0..80 {
            sum += term / (2 * n + 1) as f64;
            term *= -x * x / (n + 1) as f64;
        }
        2.0 / std::f64::consts::PI.sqrt() * sum
    }

    #[test]
    fn a_supersample_outside_its_range_is_refused() {
        let err = FilteredError::Supersample(0).to_string();
        assert!(
            err.contains("supersample = 0") && err.contains("1 to 16"),
            "{err}"
        );
    }
}
