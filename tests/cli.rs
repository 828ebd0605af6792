//! The `heliotwist` binary as a user meets it: outputs, JSON keys, and exit status 2 with a clear
//! message for each class of bad input.

use assert_cmd::Command;
use std::io::Write as _;

fn heliotwist() -> Command {
    Command::cargo_bin("heliotwist").expect("binary built")
}

fn scenario_file(text: &str) -> tempfile::NamedTempFile {
    let mut f = tempfile::Builder::new()
        .suffix(".toml")
        .tempfile()
        .expect("temp file");
    f.write_all(text.as_bytes()).expect("write");
    f
}

/// Run with a scenario and return (exit code, stderr).
fn run_with(text: &str, args: &[&str]) -> (i32, String) {
    let f = scenario_file(text);
    let out = heliotwist()
        .arg("--config")
        .arg(f.path())
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn modes_json_has_the_documented_keys() {
    let out = heliotwist()
        .args(["modes", "--json", "--count", "4"])
        .output()
        .expect("runs");
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["elements"], 19);
    assert!(
        (v["spin_rate_rad_s"].as_f64().expect("number") - std::f64::consts::PI / 90.0).abs()
            < 1e-12
    );
    for family in ["clamped_root_modes", "free_root_modes"] {
        let modes = v[family].as_array().expect("array");
        assert_eq!(modes.len(), 4);
        for key in ["mode", "freq_per_rev", "freq_hz", "damping_ratio"] {
            assert!(modes[0].get(key).is_some(), "{family}[0].{key} missing");
        }
    }
    assert_eq!(v["macneal_per_rev"].as_array().expect("array").len(), 4);
}

#[test]
fn modes_elements_and_tip_mass_flags() {
    let out = heliotwist()
        .args([
            "modes",
            "--json",
            "--elements",
            "1000",
            "--tip-mass",
            "0",
            "--count",
            "2",
        ])
        .output()
        .expect("runs");
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let f1 = v["clamped_root_modes"][0]["freq_per_rev"]
        .as_f64()
        .expect("number");
    assert!((f1 / 2f64.sqrt() - 1.0).abs() < 1e-3, "{f1}");
}

#[test]
fn modes_table_is_readable() {
    let out = heliotwist().arg("modes").output().expect("runs");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("clamped root") && text.contains("MacNeal") && text.contains("free root")
    );
}

#[test]
fn print_default_round_trips() {
    let out = heliotwist()
        .args(["config", "--print-default"])
        .output()
        .expect("runs");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    // The printed default, fed back, is accepted and checked.
    let (code, err) = run_with(&text, &["config", "--check"]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn bad_scenarios_exit_2_naming_key_value_and_range() {
    let cases: &[(&str, &[&str])] = &[
        ("[blade]\nchord_mm = 750\n", &["chord_mm"]),
        (
            "[blade]\nspan_m = nan\n",
            &["blade.span_m", "NaN", "finite"],
        ),
        (
            "[blade]\nspan_m = inf\n",
            &["blade.span_m", "inf", "finite"],
        ),
        (
            "[blade]\nthickness_m = 0.0\n",
            &["blade.thickness_m", "0", "> 0"],
        ),
        (
            "[blade]\ndensity_kg_m3 = -1500.0\n",
            &["blade.density_kg_m3", "-1500", "> 0"],
        ),
        (
            "[blade]\nelements = 1\n",
            &["blade.elements", "1", "2 to 5000"],
        ),
        (
            "[blade]\nelements = 100000\n",
            &["blade.elements", "100000", "2 to 5000"],
        ),
        (
            "[sensing]\nstation_rung = 40\n",
            &["sensing.station_rung", "40", "2 to 20"],
        ),
        (
            "[actuator]\ngear_ratio = -531.0\n",
            &["actuator.gear_ratio", "-531"],
        ),
        ("not toml at all [", &["invalid scenario"]),
        (
            "[controller]\nkind = \"pid\"\n",
            &["kind", "pid", "wave-absorbing"],
        ),
        (
            "[controller]\nwave_gain_fraction = -0.5\n",
            &["controller.wave_gain_fraction", "-0.5"],
        ),
        (
            "[controller]\nwave_filter_order = 4\n",
            &["controller.wave_filter_order", "4", "1, 2 or 3"],
        ),
        (
            "[simulation]\nfree_decay_start = \"middle\"\n",
            &["free_decay_start", "middle"],
        ),
    ];
    for (text, needles) in cases {
        let (code, err) = run_with(text, &["modes"]);
        assert_eq!(code, 2, "{text:?}: {err}");
        for n in *needles {
            assert!(err.contains(n), "{text:?}: stderr {err:?} lacks {n:?}");
        }
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn bad_flags_exit_2() {
    for args in [
        &["modes", "--elements", "1"][..],
        &["modes", "--tip-mass", "-1"][..],
        &["modes", "--count", "0"][..],
        &["modes", "--elements", "many"][..],
        &["config"][..],
    ] {
        let out = heliotwist().args(args).output().expect("runs");
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let out = heliotwist()
        .args(["--config", "/nonexistent/s.toml", "modes"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/s.toml"));
}

#[test]
fn modes_rrd_is_written_and_decodes() {
    let dir = tempfile::tempdir().expect("dir");
    let path = dir.path().join("modes.rrd");
    let out = heliotwist()
        .args(["modes", "--count", "3", "--rrd"])
        .arg(&path)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = heliotwist::viz::rerun_adapter::read_rrd(&path).expect("decodes");
    assert_eq!(
        summary
            .chunks_per_entity
            .keys()
            .filter(|k| k.starts_with("/modes/clamped/"))
            .count(),
        3
    );
    assert_eq!(
        summary
            .chunks_per_entity
            .keys()
            .filter(|k| k.starts_with("/modes/free/"))
            .count(),
        3
    );
}

#[test]
fn resolution_json_keys() {
    let out = heliotwist()
        .args(["resolution", "--json"])
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    for key in [
        "pixel_angle_deg",
        "station_m",
        "displacement_per_pixel_mm",
        "twist_resolution_deg",
        "chord_width_px",
        "visible_from_m",
        "visible_to_m",
        "leading_edge_px",
        "trailing_edge_px",
    ] {
        assert!(v.get(key).is_some(), "{key} missing");
    }
    let out = heliotwist()
        .args(["resolution", "--json", "--stations", "20,52.63,150"])
        .output()
        .expect("runs");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["stations"].as_array().expect("array").len(), 3);
}

#[test]
fn resolution_bad_stations_and_cameras_exit_2() {
    for station in ["-5", "0", "250", "3", "nan"] {
        let out = heliotwist()
            .args(["resolution", "--station", station])
            .output()
            .expect("runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "--station {station}: {err}");
        assert!(
            err.contains("station") && !err.contains("panicked"),
            "{err}"
        );
    }
    let good = heliotwist::camera::NANOCAM_C1U_TOML;
    for (text, field) in [
        (
            good.replace("focal_length_mm = 35.0\n", ""),
            "focal_length_mm",
        ),
        (
            good.replace("pixel_pitch_um = 3.1", "pixel_pitch_um = -3.1"),
            "pixel_pitch_um",
        ),
        (
            good.replace("height_px = 1536", "height_px = -1536"),
            "height_px",
        ),
    ] {
        let f = scenario_file(&text);
        let out = heliotwist()
            .args(["resolution", "--camera"])
            .arg(f.path())
            .output()
            .expect("runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{field}: {err}");
        assert!(err.contains(field), "{field}: {err}");
    }
    let out = heliotwist()
        .args(["resolution", "--camera", "/nonexistent/cam.toml"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn project_lists_every_rung_and_draws_the_view() {
    let dir = tempfile::tempdir().expect("dir");
    let png = dir.path().join("view.png");
    let out = heliotwist()
        .args(["project", "--twist-deg", "0", "--json", "--plot"])
        .arg(&png)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let rungs = v["rungs"].as_array().expect("array");
    assert_eq!(rungs.len(), 52);
    // Untwisted, the two edges are mirror images about the principal point's column (symmetry).
    let tip = &rungs[51];
    let (le, te) = (&tip["leading_edge_px"], &tip["trailing_edge_px"]);
    let cx = 1023.5;
    assert!((le[0].as_f64().expect("u") - cx + (te[0].as_f64().expect("u") - cx)).abs() < 1e-9);
    assert!((le[1].as_f64().expect("v") - te[1].as_f64().expect("v")).abs() < 1e-9);
    let img = image::open(&png).expect("png");
    assert_eq!((img.width(), img.height()), (2048, 1536));
    let out = heliotwist()
        .args(["project", "--twist-deg", "400"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
}

/// A scenario file outside the checkout still finds the shipped camera (compiled in), and the
/// documented alternative tilt (+0.7 deg, toward the blade) brings the near edge of the view to the
/// chord's width limit, 0.375 m / tan(5.18 deg) = 4.13 m.
#[test]
fn scenario_elsewhere_uses_builtin_camera() {
    let f = scenario_file("[camera]\ntilt_deg = 0.7\n");
    let out = heliotwist()
        .arg("--config")
        .arg(f.path())
        .args(["resolution", "--json"])
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let from = v["visible_from_m"].as_f64().expect("number");
    let exact = 0.375 / (1024.0 * 3.1e-3 / 35.0_f64).atan().tan();
    assert!((from - exact).abs() < 0.02, "{from} vs {exact}");
}

#[test]
fn simulate_json_keys_and_csv() {
    let dir = tempfile::tempdir().expect("dir");
    let csv = dir.path().join("run.csv");
    let out = heliotwist()
        .args(["simulate", "--duration", "600", "--json", "--csv"])
        .arg(&csv)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    for key in [
        "sensor",
        "duration_s",
        "root_tracking_error_rad",
        "first_mode_damping_ratio",
        "first_mode_damping_ratio_eig",
        "avg_power_w",
        "peak_friction_torque_nm",
        "peak_root_torque_nm",
        "mode_damping_ratios",
        "settling_time_revs",
        "free_decay_settling_time_revs",
        "root_offset_per_bias",
        "faults",
    ] {
        assert!(v.get(key).is_some(), "{key} missing");
    }
    assert_eq!(v["mode_damping_ratios"].as_array().map(Vec::len), Some(6));
    assert_eq!(v["faults"]["frames_lost"], 0);
    assert_eq!(v["sensor"], "ideal");
    let text = std::fs::read_to_string(&csv).expect("csv");
    assert_eq!(text.lines().count(), 602); // header + 0..=600 s
    let out = heliotwist()
        .args([
            "simulate",
            "--duration",
            "600",
            "--sensor",
            "quantized",
            "--json",
        ])
        .output()
        .expect("runs");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert!(v["first_mode_damping_ratio_eig"].is_null());
}

#[test]
fn analyze_and_export_json() {
    let out = heliotwist()
        .args(["analyze", "--loop", "inner", "--json"])
        .output()
        .expect("runs");
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    for key in [
        "crossover_rad_s",
        "phase_margin_deg",
        "gain_margin_db",
        "closed_loop_eigenvalues",
    ] {
        assert!(v.get(key).is_some(), "{key} missing");
    }
    let out = heliotwist()
        .args(["export-state-space", "--loop", "outer", "--json"])
        .output()
        .expect("runs");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let n = v["states"].as_array().expect("states").len();
    assert_eq!(n, 41); // 20 angles, 20 rates, the lag state
    assert_eq!(v["a"].as_array().expect("a").len(), n);
    assert_eq!(v["b"][0].as_array().expect("b row").len(), 1);
    assert_eq!(v["c"].as_array().expect("c").len(), 5);
}

#[test]
fn bad_control_values_exit_2() {
    for (text, key) in [
        (
            "[controller]\nlag_pole_rad_s = 0.5\n",
            "controller.lag_pole_rad_s",
        ),
        ("[controller]\nouter_gain = -0.4\n", "controller.outer_gain"),
        (
            "[controller]\ninner_gain_a_per_rad = 0.0\n",
            "controller.inner_gain_a_per_rad",
        ),
        (
            "[sensing]\nquantizer_step_deg = 0.0\n",
            "sensing.quantizer_step_deg",
        ),
        (
            "[actuator]\nkinetic_friction_limit_root_nm = nan\n",
            "actuator.kinetic_friction_limit_root_nm",
        ),
        (
            "[actuator]\nstiction = \"lugre\"\nstatic_friction_root_nm = 0.5\n",
            "actuator.static_friction_root_nm",
        ),
        ("[simulation]\nstep_s = 0.0\n", "simulation.step_s"),
    ] {
        let (code, err) = run_with(text, &["simulate", "--duration", "10"]);
        assert_eq!(code, 2, "{text}: {err}");
        assert!(err.contains(key), "{key}: {err}");
    }
    let out = heliotwist()
        .args(["simulate", "--duration", "-5"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn render_writes_frame_and_truth() {
    let dir = tempfile::tempdir().expect("dir");
    let png = dir.path().join("f.png");
    let out = heliotwist()
        .args([
            "render",
            "--twist-deg",
            "15",
            "--profile",
            "cyclic",
            "--seed",
            "3",
            "--out",
        ])
        .arg(&png)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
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
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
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
    let out = heliotwist()
        .args([
            "render",
            "--twist-deg",
            "-12",
            "--profile",
            "cyclic",
            "--seed",
            "5",
            "--out",
        ])
        .arg(&png)
        .output()
        .expect("runs");
    assert!(out.status.success());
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
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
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
    let out = heliotwist()
        .arg("measure")
        .arg(&bad)
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
}

/// An unstable loop (outer gain 80): the report says `stable: false` with no damping figure, and
/// the command exits 3 unless `--keep-going`.
#[test]
fn unstable_simulation_exits_3_unless_keep_going() {
    let f = scenario_file("[controller]\nouter_gain = 80.0\n");
    let out = heliotwist()
        .arg("--config")
        .arg(f.path())
        .args(["simulate", "--json"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(3));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["stable"], false);
    assert!(v["first_mode_damping_ratio"].is_null());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unstable"));
    let out = heliotwist()
        .arg("--config")
        .arg(f.path())
        .args(["simulate", "--json", "--keep-going"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(0));
    let out = heliotwist()
        .arg("--config")
        .arg(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/stiction.toml"))
        .args(["simulate", "--json", "--duration", "600"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    for key in [
        "stable",
        "friction_model",
        "friction_compensation",
        "stick_fraction",
        "peak_motor_current_a",
        "avg_power_drawn_w",
        "avg_power_w",
    ] {
        assert!(v.get(key).is_some(), "{key} missing");
    }
    assert_eq!(v["friction_model"], "lugre");
}

/// `sweep`: a plan with a misspelt key exits 2 naming it; a one-key plan runs, shards, merges
/// and plots from the command line.
#[test]
fn sweep_from_the_command_line() {
    let dir = tempfile::tempdir().expect("dir");
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[grid]\n\"controller.outer_gian\" = [0.4]\n").expect("write");
    let out = heliotwist()
        .args(["sweep", "--plan"])
        .arg(&bad)
        .arg("--out")
        .arg(dir.path().join("x"))
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("controller.outer_gian"));
    let plan = dir.path().join("plan.toml");
    std::fs::write(&plan, "[grid]\n\"controller.outer_gain\" = [0.2, 0.4]\n").expect("write");
    for k in 1..=2 {
        let out = heliotwist()
            .args(["sweep", "--plan"])
            .arg(&plan)
            .arg("--out")
            .arg(dir.path().join(format!("s{k}")))
            .args(["--shard", &format!("{k}/2"), "--jobs", "1"])
            .output()
            .expect("runs");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let merged = dir.path().join("m");
    let out = heliotwist()
        .args(["sweep", "merge"])
        .arg(dir.path().join("s1"))
        .arg(dir.path().join("s2"))
        .arg("--out")
        .arg(&merged)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(merged.join("results.csv")).expect("csv");
    assert_eq!(text.lines().count(), 3);
    let out = heliotwist()
        .args(["sweep", "plot"])
        .arg(&merged)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(merged.join("plot-first_mode_damping_ratio.png").exists());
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
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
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
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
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
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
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
    let out = heliotwist()
        .arg("calibrate")
        .arg(&blank)
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
}

/// `compare --json`: a row for every named controller with both friction laws (and the historical
/// designs' idealised rows), each with the issue's keys; the wave law and the frame law are stable
/// there with at least 2 % in both friction laws (issue 12's bar).
#[test]
fn compare_json_has_every_controller_and_friction() {
    let out = heliotwist()
        .args(["compare", "--json"])
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let rows = v["rows"].as_array().expect("rows");
    for controller in [
        "macneal-passive",
        "guerrant-pd-ff",
        "blomquist-dual",
        "smith-thesis",
        "wave-absorbing",
        "lqg",
        "frame-lqg",
    ] {
        for friction in ["saturated-viscous", "lugre"] {
            let row = rows
                .iter()
                .find(|r| r["controller"] == controller && r["friction"] == friction)
                .unwrap_or_else(|| panic!("no row {controller} x {friction}"));
            for key in [
                "sensor",
                "stable",
                "first_mode_damping_ratio",
                "second_mode_damping_ratio",
                "third_mode_damping_ratio",
                "settling_time_revs",
                "root_tracking_error_rad",
                "peak_root_torque_nm",
                "avg_power_drawn_w",
            ] {
                assert!(
                    row.get(key).is_some(),
                    "{controller} x {friction} lacks {key}"
                );
            }
            if controller == "wave-absorbing" || controller == "frame-lqg" {
                assert_eq!(row["stable"], true);
                assert!(row["first_mode_damping_ratio"].as_f64().expect("number") >= 0.02);
            }
        }
    }
    assert_eq!(rows.len(), 17);
}

/// `compare --design` names designs for `--robustness` only: alone it is a usage error (status 2)
/// naming the flag it needs; an unknown design is one too, listing the names.
#[test]
fn compare_design_needs_robustness_and_a_known_name() {
    let out = heliotwist()
        .args(["compare", "--design", "lqg"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--robustness"));
    let out = heliotwist()
        .args(["compare", "--robustness", "--design", "pid"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("frame-lqg"));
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
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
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
