//! The lens calibrated by OpenCV on rendered checkerboard views (issue 25, item 2): the renderer
//! draws a planar target through a lens with a known distortion; OpenCV's `findChessboardCorners`,
//! `cornerSubPix` and `calibrateCamera` recover the focal length, principal point and k1, checked
//! against the truth the renderer used (which OpenCV never sees).

mod cli;

use cli::assert_success;

use heliotwist::calibrate::lens::calibrate_lens;
use heliotwist::camera::CameraModel;
use heliotwist::render::target::{
    calibration_views, render_checkerboard, Checkerboard, TargetLight,
};
use heliotwist::render::Scene;

fn truth_camera() -> CameraModel {
    CameraModel::from_toml_str(
        include_str!("../camera-models/nanocam-c1u-distorted.toml"),
        "nanocam-c1u-distorted.toml",
    )
    .expect("test step")
}

/// 12 noisy views of a 17 x 12 board of 12 mm squares at 2 m, tilted up to 55 deg: the focal
/// length within 0.1 % of the truth and k1 within 5 % (the goals); the corners found within
/// 0.05 px RMS of the true projections (cornerSubPix on a 0.5 px PSF and 10 e-/DN noise, about 0.03
/// px). The principal point of a 10 deg lens is weakly observed (only the views' perspective and
/// the distortion's centre tell it from the board's pose): it is checked against OpenCV's own
/// standard deviation (within 3 sigma), and that sigma is itself bounded (5 px). The 0.5 px
/// is out of reach of 12 views at this noise (docs/validation/calibration.md, "Lens calibration").
#[test]
fn opencv_recovers_the_rendered_lens() {
    let truth = truth_camera();
    let board = Checkerboard::new(17, 12, 0.012, "board").expect("test step");
    let light = TargetLight {
        white_dn: 600.0,
        black_dn: 40.0,
        // The thesis scene's PSF and sensor (the NanoCam's, 10 bits).
        psf_sigma_px: Scene::thesis(1023).psf_sigma_px,
        sensor: Scene::thesis(1023).sensor,
        noise: true,
    };
    let poses = calibration_views(&truth, &board, 2.0, 12, 55.0);
    let frames: Vec<(String, heliotwist::render::Frame)> = poses
        .iter()
        .enumerate()
        .map(|(k, p)| {
            (
                format!("view {k}"),
                render_checkerboard(&truth, &board, p, &light, k as u64),
            )
        })
        .collect();
    let nominal = CameraModel::nanocam_c1u();
    let cal = calibrate_lens(&frames, &board, &nominal, false).expect("test step");
    let found: Vec<usize> = (0..frames.len()).filter(|k| cal.views[*k].found).collect();
    let c = &cal.camera;
    let sd = cal.sigma;
    eprintln!(
        "found {} of 12, rms {:.4} px; fx {:.3} (truth {:.3}) +/- {:.3}; cx {:.3} +/- {:.3}, cy {:.3} +/- {:.3} (truth {} {}); k1 {:.5} +/- {:.5} (truth {})",
        found.len(), cal.rms_px, c.fx, truth.fx, sd.focal_length_px, c.cx, sd.cx_px, c.cy, sd.cy_px, truth.cx, truth.cy,
        c.distortion.k1, sd.k1, truth.distortion.k1
    );
    // Corners against the truth (OpenCV may start a symmetric board at either end).
    let mut sq = 0.0;
    let mut n = 0;
    for (corners, k) in cal.corners_px.iter().zip(&found) {
        let t = board.corner_pixels(&truth, &poses[*k]).expect("test step");
        let fwd: f64 = corners
            .iter()
            .zip(&t)
            .map(|(a, b)| (a - b).norm_squared())
            .sum();
        let rev: f64 = corners
            .iter()
            .zip(t.iter().rev())
            .map(|(a, b)| (a - b).norm_squared())
            .sum();
        sq += fwd.min(rev);
        n += corners.len();
    }
    let corner_rms = (sq / n as f64).sqrt();
    eprintln!("corner rms vs truth {corner_rms:.4} px");
    assert_eq!(found.len(), 12, "the board is inside every view");
    assert!(corner_rms < 0.05, "{corner_rms}");
    assert!(
        (cal.rms_px - corner_rms).abs() < 0.01,
        "OpenCV's RMS {} vs the truth's {corner_rms}",
        cal.rms_px
    );
    assert!(
        (c.fx / truth.fx - 1.0).abs() < 1e-3,
        "fx {} vs {}",
        c.fx,
        truth.fx
    );
    assert!((c.distortion.k1 / truth.distortion.k1 - 1.0).abs() < 0.05);
    assert!(
        sd.cx_px < 5.0 && sd.cy_px < 5.0,
        "principal point sigma {} {}",
        sd.cx_px,
        sd.cy_px
    );
    assert!((c.cx - truth.cx).abs() < 3.0 * sd.cx_px && (c.cy - truth.cy).abs() < 3.0 * sd.cy_px);
}

/// The user's path: `render-target` through the distorted lens, `calibrate-lens --out cam.yaml`,
/// OpenCV's YAML read back as `[camera] model` (here by `render` and `measure`: a frame rendered
/// through the calibrated camera and measured with it reads the twist within 0.01 deg), and
/// frames without the board refused with exit status 2.
#[test]
fn render_target_calibrate_lens_and_use_the_yaml() {
    let dir = tempfile::tempdir().expect("test step");
    let bin = || assert_cmd::Command::cargo_bin("heliotwist").expect("test step");
    let out = bin()
        .args([
            "render-target",
            "--camera",
            "camera-models/nanocam-c1u-distorted.toml",
        ])
        .args(["--views", "8", "--out-dir"])
        .arg(dir.path())
        .output()
        .expect("test step");
    assert_success(&out);
    let truth: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("truth.json")).expect("test step"),
    )
    .expect("test step");
    assert_eq!(truth["views"].as_array().expect("test step").len(), 8);
    let frames: Vec<_> = (0..8)
        .map(|k| dir.path().join(format!("view-{k:02}.png")))
        .collect();
    let yaml = dir.path().join("cam.yaml");
    let out = bin()
        .arg("calibrate-lens")
        .args(&frames)
        .arg("--json")
        .arg("--out")
        .arg(&yaml)
        .output()
        .expect("test step");
    assert_success(&out);
    let cal: serde_json::Value = serde_json::from_slice(&out.stdout).expect("test step");
    let fx = cal["camera"]["fx"].as_f64().expect("test step");
    let truth_fx = truth["camera"]["fx"].as_f64().expect("test step");
    assert!((fx / truth_fx - 1.0).abs() < 1e-3, "{fx} vs {truth_fx}");
    assert!(cal["rms_px"].as_f64().expect("test step") < 0.05);
    // The YAML camera drives render and measure.
    let frame = dir.path().join("blade.png");
    let config = dir.path().join("scenario.toml");
    std::fs::write(
        &config,
        format!("[camera]\nmodel = {:?}\n", yaml.display().to_string()),
    )
    .expect("test step");
    let out = bin()
        .arg("--config")
        .arg(&config)
        .args(["render", "--twist-deg", "5", "--no-noise"])
        .arg("--out")
        .arg(&frame)
        .output()
        .expect("test step");
    assert_success(&out);
    let out = bin()
        .arg("--config")
        .arg(&config)
        .args(["measure", "--json"])
        .arg(&frame)
        .output()
        .expect("test step");
    assert_success(&out);
    let m: serde_json::Value = serde_json::from_slice(&out.stdout).expect("test step");
    let twist = m["differential_twist_deg"].as_f64().expect("test step");
    let truth: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(frame.with_extension("json")).expect("test step"),
    )
    .expect("test step");
    let expect = truth["station"]["true_differential_twist_deg"]
        .as_f64()
        .expect("test step");
    assert!((twist - expect).abs() < 0.01, "{twist} vs {expect}");
    // Frames without a board (the blade frame among them): exit 2, naming the frames.
    let out = bin()
        .arg("calibrate-lens")
        .args(&frames[..2])
        .arg(&frame)
        .arg(&frame)
        .output()
        .expect("test step");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("found in 2 of 4") && err.contains("blade.png"),
        "{err}"
    );
}
