//! OpenCV's camera calibration (calib3d: `findChessboardCorners`, `cornerSubPix`,
//! `calibrateCameraExtended`) and its FileStorage camera files (`camera_matrix`,
//! `distortion_coefficients`, `image_width`, `image_height`), as users already have them.

use nalgebra::{Matrix3, Point2, Point3};
use opencv::core::{
    FileStorage, Mat, Point2f, Point3f, Size, TermCriteria, TermCriteria_Type, Vector,
};
use opencv::prelude::*;

use super::CvError;

/// What `calibrateCameraExtended` recovered.
#[derive(Debug, Clone, PartialEq)]
pub struct LensFit {
    /// The intrinsic matrix K (px).
    pub k: Matrix3<f64>,
    /// OpenCV's distortion coefficients (k1, k2, p1, p2, k3).
    pub distortion: Vec<f64>,
    /// RMS reprojection error over every corner of every view (px).
    pub rms_px: f64,
    /// OpenCV's standard deviations of fx, fy, cx, cy, k1, k2, p1, p2, k3 (px and dimensionless;
    /// 0 for a fixed parameter: with one focal length OpenCV reports it as fy's).
    pub std_dev: [f64; 9],
    /// Each view's RMS reprojection error (px).
    pub per_view_rms_px: Vec<f64>,
}

/// An OpenCV FileStorage camera file's contents.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredCamera {
    /// `image_width` (px).
    pub width_px: i32,
    /// `image_height` (px).
    pub height_px: i32,
    /// `camera_matrix`.
    pub k: Matrix3<f64>,
    /// `distortion_coefficients` (up to five are read; more is refused by the caller).
    pub distortion: Vec<f64>,
    /// heliotwist's own optional keys: `name`, `pixel_pitch_um`, `bit_depth`,
    /// `avg_reprojection_error`.
    pub name: Option<String>,
    /// Pixel pitch (um), when the file says.
    pub pixel_pitch_um: Option<f64>,
    /// Sensor bit depth, when the file says.
    pub bit_depth: Option<i32>,
    /// The calibration's RMS reprojection error (px), when the file says.
    pub rms_px: Option<f64>,
}

/// The frame wrapped as a `Mat` without a copy (the buffer is borrowed).
fn grey_mat<'a>(
    frame: &'a [u16],
    width: usize,
    height: usize,
    operation: &'static str,
) -> Result<opencv::boxed_ref::BoxedRef<'a, Mat>, CvError> {
    if frame.len() != width * height || width < 2 || height < 2 {
        return Err(CvError {
            operation,
            message: format!("{} samples is not a {width} x {height} frame", frame.len()),
        });
    }
    Mat::new_rows_cols_with_data(height as i32, width as i32, frame)
        .map_err(|e| CvError::from_cv(operation, e))
}

/// The inner corners of a `cols x rows` chessboard in a frame, row by row as OpenCV orders them,
/// refined with `cornerSubPix` on the frame's own 16-bit values (as 32-bit floats) in a
/// `2 half_window + 1` square window; `None` when `findChessboardCorners` does not find the board.
/// The search itself runs on an 8-bit copy stretched between the frame's darkest and brightest
/// value and halved in size (`INTER_AREA`): OpenCV's search on a full 2048 x 1536 frame can take
/// minutes on a board it does not find, and a square of 40 px or more is still found at half size.
pub fn find_chessboard_corners(
    frame: &[u16],
    width: usize,
    height: usize,
    cols: u32,
    rows: u32,
    half_window: i32,
) -> Result<Option<Vec<Point2<f64>>>, CvError> {
    let op = "findChessboardCorners";
    let err = |e| CvError::from_cv(op, e);
    let grey = grey_mat(frame, width, height, op)?;
    let (lo, hi) = frame
        .iter()
        .fold((u16::MAX, 0u16), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    let scale = 255.0 / (hi.saturating_sub(lo)).max(1) as f64;
    let mut eight = Mat::default();
    grey.convert_to(&mut eight, opencv::core::CV_8U, scale, -(lo as f64) * scale)
        .map_err(err)?;
    let mut half = Mat::default();
    opencv::imgproc::resize(
        &eight,
        &mut half,
        Size::new(0, 0),
        0.5,
        0.5,
        opencv::imgproc::INTER_AREA,
    )
    .map_err(err)?;
    let mut coarse: Vector<Point2f> = Vector::new();
    let pattern = Size::new(cols as i32, rows as i32);
    let flags = opencv::calib3d::CALIB_CB_ADAPTIVE_THRESH
        | opencv::calib3d::CALIB_CB_NORMALIZE_IMAGE
        | opencv::calib3d::CALIB_CB_FAST_CHECK;
    let found = opencv::calib3d::find_chessboard_corners(&half, pattern, &mut coarse, flags)
        .map_err(err)?;
    if !found || coarse.len() != (cols * rows) as usize {
        return Ok(None);
    }
    // Half-size pixel centres (i + 0.5) * 2 - 0.5 in the full frame.
    let mut corners: Vector<Point2f> = coarse
        .iter()
        .map(|p| Point2f::new(2.0 * p.x + 0.5, 2.0 * p.y + 0.5))
        .collect();
    let mut float = Mat::default();
    grey.convert_to(&mut float, opencv::core::CV_32F, 1.0, 0.0)
        .map_err(|e| CvError::from_cv("cornerSubPix", e))?;
    let criteria = TermCriteria::new(
        TermCriteria_Type::COUNT as i32 + TermCriteria_Type::EPS as i32,
        200,
        1e-5,
    )
    .map_err(|e| CvError::from_cv("cornerSubPix", e))?;
    opencv::imgproc::corner_sub_pix(
        &float,
        &mut corners,
        Size::new(half_window, half_window),
        Size::new(-1, -1),
        criteria,
    )
    .map_err(|e| CvError::from_cv("cornerSubPix", e))?;
    Ok(Some(
        corners
            .iter()
            .map(|p| Point2::new(p.x as f64, p.y as f64))
            .collect(),
    ))
}

/// `calibrateCameraExtended` on the views' corners (each view the board's `object` points in the
/// same order), one focal length (`CALIB_FIX_ASPECT_RATIO`: square pixels), k3 fixed at zero
/// unless `fit_k3`.
pub fn calibrate_camera(
    object: &[Point3<f64>],
    views: &[Vec<Point2<f64>>],
    width: u32,
    height: u32,
    fit_k3: bool,
) -> Result<LensFit, CvError> {
    let op = "calibrateCamera";
    let err = |e| CvError::from_cv(op, e);
    if views.len() < 3 || views.iter().any(|v| v.len() != object.len()) {
        return Err(CvError {
            operation: op,
            message: format!(
                "need at least 3 views of {} corners each, got {} views",
                object.len(),
                views.len()
            ),
        });
    }
    let board: Vector<Point3f> = object
        .iter()
        .map(|p| Point3f::new(p.x as f32, p.y as f32, p.z as f32))
        .collect();
    let mut object_points: Vector<Vector<Point3f>> = Vector::new();
    let mut image_points: Vector<Vector<Point2f>> = Vector::new();
    for v in views {
        object_points.push(board.clone());
        image_points.push(
            v.iter()
                .map(|p| Point2f::new(p.x as f32, p.y as f32))
                .collect(),
        );
    }
    let mut k =
        Mat::from_slice_2d(&[[1.0f64, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).map_err(err)?;
    let mut dist = Mat::default();
    let (mut rvecs, mut tvecs) = (Vector::<Mat>::new(), Vector::<Mat>::new());
    let (mut sd_in, mut sd_ex, mut per_view) = (Mat::default(), Mat::default(), Mat::default());
    let mut flags = opencv::calib3d::CALIB_FIX_ASPECT_RATIO;
    if !fit_k3 {
        flags |= opencv::calib3d::CALIB_FIX_K3;
    }
    let criteria = TermCriteria::new(
        TermCriteria_Type::COUNT as i32 + TermCriteria_Type::EPS as i32,
        200,
        f64::EPSILON,
    )
    .map_err(err)?;
    let rms = opencv::calib3d::calibrate_camera_extended(
        &object_points,
        &image_points,
        Size::new(width as i32, height as i32),
        &mut k,
        &mut dist,
        &mut rvecs,
        &mut tvecs,
        &mut sd_in,
        &mut sd_ex,
        &mut per_view,
        flags,
        criteria,
    )
    .map_err(err)?;
    let kv = matrix3(&k).map_err(err)?;
    let d = mat_values(&dist).map_err(err)?;
    let sd = mat_values(&sd_in).map_err(err)?;
    let mut std_dev = [0.0; 9];
    for (s, v) in std_dev.iter_mut().zip(&sd) {
        *s = *v;
    }
    Ok(LensFit {
        k: kv,
        distortion: d,
        rms_px: rms,
        std_dev,
        per_view_rms_px: mat_values(&per_view).map_err(err)?,
    })
}

fn matrix3(m: &Mat) -> opencv::Result<Matrix3<f64>> {
    let mut out = Matrix3::zeros();
    for r in 0..3 {
        for c in 0..3 {
            out[(r, c)] = *m.at_2d::<f64>(r as i32, c as i32)?;
        }
    }
    Ok(out)
}

/// Every value of a CV_64F matrix, row by row.
fn mat_values(m: &Mat) -> opencv::Result<Vec<f64>> {
    if m.empty() {
        return Ok(Vec::new());
    }
    let m = m.try_clone()?;
    Ok(m.data_typed::<f64>()?.to_vec())
}

/// Write a camera as OpenCV's FileStorage writes one (YAML, XML or JSON by the path's extension):
/// `image_width`, `image_height`, `camera_matrix` (3 x 3), `distortion_coefficients` (5 x 1), and
/// heliotwist's `name`, `pixel_pitch_um`, `bit_depth` and (when known) `avg_reprojection_error`.
pub fn write_camera_storage(path: &std::path::Path, camera: &StoredCamera) -> Result<(), CvError> {
    let op = "FileStorage (write)";
    let err = |e| CvError::from_cv(op, e);
    let name = path.to_string_lossy();
    let mut fs =
        FileStorage::new(name.as_ref(), opencv::core::FileStorage_WRITE, "").map_err(err)?;
    if !fs.is_opened().map_err(err)? {
        return Err(CvError {
            operation: op,
            message: format!("cannot open {name} for writing"),
        });
    }
    fs.write_i32("image_width", camera.width_px).map_err(err)?;
    fs.write_i32("image_height", camera.height_px)
        .map_err(err)?;
    let k = camera.k;
    let rows: [[f64; 3]; 3] = [
        [k[(0, 0)], k[(0, 1)], k[(0, 2)]],
        [k[(1, 0)], k[(1, 1)], k[(1, 2)]],
        [k[(2, 0)], k[(2, 1)], k[(2, 2)]],
    ];
    fs.write_mat("camera_matrix", &Mat::from_slice_2d(&rows).map_err(err)?)
        .map_err(err)?;
    let d: Vec<[f64; 1]> = camera.distortion.iter().map(|v| [*v]).collect();
    fs.write_mat(
        "distortion_coefficients",
        &Mat::from_slice_2d(&d).map_err(err)?,
    )
    .map_err(err)?;
    if let Some(n) = &camera.name {
        fs.write_str("name", n).map_err(err)?;
    }
    if let Some(p) = camera.pixel_pitch_um {
        fs.write_f64("pixel_pitch_um", p).map_err(err)?;
    }
    if let Some(b) = camera.bit_depth {
        fs.write_i32("bit_depth", b).map_err(err)?;
    }
    if let Some(r) = camera.rms_px {
        fs.write_f64("avg_reprojection_error", r).map_err(err)?;
    }
    fs.release().map_err(err)
}

/// Why a FileStorage camera file cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StorageError {
    /// OpenCV could not open or parse the file.
    #[error(transparent)]
    Cv(#[from] CvError),
    /// A required key is missing or malformed.
    #[error("{0} is missing or malformed")]
    MissingKey(&'static str),
}

/// Read a FileStorage camera file.
pub fn read_camera_storage(path: &std::path::Path) -> Result<StoredCamera, StorageError> {
    let op = "FileStorage (read)";
    let err = |e| CvError::from_cv(op, e);
    let name = path.to_string_lossy();
    let fs = FileStorage::new(name.as_ref(), opencv::core::FileStorage_READ, "").map_err(err)?;
    if !fs.is_opened().map_err(err)? {
        return Err(StorageError::Cv(CvError {
            operation: op,
            message: format!("cannot open {name}"),
        }));
    }
    let node = |key: &str| -> opencv::Result<Option<opencv::core::FileNode>> {
        let n = fs.get(key)?;
        Ok((!n.empty()?).then_some(n))
    };
    let (Some(w), Some(h), Some(k), Some(d)) = (
        node("image_width").map_err(err)?,
        node("image_height").map_err(err)?,
        node("camera_matrix").map_err(err)?,
        node("distortion_coefficients").map_err(err)?,
    ) else {
        for key in [
            "image_width",
            "image_height",
            "camera_matrix",
            "distortion_coefficients",
        ] {
            if node(key).map_err(err)?.is_none() {
                return Err(StorageError::MissingKey(key));
            }
        }
        unreachable!("one of the four keys is missing");
    };
    let k = k.mat().map_err(err)?;
    if k.rows() != 3 || k.cols() != 3 {
        return Err(StorageError::MissingKey("camera_matrix"));
    }
    let mut k64 = Mat::default();
    k.convert_to(&mut k64, opencv::core::CV_64F, 1.0, 0.0)
        .map_err(err)?;
    let mut d64 = Mat::default();
    d.mat()
        .map_err(err)?
        .convert_to(&mut d64, opencv::core::CV_64F, 1.0, 0.0)
        .map_err(err)?;
    Ok(StoredCamera {
        width_px: w.to_i32().map_err(err)?,
        height_px: h.to_i32().map_err(err)?,
        k: matrix3(&k64).map_err(err)?,
        distortion: mat_values(&d64).map_err(err)?,
        name: node("name")
            .map_err(err)?
            .map(|n| n.to_string())
            .transpose()
            .map_err(err)?,
        pixel_pitch_um: node("pixel_pitch_um")
            .map_err(err)?
            .map(|n| n.to_f64())
            .transpose()
            .map_err(err)?,
        bit_depth: node("bit_depth")
            .map_err(err)?
            .map(|n| n.to_i32())
            .transpose()
            .map_err(err)?,
        rms_px: node("avg_reprojection_error")
            .map_err(err)?
            .map(|n| n.to_f64())
            .transpose()
            .map_err(err)?,
    })
}
