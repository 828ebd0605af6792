//! The camera mount at the blade root (Eqs. 4.3-4.4).
//!
//! # Frames
//!
//! * Blade frame N (thesis Fig. 4.1): origin at the root centre, **x chordwise** toward the leading
//!   edge, **y spanwise** root to tip, **z normal** to the undeformed blade, toward the camera. The
//!   frame pitches with the root rung, so blade points in it carry the differential twist
//!   theta_i - theta_1 (Eq. 4.2 twists about y).
//! * Camera frame B (OpenCV): x right, y down, z along the optical axis.
//!
//! The camera sits at `D_N = [0, 0, offset]` (Eq. 4.3, 200 mm) and looks along the span with its
//! optical axis tilted by `tilt` toward the blade (positive tilts toward -z_N, i.e. down onto the
//! blade). Its axes in N are
//!
//! ```text
//! x_B = ( 1,       0,         0      )   image right = leading-edge side
//! y_B = ( 0, -sin(tilt), -cos(tilt) )    image down  = away from the camera side of the blade
//! z_B = ( 0,  cos(tilt), -sin(tilt) )    optical axis
//! ```
//!
//! so `point_in_camera = camera_from_blade * point_in_blade = R_BN (point_in_blade - D_N)`, Eq. 4.4's
//! rotation about the chord axis written in OpenCV's axes. A camera rolled on its mount by `roll`
//! about its optical axis has `R = R_z(roll) R_BN`, with
//! `R_z(roll) = [[cos, sin, 0], [-sin, cos, 0], [0, 0, 1]]`: the whole image turns about the
//! principal point by `roll`. A camera yawed by `yaw` about its own y axis has
//! `R = R_z(roll) R_y(yaw) R_BN`, `R_y(yaw) = [[cos, 0, -sin], [0, 1, 0], [sin, 0, cos]]`: the image
//! moves sideways by about `fx yaw` px. `calibrate::mount` estimates roll, yaw and tilt.

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::Serialize;

/// Where the camera sits on the root and how it is tilted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CameraMount {
    /// Offset of the camera's centre of projection from the blade plane along +z_N (m), Eq. 4.3.
    pub offset_m: f64,
    /// Tilt of the optical axis from the span direction toward the blade (rad); negative tilts away.
    pub tilt_rad: f64,
    /// Roll of the camera about its optical axis (rad): a mounting error, 0 when aligned.
    pub roll_rad: f64,
    /// Yaw of the camera about its own y axis (image down) (rad): a mounting error, 0 when
    /// aligned. Positive turns the optical axis toward image right (+x_B), so the scene moves left
    /// in the image by about `fx * yaw` px (a principal point `fx * yaw` px to the left is the same
    /// image to first order).
    pub yaw_rad: f64,
}

impl CameraMount {
    /// Rotation taking blade-frame vectors into the camera frame (rows: the camera axes in N).
    pub fn camera_from_blade_rotation(&self) -> Rotation3<f64> {
        let (s, c) = self.tilt_rad.sin_cos();
        let tilt = Matrix3::new(1.0, 0.0, 0.0, 0.0, -s, -c, 0.0, c, -s);
        if self.roll_rad == 0.0 && self.yaw_rad == 0.0 {
            return Rotation3::from_matrix_unchecked(tilt);
        }
        let (sr, cr) = self.roll_rad.sin_cos();
        let roll = Matrix3::new(cr, sr, 0.0, -sr, cr, 0.0, 0.0, 0.0, 1.0);
        let (sy, cy) = self.yaw_rad.sin_cos();
        let yaw = Matrix3::new(cy, 0.0, -sy, 0.0, 1.0, 0.0, sy, 0.0, cy);
        Rotation3::from_matrix_unchecked(roll * yaw * tilt)
    }

    /// Camera position in the blade frame (m).
    pub fn camera_in_blade(&self) -> Point3<f64> {
        Point3::new(0.0, 0.0, self.offset_m)
    }

    /// The rigid transform `camera_from_blade`: `point_in_camera = camera_from_blade * point_in_blade`.
    pub fn camera_from_blade(&self) -> Isometry3<f64> {
        let rot = self.camera_from_blade_rotation();
        let t = -(rot * self.camera_in_blade().coords);
        Isometry3::from_parts(
            Translation3::from(t),
            UnitQuaternion::from_rotation_matrix(&rot),
        )
    }

    /// Transform a blade-frame point into the camera frame.
    pub fn point_in_camera(&self, point_in_blade: &Point3<f64>) -> Point3<f64> {
        Point3::from(self.camera_from_blade_rotation() * (point_in_blade - self.camera_in_blade()))
    }

    /// The camera's optical axis in the blade frame (unit vector).
    pub fn optical_axis_in_blade(&self) -> Vector3<f64> {
        self.camera_from_blade_rotation().inverse() * Vector3::z()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rotation is proper (det +1, orthonormal) and the isometry agrees with the explicit formula.
    #[test]
    fn rotation_is_proper_and_isometry_consistent() {
        let m = CameraMount {
            offset_m: 0.2,
            tilt_rad: 0.3,
            roll_rad: 0.01,
            yaw_rad: 0.0,
        };
        let r = m.camera_from_blade_rotation();
        assert!((r.matrix().determinant() - 1.0).abs() < 1e-12);
        assert!((r.matrix() * r.matrix().transpose() - Matrix3::identity()).norm() < 1e-12);
        let p = Point3::new(0.3, 52.0, -0.1);
        assert!((m.camera_from_blade() * p - m.point_in_camera(&p)).norm() < 1e-12);
        // The camera's own position maps to the origin; a point down the axis to +z.
        assert!(m.point_in_camera(&m.camera_in_blade()).coords.norm() < 1e-15);
        let ahead = m.camera_in_blade() + m.optical_axis_in_blade() * 10.0;
        let q = m.point_in_camera(&ahead);
        assert!((q - Point3::new(0.0, 0.0, 10.0)).norm() < 1e-12);
    }

    /// With no tilt, a blade-plane point on the span axis is below the image centre (y_B > 0) by the
    /// camera's height, and the leading edge (+x_N) is to the right.
    #[test]
    fn axes_point_the_documented_way() {
        let m = CameraMount {
            offset_m: 0.2,
            tilt_rad: 0.0,
            roll_rad: 0.0,
            yaw_rad: 0.0,
        };
        let p = m.point_in_camera(&Point3::new(0.375, 50.0, 0.0));
        assert!(
            (p.x - 0.375).abs() < 1e-12 && (p.y - 0.2).abs() < 1e-12 && (p.z - 50.0).abs() < 1e-12
        );
    }
}
