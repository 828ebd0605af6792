//! The geometry fit: the residuals that tie the measurer's edge points to the projected model of
//! the blade near the station, and their Jacobian, for the solver in [`super::lm`].

use nalgebra::{Matrix5, Point2, Vector2, Vector5};

use super::lm::{levenberg_marquardt_with_jacobian, LmResult};
use super::model::Measurer;
use super::types::{twist_basis, Edge, Params, PRESSURE_SCALE};

impl Measurer {
    /// Levenberg-Marquardt on (theta, gradient, curvature, third derivative, pressure) over the
    /// normal distances of both edges' points to the projected model curves. The twist's span curvature matters: over
    /// the +/-18 m of span the edge windows cover, a 45 deg collective bends 0.36 deg away from its
    /// tangent. Returns the fit and the spans of its model curves' nodes (empty when it could not
    /// start), with which its residuals were computed.
    pub(super) fn fit(
        &self,
        le: &[Point2<f64>],
        te: &[Point2<f64>],
        start: Params,
    ) -> (LmResult<Params>, [Vec<f64>; 2]) {
        // The Jacobian from the model curves alone: the derivative of a point's distance to the
        // curve is minus the curve's motion at the point's foot along the normal (the foot is
        // where the distance is stationary), the motion interpolated between the two nodes of
        // the foot's segment, each node's motion computed with the node itself (the section's
        // and the projection's derivatives), so the Jacobian costs no projections at all.
        let Some(spans) = self
            .curve_spans(Edge::Leading, le, &start)
            .zip(self.curve_spans(Edge::Trailing, te, &start))
        else {
            let failed = LmResult {
                params: start,
                rms: f64::INFINITY,
                iterations: 0,
                residuals: Vec::new(),
                normal_matrix: Matrix5::zeros(),
                jacobian: Vec::new(),
            };
            return (failed, [Vec::new(), Vec::new()]);
        };
        let spans = [spans.0, spans.1];
        let fit = levenberg_marquardt_with_jacobian(
            start,
            fit_step,
            |p| self.residuals(le, te, p, &spans),
            |_, r, curves: &Vec<ModelCurve>| self.curve_jacobian(r.len(), curves, &spans),
        );
        (fit, spans)
    }

    /// [`Measurer::fit`], then once more without the points whose distance to the fitted curves
    /// exceeds four robust standard deviations (1.4826 x the median absolute residual) and
    /// 0.3 px: an edge point found on something else (an occluder's boundary, a star beside the
    /// edge, the limb behind it) pulls a least-squares fit, and the line test before the fit only
    /// drops points more than 1 px off a straight line. With the sensor's noise alone the points
    /// scatter ~0.1 px, so the cut removes almost nothing from a clean frame. Returns the fit, its
    /// curves' spans and the points it used.
    pub(super) fn fit_robust(
        &self,
        le: Vec<Point2<f64>>,
        te: Vec<Point2<f64>>,
        start: Params,
    ) -> RobustFit {
        let (fit, spans) = self.fit(&le, &te, start);
        let r = &fit.residuals;
        if r.is_empty() || r.len() != le.len() + te.len() {
            return RobustFit { fit, spans, le, te };
        }
        let mut abs: Vec<f64> = r.iter().map(|v| v.abs()).collect();
        let worst = abs.iter().copied().max_by(f64::total_cmp).unwrap_or(0.0);
        let mid = abs.len() / 2;
        let cut = (4.0 * 1.4826 * *abs.select_nth_unstable_by(mid, f64::total_cmp).1).max(0.3);
        if worst <= cut {
            return RobustFit { fit, spans, le, te };
        }
        let keep = |pts: &[Point2<f64>], res: &[f64]| -> Vec<Point2<f64>> {
            pts.iter()
                .zip(res)
                .filter(|(_, r)| r.abs() <= cut)
                .map(|(p, _)| *p)
                .collect()
        };
        let (le2, te2) = (keep(&le, &r[..le.len()]), keep(&te, &r[le.len()..]));
        let (refit, spans) = self.fit(&le2, &te2, fit.params);
        RobustFit {
            fit: refit,
            spans,
            le: le2,
            te: te2,
        }
    }

    /// How much of the fit's residual is structure rather than noise: the residuals' RMS over the
    /// RMS of what varies within a few pixels along each edge ([`Measurer::residual_noise`]: the
    /// points' noise and the locator's pixel-grid pattern; a systematic misfit smooth along the
    /// edge is not in it). Near 1 when the model fits; an edge the model does not describe (a
    /// scallop it was not told, a tape boundary merged with the edge) raises it. None with too
    /// few points.
    pub(super) fn residual_structure(fit: &LmResult<Params>, leading: usize) -> Option<f64> {
        let r = &fit.residuals;
        let noise = Self::residual_noise(r, leading)?;
        let cost: f64 = r.iter().map(|v| v * v).sum();
        let rms = (cost / r.len() as f64).sqrt();
        Some(rms / noise)
    }

    /// The points' noise in residuals `r` whose first `leading` belong to the leading edge: the
    /// RMS of each residual less the mean of the 17 around it (8.5 px of edge), over both edges,
    /// scaled by sqrt(17 / 16) for the mean's own share (see [`Measurer::residual_structure`]).
    /// What varies within a few pixels (the points' noise, the edge locator's own pattern, which
    /// repeats with the pixel grid every 1-2 px) stays in it; a misfit smooth over the 8.5 px
    /// does not. None with too few points or none.
    pub(super) fn residual_noise(r: &[f64], leading: usize) -> Option<f64> {
        const HALF: usize = 8;
        let (a, b) = r.split_at(leading.min(r.len()));
        let (mut sum, mut count) = (0.0, 0usize);
        for edge in [a, b] {
            if edge.len() <= 2 * HALF {
                return None;
            }
            let mut window: f64 = edge[..=2 * HALF].iter().sum();
            for i in HALF..edge.len() - HALF {
                if i > HALF {
                    window += edge[i + HALF] - edge[i - HALF - 1];
                }
                let d = edge[i] - window / (2 * HALF + 1) as f64;
                sum += d * d;
                count += 1;
            }
        }
        let n = (2 * HALF + 1) as f64;
        let noise = (sum / count as f64 * n / (n - 1.0)).sqrt();
        (noise > 0.0).then_some(noise)
    }

    /// The spans of one edge's model-curve nodes for a fit from `start`: the curve reaches 10 px
    /// past the first and last points along the edge (the edge's image slows ~1/r^2 along the
    /// span, so the two sides need different lengths of blade), nodes at most 1.5 px apart (a
    /// chord then stays within 1e-4 px of the curve). The same spans serve every step of the fit:
    /// the model's nodes are material points of the edge.
    pub(super) fn curve_spans(
        &self,
        edge: Edge,
        pts: &[Point2<f64>],
        start: &Params,
    ) -> Option<Vec<f64>> {
        const MARGIN_PX: f64 = 10.0;
        let (q0, tangent) = self.edge_frame(edge, start)?;
        let along = |q: &Point2<f64>| (q - q0).dot(&tangent);
        let (first, last) = pts.iter().fold((0.0f64, 0.0f64), |(a, b), q| {
            (a.min(along(q)), b.max(along(q)))
        });
        let (lo_limit, hi_limit) = (self.fd_step_m(), self.coning.span_m);
        // Widen each side until its end node lies MARGIN_PX beyond the points (or the blade
        // ends), then bisect to within a pixel of that.
        let reach = |need_px: f64, direction: f64, limit: f64| -> Option<f64> {
            let beyond = |r: f64| Some(direction * along(&self.edge_px(edge, r, start)?) - need_px);
            let mut inner = self.station_m;
            let mut half = self.span_for_px(edge, start, need_px);
            for _ in 0..40 {
                let r = (self.station_m + direction * half).clamp(lo_limit, hi_limit);
                let past = beyond(r)?;
                if r == limit && past < 0.0 {
                    return Some(r);
                }
                if past >= 0.0 {
                    let mut outer = r;
                    for _ in 0..30 {
                        let mid = 0.5 * (inner + outer);
                        let b = beyond(mid)?;
                        if (0.0..1.0).contains(&b) {
                            return Some(mid);
                        }
                        if b < 0.0 {
                            inner = mid;
                        } else {
                            outer = mid;
                        }
                    }
                    return Some(outer);
                }
                inner = r;
                half *= 1.5;
            }
            None
        };
        let lo = reach(MARGIN_PX - first, -1.0, lo_limit)?;
        let hi = reach(last + MARGIN_PX, 1.0, hi_limit)?;
        // Nodes evenly spaced in 1/r: the image of a point at span r lies ~ a + b / r along the
        // edge (perspective from the root), so they fall nearly evenly in pixels; a quarter more
        // nodes than 1.5 px spacing would need covers the unevenness.
        let length_px =
            along(&self.edge_px(edge, hi, start)?) - along(&self.edge_px(edge, lo, start)?);
        let n = ((1.25 * length_px.abs() / 1.5).ceil() as usize).clamp(2, 4000);
        let (u0, u1) = (1.0 / lo, 1.0 / hi);
        Some(
            (0..=n)
                .map(|k| 1.0 / (u0 + (u1 - u0) * k as f64 / n as f64))
                .collect(),
        )
    }

    /// The fit's Jacobian (step units) from the curves of its residual evaluation: the derivative
    /// of a point's distance is minus the curve's motion at its foot along the normal, the motion
    /// interpolated between the foot's segment's two nodes, each node's motion its analytic
    /// derivative (`ModelCurve::motion`). The twist at node r is theta + g dr + k dr^2 / 2 +
    /// t dr^3 / 6, so a node's motion per unit of g, k and t is its motion per unit of theta times
    /// dr, dr^2 / 2 and dr^3 / 6.
    fn curve_jacobian(
        &self,
        rows: usize,
        curves: &[ModelCurve],
        spans: &[Vec<f64>; 2],
    ) -> Option<Vec<Vector5<f64>>> {
        let mut jac = Vec::with_capacity(rows);
        for (curve, spans) in curves.iter().zip(spans) {
            for foot in &curve.feet {
                let (i, t) = (foot.segment, foot.t);
                let (a, b) = (curve.motion.get(i)?, curve.motion.get(i + 1)?);
                let (wa, wb) = (1.0 - t, t);
                let moved = |k: usize, wa: f64, wb: f64| -foot.normal.dot(&(a[k] * wa + b[k] * wb));
                let ba = twist_basis(spans[i] - self.station_m);
                let bb = twist_basis(spans[i + 1] - self.station_m);
                let twist = |c: usize| moved(0, wa * ba[c], wb * bb[c]);
                jac.push(Vector5::new(
                    twist(0),
                    twist(1),
                    twist(2),
                    twist(3),
                    moved(1, wa, wb),
                ));
            }
        }
        (jac.len() == rows).then_some(jac)
    }

    /// Distances of the points to the model's projected edge curves (polylines through the nodes
    /// at `spans`), their squared sum, and the curves with each point's foot on them (for the
    /// Jacobian).
    pub(super) fn residuals(
        &self,
        le: &[Point2<f64>],
        te: &[Point2<f64>],
        p: &Params,
        spans: &[Vec<f64>; 2],
    ) -> (Vec<f64>, f64, Vec<ModelCurve>) {
        let mut out = Vec::with_capacity(le.len() + te.len());
        let mut curves = Vec::with_capacity(2);
        let projector = self.camera.projector();
        for ((edge, pts), spans) in [(Edge::Leading, le), (Edge::Trailing, te)]
            .into_iter()
            .zip(spans)
        {
            let mut nodes = Vec::with_capacity(spans.len());
            let mut motion = Vec::with_capacity(spans.len());
            for &r in spans {
                let Some((node, m)) = self.edge_px_with_motion(&projector, edge, r, p) else {
                    return (Vec::new(), f64::INFINITY, curves);
                };
                nodes.push(node);
                motion.push(m);
            }
            let mut feet = Vec::with_capacity(pts.len());
            let mut hint = None;
            for q in pts {
                let foot = distance_to_polyline(&nodes, q, hint);
                hint = Some(foot.segment);
                out.push(foot.signed);
                feet.push(foot);
            }
            curves.push(ModelCurve { motion, feet });
        }
        let cost = out.iter().map(|r| r * r).sum();
        (out, cost, curves)
    }
}

/// [`Measurer::fit_robust`]'s result: the fit, the spans of its model curves' nodes, and the
/// leading and trailing edge points it used.
pub(super) struct RobustFit {
    pub(super) fit: LmResult<Params>,
    pub(super) spans: [Vec<f64>; 2],
    pub(super) le: Vec<Point2<f64>>,
    pub(super) te: Vec<Point2<f64>>,
}

/// The fit's parameter step: (theta, gradient, curvature, third derivative, pressure /
/// [`PRESSURE_SCALE`]), the
/// pressure kept non-negative.
fn fit_step(p: &Params, d: &Vector5<f64>) -> Params {
    Params {
        theta: p.theta + d[0],
        gradient: p.gradient + d[1],
        curvature: p.curvature + d[2],
        third: p.third + d[3],
        pressure: (p.pressure + d[4] * PRESSURE_SCALE).max(0.0),
    }
}

/// One edge's projected model curve in a residual evaluation: each node's motion (px) per unit
/// step of the twist and of the pressure (the fit's step units), and the foot of each edge point
/// on the polyline through the nodes.
pub(super) struct ModelCurve {
    motion: Vec<[Vector2<f64>; 2]>,
    feet: Vec<Foot>,
}

/// Where a point meets a polyline: its distance, signed positive on the left of the direction of
/// travel, the segment, the parameter along it (clamped to [0, 1]) and the unit vector from the foot
/// to the point times the sign (the segment's left normal unless the foot is a node).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Foot {
    signed: f64,
    segment: usize,
    t: f64,
    normal: Vector2<f64>,
}

/// Distance from q to a polyline, signed by the side of the nearest segment (see [`Foot`]), and that
/// segment. With a hint (the previous point's segment; the points run along the curve) the search
/// walks from the hint toward the segment q projects onto and takes the nearest of the segments
/// it passed and their neighbours; without one, every segment is tried.
fn distance_to_polyline(curve: &[Point2<f64>], q: &Point2<f64>, hint: Option<usize>) -> Foot {
    let segments = curve.len().saturating_sub(1);
    // The squared distance to segment i (clamped to it) and the parameter of the foot; the
    // nearest segment's foot is then built once.
    let near = |i: usize| {
        let (a, b) = (curve[i], curve[i + 1]);
        let d = b - a;
        let len2 = d.norm_squared();
        if len2 == 0.0 {
            return None;
        }
        let t = ((q - a).dot(&d) / len2).clamp(0.0, 1.0);
        Some(((q - (a + d * t)).norm_squared(), t))
    };
    let foot = |i: usize, t: f64| {
        let (a, b) = (curve[i], curve[i + 1]);
        let d = b - a;
        let left = Vector2::new(-d.y, d.x) / d.norm();
        let off = q - (a + d * t);
        let dist = off.norm();
        // The distance to the polyline itself (clamped to the segment), signed by the side: a
        // continuous function of q and the nodes (the distance to the segment's line would jump
        // by ~1e-4 px where a point moves to the next segment, and stall the fit's steps).
        let sign = if (q - a).dot(&left) < 0.0 { -1.0 } else { 1.0 };
        let normal = if dist > 1e-12 {
            off * (sign / dist)
        } else {
            left
        };
        Foot {
            signed: sign * dist,
            segment: i,
            t,
            normal,
        }
    };
    let mut best: Option<(f64, usize, f64)> = None;
    let mut consider = |i: usize| {
        if let Some((dist2, t)) = near(i) {
            if best.is_none_or(|(b, _, _)| dist2 < b) {
                best = Some((dist2, i, t));
            }
        }
    };
    let range = match hint.filter(|&h| h < segments) {
        Some(h) => {
            // Walk forward while q lies beyond the segment's end, else backward while before its
            // start (the curve is smooth and its segments short), then try the segments walked
            // and one on either side in order: near a vertex q can project inside both.
            let t_at = |i: usize| {
                let d = curve[i + 1] - curve[i];
                let len2 = d.norm_squared();
                (len2 != 0.0).then(|| (q - curve[i]).dot(&d) / len2)
            };
            let mut i = h;
            while i + 1 < segments && t_at(i).is_some_and(|t| t > 1.0) {
                i += 1;
            }
            if i == h {
                while i > 0 && t_at(i).is_some_and(|t| t < 0.0) {
                    i -= 1;
                }
            }
            h.min(i).saturating_sub(1)..(h.max(i) + 2).min(segments)
        }
        None => 0..segments,
    };
    for i in range {
        consider(i);
    }
    match best {
        Some((_, i, t)) => foot(i, t),
        None => Foot {
            signed: f64::INFINITY,
            segment: 0,
            t: 0.0,
            normal: Vector2::zeros(),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::super::lm::levenberg_marquardt;
    use super::*;

    /// Probe of each parameter for finite differences (step units): well above rounding, well
    /// below the curvature of the model over a step.
    const FIT_PROBE: [f64; 5] = [1e-6, 1e-7, 1e-8, 1e-9, 1e-3];

    /// The Jacobian from the model curves' motion agrees with central differences of the whole
    /// residual vector, on the edge points of a rendered 20 deg collective frame, and the fits with
    /// either Jacobian end at the same twist within 1e-8 rad (1e-4 of the measurement's RMS error;
    /// measured 3e-10).
    #[test]
    fn the_curve_jacobian_agrees_with_finite_differences() {
        use crate::geometry::{BladeGeometry, DeformedBlade, TwistProfile};
        use crate::render::{render_frame, Scene};
        let m = crate::measure::thesis_measurer();
        let geometry = BladeGeometry {
            elements: 51,
            chord_m: m.chord_m,
            coning: m.coning,
        };
        let blade =
            DeformedBlade::from_profile(&geometry, TwistProfile::Collective, 20f64.to_radians());
        let frame = render_frame(
            &m.camera,
            &blade,
            &Scene::thesis(m.camera.model.max_dn()),
            m.station_m,
            3,
        );
        let measured = m.measure(&frame, None).expect("valid");
        let (le, te) = (
            &measured.leading_edge_points_px,
            &measured.trailing_edge_points_px,
        );
        let start = Params {
            theta: measured.differential_twist_rad + 0.01,
            gradient: measured.twist_gradient_rad_per_m,
            curvature: measured.twist_curvature_rad_per_m2,
            third: measured.twist_third_derivative_rad_per_m3,
            pressure: measured.solar_pressure_pa * 1.1,
        };
        let spans = [
            m.curve_spans(Edge::Leading, le, &start).expect("spans"),
            m.curve_spans(Edge::Trailing, te, &start).expect("spans"),
        ];
        let residuals = |p: &Params| {
            let (r, c, _) = m.residuals(le, te, p, &spans);
            (r, c)
        };
        let (r0, _, curves) = m.residuals(le, te, &start, &spans);
        let ours_j = m
            .curve_jacobian(r0.len(), &curves, &spans)
            .expect("jacobian");
        for j in 0..5 {
            let mut d = Vector5::zeros();
            d[j] = FIT_PROBE[j];
            let (rq, _) = residuals(&fit_step(&start, &d));
            let (rm, _) = residuals(&fit_step(&start, &(-d)));
            let (mut num, mut den) = (0.0, 0.0);
            for (k, row) in ours_j.iter().enumerate() {
                let central = (rq[k] - rm[k]) / (2.0 * d[j]);
                num += (row[j] - central).powi(2);
                den += central * central;
            }
            // The analytic node motions against central differences of the residuals, O(probe^2)
            // off (the forward differences of the nodes used before agreed to 3e-7 for the twist
            // terms and 1e-5 for the pressure).
            let relative = (num / den).sqrt();
            eprintln!("column {j}: relative difference {relative:.2e}");
            assert!(
                relative < 1e-4,
                "column {j}: relative difference {relative:.2e}"
            );
        }
        let (ours, _) = m.fit(le, te, start);
        let fd = levenberg_marquardt(start, FIT_PROBE, fit_step, residuals);
        eprintln!(
            "ours {:?} {} {}\nfd {:?} {} {}",
            ours.params, ours.rms, ours.iterations, fd.params, fd.rms, fd.iterations
        );
        assert!((ours.params.theta - fd.params.theta).abs() < 1e-7);
        assert!((ours.rms - fd.rms).abs() < 1e-6 * fd.rms);
    }

    /// Walking from the previous point's segment finds the same segment and distance as trying
    /// every segment, for points along a curved polyline (a parabola in 1.5 px segments, the
    /// points up to 2 px off it, in order along it as the edge points are).
    #[test]
    fn walking_from_a_hint_equals_the_full_search() {
        let curve: Vec<Point2<f64>> = (0..60)
            .map(|i| {
                let x = 1.5 * i as f64;
                Point2::new(x, 0.004 * (x - 40.0).powi(2))
            })
            .collect();
        let mut hint = None;
        for k in 0..400 {
            let x = -3.0 + 0.23 * k as f64;
            let q = Point2::new(x, 0.004 * (x - 40.0).powi(2) + 2.0 * (0.7 * k as f64).sin());
            let walked = distance_to_polyline(&curve, &q, hint);
            let full = distance_to_polyline(&curve, &q, None);
            assert_eq!(walked, full, "point {k} at {q:?}");
            hint = Some(walked.segment);
        }
    }

    /// The signed distance to a polyline is the distance to the nearest segment, positive on the
    /// left of the direction of travel.
    #[test]
    fn polyline_distance() {
        let curve = [
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(2.0, 1.0),
        ];
        let f = distance_to_polyline(&curve, &Point2::new(0.5, 0.25), None);
        assert!((f.signed - 0.25).abs() < 1e-12 && f.segment == 0 && (f.t - 0.5).abs() < 1e-12);
        let f = distance_to_polyline(&curve, &Point2::new(2.0, 0.0), None);
        assert!(
            (f.signed + 0.5f64.sqrt()).abs() < 1e-12 && f.segment == 1,
            "{f:?}"
        );
    }
}
