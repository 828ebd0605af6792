//! `heliotwist render`: one synthetic frame of the scenario's blade, from a static twist profile or
//! from the dynamics model's rung angles (a state file), with its ground truth.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::geometry::{DeformedBlade, TwistProfile};
use crate::render::filtered::{render_filtered, FilteredError, PixelFilter};
use crate::render::truth::FrameTruth;
use crate::render::{render_frame, Frame, Scene};
use crate::scenario::{Scenario, ScenarioError};
use crate::validate::{check_range, InvalidValue, Named};

/// Where the frame's twist comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum TwistSource {
    /// A static profile of the given peak differential twist (deg).
    Profile {
        /// The profile along the span.
        profile: TwistProfile,
        /// Its amplitude (deg).
        amplitude_deg: f64,
    },
    /// Absolute rung angles of the dynamics model, one per rung of `blade.elements + 1`: a JSON
    /// file `{"rung_angle_rad": [...]}`.
    StateFile(PathBuf),
    /// Absolute rung angles (rad), one per rung of `blade.elements + 1`, given directly.
    RungAngles(Vec<f64>),
}

/// Why a frame could not be rendered.
#[derive(Debug, thiserror::Error)]
pub enum RenderFrameError {
    /// The scenario (or its camera file) cannot be used.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The rung angles given directly do not fit the blade.
    #[error("rung angles: {message}")]
    RungAngles {
        /// What is wrong with them.
        message: String,
    },
    /// The profile's amplitude is out of range.
    #[error(transparent)]
    Amplitude(#[from] InvalidValue),
    /// The pixel filter's sub-pixels are out of range.
    #[error(transparent)]
    Filtered(#[from] FilteredError),
    /// The state file cannot be read or does not fit the blade.
    #[error("state file {path}: {message}")]
    StateFile {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
}

/// The `--state` file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StateFile {
    rung_angle_rad: Vec<f64>,
}

/// A rendered frame, its truth and scene.
#[derive(Debug, Clone)]
pub struct RenderedFrame {
    /// The frame.
    pub frame: Frame,
    /// Its ground truth.
    pub truth: FrameTruth,
    /// The scene it was rendered with.
    pub scene: Scene,
}

/// Render the scenario's blade with `source`'s twist; `image_name` is recorded in the truth.
pub fn render_scenario_frame(
    scenario: &Scenario,
    source: &TwistSource,
    seed: u64,
    noise: bool,
    image_name: &str,
) -> Result<RenderedFrame, RenderFrameError> {
    render_scenario_frame_with(scenario, source, seed, noise, image_name, None)
}

/// [`render_scenario_frame`], or with `filter` = (a path tracer's pixel filter, sub-pixels per
/// side) the frame [`crate::render::filtered`] makes instead (recorded in the truth's
/// description).
pub fn render_scenario_frame_with(
    scenario: &Scenario,
    source: &TwistSource,
    seed: u64,
    noise: bool,
    image_name: &str,
    filter: Option<(PixelFilter, usize)>,
) -> Result<RenderedFrame, RenderFrameError> {
    let camera = scenario.mounted_camera()?;
    let geometry = scenario.blade_geometry();
    let (blade, description) = match source {
        TwistSource::Profile {
            profile,
            amplitude_deg,
        } => {
            check_range("twist_deg", *amplitude_deg, -90.0, 90.0, "deg")?;
            (
                DeformedBlade::from_profile(&geometry, *profile, amplitude_deg.to_radians()),
                format!("profile:{profile:?}:{amplitude_deg}").to_lowercase(),
            )
        }
        TwistSource::StateFile(path) => {
            let angles = read_state_file(path, scenario.blade.elements + 1)?;
            let ladder = scenario.ladder();
            let blade = DeformedBlade::from_rung_angles(&geometry, &ladder.rung_span_m, &angles)
                .map_err(|e| state_error(path, e.to_string()))?;
            (blade, "state".to_string())
        }
        TwistSource::RungAngles(angles) => {
            let rungs = scenario.blade.elements + 1;
            let bad = |message: String| RenderFrameError::RungAngles { message };
            if angles.len() != rungs {
                return Err(bad(format!(
                    "{} rung angles; the scenario's blade has {rungs} rungs (blade.elements + 1)",
                    angles.len()
                )));
            }
            if let Some(i) = angles.iter().position(|a| !a.is_finite()) {
                return Err(bad(format!(
                    "angle {i} is {}: every angle must be a finite number of rad",
                    angles[i]
                )));
            }
            let ladder = scenario.ladder();
            let blade = DeformedBlade::from_rung_angles(&geometry, &ladder.rung_span_m, angles)
                .map_err(|e| bad(e.to_string()))?;
            (blade, "state".to_string())
        }
    };
    let scene = scenario.scene(camera.model.max_dn(), noise);
    let station = scenario.station_m();
    let (frame, description) = match filter {
        None => (
            render_frame(&camera, &blade, &scene, station, seed),
            description,
        ),
        Some((f, n)) => (
            render_filtered(&camera, &blade, &scene, station, seed, f, n)?,
            format!(
                "{description}; pixel filter {}, {n}x{n} sub-pixels",
                f.word()
            ),
        ),
    };
    let truth = FrameTruth::new(
        &camera,
        &blade,
        &scene,
        station,
        seed,
        image_name,
        &description,
    );
    Ok(RenderedFrame {
        frame,
        truth,
        scene,
    })
}

fn state_error(path: &Path, message: String) -> RenderFrameError {
    RenderFrameError::StateFile {
        path: path.to_path_buf(),
        message,
    }
}

/// Read a state file's rung angles and check there is one per rung.
pub fn read_state_file(path: &Path, rungs: usize) -> Result<Vec<f64>, RenderFrameError> {
    let text = std::fs::read_to_string(path).map_err(|e| state_error(path, e.to_string()))?;
    let parsed: StateFile =
        serde_json::from_str(&text).map_err(|e| state_error(path, e.to_string()))?;
    if parsed.rung_angle_rad.len() != rungs {
        return Err(state_error(
            path,
            format!(
                "rung_angle_rad has {} values; the scenario's blade has {rungs} rungs (blade.elements + 1)",
                parsed.rung_angle_rad.len()
            ),
        ));
    }
    Ok(parsed.rung_angle_rad)
}
