//! Measurement of the differential twist from camera frames (thesis ch. 4).
//!
//! [`Measurer::measure`] takes a frame and returns `Result<`[`TwistMeasurement`]`, `[`Rejection`]`>`.
//! The method is in [`pipeline`], which runs the stages in order; the [`Measurer`] itself, its
//! tuning and its model of where the edges lie are in [`model`]. The stages read the model and
//! return values: [`edges`] (sub-pixel edge points, outliers), [`fit`] (the blade model's
//! residuals and Jacobian, solved by [`lm`]'s Levenberg-Marquardt), [`sigma`] (the twist's
//! standard error propagated from the sensor's noise model), [`locking`] (the locator's
//! pixel-phase bias), the scallop and [`occlusion`] tests, and [`search`] (the whole-region
//! fallback); [`window`] says which pixels a measurement from a prior reads and measures reading
//! only those (the closed loop renders just them). Below them all are the shared types (`Edge`,
//! the fitted parameters, the profile step, [`SigmaMethod`]) and [`sample`] (the one bilinear
//! sampler): no file of `measure/` imports one that imports it back (`tests/architecture.rs`).
//! OpenCV is reached only through [`crate::cv`], which takes and returns plain values (slices of
//! [`nalgebra::Point2`], plain structs), never `opencv::core::Mat`. Calibration (the mount, the
//! star field, the lens, dark and flat frames) is [`crate::calibrate`]'s.
//!
//! # Example
//!
//! ```
//! use heliotwist::camera::{mount::CameraMount, CameraModel, MountedCamera};
//! use heliotwist::geometry::{BladeGeometry, Coning, DeformedBlade, TwistProfile};
//! use heliotwist::measure::Measurer;
//! use heliotwist::render::{render_frame, Scene};
//!
//! let camera = MountedCamera {
//!     model: CameraModel::nanocam_c1u(),
//!     mount: CameraMount { offset_m: 0.2, tilt_rad: (-2.35f64).to_radians(), roll_rad: 0.0, yaw_rad: 0.0 },
//! };
//! let coning = Coning {
//!     solar_pressure_pa: 9.23e-7,
//!     thickness_m: 2.5e-6,
//!     density_kg_m3: 1500.0,
//!     spin_rate_rad_s: std::f64::consts::PI / 90.0,
//!     span_m: 200.0,
//!     tip_tension_n_per_m: 0.0,
//! };
//! let geometry = BladeGeometry { elements: 51, chord_m: 0.75, coning };
//! // A 10 deg collective profile: 10 (2 xi - xi^2) deg, 4.57 deg at the 52.63 m station.
//! let blade = DeformedBlade::from_profile(&geometry, TwistProfile::Collective, 10f64.to_radians());
//! let scene = Scene::thesis(camera.model.max_dn());
//! let frame = render_frame(&camera, &blade, &scene, 52.63, 1);
//! let measured = Measurer::new(camera, 0.75, coning, 52.63).measure(&frame, None).unwrap();
//! let truth = blade.twist_at(52.63);
//! assert!((truth.to_degrees() - 4.57).abs() < 0.01);
//! assert!((measured.differential_twist_rad - truth).abs().to_degrees() < 0.05);
//! ```

// The leaves: the shared vocabulary, the sampler, the results, the solver.
pub mod estimate;
pub mod lm;
pub mod sample;
mod types;
// The measurer and its model of the edges.
pub mod model;
pub mod reads;
// The stages, each reading the model.
pub mod edges;
pub mod fit;
pub mod locking;
pub mod occlusion;
mod scallop;
pub mod search;
pub mod sigma;
pub mod systematic;
// The pipeline that runs the stages in order, and the windowed measurement built on it.
pub mod pipeline;
pub mod window;
// Apart from the pipeline: the Cramer-Rao bound, the intensity fit, a Bayer mosaic made mono.
pub mod crlb;
pub mod intensity;
pub mod mosaic;
pub mod video;

pub use estimate::{
    IntensityFailure, IntensityFit, IntensityOutcome, InvalidReason, MeasureReport, MeasureResult,
    Prior, Quality, Rejection, StationReport, TwistMeasurement, WrongSize,
};
pub use model::{MeasureConfig, Measurer};
pub use types::{IntensityModel, SigmaMethod, TwistEstimator};

/// Why a frame file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum FrameReadError {
    /// The file could not be opened or decoded.
    #[error("cannot read frame {path}: {message}")]
    Decode {
        /// The file.
        path: std::path::PathBuf,
        /// The decoder's message.
        message: String,
    },
    /// The image is not a single-channel frame.
    #[error("frame {path} is {color:?}; expected a single-channel (grey) 16-bit or 8-bit image")]
    NotGrey {
        /// The file.
        path: std::path::PathBuf,
        /// Its colour type.
        color: image::ColorType,
    },
    /// A raw frame that is not the camera's (its length, a value beyond 10 bits).
    #[error("frame {path}: {error}")]
    Encoding {
        /// The file.
        path: std::path::PathBuf,
        /// What is wrong with it.
        error: crate::render::encoding::EncodingError,
    },
    /// An extension no encoding has.
    #[error("frame {path}: unknown extension (allowed: {allowed})")]
    Extension {
        /// The file.
        path: std::path::PathBuf,
        /// The extensions read.
        allowed: &'static str,
    },
}

impl FrameReadError {
    /// A frame file is the user's: every case is theirs to fix.
    pub fn kind(&self) -> crate::validate::ErrorKind {
        crate::validate::ErrorKind::UserInput
    }
}

/// Read a frame file as the camera delivers it, by its extension
/// ([`crate::render::encoding::FrameEncoding`]): a 16-bit grey PNG of the sensor's values (8-bit
/// grey is taken on the 8-bit scale, as a JPEG), RAW10 packed or in a 16-bit container (no
/// header: the camera's `width` x `height`), or the camera's 8-bit JPEG, put back on the sensor's
/// scale of `max_dn`.
pub fn read_camera_frame(
    path: &std::path::Path,
    width: u32,
    height: u32,
    max_dn: u16,
) -> Result<crate::render::Frame, FrameReadError> {
    use crate::render::encoding::{from_8bit, from_raw16, unpack_raw10, FrameEncoding};
    let encoding = FrameEncoding::of_path(path).ok_or_else(|| FrameReadError::Extension {
        path: path.to_path_buf(),
        allowed: FrameEncoding::EXTENSIONS,
    })?;
    let raw = |decode: fn(&[u8], u32, u32) -> Result<_, _>| {
        let bytes = std::fs::read(path).map_err(|e| FrameReadError::Decode {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        decode(&bytes, width, height).map_err(|error| FrameReadError::Encoding {
            path: path.to_path_buf(),
            error,
        })
    };
    match encoding {
        FrameEncoding::Raw10Packed => raw(unpack_raw10),
        FrameEncoding::Raw10Unpacked => raw(from_raw16),
        FrameEncoding::Png | FrameEncoding::Jpeg => match open_grey(path)? {
            Grey::Sixteen(f) => Ok(f),
            Grey::Eight(f) => Ok(from_8bit(&f, max_dn)),
        },
    }
}

/// A decoded grey image file, at its own bit depth.
enum Grey {
    Sixteen(crate::render::Frame),
    Eight(image::GrayImage),
}

/// Decode a PNG or JPEG file as a grey image; colour images and undecodable files are errors.
fn open_grey(path: &std::path::Path) -> Result<Grey, FrameReadError> {
    let img = image::open(path).map_err(|e| FrameReadError::Decode {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    match img {
        image::DynamicImage::ImageLuma16(f) => Ok(Grey::Sixteen(f)),
        image::DynamicImage::ImageLuma8(f) => Ok(Grey::Eight(f)),
        other => Err(FrameReadError::NotGrey {
            path: path.to_path_buf(),
            color: other.color(),
        }),
    }
}

/// Read a frame file (a 16-bit grey PNG holding the sensor's values; 8-bit grey is accepted and
/// widened). Colour images and undecodable files are errors.
pub fn read_frame(path: &std::path::Path) -> Result<crate::render::Frame, FrameReadError> {
    Ok(match open_grey(path)? {
        Grey::Sixteen(f) => f,
        Grey::Eight(f) => image::DynamicImage::ImageLuma8(f).into_luma16(),
    })
}

/// The thesis's camera, mount, blade and station for the module's unit tests (the scenario's
/// defaults, which `measure` may not import; the module example above builds the same).
#[cfg(test)]
pub(crate) fn thesis_measurer() -> Measurer {
    use crate::geometry::Coning;
    let camera = crate::camera::thesis_camera();
    let coning = Coning {
        solar_pressure_pa: 9.23e-7,
        thickness_m: 2.5e-6,
        density_kg_m3: 1500.0,
        spin_rate_rad_s: std::f64::consts::PI / 90.0,
        span_m: 200.0,
        tip_tension_n_per_m: 0.0,
    };
    Measurer::new(camera, 0.75, coning, 52.63)
}
