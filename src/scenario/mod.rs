//! The TOML scenario: every physical parameter with its unit, defaults from the thesis, validation.
//!
//! A scenario file has the sections `[blade]` (Table 2.1), `[actuator]` (Table 3.1), `[controller]`
//! (with each design's own table `[controller.<kind>]`),
//! `[maneuver]`, `[sensing]`, `[camera]` (Table 4.1, Eqs. 4.3-4.4), `[geometry]` (Eqs. 4.1-4.2),
//! `[render]`, `[faults]` (the camera pipeline's), `[simulation]` and `[plant]` (the truth plant the
//! runs are made on, where it differs from `[blade]`, which the designs are made on). Units are in
//! the key names (`span_m`, `spin_rate_rpm`, `damping_n_m2_s_per_rad`). The documented default file is
//! `scenarios/default.toml`, printed by `heliotwist config --print-default`; a test checks that it
//! parses to [`Scenario::default`].
//!
//! Loading rejects unknown keys (with the key's name), and values that make no physical sense: NaN,
//! infinities, zero or negative lengths, masses, rates and so on. Every error names the key, the
//! value and what is allowed.
//!
//! # Example
//!
//! ```
//! use heliotwist::scenario::Scenario;
//! let s = Scenario::from_toml_str("[blade]\nelements = 50\n").unwrap();
//! assert_eq!(s.blade.elements, 50);
//! assert_eq!(s.blade.span_m, 200.0); // the rest keeps the thesis defaults
//! let err = Scenario::from_toml_str("[blade]\nchord_m = -1.0\n").unwrap_err();
//! assert!(err.to_string().contains("blade.chord_m"));
//! ```

mod builders;
pub mod keys;
mod optics;
mod plant;
mod sections;
mod validation;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::camera::CameraFileError;
use crate::control::discrete::{DiscreteError, DiscreteWeights};
use crate::control::law::RootLaw;
use crate::control::lqg::LqgError;
use crate::validate::InvalidValue;
pub use optics::{FocusDistance, MIN_FOCUS_M};
pub use plant::{
    DampingForm, PlantCamera, PlantSection, DEFAULT_LOSS_FACTOR, MAX_STRUCTURAL_ELEMENTS,
};
pub use sections::*;

/// The documented default scenario file, compiled in.
pub const DEFAULT_SCENARIO_TOML: &str = include_str!("../../scenarios/default.toml");

/// Smallest and largest element counts accepted.
pub const ELEMENTS_RANGE: (usize, usize) = (2, 5000);

/// A complete scenario. Construct with [`Scenario::default`] (the thesis) or [`Scenario::load`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// The blade (Table 2.1).
    pub blade: BladeSection,
    /// The root actuator (Table 3.1).
    pub actuator: ActuatorSection,
    /// The inner and outer control loops.
    pub controller: ControllerSection,
    /// The reference maneuver.
    pub maneuver: ManeuverSection,
    /// Where the differential twist is sensed.
    pub sensing: SensingSection,
    /// Which camera model is mounted at the root, and how.
    pub camera: CameraSection,
    /// The deformed blade the camera sees.
    pub geometry: GeometrySection,
    /// The synthetic frames' scene and sensor.
    pub render: RenderSection,
    /// The camera pipeline's faults.
    pub faults: FaultsSection,
    /// Simulation settings.
    pub simulation: SimulationSection,
    /// The truth plant, where it differs from `[blade]` (the designs' model).
    pub plant: PlantSection,
    /// Directory that relative paths in the scenario are resolved against (the scenario file's
    /// directory; the working directory for the built-in default). Not part of the file.
    #[serde(skip)]
    pub base_dir: PathBuf,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            blade: BladeSection::default(),
            actuator: ActuatorSection::default(),
            controller: ControllerSection::default(),
            maneuver: ManeuverSection::default(),
            sensing: SensingSection::default(),
            camera: CameraSection::default(),
            geometry: GeometrySection::default(),
            render: RenderSection::default(),
            faults: FaultsSection::default(),
            simulation: SimulationSection::default(),
            plant: PlantSection::default(),
            base_dir: PathBuf::from("."),
        }
    }
}

/// Why a scenario cannot be used. The CLI maps every variant to exit status 2.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The scenario file could not be read.
    #[error("cannot read scenario file {path}: {error}")]
    Io {
        /// The path given.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
    /// The file is not valid TOML, has an unknown key, or a value of the wrong type. The message is
    /// toml's, which names the key and the line.
    #[error("invalid scenario{}: {message}", path.as_ref().map(|p| format!(" {}", p.display())).unwrap_or_default())]
    Parse {
        /// The file, if it came from one.
        path: Option<PathBuf>,
        /// What the parser said.
        message: String,
    },
    /// A value is out of its allowed range.
    #[error(transparent)]
    Invalid(#[from] InvalidValue),
    /// The camera model file named by `camera.model` cannot be used.
    #[error(transparent)]
    CameraFile(#[from] CameraFileError),
}

impl ScenarioError {
    /// A scenario (and the camera file it names) is the user's: every case is theirs to fix.
    pub fn kind(&self) -> crate::validate::ErrorKind {
        crate::validate::ErrorKind::UserInput
    }
}

impl Scenario {
    /// Parse and validate a scenario from TOML text. Missing keys keep their defaults.
    pub fn from_toml_str(text: &str) -> Result<Self, ScenarioError> {
        if let Ok(tree) = toml::from_str::<toml::Value>(text) {
            keys::check_controller_keys(&tree)?;
        }
        let scenario: Scenario = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            path: None,
            message: e.to_string(),
        })?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Read, parse and validate a scenario file; relative paths inside resolve against its directory.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|error| ScenarioError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        let mut scenario = Self::from_toml_str(&text).map_err(|e| match e {
            ScenarioError::Parse { message, .. } => ScenarioError::Parse {
                path: Some(path.to_path_buf()),
                message,
            },
            other => other,
        })?;
        scenario.base_dir = path
            .parent()
            .map(Path::to_path_buf)
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or_else(|| PathBuf::from("."));
        Ok(scenario)
    }

    /// The scenario at `path`, or the thesis default when `None`.
    pub fn load_or_default(path: Option<&Path>) -> Result<Self, ScenarioError> {
        match path {
            Some(p) => Self::load(p),
            None => Ok(Self::default()),
        }
    }

    /// Span position of the sensing rung (m).
    pub fn station_m(&self) -> f64 {
        self.rung_span_m(self.sensing.station_rung - 1)
    }

    /// Span position of rung `index` (0-based: the root is 0) (m).
    pub fn rung_span_m(&self, index: usize) -> f64 {
        index as f64 * self.blade.span_m / self.blade.elements as f64
    }

    /// Switch the design's outer loop off, leaving the inner loop alone (`outer_gain = 0` for
    /// smith-thesis, `gain_fraction = 0` for wave-absorbing). A design with no outer loop a key
    /// switches off: an error naming `controller.kind`.
    pub fn switch_outer_loop_off(&mut self) -> Result<(), InvalidValue> {
        let c = &mut self.controller;
        if c.designs.switch_outer_loop_off(c.kind) {
            return Ok(());
        }
        Err(InvalidValue::new(
            "controller.kind",
            c.kind.name(),
            "smith-thesis or wave-absorbing (the designs whose outer loop a key switches off)",
        ))
    }

    /// Change the element count, keeping the sensing station at the rung nearest its current span
    /// position, and re-validate (so a bad count is reported against `blade.elements`).
    pub fn set_elements(&mut self, elements: usize) -> Result<(), ScenarioError> {
        let station_fraction = (self.sensing.station_rung - 1) as f64 / self.blade.elements as f64;
        self.blade.elements = elements;
        let rung = (station_fraction * elements as f64).round() as usize + 1;
        self.sensing.station_rung = rung.clamp(2, elements.max(1) + 1);
        Ok(self.validate()?)
    }
}

impl Scenario {
    /// The `lqg` design of `[controller.lqg]` on this scenario's inner loop.
    pub fn lqg_design(&self) -> Result<RootLaw, LqgError> {
        self.controller.designs.lqg.design(self)
    }

    /// The `frame-lqg` law's weights and the camera it is made for (`[controller.frame-lqg]`).
    pub fn frame_weights(&self) -> DiscreteWeights {
        self.controller.designs.frame_lqg.weights(self)
    }

    /// The `frame-lqg` design of `[controller.frame-lqg]` on this scenario's inner-loop plant.
    pub fn frame_design(&self) -> Result<RootLaw, DiscreteError> {
        self.controller.designs.frame_lqg.design(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The documented default file and the built-in defaults are the same scenario.
    #[test]
    fn default_file_matches_builtin_default() {
        let parsed = Scenario::from_toml_str(DEFAULT_SCENARIO_TOML).expect("default parses");
        assert_eq!(parsed, Scenario::default());
    }

    /// Table 2.1's 1/3 rpm and the thesis's 52.63 m station (5 of 19 elements of 200 m).
    #[test]
    fn thesis_station_and_spin() {
        let s = Scenario::default();
        assert!((s.station_m() - 5.0 * 200.0 / 19.0).abs() < 1e-12);
        assert!((s.station_m() - 52.63).abs() < 0.005);
        assert!(
            (s.blade_params().spin_rate_rad_s - 2.0 * std::f64::consts::PI / 180.0).abs() < 1e-15
        );
    }

    fn err_of(text: &str) -> String {
        Scenario::from_toml_str(text)
            .expect_err("must be rejected")
            .to_string()
    }

    #[test]
    fn unknown_keys_are_named() {
        let e = err_of("[blade]\nchrod_m = 0.75\n");
        assert!(e.contains("chrod_m"), "{e}");
        let e = err_of("[bladee]\n");
        assert!(e.contains("bladee"), "{e}");
    }

    #[test]
    fn non_finite_values_rejected() {
        for v in ["nan", "inf", "-inf"] {
            let e = err_of(&format!("[blade]\nspan_m = {v}\n"));
            assert!(e.contains("blade.span_m") && e.contains("finite"), "{e}");
        }
    }

    #[test]
    fn zero_and_negative_rejected_where_unphysical() {
        for (section, key) in [
            ("blade", "chord_m"),
            ("blade", "thickness_m"),
            ("blade", "density_kg_m3"),
            ("blade", "spin_rate_rpm"),
            ("actuator", "gear_ratio"),
            ("actuator", "rotor_inertia_kg_m2"),
            ("simulation", "step_s"),
        ] {
            for v in ["0.0", "-1.0"] {
                let e = err_of(&format!("[{section}]\n{key} = {v}\n"));
                assert!(
                    e.contains(&format!("{section}.{key}")) && e.contains("> 0"),
                    "{e}"
                );
            }
        }
        // Zero is physical for these, negative is not.
        assert!(Scenario::from_toml_str("[blade]\ntip_mass_kg = 0.0\n").is_ok());
        assert!(Scenario::from_toml_str("[blade]\ndamping_n_m2_s_per_rad = 0.0\n").is_ok());
        let e = err_of("[blade]\ntip_mass_kg = -0.1\n");
        assert!(e.contains("blade.tip_mass_kg") && e.contains(">= 0"), "{e}");
    }

    #[test]
    fn element_count_range() {
        assert!(
            Scenario::from_toml_str("[blade]\nelements = 2\n[sensing]\nstation_rung = 2\n").is_ok()
        );
        assert!(Scenario::from_toml_str("[blade]\nelements = 2000\n").is_ok());
        for n in [0, 1, 5001] {
            let e = err_of(&format!(
                "[blade]\nelements = {n}\n[sensing]\nstation_rung = 2\n"
            ));
            assert!(
                e.contains("blade.elements") && e.contains("2 to 5000"),
                "{e}"
            );
        }
        let e = err_of("[blade]\nelements = -3\n");
        assert!(e.contains("elements"), "{e}");
    }

    #[test]
    fn wrong_types_rejected() {
        let e = err_of("[blade]\nelements = \"many\"\n");
        assert!(e.contains("elements"), "{e}");
        let e = err_of("[maneuver]\nkind = \"wobble\"\n");
        assert!(e.contains("wobble") || e.contains("kind"), "{e}");
    }

    #[test]
    fn extra_stations_are_checked_for_the_frame_law() {
        let frame = "[controller]\nkind = \"frame-lqg\"\n[sensing]\n";
        for (rungs, why) in [
            ("[6]", "is sensing.station_rung"),
            ("[21]", "is off the blade"),
            ("[12, 12]", "is given twice"),
        ] {
            let e = err_of(&format!("{frame}extra_station_rungs = {rungs}\n"));
            assert!(
                e.contains("sensing.extra_station_rungs") && e.contains(why),
                "{e}"
            );
        }
        // The other designs do not read them: a station_rung equal to the default extra is fine.
        assert!(Scenario::from_toml_str("[sensing]\nstation_rung = 12\n")
            .and_then(|s| s.validate().map(|_| s).map_err(Into::into))
            .is_ok());
    }

    #[test]
    fn station_must_be_on_the_blade() {
        let e = err_of("[sensing]\nstation_rung = 21\n");
        assert!(
            e.contains("sensing.station_rung") && e.contains("2 to 20"),
            "{e}"
        );
        let e = err_of("[sensing]\nstation_rung = 1\n");
        assert!(e.contains("sensing.station_rung"), "{e}");
    }

    /// Closed-form rung arithmetic: with N = 190 the 52.63 m station is exactly rung 51; with N = 51
    /// (the thesis's photogrammetry model) 5/19 of the span is 13.42 elements out, nearest rung 14.
    #[test]
    fn set_elements_keeps_station_span() {
        let mut s = Scenario::default();
        s.set_elements(190).expect("valid");
        assert_eq!(s.sensing.station_rung, 51);
        assert!((s.station_m() - 52.63).abs() < 0.01);
        s.set_elements(51).expect("valid");
        assert_eq!(s.sensing.station_rung, 14);
        let e = s.set_elements(1).expect_err("too few");
        assert!(e.to_string().contains("blade.elements"));
    }

    #[test]
    fn missing_file_is_an_io_error() {
        let e = Scenario::load(Path::new("/nonexistent/heliotwist.toml")).expect_err("no file");
        assert!(matches!(e, ScenarioError::Io { .. }));
        assert!(e.to_string().contains("/nonexistent/heliotwist.toml"));
    }
}

/// The camera's attitude on its mount as a calibration finds it: what `[camera]` holds of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MountFragment {
    /// Roll, yaw and tilt (deg).
    pub angles_deg: [f64; 3],
    /// Their sigmas (deg).
    pub sigmas_deg: [f64; 3],
    /// What is left of the principal point's uncertainty (px).
    pub principal_point_sigma_px: f64,
}

impl MountFragment {
    /// A `[camera]` fragment for `--config`, after the comment lines `comment` (each starting
    /// with `#`, ending with a newline): the one place a calibration's result is written.
    pub fn to_toml(&self, comment: &str) -> String {
        let [roll, yaw, tilt] = self.angles_deg;
        let [roll_sigma, yaw_sigma, tilt_sigma] = self.sigmas_deg;
        format!(
            "{comment}[camera]\nroll_deg = {roll:.7}\nyaw_deg = {yaw:.7}\ntilt_deg = {tilt:.7}\n\
             roll_sigma_deg = {roll_sigma:.3e}\nyaw_sigma_deg = {yaw_sigma:.3e}\ntilt_sigma_deg = {tilt_sigma:.3e}\n\
             principal_point_sigma_px = {:?}\n",
            self.principal_point_sigma_px
        )
    }
}
