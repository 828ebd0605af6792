//! The `heliotwist` binary as a user meets it: `render`, `dataset`, `measure`, `calibrate` and
//! `calibrate-stars`: frames, truth and fragments.

mod cli;

use cli::{assert_exit, assert_success, heliotwist, run_with, scenario_file};

#[test]
fn render_writes_frame_and_truth() {
    let dir = tempfile::tempdir().expect("dir");
    let png = dir.path().join("f.png");
    render_cyclic(15.0, 3, &png);
    let img = image::open(&png).expect("png").into_luma16();
    assert_eq!(img.dimensions(), (2048, 1536));
    assert!(img.as_raw().iter().all(|&v| v <= 1023), "10-bit values");
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("f.json")).expect("truth"))
            .expect("JSON");
    assert_eq!(truth["format"], "heliotwist-frame-truth/1");
    assert_eq!(truth["seed"], 3);
}

/// Bad input: a missing directory, zero or negative exposure, a state file of the wrong length.
/// Each exits 2 and leaves nothing behind.
#[test]
fn render_bad_input_writes_nothing() {
    let dir = tempfile::tempdir().expect("dir");
    let png = dir.path().join("f.png");
    let state = dir.path().join("state.json");
    std::fs::write(&state, r#"{"rung_angle_rad": [0.0, 0.1, 0.2]}"#).expect("write");
    let cases: Vec<(Option<&str>, Vec<String>, &str)> = vec![
        (
            None,
            vec!["--out".into(), "/nonexistent/dir/f.png".into()],
            "does not exist",
        ),
        (
            Some("[render]\nexposure_ms = 0.0\n"),
            vec!["--out".into(), png.display().to_string()],
            "render.exposure_ms",
        ),
        (
            Some("[render]\nexposure_ms = -5.0\n"),
            vec!["--out".into(), png.display().to_string()],
            "render.exposure_ms",
        ),
        (
            None,
            vec![
                "--state".into(),
                state.display().to_string(),
                "--out".into(),
                png.display().to_string(),
            ],
            "3 values",
        ),
    ];
    for (config, args, needle) in cases {
        let mut cmd = heliotwist();
        let f;
        if let Some(text) = config {
            f = scenario_file(text);
            cmd.arg("--config").arg(f.path());
        }
        let out = cmd.arg("render").args(&args).output().expect("runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{needle}: {err}");
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .expect("dir")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(left.len(), 1, "only the state file should exist: {left:?}");
    }
}

#[test]
fn dataset_writes_manifest_and_refuses_to_overwrite() {
    let dir = tempfile::tempdir().expect("dir");
    let out_dir = dir.path().join("ds");
    let out = heliotwist()
        .args(["dataset", "--count", "3", "--seed", "10", "--out"])
        .arg(&out_dir)
        .output()
        .expect("runs");
    assert_success(&out);
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out_dir.join("manifest.json")).expect("manifest"),
    )
    .expect("JSON");
    let frames = manifest["frames"].as_array().expect("frames");
    assert_eq!(frames.len(), 3);
    for f in frames {
        assert!(out_dir.join(f["image"].as_str().expect("name")).exists());
        let a = f["amplitude_deg"].as_f64().expect("number");
        assert!((-45.0..=45.0).contains(&a));
    }
    let again = heliotwist()
        .args(["dataset", "--count", "1", "--out"])
        .arg(&out_dir)
        .output()
        .expect("runs");
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("not empty"));
}

/// `measure --json` with a truth file gives the documented keys and an error far below the
/// one-pixel 0.71 deg; `--rrd` writes the frame with the detected and true edges.
#[test]
fn measure_json_keys_error_and_rrd() {
    let dir = tempfile::tempdir().expect("dir");
    let png = dir.path().join("f.png");
    render_cyclic(-12.0, 5, &png);
    let rrd = dir.path().join("m.rrd");
    let out = heliotwist()
        .arg("measure")
        .arg(&png)
        .arg("--truth")
        .arg(dir.path().join("f.json"))
        .arg("--json")
        .arg("--rrd")
        .arg(&rrd)
        .output()
        .expect("runs");
    assert_success(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["valid"], true);
    for key in [
        "differential_twist_deg",
        "station_m",
        "true_differential_twist_deg",
        "error_deg",
    ] {
        assert!(v[key].is_number(), "{key}");
    }
    assert!(v["error_deg"].as_f64().expect("number").abs() < 0.05);
    let summary = heliotwist::viz::rerun_adapter::read_rrd(&rrd).expect("decodes");
    for e in [
        "/world/camera/image/frame",
        "/world/camera/image/detected_edges",
        "/world/camera/image/true_edges",
    ] {
        assert!(summary.chunks_per_entity.contains_key(e), "{e}");
    }
    let bad = dir.path().join("bad.png");
    std::fs::write(&bad, b"garbage").expect("write");
    assert_exit(heliotwist().arg("measure").arg(&bad), 2);
}

/// `calibrate` on a frame rendered with a 0.2 deg roll writes a fragment that `--config` takes,
/// and with it `measure` of a twisted frame from the same mount is within 0.02 deg of the truth
/// (without it, -0.94 deg).
#[test]
fn calibrate_writes_a_fragment_that_measure_uses() {
    let dir = tempfile::tempdir().expect("dir");
    let rolled = scenario_file("[camera]\nroll_deg = 0.2\n");
    let render = |twist: &str, name: &str| {
        let out = heliotwist()
            .arg("--config")
            .arg(rolled.path())
            .args(["render", "--twist-deg", twist, "--out"])
            .arg(dir.path().join(name))
            .output()
            .expect("runs");
        assert_success(&out);
    };
    render("0", "flat.png");
    render("15", "twisted.png");
    let cal = dir.path().join("cal.toml");
    let out = heliotwist()
        .arg("calibrate")
        .arg(dir.path().join("flat.png"))
        .args(["--json", "--out"])
        .arg(&cal)
        .output()
        .expect("runs");
    assert_success(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert!((v["roll_deg"].as_f64().expect("roll") - 0.2).abs() < 0.005);
    let out = heliotwist()
        .arg("--config")
        .arg(&cal)
        .args(["measure", "--json", "--truth"])
        .arg(dir.path().join("twisted.json"))
        .arg(dir.path().join("twisted.png"))
        .output()
        .expect("runs");
    assert_success(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let error = v["error_deg"].as_f64().expect("error");
    assert!(error.abs() < 0.02, "{v}");
    // The fragment carries the fit's sigmas (and the principal point absorbed): the model's
    // share falls from the uncalibrated mount's ~0.9 deg to the calibration's, which still
    // covers the error.
    let text = std::fs::read_to_string(&cal).expect("fragment");
    assert!(text.contains("yaw_sigma_deg") && text.contains("principal_point_sigma_px = 0.0"));
    let total = v["total_sigma_deg"].as_f64().expect("total sigma");
    assert!(total < 0.02 && error.abs() <= 3.0 * total, "{v}");
    assert!(
        v["systematic_sigma_deg"].as_f64().expect("model share") > 0.0,
        "{v}"
    );
    let blank = dir.path().join("blank.png");
    image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_pixel(2048, 1536, image::Luma([20]))
        .save(&blank)
        .expect("save");
    assert_exit(heliotwist().arg("calibrate").arg(&blank), 2);
}

/// `render-stars` through a yawed and rolled mount, then `calibrate-stars` with the nominal one:
/// the angles within 4 of their sigmas, the fragment it writes makes `measure` right on a blade
/// frame of that mount (within the issue's 0.01 deg; without it, over a degree off), and a bad
/// flag or a missing catalog exits 2 naming it.
#[test]
fn calibrate_stars_writes_a_fragment_that_measure_uses() {
    let dir = tempfile::tempdir().expect("dir");
    let mount = scenario_file("[camera]\nroll_deg = 0.1\nyaw_deg = 0.02\n");
    let ok = |out: std::process::Output| {
        assert_success(&out);
        String::from_utf8_lossy(&out.stdout).to_string()
    };
    ok(heliotwist()
        .arg("--config")
        .arg(mount.path())
        .args(["render-stars", "--seed", "4", "--out"])
        .arg(dir.path().join("stars.png"))
        .output()
        .expect("runs"));
    let cal = dir.path().join("cal.toml");
    let json = ok(heliotwist()
        .arg("calibrate-stars")
        .arg(dir.path().join("stars.png"))
        .arg("--catalog")
        .arg(dir.path().join("stars.stars.json"))
        .args(["--json", "--out"])
        .arg(&cal)
        .output()
        .expect("runs"));
    let v: serde_json::Value = serde_json::from_str(&json).expect("json");
    let angle = |k: &str| v[k].as_f64().expect("angle").to_degrees();
    let sigma = |i: usize| v["sigma_rad"][i].as_f64().expect("sigma").to_degrees();
    assert!((angle("roll_rad") - 0.1).abs() < 4.0 * sigma(0), "{v}");
    assert!((angle("yaw_rad") - 0.02).abs() < 4.0 * sigma(1), "{v}");
    assert!((angle("tilt_rad") + 2.35).abs() < 4.0 * sigma(2), "{v}");
    ok(heliotwist()
        .arg("--config")
        .arg(mount.path())
        .args(["render", "--twist-deg", "10", "--out"])
        .arg(dir.path().join("b.png"))
        .output()
        .expect("runs"));
    let error = |config: &std::path::Path| {
        let out = ok(heliotwist()
            .arg("--config")
            .arg(config)
            .args(["measure", "--json", "--truth"])
            .arg(dir.path().join("b.json"))
            .arg(dir.path().join("b.png"))
            .output()
            .expect("runs"));
        let v: serde_json::Value = serde_json::from_str(&out).expect("json");
        v["error_deg"].as_f64()
    };
    let after = error(&cal).expect("valid after the stars");
    assert!(after.abs() < 0.01, "{after}");
    let nominal = scenario_file("");
    assert!(error(nominal.path()).is_none_or(|e| e.abs() > 0.5));
    let (code, err) = run_with("", &["render-stars", "--count", "2", "--out", "x.png"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--count") && err.contains("5 to 10000"),
        "{err}"
    );
    let (code, err) = run_with(
        "",
        &[
            "calibrate-stars",
            "x.png",
            "--catalog",
            "/nonexistent/c.json",
        ],
    );
    assert_eq!(code, 2, "{err}");
}

/// `heliotwist render` of a cyclic profile of `twist_deg` with `seed` to `png` (and its truth
/// beside it), checked to succeed.
fn render_cyclic(twist_deg: f64, seed: u64, png: &std::path::Path) {
    let (twist, seed) = (twist_deg.to_string(), seed.to_string());
    assert_success(
        &heliotwist()
            .args(["render", "--twist-deg", &twist, "--profile", "cyclic"])
            .args(["--seed", &seed, "--out"])
            .arg(png)
            .output()
            .expect("runs"),
    );
}
