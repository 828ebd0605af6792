//! The scenario file's sections: one struct per `[table]`, units in the key names, thesis defaults.

use serde::{Deserialize, Serialize};

use super::optics::FocusDistance;

use crate::actuator::StictionKind;
use crate::blade::{BladeParams, THESIS_SPIN_RATE_RPM};
use crate::control::designs::{ControllerKind, DesignTables};
use crate::control::{CompensationKind, ManeuverKind};
use crate::measure::TwistEstimator;
use crate::render::Scene;
use crate::sensing::faults::Faults;

/// Standard gravity (m/s^2), `[blade] gravity_m_s2`'s default.
pub const STANDARD_GRAVITY_M_S2: f64 = 9.806_65;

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
    /// The film's Young's modulus (GPa): not in the ladder's dynamics (its twist stiffness is the
    /// tension's), only in the membrane's slack check.
    pub modulus_gpa: f64,
    /// What tensions the membrane: `centrifugal` (the spin, in flight; the default) or `gravity` (a
    /// blade hanging from its root in the lab: the tension at a point is the weight below it; no
    /// spin, so `spin_rate_rpm = 0`). Only `modes` and the identification take a hanging blade yet.
    pub tension: TensionKind,
    /// Gravitational acceleration (m/s^2) under `tension = "gravity"`.
    pub gravity_m_s2: f64,
    /// Point masses on the blade (`[[blade.point_masses]]`: battens, weights): each adds its weight
    /// (or centrifugal force) to the tension inboard of it and twist inertia where it sits.
    pub point_masses: Vec<PointMassSection>,
}

/// `[blade] tension`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TensionKind {
    /// The spin's centrifugal tension.
    #[default]
    Centrifugal,
    /// Gravity on a blade hanging from its root.
    Gravity,
}

/// `[[blade.point_masses]]`: one batten or weight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointMassSection {
    /// Span from the root (m), 0 < span <= blade.span_m.
    pub span_m: f64,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Radius of gyration about the span axis (m): `chord / sqrt(12)` for a batten, the distance
    /// from the axis for a pair of weights on the edges, 0 on the axis.
    pub gyration_radius_m: f64,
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
    /// Stribeck map: below this root rate the root can stick (rad/s).
    pub stick_velocity_rad_s: f64,
    /// The drive's current limit (A).
    pub max_current_a: f64,
    /// The supply voltage (V) the terminal voltage stays within.
    pub supply_voltage_v: f64,
}

/// `[controller]`: which root controller, the inner loop's friction compensation (every motor
/// design's), and every design's own table `[controller.<kind>]` ([`DesignTables`]).
///
/// Unknown keys at this level are refused before parsing ([`super::keys`]), since a flattened
/// table cannot deny them itself; each design's table denies its own.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ControllerSection {
    /// Which root controller (`smith-thesis`, `macneal-passive`, `guerrant-pd-ff`, `blomquist-dual`,
    /// `wave-absorbing`, `lqg`, `frame-lqg`); its keys are in its own table.
    pub kind: ControllerKind,
    /// Friction compensation in the inner loop: `none`, `integral`, `observer` or `dither`.
    pub friction_compensation: CompensationKind,
    /// `integral`: gain on the integral of the root error (A per rad s).
    pub integral_gain_a_per_rad_s: f64,
    /// `observer`: correction gain on the root error (1/s); 0 runs the friction model open loop.
    pub observer_correction_gain_per_s: f64,
    /// `observer`: its friction model is the actuator's times this (1 exact; 0.8 under-estimates).
    pub observer_model_scale: f64,
    /// `dither`: amplitude of the dither current (A).
    pub dither_amplitude_a: f64,
    /// `dither`: its frequency (Hz).
    pub dither_frequency_hz: f64,
    /// Every design's own table.
    #[serde(flatten)]
    pub designs: DesignTables,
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
    /// Collective only: time of the ramp to the held pitch, in revolutions (also the ramp of
    /// `collective_deg`).
    pub ramp_revs: f64,
    /// A held collective pitch under the maneuver (deg), ramped in over `ramp_revs`; 0: none.
    pub collective_deg: f64,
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
    /// Further stations a frame law (`frame-lqg`) reads in each frame, 1-based rungs (2 to N + 1,
    /// not `station_rung`, at most 8; checked for frame-lqg only); the other designs read
    /// `station_rung` alone. The default, rung 12, is where the thesis's blade has no node of its
    /// low modes that rung 6 misses (docs/validation.md). Each is
    /// rendered and measured in its own window of the frame by the image sensor.
    pub extra_station_rungs: Vec<usize>,
    /// A constant bias on every measurement (deg), whatever the sensor: a camera mount slightly
    /// off. The report gives the root's static offset it causes (`root_offset_per_bias`).
    pub bias_deg: f64,
    /// How `measure` (and `resolution --measured`, the Python module's `measure`) estimates the
    /// twist from a frame: `edge-fit` (the model's edge curves through sub-pixel edge points), or
    /// `intensity-fit` (then the pixels' intensities fitted by the blade rendered with the
    /// `[render]` appearance: at the Cramer-Rao bound, about 6 ms more a frame;
    /// `measure::intensity`). The closed loop's image sensor uses the edge fit.
    pub twist_estimator: TwistEstimator,
    /// How the image sensor's mount is known before the run: `none` (the measurement takes
    /// `[camera]` as it is) or `settled-frame` (one frame of the blade at rest, before the
    /// maneuver, through the true camera `[plant.camera]`, calibrated by `calibrate`'s method from
    /// `[camera]`; the measurement then takes the fitted roll, yaw and tilt). The report says
    /// which and what the calibration found.
    pub mount_calibration: MountCalibration,
}

/// `[sensing] mount_calibration`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MountCalibration {
    /// The measurement takes `[camera]` as it is.
    #[default]
    None,
    /// A settled frame before the maneuver, calibrated.
    SettledFrame,
}

/// `[faults]`: the camera pipeline's faults between the sensor and the loop, for every sensor
/// (`sensing::faults`). All off by default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FaultsSection {
    /// Share of frames lost (0 to 1), whatever the sensor (the image sensor's `--drop-frames`
    /// loses frames of its own besides).
    pub loss_probability: f64,
    /// Mean length of a run of lost frames (frames): 0 for independent losses, else at least
    /// 1 / (1 - loss_probability).
    pub loss_burst_frames: f64,
    /// A camera outage: no frame from this time of the maneuver (s)...
    pub outage_start_s: f64,
    /// ...for this long (s); 0 for none. The free decay has no outage.
    pub outage_length_s: f64,
    /// Share of the frames that arrive whose measurement is valid but off (a glint, a star).
    pub wrong_frame_probability: f64,
    /// How far off such a frame is (deg), with a random sign.
    pub wrong_frame_error_deg: f64,
    /// Each frame's exposure is this far from its timestamp (s, 1 sigma, Gaussian), unknown to
    /// the loop; 0 for none.
    pub timestamp_jitter_s: f64,
    /// Seed of the faults' random stream (the free decay's is the next).
    pub seed: u64,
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
    /// Roll of the camera about its optical axis on the mount (deg), -10 to 10; 0 when aligned
    /// (`heliotwist calibrate` estimates it from frames).
    pub roll_deg: f64,
    /// Yaw of the camera about its own vertical axis on the mount (deg), -10 to 10; 0 when
    /// aligned. The image moves sideways by about fx * yaw (a 0.005 deg yaw is one pixel of the
    /// 35 mm lens, and reads like a twist growing from the root: `heliotwist calibrate` estimates
    /// it from a frame of a blade in a known state). A principal point off by d px is the same as
    /// a yaw of atan(d / fx) to first order.
    #[serde(default)]
    pub yaw_deg: f64,
    /// What is known of the roll (deg, one standard deviation): the measurement's model share
    /// (`systematic_sigma_deg`) counts it. `heliotwist calibrate` writes its own.
    #[serde(default = "uncalibrated_mount_sigma_deg")]
    pub roll_sigma_deg: f64,
    /// What is known of the yaw (deg, one standard deviation).
    #[serde(default = "uncalibrated_mount_sigma_deg")]
    pub yaw_sigma_deg: f64,
    /// What is known of the tilt (deg, one standard deviation).
    #[serde(default = "uncalibrated_mount_sigma_deg")]
    pub tilt_sigma_deg: f64,
    /// What is known of the lens's principal point (px, one standard deviation, each axis); after
    /// a mount calibration 0 (the fitted yaw and tilt absorb it).
    #[serde(default = "uncalibrated_principal_point_sigma_px")]
    pub principal_point_sigma_px: f64,
    /// The lens's f-number (the 35 mm NanoCam lens is f/1.9, the 70 mm f/2.2); left out, the
    /// camera file's `f_number`. Used only with `focus_distance_m`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f_number: Option<f64>,
    /// Where the lens is focused (m along the optical axis, or "infinity"): each part of the blade
    /// is then blurred by its own range (`render::defocus`). Left out, the camera is a pinhole
    /// with `[render] psf_sigma_px` everywhere (the thesis's assumption and today's frames).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub focus_distance_m: Option<FocusDistance>,
    /// The wavelength of the diffraction core (nm): 550, the middle of the band the film reflects
    /// and the sensor sees.
    #[serde(default = "default_wavelength_nm")]
    pub wavelength_nm: f64,
}

/// The diffraction core's wavelength (nm).
pub fn default_wavelength_nm() -> f64 {
    550.0
}

/// An uncalibrated mount's angles: aligned to 0.01 deg (36 arcsec), one standard deviation.
pub fn uncalibrated_mount_sigma_deg() -> f64 {
    0.01
}

/// A lens calibrated as people calibrate lenses: its principal point to 1 px.
pub fn uncalibrated_principal_point_sigma_px() -> f64 {
    1.0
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
    /// Edge scallop: how far each edge sags inward midway between rungs (m), 0 to c/4; 0 for
    /// straight edges. The measurement models it too (it is the blade's known outline).
    pub edge_scallop_m: f64,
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
    /// The colour filter over the pixels: `mono`, or `rggb` (the NanoCam C1U's Bayer mosaic,
    /// with the responses below; `measure` balances or demosaics it).
    pub color_filter: ColorFilterKind,
    /// `rggb`: the red pixels' response relative to a monochrome pixel's (0 to 1].
    pub red_response: f64,
    /// `rggb`: the green pixels' response.
    pub green_response: f64,
    /// `rggb`: the blue pixels' response.
    pub blue_response: f64,
    /// The pixels' response non-uniformity (PRNU), RMS (%), 0 to 20; 0: uniform. A flat frame
    /// (`render --flat-dn`) records it and `measure --flat` takes it out.
    pub prnu_percent: f64,
    /// Expected number of hot pixels in the frame, 0 to 100000 (a dark frame records them,
    /// `measure --dark` takes them out).
    pub hot_pixels: f64,
    /// A hot pixel's typical dark signal at this exposure (DN); each is 0.5 to 1.5 times it.
    pub hot_pixel_dn: f64,
    /// The seed of the sensor's fixed pattern (the same in every frame of one sensor).
    pub sensor_seed: u64,
}

/// `[render] color_filter`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ColorFilterKind {
    /// A monochrome sensor.
    #[default]
    Mono,
    /// An RGGB Bayer mosaic.
    Rggb,
}

impl Default for RenderSection {
    /// From [`Scene::thesis`] (the one place the default scene is written).
    fn default() -> Self {
        let s = Scene::thesis(1023);
        Self {
            exposure_ms: s.exposure_ms,
            membrane_dn_per_ms: s.membrane_dn_per_ms,
            tape_dn_per_ms: s.tape_dn_per_ms,
            edge_tape_width_m: s.edge_tape_width_m,
            batten_width_m: s.batten_width_m,
            edge_scallop_m: s.edge_scallop_m,
            stars: s.stars,
            star_dn: s.star_dn,
            psf_sigma_px: s.psf_sigma_px,
            gain_e_per_dn: s.sensor.gain_e_per_dn,
            read_noise_dn: s.sensor.read_noise_dn,
            dark_offset_dn: s.sensor.dark_offset_dn,
            color_filter: ColorFilterKind::Mono,
            red_response: 0.40,
            green_response: 0.50,
            blue_response: 0.35,
            prnu_percent: s.fixed_pattern.prnu_rms * 100.0,
            hot_pixels: s.fixed_pattern.hot_pixels,
            hot_pixel_dn: s.fixed_pattern.hot_pixel_dn,
            sensor_seed: s.fixed_pattern.seed,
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
    /// The coned shape the camera sees: `membrane` (Eq. 4.1, the membrane's own tension) or
    /// `tip-mass` (the tip mass's tension too, `Coning::tip_tension_n_per_m`: a level tip). The
    /// measurement models the same shape.
    pub coning: ConingShape,
}

/// Which tension holds the coned blade up (`[geometry] coning`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ConingShape {
    /// Eq. 4.1: the membrane's own centrifugal tension.
    #[default]
    Membrane,
    /// The membrane's and the tip mass's (`[blade] tip_mass_kg`).
    TipMass,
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
    /// Initial tip twist of the free-decay run (deg).
    pub free_decay_tip_amplitude_deg: f64,
    /// The free decay's initial state: `first-mode` (the linear loop's first eigenvector: one mode,
    /// an envelope fit suffices) or `tip-twist` (the blade released from a static twist by a tip
    /// torque, root at rest: every mode, identified by ERA).
    pub free_decay_start: FreeDecayStart,
}

/// How the free decay starts (`[simulation] free_decay_start`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FreeDecayStart {
    /// In the linear loop's first mode.
    #[default]
    FirstMode,
    /// Released from a static tip-torque twist.
    TipTwist,
}

impl Default for BladeSection {
    /// Table 2.1, from [`BladeParams::thesis`] (the one place the thesis's blade is written).
    fn default() -> Self {
        let b = BladeParams::thesis();
        Self {
            elements: b.elements,
            spin_rate_rpm: THESIS_SPIN_RATE_RPM,
            span_m: b.span_m,
            chord_m: b.chord_m,
            tip_mass_kg: b.tip_mass_kg,
            thickness_m: b.thickness_m,
            density_kg_m3: b.density_kg_m3,
            damping_n_m2_s_per_rad: b.damping_n_m2_s_per_rad,
            modulus_gpa: crate::sim::effects::MYLAR_MODULUS_GPA,
            tension: TensionKind::Centrifugal,
            gravity_m_s2: STANDARD_GRAVITY_M_S2,
            point_masses: Vec::new(),
        }
    }
}

impl Default for ActuatorSection {
    fn default() -> Self {
        Self {
            terminal_resistance_ohm: 13.7,
            torque_constant_nm_per_a: 0.05,
            gear_ratio: 531.0,
            rotor_inertia_kg_m2: 1.6e-5,
            viscous_friction_motor_nm_s_per_rad: 7.85e-4,
            kinetic_friction_limit_root_nm: 0.9,
            stiction: StictionKind::Off,
            static_friction_root_nm: 1.2,
            stribeck_velocity_rad_s: 1e-3,
            bristle_stiffness_nm_per_rad: 1e3,
            bristle_damping_nm_s_per_rad: 30.0,
            stick_velocity_rad_s: 1e-6,
            max_current_a: 1.0,
            supply_voltage_v: 24.0,
        }
    }
}

impl Default for ControllerSection {
    fn default() -> Self {
        Self {
            kind: ControllerKind::SmithThesis,
            friction_compensation: CompensationKind::None,
            integral_gain_a_per_rad_s: 5.0,
            observer_correction_gain_per_s: 0.1,
            observer_model_scale: 1.0,
            dither_amplitude_a: 0.08,
            dither_frequency_hz: 1.0,
            designs: DesignTables::default(),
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
            collective_deg: 0.0,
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
            extra_station_rungs: vec![12],
            bias_deg: 0.0,
            twist_estimator: TwistEstimator::EdgeFit,
            mount_calibration: MountCalibration::None,
        }
    }
}

impl Default for FaultsSection {
    /// No faults, as [`Faults::default`] (the one place they are written); a wrong frame, when
    /// asked for, 0.5 deg off.
    fn default() -> Self {
        let f = Faults::default();
        Self {
            loss_probability: f.loss_probability,
            loss_burst_frames: f.loss_burst_frames,
            outage_start_s: f.outage_start_s,
            outage_length_s: f.outage_length_s,
            wrong_frame_probability: f.wrong_frame_probability,
            wrong_frame_error_deg: 0.5,
            timestamp_jitter_s: 0.0,
            seed: f.seed,
        }
    }
}

impl Default for CameraSection {
    fn default() -> Self {
        Self {
            model: "camera-models/nanocam-c1u.toml".to_string(),
            offset_m: 0.2,
            tilt_deg: -2.35,
            roll_deg: 0.0,
            yaw_deg: 0.0,
            roll_sigma_deg: uncalibrated_mount_sigma_deg(),
            yaw_sigma_deg: uncalibrated_mount_sigma_deg(),
            tilt_sigma_deg: uncalibrated_mount_sigma_deg(),
            principal_point_sigma_px: uncalibrated_principal_point_sigma_px(),
            f_number: None,
            focus_distance_m: None,
            wavelength_nm: default_wavelength_nm(),
        }
    }
}

impl Default for GeometrySection {
    fn default() -> Self {
        Self {
            elements: 51,
            solar_pressure_pa: crate::geometry::THESIS_SOLAR_PRESSURE_PA,
            coning: ConingShape::Membrane,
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
            free_decay_start: FreeDecayStart::FirstMode,
        }
    }
}
