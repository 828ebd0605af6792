//! The camera's attitude from the star field (`calibrate::stars`, issue 25 item 1's stretch),
//! checked against the mount the frames were rendered through, and through the twist measured
//! with the attitude found.

use heliotwist::calibrate::stars::{attitude_from_stars, StarAttitude, StarFailure};
use heliotwist::camera::MountedCamera;
use heliotwist::geometry::TwistProfile;
use heliotwist::render::render_frame;
use heliotwist::render::starfield::{render_star_frame, synthetic_catalog};
use heliotwist::scenario::Scenario;

fn off_mount(nominal: &MountedCamera, roll_deg: f64, yaw_deg: f64, tilt_deg: f64) -> MountedCamera {
    let mut c = nominal.clone();
    c.mount.roll_rad += roll_deg.to_radians();
    c.mount.yaw_rad += yaw_deg.to_radians();
    c.mount.tilt_rad += tilt_deg.to_radians();
    c
}

/// A 10 deg collective frame through `truth`, measured through the nominal mount turned to the
/// attitude found (or the nominal mount itself, `None`): the twist's error at the station (deg),
/// or the measurement's refusal.
fn twist_error_after(
    s: &Scenario,
    truth: &MountedCamera,
    found: Option<&StarAttitude>,
    seed: u64,
) -> Result<f64, String> {
    let scene = s.scene(truth.model.max_dn(), true);
    let mut calibrated = s.measurer().expect("measurer");
    if let Some(found) = found {
        calibrated.camera.mount.roll_rad = found.roll_rad;
        calibrated.camera.mount.yaw_rad = found.yaw_rad;
        calibrated.camera.mount.tilt_rad = found.tilt_rad;
    }
    let blade = s.deformed_blade(TwistProfile::Collective, 10f64.to_radians());
    let blade_frame = render_frame(truth, &blade, &scene, s.station_m(), seed);
    calibrated
        .measure(&blade_frame, None)
        .map(|m| (m.differential_twist_rad - blade.twist_at(s.station_m())).to_degrees())
        .map_err(|r| format!("{r:?}"))
}

/// 40 catalog stars (500-5000 DN) seen through a mount off by roll 0.1, yaw -0.02 and tilt 0.03
/// deg, found from the nominal mount: each angle within 4 of its sigmas of the truth, the yaw's
/// sigma under 0.5 arcsec (a centroid's ~0.01 px over 40 stars and 11290 px per rad); then a
/// 10 deg frame of the same mount measured through the attitude found is within the issue's
/// 0.01 deg of the truth, where the nominal camera is refused or far off. Measured: 35 of 40
/// stars used, roll 0.9 sigma off, tilt 0.8, yaw well within one; the yaw's sigma 0.06 arcsec;
/// the twist after it 0.0017 deg off (the frame's noise).
#[test]
fn the_star_field_gives_the_mount_and_the_twist_after_it() {
    let s = Scenario::default();
    let nominal = s.mounted_camera().expect("camera");
    let truth = off_mount(&nominal, 0.1, -0.02, 0.03);
    let catalog = synthetic_catalog(&truth, 40, 20.0, (500.0, 5000.0), 7);
    let scene = s.scene(nominal.model.max_dn(), true);
    let frame = render_star_frame(&truth, &catalog, &scene, 11);
    let found = attitude_from_stars(&frame, &nominal, &catalog, 60.0).expect("stars found");
    eprintln!("{found:?}");
    // A 60 px window holds another star now and then (40 stars over the frame): at least 30
    // are found as themselves.
    assert!(found.stars_used >= 30, "{found:?}");
    for (got, want, sigma, name) in [
        (
            found.roll_rad,
            truth.mount.roll_rad,
            found.sigma_rad[0],
            "roll",
        ),
        (
            found.yaw_rad,
            truth.mount.yaw_rad,
            found.sigma_rad[1],
            "yaw",
        ),
        (
            found.tilt_rad,
            truth.mount.tilt_rad,
            found.sigma_rad[2],
            "tilt",
        ),
    ] {
        assert!(sigma > 0.0, "{name}");
        assert!(
            (got - want).abs() < 4.0 * sigma,
            "{name}: {got} against {want}, sigma {sigma}"
        );
    }
    assert!(found.sigma_rad[1].to_degrees() * 3600.0 < 0.5, "{found:?}");
    // The twist through the attitude found.
    let err = twist_error_after(&s, &truth, Some(&found), 5).expect("valid");
    eprintln!("twist error after the stars: {err} deg");
    assert!(err.abs() < 0.01, "{err}");
    let nominal_error = twist_error_after(&s, &truth, None, 5);
    assert!(
        nominal_error.as_ref().map_or(true, |e| e.abs() > 0.5),
        "{nominal_error:?}"
    );
}

/// A principal point 1 px to the right is, to the stars as to the blade, a yaw of -1/fx: the
/// attitude found through the nominal intrinsics carries it, and the twist after it is right.
#[test]
fn a_principal_point_off_is_found_as_the_yaw_that_the_twist_needs() {
    let s = Scenario::default();
    let nominal = s.mounted_camera().expect("camera");
    let mut truth = nominal.clone();
    truth.model.cx += 1.0;
    let catalog = synthetic_catalog(&truth, 40, 20.0, (500.0, 5000.0), 8);
    let scene = s.scene(nominal.model.max_dn(), true);
    let frame = render_star_frame(&truth, &catalog, &scene, 12);
    let found = attitude_from_stars(&frame, &nominal, &catalog, 30.0).expect("stars found");
    let expected_yaw = -(1.0 / nominal.model.fx).atan();
    assert!(
        (found.yaw_rad - expected_yaw).abs() < 0.05 * expected_yaw.abs(),
        "yaw {} against {expected_yaw}",
        found.yaw_rad
    );
    let err = twist_error_after(&s, &truth, Some(&found), 6).expect("valid");
    assert!(err.abs() < 0.01, "{err}");
}

/// Three stars do not make an attitude: the error says how many were found and needed.
#[test]
fn too_few_stars_is_an_error_that_counts_them() {
    let s = Scenario::default();
    let camera = s.mounted_camera().expect("camera");
    let catalog = synthetic_catalog(&camera, 3, 20.0, (2000.0, 3000.0), 9);
    let frame = render_star_frame(&camera, &catalog, &s.scene(camera.model.max_dn(), true), 1);
    let e = attitude_from_stars(&frame, &camera, &catalog, 20.0).expect_err("3 stars");
    assert_eq!(
        e,
        StarFailure::TooFewStars {
            found: 3,
            sought: 3,
            needed: 5
        }
    );
    assert!(e.to_string().contains("3 of 3"), "{e}");
}
