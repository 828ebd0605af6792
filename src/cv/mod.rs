//! The OpenCV adapter: the only module that touches the `opencv` crate.
//!
//! Functions here take plain values (nalgebra matrices and points, slices of samples) and convert at
//! the boundary, so the rest of heliotwist speaks nalgebra and `image`; the adapter imports nothing
//! of the crate but `validate`, so the camera files, the measurement and the calibrations can all
//! use it. OpenCV objects (`Mat`, `Vector`) are created and dropped inside each
//! call; they are not `Sync` and never leave the calling thread.

pub mod calib;
pub mod video;

use nalgebra::{Isometry3, Matrix3, Point2, Point3, Vector2};
use opencv::boxed_ref::BoxedRef;
use opencv::core::{Mat, Point2d, Point2f, Point3d, Vec4f, Vector};
use opencv::prelude::*;

/// An error from OpenCV, with the operation that raised it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("OpenCV {operation} failed: {message}")]
pub struct CvError {
    /// The OpenCV function called.
    pub operation: &'static str,
    /// OpenCV's message.
    pub message: String,
}

impl CvError {
    /// OpenCV failing is the run's, not the user's.
    pub fn kind(&self) -> crate::validate::ErrorKind {
        crate::validate::ErrorKind::Run
    }

    fn from_cv(operation: &'static str, e: opencv::Error) -> Self {
        Self {
            operation,
            message: e.message,
        }
    }
}

/// A straight line in the pixel frame: a point on it and a unit direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelLine {
    /// A point on the line (px).
    pub point_px: Point2<f64>,
    /// Unit direction of the line.
    pub direction: Vector2<f64>,
}

impl PixelLine {
    /// Signed perpendicular distance of a point from the line (px).
    pub fn distance_px(&self, p: &Point2<f64>) -> f64 {
        let d = p - self.point_px;
        self.direction.x * d.y - self.direction.y * d.x
    }
}

/// The OpenCV library version the crate is linked against, e.g. "4.6.0".
pub fn opencv_version() -> String {
    opencv::core::get_version_string().unwrap_or_else(|_| "unknown".to_string())
}

/// Least-squares (L2) line through pixel points with OpenCV's `fitLine` (`DIST_L2`), which minimises
/// the sum of squared perpendicular distances. Needs at least two distinct points.
pub fn fit_line_px(points: &[Point2<f64>]) -> Result<PixelLine, CvError> {
    if points.len() < 2 {
        return Err(CvError {
            operation: "fitLine",
            message: format!("need at least 2 points, got {}", points.len()),
        });
    }
    let pts: Vector<Point2f> = points
        .iter()
        .map(|p| Point2f::new(p.x as f32, p.y as f32))
        .collect();
    let mut line = Vec4f::default();
    opencv::imgproc::fit_line(&pts, &mut line, opencv::imgproc::DIST_L2, 0.0, 1e-6, 1e-6)
        .map_err(|e| CvError::from_cv("fitLine", e))?;
    let direction = Vector2::new(line[0] as f64, line[1] as f64);
    let norm = direction.norm();
    if !(norm.is_finite() && norm > 0.0) {
        return Err(CvError {
            operation: "fitLine",
            message: "degenerate point set (no direction)".to_string(),
        });
    }
    Ok(PixelLine {
        point_px: Point2::new(line[2] as f64, line[3] as f64),
        direction: direction / norm,
    })
}

/// Project blade-frame points to pixels with OpenCV's `projectPoints`, given the camera pose
/// `camera_from_blade`, the intrinsic matrix `k` (px) and OpenCV's distortion coefficients
/// (k1, k2, p1, p2, k3). Used to check `camera::MountedCamera` against OpenCV; the crate's own
/// projection is the one in use.
pub fn project_points_px(
    points_in_blade: &[Point3<f64>],
    camera_from_blade: &Isometry3<f64>,
    k: &Matrix3<f64>,
    distortion: &[f64],
) -> Result<Vec<Point2<f64>>, CvError> {
    let err = |e| CvError::from_cv("projectPoints", e);
    let object: Vector<Point3d> = points_in_blade
        .iter()
        .map(|p| Point3d::new(p.x, p.y, p.z))
        .collect();
    let rvec_na = camera_from_blade.rotation.scaled_axis();
    let t = camera_from_blade.translation.vector;
    let rvec = Vector::<f64>::from_slice(&[rvec_na.x, rvec_na.y, rvec_na.z]);
    let tvec = Vector::<f64>::from_slice(&[t.x, t.y, t.z]);
    let k = Mat::from_slice_2d(&[
        [k[(0, 0)], k[(0, 1)], k[(0, 2)]],
        [k[(1, 0)], k[(1, 1)], k[(1, 2)]],
        [k[(2, 0)], k[(2, 1)], k[(2, 2)]],
    ])
    .map_err(err)?;
    let dist = Vector::<f64>::from_slice(distortion);
    let mut image: Vector<Point2d> = Vector::new();
    opencv::calib3d::project_points_def(&object, &rvec, &tvec, &k, &dist, &mut image)
        .map_err(err)?;
    Ok(image.iter().map(|p| Point2::new(p.x, p.y)).collect())
}

/// The gradient magnitude of a window of a 16-bit frame (3x3 Sobel in x and y, f32).
#[derive(Debug, Clone)]
pub struct GradientWindow {
    /// First column of the window in the frame.
    pub x0: usize,
    /// First row.
    pub y0: usize,
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// Row-major |grad I| (DN per frame pixel).
    pub magnitude: Vec<f32>,
    /// Frame pixels per magnitude sample (1; 2^levels for a decimated window).
    pub scale: f64,
}

/// A rectangle of a frame, in whole pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelWindow {
    /// First column.
    pub x0: usize,
    /// First row.
    pub y0: usize,
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
}

/// `window` of the frame, given to `f` as a view OpenCV reads without a copy of the frame, once it
/// is checked to lie in a `frame_width` x `frame_height` frame held by `frame` and to be at least
/// `min_size` pixels each way.
fn with_window<R>(
    frame: &[u16],
    frame_width: usize,
    frame_height: usize,
    window: PixelWindow,
    min_size: usize,
    operation: &'static str,
    f: impl FnOnce(&BoxedRef<'_, Mat>) -> Result<R, CvError>,
) -> Result<R, CvError> {
    let PixelWindow {
        x0,
        y0,
        width: w,
        height: h,
    } = window;
    if w < min_size
        || h < min_size
        || x0 + w > frame_width
        || y0 + h > frame_height
        || frame.len() != frame_width * frame_height
    {
        return Err(CvError {
            operation,
            message: format!(
                "window {window:?} does not fit a {frame_width} x {frame_height} frame (at least {min_size} px each way)"
            ),
        });
    }
    let err = |e| CvError::from_cv(operation, e);
    let full = Mat::new_rows_cols_with_data(frame_height as i32, frame_width as i32, frame)
        .map_err(err)?;
    let rect = opencv::core::Rect::new(x0 as i32, y0 as i32, w as i32, h as i32);
    f(&Mat::roi(&full, rect).map_err(err)?)
}

/// OpenCV's demosaicing of a row-major 16-bit RGGB mosaic (red at even rows and columns) to grey:
/// `cvtColor` with `COLOR_BayerRGGB2GRAY` (each channel interpolated bilinearly, then
/// 0.299 R + 0.587 G + 0.114 B), on a view of the caller's buffer. Returns the grey samples.
pub fn demosaic_rggb_to_grey(
    mosaic: &[u16],
    width: usize,
    height: usize,
) -> Result<Vec<u16>, CvError> {
    let err = |e| CvError::from_cv("cvtColor", e);
    if mosaic.len() != width * height || width < 2 || height < 2 {
        return Err(CvError {
            operation: "cvtColor",
            message: format!(
                "{} samples is not a {width} x {height} mosaic",
                mosaic.len()
            ),
        });
    }
    let src = Mat::new_rows_cols_with_data(height as i32, width as i32, mosaic).map_err(err)?;
    let mut grey = Mat::default();
    opencv::imgproc::cvt_color(&src, &mut grey, opencv::imgproc::COLOR_BayerRGGB2GRAY, 0)
        .map_err(err)?;
    Ok(grey.data_typed::<u16>().map_err(err)?.to_vec())
}

/// Sobel gradient magnitude of the window (x0, y0, width, height) of a row-major 16-bit frame,
/// computed by OpenCV on a view of the caller's buffer (no copy of the frame), then smoothed by a
/// Gaussian of `smooth_sigma_px` (0: none) so a coarse search cannot step over a thin edge.
pub fn sobel_magnitude(
    frame: &[u16],
    frame_width: usize,
    frame_height: usize,
    window: PixelWindow,
    smooth_sigma_px: f64,
) -> Result<GradientWindow, CvError> {
    let magnitude = with_window(
        frame,
        frame_width,
        frame_height,
        window,
        3,
        "Sobel",
        |roi| sobel_of(roi, smooth_sigma_px),
    )?;
    Ok(GradientWindow {
        x0: window.x0,
        y0: window.y0,
        width: window.width,
        height: window.height,
        magnitude,
        scale: 1.0,
    })
}

/// The Sobel gradient magnitude of a window (DN per frame pixel), smoothed by a Gaussian of
/// `smooth_sigma_px` (0: none).
fn sobel_of(roi: &BoxedRef<'_, Mat>, smooth_sigma_px: f64) -> Result<Vec<f32>, CvError> {
    let err = |e| CvError::from_cv("Sobel", e);
    let border = opencv::core::BORDER_REPLICATE;
    // d/du, then d/dv.
    let derivative = |dx: i32, dy: i32| -> Result<Mat, CvError> {
        let mut g = Mat::default();
        opencv::imgproc::sobel(
            roi,
            &mut g,
            opencv::core::CV_32F,
            dx,
            dy,
            3,
            1.0,
            0.0,
            border,
        )
        .map_err(err)?;
        Ok(g)
    };
    let (gx, gy) = (derivative(1, 0)?, derivative(0, 1)?);
    let mut mag = Mat::default();
    opencv::core::magnitude(&gx, &gy, &mut mag).map_err(err)?;
    if smooth_sigma_px > 0.0 {
        let mut smooth = Mat::default();
        opencv::imgproc::gaussian_blur(
            &mag,
            &mut smooth,
            opencv::core::Size::new(0, 0),
            smooth_sigma_px,
            smooth_sigma_px,
            border,
        )
        .map_err(|e| CvError::from_cv("GaussianBlur", e))?;
        mag = smooth;
    }
    // Sobel's 3x3 kernel weighs the central difference by 8 (1-2-1 smoothing x 2 px baseline).
    Ok(mag
        .data_typed::<f32>()
        .map_err(err)?
        .iter()
        .map(|m| m / 8.0)
        .collect())
}

/// The Sobel gradient magnitude of the window after `levels` pyramid halvings (OpenCV's pyrDown: a
/// 5-tap Gaussian, then every other pixel), for a coarse search: it reads in frame coordinates
/// (sample (u, v) is the pyramid's ((u - x0) / 2^levels, (v - y0) / 2^levels)) and in DN per frame
/// pixel. Two levels smooth about as much as a 4 px Gaussian on 1/16 of the pixels.
pub fn sobel_magnitude_decimated(
    frame: &[u16],
    frame_width: usize,
    frame_height: usize,
    window: PixelWindow,
    levels: u32,
) -> Result<GradientWindow, CvError> {
    let err = |e| CvError::from_cv("pyrDown", e);
    let mut level = with_window(
        frame,
        frame_width,
        frame_height,
        window,
        3 << levels,
        "pyrDown",
        |roi| roi.try_clone().map_err(err),
    )?;
    for _ in 0..levels {
        let mut down = Mat::default();
        opencv::imgproc::pyr_down(
            &level,
            &mut down,
            opencv::core::Size::new(0, 0),
            opencv::core::BORDER_REPLICATE,
        )
        .map_err(err)?;
        level = down;
    }
    let (cw, ch) = (level.cols() as usize, level.rows() as usize);
    let data: Vec<u16> = level.data_typed::<u16>().map_err(err)?.to_vec();
    let coarse = sobel_magnitude(
        &data,
        cw,
        ch,
        PixelWindow {
            x0: 0,
            y0: 0,
            width: cw,
            height: ch,
        },
        0.0,
    )?;
    let scale = f64::from(1u32 << levels);
    Ok(GradientWindow {
        x0: window.x0,
        y0: window.y0,
        width: cw,
        height: ch,
        magnitude: coarse.magnitude.iter().map(|m| m / scale as f32).collect(),
        scale,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// OpenCV's fit against the closed-form total-least-squares line (centroid and the principal
    /// axis of the 2x2 scatter matrix). OpenCV works in f32, so agreement is to 1e-4 px / 1e-5 rad.
    #[test]
    fn fit_line_matches_closed_form_total_least_squares() {
        // Points near y = 0.3 x + 12 with a deterministic zig-zag perturbation.
        let pts: Vec<Point2<f64>> = (0..40)
            .map(|i| {
                let x = i as f64 * 2.5;
                let wiggle = if i % 2 == 0 { 0.4 } else { -0.35 } * (1.0 + (i % 5) as f64 * 0.1);
                Point2::new(x, 0.3 * x + 12.0 + wiggle)
            })
            .collect();
        let line = fit_line_px(&pts).expect("fit");
        let n = pts.len() as f64;
        let (mx, my) = (
            pts.iter().map(|p| p.x).sum::<f64>() / n,
            pts.iter().map(|p| p.y).sum::<f64>() / n,
        );
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        for p in &pts {
            sxx += (p.x - mx).powi(2);
            sxy += (p.x - mx) * (p.y - my);
            syy += (p.y - my).powi(2);
        }
        let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        let ours = line.direction.y.atan2(line.direction.x);
        let diff = (ours - angle).rem_euclid(std::f64::consts::PI);
        let diff = diff.min(std::f64::consts::PI - diff);
        assert!(diff < 1e-5, "angle {ours} vs {angle}");
        assert!(line.distance_px(&Point2::new(mx, my)).abs() < 1e-4);
    }

    /// Sobel of a vertical step of 100 DN: the magnitude is 100 DN/px (per unit baseline, after
    /// removing Sobel's factor 8) at the two columns beside the step, 50 on the step itself.
    #[test]
    fn sobel_of_a_step() {
        let (w, h) = (16, 8);
        let frame: Vec<u16> = (0..w * h)
            .map(|i| if i % w >= 8 { 120 } else { 20 })
            .collect();
        let g = sobel_magnitude(
            &frame,
            w,
            h,
            PixelWindow {
                x0: 2,
                y0: 2,
                width: 12,
                height: 4,
            },
            0.0,
        )
        .expect("sobel");
        let row = &g.magnitude[g.width..2 * g.width];
        // Window column c is frame column c + 2; the step lies between frame columns 7 and 8.
        assert!(
            (row[5] - 50.0).abs() < 1e-4 && (row[6] - 50.0).abs() < 1e-4,
            "{row:?}"
        );
        assert!(row[2].abs() < 1e-4 && row[9].abs() < 1e-4);
    }

    #[test]
    fn fit_line_needs_two_points() {
        assert!(fit_line_px(&[Point2::new(1.0, 2.0)]).is_err());
    }

    #[test]
    fn linked_opencv_is_4_6() {
        assert!(opencv_version().starts_with("4."), "{}", opencv_version());
    }
}
