//! The image sensor's mount before the run (`[sensing] mount_calibration`): the true camera
//! (`[plant.camera]`) renders a settled frame, `calibrate`'s method fits the mount from `[camera]`.

use super::report::{CameraMountReport, MountAngles};
use crate::geometry::{DeformedBlade, TwistProfile};
use crate::scenario::Scenario;
use crate::sensing::image::ImageSensor;

/// `[sensing] mount_calibration` before the run: with `settled-frame`, one frame of the blade at
/// rest (untwisted, before the maneuver; seed `seed - 1`) through the true camera, calibrated from
/// `[camera]` as `heliotwist calibrate` does; the report's `camera_mount`, and the mount the
/// measurement is to take (none: `[camera]`'s).
pub(super) fn calibrate_mount(
    scenario: &Scenario,
    sensor: &ImageSensor,
    seed: u64,
) -> (CameraMountReport, Option<crate::camera::mount::CameraMount>) {
    use crate::calibrate::mount::MountCalibrator;
    use crate::scenario::MountCalibration;
    let told = sensor.measurer().camera.clone();
    let truth = sensor.render_camera().clone();
    let mut report = CameraMountReport {
        truth: MountAngles::of(&truth),
        measured_with: MountAngles::of(&told),
        calibration: "none".into(),
        calibration_residual_px: None,
        calibration_rows: None,
        calibration_error: None,
        measurement_bias_deg: None,
        root_offset_deg: None,
    };
    if scenario.sensing.mount_calibration == MountCalibration::None {
        return (report, None);
    }
    report.calibration = "settled-frame".into();
    let scene = sensor.config().scene;
    let geometry = scenario.blade_geometry();
    let blade = DeformedBlade::from_profile(&geometry, TwistProfile::Uniform, 0.0);
    let frame = crate::render::render_frame(
        &truth,
        &blade,
        &scene,
        scenario.station_m(),
        seed.wrapping_sub(1),
    );
    let estimate = MountCalibrator::new(told.clone(), scenario.blade.chord_m, scenario.coning())
        .for_scene(&scene, &geometry)
        .estimate(&frame);
    match estimate {
        Ok(e) => {
            let mount = crate::camera::mount::CameraMount {
                roll_rad: e.roll_deg.to_radians(),
                yaw_rad: e.yaw_deg.to_radians(),
                tilt_rad: e.tilt_deg.to_radians(),
                ..told.mount
            };
            report.measured_with = MountAngles {
                roll_deg: e.roll_deg,
                yaw_deg: e.yaw_deg,
                tilt_deg: e.tilt_deg,
                ..report.measured_with
            };
            report.calibration_residual_px = Some(e.residual_px);
            report.calibration_rows = Some(e.rows);
            (report, Some(mount))
        }
        Err(e) => {
            report.calibration_error = Some(e.to_string());
            (report, None)
        }
    }
}
