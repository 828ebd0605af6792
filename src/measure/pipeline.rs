//! From a frame to the differential twist at the sensing station: [`Measurer::measure`], the
//! pipeline's steps in order, each a function.
//!
//! # Method
//!
//! 1. **Check the frame**: its size must be the camera's; values above the sensor's range mean a
//!    wrong bit depth; a saturated or featureless region around the station cannot be measured.
//! 2. **Predict** where the station's leading and trailing edges are, from the camera model and the
//!    prior (the last estimate of twist and coning, or the blade's default coning).
//! 3. **Sub-pixel edge points** ([`super::edges`]): along each predicted edge, every 0.5 px over at
//!    most +/-30 px (and at most +/-18 m of span), a profile is sampled across the edge (bilinear,
//!    0.25 px steps (`types::PROFILE_STEP_PX`), +/-6 px); the edge point is the peak of the intensity gradient taken along the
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
//!    sensor's noise model through steps 3 and 5 ([`super::sigma`]), and the locator's
//!    pixel-phase bias, predicted for each point, is taken out of the twist ([`super::locking`]).
//! 6. **Fallback** ([`super::search`]): when too few edge points are found where the prior says (the
//!    blade moved, or no prior), OpenCV's Sobel gradient of the whole region the station can occupy
//!    is searched over a grid of twist (-85 to 85 deg) and coning (0 to 1.2e-5 Pa), and steps 2-5
//!    rerun from the best.
//!
//! The camera pitches with the root, so the image measures `theta_station - theta_1` directly.

use nalgebra::Point2;

use super::edges::{reject_outliers, EdgeLine, EdgePoints};
use super::estimate::{
    InvalidReason, MeasureReport, MeasureResult, Prior, Quality, Rejection, StationReport,
    TwistMeasurement, WrongSize,
};
use super::fit::RobustFit;
use super::lm::LmResult;
use super::model::Measurer;
use super::sample::{median, ReadLimit};
use super::sigma::SampledEdge;
use super::types::{Edge, Params};
use crate::render::Frame;

impl Measurer {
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

    /// `measure --json`'s report of a frame measured with no prior, against the true twist (rad)
    /// when known, with every station of `stations` when given (`--all-stations`), and the
    /// measurement itself: what the CLI prints and the Python module returns.
    pub fn report(
        &self,
        frame: &Frame,
        true_twist_rad: Option<f64>,
        stations: Option<&[(usize, f64)]>,
    ) -> (MeasureResult, MeasureReport) {
        let result = self.measure(frame, None);
        let mut report = MeasureReport::new(&result, self.station_m, true_twist_rad);
        report.stations = stations.map(|s| self.measure_stations(frame, s));
        (result, report)
    }

    /// Measure a frame. `prior` is the last valid estimate (None: the defaults).
    pub fn measure(&self, frame: &Frame, prior: Option<Prior>) -> MeasureResult {
        let model = &self.camera.model;
        if let Some(wrong) = WrongSize::check(frame.dimensions(), (model.width_px, model.height_px))
        {
            return reject(InvalidReason::WrongSize(wrong), Quality::default());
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

    /// Steps 3-5 from `prior`, reading only within `limit` when one is given
    /// ([`Measurer::measure_within`]).
    pub(super) fn measure_from_limited(
        &self,
        frame: &Frame,
        prior: Prior,
        fallback: bool,
        limit: Option<&ReadLimit>,
    ) -> MeasureResult {
        let mut quality = Quality {
            fallback_used: fallback,
            ..Quality::default()
        };
        let mut params = Params::from_prior(&prior);
        // Two passes: points from the prior's prediction, then again from the first fit (so a
        // prior a few degrees off still centres the profiles on the edges).
        let mut converged = None;
        for pass in 0..2 {
            let fitted = match self.fit_pass(frame, &params, pass, limit, &mut quality) {
                Ok(fitted) => fitted,
                Err(reason) => return reject(reason, quality),
            };
            let moved_px = self.largest_edge_shift_px(&params, &fitted.fit.params);
            params = fitted.fit.params;
            converged = Some(fitted);
            // A second pass re-centres the profiles on the fitted edges (the edge locator's bias
            // depends on where the profile's samples fall); when the edges moved by less than
            // SECOND_PASS_PX anywhere along the sampled windows it changes nothing measurable.
            if pass == 0 && moved_px < SECOND_PASS_PX {
                break;
            }
        }
        match converged {
            Some(fitted) => self
                .accept(frame, fitted, quality)
                .map(|m| self.estimate_twist(frame, m, limit)),
            None => reject(InvalidReason::NoEdges, quality),
        }
    }

    /// Steps 3 and 4 for both edges from `params`: each edge's line, its points without outliers,
    /// and the edges' median step and blur. A rejection when an edge is out of view or most
    /// profiles are saturated.
    fn sample_edges(
        &self,
        frame: &Frame,
        params: &Params,
        limit: Option<&ReadLimit>,
    ) -> Result<SampledEdges, InvalidReason> {
        let sample = |edge: Edge| -> Result<(EdgeLine, EdgePoints), InvalidReason> {
            let (origin, tangent) = self
                .edge_frame(edge, params)
                .ok_or(InvalidReason::NoEdges)?;
            let normal = self.outward_normal(edge, origin, tangent, params);
            let line = EdgeLine {
                origin,
                tangent,
                normal,
            };
            Ok((line, self.edge_points(frame, edge, &line, params, limit)))
        };
        let (leading, trailing) = (sample(Edge::Leading)?, sample(Edge::Trailing)?);
        let both = [&leading.1, &trailing.1];
        let profiles: usize = both.iter().map(|e| e.profiles).sum();
        let saturated: usize = both.iter().map(|e| e.saturated).sum();
        if profiles > 0 && saturated * 2 > profiles {
            return Err(InvalidReason::Saturated {
                percent: 100.0 * saturated as f64 / profiles as f64,
            });
        }
        let mut steps: Vec<f64> = both
            .iter()
            .flat_map(|e| e.steps_dn.iter().copied())
            .collect();
        let mut blur: Vec<f64> = both
            .iter()
            .flat_map(|e| e.blur_px.iter().copied())
            .collect();
        Ok(SampledEdges {
            le: reject_outliers(leading.1.points),
            te: reject_outliers(trailing.1.points),
            lines: [leading.0, trailing.0],
            contrast_dn: median(&mut steps),
            blur_px: median(&mut blur),
        })
    }

    /// The edges' point counts against `min_points_per_edge`: a rejection when either is short.
    fn weak_edges(&self, le: &[Point2<f64>], te: &[Point2<f64>]) -> Option<InvalidReason> {
        let need = self.config.min_points_per_edge;
        (le.len() < need || te.len() < need).then_some(InvalidReason::WeakEdges {
            leading: le.len(),
            trailing: te.len(),
            needed: need,
        })
    }

    /// One pass of steps 3-5 from `params`: the edges sampled, the robust fit, and the quality
    /// figures they give.
    fn fit_pass(
        &self,
        frame: &Frame,
        params: &Params,
        pass: usize,
        limit: Option<&ReadLimit>,
        quality: &mut Quality,
    ) -> Result<FittedPass, InvalidReason> {
        let SampledEdges {
            le,
            te,
            lines,
            contrast_dn,
            blur_px,
        } = self.sample_edges(frame, params, limit)?;
        quality.edge_points = le.len() + te.len();
        quality.contrast_dn = contrast_dn;
        quality.blur_sigma_px = blur_px;
        if le.is_empty() && te.is_empty() {
            return Err(InvalidReason::NoEdges);
        }
        if let Some(reason) = self.weak_edges(&le, &te) {
            // A second pass centred on a first fit past the self-occlusion limit finds too
            // few points where the membrane hides the edge: the occlusion is the reason.
            let occluded = (pass == 1).then(|| self.self_occlusion(params)).flatten();
            return Err(occluded.unwrap_or(reason));
        }
        // The robust refit may drop points: the same count holds after it.
        let RobustFit { fit, spans, le, te } = self.fit_robust(le, te, *params);
        if let Some(reason) = self.weak_edges(&le, &te) {
            return Err(reason);
        }
        quality.edge_points = le.len() + te.len();
        quality.fit_residual_px = fit.rms;
        quality.iterations += fit.iterations;
        Ok(FittedPass {
            structure: Self::residual_structure(&fit, le.len()).unwrap_or(f64::NAN),
            le,
            te,
            fit,
            spans,
            lines,
        })
    }

    /// The checks on a converged fit, then its sigma and locking correction: the measurement.
    fn accept(&self, frame: &Frame, fitted: FittedPass, mut quality: Quality) -> MeasureResult {
        let FittedPass {
            le,
            te,
            fit,
            spans,
            lines,
            structure,
        } = fitted;
        let params = fit.params;
        quality.residual_structure = structure;
        let (scallop_z, missing_depth_m) = self
            .scallop_z(&le, &te, &fit, &spans)
            .unwrap_or((f64::NAN, f64::NAN));
        quality.scallop_z = scallop_z;
        // In order: no scallop between the rungs that the model lacks, the model describes the
        // edges, the station's edges are in sight, the blur is within what the edge locator is
        // validated for. The scallop test is one-sided: a tensioned edge sags, so a pattern that
        // indicates a bulge (a total depth below zero) is no scallop, whatever its z.
        let indicated_depth_m = self.config.edge_scallop_m + missing_depth_m;
        let scallop = scallop_z.abs() > self.config.max_scallop_z && indicated_depth_m >= 0.0;
        let failed = [
            scallop.then_some(InvalidReason::UntoldScallop {
                depth_mm: 1e3 * indicated_depth_m,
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
        let sampled = |points, line: &EdgeLine| SampledEdge {
            points,
            origin: line.origin,
            normal: line.normal,
        };
        let edges = [sampled(&le[..], &lines[0]), sampled(&te[..], &lines[1])];
        let shares = self.sigma_and_locking(frame, &edges, &fit, &spans, quality.blur_sigma_px);
        Ok(TwistMeasurement {
            differential_twist_rad: params.theta + shares.locking,
            sigma_rad: shares.sigma,
            systematic_sigma_rad: shares.systematic.total_rad(),
            systematic: shares.systematic,
            twist_gradient_rad_per_m: params.gradient,
            twist_curvature_rad_per_m2: params.curvature,
            twist_third_derivative_rad_per_m3: params.third,
            solar_pressure_pa: params.pressure,
            quality,
            intensity: None,
            leading_edge_points_px: le,
            trailing_edge_points_px: te,
        })
    }
}

/// Both edges sampled from one set of parameters: their points without outliers (leading,
/// trailing), their lines, and the edges' median step (DN) and blur (px).
struct SampledEdges {
    le: Vec<Point2<f64>>,
    te: Vec<Point2<f64>>,
    lines: [EdgeLine; 2],
    contrast_dn: f64,
    blur_px: f64,
}

/// One pass's robust fit with the points it kept, the lines they were sampled on and the
/// residuals' structure.
struct FittedPass {
    le: Vec<Point2<f64>>,
    te: Vec<Point2<f64>>,
    fit: LmResult<Params>,
    spans: [Vec<f64>; 2],
    lines: [EdgeLine; 2],
    structure: f64,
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

pub(super) fn reject(reason: InvalidReason, quality: Quality) -> MeasureResult {
    Err(Rejection { reason, quality })
}
