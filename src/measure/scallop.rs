//! The test for an edge scallop the measurer was not told: the membrane's edge sags between the
//! rungs that hold it (`[render] edge_scallop_m`, inset `d sin^2(pi r / spacing)`), a shape whose
//! period and phase the rung spacing fixes, so only its depth is unknown. The residuals of the
//! converged fit are regressed on the residuals' change per unit of depth: a depth the model
//! lacks leaves that pattern in them, which the four fitted parameters cannot absorb (the
//! pattern repeats every rung; the twist's gradient and curvature are smooth over the ~30 m the
//! edge windows see). The pattern is taken less its smooth part along each edge (a quadratic in
//! the position along it), so a smooth shape the model lacks, a coning other than Eq. 4.1's,
//! does not read as a scallop; and the pipeline's test is one-sided: a pattern indicating a
//! bulge is no scallop (a tensioned edge only sags).

use nalgebra::{DMatrix, DVector, Point2, Vector5};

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
    /// along the fit's Jacobian columns, which the fit absorbs, and along smooth functions of the
    /// position on each edge), `z = (g . r) / (s |g|)` with `s`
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
        // columns), so only the pattern's part outside them shows; and a smooth shape the model
        // lacks (a coning other than Eq. 4.1's) leaves smooth residuals along each edge, which
        // the pattern's own smooth part (its mean inset) would read as depth. So g is taken less
        // its least-squares projection on the columns and on SMOOTH_ORDER + 1 polynomials in the
        // position along each edge: what is left is the part that repeats every rung.
        g = orthogonal_to_smooth(&g, &fit.jacobian, le, te)?;
        let norm2 = g.iter().map(|v| v * v).sum::<f64>();
        let dot: f64 = g.iter().zip(r0).map(|(a, b)| a * b).sum();
        (norm2 > 0.0).then(|| (dot / (noise * norm2.sqrt()), -dot / norm2))
    }
}

/// Polynomials in the position along each edge that the scallop's pattern is made orthogonal to,
/// per edge: 0 is a constant, 2 a quadratic.
const SMOOTH_ORDER: usize = 2;

/// `g` less its least-squares projection on the fit's Jacobian columns and, for each edge, on
/// the polynomials of degree 0 to [`SMOOTH_ORDER`] in the point's position along the edge
/// (scaled to [-1, 1]). Residuals are leading points then trailing ones. None when the columns
/// are degenerate.
fn orthogonal_to_smooth(
    g: &[f64],
    jacobian: &[Vector5<f64>],
    le: &[Point2<f64>],
    te: &[Point2<f64>],
) -> Option<Vec<f64>> {
    let n = g.len();
    if jacobian.len() != n || le.len() + te.len() != n {
        return None;
    }
    let per_edge = SMOOTH_ORDER + 1;
    let cols = 5 + 2 * per_edge;
    let mut m = DMatrix::zeros(n, cols);
    for (i, j) in jacobian.iter().enumerate() {
        for c in 0..5 {
            m[(i, c)] = j[c];
        }
    }
    for (e, (points, offset)) in [(le, 0), (te, le.len())].into_iter().enumerate() {
        let positions = along_edge(points);
        for (k, t) in positions.iter().enumerate() {
            let mut power = 1.0;
            for d in 0..per_edge {
                m[(offset + k, 5 + e * per_edge + d)] = power;
                power *= t;
            }
        }
    }
    let g_vec = DVector::from_column_slice(g);
    let mt = m.transpose();
    let coeffs = (&mt * &m).try_inverse()? * (&mt * &g_vec);
    let left = g_vec - m * coeffs;
    Some(left.iter().copied().collect())
}

/// Each point's position along its edge's chord (the line from the first point to the last),
/// scaled to [-1, 1]; 0 for all when the edge has under two distinct points.
fn along_edge(points: &[Point2<f64>]) -> Vec<f64> {
    let (Some(first), Some(last)) = (points.first(), points.last()) else {
        return Vec::new();
    };
    let dir = last - first;
    let len2 = dir.norm_squared();
    if len2 == 0.0 {
        return vec![0.0; points.len()];
    }
    points
        .iter()
        .map(|p| 2.0 * (p - first).dot(&dir) / len2 - 1.0)
        .collect()
}
