//! Mount calibration (issue 13) on frames the project's renderer makes with a rolled camera: the
//! roll is recovered from an untwisted frame, and a twisted frame measured with the calibrated
//! camera loses the bias the roll put in it.

use heliotwist::geometry::{DeformedBlade, TwistProfile};
use heliotwist::measure::calibrate::RollCalibrator;
use heliotwist::render::render_frame;
use heliotwist::scenario::Scenario;

/// Render the default scene with the camera rolled by `roll_deg` (seed `seed`) and a collective
/// twist of `twist_deg`; returns the frame and the true differential twist at the station (rad).
fn rolled_frame(roll_deg: f64, twist_deg: f64, seed: u64) -> (heliotwist::render::Frame, f64) {
    let mut s = Scenario::default();
    s.camera.roll_deg = roll_deg;
    let camera = s.mounted_camera().expect("camera");
    let blade = DeformedBlade::from_profile(
        &s.blade_geometry(),
        TwistProfile::Collective,
        twist_deg.to_radians(),
    );
    let scene = s.scene(camera.model.max_dn(), true);
    let frame = render_frame(&camera, &blade, &scene, s.station_m(), seed);
    (frame, blade.twist_at(s.station_m()))
}

/// Rolls of 0.05 and 0.2 deg: estimated from an untwisted frame within 0.005 deg (the issue's
/// requirement; the fit's own sigma is far smaller), and a 10 deg collective frame of the same
/// mount measured with the calibrated camera within 0.01 deg, where the uncalibrated camera is off
/// by several times that.
#[test]
fn roll_is_recovered_and_removes_the_twist_bias() {
    let s = Scenario::default();
    for roll in [0.05, 0.2] {
        let (flat, _) = rolled_frame(roll, 0.0, 11);
        let calibrator = RollCalibrator::new(s.mounted_camera().expect("camera"), 0.75, s.coning());
        let est = calibrator.estimate(&flat).expect("calibrates");
        assert!(
            (est.roll_deg - roll).abs() < 0.005,
            "roll {roll}: estimated {} +/- {}",
            est.roll_deg,
            est.sigma_deg
        );
        assert!(est.sigma_deg < 0.005 && est.rows > 200, "{est:?}");
        let (twisted, truth) = rolled_frame(roll, 10.0, 12);
        let uncalibrated = s.measurer().expect("measurer");
        let biased = uncalibrated
            .measure(&twisted, None)
            .expect("valid")
            .differential_twist_rad;
        let mut calibrated_scenario = s.clone();
        calibrated_scenario.camera.roll_deg = est.roll_deg;
        let calibrated = calibrated_scenario.measurer().expect("measurer");
        let fixed = calibrated
            .measure(&twisted, None)
            .expect("valid")
            .differential_twist_rad;
        let (e_biased, e_fixed) = ((biased - truth).to_degrees(), (fixed - truth).to_degrees());
        assert!(
            e_fixed.abs() < 0.01,
            "roll {roll}: calibrated error {e_fixed} deg"
        );
        assert!(
            e_biased.abs() > 3.0 * e_fixed.abs().max(0.005),
            "roll {roll}: {e_biased} vs {e_fixed}"
        );
    }
}

/// An aligned camera calibrates to zero roll within 0.005 deg, and a blank frame is refused.
#[test]
fn aligned_camera_and_blank_frame() {
    let s = Scenario::default();
    let calibrator = RollCalibrator::new(s.mounted_camera().expect("camera"), 0.75, s.coning());
    let (flat, _) = rolled_frame(0.0, 0.0, 5);
    let est = calibrator.estimate(&flat).expect("calibrates");
    assert!(est.roll_deg.abs() < 0.005, "{est:?}");
    let blank = heliotwist::render::Frame::from_pixel(2048, 1536, image::Luma([20]));
    assert!(calibrator.estimate(&blank).is_err());
}
