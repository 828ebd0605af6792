//! Synthetic NanoCam frames of the coned, twisted blade, with ground truth.
//!
//! # The scene
//!
//! * The membrane: a diffuse fraction of the sunlit aluminised film, `membrane_dn_per_ms` times the
//!   exposure (default 58 DN/ms x 10 ms = 580 DN above the dark level, about 600 DN in the frame).
//! * Edge markings a real blade could carry: a batten of reflective tape `batten_width_m` wide
//!   across the chord at the sensing station (default 5 cm), and optionally tape `edge_tape_width_m`
//!   wide along the leading and trailing edges (default off: at large twist its inner boundary comes
//!   within a pixel of the edge and biases the edge fit; docs/validation.md).
//! * A black sky at the dark offset, optional stars (off by default). The Sun is outside the view:
//!   the camera looks along the span, nearly edge-on to the sail, and the Sun is on the sail's normal
//!   side; no Sun is rendered.
//!
//! # Geometry to a hundredth of a pixel
//!
//! The membrane and the markings are polygons in the image: each edge curve is sampled at spans
//! uniformly spaced in `1/r` (so each segment spans about the same image length), projected with the
//! camera model, and rasterised with exact area coverage ([`raster`]). A straight edge's rendered
//! profile therefore puts its 50 % crossing where the geometry says, to the polygon's own accuracy
//! (a test checks 0.01 px); the Gaussian PSF is symmetric and does not move it.
//!
//! # The sensor
//!
//! The noiseless signal is blurred by a Gaussian PSF (`psf_sigma_px`, 0.5 px), then each pixel gets
//! the dark offset, shot noise (variance signal / gain) and read noise, and is rounded and clipped to
//! 10 bits ([`noise`]). A seed gives the same frame bit for bit. Only a window around the blade is
//! rendered in full; the rest of the frame is sky, drawn from a table.

pub mod defocus;
pub mod encoding;
pub mod filtered;
pub mod frame;
pub mod noise;
mod outline;
mod pattern;
pub mod polygons;
pub mod psf;
pub mod raster;
pub mod rect;
pub mod renderer;
pub mod scene;
pub mod starfield;
pub mod target;
pub mod truth;

pub use defocus::Aperture;
pub use frame::{preview, Frame};
pub use psf::blur;
pub use renderer::{render_calibration_frame, render_frame, render_signal, Rect, Renderer};
pub use scene::{FixedPattern, Scene, SignalWindow};
