//! Measurement of the differential twist from camera frames (thesis ch. 4).
//!
//! OpenCV is reached only through [`cv`], which takes and returns the crate's own types (slices of
//! [`nalgebra::Point2`], plain structs), never `opencv::core::Mat`.

pub mod cv;
pub mod pipeline;

pub use pipeline::{InvalidReason, MeasureConfig, Measurer, Prior, Quality, TwistEstimate};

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
}

/// Read a frame file (a 16-bit grey PNG holding the sensor's values; 8-bit grey is accepted and
/// widened). Colour images and undecodable files are errors.
pub fn read_frame(path: &std::path::Path) -> Result<crate::render::Frame, FrameReadError> {
    let img = image::open(path).map_err(|e| FrameReadError::Decode {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    match img {
        image::DynamicImage::ImageLuma16(f) => Ok(f),
        image::DynamicImage::ImageLuma8(f) => Ok(image::DynamicImage::ImageLuma8(f).into_luma16()),
        other => Err(FrameReadError::NotGrey {
            path: path.to_path_buf(),
            color: other.color(),
        }),
    }
}
