//! From a frame to the differential twist at the sensing station.
//!
//! # Method
//!
//! 1. **Check the frame**: its size must be the camera's; values above the sensor's range mean a
//!    wrong bit depth; a saturated or featureless region around the station cannot be measured.
//! 2. **Predict** where the station's leading and trailing edges are, from the camera model and the
//!    prior (the last estimate of twist and coning, or the scenario's defaults).
//! 3. **Sub-pixel edge points**: along each predicted edge, every 0.5 px over +/-30 px, a profile
//!    is sampled across the edge (bilinear, 0.25 px steps, +/-6 px); the edge point is the centroid
//!    of the intensity gradient around its peak, which for a blurred step is where the geometry puts
//!    the edge. Points whose gradient is below the contrast threshold are dropped.
//! 4. **Outliers**: a robust line per edge (OpenCV `fitLine`, Huber) rejects points more than 1.5 px
//!    from it.
//! 5. **Geometry fit**: the blade's known shape near the station, `theta(r) = theta_s + g (r - r_s)`
//!    and the coning of Eq. 4.1 with unknown solar pressure `p_n`, is projected through the camera
//!    model; Levenberg-Marquardt adjusts `(theta_s, g, p_n)` so both projected edge curves pass
//!    through both edges' points (normal distances). Each edge point thus meets its ray's
//!    intersection with the modelled blade: no small-angle shortcut. Twist moves the two edges in
//!    opposite directions in the image and coning moves them together, so both are determined.
//! 6. **Fallback**: when too few edge points are found where the prior says (the blade moved, or no
//!    prior), OpenCV's Sobel gradient of the whole region the station can occupy is searched over a
//!    grid of twist (-85 to 85 deg) and coning (0 to 1.2e-5 Pa), and steps 2-5 rerun from the best.
//!
//! The camera pitches with the root, so the image measures `theta_station - theta_1` directly.

use image::{ImageBuffer, Luma};
use nalgebra::{Point2, Vector2};
use serde::Serialize;

use super::cv::{fit_line_px, sobel_magnitude, GradientWindow};
use crate::camera::MountedCamera;
use crate::geometry::Coning;
use crate::scenario::{Scenario, ScenarioError};

/// Tuning of the pipeline (pixels of the frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeasureConfig {
    /// Half-length of the sampled stretch of each edge, along the edge (px), at most.
    pub window_half_px: f64,
    /// Half-length of the sampled stretch in span (m), at most: far from the camera the edge's image
    /// is short per metre, and beyond about +/-18 m the local quadratic twist model stops holding.
    pub window_half_span_m: f64,
    /// Spacing of the profiles along the edge (px).
    pub spacing_px: f64,
    /// Half-length of each profile across the edge (px).
    pub profile_half_px: f64,
    /// Smallest step across an edge that counts as an edge (DN).
    pub min_contrast_dn: f64,
    /// Fewest edge points per edge for a measurement.
    pub min_points_per_edge: usize,
    /// Largest RMS normal residual of a valid fit (px).
    pub max_residual_px: f64,
}

impl Default for MeasureConfig {
    fn default() -> Self {
        Self {
            window_half_px: 30.0,
            window_half_span_m: 18.0,
            spacing_px: 0.5,
            profile_half_px: 6.0,
            min_contrast_dn: 60.0,
            min_points_per_edge: 30,
            max_residual_px: 0.5,
        }
    }
}

/// What the previous frame said (or a default): the starting point of the fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Prior {
    /// Differential twist at the station (rad).
    pub differential_twist_rad: f64,
    /// Solar pressure behind the coning (Pa).
    pub solar_pressure_pa: f64,
}

/// Why a frame could not be measured.
#[derive(Debug, Clone, PartialEq, Serialize, thiserror::Error)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum InvalidReason {
    /// The frame's size is not the camera's.
    #[error("frame is {width} x {height} px; the camera is {expected_width} x {expected_height}")]
    WrongSize {
        /// Frame width.
        width: u32,
        /// Frame height.
        height: u32,
        /// Camera width.
        expected_width: u32,
        /// Camera height.
        expected_height: u32,
    },
    /// Values exceed the sensor's range.
    #[error("frame has values up to {max_value}, above the sensor's {bit_depth}-bit range (0 to {max_allowed})")]
    WrongBitDepth {
        /// Largest value found.
        max_value: u16,
        /// Sensor bit depth.
        bit_depth: u32,
        /// Largest allowed value.
        max_allowed: u16,
    },
    /// Too much of the region around the station is at the sensor's maximum.
    #[error("{percent:.0} % of the pixels around the station are saturated")]
    Saturated {
        /// Saturated share of the region (%).
        percent: f64,
    },
    /// No blade edges were found anywhere the station can be (blank frame, blade out of view).
    #[error("no blade edges found where the station can be (blank frame or blade out of view)")]
    NoEdges,
    /// Edges were found but too few or too weak to fit.
    #[error("edges too weak to fit: {leading} leading and {trailing} trailing edge points (need {needed} each)")]
    WeakEdges {
        /// Leading-edge points found.
        leading: usize,
        /// Trailing-edge points found.
        trailing: usize,
        /// Needed per edge.
        needed: usize,
    },
    /// The geometry fit did not converge to a consistent blade.
    #[error("the blade model does not fit the edges (RMS residual {residual_px:.2} px)")]
    FitFailed {
        /// RMS normal residual (px).
        residual_px: f64,
    },
}

/// Quality figures of a measurement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Quality {
    /// Edge points used (both edges).
    pub edge_points: usize,
    /// RMS normal distance of the points from the fitted edge curves (px).
    pub fit_residual_px: f64,
    /// Median step across the edges (DN).
    pub contrast_dn: f64,
    /// Whether the whole-region search was needed.
    pub fallback_used: bool,
    /// Fit iterations.
    pub iterations: usize,
}

/// The result of measuring one frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TwistEstimate {
    /// Whether the estimate can be used.
    pub valid: bool,
    /// Why not, when invalid.
    pub reason: Option<InvalidReason>,
    /// Differential twist theta_station - theta_1 (rad); null when invalid.
    pub differential_twist_rad: Option<f64>,
    /// Twist gradient along the span at the station (rad/m); null when invalid.
    pub twist_gradient_rad_per_m: Option<f64>,
    /// Solar pressure of the fitted coning (Pa); null when invalid.
    pub solar_pressure_pa: Option<f64>,
    /// Quality figures.
    pub quality: Quality,
    /// Leading-edge points used (px).
    pub leading_edge_points_px: Vec<[f64; 2]>,
    /// Trailing-edge points used (px).
    pub trailing_edge_points_px: Vec<[f64; 2]>,
}

impl TwistEstimate {
    fn invalid(reason: InvalidReason, quality: Quality) -> Self {
        Self {
            valid: false,
            reason: Some(reason),
            differential_twist_rad: None,
            twist_gradient_rad_per_m: None,
            solar_pressure_pa: None,
            quality,
            leading_edge_points_px: Vec::new(),
            trailing_edge_points_px: Vec::new(),
        }
    }

    /// The prior for the next frame, if this one is valid.
    pub fn as_prior(&self) -> Option<Prior> {
        Some(Prior {
            differential_twist_rad: self.differential_twist_rad?,
            solar_pressure_pa: self.solar_pressure_pa?,
        })
    }
}

/// The measurement pipeline for one camera, blade and station.
#[derive(Debug, Clone)]
pub struct Measurer {
    /// The camera on its mount.
    pub camera: MountedCamera,
    /// Coning template (its solar pressure is the default prior; the fit replaces it).
    pub coning: Coning,
    /// Chord (m).
    pub chord_m: f64,
    /// Station span (m).
    pub station_m: f64,
    /// Largest sensor value.
    pub max_dn: u16,
    /// Tuning.
    pub config: MeasureConfig,
}

/// Which edge: chordwise coordinate sign (+1 leading, -1 trailing).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Edge {
    Leading,
    Trailing,
}

impl Edge {
    fn sign(self) -> f64 {
        match self {
            Edge::Leading => 1.0,
            Edge::Trailing => -1.0,
        }
    }
}

/// Model parameters: twist at the station, its span gradient and curvature, solar pressure.
#[derive(Debug, Clone, Copy)]
struct Params {
    theta: f64,
    gradient: f64,
    curvature: f64,
    pressure: f64,
}

/// Scale of the pressure parameter in the fit (so all three are of order one step).
const PRESSURE_SCALE: f64 = 1e-6;

impl Measurer {
    /// The pipeline for a scenario's camera, blade and station.
    pub fn from_scenario(s: &Scenario) -> Result<Self, ScenarioError> {
        let camera = s.mounted_camera()?;
        let max_dn = camera.model.max_dn();
        Ok(Self {
            coning: s.coning(),
            chord_m: s.blade.chord_m,
            station_m: s.station_m(),
            max_dn,
            camera,
            config: MeasureConfig::default(),
        })
    }

    /// The default prior: no twist, the scenario's coning.
    pub fn default_prior(&self) -> Prior {
        Prior {
            differential_twist_rad: 0.0,
            solar_pressure_pa: self.coning.solar_pressure_pa,
        }
    }

    fn coning_for(&self, pressure: f64) -> Coning {
        Coning {
            solar_pressure_pa: pressure,
            ..self.coning
        }
    }

    /// The projected edge point at span r for the parameters.
    fn edge_px(&self, edge: Edge, r: f64, p: &Params) -> Option<Point2<f64>> {
        let dr = r - self.station_m;
        let theta = p.theta + p.gradient * dr + 0.5 * p.curvature * dr * dr;
        let point =
            self.coning_for(p.pressure)
                .section_point(r, edge.sign() * self.chord_m / 2.0, theta);
        self.camera.pixel_from_blade_unbounded(&point).ok()
    }

    /// The span distance (m) that moves the station's edge point `px` pixels along the image edge
    /// (the edge's image speed varies ~1/r^2 along the span), clamped to the blade.
    fn span_for_px(&self, edge: Edge, p: &Params, px: f64) -> f64 {
        let speed = match (
            self.edge_px(edge, self.station_m - 0.5, p),
            self.edge_px(edge, self.station_m + 0.5, p),
        ) {
            (Some(a), Some(b)) => (b - a).norm(),
            _ => 1.0,
        };
        (px / speed.max(1e-3)).min(self.coning.span_m)
    }

    /// The sampled half-length along an edge (px): `window_half_px`, or less where that would span
    /// more than `window_half_span_m` of blade.
    fn window_px(&self, edge: Edge, p: &Params) -> f64 {
        let px_per_m = self.config.window_half_px
            / self
                .span_for_px(edge, p, self.config.window_half_px)
                .max(1e-9);
        self.config
            .window_half_px
            .min(self.config.window_half_span_m * px_per_m)
            .max(8.0)
    }

    /// Spans from r_s - half to r_s + half, clamped inside the blade (and in front of the camera).
    fn span_samples(&self, half: f64, n: usize) -> Vec<f64> {
        let lo = (self.station_m - half).max(0.5);
        let hi = (self.station_m + half).min(self.coning.span_m);
        (0..=n)
            .map(|k| lo + (hi - lo) * k as f64 / n as f64)
            .collect()
    }

    /// Predicted station point and unit image tangent of an edge (toward increasing span).
    fn edge_frame(&self, edge: Edge, p: &Params) -> Option<(Point2<f64>, Vector2<f64>)> {
        let q0 = self.edge_px(edge, self.station_m, p)?;
        let a = self.edge_px(edge, self.station_m - 0.5, p)?;
        let b = self.edge_px(edge, self.station_m + 0.5, p)?;
        let t = b - a;
        let n = t.norm();
        (n > 0.0 && n.is_finite()).then(|| (q0, t / n))
    }

    /// Measure a frame. `prior` is the last valid estimate (None: the defaults).
    pub fn measure(
        &self,
        frame: &ImageBuffer<Luma<u16>, Vec<u16>>,
        prior: Option<Prior>,
    ) -> TwistEstimate {
        let (w, h) = frame.dimensions();
        let (cw, ch) = (self.camera.model.width_px, self.camera.model.height_px);
        if (w, h) != (cw, ch) {
            return TwistEstimate::invalid(
                InvalidReason::WrongSize {
                    width: w,
                    height: h,
                    expected_width: cw,
                    expected_height: ch,
                },
                Quality::default(),
            );
        }
        // Bit depth: every 61st pixel of the frame (a 10-bit frame scaled to 16 bits fails at once).
        let data = frame.as_raw();
        let max_value = data.iter().step_by(61).copied().max().unwrap_or(0);
        if max_value > self.max_dn {
            return TwistEstimate::invalid(
                InvalidReason::WrongBitDepth {
                    max_value,
                    bit_depth: self.camera.model.bit_depth,
                    max_allowed: self.max_dn,
                },
                Quality::default(),
            );
        }
        let start = prior.unwrap_or_else(|| self.default_prior());
        let first = self.measure_from(frame, start, false);
        match &first.reason {
            Some(InvalidReason::WeakEdges { .. })
            | Some(InvalidReason::FitFailed { .. })
            | Some(InvalidReason::NoEdges) => {}
            _ => return first,
        }
        // Fallback: search the region the station can occupy.
        match self.search(frame) {
            Some(best) => {
                let mut second = self.measure_from(frame, best, true);
                second.quality.fallback_used = true;
                second
            }
            None => {
                let mut q = first.quality;
                q.fallback_used = true;
                TwistEstimate::invalid(InvalidReason::NoEdges, q)
            }
        }
    }

    /// Steps 3-5 from a given prior.
    fn measure_from(
        &self,
        frame: &ImageBuffer<Luma<u16>, Vec<u16>>,
        prior: Prior,
        fallback: bool,
    ) -> TwistEstimate {
        let mut quality = Quality {
            fallback_used: fallback,
            ..Quality::default()
        };
        let mut params = Params {
            theta: prior.differential_twist_rad,
            gradient: 0.0,
            curvature: 0.0,
            pressure: prior.solar_pressure_pa,
        };
        // Two passes: points from the prior's prediction, then again from the first fit (so a
        // prior a few degrees off still centres the profiles on the edges).
        let mut result = None;
        for pass in 0..2 {
            let mut points = Vec::new();
            let mut contrasts = Vec::new();
            let mut saturated = (0usize, 0usize);
            for edge in [Edge::Leading, Edge::Trailing] {
                let Some((q0, t)) = self.edge_frame(edge, &params) else {
                    return TwistEstimate::invalid(InvalidReason::NoEdges, quality);
                };
                let pts =
                    self.edge_points(frame, edge, q0, t, &params, &mut contrasts, &mut saturated);
                points.push(reject_outliers(pts));
            }
            if saturated.1 > 0 && saturated.0 * 2 > saturated.1 {
                return TwistEstimate::invalid(
                    InvalidReason::Saturated {
                        percent: 100.0 * saturated.0 as f64 / saturated.1 as f64,
                    },
                    quality,
                );
            }
            let (le, te) = (&points[0], &points[1]);
            let need = self.config.min_points_per_edge;
            quality.edge_points = le.len() + te.len();
            quality.contrast_dn = median(&mut contrasts);
            if le.is_empty() && te.is_empty() {
                return TwistEstimate::invalid(InvalidReason::NoEdges, quality);
            }
            if le.len() < need || te.len() < need {
                return TwistEstimate::invalid(
                    InvalidReason::WeakEdges {
                        leading: le.len(),
                        trailing: te.len(),
                        needed: need,
                    },
                    quality,
                );
            }
            let (fitted, rms, iterations) = self.fit(le, te, params);
            quality.fit_residual_px = rms;
            quality.iterations += iterations;
            params = fitted;
            result = Some((le.clone(), te.clone()));
            if pass == 0 && (fitted.theta - prior.differential_twist_rad).abs() < 1e-4 {
                break;
            }
        }
        let Some((le, te)) = result else {
            return TwistEstimate::invalid(InvalidReason::NoEdges, quality);
        };
        if quality.fit_residual_px.is_nan()
            || quality.fit_residual_px > self.config.max_residual_px
            || !params.theta.is_finite()
        {
            return TwistEstimate::invalid(
                InvalidReason::FitFailed {
                    residual_px: quality.fit_residual_px,
                },
                quality,
            );
        }
        TwistEstimate {
            valid: true,
            reason: None,
            differential_twist_rad: Some(params.theta),
            twist_gradient_rad_per_m: Some(params.gradient),
            solar_pressure_pa: Some(params.pressure),
            quality,
            leading_edge_points_px: le.iter().map(|p| [p.x, p.y]).collect(),
            trailing_edge_points_px: te.iter().map(|p| [p.x, p.y]).collect(),
        }
    }

    /// Sub-pixel edge points along one predicted edge.
    #[allow(clippy::too_many_arguments)]
    fn edge_points(
        &self,
        frame: &ImageBuffer<Luma<u16>, Vec<u16>>,
        edge: Edge,
        q0: Point2<f64>,
        tangent: Vector2<f64>,
        params: &Params,
        contrasts: &mut Vec<f64>,
        saturated: &mut (usize, usize),
    ) -> Vec<Point2<f64>> {
        let cfg = &self.config;
        // Outward normal: away from the other edge.
        let other = match edge {
            Edge::Leading => self.edge_px(Edge::Trailing, self.station_m, params),
            Edge::Trailing => self.edge_px(Edge::Leading, self.station_m, params),
        };
        let mut normal = Vector2::new(-tangent.y, tangent.x);
        if let Some(o) = other {
            if normal.dot(&(q0 - o)) < 0.0 {
                normal = -normal;
            }
        }
        let window_px = self.window_px(edge, params);
        let steps = (window_px / cfg.spacing_px).round() as i64;
        let n_prof = (2.0 * cfg.profile_half_px / 0.25).round() as usize + 1;
        let mut profile = vec![0.0; n_prof];
        let mut grad = vec![0.0; n_prof];
        let mut out = Vec::with_capacity(2 * steps as usize + 1);
        let max = self.max_dn as f64;
        for k in -steps..=steps {
            let c = q0 + tangent * (k as f64 * cfg.spacing_px);
            let mut inside = true;
            for (i, v) in profile.iter_mut().enumerate() {
                let tau = -cfg.profile_half_px + 0.25 * i as f64;
                let p = c + normal * tau;
                match bilinear(frame, p.x, p.y) {
                    Some(val) => *v = val,
                    None => {
                        inside = false;
                        break;
                    }
                }
            }
            if !inside {
                continue;
            }
            saturated.1 += 1;
            if profile[0] >= max - 0.5 {
                saturated.0 += 1;
            }
            // Intensity falls from the blade (tau < 0) to the sky (tau > 0): g = -dI/dtau.
            for i in 1..n_prof - 1 {
                grad[i] = -(profile[i + 1] - profile[i - 1]) / 0.5;
            }
            grad[0] = 0.0;
            grad[n_prof - 1] = 0.0;
            let (imax, gmax) =
                grad.iter()
                    .enumerate()
                    .fold((0, f64::NEG_INFINITY), |(bi, bv), (i, &g)| {
                        if g > bv {
                            (i, g)
                        } else {
                            (bi, bv)
                        }
                    });
            // A step of S DN blurred over ~1.2 px peaks near S / (sqrt(2 pi) 0.6) ~ 0.66 S per px.
            let step = profile[..n_prof / 4].iter().sum::<f64>() / (n_prof / 4) as f64
                - profile[3 * n_prof / 4..].iter().sum::<f64>() / (n_prof - 3 * n_prof / 4) as f64;
            if gmax < 0.3 * cfg.min_contrast_dn || step < cfg.min_contrast_dn {
                continue;
            }
            // The gradient's peak, refined by a parabola through the logarithms of the three samples
            // around it (exact for a Gaussian-blurred step). A wider centroid would be pulled by the
            // edge tape's inner boundary, which at large twist lies barely a pixel inside the edge.
            if imax < 2 || imax + 2 >= n_prof {
                continue;
            }
            let (ga, gb, gc) = (grad[imax - 1], grad[imax], grad[imax + 1]);
            if ga <= 0.0 || gc <= 0.0 {
                continue;
            }
            let (la, lb, lc) = (ga.ln(), gb.ln(), gc.ln());
            let denom = la - 2.0 * lb + lc;
            if denom >= 0.0 {
                continue;
            }
            let offset = (0.5 * (la - lc) / denom).clamp(-0.5, 0.5);
            let tau = -cfg.profile_half_px + 0.25 * (imax as f64 + offset);
            contrasts.push(step);
            out.push(c + normal * tau);
        }
        out
    }

    /// Levenberg-Marquardt on (theta, gradient, curvature, pressure) over the normal distances of
    /// both edges' points to the projected model curves. The twist's span curvature matters: over
    /// the +/-18 m of span the edge windows cover, a 45 deg collective bends 0.36 deg away from its
    /// tangent. Returns the parameters, the RMS residual and the iterations used.
    fn fit(&self, le: &[Point2<f64>], te: &[Point2<f64>], start: Params) -> (Params, f64, usize) {
        type M4 = nalgebra::Matrix4<f64>;
        type V4 = nalgebra::Vector4<f64>;
        let apply = |p: &Params, d: &V4| Params {
            theta: p.theta + d[0],
            gradient: p.gradient + d[1],
            curvature: p.curvature + d[2],
            pressure: (p.pressure + d[3] * PRESSURE_SCALE).max(0.0),
        };
        let mut p = start;
        let mut lambda = 1e-3;
        let (mut r, mut cost) = self.residuals(le, te, &p);
        let mut iterations = 0;
        let eps = [1e-6, 1e-7, 1e-8, 1e-3];
        for _ in 0..30 {
            iterations += 1;
            let mut jac: Vec<V4> = vec![V4::zeros(); r.len()];
            for (j, e) in eps.iter().enumerate() {
                let mut d = V4::zeros();
                d[j] = *e;
                let (rq, _) = self.residuals(le, te, &apply(&p, &d));
                if rq.len() != r.len() {
                    return (p, f64::INFINITY, iterations);
                }
                for (row, (a, b)) in jac.iter_mut().zip(rq.iter().zip(&r)) {
                    row[j] = (a - b) / e;
                }
            }
            let mut jtj = M4::zeros();
            let mut jtr = V4::zeros();
            for (jv, res) in jac.iter().zip(&r) {
                jtj += jv * jv.transpose();
                jtr += jv * *res;
            }
            let mut improved = false;
            for _ in 0..8 {
                let mut a = jtj;
                for d in 0..4 {
                    a[(d, d)] = a[(d, d)] * (1.0 + lambda) + 1e-12;
                }
                let Some(step) = a.lu().solve(&(-jtr)) else {
                    break;
                };
                let q = apply(&p, &step);
                let (rq, cq) = self.residuals(le, te, &q);
                if rq.len() == r.len() && cq < cost {
                    let converged = (cost - cq) < 1e-10 * cost.max(1e-30);
                    p = q;
                    r = rq;
                    cost = cq;
                    lambda = (lambda * 0.3).max(1e-9);
                    improved = true;
                    if converged {
                        return (p, (cost / r.len() as f64).sqrt(), iterations);
                    }
                    break;
                }
                lambda *= 10.0;
            }
            if !improved {
                break;
            }
        }
        (p, (cost / r.len().max(1) as f64).sqrt(), iterations)
    }

    /// Normal distances of the points to the model's projected edge curves, and their squared sum.
    fn residuals(&self, le: &[Point2<f64>], te: &[Point2<f64>], p: &Params) -> (Vec<f64>, f64) {
        let mut out = Vec::with_capacity(le.len() + te.len());
        for (edge, pts) in [(Edge::Leading, le), (Edge::Trailing, te)] {
            // The curve near the station as a polyline in span covering the sampled window and a
            // margin; each point's distance is to the segment it projects onto (1.5 px segments,
            // straight to 1e-4 px).
            let window_px = self.window_px(edge, p);
            let half = self.span_for_px(edge, p, window_px + 10.0);
            let n = ((2.0 * (window_px + 10.0)) / 1.5).ceil() as usize;
            let spans = self.span_samples(half, n);
            let curve: Option<Vec<Point2<f64>>> =
                spans.iter().map(|&r| self.edge_px(edge, r, p)).collect();
            let Some(curve) = curve else {
                return (Vec::new(), f64::INFINITY);
            };
            let mut hint = None;
            for q in pts {
                let (d, idx) = distance_to_polyline(&curve, q, hint);
                hint = Some(idx);
                out.push(d);
            }
        }
        let cost = out.iter().map(|r| r * r).sum();
        (out, cost)
    }

    /// The whole-region search: the best (twist, pressure) by the smoothed Sobel gradient along
    /// the predicted edges, first on a coarse grid over everything the station can look like
    /// (-85 to 85 deg, 0 to 1.2e-5 Pa) with a 4 px smoothing, then on a fine grid around the best
    /// with 1.5 px smoothing. None if nothing resembling edges is found.
    fn search(&self, frame: &ImageBuffer<Luma<u16>, Vec<u16>>) -> Option<Prior> {
        let deg = std::f64::consts::PI / 180.0;
        let coarse_t: Vec<f64> = (-34..=34).map(|k| 2.5 * k as f64 * deg).collect();
        let coarse_p: Vec<f64> = (0..=80).map(|k| 0.15e-6 * k as f64).collect();
        let window = self.search_window(frame, &coarse_t, &coarse_p)?;
        let (w, h) = (frame.width() as usize, frame.height() as usize);
        let g4 = sobel_magnitude(frame.as_raw(), w, h, window, 4.0).ok()?;
        let (s1, p1) = self.grid_best(&g4, &coarse_t, &coarse_p)?;
        if s1 < 0.1 * self.config.min_contrast_dn {
            return None;
        }
        let fine_t: Vec<f64> = (-10..=10)
            .map(|k| p1.differential_twist_rad + 0.25 * k as f64 * deg)
            .collect();
        let fine_p: Vec<f64> = (-10..=10)
            .map(|k| (p1.solar_pressure_pa + 0.02e-6 * k as f64).max(0.0))
            .collect();
        let g1 = sobel_magnitude(frame.as_raw(), w, h, window, 1.5).ok()?;
        let (_, p2) = self.grid_best(&g1, &fine_t, &fine_p)?;
        Some(p2)
    }

    /// The frame window holding every predicted station edge stretch of the grid.
    fn search_window(
        &self,
        frame: &ImageBuffer<Luma<u16>, Vec<u16>>,
        thetas: &[f64],
        pressures: &[f64],
    ) -> Option<(usize, usize, usize, usize)> {
        let (mut x0, mut y0, mut x1, mut y1) = (
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        );
        for &pr in [pressures[0], pressures[pressures.len() - 1]].iter() {
            for &th in thetas {
                let p = Params {
                    theta: th,
                    gradient: 0.0,
                    curvature: 0.0,
                    pressure: pr,
                };
                for edge in [Edge::Leading, Edge::Trailing] {
                    let half = self.span_for_px(edge, &p, 20.0);
                    for r in [self.station_m - half, self.station_m + half] {
                        if let Some(q) = self.edge_px(edge, r.max(0.5), &p) {
                            x0 = x0.min(q.x);
                            x1 = x1.max(q.x);
                            y0 = y0.min(q.y);
                            y1 = y1.max(q.y);
                        }
                    }
                }
            }
        }
        let (w, h) = (frame.width() as f64, frame.height() as f64);
        let (x0, y0) = (
            (x0 - 12.0).clamp(0.0, w - 1.0) as usize,
            (y0 - 12.0).clamp(0.0, h - 1.0) as usize,
        );
        let (x1, y1) = (
            (x1 + 12.0).clamp(0.0, w) as usize,
            (y1 + 12.0).clamp(0.0, h) as usize,
        );
        (x1 >= x0 + 3 && y1 >= y0 + 3).then_some((x0, y0, x1 - x0, y1 - y0))
    }

    /// The grid point whose predicted edges (both, +/-12 m of span) collect the largest mean
    /// gradient, scored by the weaker edge so one edge alone cannot win.
    fn grid_best(
        &self,
        grad: &GradientWindow,
        thetas: &[f64],
        pressures: &[f64],
    ) -> Option<(f64, Prior)> {
        let mut best: Option<(f64, Prior)> = None;
        for &pr in pressures {
            for &th in thetas {
                let p = Params {
                    theta: th,
                    gradient: 0.0,
                    curvature: 0.0,
                    pressure: pr,
                };
                let mut edge_scores = [0.0; 2];
                for (e, edge) in [Edge::Leading, Edge::Trailing].into_iter().enumerate() {
                    let mut n = 0;
                    let half = self.span_for_px(edge, &p, 20.0);
                    for r in self.span_samples(half, 16) {
                        if let Some(q) = self.edge_px(edge, r, &p) {
                            edge_scores[e] += grad.sample(q.x, q.y);
                            n += 1;
                        }
                    }
                    edge_scores[e] /= n.max(1) as f64;
                }
                let s = edge_scores[0].min(edge_scores[1]);
                if best.is_none_or(|(b, _)| s > b) {
                    best = Some((
                        s,
                        Prior {
                            differential_twist_rad: th,
                            solar_pressure_pa: pr,
                        },
                    ));
                }
            }
        }
        best
    }
}

/// Bilinear sample of a 16-bit frame at (u, v) in pixel coordinates; None outside.
fn bilinear(frame: &ImageBuffer<Luma<u16>, Vec<u16>>, u: f64, v: f64) -> Option<f64> {
    let (w, h) = (frame.width() as usize, frame.height() as usize);
    if !(u >= 0.0 && v >= 0.0 && u < (w - 1) as f64 && v < (h - 1) as f64) {
        return None;
    }
    let (x, y) = (u.floor() as usize, v.floor() as usize);
    let (fx, fy) = (u - x as f64, v - y as f64);
    let d = frame.as_raw();
    let at = |c: usize, r: usize| d[r * w + c] as f64;
    Some(
        (1.0 - fy) * ((1.0 - fx) * at(x, y) + fx * at(x + 1, y))
            + fy * ((1.0 - fx) * at(x, y + 1) + fx * at(x + 1, y + 1)),
    )
}

/// Points more than 1.5 px from a robust line through them are dropped (OpenCV fitLine).
fn reject_outliers(points: Vec<Point2<f64>>) -> Vec<Point2<f64>> {
    if points.len() < 3 {
        return points;
    }
    match fit_line_px(&points) {
        Ok(line) => {
            let keep: Vec<Point2<f64>> = points
                .iter()
                .copied()
                .filter(|p| line.distance_px(p).abs() < 1.5)
                .collect();
            // A second pass on the inliers, tighter.
            match fit_line_px(&keep) {
                Ok(l2) if keep.len() >= 3 => keep
                    .into_iter()
                    .filter(|p| l2.distance_px(p).abs() < 1.0)
                    .collect(),
                _ => keep,
            }
        }
        Err(_) => points,
    }
}

/// Signed distance from q to a polyline (by the nearest segment's left normal) and that segment's
/// index. With a hint (the previous point's segment; the points run along the curve) only nearby
/// segments are searched.
fn distance_to_polyline(
    curve: &[Point2<f64>],
    q: &Point2<f64>,
    hint: Option<usize>,
) -> (f64, usize) {
    let mut best = f64::INFINITY;
    let mut signed = f64::INFINITY;
    let mut best_idx = 0;
    let segments = curve.len().saturating_sub(1);
    let range = match hint {
        Some(h) => h.saturating_sub(3)..(h + 4).min(segments),
        None => 0..segments,
    };
    for i in range {
        let (a, b) = (curve[i], curve[i + 1]);
        let d = b - a;
        let len2 = d.norm_squared();
        if len2 == 0.0 {
            continue;
        }
        let t = ((q - a).dot(&d) / len2).clamp(0.0, 1.0);
        let foot = a + d * t;
        let dist = (q - foot).norm();
        if dist < best {
            best = dist;
            best_idx = i;
            let n = Vector2::new(-d.y, d.x) / len2.sqrt();
            signed = (q - a).dot(&n);
        }
    }
    (signed, best_idx)
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
