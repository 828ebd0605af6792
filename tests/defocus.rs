//! The lens's depth of field (`[camera] focus_distance_m`, `render::defocus`) against values the
//! project did not make: the thin-lens blur written out by hand in the issue that asked for it,
//! the disc's own second moment read off a rendered edge, and the scenario's keys.

use heliotwist::geometry::TwistProfile;
use heliotwist::render::{render_signal, Aperture, Scene};
use heliotwist::scenario::Scenario;

fn with_focus(focus: &str) -> Scenario {
    Scenario::from_toml_str(&format!("[camera]\nfocus_distance_m = {focus}\n")).expect("scenario")
}

/// The blur disc's diameter `b = (f^2 / N) |1/z - 1/z_f|` over the 3.1 um pixel, as the issue's
/// table gives it by hand for the 35 mm f/1.9 lens (to its rounding, 0.05 px, and 0.01 px more
/// for its inputs' own rounding: 0.06 px; 0.5 px for the two-digit entries; ours gives 1.849 px for
/// its 1.9 at 72 / 200 m): focused at infinity 26 / 4.0 / 1.8 / 1.0 px at 8 / 52.6 / 115.8 / 200 m, at
/// 52.6 m 22 / 0 / 2.2 / 2.9 px, at 72 m 23 / 1.1 / 1.1 / 1.9 px; the hyperfocal distance about
/// 208 m and the diffraction core about 0.14 px at 550 nm.
#[test]
fn the_blur_disc_is_the_thin_lens_formula() {
    let camera = Scenario::default().mounted_camera().expect("camera");
    let m = &camera.model;
    let lens = |focus_m: f64| Aperture {
        f_number: 1.9,
        focus_per_m: if focus_m.is_finite() {
            1.0 / focus_m
        } else {
            0.0
        },
        wavelength_nm: 550.0,
    };
    let ranges = [8.0, 52.6, 115.8, 200.0];
    for (focus, table, tol) in [
        (
            f64::INFINITY,
            [26.0, 4.0, 1.8, 1.0],
            [0.5, 0.06, 0.06, 0.06],
        ),
        (52.6, [22.0, 0.0, 2.2, 2.9], [0.5, 0.06, 0.06, 0.06]),
        (72.0, [23.0, 1.1, 1.1, 1.9], [0.5, 0.06, 0.06, 0.06]),
    ] {
        for ((z, b), t) in ranges.iter().zip(table).zip(tol) {
            let ours = 2.0 * lens(focus).disc_radius_px(m, *z);
            assert!(
                (ours - b).abs() <= t,
                "focus {focus} m, {z} m: {ours:.3} px against {b}"
            );
        }
    }
    let a = lens(f64::INFINITY);
    assert!(
        (a.hyperfocal_m(m) - 208.0).abs() < 1.0,
        "{}",
        a.hyperfocal_m(m)
    );
    assert!((a.diffraction_sigma_px(m) - 0.14).abs() < 0.005);
}

/// The rendered edge carries the disc: across the station's leading edge (focused at infinity
/// and at 30 m), the profile's second moment along the edge's normal exceeds the pinhole's (the
/// same Gaussian, no disc) by the disc's `R^2 / 4`, R from the lens formula at the edge's depth
/// along the optical axis: R within 3 % (the blur's change across the edge, the sampled
/// Gaussian's truncation and the profile's finite window are each below 1 %).
#[test]
fn a_rendered_edge_carries_the_disc_of_its_depth() {
    for focus in ["\"infinity\"", "30"] {
        let s = with_focus(focus);
        let camera = s.mounted_camera().expect("camera");
        let blade = s.deformed_blade(TwistProfile::Collective, 0.0);
        let station = s.station_m();
        let scene = s.scene(camera.model.max_dn(), false);
        let aperture = scene.aperture.expect("an aperture");
        let pinhole = Scene {
            aperture: None,
            psf_sigma_px: scene.gaussian_sigma_px(&camera.model),
            ..scene
        };
        // The leading edge at the station: its pixel, tangent, and depth along the axis.
        let half = blade.chord_m / 2.0;
        let p = |r: f64| {
            camera
                .pixel_from_blade_unbounded(&blade.point_in_blade(r, half))
                .expect("pixel")
        };
        let (a, b) = (p(station - 1.0), p(station + 1.0));
        let t = (b - a).normalize();
        let nx = t.y.abs();
        let q = p(station);
        let depth = camera
            .mount
            .point_in_camera(&blade.point_in_blade(station, half))
            .z;
        let expected = aperture.disc_radius_px(&camera.model, depth);
        let row_variance = |scene: &Scene| {
            let w = render_signal(&camera, &blade, scene, station).expect("signal");
            let v = q.y.round() as i64;
            let row = (v - w.y0) as usize;
            let line = &w.signal[row * w.width..(row + 1) * w.width];
            // The edge's own crossing, +/- 25 px: the profile's derivative as a distribution.
            let c = (q.x.round() as i64 - w.x0) as usize;
            let (lo, hi) = (c - 25, c + 25);
            let d: Vec<f64> = (lo..hi).map(|i| line[i + 1] - line[i]).collect();
            let total: f64 = d.iter().sum();
            let mean: f64 = d.iter().enumerate().map(|(i, x)| i as f64 * x).sum::<f64>() / total;
            d.iter()
                .enumerate()
                .map(|(i, x)| (i as f64 - mean).powi(2) * x)
                .sum::<f64>()
                / total
        };
        let extra = (row_variance(&scene) - row_variance(&pinhole)) * nx * nx;
        let measured = 2.0 * extra.sqrt();
        assert!(
            (measured / expected - 1.0).abs() < 0.03,
            "focus {focus}: the edge's disc {measured:.3} px against {expected:.3} px at {depth:.2} m"
        );
    }
}

/// The scenario's keys: "infinity" and metres parse, the f-number comes from the camera file
/// (1.9 for the 35 mm lens, 2.2 for the 70 mm) unless `[camera] f_number` says otherwise, no focus
/// is a pinhole (today's frames), and bad values name the key.
#[test]
fn the_focus_keys_parse_and_refuse_what_they_must() {
    assert_eq!(Scenario::default().scene(1023, true).aperture, None);
    let inf = with_focus("\"infinity\"").aperture().expect("aperture");
    assert_eq!(
        (inf.f_number, inf.focus_per_m, inf.wavelength_nm),
        (1.9, 0.0, 550.0)
    );
    let near = with_focus("72").aperture().expect("aperture");
    assert!((near.focus_per_m - 1.0 / 72.0).abs() < 1e-15);
    let long = Scenario::from_toml_str(
        "[camera]\nmodel = \"camera-models/nanocam-c1u-70mm.toml\"\ntilt_deg = -0.5\nfocus_distance_m = 100\n",
    )
    .expect("scenario");
    assert_eq!(long.aperture().expect("aperture").f_number, 2.2);
    let told = Scenario::from_toml_str("[camera]\nfocus_distance_m = 50.0\nf_number = 4.0\n")
        .expect("scenario");
    assert_eq!(told.aperture().expect("aperture").f_number, 4.0);
    for (text, key) in [
        (
            "[camera]\nfocus_distance_m = -3\n",
            "camera.focus_distance_m",
        ),
        (
            "[camera]\nfocus_distance_m = \"near\"\n",
            "focus_distance_m",
        ),
        (
            "[camera]\nfocus_distance_m = 50\nf_number = 0.1\n",
            "camera.f_number",
        ),
        (
            "[camera]\nfocus_distance_m = 50\n[render]\npsf_sigma_px = 0.1\n",
            "render.psf_sigma_px",
        ),
        (
            "[camera]\nfocus_distance_m = 50\nwavelength_nm = 50\n",
            "camera.wavelength_nm",
        ),
    ] {
        let err = Scenario::from_toml_str(text).expect_err(text).to_string();
        assert!(err.contains(key), "{text}: {err}");
    }
}

/// `calibrate` on a settled frame of a camera off by roll 0.1 deg, yaw 0.02 deg and tilt 0.03 deg,
/// the lens focused at 30 m, 60 m and infinity (the near blade's disc 5 to 26 px): the mount
/// within 0.01 deg of the truth (measured: 0.0003-0.0030 deg). The row locator of a sharp edge
/// (the gradient's peak) does not converge on these frames (residual 2.8-4.6 px); the centroid,
/// less what it reads off the model's own render, does.
#[test]
fn calibrate_finds_the_mount_through_a_defocused_lens() {
    use heliotwist::calibrate::mount::MountCalibrator;
    for focus in ["30", "60", "\"infinity\""] {
        let told = with_focus(focus);
        let mut truth = told.clone();
        truth.camera.roll_deg = 0.1;
        truth.camera.yaw_deg = 0.02;
        truth.camera.tilt_deg = told.camera.tilt_deg + 0.03;
        let camera = truth.mounted_camera().expect("camera");
        let scene = truth.scene(camera.model.max_dn(), true);
        let blade = truth.deformed_blade(TwistProfile::Uniform, 0.0);
        let frame =
            heliotwist::render::render_frame(&camera, &blade, &scene, truth.station_m(), 11);
        let nominal = told.mounted_camera().expect("camera");
        let e = MountCalibrator::new(nominal, told.blade.chord_m, told.coning())
            .for_scene(
                &told.scene(camera.model.max_dn(), true),
                &told.blade_geometry(),
            )
            .estimate(&frame)
            .expect("calibrated");
        for (name, got, want) in [
            ("roll", e.roll_deg, truth.camera.roll_deg),
            ("yaw", e.yaw_deg, truth.camera.yaw_deg),
            ("tilt", e.tilt_deg, truth.camera.tilt_deg),
        ] {
            assert!(
                (got - want).abs() < 0.01,
                "focus {focus}: {name} {got:.5} against {want:.5}"
            );
        }
    }
}
