//! The library without the CLI or a scenario file: build the NanoCam and its mount, render one
//! frame of a twisted blade, measure it, then close the image-sensed loop around the thesis blade
//! with a controller of our own gains. Run: `cargo run --release --example library_loop`.
use heliotwist::actuator::{Actuator, FrictionModel, MotorGear, MotorLimits};
use heliotwist::blade::{BladeParams, LadderModel};
use heliotwist::camera::{mount::CameraMount, CameraModel, MountedCamera};
use heliotwist::control::designs::smith_thesis;
use heliotwist::control::{FrictionCompensation, LagCompensator, ManeuverKind, Reference};
use heliotwist::geometry::{BladeGeometry, Coning, DeformedBlade, TwistProfile};
use heliotwist::measure::Measurer;
use heliotwist::render::{render_frame, Scene};
use heliotwist::sensing::image::{ImageSensor, ImageSensorConfig};
use heliotwist::sim::{run, ClosedLoop, RunOptions};

fn main() {
    let blade = BladeParams::thesis();
    let camera = MountedCamera {
        model: CameraModel::nanocam_c1u(),
        mount: CameraMount {
            offset_m: 0.2,
            tilt_rad: (-2.35f64).to_radians(),
            roll_rad: 0.0,
            yaw_rad: 0.0,
        },
    };
    let coning = Coning {
        solar_pressure_pa: 9.23e-7,
        thickness_m: blade.thickness_m,
        density_kg_m3: blade.density_kg_m3,
        spin_rate_rad_s: blade.spin_rate_rad_s,
        span_m: blade.span_m,
        tip_tension_n_per_m: 0.0,
    };
    let geometry = BladeGeometry {
        elements: 51,
        chord_m: blade.chord_m,
        coning,
    };
    let station_m = 5.0 * blade.span_m / 19.0; // rung 6 of 19 elements: 52.63 m
    let scene = Scene::thesis(camera.model.max_dn());

    // One frame: a 5 deg collective twist profile, rendered and measured.
    let shape = DeformedBlade::from_profile(&geometry, TwistProfile::Collective, 5f64.to_radians());
    let frame = render_frame(&camera, &shape, &scene, station_m, 42);
    let measurer = Measurer::new(camera, blade.chord_m, coning, station_m);
    let m = measurer
        .measure(&frame, None)
        .expect("the blade is in view");
    let truth = shape.twist_at(station_m).to_degrees();
    let measured = m.differential_twist_rad.to_degrees();
    println!("one frame: measured {measured:.4} deg, true {truth:.4} deg");
    assert!((measured - truth).abs() < 0.05, "{measured} vs {truth}");

    // The closed loop: EC32 + 531:1 gear, inner gain 1 A/rad, an outer lag of gain 2.
    let motor = MotorGear {
        terminal_resistance_ohm: 13.7,
        torque_constant_nm_per_a: 0.05,
        gear_ratio: 531.0,
        rotor_inertia_kg_m2: 1.6e-5,
        viscous_friction_motor_nm_s_per_rad: 7.85e-4,
    };
    let system = ClosedLoop {
        ladder: LadderModel::new(&blade),
        actuator: Actuator::referred_to_root(
            &motor,
            FrictionModel::SaturatedViscous { limit_nm: 0.9 },
            MotorLimits {
                max_current_a: 1.0,
                supply_voltage_v: 24.0,
            },
        ),
        // Smith's design with a higher outer gain of our own.
        law: smith_thesis(
            1.0,
            &LagCompensator {
                gain: 2.0,
                zero_rad_s: 0.2,
                pole_rad_s: 0.001,
            },
        ),
        station_index: 5,
        extra_station_indices: Vec::new(),
        compensation: FrictionCompensation::None,
        // The linear ladder, exact root readings, a Mylar film for the slack check.
        effects: Default::default(),
    };
    let reference = Reference::per_rev(
        ManeuverKind::HalfP,
        15f64.to_radians(),
        0.5,
        0.0,
        0.5,
        blade.spin_rate_rad_s,
    );
    let config = ImageSensorConfig {
        geometry,
        scene,
        frame_rate_hz: 1.0,
        seed: 1,
        drop_probability: 0.0,
        full_frames: false,
        render_camera: None,
    };
    let mut sensor = ImageSensor::new(config, measurer);
    let opts = RunOptions {
        duration_s: 60.0,
        step_s: 0.05,
        delay_s: 0.0,
    };
    let heliotwist::sim::RunOutput { record, stats, .. } =
        run(&system, &reference, &mut sensor, &opts, None, &mut |_| {});
    let rms = sensor.stats().measurement_rms_error_deg;
    println!(
        "60 s closed loop: {} frames, {} invalid, measurement RMS {rms:.4} deg, root at {:.3} deg",
        stats.samples,
        stats.invalid,
        record
            .theta_1_rad
            .last()
            .copied()
            .unwrap_or(0.0)
            .to_degrees()
    );
    assert_eq!(stats.samples, 61);
    assert!(stats.invalid == 0 && rms < 0.03, "{rms}");
}

#[test]
fn runs() {
    main();
}
