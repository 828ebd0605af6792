//! Calibration: what a flight or lab team measures once, before the per-frame pipeline
//! ([`crate::measure`]) runs on every frame with it.
//!
//! * [`mount`]: the camera's roll, yaw and tilt on its mount from frames of a blade in a known
//!   state (`heliotwist calibrate`);
//! * [`stars`]: the same from a frame of the star field and its catalog
//!   (`heliotwist calibrate-stars`);
//! * [`lens`]: the lens's intrinsics and distortion from chessboard views through OpenCV
//!   (`heliotwist calibrate-lens`), written by [`crate::camera::storage::save_camera`];
//! * [`flat`]: dark-frame and flat-field correction of a frame (`measure --dark --flat`).
//!
//! Each writes what it finds as values the scenario or the camera file takes; none is called from
//! the per-frame path.

pub mod flat;
pub mod lens;
pub mod mount;
pub mod stars;
