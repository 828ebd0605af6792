//! The NanoCam: a pinhole (thin-lens) camera model with OpenCV conventions, camera-model files, and
//! the mount at the blade root (thesis ch. 4, Table 4.1, Eqs. 4.3-4.4).
//!
//! # Conventions
//!
//! * Camera frame B (OpenCV): x right, y down, z forward along the optical axis; metres.
//! * Pixel frame: u right, v down, in pixels; **pixel centres at integer coordinates**, so pixel
//!   (0, 0) covers [-0.5, 0.5] x [-0.5, 0.5] and a 2048 x 1536 image spans u in [-0.5, 2047.5].
//! * Projection `pixel_from_camera`: `x' = x / z`, `y' = y / z`, OpenCV's distortion
//!   (k1, k2, p1, p2, k3), then `u = fx x'' + cx`, `v = fy y'' + cy`. This is exactly what
//!   `cv::projectPoints` computes (a test checks agreement to 1e-6 px).
//!
//! # Example
//!
//! ```
//! use heliotwist::camera::CameraModel;
//! use nalgebra::Point3;
//! let cam = CameraModel::nanocam_c1u();
//! // One pixel subtends atan(3.1 um / 35 mm) = 0.005075 deg (thesis: 0.0051 deg).
//! assert!((cam.pixel_angle_rad().to_degrees() - 0.005075).abs() < 1e-6);
//! let px = cam.project(&Point3::new(0.0, 0.0, 50.0)).unwrap();
//! assert_eq!((px.x, px.y), (1023.5, 767.5));
//! ```

mod distortion;
mod file;
pub mod mount;
mod projector;
pub mod storage;

use nalgebra::{Point2, Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::geometry::SectionEdges;

/// A position in the pixel frame: u right, v down, pixel centres at integer coordinates (px).
/// Serialised as `[u, v]`.
pub type Pixel = Point2<f64>;

pub use distortion::Distortion;
pub use file::{CameraFile, CameraFileError, Intrinsics, NANOCAM_C1U_70MM_TOML, NANOCAM_C1U_TOML};

/// The full fields of view of a camera (deg), derived from the sensor size and focal length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FieldOfView {
    /// Across the image width (deg).
    pub horizontal_deg: f64,
    /// Across the image height (deg).
    pub vertical_deg: f64,
    /// Across the image diagonal (deg).
    pub diagonal_deg: f64,
}

/// A ray in the blade frame N.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Where it starts: the camera's centre of projection (m).
    pub origin_in_blade: Point3<f64>,
    /// Unit direction.
    pub direction_in_blade: Vector3<f64>,
}

/// Where a blade section's two edges land in the image; `None` for an edge outside the frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EdgePixels {
    /// The leading edge (+c/2) (px).
    pub leading_edge_px: Option<Pixel>,
    /// The trailing edge (-c/2) (px).
    pub trailing_edge_px: Option<Pixel>,
}

impl EdgePixels {
    /// Both edges, when both are in the frame.
    pub fn both(&self) -> Option<[Pixel; 2]> {
        Some([self.leading_edge_px?, self.trailing_edge_px?])
    }
}

/// A validated pinhole camera: intrinsics in pixels plus distortion.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CameraModel {
    /// Human-readable name.
    pub name: String,
    /// Focal length (mm).
    pub focal_length_mm: f64,
    /// Pixel pitch (um).
    pub pixel_pitch_um: f64,
    /// Focal length in x (px).
    pub fx: f64,
    /// Focal length in y (px).
    pub fy: f64,
    /// Principal point x (px).
    pub cx: f64,
    /// Principal point y (px).
    pub cy: f64,
    /// Image width (px).
    pub width_px: u32,
    /// Image height (px).
    pub height_px: u32,
    /// Sensor bit depth (bits).
    pub bit_depth: u32,
    /// Lens distortion.
    pub distortion: Distortion,
    /// The lens's f-number, when its file gives one.
    pub f_number: Option<f64>,
}

/// Why a point has no pixel.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ProjectionError {
    /// The point is on or behind the camera's image plane (z <= 0 in the camera frame).
    #[error("point is behind the camera (z = {z_m} m)")]
    BehindCamera {
        /// Depth along the optical axis (m).
        z_m: f64,
    },
    /// The point projects outside the image.
    #[error("point projects outside the image at ({u_px:.1}, {v_px:.1}) px")]
    OutOfImage {
        /// Column (px).
        u_px: f64,
        /// Row (px).
        v_px: f64,
    },
}

impl CameraModel {
    /// The largest value the sensor outputs, 2^bit_depth - 1 (DN).
    pub fn max_dn(&self) -> u16 {
        max_dn_for_bits(self.bit_depth)
    }

    /// The 3x3 intrinsic matrix K (px).
    pub fn k_matrix(&self) -> nalgebra::Matrix3<f64> {
        nalgebra::Matrix3::new(self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)
    }

    /// Angle one pixel subtends at the optical axis, atan(pitch / f) (rad).
    pub fn pixel_angle_rad(&self) -> f64 {
        (1.0 / self.fx).atan()
    }

    /// Full horizontal, vertical and diagonal fields of view, derived from the sensor size.
    pub fn field_of_view(&self) -> FieldOfView {
        let (w, h) = (
            self.width_px as f64 / self.fx,
            self.height_px as f64 / self.fy,
        );
        let full = |half: f64| 2.0 * (half / 2.0).atan().to_degrees();
        FieldOfView {
            horizontal_deg: full(w),
            vertical_deg: full(h),
            diagonal_deg: full(w.hypot(h)),
        }
    }

    /// Project a point in the camera frame to pixels, whether or not it lands inside the image.
    /// Fails only for points on or behind the image plane.
    #[inline]
    pub fn project_unbounded(
        &self,
        point_in_camera: &Point3<f64>,
    ) -> Result<Point2<f64>, ProjectionError> {
        let z = point_in_camera.z;
        if z.is_nan() || z <= 0.0 {
            return Err(ProjectionError::BehindCamera { z_m: z });
        }
        let d = self
            .distortion
            .distort(Point2::new(point_in_camera.x / z, point_in_camera.y / z));
        Ok(Point2::new(
            self.fx * d.x + self.cx,
            self.fy * d.y + self.cy,
        ))
    }

    /// Project a point in the camera frame to pixels; points outside the image are an error.
    pub fn project(&self, point_in_camera: &Point3<f64>) -> Result<Point2<f64>, ProjectionError> {
        let px = self.project_unbounded(point_in_camera)?;
        if self.contains(&px) {
            Ok(px)
        } else {
            Err(ProjectionError::OutOfImage {
                u_px: px.x,
                v_px: px.y,
            })
        }
    }

    /// True when a pixel coordinate lies on the sensor, [-0.5, w - 0.5] x [-0.5, h - 0.5].
    pub fn contains(&self, px: &Point2<f64>) -> bool {
        px.x >= -0.5
            && px.x <= self.width_px as f64 - 0.5
            && px.y >= -0.5
            && px.y <= self.height_px as f64 - 0.5
    }

    /// Back-project a pixel to the unit ray through it, in the camera frame (z > 0).
    pub fn ray_from_pixel(&self, px: &Point2<f64>) -> Vector3<f64> {
        let n = self.distortion.undistort(Point2::new(
            (px.x - self.cx) / self.fx,
            (px.y - self.cy) / self.fy,
        ));
        Vector3::new(n.x, n.y, 1.0).normalize()
    }
}

/// The largest value of a `bits`-bit sensor (bits clipped to 16), 2^bits - 1.
pub fn max_dn_for_bits(bits: u32) -> u16 {
    ((1u32 << bits.min(16)) - 1) as u16
}

pub use projector::BladeProjector;

/// A camera model on its root mount: projects blade-frame points to pixels.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MountedCamera {
    /// The camera's intrinsics.
    pub model: CameraModel,
    /// Where it sits on the root.
    pub mount: mount::CameraMount,
}

impl MountedCamera {
    /// `pixel_from_blade`: project a blade-frame point; outside the image is an error.
    pub fn pixel_from_blade(
        &self,
        point_in_blade: &Point3<f64>,
    ) -> Result<Point2<f64>, ProjectionError> {
        self.model
            .project(&self.mount.point_in_camera(point_in_blade))
    }

    /// Project a blade-frame point whether or not it lands inside the image.
    pub fn pixel_from_blade_unbounded(
        &self,
        point_in_blade: &Point3<f64>,
    ) -> Result<Point2<f64>, ProjectionError> {
        self.projector().pixel_unbounded(point_in_blade)
    }

    /// The projection with the mount's rotation computed once, for projecting many points (the
    /// measurement's model curves): the same pixels as [`MountedCamera::pixel_from_blade_unbounded`].
    pub fn projector(&self) -> BladeProjector<'_> {
        BladeProjector {
            model: &self.model,
            camera_from_blade: self.mount.camera_from_blade_rotation(),
            camera_in_blade: self.mount.camera_in_blade(),
        }
    }

    /// The ray through a pixel, in the blade frame, from the camera centre.
    pub fn ray_in_blade(&self, px: &Point2<f64>) -> Ray {
        Ray {
            origin_in_blade: self.mount.camera_in_blade(),
            direction_in_blade: self.mount.camera_from_blade_rotation().inverse()
                * self.model.ray_from_pixel(px),
        }
    }

    /// Where a section's two edges land in the image (the station's edge pixels for the truth
    /// files, the image sensor's records, the projection report and the camera-view plot).
    pub fn edge_pixels(&self, edges: &SectionEdges) -> EdgePixels {
        EdgePixels {
            leading_edge_px: self.pixel_from_blade(&edges.leading).ok(),
            trailing_edge_px: self.pixel_from_blade(&edges.trailing).ok(),
        }
    }
}

/// The thesis's NanoCam on the default mount (0.2 m out, tilted -2.35 deg, no roll), for the unit
/// tests of the modules that may not import the scenario.
#[cfg(test)]
pub(crate) fn thesis_camera() -> MountedCamera {
    MountedCamera {
        model: CameraModel::nanocam_c1u(),
        mount: mount::CameraMount {
            offset_m: 0.2,
            tilt_rad: (-2.35f64).to_radians(),
            roll_rad: 0.0,
            yaw_rad: 0.0,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The projection's derivative against central differences of the projection: a rolled,
    /// tilted mount and a distorted lens, points across the frame, three directions of motion;
    /// agreement to 1e-7 px per metre (the differences' own error at a 1 mm step is ~1e-9 of the
    /// motion, rounding ~1e-8 px / 1e-3 m).
    #[test]
    fn pixel_motions_are_the_projections_derivative() {
        let camera = MountedCamera {
            model: distorted(),
            mount: mount::CameraMount {
                offset_m: 0.2,
                tilt_rad: (-2.35f64).to_radians(),
                roll_rad: 0.01,
                yaw_rad: 0.0,
            },
        };
        let projector = camera.projector();
        let motions = [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.3, -0.2, 0.9),
            Vector3::new(0.0, 1.0, -0.05),
        ];
        for point in [
            Point3::new(0.375, 52.6, -0.6),
            Point3::new(-2.0, 20.0, 1.5),
            Point3::new(4.0, 120.0, -6.0),
        ] {
            let (px, got) = projector
                .pixel_with_motions(&point, &motions)
                .expect("in front");
            assert_eq!(px, projector.pixel_unbounded(&point).expect("in front"));
            for (v, g) in motions.iter().zip(got) {
                let h = 1e-3;
                let a = projector
                    .pixel_unbounded(&(point + v * h))
                    .expect("in front");
                let b = projector
                    .pixel_unbounded(&(point - v * h))
                    .expect("in front");
                let fd = (a - b) / (2.0 * h);
                assert!(
                    (g - fd).norm() < 1e-7 * fd.norm().max(1.0),
                    "{point:?} {v:?}: {g:?} vs {fd:?}"
                );
            }
        }
    }

    fn distorted() -> CameraModel {
        let mut c = CameraModel::nanocam_c1u();
        c.distortion = Distortion {
            k1: -0.2,
            k2: 0.05,
            p1: 1e-3,
            p2: -5e-4,
            k3: 0.01,
        };
        c
    }

    /// Table 4.1 values and the derived field of view (closed form 2 atan(w p / 2 f)).
    #[test]
    fn nanocam_intrinsics() {
        let c = CameraModel::nanocam_c1u();
        assert!((c.fx - 35.0 / 0.0031).abs() < 1e-9);
        let fov = c.field_of_view();
        assert!(
            (fov.horizontal_deg - 10.3648).abs() < 1e-3
                && (fov.vertical_deg - 7.7829).abs() < 1e-3
                && (fov.diagonal_deg - 12.9362).abs() < 1e-3
        );
        let c70 = CameraModel::from_toml_str(NANOCAM_C1U_70MM_TOML, "70mm").expect("valid");
        assert!((c70.pixel_angle_rad() - c.pixel_angle_rad() / 2.0).abs() < 1e-12);
    }

    /// pixel -> ray -> pixel returns the pixel to 1e-9 px, with and without distortion.
    #[test]
    fn pixel_ray_pixel_round_trip() {
        for cam in [CameraModel::nanocam_c1u(), distorted()] {
            for (u, v) in [
                (0.0, 0.0),
                (1023.5, 767.5),
                (2047.0, 1535.0),
                (100.25, 1400.75),
            ] {
                let ray = cam.ray_from_pixel(&Point2::new(u, v));
                let back = cam.project(&Point3::from(ray * 37.0)).expect("in view");
                assert!(
                    (back.x - u).abs() < 1e-9 && (back.y - v).abs() < 1e-9,
                    "{u},{v} -> {back}"
                );
            }
        }
    }

    #[test]
    fn typed_projection_failures() {
        let c = CameraModel::nanocam_c1u();
        assert!(matches!(
            c.project(&Point3::new(0.0, 0.0, -1.0)),
            Err(ProjectionError::BehindCamera { .. })
        ));
        assert!(matches!(
            c.project(&Point3::new(10.0, 0.0, 1.0)),
            Err(ProjectionError::OutOfImage { .. })
        ));
    }

    #[test]
    fn bad_camera_files_name_the_field() {
        let base = NANOCAM_C1U_TOML;
        let cases = [
            (
                base.replace("focal_length_mm = 35.0", "focal_length_mm = -35.0"),
                "focal_length_mm",
            ),
            (
                base.replace("pixel_pitch_um = 3.1", "pixel_pitch_um = 0.0"),
                "pixel_pitch_um",
            ),
            (
                base.replace("focal_length_mm = 35.0\n", ""),
                "focal_length_mm",
            ),
            (
                base.replace("bit_depth = 10", "bit_depth = 40"),
                "bit_depth",
            ),
            (base.replace("width_px = 2048", "width_px = 0"), "width_px"),
            (base.replace("k1 = 0.0", "k1 = nan"), "distortion.k1"),
            (
                base.replace("[1023.5, 767.5]", "[5000.0, 767.5]"),
                "principal_point_px",
            ),
        ];
        for (text, field) in cases {
            let e = CameraModel::from_toml_str(&text, "cam.toml").expect_err("invalid");
            assert!(e.to_string().contains(field), "{field}: {e}");
        }
    }
}
