//! The lens calibrated as labs calibrate cameras: a planar chessboard seen in several views, its
//! inner corners found and refined by OpenCV, and `calibrateCamera`'s intrinsics, which
//! [`crate::camera::storage::save_camera`] writes as a camera file.

use nalgebra::Point2;
use serde::Serialize;

use crate::camera::{CameraFileError, CameraModel, Distortion, Intrinsics};
use crate::cv::calib;
use crate::cv::CvError;
use crate::render::target::Checkerboard;
use crate::render::Frame;
use crate::validate::ErrorKind;

/// Half the side of `cornerSubPix`'s search window (px): the window is 23 x 23 px, inside one
/// square at the sizes `render-target`'s default views give (50-70 px) and the usual lab setups.
pub const SUB_PIX_HALF_WINDOW_PX: i32 = 11;

/// Why a lens calibration cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum LensError {
    /// Too few frames show the whole board.
    #[error("the board was found in {found} of {total} frame(s); calibration needs at least 3 (missing: {missing})")]
    TooFewViews {
        /// Views where the board was found.
        found: usize,
        /// Views given.
        total: usize,
        /// The frames where it was not.
        missing: String,
    },
    /// OpenCV failed.
    #[error(transparent)]
    Cv(#[from] CvError),
    /// The camera file is wrong.
    #[error(transparent)]
    Camera(#[from] CameraFileError),
}

impl LensError {
    /// Frames without the board are the user's; OpenCV failing is the run's.
    pub fn kind(&self) -> ErrorKind {
        match self {
            Self::TooFewViews { .. } | Self::Camera(_) => ErrorKind::UserInput,
            Self::Cv(e) => e.kind(),
        }
    }
}

/// One frame's part in a calibration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ViewResult {
    /// The frame's name (its path).
    pub frame: String,
    /// Whether the board was found.
    pub found: bool,
    /// The view's RMS reprojection error (px), when found.
    pub rms_px: Option<f64>,
}

/// OpenCV's standard deviations of the calibrated intrinsics (`stdDeviationsIntrinsics`; 0 for a
/// parameter held fixed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IntrinsicSigmas {
    /// The one focal length (square pixels) (px).
    pub focal_length_px: f64,
    /// Principal point x (px).
    pub cx_px: f64,
    /// Principal point y (px).
    pub cy_px: f64,
    /// k1.
    pub k1: f64,
    /// k2.
    pub k2: f64,
    /// p1.
    pub p1: f64,
    /// p2.
    pub p2: f64,
    /// k3.
    pub k3: f64,
}

/// A lens calibration's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LensCalibration {
    /// The calibrated camera (pitch and bit depth from the nominal one).
    pub camera: CameraModel,
    /// RMS reprojection error over every corner (px).
    pub rms_px: f64,
    /// OpenCV's standard deviations of the intrinsics.
    pub sigma: IntrinsicSigmas,
    /// Each frame's part.
    pub views: Vec<ViewResult>,
    /// The corners found, per found view (px), for a caller checking them against a truth.
    #[serde(skip)]
    pub corners_px: Vec<Vec<Point2<f64>>>,
}

/// Calibrate the lens from frames of `board`: find and refine the corners in each (frames without
/// the whole board are skipped and reported), then `calibrateCamera` with square pixels and k3
/// fixed at zero unless `fit_k3`. `nominal` gives the pitch, bit depth and name.
pub fn calibrate_lens(
    frames: &[(String, Frame)],
    board: &Checkerboard,
    nominal: &CameraModel,
    fit_k3: bool,
) -> Result<LensCalibration, LensError> {
    let mut views = Vec::new();
    let mut corners = Vec::new();
    for (name, frame) in frames {
        let found = calib::find_chessboard_corners(
            frame.as_raw(),
            frame.width() as usize,
            frame.height() as usize,
            board.inner_cols,
            board.inner_rows,
            SUB_PIX_HALF_WINDOW_PX,
        )?;
        views.push(ViewResult {
            frame: name.clone(),
            found: found.is_some(),
            rms_px: None,
        });
        corners.extend(found);
    }
    if corners.len() < 3 {
        let missing: Vec<&str> = views
            .iter()
            .filter(|v| !v.found)
            .map(|v| v.frame.as_str())
            .collect();
        return Err(LensError::TooFewViews {
            found: corners.len(),
            total: frames.len(),
            missing: missing.join(", "),
        });
    }
    let fit = calib::calibrate_camera(
        &board.corners_in_board(),
        &corners,
        nominal.width_px,
        nominal.height_px,
        fit_k3,
    )?;
    let mut per_view = fit.per_view_rms_px.iter();
    for v in views.iter_mut().filter(|v| v.found) {
        v.rms_px = per_view.next().copied();
    }
    let camera = CameraModel::from_intrinsics(
        Intrinsics {
            name: format!("{} (calibrated from {} views)", nominal.name, corners.len()),
            fx: fit.k[(0, 0)],
            fy: fit.k[(1, 1)],
            cx: fit.k[(0, 2)],
            cy: fit.k[(1, 2)],
            width_px: nominal.width_px,
            height_px: nominal.height_px,
            pixel_pitch_um: nominal.pixel_pitch_um,
            bit_depth: nominal.bit_depth,
            distortion: Distortion::from_opencv(&fit.distortion),
        },
        "calibrateCamera's result",
    )?;
    let sd = fit.std_dev;
    Ok(LensCalibration {
        camera,
        rms_px: fit.rms_px,
        sigma: IntrinsicSigmas {
            focal_length_px: sd[0].max(sd[1]),
            cx_px: sd[2],
            cy_px: sd[3],
            k1: sd[4],
            k2: sd[5],
            p1: sd[6],
            p2: sd[7],
            k3: sd[8],
        },
        views,
        corners_px: corners,
    })
}
