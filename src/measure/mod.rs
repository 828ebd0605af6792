//! Measurement of the differential twist from camera frames (thesis ch. 4).
//!
//! OpenCV is reached only through [`cv`], which takes and returns the crate's own types (slices of
//! [`nalgebra::Point2`], plain structs), never `opencv::core::Mat`.

pub mod cv;
