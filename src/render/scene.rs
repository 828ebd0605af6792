//! The radiometric scene of a frame and the noiseless signal window.

use serde::{Deserialize, Serialize};

use super::defocus::Aperture;
use super::noise::SensorNoise;
use crate::camera::CameraModel;

/// The radiometric scene and the sensor settings (scenario `[render]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// Exposure time (ms).
    pub exposure_ms: f64,
    /// Membrane signal rate (DN per ms of exposure).
    pub membrane_dn_per_ms: f64,
    /// Edge tape and batten signal rate (DN/ms).
    pub tape_dn_per_ms: f64,
    /// Width of the edge tape, measured along the chord from each edge (m); 0 for no tape.
    pub edge_tape_width_m: f64,
    /// Width of the batten at the station, along the span (m); 0 for none.
    pub batten_width_m: f64,
    /// Depth of the edge scallop midway between rungs (m): the edges sag inward as
    /// [`crate::geometry::scallop_inset_m`]; 0 for straight edges (and in truth files written
    /// before it existed).
    #[serde(default)]
    pub edge_scallop_m: f64,
    /// Spacing of the rungs the scallop hangs between (m).
    #[serde(default = "thesis_rung_spacing_m")]
    pub rung_spacing_m: f64,
    /// Number of stars in the frame.
    pub stars: usize,
    /// Peak signal of a star (DN above dark).
    pub star_dn: f64,
    /// Gaussian PSF sigma (px); 0 for none.
    pub psf_sigma_px: f64,
    /// The sensor's noise model.
    pub sensor: SensorNoise,
    /// Whether to add noise (false: the noiseless signal, rounded).
    pub noise: bool,
    /// The colour filter over the pixels (none in truth files written before it existed).
    #[serde(default)]
    pub color_filter: ColorFilter,
    /// The sensor's fixed pattern: hot pixels and the pixels' response non-uniformity (none in
    /// truth files written before it existed).
    #[serde(default)]
    pub fixed_pattern: FixedPattern,
    /// The lens's aperture and focus: each part of the blade blurred by its own range
    /// ([`super::defocus`]); none, a pinhole with `psf_sigma_px` everywhere (and in truth files
    /// written before it existed).
    #[serde(default)]
    pub aperture: Option<Aperture>,
}

/// The sensor's fixed pattern, the same in every frame of one sensor (keyed by its own seed, not
/// the frame's): each pixel's response is `1 + prnu_rms z` (z a standard normal deviate of the
/// pixel), and a pixel is hot with probability `hot_pixels / pixels`, adding `hot_pixel_dn` times
/// a factor uniform in [0.5, 1.5) of dark signal. Applied to the frame's value about the dark
/// offset after the noise, so the shot noise scales with the response as the signal does (to the
/// 2 % of a 2 % non-uniformity); the stars get it too.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FixedPattern {
    /// RMS of the pixels' relative response (0: uniform).
    pub prnu_rms: f64,
    /// Expected number of hot pixels in the frame.
    pub hot_pixels: f64,
    /// A hot pixel's typical dark signal at this exposure (DN).
    pub hot_pixel_dn: f64,
    /// The pattern's seed (a property of the sensor).
    pub seed: u64,
}

impl Default for FixedPattern {
    fn default() -> Self {
        Self {
            prnu_rms: 0.0,
            hot_pixels: 0.0,
            hot_pixel_dn: 300.0,
            seed: 1,
        }
    }
}

impl FixedPattern {
    /// Whether the pattern changes any pixel.
    pub fn is_active(&self) -> bool {
        self.prnu_rms != 0.0 || self.hot_pixels > 0.0
    }
}

/// The colour filter over the sensor's pixels: none, or the NanoCam C1U's RGGB Bayer mosaic (red
/// at even rows and columns, blue at odd rows and columns, green between), each channel's
/// response to the scene's light relative to the monochrome sensor's.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", tag = "kind")]
pub enum ColorFilter {
    /// A monochrome sensor: every pixel responds as `[render]`'s rates say.
    #[default]
    Mono,
    /// An RGGB mosaic with per-channel responses.
    Rggb {
        /// Red's response (relative).
        red: f64,
        /// Green's.
        green: f64,
        /// Blue's.
        blue: f64,
    },
}

impl ColorFilter {
    /// The response of pixel (u, v) (column, row).
    #[inline]
    pub fn gain(&self, u: usize, v: usize) -> f64 {
        match *self {
            Self::Mono => 1.0,
            Self::Rggb { red, green, blue } => match (v % 2, u % 2) {
                (0, 0) => red,
                (1, 1) => blue,
                _ => green,
            },
        }
    }
}

impl Scene {
    /// Membrane signal (DN above dark).
    pub fn membrane_dn(&self) -> f64 {
        self.membrane_dn_per_ms * self.exposure_ms
    }
    /// Tape signal (DN above dark).
    pub fn tape_dn(&self) -> f64 {
        self.tape_dn_per_ms * self.exposure_ms
    }
    /// The Gaussian part of the PSF (px) through `camera`: `psf_sigma_px`, and with an aperture
    /// its diffraction core added in quadrature.
    pub fn gaussian_sigma_px(&self, camera: &CameraModel) -> f64 {
        match &self.aperture {
            Some(a) => self.psf_sigma_px.hypot(a.diffraction_sigma_px(camera)),
            None => self.psf_sigma_px,
        }
    }
}

impl Scene {
    /// The default scene of heliotwist's frames (the scenario's `[render]` defaults): 10 ms
    /// exposure, membrane 58 DN/ms (about 600 DN in the frame), tape 88 DN/ms, a 5 cm batten at the
    /// station and no edge tape, no stars, a 0.5 px PSF, 10 e-/DN, 2 DN read noise, 20 DN dark
    /// offset, with noise; `max_dn` is the camera's largest value.
    pub fn thesis(max_dn: u16) -> Self {
        Self {
            exposure_ms: 10.0,
            membrane_dn_per_ms: 58.0,
            tape_dn_per_ms: 88.0,
            edge_tape_width_m: 0.0,
            batten_width_m: 0.05,
            edge_scallop_m: 0.0,
            rung_spacing_m: thesis_rung_spacing_m(),
            stars: 0,
            star_dn: 400.0,
            psf_sigma_px: 0.5,
            color_filter: ColorFilter::Mono,
            sensor: SensorNoise {
                gain_e_per_dn: 10.0,
                read_noise_dn: 2.0,
                dark_offset_dn: 20.0,
                max_dn,
            },
            noise: true,
            fixed_pattern: FixedPattern::default(),
            aperture: None,
        }
    }
}

/// The thesis blade's rung spacing: 200 m over 19 elements.
fn thesis_rung_spacing_m() -> f64 {
    200.0 / 19.0
}

/// The noiseless, blurred signal (DN above dark) over the window that holds the blade.
#[derive(Debug, Clone)]
pub struct SignalWindow {
    /// First column.
    pub x0: i64,
    /// First row.
    pub y0: i64,
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// Row-major signal (DN above dark).
    pub signal: Vec<f64>,
    /// Per row, the column range outside which the signal is zero.
    pub spans: Vec<std::ops::Range<usize>>,
}
