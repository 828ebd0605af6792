//! Blade-frame points to pixels with the mount's rotation computed once (the renderer's outline
//! and the measurement's model curves project thousands per frame), and the projection's
//! derivative for the fit's Jacobian.

use nalgebra::{Point2, Point3, Rotation3, Vector2, Vector3};

use super::{CameraModel, ProjectionError};

/// [`super::MountedCamera::projector`]: blade-frame points to pixels, the mount's rotation precomputed.
#[derive(Debug, Clone, Copy)]
pub struct BladeProjector<'a> {
    pub(super) model: &'a CameraModel,
    pub(super) camera_from_blade: Rotation3<f64>,
    pub(super) camera_in_blade: Point3<f64>,
}

impl BladeProjector<'_> {
    /// Project a blade-frame point whether or not it lands inside the image.
    #[inline]
    pub fn pixel_unbounded(
        &self,
        point_in_blade: &Point3<f64>,
    ) -> Result<Point2<f64>, ProjectionError> {
        let in_camera =
            Point3::from(self.camera_from_blade * (point_in_blade - self.camera_in_blade));
        self.model.project_unbounded(&in_camera)
    }

    /// [`BladeProjector::pixel_unbounded`] and the pixel's motion for each blade-frame motion of
    /// the point in `motions` (the projection's derivative applied to each: per unit of whatever
    /// moves the point).
    #[inline]
    pub fn pixel_with_motions<const N: usize>(
        &self,
        point_in_blade: &Point3<f64>,
        motions: &[Vector3<f64>; N],
    ) -> Result<(Point2<f64>, [Vector2<f64>; N]), ProjectionError> {
        let c = self.camera_from_blade * (point_in_blade - self.camera_in_blade);
        let m = &self.model;
        let z = c.z;
        if z.is_nan() || z <= 0.0 {
            return Err(ProjectionError::BehindCamera { z_m: z });
        }
        let n = Point2::new(c.x / z, c.y / z);
        let d = m.distortion.distort(n);
        let jd = m.distortion.jacobian(n);
        let out = motions.map(|v| {
            let dc = self.camera_from_blade * v;
            // d(x/z) = (dx - x/z dz) / z.
            let dn = Vector2::new((dc.x - n.x * dc.z) / z, (dc.y - n.y * dc.z) / z);
            let dd = jd * dn;
            Vector2::new(m.fx * dd.x, m.fy * dd.y)
        });
        Ok((Point2::new(m.fx * d.x + m.cx, m.fy * d.y + m.cy), out))
    }
}
