//! The test for an edge scallop the measurer was not told: the membrane's edge sags between the
//! rungs that hold it (`[render] edge_scallop_m`, inset `d sin^2(pi r / spacing)`), a shape whose
//! period and phase the rung spacing fixes, so only its depth is unknown. The residuals of the
//! converged fit are regressed on the residuals' change per unit of depth: a depth the model
//! lacks leaves that pattern in them, which the four fitted parameters cannot absorb (the
//! pattern repeats every rung; the twist's gradient and curvature are smooth over the ~30 m the
//! edge windows see).

use nalgebra::{Point2, Vector5};

use super::lm::LmResult;
use super::model::Measurer;
use super::types::Params;

/// The depth probe (m): its residual change (~0.2 px per mm at the station) is far above rounding
/// and the response is linear in the depth (the inset is).
const DEPTH_PROBE_M: f64 = 1e-3;

impl Measurer {
    /// The scallop test of a converged fit over the points `le`, `te` (its model curves' nodes at
    /// `spans`): the residuals' projection on the depth pattern g (the change of each residual per
    /// unit of depth, at the fit's parameters and the depth the measurer assumes, less its part
    /// along the fit's Jacobian columns, which the fit absorbs), `z = (g . r) / (s |g|)` with `s`
    /// the points' noise ([`Measurer::residual_noise`]), and the depth missing from the model
    /// that it indicates, `-(g . r) / (g . g)` (m). z is close to a standard normal without a
    /// scallop the model lacks and grows with the depth (~8 per mm at the station; see
    /// [`super::types::MAX_SCALLOP_Z`]). None without a rung spacing or with too few points.
    pub(super) fn scallop_z(
        &self,
        le: &[Point2<f64>],
        te: &[Point2<f64>],
        fit: &LmResult<Params>,
        spans: &[Vec<f64>; 2],
    ) -> Option<(f64, f64)> {
        let r0 = &fit.residuals;
        if self.config.rung_spacing_m <= 0.0 || r0.len() != le.len() + te.len() {
            return None;
        }
        // The fit's residuals are at its parameters with these spans; one evaluation more with
        // the edges 1 mm deeper gives the pattern.
        let mut deeper = self.clone();
        deeper.config.edge_scallop_m += DEPTH_PROBE_M;
        let (r1, c1, _) = deeper.residuals(le, te, &fit.params, spans);
        if !c1.is_finite() || r0.len() != r1.len() {
            return None;
        }
        let mut g: Vec<f64> = r1
            .iter()
            .zip(r0)
            .map(|(a, b)| (a - b) / DEPTH_PROBE_M)
            .collect();
        let noise = Self::residual_noise(r0, le.len())?;
        // The residuals are orthogonal to the fitted parameters' effects (the Jacobian's
        // columns), so only the pattern's part outside them shows: g less its least-squares
        // projection on the columns.
        if fit.jacobian.len() == g.len() {
            let jtg: Vector5<f64> = fit.jacobian.iter().zip(&g).map(|(j, gi)| j * *gi).sum();
            let coeffs = fit.normal_matrix.try_inverse()? * jtg;
            for (gi, j) in g.iter_mut().zip(&fit.jacobian) {
                *gi -= j.dot(&coeffs);
            }
        }
        let norm2 = g.iter().map(|v| v * v).sum::<f64>();
        let dot: f64 = g.iter().zip(r0).map(|(a, b)| a * b).sum();
        (norm2 > 0.0).then(|| (dot / (noise * norm2.sqrt()), -dot / norm2))
    }
}
