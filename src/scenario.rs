//! The TOML scenario: every physical parameter with its unit, defaults from the thesis, validation.
//!
//! A scenario file has the sections `[blade]` (Table 2.1), `[actuator]` (Table 3.1), `[controller]`,
//! `[maneuver]`, `[sensing]`, `[camera]` (Table 4.1, Eqs. 4.3-4.4), `[geometry]` (Eqs. 4.1-4.2) and
//! `[simulation]`. Units are in the key names
//! (`span_m`, `spin_rate_rpm`, `damping_n_m2_s_per_rad`). The documented default file is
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

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::blade::{rpm_to_rad_s, BladeParams};
use crate::camera::mount::CameraMount;
use crate::camera::{CameraModel, MountedCamera};
use crate::geometry::Coning;

/// The documented default scenario file, compiled in.
pub const DEFAULT_SCENARIO_TOML: &str = include_str!("../scenarios/default.toml");

/// Default lag compensator zero (rad/s); see docs/validation.md for how it was chosen.
pub const LAG_ZERO_DEFAULT: f64 = 0.2;
/// Default lag compensator pole (rad/s).
pub const LAG_POLE_DEFAULT: f64 = 0.001;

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
    /// Simulation settings.
    pub simulation: SimulationSection,
    /// Directory that relative paths in the scenario are resolved against (the scenario file's
    /// directory; the working directory for the built-in default). Not part of the file.
    #[serde(skip)]
    pub base_dir: PathBuf,
}

/// `[blade]`: thesis Table 2.1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BladeSection {
    /// Membrane elements N (rungs = N + 1), 2 to 5000.
    pub elements: usize,
    /// Spin rate Omega (rpm).
    pub spin_rate_rpm: f64,
    /// Span R (m).
    pub span_m: f64,
    /// Chord c (m).
    pub chord_m: f64,
    /// Tip mass (kg), zero allowed.
    pub tip_mass_kg: f64,
    /// Membrane thickness (m).
    pub thickness_m: f64,
    /// Membrane density (kg/m^3).
    pub density_kg_m3: f64,
    /// Material damping d (N m^2 s/rad), zero allowed.
    pub damping_n_m2_s_per_rad: f64,
}

/// `[actuator]`: the MAXON EC32 and its 531:1 gear head (Table 3.1). The unit choices for the two
/// values the thesis prints unphysically are explained in docs/validation.md.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuatorSection {
    /// Terminal resistance R_m (ohm).
    pub terminal_resistance_ohm: f64,
    /// Torque constant k_tau (N m/A), motor side.
    pub torque_constant_nm_per_a: f64,
    /// Gear ratio N (motor turns per root turn).
    pub gear_ratio: f64,
    /// No-load current I_0 (A).
    pub no_load_current_a: f64,
    /// Rotor (armature) inertia J_a (kg m^2), motor side.
    pub rotor_inertia_kg_m2: f64,
    /// Viscous friction B_m (N m s/rad), motor side; the root sees N^2 B_m.
    pub viscous_friction_motor_nm_s_per_rad: f64,
    /// Kinetic (Coulomb) friction limit at the root (N m).
    pub kinetic_friction_limit_root_nm: f64,
    /// Static friction: `off` (the thesis's saturated viscous model) or `lugre`.
    pub stiction: StictionKind,
    /// LuGre: breakaway (static) friction at the root (N m), above the kinetic limit.
    pub static_friction_root_nm: f64,
    /// LuGre: Stribeck velocity at the root (rad/s).
    pub stribeck_velocity_rad_s: f64,
    /// LuGre: bristle stiffness sigma_0 at the root (N m/rad).
    pub bristle_stiffness_nm_per_rad: f64,
    /// LuGre: bristle damping sigma_1 at the root (N m s/rad).
    pub bristle_damping_nm_s_per_rad: f64,
}

/// Static-friction model of the root actuator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StictionKind {
    /// No stiction: viscous friction saturating at the kinetic limit (thesis Fig. 3.9).
    Off,
    /// The LuGre bristle model with a Stribeck curve (the thesis's future work).
    Lugre,
}

/// `[controller]`: gains of the inner position loop and the outer differential-twist loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerSection {
    /// Inner-loop gain: motor current per radian of root tracking error (A/rad).
    pub inner_gain_a_per_rad: f64,
    /// Outer-loop gain on the differential twist (dimensionless); zero switches the outer loop off.
    pub outer_gain: f64,
    /// Lag compensator zero (rad/s): C(s) = (s / zero + 1) / (s / pole + 1), pole < zero.
    pub lag_zero_rad_s: f64,
    /// Lag compensator pole (rad/s).
    pub lag_pole_rad_s: f64,
}

/// The three reference maneuvers of the thesis (Section 3.2, after MacNeal).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ManeuverKind {
    /// A sine at half the spin rate (the thesis's default).
    #[serde(rename = "half-p")]
    HalfP,
    /// A ramp to a held pitch.
    #[serde(rename = "collective")]
    Collective,
    /// A sine at the spin rate.
    #[serde(rename = "cyclic")]
    Cyclic,
}

/// `[maneuver]`: the reference pitch theta_ref(t).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ManeuverSection {
    /// Which maneuver.
    pub kind: ManeuverKind,
    /// Amplitude (deg); any finite value, sign gives direction.
    pub amplitude_deg: f64,
    /// Frequency of the sine maneuvers in cycles per revolution (half-p 0.5, cyclic 1).
    pub frequency_per_rev: f64,
    /// Phase of the sine maneuvers (deg).
    pub phase_deg: f64,
    /// Collective only: time of the ramp to the held pitch, in revolutions.
    pub ramp_revs: f64,
}

/// `[sensing]`: where and how the differential twist is sensed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensingSection {
    /// 1-based rung index of the sensing station (rung 1 is the root), 2 to N + 1.
    pub station_rung: usize,
    /// Quantiser step of the `quantized` sensor (deg); 0.71 deg is the thesis's one-pixel figure.
    pub quantizer_step_deg: f64,
    /// Sample rate of the outer-loop sensor (Hz); 0 samples at every integration step.
    pub sample_rate_hz: f64,
    /// Transport delay of the measurement (s).
    pub delay_s: f64,
    /// Frame rate of the image sensor (Hz): each frame is rendered and measured.
    pub camera_rate_hz: f64,
}

/// `[camera]`: the camera model file and its mount at the root (Eqs. 4.3-4.4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSection {
    /// Path of the camera model TOML, relative to the scenario file.
    pub model: String,
    /// Height of the camera above the blade plane at the root (m), D_N of Eq. 4.3.
    pub offset_m: f64,
    /// Tilt of the optical axis from the span direction toward the blade (deg), -45 to 45.
    pub tilt_deg: f64,
}

/// `[render]`: the radiometric scene and the sensor model of synthetic frames.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderSection {
    /// Exposure (ms).
    pub exposure_ms: f64,
    /// Membrane signal per ms of exposure (DN/ms): a diffuse fraction of the aluminised film.
    pub membrane_dn_per_ms: f64,
    /// Edge tape and batten signal per ms (DN/ms).
    pub tape_dn_per_ms: f64,
    /// Reflective tape along each edge, width along the chord (m); 0 for none.
    pub edge_tape_width_m: f64,
    /// Batten of tape across the chord at the sensing station, width along the span (m); 0 for none.
    pub batten_width_m: f64,
    /// Stars in the frame.
    pub stars: usize,
    /// Peak signal of a star (DN).
    pub star_dn: f64,
    /// Gaussian PSF sigma (px).
    pub psf_sigma_px: f64,
    /// Conversion gain (e-/DN); shot-noise variance is signal / gain.
    pub gain_e_per_dn: f64,
    /// Read noise (DN rms).
    pub read_noise_dn: f64,
    /// Dark offset (DN).
    pub dark_offset_dn: f64,
}

impl Default for RenderSection {
    fn default() -> Self {
        Self {
            exposure_ms: 10.0,
            membrane_dn_per_ms: 58.0,
            tape_dn_per_ms: 88.0,
            edge_tape_width_m: 0.0,
            batten_width_m: 0.05,
            stars: 0,
            star_dn: 400.0,
            psf_sigma_px: 0.5,
            gain_e_per_dn: 10.0,
            read_noise_dn: 2.0,
            dark_offset_dn: 20.0,
        }
    }
}

/// `[geometry]`: the deformed 3D blade (Eqs. 4.1-4.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GeometrySection {
    /// Number of geometry elements (rungs - 1), 1 to 5000.
    pub elements: usize,
    /// Normal solar pressure p_n (Pa) of Eq. 4.1, zero for a flat blade.
    pub solar_pressure_pa: f64,
}

/// `[simulation]`: run length and step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationSection {
    /// Simulated time (s).
    pub duration_s: f64,
    /// Fixed integration step (s).
    pub step_s: f64,
    /// Length of the free-decay run that measures the first mode's damping (s).
    pub free_decay_duration_s: f64,
    /// Initial tip twist of the free-decay run, in the closed loop's first mode (deg).
    pub free_decay_tip_amplitude_deg: f64,
}

impl Default for BladeSection {
    fn default() -> Self {
        Self {
            elements: 19,
            spin_rate_rpm: 1.0 / 3.0,
            span_m: 200.0,
            chord_m: 0.75,
            tip_mass_kg: 0.1,
            thickness_m: 2.5e-6,
            density_kg_m3: 1500.0,
            damping_n_m2_s_per_rad: 2.0e-6,
        }
    }
}

impl Default for ActuatorSection {
    fn default() -> Self {
        Self {
            terminal_resistance_ohm: 13.7,
            torque_constant_nm_per_a: 0.05,
            gear_ratio: 531.0,
            no_load_current_a: 0.0369,
            rotor_inertia_kg_m2: 1.6e-5,
            viscous_friction_motor_nm_s_per_rad: 7.85e-4,
            kinetic_friction_limit_root_nm: 0.9,
            stiction: StictionKind::Off,
            static_friction_root_nm: 1.2,
            stribeck_velocity_rad_s: 1e-3,
            bristle_stiffness_nm_per_rad: 1e3,
            bristle_damping_nm_s_per_rad: 30.0,
        }
    }
}

impl Default for ControllerSection {
    fn default() -> Self {
        Self {
            inner_gain_a_per_rad: 1.0,
            outer_gain: 0.4,
            lag_zero_rad_s: LAG_ZERO_DEFAULT,
            lag_pole_rad_s: LAG_POLE_DEFAULT,
        }
    }
}

impl Default for ManeuverSection {
    fn default() -> Self {
        Self {
            kind: ManeuverKind::HalfP,
            amplitude_deg: 15.0,
            frequency_per_rev: 0.5,
            phase_deg: 0.0,
            ramp_revs: 0.5,
        }
    }
}

impl Default for SensingSection {
    fn default() -> Self {
        Self {
            station_rung: 6,
            quantizer_step_deg: 0.71,
            sample_rate_hz: 0.0,
            delay_s: 0.0,
            camera_rate_hz: 1.0,
        }
    }
}

impl Default for CameraSection {
    fn default() -> Self {
        Self {
            model: "camera-models/nanocam-c1u.toml".to_string(),
            offset_m: 0.2,
            tilt_deg: -2.35,
        }
    }
}

impl Default for GeometrySection {
    fn default() -> Self {
        Self {
            elements: 51,
            solar_pressure_pa: crate::geometry::THESIS_SOLAR_PRESSURE_PA,
        }
    }
}

impl Default for SimulationSection {
    fn default() -> Self {
        Self {
            duration_s: 6000.0,
            step_s: 0.05,
            free_decay_duration_s: 6000.0,
            free_decay_tip_amplitude_deg: 10.0,
        }
    }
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
            simulation: SimulationSection::default(),
            base_dir: PathBuf::from("."),
        }
    }
}

/// Why a scenario cannot be used. The CLI maps every variant to exit status 2.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// A file could not be read.
    #[error("cannot read {what} {path}: {error}")]
    Io {
        /// What kind of file ("scenario file", "camera model").
        what: &'static str,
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
    #[error("invalid value for {key}: {value} (allowed: {allowed})")]
    Invalid {
        /// The dotted key, e.g. `blade.chord_m`.
        key: String,
        /// The value found, as written.
        value: String,
        /// What would have been accepted.
        allowed: String,
    },
}

impl ScenarioError {
    /// Build an [`ScenarioError::Invalid`].
    pub fn invalid(key: &str, value: impl std::fmt::Display, allowed: &str) -> Self {
        Self::Invalid {
            key: key.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }
}

/// Check a value that must be finite and strictly positive.
pub fn check_positive(key: &str, value: f64) -> Result<(), ScenarioError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::invalid(key, value, "a finite number > 0"))
    }
}

/// Check a value that must be finite and zero or positive.
pub fn check_non_negative(key: &str, value: f64) -> Result<(), ScenarioError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::invalid(key, value, "a finite number >= 0"))
    }
}

/// Check a value that must be finite (any sign).
pub fn check_finite(key: &str, value: f64) -> Result<(), ScenarioError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ScenarioError::invalid(key, value, "a finite number"))
    }
}

impl Scenario {
    /// Parse and validate a scenario from TOML text. Missing keys keep their defaults.
    pub fn from_toml_str(text: &str) -> Result<Self, ScenarioError> {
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
            what: "scenario file",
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

    /// Check every value; the first problem found is returned.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let b = &self.blade;
        let (lo, hi) = ELEMENTS_RANGE;
        if b.elements < lo || b.elements > hi {
            return Err(ScenarioError::invalid(
                "blade.elements",
                b.elements,
                &format!("an integer from {lo} to {hi}"),
            ));
        }
        check_positive("blade.spin_rate_rpm", b.spin_rate_rpm)?;
        check_positive("blade.span_m", b.span_m)?;
        check_positive("blade.chord_m", b.chord_m)?;
        check_non_negative("blade.tip_mass_kg", b.tip_mass_kg)?;
        check_positive("blade.thickness_m", b.thickness_m)?;
        check_positive("blade.density_kg_m3", b.density_kg_m3)?;
        check_non_negative("blade.damping_n_m2_s_per_rad", b.damping_n_m2_s_per_rad)?;

        let a = &self.actuator;
        check_positive(
            "actuator.terminal_resistance_ohm",
            a.terminal_resistance_ohm,
        )?;
        check_positive(
            "actuator.torque_constant_nm_per_a",
            a.torque_constant_nm_per_a,
        )?;
        check_positive("actuator.gear_ratio", a.gear_ratio)?;
        check_non_negative("actuator.no_load_current_a", a.no_load_current_a)?;
        check_positive("actuator.rotor_inertia_kg_m2", a.rotor_inertia_kg_m2)?;
        check_non_negative(
            "actuator.viscous_friction_motor_nm_s_per_rad",
            a.viscous_friction_motor_nm_s_per_rad,
        )?;
        check_positive(
            "actuator.kinetic_friction_limit_root_nm",
            a.kinetic_friction_limit_root_nm,
        )?;
        if a.stiction == StictionKind::Lugre {
            if !(a.static_friction_root_nm.is_finite()
                && a.static_friction_root_nm >= a.kinetic_friction_limit_root_nm)
            {
                return Err(ScenarioError::invalid(
                    "actuator.static_friction_root_nm",
                    a.static_friction_root_nm,
                    "a finite value >= actuator.kinetic_friction_limit_root_nm",
                ));
            }
            check_positive(
                "actuator.stribeck_velocity_rad_s",
                a.stribeck_velocity_rad_s,
            )?;
            check_positive(
                "actuator.bristle_stiffness_nm_per_rad",
                a.bristle_stiffness_nm_per_rad,
            )?;
            check_non_negative(
                "actuator.bristle_damping_nm_s_per_rad",
                a.bristle_damping_nm_s_per_rad,
            )?;
        }

        let c = &self.controller;
        check_positive("controller.inner_gain_a_per_rad", c.inner_gain_a_per_rad)?;
        check_non_negative("controller.outer_gain", c.outer_gain)?;
        check_positive("controller.lag_zero_rad_s", c.lag_zero_rad_s)?;
        check_positive("controller.lag_pole_rad_s", c.lag_pole_rad_s)?;
        if c.lag_pole_rad_s >= c.lag_zero_rad_s {
            return Err(ScenarioError::invalid(
                "controller.lag_pole_rad_s",
                c.lag_pole_rad_s,
                &format!(
                    "a pole below controller.lag_zero_rad_s = {} (a lag compensator)",
                    c.lag_zero_rad_s
                ),
            ));
        }

        let m = &self.maneuver;
        check_finite("maneuver.amplitude_deg", m.amplitude_deg)?;
        if m.amplitude_deg.abs() > 90.0 {
            return Err(ScenarioError::invalid(
                "maneuver.amplitude_deg",
                m.amplitude_deg,
                "a pitch amplitude from -90 to 90 deg",
            ));
        }
        check_positive("maneuver.frequency_per_rev", m.frequency_per_rev)?;
        check_finite("maneuver.phase_deg", m.phase_deg)?;
        check_positive("maneuver.ramp_revs", m.ramp_revs)?;

        let rungs = b.elements + 1;
        let s = self.sensing.station_rung;
        if s < 2 || s > rungs {
            return Err(ScenarioError::invalid(
                "sensing.station_rung",
                s,
                &format!(
                    "a rung from 2 to {rungs} (rung 1 is the root; N + 1 = {rungs} is the tip)"
                ),
            ));
        }
        check_positive(
            "sensing.quantizer_step_deg",
            self.sensing.quantizer_step_deg,
        )?;
        check_non_negative("sensing.sample_rate_hz", self.sensing.sample_rate_hz)?;
        check_non_negative("sensing.delay_s", self.sensing.delay_s)?;
        check_positive("sensing.camera_rate_hz", self.sensing.camera_rate_hz)?;
        if self.camera.model.trim().is_empty() {
            return Err(ScenarioError::invalid(
                "camera.model",
                "\"\"",
                "a path to a camera model file",
            ));
        }
        check_positive("camera.offset_m", self.camera.offset_m)?;
        check_finite("camera.tilt_deg", self.camera.tilt_deg)?;
        if self.camera.tilt_deg.abs() > 45.0 {
            return Err(ScenarioError::invalid(
                "camera.tilt_deg",
                self.camera.tilt_deg,
                "-45 to 45 deg",
            ));
        }
        let g = &self.geometry;
        if g.elements < 1 || g.elements > hi {
            return Err(ScenarioError::invalid(
                "geometry.elements",
                g.elements,
                &format!("an integer from 1 to {hi}"),
            ));
        }
        check_non_negative("geometry.solar_pressure_pa", g.solar_pressure_pa)?;

        let r = &self.render;
        check_positive("render.exposure_ms", r.exposure_ms)?;
        check_non_negative("render.membrane_dn_per_ms", r.membrane_dn_per_ms)?;
        check_non_negative("render.tape_dn_per_ms", r.tape_dn_per_ms)?;
        check_non_negative("render.edge_tape_width_m", r.edge_tape_width_m)?;
        if r.edge_tape_width_m > self.blade.chord_m / 2.0 {
            return Err(ScenarioError::invalid(
                "render.edge_tape_width_m",
                r.edge_tape_width_m,
                &format!("0 to half the chord ({} m)", self.blade.chord_m / 2.0),
            ));
        }
        check_non_negative("render.batten_width_m", r.batten_width_m)?;
        check_non_negative("render.star_dn", r.star_dn)?;
        check_non_negative("render.psf_sigma_px", r.psf_sigma_px)?;
        if r.psf_sigma_px > 10.0 {
            return Err(ScenarioError::invalid(
                "render.psf_sigma_px",
                r.psf_sigma_px,
                "0 to 10 px",
            ));
        }
        check_positive("render.gain_e_per_dn", r.gain_e_per_dn)?;
        check_non_negative("render.read_noise_dn", r.read_noise_dn)?;
        check_non_negative("render.dark_offset_dn", r.dark_offset_dn)?;

        let sim = &self.simulation;
        check_positive("simulation.duration_s", sim.duration_s)?;
        check_positive("simulation.step_s", sim.step_s)?;
        check_positive(
            "simulation.free_decay_duration_s",
            sim.free_decay_duration_s,
        )?;
        check_positive(
            "simulation.free_decay_tip_amplitude_deg",
            sim.free_decay_tip_amplitude_deg,
        )?;
        if sim.free_decay_tip_amplitude_deg > 45.0 {
            return Err(ScenarioError::invalid(
                "simulation.free_decay_tip_amplitude_deg",
                sim.free_decay_tip_amplitude_deg,
                "0 to 45 deg (the model is linearised in twist)",
            ));
        }
        if sim.step_s > sim.duration_s {
            return Err(ScenarioError::invalid(
                "simulation.step_s",
                sim.step_s,
                &format!(
                    "a step no longer than simulation.duration_s = {}",
                    sim.duration_s
                ),
            ));
        }
        Ok(())
    }

    /// The blade parameters in SI units for [`crate::blade::LadderModel`].
    pub fn blade_params(&self) -> BladeParams {
        let b = &self.blade;
        BladeParams {
            elements: b.elements,
            spin_rate_rad_s: rpm_to_rad_s(b.spin_rate_rpm),
            span_m: b.span_m,
            chord_m: b.chord_m,
            tip_mass_kg: b.tip_mass_kg,
            thickness_m: b.thickness_m,
            density_kg_m3: b.density_kg_m3,
            damping_n_m2_s_per_rad: b.damping_n_m2_s_per_rad,
        }
    }

    /// Span position of the sensing rung (m).
    pub fn station_m(&self) -> f64 {
        (self.sensing.station_rung - 1) as f64 * self.blade.span_m / self.blade.elements as f64
    }

    /// Change the element count, keeping the sensing station at the rung nearest its current span
    /// position, and re-validate (so a bad count is reported against `blade.elements`).
    pub fn set_elements(&mut self, elements: usize) -> Result<(), ScenarioError> {
        let station_fraction = (self.sensing.station_rung - 1) as f64 / self.blade.elements as f64;
        self.blade.elements = elements;
        let rung = (station_fraction * elements as f64).round() as usize + 1;
        self.sensing.station_rung = rung.clamp(2, elements.max(1) + 1);
        self.validate()
    }

    /// The camera model path: relative to the scenario file's directory if it exists there, else
    /// as given (relative to the working directory).
    pub fn camera_model_path(&self) -> PathBuf {
        let beside = self.base_dir.join(&self.camera.model);
        if beside.exists() {
            beside
        } else {
            PathBuf::from(&self.camera.model)
        }
    }

    /// The camera model file, loaded and validated. The two shipped models are compiled in and used
    /// when `camera.model` names one of them and no such file is on disk.
    pub fn camera_model(&self) -> Result<CameraModel, ScenarioError> {
        CameraModel::load(&self.camera_model_path())
    }

    /// The camera on its root mount.
    pub fn mounted_camera(&self) -> Result<MountedCamera, ScenarioError> {
        Ok(MountedCamera {
            model: self.camera_model()?,
            mount: CameraMount {
                offset_m: self.camera.offset_m,
                tilt_rad: self.camera.tilt_deg.to_radians(),
            },
        })
    }

    /// The synthetic frames' scene for a camera of `bit_depth` bits, with or without noise.
    pub fn scene(&self, bit_depth: u32, noise: bool) -> crate::render::Scene {
        let r = &self.render;
        crate::render::Scene {
            exposure_ms: r.exposure_ms,
            membrane_dn_per_ms: r.membrane_dn_per_ms,
            tape_dn_per_ms: r.tape_dn_per_ms,
            edge_tape_width_m: r.edge_tape_width_m,
            batten_width_m: r.batten_width_m,
            stars: r.stars,
            star_dn: r.star_dn,
            psf_sigma_px: r.psf_sigma_px,
            sensor: crate::render::noise::SensorNoise {
                gain_e_per_dn: r.gain_e_per_dn,
                read_noise_dn: r.read_noise_dn,
                dark_offset_dn: r.dark_offset_dn,
                max_dn: crate::camera::max_dn_for_bits(bit_depth),
            },
            noise,
        }
    }

    /// The coning of Eq. 4.1 for this blade and solar pressure.
    pub fn coning(&self) -> Coning {
        Coning {
            solar_pressure_pa: self.geometry.solar_pressure_pa,
            thickness_m: self.blade.thickness_m,
            density_kg_m3: self.blade.density_kg_m3,
            spin_rate_rad_s: rpm_to_rad_s(self.blade.spin_rate_rpm),
            span_m: self.blade.span_m,
        }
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
