//! The closed loop with image sensing (shortened runs so the suite stays fast): it is stable and
//! adds damping, it survives frame loss, it is deterministic, and its rerun recording reads back.

mod common;

use heliotwist::experiment::simulate::{SensorChoice, SimulationReport};
use heliotwist::scenario::Scenario;
use heliotwist::sensing::image::FrameRecord;

/// 60 s of maneuver and a 1200 s free decay: 1262 frames rendered and measured.
fn short() -> Scenario {
    let mut s = Scenario::default();
    s.simulation.duration_s = 60.0;
    s.simulation.free_decay_duration_s = 1200.0;
    s
}

fn damping(s: &Scenario, choice: SensorChoice) -> (f64, SimulationReport) {
    let r = common::simulate_for(s, choice, s.simulation.duration_s).report;
    (r.first_mode_damping_ratio.expect("free-decay fit"), r)
}

/// Image sensing adds damping: at least half of what the ideal sensor adds over the inner loop
/// alone (issue 7). Measured: image 0.0899 % vs ideal 0.0903 % (6000 s decay).
#[test]
fn image_loop_is_stable_and_adds_damping() {
    let s = short();
    let mut inner = s.clone();
    inner.controller.designs.smith_thesis.outer_gain = 0.0;
    let (z_inner, _) = damping(&inner, SensorChoice::Ideal);
    let (z_ideal, _) = damping(&s, SensorChoice::Ideal);
    let (z_image, r) = damping(
        &s,
        SensorChoice::Image {
            seed: 3,
            drop_probability: 0.0,
        },
    );
    assert!(
        z_image - z_inner >= 0.5 * (z_ideal - z_inner),
        "image {z_image}, ideal {z_ideal}, inner {z_inner}"
    );
    let img = r.image.expect("image figures");
    assert_eq!(img.frames, 61 + 1201);
    assert_eq!(img.invalid_frames, 0);
    assert!(
        img.measurement_rms_error_deg < 0.02,
        "{}",
        img.measurement_rms_error_deg
    );
}

/// 10 % random frame loss: the loop holds the last value, stays stable and still damps.
#[test]
fn image_loop_survives_frame_loss() {
    let s = short();
    let (z, r) = damping(
        &s,
        SensorChoice::Image {
            seed: 4,
            drop_probability: 0.1,
        },
    );
    let img = r.image.expect("image figures");
    assert!(
        img.dropped_frames > 60 && img.dropped_frames < 200,
        "{} dropped",
        img.dropped_frames
    );
    assert!(z > 30.0 * 9e-6, "damping {z} with frame loss");
}

/// The same seed gives the same run, number for number (the free decay runs on its own thread).
#[test]
fn image_loop_is_deterministic() {
    let mut s = short();
    s.simulation.free_decay_duration_s = 100.0;
    s.simulation.duration_s = 40.0;
    let run = || {
        common::simulate_for(
            &s,
            SensorChoice::Image {
                seed: 9,
                drop_probability: 0.05,
            },
            40.0,
        )
    };
    let (a, b) = (run(), run());
    assert_eq!(
        a.records.maneuver.theta_tip_rad,
        b.records.maneuver.theta_tip_rad
    );
    assert_eq!(
        a.records.free_decay.theta_tip_rad,
        b.records.free_decay.theta_tip_rad
    );
    let est = |v: &[FrameRecord]| {
        v.iter()
            .map(|f| f.measured_differential_twist_rad)
            .collect::<Vec<_>>()
    };
    assert_eq!(est(&a.images.maneuver), est(&b.images.maneuver));
    assert_eq!(a.report.summary, b.report.summary);
}

/// `simulate --sensor image --rrd`: the recording decodes with rerun's own decoder and holds the
/// 3D blade and camera, the frames with detected and true edges, the time series and a blueprint.
#[test]
fn image_loop_rrd_reads_back() {
    let dir = tempfile::tempdir().expect("dir");
    let cfg = dir.path().join("s.toml");
    std::fs::write(&cfg, "[simulation]\nfree_decay_duration_s = 60.0\n").expect("write");
    let rrd = dir.path().join("run.rrd");
    let out = assert_cmd::Command::cargo_bin("heliotwist")
        .expect("binary")
        .arg("--config")
        .arg(&cfg)
        .args([
            "simulate",
            "--sensor",
            "image",
            "--duration",
            "30",
            "--rrd-frame-every",
            "10",
            "--rrd",
        ])
        .arg(&rrd)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = heliotwist::viz::rerun_adapter::read_rrd(&rrd).expect("decodes");
    let has = |e: &str| summary.chunks_per_entity.contains_key(e);
    for e in [
        "/world/camera",
        "/world/camera/image",
        "/world/camera/image/frame",
        "/world/camera/image/detected_edges",
        "/world/camera/image/true_edges",
        "/world/blade/surface",
        "/world/blade/rungs",
        "/world/blade/station",
        "/world/rays",
        "/timeseries/twist/theta_ref",
        "/timeseries/twist/theta_1",
        "/timeseries/twist/theta_station",
        "/timeseries/twist/theta_tip",
        "/timeseries/differential/true",
        "/timeseries/differential/measured",
    ] {
        assert!(
            has(e),
            "{e} missing: {:?}",
            summary.chunks_per_entity.keys().collect::<Vec<_>>()
        );
    }
    assert_eq!(summary.blueprint_activations, 1, "one blueprint, activated");
    assert_eq!(
        summary.blueprint_views, 4,
        "3D, image and two time-series views"
    );
    assert_eq!(summary.app_ids, vec!["heliotwist".to_string()]);
}

/// Rendering only the window the measurement reads gives the same loop as rendering every frame
/// whole, number for number (the window is bit for bit that part of the frame, and a measurement
/// that would read outside it is redone on the whole frame), and most frames take the window path.
#[test]
fn windowed_frames_give_the_same_loop_as_whole_frames() {
    use heliotwist::sim::run;
    let mut s = Scenario::default();
    s.simulation.duration_s = 300.0;
    let system = s.closed_loop();
    let reference = s.reference();
    let opts = s.run_options();
    let go = |full: bool| {
        let mut sensor = s
            .image_sensor(3, 0.0)
            .expect("sensor")
            .with_full_frames(full);
        let out = run(&system, &reference, &mut sensor, &opts, None, &mut |_| {});
        let est: Vec<Option<f64>> = sensor
            .records
            .iter()
            .map(|f| f.measured_differential_twist_rad)
            .collect();
        (out.record.theta_tip_rad, est, sensor.times.windowed_frames)
    };
    let (tip_full, est_full, w_full) = go(true);
    let (tip_win, est_win, w_win) = go(false);
    assert_eq!(w_full, 0);
    assert!(
        w_win * 10 > 9 * est_win.len(),
        "{w_win} of {}",
        est_win.len()
    );
    assert_eq!(est_full, est_win);
    assert_eq!(tip_full, tip_win);
}

/// A camera off on its mount (`[plant.camera]`: roll 0.1 deg, yaw 0.02 deg, tilt 0.03 deg and a
/// principal point 2 px to the right) renders the frames while the measurement keeps `[camera]`:
/// uncalibrated, every frame is refused (the edges' shape is not the model's: the measurement says
/// so rather than read 1.5 deg of bias, 0.01 deg of yaw reading as 0.79 deg of twist), and the
/// report says which mount it measured with; calibrated on a settled frame before the maneuver
/// (`mount_calibration = "settled-frame"`), the measurement takes the fitted mount (the yaw
/// carries the principal point: 0.02 - atan(2 / fx) = 0.00985 deg), every frame is measured and
/// the twist's bias is under 0.01 deg.
#[test]
fn a_camera_off_its_mount_is_calibrated_in_flight() {
    let mut s = short();
    s.simulation.duration_s = 30.0;
    s.simulation.free_decay_duration_s = 60.0;
    s.plant.camera = Some(heliotwist::scenario::PlantCamera {
        roll_deg: Some(0.1),
        yaw_deg: Some(0.02),
        tilt_deg: Some(s.camera.tilt_deg + 0.03),
        principal_point_offset_px: [2.0, 0.0],
    });
    let image = SensorChoice::Image {
        seed: 5,
        drop_probability: 0.0,
    };
    let off = common::simulate_for(&s, image, s.simulation.duration_s).report;
    let m = off.camera_mount.expect("the camera's mount");
    assert_eq!(m.calibration, "none");
    assert_eq!(m.measured_with.yaw_deg, 0.0);
    let img = off.image.expect("image figures");
    assert_eq!(
        img.invalid_frames, img.frames,
        "uncalibrated frames measured"
    );
    assert_eq!(m.measurement_bias_deg, None);
    s.sensing.mount_calibration = heliotwist::scenario::MountCalibration::SettledFrame;
    let cal = common::simulate_for(&s, image, s.simulation.duration_s).report;
    let m = cal.camera_mount.expect("the camera's mount");
    assert_eq!(m.calibration, "settled-frame");
    let fx = s.mounted_camera().expect("camera").model.fx;
    let yaw = 0.02 - (2.0 / fx).atan().to_degrees();
    assert!(
        (m.measured_with.yaw_deg - yaw).abs() < 0.001,
        "{:?}",
        m.measured_with
    );
    assert!(
        (m.measured_with.roll_deg - 0.1).abs() < 0.01,
        "{:?}",
        m.measured_with
    );
    assert_eq!(cal.image.expect("image figures").invalid_frames, 0);
    let bias = m.measurement_bias_deg.expect("a bias");
    assert!(bias.abs() < 0.01, "calibrated bias {bias} deg");
}
