//! Every value of a scenario checked against what makes physical sense; the first problem found
//! is returned, naming the dotted key, the value and what is allowed.

use super::{Scenario, ELEMENTS_RANGE};
use crate::actuator::StictionKind;
use crate::validate::{
    check_finite, check_non_negative, check_positive, check_range, InvalidValue,
};

impl Scenario {
    /// Check every value; the first problem found is returned.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        let b = &self.blade;
        let (lo, hi) = ELEMENTS_RANGE;
        if b.elements < lo || b.elements > hi {
            return Err(InvalidValue::new(
                "blade.elements",
                b.elements,
                format!("an integer from {lo} to {hi}"),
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

        let c = &self.controller;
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
        check_positive("controller.inner_gain_a_per_rad", c.inner_gain_a_per_rad)?;
        check_positive(
            "controller.wave_inner_gain_a_per_rad",
            c.wave_inner_gain_a_per_rad,
        )?;
        check_range(
            "controller.wave_gain_fraction",
            c.wave_gain_fraction,
            0.0,
            10.0,
            "(times c / L)",
        )?;
        check_range(
            "controller.wave_filter_fraction",
            c.wave_filter_fraction,
            0.0,
            100.0,
            "(times c / L; 0 = no filter)",
        )?;
        if !(1..=3).contains(&c.wave_filter_order) {
            return Err(InvalidValue::new(
                "controller.wave_filter_order",
                c.wave_filter_order,
                "1, 2 or 3 low-pass stages",
            ));
        }
        check_non_negative("controller.wave_leak_rad_s", c.wave_leak_rad_s)?;
        check_non_negative(
            "controller.macneal_stiffness_nm_per_rad",
            c.macneal_stiffness_nm_per_rad,
        )?;
        check_non_negative(
            "controller.macneal_damping_nm_s_per_rad",
            c.macneal_damping_nm_s_per_rad,
        )?;
        check_positive(
            "controller.macneal_holder_inertia_kg_m2",
            c.macneal_holder_inertia_kg_m2,
        )?;
        check_non_negative(
            "controller.guerrant_kp_nm_per_rad",
            c.guerrant_kp_nm_per_rad,
        )?;
        check_non_negative(
            "controller.guerrant_kd_nm_s_per_rad",
            c.guerrant_kd_nm_s_per_rad,
        )?;
        check_non_negative(
            "controller.guerrant_kff_nm_per_rad",
            c.guerrant_kff_nm_per_rad,
        )?;
        check_positive(
            "controller.blomquist_spring_nm_per_rad",
            c.blomquist_spring_nm_per_rad,
        )?;
        check_positive(
            "controller.blomquist_coupler_inertia_kg_m2",
            c.blomquist_coupler_inertia_kg_m2,
        )?;
        check_non_negative(
            "controller.blomquist_secondary_kp_nm_per_rad",
            c.blomquist_secondary_kp_nm_per_rad,
        )?;
        check_non_negative(
            "controller.blomquist_secondary_kd_nm_s_per_rad",
            c.blomquist_secondary_kd_nm_s_per_rad,
        )?;
        check_positive(
            "controller.lqg_inner_gain_a_per_rad",
            c.lqg_inner_gain_a_per_rad,
        )?;
        check_positive(
            "controller.lqg_energy_weight_per_j",
            c.lqg_energy_weight_per_j,
        )?;
        check_positive(
            "controller.lqg_process_noise_nm2_s",
            c.lqg_process_noise_nm2_s,
        )?;
        check_positive("controller.lqg_sensor_noise_deg", c.lqg_sensor_noise_deg)?;
        check_range(
            "controller.lqg_model_delay_s",
            c.lqg_model_delay_s,
            0.0,
            60.0,
            "(s)",
        )?;
        check_positive(
            "controller.frame_inner_gain_a_per_rad",
            c.frame_inner_gain_a_per_rad,
        )?;
        check_positive(
            "controller.frame_energy_weight_per_j",
            c.frame_energy_weight_per_j,
        )?;
        check_positive(
            "controller.frame_process_noise_nm2_s",
            c.frame_process_noise_nm2_s,
        )?;
        check_positive(
            "controller.frame_sensor_noise_deg",
            c.frame_sensor_noise_deg,
        )?;
        if c.frame_model_delay_s >= 0.0 || !c.frame_model_delay_s.is_finite() {
            check_range(
                "controller.frame_model_delay_s",
                c.frame_model_delay_s,
                0.0,
                20.0,
                "(s; negative: sensing.delay_s)",
            )?;
        }
        check_range(
            "controller.frame_bias_walk_deg",
            c.frame_bias_walk_deg,
            0.0,
            1.0,
            "(deg per frame; 0: no bias state)",
        )?;
        check_range(
            "controller.frame_gate_sigmas",
            c.frame_gate_sigmas,
            1.5,
            1e6,
            "(sigmas)",
        )?;
        check_non_negative("controller.outer_gain", c.outer_gain)?;
        check_positive("controller.lag_zero_rad_s", c.lag_zero_rad_s)?;
        check_positive("controller.lag_pole_rad_s", c.lag_pole_rad_s)?;
        if c.lag_pole_rad_s >= c.lag_zero_rad_s {
            return Err(InvalidValue::new(
                "controller.lag_pole_rad_s",
                c.lag_pole_rad_s,
                format!(
                    "a pole below controller.lag_zero_rad_s = {} (a lag compensator)",
                    c.lag_zero_rad_s
                ),
            ));
        }

        let m = &self.maneuver;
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
        let extra: &[usize] =
            if self.controller.kind == crate::control::designs::ControllerKind::FrameLqg {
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
        if self.controller.kind == crate::control::designs::ControllerKind::FrameLqg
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
        self.faults(0).validate("faults")?;
        if self.camera.model.trim().is_empty() {
            return Err(InvalidValue::new(
                "camera.model",
                "\"\"",
                "a path to a camera model file",
            ));
        }
        check_positive("camera.offset_m", self.camera.offset_m)?;
        check_finite("camera.tilt_deg", self.camera.tilt_deg)?;
        if self.camera.tilt_deg.abs() > 45.0 {
            return Err(InvalidValue::new(
                "camera.tilt_deg",
                self.camera.tilt_deg,
                "-45 to 45 deg",
            ));
        }
        check_range("camera.roll_deg", self.camera.roll_deg, -10.0, 10.0, "deg")?;
        check_range("camera.yaw_deg", self.camera.yaw_deg, -10.0, 10.0, "deg")?;
        let c = &self.camera;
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
        let g = &self.geometry;
        if g.elements < 1 || g.elements > hi {
            return Err(InvalidValue::new(
                "geometry.elements",
                g.elements,
                format!("an integer from 1 to {hi}"),
            ));
        }
        check_non_negative("geometry.solar_pressure_pa", g.solar_pressure_pa)?;

        let r = &self.render;
        check_positive("render.exposure_ms", r.exposure_ms)?;
        check_non_negative("render.membrane_dn_per_ms", r.membrane_dn_per_ms)?;
        check_non_negative("render.tape_dn_per_ms", r.tape_dn_per_ms)?;
        check_non_negative("render.edge_tape_width_m", r.edge_tape_width_m)?;
        if r.edge_tape_width_m > self.blade.chord_m / 2.0 {
            return Err(InvalidValue::new(
                "render.edge_tape_width_m",
                r.edge_tape_width_m,
                format!("0 to half the chord ({} m)", self.blade.chord_m / 2.0),
            ));
        }
        check_non_negative("render.batten_width_m", r.batten_width_m)?;
        check_non_negative("render.edge_scallop_m", r.edge_scallop_m)?;
        if r.edge_scallop_m > self.blade.chord_m / 4.0 {
            return Err(InvalidValue::new(
                "render.edge_scallop_m",
                r.edge_scallop_m,
                format!(
                    "0 to a quarter of the chord ({} m)",
                    self.blade.chord_m / 4.0
                ),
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
        if self.controller.kind == crate::control::designs::ControllerKind::FrameLqg {
            if let Err(e) = self.frame_design() {
                return Err(InvalidValue::new(
                    "controller.frame_energy_weight_per_j",
                    self.controller.frame_energy_weight_per_j,
                    format!("weights for which the frame design exists ({e})"),
                ));
            }
        }
        if self.controller.kind == crate::control::designs::ControllerKind::Lqg {
            if let Err(e) = self.lqg_design() {
                return Err(InvalidValue::new(
                    "controller.lqg_energy_weight_per_j",
                    self.controller.lqg_energy_weight_per_j,
                    format!("weights for which the LQG design exists ({e})"),
                ));
            }
        }
        Ok(())
    }
}
