//! Self-occlusion: when the membrane just root-side of the station hides the station's edge.
//!
//! # Derivation
//!
//! Blade frame: x chordwise, y along the span, z the blade's normal toward the camera, which sits
//! at `(0, 0, h)` (the mount's offset). The section at span r, twisted by theta(r), is the line
//! `z = -w(r) - x tan theta(r)` (Eq. 4.2 with the coning deflection w of Eq. 4.1, to first order
//! in the coning slope w'). The ray from the camera to an edge point `E` at span `r_s`, chordwise
//! `s_e = +/- c/2` (so `x_e = s_e cos theta_s`), passes span r' at `x = x_e r'/r_s`,
//! `z = h + (E_z - h) r'/r_s`. Its height above the membrane there, D(r'), is zero at the edge;
//! the edge is visible when D > 0 just root-side of it, i.e. when D'(r_s) < 0:
//!
//! ```text
//! D'(r_s) = (E_z - h)/r_s + w' + (x_e/r_s) tan theta + x_e theta' / cos^2 theta
//!         = -[(w + h)/r_s - w'] + s_e theta' / cos theta        (E_z = -w - x_e tan theta)
//! ```
//!
//! So with `alpha = (w + h)/r - w'` (the ray's depression below the blade's own slope; positive,
//! since w is concave), both edges stay visible while
//!
//! ```text
//! (c/2) |theta'| / |cos theta| < alpha,
//! ```
//!
//! the valid twist range `|cos theta| > (c/2) |theta'| / alpha`. The twist itself does not enter
//! on its own: a uniformly twisted blade (theta' = 0) never hides its edges; the span gradient
//! does, amplified as the section turns edge-on to the blade plane. At the default station
//! (52.6 m, h = 0.2 m, w = 0.094 m, w' = 0.0016) alpha is 4.0e-3: a collective profile of
//! amplitude A has theta' = 1.47 A / 200 m at the station, so 10 deg gives a ratio of 0.12,
//! 45 deg 0.58, and the limit is at A = 70 deg (32 deg of twist at the station); beyond it the
//! root-side membrane hides the edge on the gradient's side and the measurement says so
//! ([`super::InvalidReason::SelfOccluded`]).
//! `occlusion::tests::closed_form_limit_matches_ray_marching` checks the formula against rays cast
//! through the exact section geometry.

use super::estimate::InvalidReason;
use super::model::Measurer;
#[cfg(test)]
use super::types::Edge;
use super::types::Params;

impl Measurer {
    /// `(c/2) |theta'| / (alpha |cos theta|)` at the station for the parameters: below 1 both edges
    /// are visible, at 1 the one on the gradient's side grazes the membrane before it (see the
    /// module's derivation).
    pub(super) fn occlusion_ratio(&self, p: &Params) -> f64 {
        let coning = self.coning_for(p.pressure);
        let r = self.station_m;
        let h = self.camera.mount.offset_m;
        let alpha = (coning.deflection_m(r) + h) / r - coning.slope_rad(r);
        let cos = p.theta.cos().abs();
        if alpha.is_nan() || alpha <= 0.0 || cos == 0.0 {
            return f64::INFINITY;
        }
        0.5 * self.chord_m * p.gradient.abs() / (alpha * cos)
    }

    /// The rejection for parameters at or past the self-occlusion limit ([`MAX_OCCLUSION_RATIO`]),
    /// None while both station edges are in sight.
    pub(super) fn self_occlusion(&self, p: &Params) -> Option<InvalidReason> {
        let ratio = self.occlusion_ratio(p);
        (ratio >= MAX_OCCLUSION_RATIO).then_some(InvalidReason::SelfOccluded {
            ratio,
            max: MAX_OCCLUSION_RATIO,
        })
    }

    /// Whether the ray from the camera to the station's edge point passes under the membrane
    /// (the exact section geometry, the fitted twist model) anywhere from `span_m` root-side of the
    /// station to it: the check the closed form is tested against.
    #[cfg(test)]
    fn edge_hidden_by_ray(&self, edge: Edge, p: &Params, span_m: f64) -> bool {
        let coning = self.coning_for(p.pressure);
        let theta = |r: f64| {
            let dr = r - self.station_m;
            p.twist_at(dr)
        };
        let half = self.chord_m / 2.0;
        let target = coning.section_point(self.station_m, edge.sign() * half, p.theta);
        let camera = self.camera.mount.camera_in_blade();
        let steps = 200;
        for k in 1..steps {
            // From just root-side of the edge back toward the root.
            let r = self.station_m - span_m * k as f64 / steps as f64;
            // The section at r (its points sit at spans shifted by s sin(theta) w' by the coning
            // slope): the chordwise s where the ray crosses it, by bisection on the section's x
            // against the ray's x at that point's own span, then the heights compared there.
            let ray_at =
                |y: f64| camera + (target - camera) * ((y - camera.y) / (target.y - camera.y));
            let miss = |s: f64| {
                let q = coning.section_point(r, s, theta(r));
                q.x - ray_at(q.y).x
            };
            let (mut lo, mut hi) = (-half, half);
            if miss(lo) * miss(hi) > 0.0 {
                continue;
            }
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if miss(lo) * miss(mid) <= 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            let surface = coning.section_point(r, 0.5 * (lo + hi), theta(r));
            if ray_at(surface.y).z < surface.z {
                return true;
            }
        }
        false
    }
}

/// The largest occlusion ratio (`(c/2) |theta'| / (alpha |cos theta|)`, see the module) a measurement accepts.
pub const MAX_OCCLUSION_RATIO: f64 = 1.0;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::thesis_measurer as measurer;

    /// For a twist gradient g at the station, the closed form's limit twist
    /// `acos((c/2) g / alpha)` against rays cast through the exact sections (normal tilted by the
    /// coning slope, no first-order shortcut): the edge on the gradient's side is hidden just past
    /// the limit and visible just inside it. Tolerance 2 % of the ratio: the closed form drops
    /// terms of order w'^2 and the ray is marched over 2 m in 1 cm steps.
    #[test]
    fn closed_form_limit_matches_ray_marching() {
        let m = measurer();
        for g in [0.002, 0.004, 0.008] {
            let base = Params {
                theta: 0.0,
                gradient: g,
                curvature: 0.0,
                third: 0.0,
                pressure: m.coning.solar_pressure_pa,
            };
            let limit = {
                let at_zero = m.occlusion_ratio(&base);
                assert!(at_zero < 1.0, "g {g}: ratio {at_zero} at no twist");
                // ratio(theta) = ratio(0) / cos(theta).
                at_zero.acos()
            };
            for (theta, hidden) in [(limit * 0.98, false), (limit * 1.02, true)] {
                let p = Params { theta, ..base };
                let ratio = m.occlusion_ratio(&p);
                assert_eq!(ratio >= MAX_OCCLUSION_RATIO, hidden, "g {g} theta {theta}");
                // The edge whose chordwise sign matches the gradient's is the one hidden.
                let by_ray = m.edge_hidden_by_ray(Edge::Leading, &p, 2.0)
                    || m.edge_hidden_by_ray(Edge::Trailing, &p, 2.0);
                assert_eq!(
                    by_ray,
                    hidden,
                    "g {g}: theta {:.2} deg (limit {:.2} deg), ratio {ratio:.3}",
                    theta.to_degrees(),
                    limit.to_degrees()
                );
            }
        }
    }
}
