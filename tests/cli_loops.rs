//! The `heliotwist` binary as a user meets it: `simulate`, `analyze`, `export-state-space`,
//! `compare` and `sweep`: reports, exit statuses and files.

mod cli;

use cli::{assert_exit, assert_success, heliotwist, scenario_file};

#[test]
fn simulate_json_keys_and_csv() {
    let dir = tempfile::tempdir().expect("dir");
    let csv = dir.path().join("run.csv");
    let out = heliotwist()
        .args(["simulate", "--duration", "600", "--json", "--csv"])
        .arg(&csv)
        .output()
        .expect("runs");
    assert_success(&out);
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

/// An unstable loop (outer gain 80): the report says `stable: false` with no damping figure, and
/// the command exits 3 unless `--keep-going`.
#[test]
fn unstable_simulation_exits_3_unless_keep_going() {
    let f = scenario_file("[controller.smith-thesis]\nouter_gain = 80.0\n");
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
    let out = assert_exit(
        heliotwist()
            .args(["sweep", "--plan"])
            .arg(&bad)
            .arg("--out")
            .arg(dir.path().join("x")),
        2,
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("controller.outer_gian"));
    let plan = dir.path().join("plan.toml");
    std::fs::write(
        &plan,
        "[grid]\n\"controller.smith-thesis.outer_gain\" = [0.2, 0.4]\n",
    )
    .expect("write");
    for k in 1..=2 {
        let out = heliotwist()
            .args(["sweep", "--plan"])
            .arg(&plan)
            .arg("--out")
            .arg(dir.path().join(format!("s{k}")))
            .args(["--shard", &format!("{k}/2"), "--jobs", "1"])
            .output()
            .expect("runs");
        assert_success(&out);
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
    assert_success(&out);
    let text = std::fs::read_to_string(merged.join("results.csv")).expect("csv");
    assert_eq!(text.lines().count(), 3);
    let out = heliotwist()
        .args(["sweep", "plot"])
        .arg(&merged)
        .output()
        .expect("runs");
    assert_success(&out);
    assert!(merged.join("plot-first_mode_damping_ratio.png").exists());
}

/// `compare --json`: a row for every named controller with both friction laws (and the historical
/// designs' idealised rows), each with the keys; the wave law and the frame law are stable
/// there with at least 2 % in both friction laws (issue 12's bar).
#[test]
fn compare_json_has_every_controller_and_friction() {
    let out = heliotwist()
        .args(["compare", "--json"])
        .output()
        .expect("runs");
    assert_success(&out);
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
    let out = assert_exit(heliotwist().args(["compare", "--design", "lqg"]), 2);
    assert!(String::from_utf8_lossy(&out.stderr).contains("--robustness"));
    let out = assert_exit(
        heliotwist().args(["compare", "--robustness", "--design", "pid"]),
        2,
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("frame-lqg"));
}
