//! The measurement's shared vocabulary, a leaf of `measure/`: which edge, the fitted parameters and
//! their twist basis, the profile's sample step, how the sigma is formed. Every stage imports it;
//! it imports only the result types of `estimate` (a leaf too).

use serde::{Deserialize, Serialize};

use super::estimate::Prior;
use crate::geometry::BladeGeometry;
use crate::render::Scene;
use crate::validate::Named;

/// Spacing of the samples along a profile across an edge (px): bilinear samples every quarter
/// pixel, so central differences span half a pixel and the peak fit's +/-1.5 px window holds
/// 13 samples ([`super::edges::PEAK_HALF_SAMPLES`] either side).
pub(super) const PROFILE_STEP_PX: f64 = 0.25;

/// Which edge: chordwise coordinate sign (+1 leading, -1 trailing).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Edge {
    /// +c/2.
    Leading,
    /// -c/2.
    Trailing,
}

impl Edge {
    /// Both edges, leading first (the order of every per-edge pair in the pipeline).
    pub(super) const BOTH: [Edge; 2] = [Edge::Leading, Edge::Trailing];

    pub(super) fn sign(self) -> f64 {
        match self {
            Edge::Leading => 1.0,
            Edge::Trailing => -1.0,
        }
    }

    /// The other edge.
    pub(super) fn other(self) -> Edge {
        match self {
            Edge::Leading => Edge::Trailing,
            Edge::Trailing => Edge::Leading,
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
    /// A uniform twist `theta` (no gradient, curvature or third derivative) on the coning of
    /// `pressure`: a point of the whole-region search's grid.
    pub(super) fn uniform(theta: f64, pressure: f64) -> Self {
        Self {
            theta,
            gradient: 0.0,
            curvature: 0.0,
            third: 0.0,
            pressure,
        }
    }

    /// The parameters a prior starts the fit from.
    pub(super) fn from_prior(prior: &Prior) -> Self {
        Self {
            theta: prior.differential_twist_rad,
            gradient: prior.twist_gradient_rad_per_m,
            curvature: prior.twist_curvature_rad_per_m2,
            third: prior.twist_third_derivative_rad_per_m3,
            pressure: prior.solar_pressure_pa,
        }
    }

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

/// How the station's twist is estimated from a frame (`[sensing] twist_estimator`,
/// `measure --estimator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TwistEstimator {
    /// The model's edge curves fitted to sub-pixel edge points: needs only the blade's
    /// outline; 1.5-1.6 times the Cramer-Rao bound (docs/validation/measurement.md, "The resolution limit").
    #[default]
    EdgeFit,
    /// The edge fit, then the pixels' intensities fitted by the blade rendered with its
    /// appearance (`measure::intensity`): at the bound on the renderer's own frames, 1.25-1.5
    /// times it on frames made with other pixel filters at the scenario's lens (the edge fit:
    /// 1.5-1.9); about 6 ms more a frame. Needs the blade's appearance ([`IntensityModel`], the
    /// scenario's `[render]`); not the default until it is checked on every scene the edge fit
    /// is (docs/validation/measurement.md, "The resolution limit").
    IntensityFit,
}

impl Named for TwistEstimator {
    const NAMES: &'static [(&'static str, Self)] = &[
        ("edge-fit", Self::EdgeFit),
        ("intensity-fit", Self::IntensityFit),
    ];
}

/// What the intensity fit knows of the blade's appearance: the scene it is seen in (signals,
/// edge tapes, batten, scallop, PSF, the sensor's noise model), where the batten is, and the
/// blade's rung stations (the twist is interpolated between them as the renderer does).
#[derive(Debug, Clone, PartialEq)]
pub struct IntensityModel {
    /// The scene.
    pub scene: Scene,
    /// Span position of each rung (m), root first.
    pub rung_span_m: Vec<f64>,
    /// Where the batten lies (m of span): the sensing station, whichever station is measured.
    pub batten_station_m: f64,
}

impl IntensityModel {
    /// The appearance of a blade of `geometry`'s rungs in `scene`, its batten at
    /// `batten_station_m`.
    pub fn new(scene: Scene, geometry: &BladeGeometry, batten_station_m: f64) -> Self {
        Self {
            scene,
            rung_span_m: geometry.rung_span_m(),
            batten_station_m,
        }
    }
}

/// Where a measurement's `sigma_rad` comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub enum SigmaMethod {
    /// Propagated from the sensor's noise model through the edge locator and the fit
    /// (`measure::sigma`): with the locking correction, z-score mean squares of 0.95-1.16 on every
    /// population studied at the sensing station, 1.3-1.5 at the far rungs 10-14, where the rest
    /// of the locator's pixel-phase bias is not averaged out (docs/validation/measurement.md, "Honest
    /// uncertainty"); about 0.1 ms a frame.
    #[default]
    FromPixels,
    /// The textbook covariance, the residuals' variance times `(J^T J)^-1`: free, but it counts
    /// the locator's deterministic pattern as noise and ignores the points' correlation, so it
    /// is 1.5-2 times too large at a sharp edge and 1.6 times too small at a 1.2 px blur. For a
    /// loop whose controller reads only the twist (the image sensor's).
    FromResiduals,
}

/// The largest |z| of the untold-scallop test accepted by default (`MeasureConfig::max_scallop_z`,
/// `measure::scallop`). Without a scallop the model lacks, z is close to a standard normal
/// (median |z| 0.65-0.68 over 300-frame samples, N(0, 1)'s is 0.674; largest 3.3 in 900 frames:
/// `examples/scallop_test.rs`, docs/validation.md), so 5 is crossed by chance once in ~2 million
/// frames; an untold scallop crosses it from ~0.6 mm (z ~8 per mm at the station), while its
/// twist error is still within the reported sigma (at 0.8 mm the errors' RMS is 1.03 sigma;
/// 0.05 deg errors start near 3 mm).
pub(super) const MAX_SCALLOP_Z: f64 = 5.0;
