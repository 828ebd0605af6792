//! What a measurement returns: a [`TwistMeasurement`] or a [`Rejection`] that says why not, never
//! a number beside a `valid: false`.

use serde::{Deserialize, Serialize};

use crate::camera::Pixel;

/// What the previous frame said (or a default): the starting point of the fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Prior {
    /// Differential twist at the station (rad).
    pub differential_twist_rad: f64,
    /// Solar pressure behind the coning (Pa).
    pub solar_pressure_pa: f64,
    /// The twist's span gradient at the station (rad/m): the fit's starting shape.
    pub twist_gradient_rad_per_m: f64,
    /// The twist's span curvature at the station (rad/m^2).
    pub twist_curvature_rad_per_m2: f64,
    /// The twist's third span derivative at the station (rad/m^3).
    pub twist_third_derivative_rad_per_m3: f64,
}

impl Prior {
    /// A prior of a twist and a coning, with no twist gradient or curvature.
    pub fn new(differential_twist_rad: f64, solar_pressure_pa: f64) -> Self {
        Self {
            differential_twist_rad,
            solar_pressure_pa,
            twist_gradient_rad_per_m: 0.0,
            twist_curvature_rad_per_m2: 0.0,
            twist_third_derivative_rad_per_m3: 0.0,
        }
    }
}

/// A frame whose size is not the camera's: the measurement's and the mount calibration's refusal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, thiserror::Error)]
#[error("frame is {width} x {height} px; the camera is {expected_width} x {expected_height}")]
pub struct WrongSize {
    /// Frame width.
    pub width: u32,
    /// Frame height.
    pub height: u32,
    /// Camera width.
    pub expected_width: u32,
    /// Camera height.
    pub expected_height: u32,
}

impl WrongSize {
    /// A frame of `dimensions` (width, height) against a camera of `expected`: None when they agree.
    pub fn check(dimensions: (u32, u32), expected: (u32, u32)) -> Option<Self> {
        (dimensions != expected).then_some(Self {
            width: dimensions.0,
            height: dimensions.1,
            expected_width: expected.0,
            expected_height: expected.1,
        })
    }
}

/// Why a frame could not be measured.
#[derive(Debug, Clone, PartialEq, Serialize, thiserror::Error)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum InvalidReason {
    /// The frame's size is not the camera's.
    #[error(transparent)]
    WrongSize(WrongSize),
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
    /// The fitted twist turns the membrane root-side of the station into the line of sight to an
    /// edge: that edge is hidden (or grazing), so the points found are not the edge
    /// (`measure::occlusion`).
    #[error("the membrane hides a station edge: (c/2)|twist gradient| / (alpha |cos twist|) = {ratio:.2}, at most {max:.1} is visible")]
    SelfOccluded {
        /// The ratio at the fitted twist.
        ratio: f64,
        /// The largest visible.
        max: f64,
    },
    /// The fit's residuals have structure the points' noise does not explain: the edges have a
    /// shape the blade model does not describe (a scallop it was not told, a tape boundary merged
    /// with the edge).
    #[error("the edges have a shape the blade model does not describe (residual structure {structure:.2}, at most {max:.1})")]
    ModelMismatch {
        /// [`Quality::residual_structure`].
        structure: f64,
        /// The largest accepted.
        max: f64,
    },
    /// The edges sag between the rungs by more than the model is told (`[render] edge_scallop_m`):
    /// the residuals carry the scallop's pattern (`measure::scallop`).
    #[error("the edges sag between the rungs by about {depth_mm:.1} mm, the model assumes {assumed_mm:.1} mm (set [render] edge_scallop_m; scallop test z = {z:.1}, at most {max:.0} accepted)")]
    UntoldScallop {
        /// The depth the residuals indicate (mm; an underestimate).
        depth_mm: f64,
        /// The depth the measurer assumes (mm).
        assumed_mm: f64,
        /// The test statistic ([`Quality::scallop_z`]).
        z: f64,
        /// The largest |z| accepted.
        max: f64,
    },
    /// The edges are blurred beyond what the edge locator is validated for (the optics out of
    /// focus, motion smear): its error grows faster than the fit's sigma says.
    #[error("edges blurred to sigma {sigma_px:.2} px; the measurement holds to {max_px:.1} px")]
    TooBlurred {
        /// Median blur of the edge profiles (Gaussian sigma, px).
        sigma_px: f64,
        /// The largest accepted.
        max_px: f64,
    },
}

/// Quality figures of a measurement (or of the attempt, for a rejection).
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
    /// Median blur of the edge profiles (px): the Gaussian sigma of a blurred step of the same
    /// 25-75 % width (the lens's PSF with the pixel's own width, ~0.3 px).
    pub blur_sigma_px: f64,
    /// The fit's residual RMS over what the points' noise alone leaves (near 1 when the model
    /// describes the edges; see `measure::fit`).
    pub residual_structure: f64,
    /// The test statistic for an edge scallop between the rungs that the model lacks: the
    /// residuals' projection on a scallop's pattern over the points' noise (`measure::scallop`;
    /// near zero without one).
    pub scallop_z: f64,
}

/// A frame measured: the differential twist at the station and what the fit found with it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TwistMeasurement {
    /// Differential twist theta_station - theta_1 (rad).
    pub differential_twist_rad: f64,
    /// Its standard error (rad): by default the sensor noise's share, propagated from the
    /// pixels through the edge locator and the fit (`MeasureConfig::sigma`,
    /// [`crate::measure::SigmaMethod`]). A bias of the model or the scene (a few ten-thousandths of a
    /// degree on clean frames, more beside a glint or at the far stations: docs/validation.md,
    /// "Honest uncertainty") is not in it.
    pub sigma_rad: f64,
    /// The model's share of the error (rad, one standard deviation): what the pixels' noise does
    /// not explain, from the mount's and the lens's uncertainty and the measurement's own pixel
    /// model (see [`Systematic`]). Independent of the noise: the total is their root sum square
    /// ([`TwistMeasurement::total_sigma_rad`]).
    pub systematic_sigma_rad: f64,
    /// Its parts.
    pub systematic: Systematic,
    /// Twist gradient along the span at the station (rad/m).
    pub twist_gradient_rad_per_m: f64,
    /// Twist curvature along the span at the station (rad/m^2).
    pub twist_curvature_rad_per_m2: f64,
    /// The twist's third span derivative at the station (rad/m^3): the profile's departure from
    /// a parabola over the edge windows (a cyclic twist A sin(pi r / L) has -A (pi / L)^3 cos).
    pub twist_third_derivative_rad_per_m3: f64,
    /// Solar pressure of the fitted coning (Pa).
    pub solar_pressure_pa: f64,
    /// Quality figures.
    pub quality: Quality,
    /// With `twist_estimator = "intensity-fit"`: what the intensity fit made of the frame
    /// (`measure::intensity`); null for the edge fit.
    pub intensity: Option<IntensityOutcome>,
    /// Leading-edge points used (px).
    pub leading_edge_points_px: Vec<Pixel>,
    /// Trailing-edge points used (px).
    pub trailing_edge_points_px: Vec<Pixel>,
}

impl TwistMeasurement {
    /// The twist's whole standard error (rad): the noise's and the model's shares in root sum
    /// square.
    pub fn total_sigma_rad(&self) -> f64 {
        self.sigma_rad.hypot(self.systematic_sigma_rad)
    }

    /// The prior for the next frame.
    /// The next frame's prior: this estimate, its twist shape included.
    pub fn as_prior(&self) -> Prior {
        Prior {
            differential_twist_rad: self.differential_twist_rad,
            solar_pressure_pa: self.solar_pressure_pa,
            twist_gradient_rad_per_m: self.twist_gradient_rad_per_m,
            twist_curvature_rad_per_m2: self.twist_curvature_rad_per_m2,
            twist_third_derivative_rad_per_m3: self.twist_third_derivative_rad_per_m3,
        }
    }

    /// Every edge point, leading then trailing (px).
    pub fn edge_points_px(&self) -> impl Iterator<Item = &Pixel> {
        self.leading_edge_points_px
            .iter()
            .chain(&self.trailing_edge_points_px)
    }
}

/// A frame that could not be measured, and how far the attempt got.
#[derive(Debug, Clone, PartialEq, Serialize, thiserror::Error)]
#[error("{reason}")]
pub struct Rejection {
    /// Why.
    pub reason: InvalidReason,
    /// The attempt's figures (edge points found, residual, whether the search ran).
    pub quality: Quality,
}

/// The outcome of measuring one frame.
pub type MeasureResult = Result<TwistMeasurement, Rejection>;

/// One station of `measure --all-stations`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StationReport {
    /// Rung number (1 = root) of the dynamics model.
    pub rung: usize,
    /// Span position (m).
    pub station_m: f64,
    /// Differential twist theta_rung - theta_1 (deg); null when invalid.
    pub differential_twist_deg: Option<f64>,
    /// Its standard error from the noise (deg); null when invalid.
    pub sigma_deg: Option<f64>,
    /// The model's share (deg; `measure::systematic`); null when invalid.
    pub systematic_sigma_deg: Option<f64>,
    /// Both in root sum square (deg); null when invalid.
    pub total_sigma_deg: Option<f64>,
    /// Whether it was measured.
    pub valid: bool,
    /// Why not.
    pub reason: Option<String>,
}

impl StationReport {
    /// The report of one station's result.
    pub fn new(rung: usize, station_m: f64, result: &MeasureResult) -> Self {
        let ok = result.as_ref().ok();
        Self {
            rung,
            station_m,
            differential_twist_deg: result
                .as_ref()
                .ok()
                .map(|m| m.differential_twist_rad.to_degrees()),
            sigma_deg: result.as_ref().ok().map(|m| m.sigma_rad.to_degrees()),
            systematic_sigma_deg: ok.map(|m| m.systematic_sigma_rad.to_degrees()),
            total_sigma_deg: ok.map(|m| m.total_sigma_rad().to_degrees()),
            valid: result.is_ok(),
            reason: result.as_ref().err().map(|r| r.reason.to_string()),
        }
    }
}

/// `measure --json`: the outcome in degrees, with the error against a truth file when given.
#[derive(Debug, Clone, Serialize)]
pub struct MeasureReport {
    /// Whether a measurement was made.
    pub valid: bool,
    /// The differential twist (deg); null when invalid.
    pub differential_twist_deg: Option<f64>,
    /// Its standard error from the sensor's noise (deg); null when invalid.
    pub sigma_deg: Option<f64>,
    /// The model's share of the error (deg): the mount's and the lens's uncertainty and the
    /// pixel model (`measure::systematic`); null when invalid.
    pub systematic_sigma_deg: Option<f64>,
    /// Both in root sum square (deg): the error to expect on a real camera's frame; null when
    /// invalid.
    pub total_sigma_deg: Option<f64>,
    /// Which estimate the twist is: `edge-fit`, or `intensity-fit` when that fit was asked for,
    /// made and believed (`estimate.intensity` says why not); null when invalid.
    pub estimator: Option<&'static str>,
    /// Span position of the station (m).
    pub station_m: f64,
    /// The truth file's differential twist (deg), when one was given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub true_differential_twist_deg: Option<f64>,
    /// Measured minus true (deg), when both exist.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error_deg: Option<f64>,
    /// Why not, when invalid.
    pub reason: Option<String>,
    /// The measurement (or rejection) in full.
    pub estimate: serde_json::Value,
    /// With `--all-stations`: every rung in view, the sensing station among them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stations: Option<Vec<StationReport>>,
}

impl MeasureReport {
    /// Summarise a result at `station_m`, against the true twist (rad) when known.
    pub fn new(result: &MeasureResult, station_m: f64, true_twist_rad: Option<f64>) -> Self {
        let deg = result
            .as_ref()
            .ok()
            .map(|m| m.differential_twist_rad.to_degrees());
        let true_deg = true_twist_rad.map(f64::to_degrees);
        let estimate = match result {
            Ok(m) => serde_json::to_value(m),
            Err(r) => serde_json::to_value(r),
        }
        .unwrap_or(serde_json::Value::Null);
        Self {
            valid: result.is_ok(),
            differential_twist_deg: deg,
            sigma_deg: result.as_ref().ok().map(|m| m.sigma_rad.to_degrees()),
            systematic_sigma_deg: result
                .as_ref()
                .ok()
                .map(|m| m.systematic_sigma_rad.to_degrees()),
            total_sigma_deg: result
                .as_ref()
                .ok()
                .map(|m| m.total_sigma_rad().to_degrees()),
            estimator: result.as_ref().ok().map(|m| match m.intensity {
                Some(IntensityOutcome::Fitted(_)) => "intensity-fit",
                _ => "edge-fit",
            }),
            station_m,
            true_differential_twist_deg: true_deg,
            error_deg: deg.zip(true_deg).map(|(a, b)| a - b),
            reason: result.as_ref().err().map(|r| r.reason.to_string()),
            estimate,
            stations: None,
        }
    }

    /// One or two readable lines.
    pub fn to_text(&self, result: &MeasureResult) -> String {
        let mut out = match result {
            Ok(m) => format!(
                "differential twist at {:.2} m: {:.4} +/- {:.4} deg from the noise ({} edge points, residual {:.3} px, contrast {:.0} DN{})\n\
                 model share +/- {:.4} deg (mount and lens {:.4}, pixel model {:.4}): total +/- {:.4} deg\n",
                self.station_m,
                m.differential_twist_rad.to_degrees(),
                m.sigma_rad.to_degrees(),
                m.quality.edge_points,
                m.quality.fit_residual_px,
                m.quality.contrast_dn,
                if m.quality.fallback_used { ", after a full search" } else { "" },
                m.systematic_sigma_rad.to_degrees(),
                m.systematic.mount_rad.to_degrees(),
                m.systematic.pixel_model_rad.to_degrees(),
                m.total_sigma_rad().to_degrees(),
            ),
            Err(r) => format!("invalid: {}\n", r.reason),
        };
        match result.as_ref().ok().and_then(|m| m.intensity.as_ref()) {
            Some(IntensityOutcome::Fitted(f)) => out.push_str(&format!(
                "intensity fit over {} pixels (reduced chi^2 {:.2}, response side weight {:+.3}, gain {:.4}); the edge fit gave {:.4} deg\n",
                f.pixels,
                f.reduced_chi2,
                f.response_side_weight,
                f.gain,
                f.edge_fit_twist_rad.to_degrees()
            )),
            Some(IntensityOutcome::Failed(e)) => {
                out.push_str(&format!("intensity fit not used: {e}; the twist is the edge fit's\n"))
            }
            None => {}
        }
        if let (Some(t), Some(e)) = (self.true_differential_twist_deg, self.error_deg) {
            let z = result
                .as_ref()
                .map(|m| {
                    format!(
                        " ({:+.1} noise sigma, {:+.1} total sigma)",
                        e / m.sigma_rad.to_degrees(),
                        e / m.total_sigma_rad().to_degrees()
                    )
                })
                .unwrap_or_default();
            out += &format!("truth {t:.4} deg, error {e:+.4} deg{z}\n");
        }
        out
    }
}

/// The model's share of the error, by part (rad, one standard deviation each).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Systematic {
    /// The mount's and the lens's share: roll, yaw, tilt and the principal point.
    pub mount_rad: f64,
    /// The measurement's pixel model (the locking correction's uncertainty).
    pub pixel_model_rad: f64,
    /// The twist's sensitivity to the mount and the lens on this frame (the budget per unit).
    pub mount: MountSensitivity,
}

impl Systematic {
    /// What a frame whose shares could not be formed reports: not a number.
    pub const UNKNOWN: Self = Self {
        mount_rad: f64::NAN,
        pixel_model_rad: f64::NAN,
        mount: MountSensitivity {
            per_roll: f64::NAN,
            per_yaw: f64::NAN,
            per_tilt: f64::NAN,
            per_cx_px: f64::NAN,
            per_cy_px: f64::NAN,
        },
    };

    /// The parts in root sum square (rad).
    pub fn total_rad(&self) -> f64 {
        self.mount_rad.hypot(self.pixel_model_rad)
    }
}

/// What is known of the mount and the lens's principal point: one standard deviation of each,
/// independent.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MountUncertainty {
    /// Roll about the optical axis (rad).
    pub roll_rad: f64,
    /// Yaw about the camera's vertical axis (rad).
    pub yaw_rad: f64,
    /// Tilt of the optical axis toward the blade (rad).
    pub tilt_rad: f64,
    /// The principal point, along each image axis (px).
    pub principal_point_px: f64,
}

impl Default for MountUncertainty {
    /// Nothing known beyond the camera file (every share zero).
    fn default() -> Self {
        Self {
            roll_rad: 0.0,
            yaw_rad: 0.0,
            tilt_rad: 0.0,
            principal_point_px: 0.0,
        }
    }
}

/// The measurement's error for each mount and lens parameter by which the real camera differs
/// from the model, on one frame's points (the same convention as docs/validation.md's budget: a
/// camera yawed by +1 arcsec reads about +0.022 deg).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct MountSensitivity {
    /// rad of twist error per rad of roll.
    pub per_roll: f64,
    /// rad of twist error per rad of yaw.
    pub per_yaw: f64,
    /// rad of twist error per rad of tilt.
    pub per_tilt: f64,
    /// rad of twist error per px of the principal point's x.
    pub per_cx_px: f64,
    /// rad of twist error per px of the principal point's y.
    pub per_cy_px: f64,
}

/// The intensity fit's outcome.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IntensityFit {
    /// The station's differential twist (rad).
    pub differential_twist_rad: f64,
    /// Its standard error (rad): the information's, times the root of the reduced chi^2 when
    /// that is above 1 (pixels the model does not quite describe: another pixel filter).
    pub sigma_rad: f64,
    /// The information's alone, `sqrt((F^-1)_00)` (rad): the noise's share.
    pub information_sigma_rad: f64,
    /// The edge fit's twist the fit started from (rad).
    pub edge_fit_twist_rad: f64,
    /// The pixel response's correction: the side weight `a` of the kernel `[a, 1 - 2a, a]` (along
    /// each axis) the rendered blade is taken through. 0: the scene's PSF and pixel describe the
    /// frame; above 0 it is blurrier (a Gaussian of `sqrt(2a)` px more), below 0 sharper.
    pub response_side_weight: f64,
    /// The fitted gain on the blade's signal (1: the scene's brightness).
    pub gain: f64,
    /// The fitted offset of the background above the dark level (DN).
    pub background_dn: f64,
    /// Pixels used.
    pub pixels: usize,
    /// Pixels left out (beyond the gate, or saturated).
    pub excluded_pixels: usize,
    /// The weighted residuals' mean square per degree of freedom: 1 when the pixels are the
    /// model's and the noise model's.
    pub reduced_chi2: f64,
    /// Gauss-Newton iterations.
    pub iterations: usize,
}

/// Why an intensity fit was not made or not believed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, thiserror::Error)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum IntensityFailure {
    /// The station's windows are not in the frame.
    #[error("the station's edge windows are out of the frame")]
    OutOfView,
    /// No appearance of the blade was given (`Measurer::appearance`).
    #[error("no appearance of the blade was given to fit the intensities with")]
    NoAppearance,
    /// The pixels do not determine the parameters.
    #[error("the pixels do not determine the fit's parameters (singular information)")]
    Singular,
    /// The fit left the edge fit's twist by more than `measure::intensity::MAX_MOVE_RAD`.
    #[error(
        "the intensity fit moved the twist by {moved_deg:.4} deg from the edge fit's, more than \
         the {allowed_deg} deg allowed: the pixels are not the model's"
    )]
    Moved {
        /// The move (deg).
        moved_deg: f64,
        /// The largest believed (deg).
        allowed_deg: f64,
    },
    /// The iterations did not settle.
    #[error("the intensity fit did not settle in {iterations} iterations")]
    NotConverged {
        /// Iterations run.
        iterations: usize,
    },
}

/// What the intensity fit made of a frame the edge fit measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum IntensityOutcome {
    /// The fit: the measurement's twist and sigma are its.
    Fitted(IntensityFit),
    /// Not made or not believed: the measurement is the edge fit's.
    Failed(IntensityFailure),
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The wrong-size refusal in `measure --json`, as written out by hand: its fields beside the kind.
    #[test]
    fn a_wrong_size_serialises_with_its_fields_beside_its_kind() {
        let r =
            InvalidReason::WrongSize(WrongSize::check((640, 480), (2048, 1536)).expect("differs"));
        assert_eq!(
            serde_json::to_string(&r).expect("json"),
            r#"{"kind":"wrong_size","width":640,"height":480,"expected_width":2048,"expected_height":1536}"#
        );
        assert_eq!(
            r.to_string(),
            "frame is 640 x 480 px; the camera is 2048 x 1536"
        );
        assert_eq!(WrongSize::check((2048, 1536), (2048, 1536)), None);
    }
}
