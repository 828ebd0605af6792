//! The scenario turned into the stages' values: the only place where TOML sections become a blade,
//! a camera, a scene, a measurer, an actuator, a controller, a maneuver or a sensor.

use std::path::PathBuf;

use nalgebra::DVector;

use super::{ColorFilterKind, ConingShape, Scenario, ScenarioError, TensionKind};
use crate::actuator::{
    Actuator, FrictionModel, LuGre, MotorGear, MotorLimits, StaticMap, StictionKind,
};
use crate::blade::{rpm_to_rad_s, BladeParams, LadderModel, PointMass, Tension};
use crate::camera::mount::CameraMount;
use crate::camera::{CameraFileError, CameraModel, MountedCamera};
use crate::control::designs::DesignPlant;
use crate::control::law::{OuterLaw, RootLaw};
use crate::control::plant::InnerLoopPlant;
use crate::control::{CompensationKind, FrictionCompensation, LagCompensator, Reference};
use crate::geometry::{BladeGeometry, Coning, DeformedBlade, TwistProfile};
use crate::measure::systematic::MountUncertainty;
use crate::measure::{IntensityModel, Measurer, SigmaMethod, TwistEstimator};
use crate::render::noise::SensorNoise;
use crate::render::scene::{ColorFilter, FixedPattern};
use crate::render::Scene;
use crate::sensing::faults::Faults;
use crate::sensing::image::{ImageSensor, ImageSensorConfig};
use crate::sensing::{IdealSensor, QuantizedSensor};
use crate::sim::{ClosedLoop, RunOptions};
use crate::validate::InvalidValue;

impl Scenario {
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
            tension: match b.tension {
                TensionKind::Centrifugal => Tension::Centrifugal,
                TensionKind::Gravity => Tension::Gravity {
                    g_m_s2: b.gravity_m_s2,
                },
            },
            point_masses: b
                .point_masses
                .iter()
                .map(|m| PointMass {
                    span_m: m.span_m,
                    mass_kg: m.mass_kg,
                    gyration_radius_m: m.gyration_radius_m,
                })
                .collect(),
        }
    }

    /// Every rung of the dynamics model but the root, as (rung number, span in m), the span by the
    /// same formula as [`Scenario::station_m`] so the sensing rung's is the same number.
    pub fn rung_stations(&self) -> Vec<(usize, f64)> {
        let b = &self.blade;
        (2..=b.elements + 1)
            .map(|rung| (rung, self.rung_span_m(rung - 1)))
            .collect()
    }

    /// The membrane ladder of `[blade]`.
    pub fn ladder(&self) -> LadderModel {
        LadderModel::new(&self.blade_params())
    }

    /// The blade's coning under `[geometry] solar_pressure_pa`, the blade the camera sees and the
    /// measurement models: Eq. 4.1's (`coning = "membrane"`), or with `coning = "tip-mass"` the
    /// tip mass's tension too (`m Omega^2 R / c` per metre of chord).
    pub fn coning(&self) -> Coning {
        let spin_rate_rad_s = rpm_to_rad_s(self.blade.spin_rate_rpm);
        let tip_tension_n_per_m = match self.geometry.coning {
            ConingShape::Membrane => 0.0,
            ConingShape::TipMass => {
                self.blade.tip_mass_kg * spin_rate_rad_s.powi(2) * self.blade.span_m
                    / self.blade.chord_m
            }
        };
        // A hanging blade is not pushed out of its plane (the lab's air and light are nothing
        // against gravity's tension): flat. Its out-of-plane shape per pascal, which the
        // measurement fits as a nuisance, is the spinning blade's at the spin whose film tension
        // at the root is the hanging film's weight (Omega^2 = 2 g / R).
        let (solar_pressure_pa, spin_rate_rad_s) = match self.blade.tension {
            TensionKind::Centrifugal => (self.geometry.solar_pressure_pa, spin_rate_rad_s),
            TensionKind::Gravity => (
                0.0,
                (2.0 * self.blade.gravity_m_s2 / self.blade.span_m).sqrt(),
            ),
        };
        Coning {
            solar_pressure_pa,
            thickness_m: self.blade.thickness_m,
            density_kg_m3: self.blade.density_kg_m3,
            spin_rate_rad_s,
            span_m: self.blade.span_m,
            tip_tension_n_per_m,
        }
    }

    /// What the camera's view of the blade is built on: `[geometry]` elements, the chord, the coning.
    pub fn blade_geometry(&self) -> BladeGeometry {
        BladeGeometry {
            elements: self.geometry.elements,
            chord_m: self.blade.chord_m,
            coning: self.coning(),
        }
    }

    /// This scenario's blade geometry deformed by `profile` of amplitude `amplitude_rad`.
    pub fn deformed_blade(&self, profile: TwistProfile, amplitude_rad: f64) -> DeformedBlade {
        DeformedBlade::from_profile(&self.blade_geometry(), profile, amplitude_rad)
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

    /// The camera model file, loaded and validated: heliotwist's TOML, or OpenCV's FileStorage
    /// (`.yaml`, `.yml`, `.xml`, `.json`). The two shipped models are compiled in and used when
    /// `camera.model` names one of them and no such file is on disk.
    pub fn camera_model(&self) -> Result<CameraModel, CameraFileError> {
        crate::camera::storage::load_camera(&self.camera_model_path())
    }

    /// The camera's mount at the root (Eqs. 4.3-4.4).
    pub fn camera_mount(&self) -> CameraMount {
        CameraMount {
            offset_m: self.camera.offset_m,
            tilt_rad: self.camera.tilt_deg.to_radians(),
            roll_rad: self.camera.roll_deg.to_radians(),
            yaw_rad: self.camera.yaw_deg.to_radians(),
        }
    }

    /// The camera on its root mount (reads the camera model file).
    pub fn mounted_camera(&self) -> Result<MountedCamera, ScenarioError> {
        Ok(MountedCamera {
            model: self.camera_model()?,
            mount: self.camera_mount(),
        })
    }

    /// The camera as it really is (`[plant.camera]` over `[camera]`): what renders the image
    /// sensor's frames. `[camera]`'s own without a `[plant.camera]`.
    pub fn true_camera(&self) -> Result<MountedCamera, ScenarioError> {
        let mut camera = self.mounted_camera()?;
        if let Some(c) = &self.plant.camera {
            let m = &mut camera.mount;
            m.roll_rad = c.roll_deg.map_or(m.roll_rad, f64::to_radians);
            m.yaw_rad = c.yaw_deg.map_or(m.yaw_rad, f64::to_radians);
            m.tilt_rad = c.tilt_deg.map_or(m.tilt_rad, f64::to_radians);
            camera.model.cx += c.principal_point_offset_px[0];
            camera.model.cy += c.principal_point_offset_px[1];
        }
        Ok(camera)
    }

    /// The synthetic frames' scene for a sensor whose largest value is `max_dn`.
    pub fn scene(&self, max_dn: u16, noise: bool) -> Scene {
        let r = &self.render;
        Scene {
            exposure_ms: r.exposure_ms,
            membrane_dn_per_ms: r.membrane_dn_per_ms,
            tape_dn_per_ms: r.tape_dn_per_ms,
            edge_tape_width_m: r.edge_tape_width_m,
            batten_width_m: r.batten_width_m,
            edge_scallop_m: r.edge_scallop_m,
            rung_spacing_m: self.blade.span_m / self.blade.elements as f64,
            stars: r.stars,
            star_dn: r.star_dn,
            psf_sigma_px: r.psf_sigma_px,
            sensor: SensorNoise {
                gain_e_per_dn: r.gain_e_per_dn,
                read_noise_dn: r.read_noise_dn,
                dark_offset_dn: r.dark_offset_dn,
                max_dn,
            },
            noise,
            color_filter: match r.color_filter {
                ColorFilterKind::Mono => ColorFilter::Mono,
                ColorFilterKind::Rggb => ColorFilter::Rggb {
                    red: r.red_response,
                    green: r.green_response,
                    blue: r.blue_response,
                },
            },
            fixed_pattern: FixedPattern {
                prnu_rms: r.prnu_percent / 100.0,
                hot_pixels: r.hot_pixels,
                hot_pixel_dn: r.hot_pixel_dn,
                seed: r.sensor_seed,
            },
            aperture: self.aperture(),
        }
    }

    /// The lens's aperture and focus as `[camera]` says: with `focus_distance_m`, the f-number of
    /// `[camera] f_number` or else of the camera file; none without a focus (a pinhole).
    pub fn aperture(&self) -> Option<crate::render::Aperture> {
        let c = &self.camera;
        let focus = c.focus_distance_m?;
        let f_number = match c.f_number {
            Some(n) => n,
            None => self.camera_model().ok()?.f_number?,
        };
        Some(crate::render::Aperture {
            f_number,
            focus_per_m: focus.inverse_m(),
            wavelength_nm: c.wavelength_nm,
        })
    }

    /// The measurement pipeline for a camera on this scenario's blade and station.
    pub fn measurer_for(&self, camera: MountedCamera) -> Measurer {
        let mut m = Measurer::new(camera, self.blade.chord_m, self.coning(), self.station_m());
        m.config.edge_scallop_m = self.render.edge_scallop_m;
        m.config.rung_spacing_m = self.blade.span_m / self.blade.elements as f64;
        // The sampled stretch is at most 9 % of the span each side (18 m of the thesis's 200 m
        // blade: beyond it the local quadratic twist model stops holding).
        m.config.window_half_span_m = m.config.window_half_span_m.min(0.09 * self.blade.span_m);
        m.config.sensor = self.scene(m.max_dn, true).sensor;
        let c = &self.camera;
        m.config.mount_uncertainty = MountUncertainty {
            roll_rad: c.roll_sigma_deg.to_radians(),
            yaw_rad: c.yaw_sigma_deg.to_radians(),
            tilt_rad: c.tilt_sigma_deg.to_radians(),
            principal_point_px: c.principal_point_sigma_px,
        };
        m.config.estimator = self.sensing.twist_estimator;
        m.appearance = Some(IntensityModel::new(
            self.scene(m.max_dn, true),
            &self.blade_geometry(),
            self.station_m(),
        ));
        m
    }

    /// The measurement pipeline for this scenario's camera, blade and station.
    pub fn measurer(&self) -> Result<Measurer, ScenarioError> {
        Ok(self.measurer_for(self.mounted_camera()?))
    }

    /// The measurement pipeline of the closed loop's image sensor: [`Scenario::measurer`] with the
    /// textbook sigma ([`SigmaMethod::FromResiduals`]), since the loop's controllers read only the
    /// twist and the propagated sigma would cost a third of the frame (docs/performance.md).
    pub fn loop_measurer(&self) -> Result<Measurer, ScenarioError> {
        let mut m = self.measurer()?;
        m.config.sigma = SigmaMethod::FromResiduals;
        m.config.correct_locking = false;
        m.config.systematic = false;
        // The loop renders only the edge fit's windows and reads the twist alone.
        m.config.estimator = TwistEstimator::EdgeFit;
        Ok(m)
    }

    /// The image sensor: frames of this scenario's blade and scene at `sensing.camera_rate_hz`,
    /// measured by [`Scenario::loop_measurer`]; frame k uses seed `seed + k`, a frame is lost with
    /// probability `drop_probability`.
    pub fn image_sensor(
        &self,
        seed: u64,
        drop_probability: f64,
    ) -> Result<ImageSensor<'static>, ScenarioError> {
        if self.render.color_filter != ColorFilterKind::Mono {
            // The loop's windowed render-and-measure has no mosaic step yet.
            return Err(InvalidValue::new(
                "render.color_filter",
                "rggb",
                "mono for the image sensor in the closed loop (render and measure take rggb)",
            )
            .into());
        }
        let measurer = self.loop_measurer()?;
        let scene = self.scene(measurer.max_dn, true);
        Ok(ImageSensor::new(
            ImageSensorConfig {
                geometry: self.blade_geometry(),
                scene,
                frame_rate_hz: self.sensing.camera_rate_hz,
                seed,
                drop_probability,
                full_frames: false,
                render_camera: self
                    .plant
                    .camera
                    .is_some()
                    .then(|| self.true_camera())
                    .transpose()?,
            },
            measurer,
        )
        .with_extra_stations(&self.extra_stations_m()))
    }

    /// The further stations a frame law reads (`sensing.extra_station_rungs`, 0-based rung
    /// indices); none for the other designs, which read `station_rung` alone.
    pub fn extra_station_indices(&self) -> Vec<usize> {
        if !self.controller.kind.reads_frames() {
            return Vec::new();
        }
        self.sensing
            .extra_station_rungs
            .iter()
            .map(|r| r - 1)
            .collect()
    }

    /// Their spans (m).
    pub fn extra_stations_m(&self) -> Vec<f64> {
        self.extra_station_indices()
            .into_iter()
            .map(|i| self.rung_span_m(i))
            .collect()
    }

    /// `sensing.sample_rate_hz` as a sensor's rate: 0 means every integration step.
    fn sample_rate(&self) -> Option<f64> {
        if self.sensing.sample_rate_hz > 0.0 {
            Some(self.sensing.sample_rate_hz)
        } else if self.controller.kind.reads_frames() {
            // A frame law runs at the camera's frames, whatever the sensor.
            Some(self.sensing.camera_rate_hz)
        } else {
            None
        }
    }

    /// The true differential twist, at `sensing.sample_rate_hz`.
    pub fn ideal_sensor(&self) -> IdealSensor {
        IdealSensor {
            sample_rate_hz: self.sample_rate(),
        }
    }

    /// The quantiser of `sensing.quantizer_step_deg`, at `sensing.sample_rate_hz`.
    pub fn quantized_sensor(&self) -> QuantizedSensor {
        QuantizedSensor {
            step_rad: self.sensing.quantizer_step_deg.to_radians(),
            sample_rate_hz: self.sample_rate(),
        }
    }

    /// The root actuator of `[actuator]`, with its friction law.
    pub fn actuator(&self) -> Actuator {
        let a = &self.actuator;
        let friction = match a.stiction {
            StictionKind::Off => FrictionModel::SaturatedViscous {
                limit_nm: a.kinetic_friction_limit_root_nm,
            },
            StictionKind::Stribeck => FrictionModel::StaticMap(StaticMap {
                coulomb_nm: a.kinetic_friction_limit_root_nm,
                static_nm: a.static_friction_root_nm,
                stribeck_rad_s: a.stribeck_velocity_rad_s,
                stick_velocity_rad_s: a.stick_velocity_rad_s,
            }),
            StictionKind::Lugre => FrictionModel::LuGre(LuGre {
                coulomb_nm: a.kinetic_friction_limit_root_nm,
                static_nm: a.static_friction_root_nm,
                stribeck_rad_s: a.stribeck_velocity_rad_s,
                sigma0_nm_per_rad: a.bristle_stiffness_nm_per_rad,
                sigma1_nm_s_per_rad: a.bristle_damping_nm_s_per_rad,
            }),
        };
        let motor = Actuator::referred_to_root(
            &MotorGear {
                terminal_resistance_ohm: a.terminal_resistance_ohm,
                torque_constant_nm_per_a: a.torque_constant_nm_per_a,
                gear_ratio: a.gear_ratio,
                rotor_inertia_kg_m2: a.rotor_inertia_kg_m2,
                viscous_friction_motor_nm_s_per_rad: a.viscous_friction_motor_nm_s_per_rad,
            },
            friction,
            MotorLimits {
                max_current_a: a.max_current_a,
                supply_voltage_v: a.supply_voltage_v,
            },
        );
        let c = &self.controller;
        if let Some(holder_inertia_kg_m2) = c.designs.passive_holder_inertia_kg_m2(c.kind) {
            // MacNeal's mechanism: no motor; the spring and dashpot's torque is the "command"
            // (1 N m per unit), the root carries the holder's inertia and the mount's friction.
            Actuator {
                resistance_ohm: 0.0,
                torque_constant_nm_per_a: 1.0,
                gear_ratio: 1.0,
                reflected_inertia_kg_m2: holder_inertia_kg_m2,
                limits: MotorLimits {
                    max_current_a: f64::INFINITY,
                    supply_voltage_v: f64::INFINITY,
                },
                ..motor
            }
        } else {
            motor
        }
    }

    /// The design plant of an inner loop of gain `ki` alone (no outer loop): the blade and
    /// actuator from theta_cmd to the differential twist, with the ladder's stiffness and
    /// inertias ([`InnerLoopPlant`]).
    pub fn inner_loop_plant(&self, ki: f64) -> InnerLoopPlant {
        self.inner_loop(ki).inner_loop_plant(ki)
    }

    /// The design model's loop (`[blade]`, never `[plant]`) with an inner loop of gain `ki` alone.
    fn inner_loop(&self, ki: f64) -> ClosedLoop {
        self.design_loop_with_law(RootLaw::Position {
            inner_gain_a_per_rad: ki,
            outer: OuterLaw::off(),
        })
    }

    /// The loop the designs believe in: `[blade]`'s ladder and stations, linear, exact root.
    fn design_loop_with_law(&self, law: RootLaw) -> ClosedLoop {
        ClosedLoop {
            ladder: self.ladder(),
            actuator: self.actuator(),
            law,
            station_index: self.sensing.station_rung - 1,
            extra_station_indices: self.extra_station_indices(),
            compensation: self.friction_compensation(),
            effects: crate::sim::PlantEffects {
                modulus_pa: self.blade.modulus_gpa * 1e9,
                ..Default::default()
            },
        }
    }

    /// c / L: the root's twist-wave speed over the sensing station's span (1/s), the gain of a
    /// fully absorbing wave law (0.109 1/s for the thesis's blade and rung 6).
    pub fn wave_rate_per_s(&self) -> f64 {
        self.blade_params().root_wave_speed_m_s() / self.station_m()
    }

    /// The root law of `[controller] kind`, from its own table, on this scenario's plant.
    pub fn root_law(&self) -> RootLaw {
        let c = &self.controller;
        c.designs
            .law(c.kind, self)
            .expect("the chosen design is checked by Scenario::validate")
    }

    /// The thesis loop's lag compensator (`[controller.smith-thesis]`).
    pub fn lag_compensator(&self) -> LagCompensator {
        self.controller.designs.smith_thesis.lag_compensator()
    }

    /// The truth plant, the actuator and both loops: the closed loop the simulation integrates,
    /// the law designed on `[blade]`, the plant `[plant]`'s.
    pub fn closed_loop(&self) -> ClosedLoop {
        self.closed_loop_with_law(self.root_law())
    }

    /// The truth plant (`[plant]` over `[blade]`), actuator, stations and friction compensation
    /// under another root law (a robustness study runs the nominal design's law on a changed
    /// plant). The compensation is the scenario's, or none for a law without a motor loop.
    pub fn closed_loop_with_law(&self, law: RootLaw) -> ClosedLoop {
        let truth = self.truth_scenario();
        ClosedLoop {
            ladder: self.truth_ladder(&truth),
            actuator: self.actuator(),
            law,
            station_index: truth.sensing.station_rung - 1,
            extra_station_indices: truth.extra_station_indices(),
            compensation: self.friction_compensation(),
            effects: self.plant_effects(),
        }
    }

    /// The inner loop's friction compensation of `[controller]` (none for MacNeal's passive
    /// mechanism, which has no motor to compensate with).
    pub fn friction_compensation(&self) -> FrictionCompensation {
        let c = &self.controller;
        if c.designs.passive_holder_inertia_kg_m2(c.kind).is_some() {
            return FrictionCompensation::None;
        }
        match c.friction_compensation {
            CompensationKind::None => FrictionCompensation::None,
            CompensationKind::Integral => FrictionCompensation::Integral {
                gain_a_per_rad_s: c.integral_gain_a_per_rad_s,
            },
            CompensationKind::Observer => FrictionCompensation::Observer {
                correction_gain_per_s: c.observer_correction_gain_per_s,
                model_scale: c.observer_model_scale,
            },
            CompensationKind::Dither => FrictionCompensation::Dither {
                amplitude_a: c.dither_amplitude_a,
                frequency_hz: c.dither_frequency_hz,
            },
        }
    }

    /// The reference maneuver of `[maneuver]` on this blade's spin.
    pub fn reference(&self) -> Reference {
        let m = &self.maneuver;
        Reference::per_rev(
            m.kind,
            m.amplitude_deg.to_radians(),
            m.frequency_per_rev,
            m.phase_deg.to_radians(),
            m.ramp_revs,
            rpm_to_rad_s(self.blade.spin_rate_rpm),
        )
        .with_collective(m.collective_deg.to_radians())
    }

    /// The camera pipeline's faults of `[faults]` and `[sensing] bias_deg`, for the maneuver
    /// (`run` 0) or the free decay (`run` 1: the next seed, and no outage).
    pub fn faults(&self, run: u64) -> Faults {
        let f = &self.faults;
        Faults {
            loss_probability: f.loss_probability,
            loss_burst_frames: f.loss_burst_frames,
            outage_start_s: f.outage_start_s,
            outage_length_s: if run == 0 { f.outage_length_s } else { 0.0 },
            wrong_frame_probability: f.wrong_frame_probability,
            wrong_frame_error_rad: f.wrong_frame_error_deg.to_radians(),
            bias_rad: self.sensing.bias_deg.to_radians(),
            timestamp_jitter_s: f.timestamp_jitter_s,
            seed: f.seed.wrapping_add(run),
        }
    }

    /// The maneuver run's options: `simulation.duration_s`, `simulation.step_s`, `sensing.delay_s`.
    pub fn run_options(&self) -> RunOptions {
        RunOptions {
            duration_s: self.simulation.duration_s,
            step_s: self.simulation.step_s,
            delay_s: self.sensing.delay_s,
        }
    }

    /// The free-decay run's options: as the maneuver's, for `simulation.free_decay_duration_s`.
    pub fn free_decay_options(&self) -> RunOptions {
        RunOptions {
            duration_s: self.simulation.free_decay_duration_s,
            ..self.run_options()
        }
    }
}

/// What a design is made on: this scenario's blade, actuator and camera.
impl DesignPlant for Scenario {
    fn root_torque_per_amp(&self) -> f64 {
        self.actuator().root_torque_per_amp()
    }

    fn inner_loop_design(&self, ki: f64) -> (InnerLoopPlant, Vec<DVector<f64>>) {
        let inner = self.inner_loop(ki);
        (inner.inner_loop_plant(ki), inner.extra_station_outputs())
    }

    fn wave_rate_per_s(&self) -> f64 {
        Scenario::wave_rate_per_s(self)
    }

    fn camera_rate_hz(&self) -> f64 {
        self.sensing.camera_rate_hz
    }

    fn camera_delay_s(&self) -> f64 {
        self.sensing.delay_s
    }

    fn spin_rate_rad_s(&self) -> f64 {
        self.blade_params().spin_rate_rad_s
    }

    fn held_collective_rad(&self) -> f64 {
        self.maneuver.collective_deg.to_radians()
    }
}
