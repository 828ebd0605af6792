//! From a frame to the differential twist at the sensing station: the [`Measurer`] and its model
//! of where the station's edges are.
//!
//! # Method
//!
//! 1. **Check the frame**: its size must be the camera's; values above the sensor's range mean a
//!    wrong bit depth; a saturated or featureless region around the station cannot be measured.
//! 2. **Predict** where the station's leading and trailing edges are, from the camera model and the
//!    prior (the last estimate of twist and coning, or the blade's default coning).
//! 3. **Sub-pixel edge points** ([`super::edges`]): along each predicted edge, every 0.5 px over at
//!    most +/-30 px (and at most +/-18 m of span), a profile is sampled across the edge (bilinear,
//!    0.25 px steps, +/-6 px); the edge point is the peak of the intensity gradient taken along the
//!    step's sign (so a blade darker than its background, the sunlit Earth behind it, measures as
//!    well), refined by a parabola fitted to the logarithms of the 13 samples (+/-1.5 px) around
//!    it, weighted by the gradient squared (exact for a Gaussian-blurred step; the three samples
//!    at the peak alone follow the staircase bilinear sampling leaves in a sharp edge's gradient),
//!    the window moved until it is centred on the fitted peak (`edges::centred_peak`).
//!    Points whose step is below the contrast threshold, or below 0.7 of the edge's median step
//!    (something else crosses the profile), are dropped, and so are runs of points shorter than
//!    4 px (what an occluder or a star leaves between its boundaries). Each profile's quartile
//!    width gives the blur; a median blur above 1.5 px is a rejection
//!    ([`MAX_BLUR_PX`]).
//! 4. **Outliers**: a least-squares line per edge (OpenCV `fitLine`, `DIST_L2`) rejects points more
//!    than 1.5 px from it, then a second line through the inliers those more than 1 px away.
//! 5. **Geometry fit** ([`super::fit`]): the blade near the station,
//!    `theta(r) = theta_s + g (r - r_s) + k (r - r_s)^2 / 2 + t (r - r_s)^3 / 6` (the cubic term
//!    because a cyclic profile A sin(pi r / L) departs from a parabola over the +/-18 m enough to
//!    bias the twist by 0.00027 deg per deg of A), and the coning of Eq. 4.1 with unknown solar
//!    pressure `p_n`, is projected through the camera model; Levenberg-Marquardt adjusts the five
//!    parameters `(theta_s, g, k, t, p_n)` so both projected edge curves pass through both edges'
//!    points (normal distances), then once more without points beyond four robust standard
//!    deviations. Each edge point thus meets its ray's intersection with the modelled blade: no
//!    small-angle shortcut. Twist moves the two edges in opposite directions in the image and
//!    coning moves them together, so both are determined. The twist's sigma is propagated from the
//!    sensor's noise model through steps 3 and 5 ([`super::noise`]), and the locator's
//!    pixel-phase bias, predicted for each point, is taken out of the twist ([`super::locking`]).
//! 6. **Fallback** ([`super::search`]): when too few edge points are found where the prior says (the
//!    blade moved, or no prior), OpenCV's Sobel gradient of the whole region the station can occupy
//!    is searched over a grid of twist (-85 to 85 deg) and coning (0 to 1.2e-5 Pa), and steps 2-5
//!    rerun from the best.
//!
//! The camera pitches with the root, so the image measures `theta_station - theta_1` directly.

use nalgebra::{Point2, Vector2};
use serde::Serialize;

use super::edges::{median, reject_outliers};
use super::estimate::{
    InvalidReason, MeasureResult, Prior, Quality, Rejection, StationReport, TwistMeasurement,
};
use super::noise::SigmaMethod;
use crate::camera::{BladeProjector, MountedCamera};
use crate::geometry::{scallop_inset_m, Coning};
use crate::render::noise::SensorNoise;
use crate::render::Frame;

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
    /// Search the whole region the station can occupy when the prior finds no edges (tens of ms);
    /// false rejects the frame instead (a loop that would rather hold its last value).
    pub search_on_failure: bool,
    /// The edges' scallop between rungs (m, see [`crate::geometry::scallop_inset_m`]): the model's
    /// edges sag by it. 0 for straight edges.
    pub edge_scallop_m: f64,
    /// Spacing of the rungs the scallop hangs between (m).
    pub rung_spacing_m: f64,
    /// Largest |z| of the untold-scallop test accepted ([`Quality::scallop_z`];
    /// `measure::scallop`): 5 by default, infinity to lift the gate for a study.
    pub max_scallop_z: f64,
    /// The sensor's noise model (its photon-transfer calibration: gain, read noise, dark offset),
    /// from which the twist's sigma is propagated (`measure::noise`). The scenario's `[render]`
    /// values; by default the thesis scene's (10 e-/DN, 2 DN, 20 DN).
    pub sensor: SensorNoise,
    /// How the twist's sigma is formed.
    pub sigma: SigmaMethod,
    /// Take the edge locator's predicted pixel-phase bias out of the twist (`measure::locking`,
    /// ~0.35 ms a frame): on by default, off for the closed loop's measurer.
    pub correct_locking: bool,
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
            search_on_failure: true,
            edge_scallop_m: 0.0,
            rung_spacing_m: 200.0 / 19.0,
            max_scallop_z: super::scallop::MAX_SCALLOP_Z,
            sensor: crate::render::Scene::thesis(1023).sensor,
            sigma: SigmaMethod::FromPixels,
            correct_locking: true,
        }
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
pub(super) enum Edge {
    /// +c/2.
    Leading,
    /// -c/2.
    Trailing,
}

impl Edge {
    pub(super) fn sign(self) -> f64 {
        match self {
            Edge::Leading => 1.0,
            Edge::Trailing => -1.0,
        }
    }
}

/// Model parameters: twist at the station, its span gradient, curvature and third derivative,
/// solar pressure.
#[derive(Debug, Clone, Copy)]
pub(super) struct Params {
    pub(super) theta: f64,
    pub(super) gradient: f64,
    pub(super) curvature: f64,
    pub(super) third: f64,
    pub(super) pressure: f64,
}

impl Params {
    /// The twist `dr` metres tipward of the station: theta + g dr + k dr^2 / 2 + t dr^3 / 6.
    pub(super) fn twist_at(&self, dr: f64) -> f64 {
        self.theta + dr * (self.gradient + dr * (0.5 * self.curvature + dr * self.third / 6.0))
    }
}

/// [`Params::twist_at`]'s derivatives with respect to (theta, g, k, t) at `dr` metres from the
/// station, (1, dr, dr^2 / 2, dr^3 / 6): the fit's Jacobian columns for the twist's shape.
pub(super) fn twist_basis(dr: f64) -> [f64; 4] {
    [1.0, dr, 0.5 * dr * dr, dr * dr * dr / 6.0]
}

/// Scale of the pressure parameter in the fit (so all three are of order one step).
pub(super) const PRESSURE_SCALE: f64 = 1e-6;

impl Measurer {
    /// The pipeline for a camera on its mount, a blade of `chord_m` coned as `coning` (whose solar
    /// pressure is the default prior), and the station at `station_m` of span.
    pub fn new(camera: MountedCamera, chord_m: f64, coning: Coning, station_m: f64) -> Self {
        Self {
            max_dn: camera.model.max_dn(),
            camera,
            coning,
            chord_m,
            station_m,
            config: MeasureConfig::default(),
        }
    }

    /// Measure the frame at each `(rung, span_m)` station, each with no prior: the twist along the
    /// whole span from one frame. A station out of view is a rejection, not an error.
    pub fn measure_stations(&self, frame: &Frame, stations: &[(usize, f64)]) -> Vec<StationReport> {
        stations
            .iter()
            .map(|&(rung, span_m)| {
                let at = Self {
                    station_m: span_m,
                    ..self.clone()
                };
                StationReport::new(rung, span_m, &at.measure(frame, None))
            })
            .collect()
    }

    /// The default prior: no twist, the blade's default coning.
    pub fn default_prior(&self) -> Prior {
        Prior::new(0.0, self.coning.solar_pressure_pa)
    }

    pub(super) fn coning_for(&self, pressure: f64) -> Coning {
        Coning {
            solar_pressure_pa: pressure,
            ..self.coning
        }
    }

    /// The projected edge point at span r for the parameters.
    pub(super) fn edge_px(&self, edge: Edge, r: f64, p: &Params) -> Option<Point2<f64>> {
        self.edge_px_with(&self.camera.projector(), edge, r, p)
    }

    /// [`Measurer::edge_px`] through a projector made once (for many points).
    pub(super) fn edge_px_with(
        &self,
        projector: &BladeProjector<'_>,
        edge: Edge,
        r: f64,
        p: &Params,
    ) -> Option<Point2<f64>> {
        let (coning, s, theta) = self.edge_section(edge, r, p);
        projector
            .pixel_unbounded(&coning.section_point(r, s, theta))
            .ok()
    }

    /// Where the model's edge lies in the section at span r for the parameters: the coning, the
    /// edge's chordwise coordinate (the half chord less the scallop's inset, signed by the edge)
    /// and the section's twist ([`Params::twist_at`]).
    fn edge_section(&self, edge: Edge, r: f64, p: &Params) -> (Coning, f64, f64) {
        let theta = p.twist_at(r - self.station_m);
        let half = self.chord_m / 2.0
            - scallop_inset_m(self.config.rung_spacing_m, self.config.edge_scallop_m, r);
        (self.coning_for(p.pressure), edge.sign() * half, theta)
    }

    /// [`Measurer::edge_px_with`] and the point's motion (px) per unit step of the fit's twist and
    /// of its pressure (`PRESSURE_SCALE` Pa), from the section's and the projection's analytic
    /// derivatives (the same pixel as `edge_px_with`).
    pub(super) fn edge_px_with_motion(
        &self,
        projector: &BladeProjector<'_>,
        edge: Edge,
        r: f64,
        p: &Params,
    ) -> Option<(Point2<f64>, [Vector2<f64>; 2])> {
        let (coning, s, theta) = self.edge_section(edge, r, p);
        let (point, per_theta, per_pa) = coning.section_point_with_derivatives(r, s, theta);
        projector
            .pixel_with_motions(&point, &[per_theta, per_pa * PRESSURE_SCALE])
            .ok()
    }

    /// The span distance (m) that moves the station's edge point `px` pixels along the image edge
    /// (the edge's image speed varies ~1/r^2 along the span), clamped to the blade.
    pub(super) fn span_for_px(&self, edge: Edge, p: &Params, px: f64) -> f64 {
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
    pub(super) fn window_px(&self, edge: Edge, p: &Params) -> f64 {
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
    pub(super) fn span_samples(&self, half: f64, n: usize) -> Vec<f64> {
        let lo = (self.station_m - half).max(0.5);
        let hi = (self.station_m + half).min(self.coning.span_m);
        (0..=n)
            .map(|k| lo + (hi - lo) * k as f64 / n as f64)
            .collect()
    }

    /// Predicted station point and unit image tangent of an edge (toward increasing span).
    pub(super) fn edge_frame(&self, edge: Edge, p: &Params) -> Option<(Point2<f64>, Vector2<f64>)> {
        let q0 = self.edge_px(edge, self.station_m, p)?;
        let a = self.edge_px(edge, self.station_m - 0.5, p)?;
        let b = self.edge_px(edge, self.station_m + 0.5, p)?;
        let t = b - a;
        let n = t.norm();
        (n > 0.0 && n.is_finite()).then(|| (q0, t / n))
    }

    /// Measure a frame. `prior` is the last valid estimate (None: the defaults).
    pub fn measure(&self, frame: &Frame, prior: Option<Prior>) -> MeasureResult {
        let (w, h) = frame.dimensions();
        let (cw, ch) = (self.camera.model.width_px, self.camera.model.height_px);
        if (w, h) != (cw, ch) {
            return reject(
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
            return reject(
                InvalidReason::WrongBitDepth {
                    max_value,
                    bit_depth: self.camera.model.bit_depth,
                    max_allowed: self.max_dn,
                },
                Quality::default(),
            );
        }
        let start = prior.unwrap_or_else(|| self.default_prior());
        let first_quality = match self.measure_from(frame, start, false) {
            Err(Rejection {
                reason:
                    InvalidReason::WeakEdges { .. }
                    | InvalidReason::FitFailed { .. }
                    | InvalidReason::NoEdges,
                quality,
            }) => quality,
            done => return done,
        };
        if !self.config.search_on_failure {
            return reject(InvalidReason::NoEdges, first_quality);
        }
        // Fallback: search the region the station can occupy; if the quick search's answer does
        // not measure, the exhaustive one.
        let quick = self.search(frame, false);
        let quick_result = quick.map(|best| self.measure_from(frame, best, true));
        if let Some(Ok(m)) = quick_result {
            return Ok(m);
        }
        match self.search(frame, true) {
            Some(best) if Some(best) != quick => self.measure_from(frame, best, true),
            _ => quick_result.unwrap_or_else(|| {
                reject(
                    InvalidReason::NoEdges,
                    Quality {
                        fallback_used: true,
                        ..first_quality
                    },
                )
            }),
        }
    }

    /// Steps 3-5 from a given prior.
    fn measure_from(&self, frame: &Frame, prior: Prior, fallback: bool) -> MeasureResult {
        self.measure_from_limited(frame, prior, fallback, None)
    }

    pub(super) fn measure_from_limited(
        &self,
        frame: &Frame,
        prior: Prior,
        fallback: bool,
        limit: Option<&super::window::ReadLimit>,
    ) -> MeasureResult {
        let mut quality = Quality {
            fallback_used: fallback,
            ..Quality::default()
        };
        let mut params = Params {
            theta: prior.differential_twist_rad,
            gradient: prior.twist_gradient_rad_per_m,
            curvature: prior.twist_curvature_rad_per_m2,
            third: prior.twist_third_derivative_rad_per_m3,
            pressure: prior.solar_pressure_pa,
        };
        // Two passes: points from the prior's prediction, then again from the first fit (so a
        // prior a few degrees off still centres the profiles on the edges).
        let mut result = None;
        let mut structure = f64::NAN;
        for pass in 0..2 {
            let mut points = Vec::new();
            let mut contrasts = Vec::new();
            let mut blur = Vec::new();
            let mut saturated = (0usize, 0usize);
            let mut lines = Vec::with_capacity(2);
            for edge in [Edge::Leading, Edge::Trailing] {
                let Some((q0, t)) = self.edge_frame(edge, &params) else {
                    return reject(InvalidReason::NoEdges, quality);
                };
                let normal = self.outward_normal(edge, q0, t, &params);
                lines.push((q0, normal));
                let pts = self.edge_points(
                    frame,
                    edge,
                    q0,
                    t,
                    normal,
                    &params,
                    &mut contrasts,
                    &mut blur,
                    &mut saturated,
                    limit,
                );
                points.push(reject_outliers(pts));
            }
            if saturated.1 > 0 && saturated.0 * 2 > saturated.1 {
                return reject(
                    InvalidReason::Saturated {
                        percent: 100.0 * saturated.0 as f64 / saturated.1 as f64,
                    },
                    quality,
                );
            }
            let te = points.pop().unwrap_or_default();
            let le = points.pop().unwrap_or_default();
            let need = self.config.min_points_per_edge;
            quality.edge_points = le.len() + te.len();
            quality.contrast_dn = median(&mut contrasts);
            quality.blur_sigma_px = median(&mut blur);
            if le.is_empty() && te.is_empty() {
                return reject(InvalidReason::NoEdges, quality);
            }
            let weak = |le: &[Point2<f64>], te: &[Point2<f64>]| {
                (le.len() < need || te.len() < need).then_some(InvalidReason::WeakEdges {
                    leading: le.len(),
                    trailing: te.len(),
                    needed: need,
                })
            };
            if let Some(reason) = weak(&le, &te) {
                // A second pass centred on a first fit past the self-occlusion limit finds too
                // few points where the membrane hides the edge: the occlusion is the reason.
                let occluded = (pass == 1).then(|| self.self_occlusion(&params)).flatten();
                return reject(occluded.unwrap_or(reason), quality);
            }
            // The robust refit may drop points: the same count holds after it.
            let super::fit::RobustFit { fit, spans, le, te } = self.fit_robust(le, te, params);
            if let Some(reason) = weak(&le, &te) {
                return reject(reason, quality);
            }
            quality.edge_points = le.len() + te.len();
            structure = Self::residual_structure(&fit, le.len()).unwrap_or(f64::NAN);
            let fitted = fit.params;
            quality.fit_residual_px = fit.rms;
            quality.iterations += fit.iterations;
            let moved_px = self.largest_edge_shift_px(&params, &fitted);
            params = fitted;
            result = Some((le, te, fit, spans, lines));
            // A second pass re-centres the profiles on the fitted edges (the edge locator's bias
            // depends on where the profile's samples fall); when the edges moved by less than
            // SECOND_PASS_PX anywhere along the sampled windows it changes nothing measurable.
            if pass == 0 && moved_px < SECOND_PASS_PX {
                break;
            }
        }
        let Some((le, te, fit, spans, lines)) = result else {
            return reject(InvalidReason::NoEdges, quality);
        };
        quality.residual_structure = structure;
        let (scallop_z, missing_depth_m) = self
            .scallop_z(&le, &te, &fit, &spans)
            .unwrap_or((f64::NAN, f64::NAN));
        quality.scallop_z = scallop_z;
        // The checks on a converged fit, in order: no scallop between the rungs that the model
        // lacks, the model describes the edges, the station's edges are in sight, the blur is
        // within what the edge locator is validated for.
        let failed = [
            (scallop_z.abs() > self.config.max_scallop_z).then_some(InvalidReason::UntoldScallop {
                depth_mm: 1e3 * (self.config.edge_scallop_m + missing_depth_m),
                assumed_mm: 1e3 * self.config.edge_scallop_m,
                z: scallop_z,
                max: self.config.max_scallop_z,
            }),
            (structure > MAX_RESIDUAL_STRUCTURE).then_some(InvalidReason::ModelMismatch {
                structure,
                max: MAX_RESIDUAL_STRUCTURE,
            }),
            self.self_occlusion(&params),
            (quality.blur_sigma_px > MAX_BLUR_PX).then_some(InvalidReason::TooBlurred {
                sigma_px: quality.blur_sigma_px,
                max_px: MAX_BLUR_PX,
            }),
        ];
        if let Some(reason) = failed.into_iter().flatten().next() {
            return reject(reason, quality);
        }
        if quality.fit_residual_px.is_nan()
            || quality.fit_residual_px > self.config.max_residual_px
            || !params.theta.is_finite()
        {
            return reject(
                InvalidReason::FitFailed {
                    residual_px: quality.fit_residual_px,
                },
                quality,
            );
        }
        let sampled = |points, (origin, normal)| super::noise::SampledEdge {
            points,
            origin,
            normal,
        };
        let edges = [sampled(&le[..], lines[0]), sampled(&te[..], lines[1])];
        let (sigma, locking) = self.sigma_and_locking(frame, &edges, &fit, quality.blur_sigma_px);
        Ok(TwistMeasurement {
            differential_twist_rad: params.theta + locking,
            sigma_rad: sigma,
            twist_gradient_rad_per_m: params.gradient,
            twist_curvature_rad_per_m2: params.curvature,
            twist_third_derivative_rad_per_m3: params.third,
            solar_pressure_pa: params.pressure,
            quality,
            leading_edge_points_px: le,
            trailing_edge_points_px: te,
        })
    }
}

/// The largest [`crate::measure::Quality::residual_structure`] a measurement accepts. With the
/// noise from the residuals' local high-pass (2026-12-15), the scene table (docs/validation.md)
/// finds medians of 0.96-1.09 and at most 1.63 (beside a Sun glint) on every scene the model
/// describes, and 100 frames of an edge scallop the model is not told give 1.72-1.88 at 3 mm and
/// 2.24-2.44 at 10 mm with the scallop test lifted: a second line behind `measure::scallop`.
pub const MAX_RESIDUAL_STRUCTURE: f64 = 1.7;

/// The widest edge blur (Gaussian sigma of the profiles, px) a measurement accepts. The scene
/// table (docs/validation.md) finds the twist error within the fit's sigma up to a 1 px PSF
/// (measured blur ~1.05 px) and growing past it: 0.06 deg RMS with errors 2x the sigma at 2 px.
pub const MAX_BLUR_PX: f64 = 1.5;

/// A fit that moves the predicted edges by less than this (px) skips the second sampling pass.
/// With the three-sample peak, 0.1 px (`simulate --sensor image`: RMS 0.00574 deg as with every
/// second pass, measure 0.97 -> 0.82 ms; 0.25 px grew the RMS 3 %); the +/-1.5 px peak fit
/// depends less on where the samples fall, and the cubic term moves the windows' ends more from
/// frame to frame: 0.25 px gives the loop's RMS 0.00404 deg against 0.00405 at 0.1 px, and the
/// loop bench's frame 0.324 ms against 0.362.
const SECOND_PASS_PX: f64 = 0.25;

impl Measurer {
    /// The largest displacement (px) of either predicted edge between two parameter sets, at the
    /// station and the ends of the sampled windows.
    fn largest_edge_shift_px(&self, a: &Params, b: &Params) -> f64 {
        let mut worst: f64 = 0.0;
        for edge in [Edge::Leading, Edge::Trailing] {
            let half = self.span_for_px(edge, a, self.window_px(edge, a));
            for r in [self.station_m - half, self.station_m, self.station_m + half] {
                match (self.edge_px(edge, r, a), self.edge_px(edge, r, b)) {
                    (Some(p), Some(q)) => worst = worst.max((p - q).norm()),
                    _ => return f64::INFINITY,
                }
            }
        }
        worst
    }
}

pub(super) fn reject(reason: InvalidReason, quality: Quality) -> MeasureResult {
    Err(Rejection { reason, quality })
}
