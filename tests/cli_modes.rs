//! The `heliotwist` binary as a user meets it: `modes`, `resolution` and `project`: their tables,
//! JSON keys and plots.

mod cli;

use cli::{assert_exit, assert_success, heliotwist, scenario_file};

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
fn modes_rrd_is_written_and_decodes() {
    let dir = tempfile::tempdir().expect("dir");
    let path = dir.path().join("modes.rrd");
    let out = heliotwist()
        .args(["modes", "--count", "3", "--rrd"])
        .arg(&path)
        .output()
        .expect("runs");
    assert_success(&out);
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
    assert_success(&out);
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
    assert_exit(
        heliotwist().args(["resolution", "--camera", "/nonexistent/cam.toml"]),
        2,
    );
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
    assert_success(&out);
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
    assert_exit(heliotwist().args(["project", "--twist-deg", "400"]), 2);
}
