//! The roll table of docs/validation.md: frames rendered with the camera rolled on its mount,
//! the mount estimated from an untwisted frame (roll, yaw and tilt fitted, or the roll alone with
//! `--hold yaw,tilt`'s setting), and a twisted frame's error measured without and with each
//! calibration. Run: `cargo run --release --example roll_calibration`.
use heliotwist::calibrate::mount::{MountCalibrator, MountFit};
use heliotwist::geometry::TwistProfile;
use heliotwist::render::render_frame;
use heliotwist::scenario::Scenario;

fn main() {
    let s = Scenario::default();
    let calibrator = MountCalibrator::new(
        s.mounted_camera().expect("camera"),
        s.blade.chord_m,
        s.coning(),
    );
    let mut roll_only = calibrator.clone();
    roll_only.fit = MountFit {
        roll: true,
        yaw: false,
        tilt: false,
    };
    println!("| roll (deg) | estimated, whole mount (deg) | sigma | estimated, roll only (deg) | sigma | rows | twist error, uncalibrated (deg) | whole mount | roll only |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for roll in [0.0, 0.05, 0.1, 0.2, 0.5] {
        let mut rolled = s.clone();
        rolled.camera.roll_deg = roll;
        let camera = rolled.mounted_camera().expect("camera");
        let scene = rolled.scene(camera.model.max_dn(), true);
        let render = |deg: f64, seed| {
            let b = s.deformed_blade(TwistProfile::Collective, f64::to_radians(deg));
            (
                render_frame(&camera, &b, &scene, s.station_m(), seed),
                b.twist_at(s.station_m()),
            )
        };
        let (flat, _) = render(0.0, 21);
        let est = calibrator.estimate(&flat).expect("calibrates");
        let alone = roll_only.estimate(&flat).expect("calibrates");
        let mut errors = [0.0f64; 3];
        for (k, twist) in [-20.0, -5.0, 5.0, 20.0].into_iter().enumerate() {
            let (frame, truth) = render(twist, 30 + k as u64);
            let mounts = [
                (0.0, 0.0, s.camera.tilt_deg),
                (est.roll_deg, est.yaw_deg, est.tilt_deg),
                (alone.roll_deg, 0.0, s.camera.tilt_deg),
            ];
            for (i, (roll, yaw, tilt)) in mounts.into_iter().enumerate() {
                let mut c = s.clone();
                c.camera.roll_deg = roll;
                c.camera.yaw_deg = yaw;
                c.camera.tilt_deg = tilt;
                let m = c
                    .measurer()
                    .expect("measurer")
                    .measure(&frame, None)
                    .expect("valid");
                let e = (m.differential_twist_rad - truth).to_degrees();
                errors[i] = errors[i].max(e.abs());
            }
        }
        println!(
            "| {roll} | {:.5} | {:.5} | {:.5} | {:.5} | {} | {:.4} (max over 4 twists) | {:.4} | {:.4} |",
            est.roll_deg,
            est.roll_sigma_deg,
            alone.roll_deg,
            alone.roll_sigma_deg,
            est.rows,
            errors[0],
            errors[1],
            errors[2]
        );
    }
}
