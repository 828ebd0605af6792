//! Mount calibration (issues 13 and 25) on frames the project's renderer makes with a camera off
//! its nominal mount: roll, yaw and tilt are recovered from a reference frame of a blade in a known
//! state, and a twisted frame measured with the calibrated mount loses the bias the mount put in
//! it. The principal point is not fitted: a shifted one is absorbed as yaw (and tilt), which is
//! all the twist needs.

use heliotwist::calibrate::mount::{MountCalibrator, ReferenceTwist};
use heliotwist::geometry::TwistProfile;
use heliotwist::render::render_frame;
use heliotwist::scenario::Scenario;

/// Render the default scene through scenario `s`'s camera (seed `seed`) with a collective twist of
/// `twist_deg`; returns the frame and the true differential twist at the station (rad).
fn frame_of(s: &Scenario, twist_deg: f64, seed: u64) -> (heliotwist::render::Frame, f64) {
    let camera = s.mounted_camera().expect("camera");
    let blade = s.deformed_blade(TwistProfile::Collective, twist_deg.to_radians());
    let scene = s.scene(camera.model.max_dn(), true);
    let frame = render_frame(&camera, &blade, &scene, s.station_m(), seed);
    (frame, blade.twist_at(s.station_m()))
}

/// The measured twist's error (deg) of `frame` through scenario `s`'s camera; None when the
/// measurement is refused.
fn error_deg(s: &Scenario, frame: &heliotwist::render::Frame, truth_rad: f64) -> Option<f64> {
    let m = s.measurer().expect("measurer").measure(frame, None).ok()?;
    Some((m.differential_twist_rad - truth_rad).to_degrees())
}

/// Mounts off by a roll, a yaw, a tilt and all three, and a principal point shifted 1 px (the
/// issue's 1 px shift: OpenCV's warpAffine of a frame by 1 px is the same image): each calibrated
/// on an untwisted reference frame and a 10 deg collective frame of the same camera measured
/// with the nominal camera and with the calibrated mount. Calibrated: within 0.01 deg of the truth
/// (the goal); nominal: off by more than 0.05 deg (the yaw's 78 deg per deg makes 0.01
/// deg of yaw 0.8 deg of twist) or refused. The roll, yaw and tilt come back within 3 of the fit's sigmas
/// plus 2e-4 deg (the edge locator's systematic part, which the sigma does not hold).
#[test]
fn the_mount_is_recovered_and_removes_the_twist_bias() {
    let nominal = Scenario::default();
    let cases: [(&str, f64, f64, f64, f64); 5] = [
        ("roll 0.2", 0.2, 0.0, 0.0, 0.0),
        ("yaw 0.01", 0.0, 0.01, 0.0, 0.0),
        ("tilt +0.05", 0.0, 0.0, 0.05, 0.0),
        ("roll 0.1 yaw -0.02 tilt -0.03", 0.1, -0.02, -0.03, 0.0),
        ("principal point +1 px", 0.0, 0.0, 0.0, 1.0),
    ];
    for (name, roll, yaw, tilt, shift_px) in cases {
        let mut truth = nominal.clone();
        truth.camera.roll_deg = roll;
        truth.camera.yaw_deg = yaw;
        truth.camera.tilt_deg += tilt;
        let shifted = if shift_px != 0.0 {
            let dir = tempfile::tempdir().expect("dir");
            let mut cam = truth.camera_model().expect("camera");
            cam.cx += shift_px;
            let path = dir.path().join("shifted.yaml");
            heliotwist::camera::storage::save_camera(&path, &cam, None, "").expect("saved");
            truth.camera.model = path.display().to_string();
            Some(dir)
        } else {
            None
        };
        let (flat, _) = frame_of(&truth, 0.0, 11);
        let (twisted, twist) = frame_of(&truth, 10.0, 12);
        drop(shifted);
        let calibrator = MountCalibrator::new(
            nominal.mounted_camera().expect("camera"),
            0.75,
            nominal.coning(),
        );
        let est = calibrator.estimate(&flat).expect("calibrates");
        let mut calibrated = nominal.clone();
        calibrated.camera.roll_deg = est.roll_deg;
        calibrated.camera.yaw_deg = est.yaw_deg;
        calibrated.camera.tilt_deg = est.tilt_deg;
        let (e_nominal, e_calibrated) = (
            error_deg(&nominal, &twisted, twist),
            error_deg(&calibrated, &twisted, twist),
        );
        eprintln!(
            "{name}: roll {:.5} +/- {:.5}, yaw {:.5} +/- {:.5}, tilt {:.5} +/- {:.5}; twist error nominal {e_nominal:?}, calibrated {e_calibrated:?} deg",
            est.roll_deg, est.roll_sigma_deg, est.yaw_deg, est.yaw_sigma_deg, est.tilt_deg, est.tilt_sigma_deg
        );
        let e_calibrated = e_calibrated.expect("the calibrated measurement is valid");
        assert!(
            e_calibrated.abs() < 0.01,
            "{name}: calibrated error {e_calibrated} deg"
        );
        assert!(
            e_nominal.is_none_or(|e| e.abs() > 0.05),
            "{name}: nominal error {e_nominal:?} deg"
        );
        if shift_px == 0.0 {
            for (got, want, sigma) in [
                (est.roll_deg, roll, est.roll_sigma_deg),
                (est.yaw_deg, yaw, est.yaw_sigma_deg),
                (
                    est.tilt_deg,
                    nominal.camera.tilt_deg + tilt,
                    est.tilt_sigma_deg,
                ),
            ] {
                assert!(
                    (got - want).abs() < 3.0 * sigma + 2e-4,
                    "{name}: {got} vs {want} +/- {sigma}"
                );
            }
        } else {
            // A principal point d px to the right is a yaw of -atan(d / fx).
            let fx = nominal.camera_model().expect("camera").fx;
            let expect = -(shift_px / fx).atan().to_degrees();
            assert!(
                (est.yaw_deg - expect).abs() < 3.0 * est.yaw_sigma_deg + 2e-4,
                "{} vs {expect}",
                est.yaw_deg
            );
        }
    }
}

/// A reference that is not untwisted: the yaw is found against the known twist (a 2 deg uniform
/// profile, told to the calibrator), and not against the wrong one (told nothing, the twist is
/// taken for yaw and the calibrated measurement keeps most of the reference's twist as an error).
#[test]
fn the_yaw_is_found_against_the_references_known_twist() {
    let nominal = Scenario::default();
    let mut truth = nominal.clone();
    truth.camera.yaw_deg = 0.01;
    let camera = truth.mounted_camera().expect("camera");
    let blade = truth.deformed_blade(TwistProfile::Uniform, 2f64.to_radians());
    let scene = truth.scene(camera.model.max_dn(), true);
    let reference = render_frame(&camera, &blade, &scene, truth.station_m(), 3);
    let mut calibrator = MountCalibrator::new(
        nominal.mounted_camera().expect("camera"),
        0.75,
        nominal.coning(),
    );
    let wrong = calibrator.estimate(&reference).expect("calibrates");
    calibrator.reference = ReferenceTwist {
        profile: TwistProfile::Uniform,
        amplitude_rad: 2f64.to_radians(),
    };
    let right = calibrator.estimate(&reference).expect("calibrates");
    assert!((right.yaw_deg - 0.01).abs() < 3e-4, "{right:?}");
    assert!((wrong.yaw_deg - 0.01).abs() > 3e-3, "{wrong:?}");
}

/// An aligned camera calibrates to zero roll and yaw within 0.005 deg, and a blank frame is
/// refused.
#[test]
fn aligned_camera_and_blank_frame() {
    let s = Scenario::default();
    let calibrator = MountCalibrator::new(s.mounted_camera().expect("camera"), 0.75, s.coning());
    let (flat, _) = frame_of(&s, 0.0, 5);
    let est = calibrator.estimate(&flat).expect("calibrates");
    assert!(
        est.roll_deg.abs() < 0.005 && est.yaw_deg.abs() < 0.005,
        "{est:?}"
    );
    let blank = heliotwist::render::Frame::from_pixel(2048, 1536, image::Luma([20]));
    assert!(calibrator.estimate(&blank).is_err());
}
