//! Every value of a scenario checked against what makes physical sense, section by section (each
//! section's own `validate`; each design's table by its own, in `control::designs`), then what
//! one section asks of another; the first problem found is returned, naming the dotted key, the
//! value and what is allowed.

use super::{
    ActuatorSection, BladeSection, CameraSection, ControllerSection, GeometrySection,
    ManeuverSection, RenderSection, Scenario, SimulationSection, TensionKind, ELEMENTS_RANGE,
};
use crate::actuator::StictionKind;
use crate::validate::{
    check_finite, check_non_negative, check_positive, check_range, InvalidValue,
};

impl Scenario {
    /// Check every value; the first problem found is returned.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        self.blade.validate()?;
        self.actuator.validate()?;
        self.controller.validate()?;
        self.maneuver.validate()?;
        self.validate_sensing()?;
        self.faults(0).validate("faults")?;
        self.camera.validate()?;
        if self.camera.focus_distance_m.is_some() && self.render.psf_sigma_px < 0.3 {
            return Err(InvalidValue::new(
                "render.psf_sigma_px",
                self.render.psf_sigma_px,
                "0.3 px or more with camera.focus_distance_m (the lens's blur is sampled at the \
                 pixel centres through this Gaussian)",
            ));
        }
        if self.camera.focus_distance_m.is_some() && self.camera.f_number.is_none() {
            if let Ok(model) = self.camera_model() {
                if model.f_number.is_none() {
                    return Err(InvalidValue::new(
                        "camera.f_number",
                        "none",
                        format!(
                            "an f-number (0.5 to 64) with camera.focus_distance_m: the camera \
                             file {} gives none",
                            self.camera.model
                        ),
                    ));
                }
            }
        }
        self.geometry.validate()?;
        self.render.validate(self.blade.chord_m)?;
        self.simulation.validate()?;
        self.plant.validate()?;
        // The chosen design exists on this plant (an LQG's Riccati equations have a solution).
        let c = &self.controller;
        c.designs.check_on(c.kind, self)
    }

    /// `[sensing]`: the stations on this blade; a frame law's rate and further stations.
    fn validate_sensing(&self) -> Result<(), InvalidValue> {
        let b = &self.blade;
        let rungs = b.elements + 1;
        let s = self.sensing.station_rung;
        if s < 2 || s > rungs {
            return Err(InvalidValue::new(
                "sensing.station_rung",
                s,
                format!(
                    "a rung from 2 to {rungs} (rung 1 is the root; N + 1 = {rungs} is the tip)"
                ),
            ));
        }
        let extra: &[usize] = if self.controller.kind.reads_frames() {
            &self.sensing.extra_station_rungs
        } else {
            &[]
        };
        for (i, &r) in extra.iter().enumerate() {
            let why = if r < 2 || r > rungs {
                "is off the blade"
            } else if r == s {
                "is sensing.station_rung"
            } else if extra[..i].contains(&r) {
                "is given twice"
            } else {
                continue;
            };
            return Err(InvalidValue::new(
                "sensing.extra_station_rungs",
                format!("{extra:?}"),
                format!(
                    "distinct rungs from 2 to {rungs}, none of them sensing.station_rung = {s} (rung {r} {why})"
                ),
            ));
        }
        if extra.len() > 8 {
            return Err(InvalidValue::new(
                "sensing.extra_station_rungs",
                format!("{extra:?}"),
                "at most 8 further stations",
            ));
        }
        check_positive(
            "sensing.quantizer_step_deg",
            self.sensing.quantizer_step_deg,
        )?;
        check_non_negative("sensing.sample_rate_hz", self.sensing.sample_rate_hz)?;
        if self.controller.kind.reads_frames()
            && self.sensing.sample_rate_hz > 0.0
            && (self.sensing.sample_rate_hz - self.sensing.camera_rate_hz).abs()
                > 1e-9 * self.sensing.camera_rate_hz
        {
            return Err(InvalidValue::new(
                "sensing.sample_rate_hz",
                self.sensing.sample_rate_hz,
                format!(
                    "0 or sensing.camera_rate_hz = {} for controller.kind = \"frame-lqg\" (the frame law is designed at the camera's frame rate)",
                    self.sensing.camera_rate_hz
                ),
            ));
        }
        check_non_negative("sensing.delay_s", self.sensing.delay_s)?;
        check_positive("sensing.camera_rate_hz", self.sensing.camera_rate_hz)?;
        Ok(())
    }
}

impl Scenario {
    /// Refuse a hanging blade where the command needs the spinning one (its maneuvers, loops and
    /// figures are per revolution; the coning is the spin's): `what` names the command.
    pub fn require_spinning(&self, what: &str) -> Result<(), InvalidValue> {
        match self.blade.tension {
            TensionKind::Centrifugal => Ok(()),
            TensionKind::Gravity => Err(InvalidValue::new(
                "blade.tension",
                "\"gravity\"",
                format!(
                    "\"centrifugal\" for {what} (a hanging blade is taken by `modes` and \
                     `identify` only so far)"
                ),
            )),
        }
    }
}

impl BladeSection {
    /// `[blade]`.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        let b = self;
        let (lo, hi) = ELEMENTS_RANGE;
        if b.elements < lo || b.elements > hi {
            return Err(InvalidValue::new(
                "blade.elements",
                b.elements,
                format!("an integer from {lo} to {hi}"),
            ));
        }
        match b.tension {
            TensionKind::Centrifugal => check_positive("blade.spin_rate_rpm", b.spin_rate_rpm)?,
            TensionKind::Gravity => {
                if b.spin_rate_rpm != 0.0 {
                    return Err(InvalidValue::new(
                        "blade.spin_rate_rpm",
                        b.spin_rate_rpm,
                        "0 with blade.tension = \"gravity\" (a hanging blade does not spin)",
                    ));
                }
                check_positive("blade.gravity_m_s2", b.gravity_m_s2)?;
            }
        }
        check_positive("blade.span_m", b.span_m)?;
        check_positive("blade.chord_m", b.chord_m)?;
        check_non_negative("blade.tip_mass_kg", b.tip_mass_kg)?;
        check_positive("blade.thickness_m", b.thickness_m)?;
        check_positive("blade.density_kg_m3", b.density_kg_m3)?;
        check_non_negative("blade.damping_n_m2_s_per_rad", b.damping_n_m2_s_per_rad)?;
        check_positive("blade.modulus_gpa", b.modulus_gpa)?;
        for (i, m) in b.point_masses.iter().enumerate() {
            let key = |k: &str| format!("blade.point_masses[{i}].{k}");
            if !(m.span_m > 0.0 && m.span_m <= b.span_m) {
                return Err(InvalidValue::new(
                    key("span_m"),
                    m.span_m,
                    format!("a span in (0, {}] m (blade.span_m)", b.span_m),
                ));
            }
            check_positive(&key("mass_kg"), m.mass_kg)?;
            check_non_negative(&key("gyration_radius_m"), m.gyration_radius_m)?;
        }

        Ok(())
    }
}

impl ActuatorSection {
    /// `[actuator]`.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        let a = self;
        check_positive(
            "actuator.terminal_resistance_ohm",
            a.terminal_resistance_ohm,
        )?;
        check_positive(
            "actuator.torque_constant_nm_per_a",
            a.torque_constant_nm_per_a,
        )?;
        check_positive("actuator.gear_ratio", a.gear_ratio)?;
        check_positive("actuator.rotor_inertia_kg_m2", a.rotor_inertia_kg_m2)?;
        check_non_negative(
            "actuator.viscous_friction_motor_nm_s_per_rad",
            a.viscous_friction_motor_nm_s_per_rad,
        )?;
        check_positive(
            "actuator.kinetic_friction_limit_root_nm",
            a.kinetic_friction_limit_root_nm,
        )?;
        if a.stiction == StictionKind::Stribeck {
            check_positive("actuator.stick_velocity_rad_s", a.stick_velocity_rad_s)?;
        }
        if a.stiction != StictionKind::Off {
            if !(a.static_friction_root_nm.is_finite()
                && a.static_friction_root_nm >= a.kinetic_friction_limit_root_nm)
            {
                return Err(InvalidValue::new(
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

        check_positive("actuator.max_current_a", a.max_current_a)?;
        check_positive("actuator.supply_voltage_v", a.supply_voltage_v)?;

        Ok(())
    }
}

impl ControllerSection {
    /// `[controller]`: the inner loop's compensation, then every design's table.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        let c = self;
        check_non_negative(
            "controller.integral_gain_a_per_rad_s",
            c.integral_gain_a_per_rad_s,
        )?;
        check_non_negative(
            "controller.observer_correction_gain_per_s",
            c.observer_correction_gain_per_s,
        )?;
        check_range(
            "controller.observer_model_scale",
            c.observer_model_scale,
            0.0,
            10.0,
            "",
        )?;
        check_non_negative("controller.dither_amplitude_a", c.dither_amplitude_a)?;
        check_positive("controller.dither_frequency_hz", c.dither_frequency_hz)?;
        if c.dither_frequency_hz > 50.0 {
            return Err(InvalidValue::new(
                "controller.dither_frequency_hz",
                c.dither_frequency_hz,
                "0 to 50 Hz (each period is resolved by 16 sub-steps)",
            ));
        }
        self.designs.validate()
    }
}

impl ManeuverSection {
    /// `[maneuver]`.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        let m = self;
        check_finite("maneuver.amplitude_deg", m.amplitude_deg)?;
        if m.amplitude_deg.abs() > 90.0 {
            return Err(InvalidValue::new(
                "maneuver.amplitude_deg",
                m.amplitude_deg,
                "a pitch amplitude from -90 to 90 deg",
            ));
        }
        check_positive("maneuver.frequency_per_rev", m.frequency_per_rev)?;
        check_finite("maneuver.phase_deg", m.phase_deg)?;
        check_positive("maneuver.ramp_revs", m.ramp_revs)?;
        check_range(
            "maneuver.collective_deg",
            m.collective_deg,
            -90.0,
            90.0,
            "deg (a held pitch under the maneuver)",
        )?;

        Ok(())
    }
}

impl CameraSection {
    /// `[camera]`.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        if self.model.trim().is_empty() {
            return Err(InvalidValue::new(
                "camera.model",
                "\"\"",
                "a path to a camera model file",
            ));
        }
        check_positive("camera.offset_m", self.offset_m)?;
        check_finite("camera.tilt_deg", self.tilt_deg)?;
        if self.tilt_deg.abs() > 45.0 {
            return Err(InvalidValue::new(
                "camera.tilt_deg",
                self.tilt_deg,
                "-45 to 45 deg",
            ));
        }
        check_range("camera.roll_deg", self.roll_deg, -10.0, 10.0, "deg")?;
        check_range("camera.yaw_deg", self.yaw_deg, -10.0, 10.0, "deg")?;
        let c = self;
        check_range("camera.roll_sigma_deg", c.roll_sigma_deg, 0.0, 10.0, "deg")?;
        check_range("camera.yaw_sigma_deg", c.yaw_sigma_deg, 0.0, 10.0, "deg")?;
        check_range("camera.tilt_sigma_deg", c.tilt_sigma_deg, 0.0, 10.0, "deg")?;
        check_range(
            "camera.principal_point_sigma_px",
            c.principal_point_sigma_px,
            0.0,
            100.0,
            "px",
        )?;
        if let Some(n) = self.f_number {
            check_range("camera.f_number", n, 0.5, 64.0, "")?;
        }
        if let Some(super::FocusDistance::Metres(m)) = self.focus_distance_m {
            if !(m.is_finite() && m >= super::MIN_FOCUS_M) {
                return Err(InvalidValue::new(
                    "camera.focus_distance_m",
                    m,
                    format!(
                        "a distance of {} m or more, or \"infinity\"",
                        super::MIN_FOCUS_M
                    ),
                ));
            }
        }
        check_range(
            "camera.wavelength_nm",
            self.wavelength_nm,
            200.0,
            2000.0,
            "nm",
        )?;
        Ok(())
    }
}

impl GeometrySection {
    /// `[geometry]`.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        let (_, hi) = ELEMENTS_RANGE;
        let g = self;
        if g.elements < 1 || g.elements > hi {
            return Err(InvalidValue::new(
                "geometry.elements",
                g.elements,
                format!("an integer from 1 to {hi}"),
            ));
        }
        check_non_negative("geometry.solar_pressure_pa", g.solar_pressure_pa)?;

        Ok(())
    }
}

impl RenderSection {
    /// `[render]`, on a blade of chord `chord_m` (the tapes and the scallop fit within it).
    pub fn validate(&self, chord_m: f64) -> Result<(), InvalidValue> {
        let r = self;
        check_positive("render.exposure_ms", r.exposure_ms)?;
        check_non_negative("render.membrane_dn_per_ms", r.membrane_dn_per_ms)?;
        check_non_negative("render.tape_dn_per_ms", r.tape_dn_per_ms)?;
        check_non_negative("render.edge_tape_width_m", r.edge_tape_width_m)?;
        if r.edge_tape_width_m > chord_m / 2.0 {
            return Err(InvalidValue::new(
                "render.edge_tape_width_m",
                r.edge_tape_width_m,
                format!("0 to half the chord ({} m)", chord_m / 2.0),
            ));
        }
        check_non_negative("render.batten_width_m", r.batten_width_m)?;
        check_non_negative("render.edge_scallop_m", r.edge_scallop_m)?;
        if r.edge_scallop_m > chord_m / 4.0 {
            return Err(InvalidValue::new(
                "render.edge_scallop_m",
                r.edge_scallop_m,
                format!("0 to a quarter of the chord ({} m)", chord_m / 4.0),
            ));
        }
        check_non_negative("render.star_dn", r.star_dn)?;
        check_range("render.prnu_percent", r.prnu_percent, 0.0, 20.0, "%")?;
        check_range("render.hot_pixels", r.hot_pixels, 0.0, 1e5, "")?;
        check_non_negative("render.hot_pixel_dn", r.hot_pixel_dn)?;
        check_non_negative("render.psf_sigma_px", r.psf_sigma_px)?;
        for (key, value) in [
            ("render.red_response", r.red_response),
            ("render.green_response", r.green_response),
            ("render.blue_response", r.blue_response),
        ] {
            check_range(key, value, 1e-3, 1.0, "(relative to a monochrome pixel)")?;
        }
        if r.psf_sigma_px > 10.0 {
            return Err(InvalidValue::new(
                "render.psf_sigma_px",
                r.psf_sigma_px,
                "0 to 10 px",
            ));
        }
        check_positive("render.gain_e_per_dn", r.gain_e_per_dn)?;
        check_non_negative("render.read_noise_dn", r.read_noise_dn)?;
        check_non_negative("render.dark_offset_dn", r.dark_offset_dn)?;

        Ok(())
    }
}

impl SimulationSection {
    /// `[simulation]`.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        let sim = self;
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
            return Err(InvalidValue::new(
                "simulation.free_decay_tip_amplitude_deg",
                sim.free_decay_tip_amplitude_deg,
                "0 to 45 deg (the model is linearised in twist)",
            ));
        }
        if sim.step_s > sim.duration_s {
            return Err(InvalidValue::new(
                "simulation.step_s",
                sim.step_s,
                format!(
                    "a step no longer than simulation.duration_s = {}",
                    sim.duration_s
                ),
            ));
        }
        Ok(())
    }
}
