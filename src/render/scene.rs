//! The radiometric scene of a frame and the noiseless signal window.

use serde::{Deserialize, Serialize};

use super::noise::SensorNoise;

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
