//! A planar checkerboard calibration target seen through the camera's lens, as a lab calibrates a
//! camera before flight (issue 25, item 2): the frames `calibrate-lens` runs OpenCV's
//! `findChessboardCorners` / `cornerSubPix` / `calibrateCamera` on, with the true corner pixels.
//!
//! * The board: `inner_cols x inner_rows` inner corners (OpenCV's pattern size), squares
//!   `square_m` wide, a white margin of one square around the `(cols + 1) x (rows + 1)` squares
//!   (the quiet zone `findChessboardCorners` needs). Board frame: origin at the first inner corner,
//!   X along a row of corners, Y down the columns, Z = X x Y; corner (i, j) at
//!   `(i square_m, j square_m, 0)`, OpenCV's object-point order (row by row).
//! * Each square's outline is subdivided into short straight pieces, every vertex projected through
//!   the camera with its distortion, and rasterised with exact area coverage ([`super::raster`]):
//!   a distorted edge bends by well under 0.01 px between two vertices (64 per side). The signal is
//!   blurred by the scene's Gaussian PSF and gets the sensor's noise ([`super::noise`]), keyed by
//!   the seed like a blade frame.
//! * The truth is each inner corner projected the same way ([`Checkerboard::corner_pixels`]).

use nalgebra::{Isometry3, Point2, Point3, Translation3, UnitQuaternion, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::noise::{counter_bits, normal_from_bits, SensorNoise};
use super::raster::Coverage;
use super::Frame;
use crate::camera::CameraModel;
use crate::validate::{check_positive, InvalidValue};

/// Noise stream of the target frames (kept apart from the blade frame's streams).
const STREAM_TARGET: u64 = 0x007A_26E7;

/// Vertices per square side: a distorted side bends by far less than 0.01 px between two.
const VERTICES_PER_SIDE: usize = 64;

/// A planar checkerboard target.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Checkerboard {
    /// Inner corners along a row (OpenCV's pattern width).
    pub inner_cols: u32,
    /// Inner corners down a column (OpenCV's pattern height).
    pub inner_rows: u32,
    /// Square size (m).
    pub square_m: f64,
}

/// How a target frame is lit and seen: the white and black squares' signals above the dark level,
/// the PSF, the sensor's noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TargetLight {
    /// A white square's signal above dark (DN).
    pub white_dn: f64,
    /// A black square's signal above dark (DN).
    pub black_dn: f64,
    /// Gaussian PSF sigma (px); 0 for none.
    pub psf_sigma_px: f64,
    /// The sensor's noise model.
    pub sensor: SensorNoise,
    /// Whether to add noise (false: the noiseless signal, rounded).
    pub noise: bool,
}

impl Checkerboard {
    /// A checked board: at least 2 x 2 inner corners (OpenCV needs 3 x 3 to find one), a positive
    /// square. `key` names the source in errors (e.g. `--board`).
    pub fn new(
        inner_cols: u32,
        inner_rows: u32,
        square_m: f64,
        key: &str,
    ) -> Result<Self, InvalidValue> {
        if !(3..=100).contains(&inner_cols) || !(3..=100).contains(&inner_rows) {
            return Err(InvalidValue::new(
                key,
                format!("{inner_cols}x{inner_rows}"),
                "3 to 100 inner corners each way (COLSxROWS)",
            ));
        }
        check_positive(&format!("{key} square size (m)"), square_m)?;
        Ok(Self {
            inner_cols,
            inner_rows,
            square_m,
        })
    }

    /// The inner corners in the board frame (m), row by row: OpenCV's object points.
    pub fn corners_in_board(&self) -> Vec<Point3<f64>> {
        (0..self.inner_rows)
            .flat_map(|j| {
                (0..self.inner_cols).map(move |i| {
                    Point3::new(i as f64 * self.square_m, j as f64 * self.square_m, 0.0)
                })
            })
            .collect()
    }

    /// The board's centre in the board frame (m).
    pub fn centre_in_board(&self) -> Point3<f64> {
        Point3::new(
            (self.inner_cols - 1) as f64 * self.square_m / 2.0,
            (self.inner_rows - 1) as f64 * self.square_m / 2.0,
            0.0,
        )
    }

    /// Where the inner corners land in the image (px), row by row; `None` for the view if one is
    /// behind the camera.
    pub fn corner_pixels(
        &self,
        camera: &CameraModel,
        camera_from_board: &Isometry3<f64>,
    ) -> Option<Vec<Point2<f64>>> {
        self.corners_in_board()
            .iter()
            .map(|p| camera.project_unbounded(&(camera_from_board * p)).ok())
            .collect()
    }

    /// Square (i, j)'s outline in the board frame, i in 0..=cols, j in 0..=rows; square (0, 0)
    /// ends at the first inner corner.
    fn square_outline(&self, i: i64, j: i64) -> [Point3<f64>; 4] {
        let s = self.square_m;
        let (x0, y0) = ((i - 1) as f64 * s, (j - 1) as f64 * s);
        [
            Point3::new(x0, y0, 0.0),
            Point3::new(x0 + s, y0, 0.0),
            Point3::new(x0 + s, y0 + s, 0.0),
            Point3::new(x0, y0 + s, 0.0),
        ]
    }

    /// The board's whole outline with its one-square white margin.
    fn board_outline(&self) -> [Point3<f64>; 4] {
        let s = self.square_m;
        let (x1, y1) = (
            (self.inner_cols + 1) as f64 * s,
            (self.inner_rows + 1) as f64 * s,
        );
        [
            Point3::new(-2.0 * s, -2.0 * s, 0.0),
            Point3::new(x1, -2.0 * s, 0.0),
            Point3::new(x1, y1, 0.0),
            Point3::new(-2.0 * s, y1, 0.0),
        ]
    }

    /// Whether square (i, j) is black: the first (outer corner) square is black, as OpenCV's
    /// samples print it.
    fn is_black(i: i64, j: i64) -> bool {
        (i + j) % 2 == 0
    }
}

/// A pose of the board in front of the camera (`camera_from_board`): the board's centre at depth
/// `distance_m` on the ray through pixel `centre_px` (undistorted), tilted by `tilt_x_deg` about
/// the camera's x axis and `tilt_y_deg` about its y axis, and turned `turn_deg` about its normal.
pub fn board_pose(
    camera: &CameraModel,
    board: &Checkerboard,
    centre_px: Point2<f64>,
    distance_m: f64,
    tilt_x_deg: f64,
    tilt_y_deg: f64,
    turn_deg: f64,
) -> Isometry3<f64> {
    let rotation = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), tilt_x_deg.to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), tilt_y_deg.to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn_deg.to_radians());
    let ray = Vector3::new(
        (centre_px.x - camera.cx) / camera.fx,
        (centre_px.y - camera.cy) / camera.fy,
        1.0,
    );
    let centre = ray * distance_m;
    let offset = rotation * board.centre_in_board().coords;
    Isometry3::from_parts(Translation3::from(centre - offset), rotation)
}

/// A standard set of `n` views (3 to 40) for lens calibration: the board at `distance_m`, its
/// centre spread over the field (the centre, then a ring toward the corners where the distortion
/// is largest), tilted from 20 deg to `max_tilt_deg` about alternating axes (a frontal-only set
/// cannot separate the focal length from the distance; a narrow lens needs steep views for its
/// principal point) and turned about its normal. Each view is pulled toward the
/// image centre until the whole board with its margin is inside the frame (OpenCV finds no board
/// that leaves it).
pub fn calibration_views(
    camera: &CameraModel,
    board: &Checkerboard,
    distance_m: f64,
    n: usize,
    max_tilt_deg: f64,
) -> Vec<Isometry3<f64>> {
    let (w, h) = (camera.width_px as f64, camera.height_px as f64);
    let step = (max_tilt_deg - 20.0) / 2.0;
    let centre = Point2::new((w - 1.0) / 2.0, (h - 1.0) / 2.0);
    let inside = |pose: &Isometry3<f64>| {
        board.board_outline().iter().all(|p| {
            camera
                .project_unbounded(&(pose * p))
                .is_ok_and(|px| px.x > 8.0 && px.y > 8.0 && px.x < w - 9.0 && px.y < h - 9.0)
        })
    };
    (0..n)
        .map(|k| {
            let a = (k.max(1) - 1) as f64 * std::f64::consts::TAU / (n - 1).max(1) as f64;
            let (mut r, tilt) = match k {
                0 => (0.0, 0.0),
                _ if k % 2 == 0 => (0.35, 20.0 + step * (k % 3) as f64),
                _ => (0.25, 20.0 + step * (k % 3) as f64),
            };
            let (tx, ty) = match k % 4 {
                0 => (tilt, 0.0),
                1 => (0.0, tilt),
                2 => (-tilt * 0.7, tilt * 0.7),
                _ => (tilt * 0.7, tilt * 0.7),
            };
            let turn = 7.0 * k as f64 - 20.0;
            let pose_at = |r: f64| {
                let at = Point2::new(centre.x + r * w * a.cos(), centre.y + r * h * a.sin());
                board_pose(camera, board, at, distance_m, tx, ty, turn)
            };
            let mut pose = pose_at(r);
            for _ in 0..20 {
                if inside(&pose) {
                    break;
                }
                r *= 0.85;
                pose = pose_at(r);
            }
            pose
        })
        .collect()
}

/// Render the board at `camera_from_board` into a full frame; `seed` keys the noise.
pub fn render_checkerboard(
    camera: &CameraModel,
    board: &Checkerboard,
    camera_from_board: &Isometry3<f64>,
    light: &TargetLight,
    seed: u64,
) -> Frame {
    let (w, h) = (camera.width_px as usize, camera.height_px as usize);
    let outline = |corners: &[Point3<f64>; 4]| -> Vec<Point2<f64>> {
        (0..4)
            .flat_map(|side| {
                let (a, b) = (corners[side], corners[(side + 1) % 4]);
                (0..VERTICES_PER_SIDE).filter_map(move |k| {
                    let t = k as f64 / VERTICES_PER_SIDE as f64;
                    let p = a + (b - a) * t;
                    camera.project_unbounded(&(camera_from_board * p)).ok()
                })
            })
            .collect()
    };
    let mut white = Coverage::new(0, 0, w, h);
    white.add_polygon(&outline(&board.board_outline()));
    let mut black = Coverage::new(0, 0, w, h);
    for j in 0..=board.inner_rows as i64 {
        for i in 0..=board.inner_cols as i64 {
            if Checkerboard::is_black(i, j) {
                black.add_polygon(&outline(&board.square_outline(i, j)));
            }
        }
    }
    let (cw, cb) = (white.resolve(), black.resolve());
    let signal: Vec<f64> = cw
        .iter()
        .zip(&cb)
        .map(|(w_, b_)| light.white_dn * (w_ - b_) + light.black_dn * b_)
        .collect();
    let signal = if light.psf_sigma_px > 0.0 {
        let radius = (3.0 * light.psf_sigma_px).ceil() as usize;
        super::blur(&signal, w, h, light.psf_sigma_px, radius)
    } else {
        signal
    };
    let sensor = light.sensor;
    let pixels: Vec<u16> = signal
        .par_iter()
        .enumerate()
        .map(|(i, s)| {
            if light.noise {
                sensor.sample_with(
                    *s,
                    normal_from_bits(counter_bits(seed, STREAM_TARGET, i as u64)),
                )
            } else {
                sensor.quantise(sensor.dark_offset_dn + s.max(0.0))
            }
        })
        .collect();
    match Frame::from_raw(w as u32, h as u32, pixels) {
        Some(f) => f,
        None => unreachable!("the buffer has width x height pixels"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::Scene;

    fn light(noise: bool) -> TargetLight {
        TargetLight {
            white_dn: 600.0,
            black_dn: 30.0,
            // The thesis scene's PSF and sensor (the NanoCam's, 10 bits).
            psf_sigma_px: Scene::thesis(1023).psf_sigma_px,
            sensor: Scene::thesis(1023).sensor,
            noise,
        }
    }

    /// A frontal board: a pixel well inside a white square reads white, inside a black square
    /// black, and the 50 % crossing of a vertical edge lies where the corners' projection says.
    #[test]
    fn a_frontal_board_renders_its_squares_where_the_projection_says() {
        let cam = CameraModel::nanocam_c1u();
        let board = Checkerboard::new(9, 6, 0.025, "board").expect("test setup");
        let pose = board_pose(&cam, &board, Point2::new(1023.5, 767.5), 2.0, 0.0, 0.0, 0.0);
        let frame = render_checkerboard(&cam, &board, &pose, &light(false), 1);
        let corners = board.corner_pixels(&cam, &pose).expect("test setup");
        let square_px = corners[1].x - corners[0].x;
        assert!((square_px - 0.025 / 2.0 * cam.fx).abs() < 1e-9);
        // Square (1, 1), between corners 0 and 1 (and 9, 10), is black ((1 + 1) even).
        let mid = |a: Point2<f64>, b: Point2<f64>| ((a.x + b.x) / 2.0, (a.y + b.y) / 2.0);
        let (u, v) = mid(corners[0], corners[10]);
        assert_eq!(frame.get_pixel(u as u32, v as u32).0[0], 50);
        let (u, v) = mid(corners[1], corners[11]);
        assert_eq!(frame.get_pixel(u as u32, v as u32).0[0], 620);
        // Without the PSF the pixel the edge at corners[1].x crosses is covered by exact area:
        // black (30 DN) left of the edge, white (600) right of it, so its value says where the
        // edge is, to the rounding's 0.5 DN / 570 DN = 0.001 px.
        let sharp = TargetLight {
            psf_sigma_px: 0.0,
            ..light(false)
        };
        let frame = render_checkerboard(&cam, &board, &pose, &sharp, 1);
        let row = ((corners[0].y + corners[9].y) / 2.0) as u32;
        let edge = corners[1].x;
        let p = edge.round();
        let value = frame.get_pixel(p as u32, row).0[0] as f64;
        let found = p + 0.5 - (value - 20.0 - 30.0) / 570.0;
        assert!((found - edge).abs() < 0.002, "{found} vs {edge}");
    }

    /// Noise is keyed by the seed: the same seed renders the same frame, another seed another.
    #[test]
    fn target_noise_is_keyed_by_the_seed() {
        let cam = CameraModel::nanocam_c1u();
        let board = Checkerboard::new(5, 4, 0.03, "board").expect("test setup");
        let pose = board_pose(&cam, &board, Point2::new(900.0, 700.0), 2.0, 20.0, 0.0, 5.0);
        let a = render_checkerboard(&cam, &board, &pose, &light(true), 7);
        let b = render_checkerboard(&cam, &board, &pose, &light(true), 7);
        let c = render_checkerboard(&cam, &board, &pose, &light(true), 8);
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn a_board_too_small_is_refused_with_its_size() {
        let e = Checkerboard::new(2, 6, 0.025, "--board").expect_err("it fails");
        assert!(e.to_string().contains("2x6"), "{e}");
        assert!(Checkerboard::new(9, 6, 0.0, "--board").is_err());
    }
}
