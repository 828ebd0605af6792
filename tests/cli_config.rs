//! The `heliotwist` binary as a user meets it: `config`, scenario files and flags: exit status 2
//! with the key, the value and what is allowed.

mod cli;

use cli::{assert_exit, assert_success, heliotwist, run_with, scenario_file};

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
            "[controller.wave-absorbing]\ngain_fraction = -0.5\n",
            &["controller.wave-absorbing.gain_fraction", "-0.5"],
        ),
        (
            "[controller.wave-absorbing]\nfilter_order = 4\n",
            &["controller.wave-absorbing.filter_order", "4", "1, 2 or 3"],
        ),
        (
            // An old flat key: the error names where it went.
            "[controller]\nwave_gain_fraction = 0.5\n",
            &[
                "controller.wave_gain_fraction",
                "[controller.wave-absorbing]",
                "controller.wave-absorbing.gain_fraction",
            ],
        ),
        (
            // A typo in a table of a design that is not the chosen one is an error too.
            "[controller]\nkind = \"smith-thesis\"\n[controller.frame-lqg]\ngate_sigma = 4.0\n",
            &["gate_sigma"],
        ),
        (
            "[controller]\nnot_a_key = 1\n",
            &["controller.not_a_key", "friction_compensation"],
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
    let out = assert_exit(
        heliotwist().args(["--config", "/nonexistent/s.toml", "modes"]),
        2,
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/s.toml"));
}

#[test]
fn bad_control_values_exit_2() {
    for (text, key) in [
        (
            "[controller.smith-thesis]\nlag_pole_rad_s = 0.5\n",
            "controller.smith-thesis.lag_pole_rad_s",
        ),
        (
            "[controller.smith-thesis]\nouter_gain = -0.4\n",
            "controller.smith-thesis.outer_gain",
        ),
        (
            "[controller.smith-thesis]\ninner_gain_a_per_rad = 0.0\n",
            "controller.smith-thesis.inner_gain_a_per_rad",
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
    assert_exit(heliotwist().args(["simulate", "--duration", "-5"]), 2);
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
    assert_success(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let from = v["visible_from_m"].as_f64().expect("number");
    let exact = 0.375 / (1024.0 * 3.1e-3 / 35.0_f64).atan().tan();
    assert!((from - exact).abs() < 0.02, "{from} vs {exact}");
}
