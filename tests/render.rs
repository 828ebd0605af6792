//! Synthetic frames against independent values: exact edge placement, the noise model's moments,
//! determinism, the truth file against OpenCV's projection, bad input, and golden images in
//! `synthetic-data/` (`REGENERATE=1 cargo test --release --test render` rewrites them).

use std::path::Path;

use heliotwist::cv::project_points_px;
use heliotwist::geometry::TwistProfile;
use heliotwist::render::noise::{Rng, SensorNoise};
use heliotwist::render::raster::Coverage;
use heliotwist::render::truth::FrameTruth;
use heliotwist::render::{blur, render_frame, Frame};
use heliotwist::scenario::Scenario;
use nalgebra::{Isometry3, Matrix3, Point2, Rotation3, Translation3, UnitQuaternion, Vector3};

/// A straight edge at a known sub-pixel position, rasterised with exact coverage and blurred by the
/// 0.5 px PSF: along every row, sum_i f_i over a window equals (window end - edge position) for an
/// area-sampled step, and the symmetric PSF preserves the sum, so the edge is recovered from the
/// noiseless profile. Required: 0.01 px; measured: < 1e-9 px.
#[test]
fn straight_edge_recovered_to_a_hundredth_of_a_pixel() {
    let (w, h) = (40usize, 30usize);
    for (x_edge, slope) in [(17.3, 0.0), (20.125, 0.05), (11.77, -0.2)] {
        // Half-plane x > x_edge + slope * (y - 15), as a big quadrilateral.
        let x_at = |y: f64| x_edge + slope * (y - 15.0);
        let poly = [
            Point2::new(x_at(-50.0), -50.0),
            Point2::new(200.0, -50.0),
            Point2::new(200.0, 100.0),
            Point2::new(x_at(100.0), 100.0),
        ];
        let mut c = Coverage::new(0, 0, w, h);
        c.add_polygon(&poly);
        let profile = blur(&c.resolve(), w, h, 0.5, 2);
        for row in 5..25 {
            // Columns 3..37 hold the whole transition; pixel c spans [c - 0.5, c + 0.5].
            let (c0, c1) = (3usize, 37usize);
            let sum: f64 = (c0..c1).map(|c| profile[row * w + c]).sum();
            let recovered = (c1 as f64 - 0.5) - sum;
            let truth = x_at(row as f64);
            assert!(
                (recovered - truth).abs() < 0.01,
                "row {row}: {recovered} vs {truth}"
            );
        }
    }
}

/// The sensor model's moments: a pixel at signal S has mean dark + S and variance S / gain + read^2
/// + 1/12 (rounding, Sheppard's correction). 200 000 draws: mean within 0.05 DN, variance within 2 %.
#[test]
fn noise_mean_and_variance_match_the_model() {
    let s = SensorNoise {
        gain_e_per_dn: 10.0,
        read_noise_dn: 2.0,
        dark_offset_dn: 20.0,
        max_dn: 1023,
    };
    let mut rng = Rng::new(99);
    for signal in [0.0, 580.0, 880.0] {
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| s.sample(signal, &mut rng) as f64).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        let model_var = signal / 10.0 + 4.0 + 1.0 / 12.0;
        assert!(
            (mean - (20.0 + signal)).abs() < 0.05,
            "S={signal}: mean {mean}"
        );
        assert!(
            (var / model_var - 1.0).abs() < 0.02,
            "S={signal}: var {var} vs {model_var}"
        );
    }
}

fn default_frame(seed: u64, twist_deg: f64) -> (Frame, FrameTruth) {
    let s = Scenario::default();
    let camera = s.mounted_camera().expect("camera");
    let scene = s.scene(1023, true);
    let blade = s.deformed_blade(TwistProfile::Collective, twist_deg.to_radians());
    let frame = render_frame(&camera, &blade, &scene, s.station_m(), seed);
    let truth = FrameTruth::new(
        &camera,
        &blade,
        &scene,
        s.station_m(),
        seed,
        "f.png",
        "test",
    );
    (frame, truth)
}

/// The sky of a rendered frame (the top 500 rows, far from the blade) has the dark level's moments:
/// mean 20 DN, variance 4 + 1/12 DN^2, within 1 %.
#[test]
fn rendered_sky_has_the_dark_moments() {
    let (frame, _) = default_frame(5, 10.0);
    let px: Vec<f64> = frame.as_raw()[..2048 * 500]
        .iter()
        .map(|&v| v as f64)
        .collect();
    let n = px.len() as f64;
    let mean = px.iter().sum::<f64>() / n;
    let var = px.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    assert!((mean - 20.0).abs() < 0.01, "{mean}");
    assert!((var / (4.0 + 1.0 / 12.0) - 1.0).abs() < 0.01, "{var}");
}

/// The blade is where the truth says: mid-chord at the station the frame reads the membrane (580 DN
/// above the 20 DN dark level, within 5 noise sigma), and 4 px outside each edge it reads sky.
#[test]
fn blade_appears_where_the_truth_says() {
    let (frame, truth) = default_frame(3, 10.0);
    let [le, te] = truth.station.edges.both().expect("in view");
    let at = |u: f64, v: f64| frame.get_pixel(u.round() as u32, v.round() as u32).0[0] as f64;
    let mid = at(0.5 * (le[0] + te[0]), 0.5 * (le[1] + te[1]) + 6.0);
    assert!(
        (mid - 600.0).abs() < 5.0 * (58.0f64 + 4.0).sqrt(),
        "membrane {mid}"
    );
    let dir = [le[0] - te[0], le[1] - te[1]];
    let n = (dir[0] * dir[0] + dir[1] * dir[1]).sqrt();
    let outside_le = at(le[0] + 4.0 * dir[0] / n, le[1] + 4.0 * dir[1] / n);
    let outside_te = at(te[0] - 4.0 * dir[0] / n, te[1] - 4.0 * dir[1] / n);
    assert!(
        outside_le < 35.0 && outside_te < 35.0,
        "sky {outside_le} {outside_te}"
    );
}

#[test]
fn same_seed_same_bytes() {
    let (a, _) = default_frame(42, 20.0);
    let (b, _) = default_frame(42, 20.0);
    let (c, _) = default_frame(43, 20.0);
    assert_eq!(a.as_raw(), b.as_raw());
    assert_ne!(a.as_raw(), c.as_raw());
}

/// The truth file's station pixels, re-projected by OpenCV from the truth file's own K, R and t,
/// agree to 1e-6 px: the file is self-consistent for a user who never touches heliotwist's code.
#[test]
fn truth_agrees_with_opencv_projection() {
    let (_, truth) = default_frame(1, 30.0);
    let s = Scenario::default();
    let blade = s.deformed_blade(TwistProfile::Collective, 30f64.to_radians());
    let edges = blade.edges_at(truth.station.span_m);
    let r = Matrix3::from_row_slice(&truth.cam_r_b2c);
    let t = Vector3::from_row_slice(&truth.cam_t_b2c_m);
    let pose = Isometry3::from_parts(
        Translation3::from(t),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
    );
    let mut cam = s.mounted_camera().expect("camera").model;
    cam.fx = truth.cam_k[0];
    cam.fy = truth.cam_k[4];
    cam.cx = truth.cam_k[2];
    cam.cy = truth.cam_k[5];
    let px = project_points_px(
        &[edges.leading, edges.trailing],
        &pose,
        &cam.k_matrix(),
        &cam.distortion.to_opencv(),
    )
    .expect("opencv");
    let [le_t, te_t] = truth.station.edges.both().expect("in view");
    assert!((px[0] - le_t).norm() < 1e-6);
    assert!((px[1] - te_t).norm() < 1e-6);
    // And the truth's differential twist is the collective profile 30 (2 xi - xi^2) itself at
    // 52.63 m, between the 51-element geometry's rungs 13 and 14: the smooth interpolation through
    // the rungs holds a quadratic exactly (a straight line between them would be 0.0028 deg low).
    let xi = truth.station.span_m / 200.0;
    let expected = 30.0 * (2.0 * xi - xi * xi);
    assert!((truth.station.true_differential_twist_deg - expected).abs() < 1e-9);
}

/// Golden images: fresh renders of the committed sample (synthetic-data/) agree within 1 DN at every
/// pixel (floating-point order can move a rounding by one count) and exactly at 99.99 % of them.
#[test]
fn golden_images_match_synthetic_data() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("synthetic-data");
    let cases = heliotwist::experiment::dataset::sample_cases();
    let regenerate = std::env::var("REGENERATE").is_ok_and(|v| v == "1");
    for case in &cases {
        let (frame, truth) = heliotwist::experiment::dataset::render_sample(case).expect("renders");
        let png = dir.join(&case.name).with_extension("png");
        let json = dir.join(&case.name).with_extension("json");
        if regenerate {
            heliotwist::render::truth::write_frame(&frame, &truth, &png, &json).expect("write");
            continue;
        }
        let golden = image::open(&png)
            .expect("golden frame (REGENERATE=1 to create)")
            .into_luma16();
        assert_eq!(golden.dimensions(), frame.dimensions());
        let mut differ = 0usize;
        for (a, b) in golden.as_raw().iter().zip(frame.as_raw()) {
            let d = (*a as i32 - *b as i32).abs();
            assert!(d <= 1, "{}: pixel differs by {d} DN", case.name);
            differ += (d > 0) as usize;
        }
        assert!(
            differ * 10_000 <= frame.as_raw().len(),
            "{}: {differ} pixels differ",
            case.name
        );
        let golden_truth: FrameTruth =
            serde_json::from_str(&std::fs::read_to_string(&json).expect("truth")).expect("parses");
        assert!(
            (golden_truth.station.true_differential_twist_rad
                - truth.station.true_differential_twist_rad)
                .abs()
                < 1e-12
        );
    }
}

/// A window rendered alone equals that window of the full frame, byte for byte: several seeds,
/// twist states (to +/-30 deg), PSFs, star fields, edge tapes and a scallop, the lens focused at
/// infinity and at 30 m (each pixel's own defocus), windows on the station, across the blade's edge, in a
/// corner of sky and over the frame's border (the noise is counter-based; the coverage is exact in
/// any window).
#[test]
fn a_window_equals_the_crop_of_the_full_frame() {
    use heliotwist::render::{Rect, Renderer};
    let s = Scenario::default();
    let camera = s.mounted_camera().expect("camera");
    let (w, h) = (camera.model.width_px, camera.model.height_px);
    let rects = [
        Rect {
            x0: 900,
            y0: 700,
            width: 300,
            height: 250,
        },
        Rect {
            x0: 0,
            y0: 0,
            width: 64,
            height: 48,
        },
        Rect {
            x0: 1000,
            y0: 1400,
            width: 400,
            height: 136,
        },
        Rect {
            x0: 2000,
            y0: 1500,
            width: 100,
            height: 100,
        },
        Rect {
            x0: 0,
            y0: 600,
            width: 2048,
            height: 7,
        },
    ];
    let mut renderer = Renderer::new();
    // (seed, twist deg, profile, PSF px, stars, edge tapes and a scallop, 1 / focus m)
    for (seed, twist, profile, psf, stars, taped, focus) in [
        (
            1u64,
            5.0,
            TwistProfile::Collective,
            0.5,
            0usize,
            false,
            None,
        ),
        (7, 20.0, TwistProfile::Collective, 1.5, 40, false, None),
        (12_345, -10.0, TwistProfile::Cyclic, 0.5, 10, false, None),
        (99, 30.0, TwistProfile::Cyclic, 1.0, 20, true, None),
        (5, -30.0, TwistProfile::Collective, 0.5, 0, true, None),
        (3, 12.0, TwistProfile::Collective, 0.5, 0, false, Some(0.0)),
        (
            4,
            -15.0,
            TwistProfile::Cyclic,
            0.5,
            5,
            true,
            Some(1.0 / 30.0),
        ),
    ] {
        let mut scene = s.scene(camera.model.max_dn(), true);
        scene.aperture = focus.map(|f| heliotwist::render::Aperture {
            f_number: 1.9,
            focus_per_m: f,
            wavelength_nm: 550.0,
        });
        scene.psf_sigma_px = psf;
        scene.stars = stars;
        if taped {
            scene.edge_tape_width_m = 0.05;
            scene.edge_scallop_m = 0.01;
        }
        let blade = s.deformed_blade(profile, f64::to_radians(twist));
        let full = render_frame(&camera, &blade, &scene, s.station_m(), seed);
        // Each rectangle alone, then two at once (the loop's two edge windows: one outline, two
        // clips; the second pair overlaps).
        let mut sets: Vec<Vec<Rect>> = rects.iter().map(|r| vec![*r]).collect();
        sets.push(vec![rects[0], rects[2]]);
        sets.push(vec![
            rects[0],
            Rect {
                x0: 1100,
                y0: 650,
                width: 200,
                height: 400,
            },
        ]);
        for set in sets {
            let mut win = Frame::new(w, h);
            renderer.render_window_into(
                &camera,
                &blade,
                &scene,
                s.station_m(),
                seed,
                &set,
                &mut win,
            );
            let clipped: Vec<Rect> = set.iter().map(|r| r.clipped(w, h)).collect();
            let held = |u: u32, v: u32| clipped.iter().any(|r| r.contains(u as f64, v as f64));
            let (mut differ, mut written_outside) = (0, 0);
            for v in 0..h {
                for u in 0..w {
                    if held(u, v) {
                        differ += (win.get_pixel(u, v) != full.get_pixel(u, v)) as usize;
                    } else {
                        // Outside the windows nothing was written.
                        written_outside += (win.get_pixel(u, v)[0] != 0) as usize;
                    }
                }
            }
            assert_eq!(differ, 0, "seed {seed}, twist {twist}, {set:?}");
            assert_eq!(written_outside, 0, "seed {seed}, twist {twist}, {set:?}");
        }
    }
}

/// A dataset is the same whatever the thread count: 6 frames on one thread and on two give the same
/// manifest and byte-identical frame and truth files (each frame is a pure function of its seed).
#[test]
fn dataset_is_the_same_on_one_thread_and_two() {
    use heliotwist::experiment::dataset::generate;
    let s = Scenario::default();
    let dir = tempfile::tempdir().expect("dir");
    let run = |threads: usize, name: &str| {
        let out = dir.path().join(name);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        let manifest = pool
            .install(|| generate(&s, 6, &out, 40, &|_| {}))
            .expect("generates");
        (out, manifest)
    };
    let (one, m1) = run(1, "one");
    let (two, m2) = run(2, "two");
    assert_eq!(
        serde_json::to_string(&m1).expect("json"),
        serde_json::to_string(&m2).expect("json")
    );
    for e in &m1.frames {
        for file in [&e.image, &e.truth] {
            let a = std::fs::read(one.join(file)).expect("read");
            let b = std::fs::read(two.join(file)).expect("read");
            assert!(a == b, "{file} differs");
        }
    }
}
