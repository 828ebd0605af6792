//! Sweeps (issue 15): the default point of a plan reproduces the thesis's damping, the shards'
//! union equals the unsharded run byte for byte, a run resumes, thread count does not change a
//! Monte Carlo, and a bad key or value is an error naming it.

use std::path::Path;

use heliotwist::experiment::sweep::{merge, run_sweep, Plan, Shard, SweepError};

const PLAN: &str = r#"
[run]
outputs = ["stable", "first_mode_damping_ratio", "root_tracking_error_rad"]

[grid]
"controller.smith-thesis.outer_gain" = [0.4, 1.0]
"blade.damping_n_m2_s_per_rad" = [2e-6, 2e-5]

[monte_carlo]
seed = 3
samples = 2
"blade.tip_mass_kg" = { uniform = [0.05, 0.15] }
"#;

fn plan(text: &str) -> Result<Plan, SweepError> {
    Plan::from_toml_str(text, Path::new("."))
}

fn csv(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("results.csv")).expect("results.csv")
}

/// The thesis's design point of a grid without a Monte Carlo: 0.0903 % (thesis 0.09 %), within
/// the 0.5 % the damping figure is quoted to.
#[test]
fn default_point_reproduces_the_thesis_damping() {
    let p = plan(
        "[grid]\n\"controller.smith-thesis.outer_gain\" = [0.4]\n\"blade.damping_n_m2_s_per_rad\" = [2e-6]\n",
    )
    .expect("plan");
    let dir = tempfile::tempdir().expect("dir");
    run_sweep(&p, dir.path(), None, Some(1), &|_, _| {}).expect("runs");
    let text = csv(dir.path());
    let header: Vec<&str> = text.lines().next().expect("header").split(',').collect();
    let row: Vec<&str> = text.lines().nth(1).expect("row").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let zeta: f64 = row[col("first_mode_damping_ratio")]
        .parse()
        .expect("number");
    assert!((zeta / 0.000903 - 1.0).abs() < 0.005, "{zeta}");
    assert_eq!(row[col("stable")], "true");
}

/// Shards 1/3, 2/3 and 3/3 merged give the unsharded run's results.csv byte for byte (8 cases:
/// a 2 x 2 grid with 2 Monte Carlo samples each); the unsharded run on 1 thread and on 2 agrees
/// too; running the plan again into the same folder runs nothing.
#[test]
fn shards_merge_to_the_unsharded_run() {
    let p = plan(PLAN).expect("plan");
    assert_eq!(p.len(), 8);
    let root = tempfile::tempdir().expect("dir");
    let whole = root.path().join("whole");
    let s = run_sweep(&p, &whole, None, Some(2), &|_, _| {}).expect("runs");
    assert_eq!((s.ran, s.skipped), (8, 0));
    let one_thread = root.path().join("one");
    run_sweep(&p, &one_thread, None, Some(1), &|_, _| {}).expect("runs");
    assert_eq!(csv(&whole), csv(&one_thread));
    let mut shards = Vec::new();
    for k in 1..=3 {
        let d = root.path().join(format!("shard-{k}"));
        let shard = Shard::parse(&format!("{k}/3")).expect("shard");
        let s = run_sweep(&p, &d, Some(shard), None, &|_, _| {}).expect("runs");
        assert_eq!(s.in_shard, [3, 3, 2][k - 1]);
        shards.push(d);
    }
    let merged = root.path().join("merged");
    assert_eq!(merge(&shards, &merged).expect("merges"), 8);
    assert_eq!(csv(&merged), csv(&whole));
    assert!(
        std::fs::metadata(merged.join("results.parquet"))
            .expect("parquet")
            .len()
            > 100
    );
    let again = run_sweep(&p, &whole, None, None, &|_, _| {}).expect("resumes");
    assert_eq!((again.ran, again.skipped), (0, 8));
    assert_eq!(csv(&whole).lines().count(), 9);
}

#[test]
fn bad_plans_name_the_key() {
    let err = |text: &str| {
        plan(text)
            .and_then(|p| p.cases().map(|_| ()))
            .expect_err("bad")
    };
    let e = err("[grid]\n\"controller.outer_gian\" = [1.0]\n").to_string();
    assert!(e.contains("controller.outer_gian"), "{e}");
    // A key of the old flat [controller] table names its new place.
    let e = err("[grid]\n\"controller.outer_gain\" = [1.0]\n").to_string();
    assert!(e.contains("controller.smith-thesis.outer_gain"), "{e}");
    let e = err("[grid]\n\"blade.chord_m\" = [0.75, -1.0]\n").to_string();
    assert!(e.contains("blade.chord_m") && e.contains("-1"), "{e}");
    let e = err("[grid]\n\"controller.smith-thesis.outer_gain\" = []\n").to_string();
    assert!(e.contains("controller.smith-thesis.outer_gain"), "{e}");
    let e = err("[monte_carlo]\n\"blade.tip_mass_kg\" = { gamma = [1, 2] }\n").to_string();
    assert!(
        e.contains("blade.tip_mass_kg") && e.contains("uniform"),
        "{e}"
    );
    let e = err("[run]\noutputs = [\"damping\"]\n").to_string();
    assert!(e.contains("run.outputs") && e.contains("damping"), "{e}");
    let e = err("[grid]\n\"actuator.stiction\" = [\"sticky\"]\n").to_string();
    assert!(e.contains("sticky"), "{e}");
    for bad in ["0/3", "4/3", "x", "1/0"] {
        assert!(Shard::parse(bad).is_err(), "{bad}");
    }
}
