//! The model's share of the twist's error: what the pixels' noise does not explain.
//!
//! The measurement's sigma ([`super::sigma`]) is the noise's share. The rest comes from what the
//! measurement assumes of the world:
//!
//! * **The mount and the lens.** The model projects the blade through the scenario's camera; a
//!   mount yawed by 0.01 deg, or a principal point 1 px off, moves the predicted edges and the
//!   fit reads it as twist (0.0219 deg per arcsec of yaw, 0.40 deg per px: docs/validation.md,
//!   "The error budget of the mount and the lens"). Each parameter's share is the twist's
//!   sensitivity to it, formed on this frame's own points (the residuals' change under the
//!   perturbed camera, through the fit's least-squares influence), times what is known of it
//!   (`[camera] roll_sigma_deg`, `yaw_sigma_deg`, `tilt_sigma_deg`, `principal_point_sigma_px`;
//!   `heliotwist calibrate` writes the mount's from its covariance).
//! * **The pixel model.** The edge locator's phase-bias correction ([`super::locking`]) assumes a
//!   box pixel under a Gaussian lens. A camera's pixel is not a box (its microlenses, its
//!   charge diffusion; a path tracer's frames have a reconstruction filter instead): its share
//!   is the difference between that correction and the one made with a point pixel (the whole
//!   measured blur in a Gaussian response, [`super::locking::PixelModel::Point`]), the two ends of
//!   what a pixel can be. At the scenario's 0.5 px lens they agree to 1e-4 deg; on an edge as
//!   sharp as a Blackman-Harris filter without a lens they part by 0.001-0.004 deg.
//!
//! The shares are independent and add in root sum square.

use nalgebra::Point2;

pub use super::estimate::{MountSensitivity, MountUncertainty, Systematic};
use super::lm::LmResult;
use super::locking::PixelModel;
use super::model::Measurer;
use super::sigma::SampledEdge;
use super::types::Params;

impl Measurer {
    /// The model's share for a fit of the points of `edges` with their shares of the twist
    /// `influence`, the profiles' blur `blur_px` and the box pixel's locking correction (None:
    /// none could be made). None when a perturbed model loses the points.
    pub(super) fn systematic(
        &self,
        edges: &[SampledEdge<'_>; 2],
        fit: &LmResult<Params>,
        spans: &[Vec<f64>; 2],
        influence: &[f64],
        blur_px: f64,
        locking: Option<f64>,
    ) -> Option<Systematic> {
        let points = [edges[0].points, edges[1].points];
        let mount = self.mount_sensitivity(points, fit, spans, influence)?;
        // The correction as the other pixel model would make it: their difference is what the
        // pixel's shape leaves unknown (a box model that cannot give the measured blur has
        // corrected nothing).
        let point = self.locking_correction_for(edges, influence, blur_px, PixelModel::Point);
        Some(Systematic {
            mount_rad: self.mount_share(&mount),
            pixel_model_rad: (locking.unwrap_or(0.0) - point.unwrap_or(0.0)).abs(),
            mount,
        })
    }

    /// The twist's sensitivity to the mount and the principal point: each of the model's
    /// perturbed either way (1e-6 rad, 1e-3 px), the residuals of the fitted points re-evaluated
    /// under that camera, and the twist's change the fit would make to follow them
    /// (`-influence . dr`); a real camera off by +d from the model errs as the model off by -d.
    /// None when a perturbed model loses the points.
    fn mount_sensitivity(
        &self,
        edges: [&[Point2<f64>]; 2],
        fit: &LmResult<Params>,
        spans: &[Vec<f64>; 2],
        influence: &[f64],
    ) -> Option<MountSensitivity> {
        let twist_change = |perturb: &dyn Fn(&mut Measurer, f64), step: f64| -> Option<f64> {
            let mut sum = 0.0;
            for sign in [1.0, -1.0] {
                let mut m = self.clone();
                perturb(&mut m, sign * step);
                let (r, cost, _) = m.residuals(edges[0], edges[1], &fit.params, spans);
                if !cost.is_finite() || r.len() != influence.len() {
                    return None;
                }
                sum -= sign * r.iter().zip(influence).map(|(r, u)| r * u).sum::<f64>();
            }
            // The model moved by +step changes the twist by sum / 2 step; the real camera moved
            // by +step errs by the opposite.
            Some(-sum / (2.0 * step))
        };
        let angle = 1e-6;
        Some(MountSensitivity {
            per_roll: twist_change(&|m, d| m.camera.mount.roll_rad += d, angle)?,
            per_yaw: twist_change(&|m, d| m.camera.mount.yaw_rad += d, angle)?,
            per_tilt: twist_change(&|m, d| m.camera.mount.tilt_rad += d, angle)?,
            per_cx_px: twist_change(&|m, d| m.camera.model.cx += d, 1e-3)?,
            per_cy_px: twist_change(&|m, d| m.camera.model.cy += d, 1e-3)?,
        })
    }

    /// The mount's share (rad) from its sensitivities and the config's uncertainty.
    fn mount_share(&self, s: &MountSensitivity) -> f64 {
        let u = &self.config.mount_uncertainty;
        [
            s.per_roll * u.roll_rad,
            s.per_yaw * u.yaw_rad,
            s.per_tilt * u.tilt_rad,
            s.per_cx_px * u.principal_point_px,
            s.per_cy_px * u.principal_point_px,
        ]
        .iter()
        .map(|v| v * v)
        .sum::<f64>()
        .sqrt()
    }
}
