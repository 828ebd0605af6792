//! The identification (`heliotwist identify`) against what it did not make: damped sines of known
//! frequency and damping (closed form) with Gaussian noise, for the coverage of its intervals; the
//! eigenvalues of the lab blade's state matrix for its free decay; the information of merged
//! records adding as it must. python-control's ERA on the same record: python/tests.

use std::process::Command;

use heliotwist::experiment::identify::{
    channel_names, free_decay, identify, noisy_record, true_modes, DecayOptions, IdentifyOptions,
    TrueMode,
};
use heliotwist::identify::series::{Channel, Record};
use heliotwist::render::noise::Rng;
use heliotwist::scenario::Scenario;

const TWO_PI: f64 = 2.0 * std::f64::consts::PI;

/// Two modes (0.4 Hz at 0.2 %, 2.3 Hz at 0.05 %) in two channels with their own mixes, 10 Hz for
/// 300 s, noise 2 % of the first mode's amplitude.
fn synthetic(seed: u64) -> (Record, [TrueMode; 2]) {
    let truth: [(f64, f64); 2] = [(0.4, 2e-3), (2.3, 5e-4)];
    let sigma = 2e-4;
    let t: Vec<f64> = (0..3000).map(|i| i as f64 * 0.1).collect();
    let mut rng = Rng::new(seed);
    let mut channel = |name: &str, mix: [f64; 2], phase: f64| {
        let values = t
            .iter()
            .map(|&t| {
                truth
                    .iter()
                    .zip(mix)
                    .map(|((f, z), a)| {
                        let wn = TWO_PI * f;
                        a * (-z * wn * t).exp() * (wn * (1.0 - z * z).sqrt() * t + phase).cos()
                    })
                    .sum::<f64>()
                    + sigma * rng.normal()
            })
            .collect();
        Channel {
            name: name.into(),
            values,
            sigma: Some(vec![sigma; t.len()]),
        }
    };
    let channels = vec![
        channel("a", [1e-2, 3e-3], 0.3),
        channel("b", [-5e-3, 6e-3], 0.3),
    ];
    let record = Record {
        t_s: t.clone(),
        channels,
    };
    let truth = truth.map(|(f, z)| TrueMode {
        freq_hz: f,
        damping_ratio: z,
    });
    (record, truth)
}

/// Issue 33's coverage goal on records whose truth is a closed form: over 50 noise draws each
/// mode's 95 % intervals hold the true frequency and damping 90-100 % of the time (the binomial
/// spread of 50 draws at 95 % puts 1 in 100 runs below 86 %, the bound used), and the reported
/// sigma is the estimates' spread within 30 % (the spread of 50 draws is itself known to 10 %).
#[test]
fn intervals_cover_the_truth_of_known_damped_sines() {
    let mut hits = [[0usize; 2]; 2];
    let mut est: [Vec<(f64, f64, f64, f64)>; 2] = [Vec::new(), Vec::new()];
    for seed in 0..50 {
        let (record, truth) = synthetic(1000 + seed);
        let report = identify(&[record], &IdentifyOptions::default(), Some(&truth)).expect("fits");
        assert_eq!(report.modes.len(), 2, "seed {seed}: {:?}", report.modes);
        for (k, m) in report.modes.iter().enumerate() {
            hits[k][0] += usize::from(m.freq_error_sigmas.expect("truth") <= 1.96);
            hits[k][1] += usize::from(m.damping_error_sigmas.expect("truth") <= 1.96);
            let f = &m.fitted;
            est[k].push((f.freq_hz, f.freq_sigma_hz, f.damping_ratio, f.damping_sigma));
        }
    }
    for k in 0..2 {
        for h in hits[k] {
            assert!(
                (43..=50).contains(&h),
                "mode {}: {h} of 50 intervals hold",
                k + 1
            );
        }
        let spread = |x: Vec<f64>| {
            let m = x.iter().sum::<f64>() / x.len() as f64;
            (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (x.len() - 1) as f64).sqrt()
        };
        let mean = |x: Vec<f64>| x.iter().sum::<f64>() / x.len() as f64;
        let e = &est[k];
        let rf = mean(e.iter().map(|v| v.1).collect()) / spread(e.iter().map(|v| v.0).collect());
        let rz = mean(e.iter().map(|v| v.3).collect()) / spread(e.iter().map(|v| v.2).collect());
        for r in [rf, rz] {
            assert!(
                (0.7..1.3).contains(&r),
                "mode {}: sigma / spread {rf}, {rz}",
                k + 1
            );
        }
    }
}

/// Four records fitted together: their information adds, so each sigma is half one record's
/// (within 15 %: the four records' noise differs), and the estimate stays within 3 of its sigmas.
#[test]
fn merged_records_add_their_information() {
    let (one, truth) = synthetic(7);
    let single = identify(&[one], &IdentifyOptions::default(), Some(&truth)).expect("fits");
    let four: Vec<Record> = (0..4).map(|i| synthetic(20 + i).0).collect();
    let merged = identify(&four, &IdentifyOptions::default(), Some(&truth)).expect("fits");
    assert_eq!(merged.records, 4);
    for (a, b) in single.modes.iter().zip(&merged.modes) {
        let rf = b.fitted.freq_sigma_hz / a.fitted.freq_sigma_hz;
        let rz = b.fitted.damping_sigma / a.fitted.damping_sigma;
        assert!(
            (rf - 0.5).abs() < 0.075 && (rz - 0.5).abs() < 0.075,
            "{rf} {rz}"
        );
        assert!(b.freq_error_sigmas.expect("truth") < 3.0);
        assert!(b.damping_error_sigmas.expect("truth") < 3.0);
    }
}

/// Issue 33's goal on the lab blade (scenarios/lab-hanging-blade.toml): 17 minutes at 10 Hz, the
/// twist at the four battens with 0.01 deg of noise and 10 % of the samples lost: the first two
/// modes' frequencies within 0.1 % and damping within 10 % of the state matrix's eigenvalues (and
/// within 3 of their own sigmas). These are samples of the model's twist, not rendered frames.
#[test]
fn the_lab_blades_free_decay_gives_its_eigenvalues() {
    let s =
        Scenario::load(std::path::Path::new("scenarios/lab-hanging-blade.toml")).expect("loads");
    let decay = DecayOptions {
        spans_m: (1..=4).map(|q| q as f64 * s.blade.span_m / 4.0).collect(),
        rate_hz: 10.0,
        duration_s: 1020.0,
        noise_deg: 0.01,
        loss: 0.1,
        initial_deg: [2.0, 0.5],
        seed: 5,
    };
    let truth = true_modes(&s);
    let (t, clean) = free_decay(&s, &decay);
    let names = channel_names(&s, &decay.spans_m);
    assert_eq!(
        names,
        ["rung_26_rad", "rung_51_rad", "rung_76_rad", "rung_101_rad"]
    );
    let record = noisy_record(&t, &clean, &names, &decay, 0);
    let report = identify(&[record], &IdentifyOptions::default(), Some(&truth)).expect("fits");
    assert!(report.modes.len() >= 2, "{:?}", report.modes);
    for (k, m) in report.modes.iter().take(2).enumerate() {
        let tm = m.truth.expect("truth");
        assert!(
            (tm.freq_hz / truth[k].freq_hz - 1.0).abs() < 1e-9,
            "mode {k} paired wrongly"
        );
        assert!(m.freq_error.expect("truth").abs() < 1e-3, "{m:?}");
        assert!(m.damping_error.expect("truth").abs() < 0.1, "{m:?}");
        assert!(m.freq_error_sigmas.expect("truth") < 3.0, "{m:?}");
        assert!(m.damping_error_sigmas.expect("truth") < 3.0, "{m:?}");
    }
    assert!(
        (report.fit.chi2_per_dof - 1.0).abs() < 0.05,
        "{}",
        report.fit.chi2_per_dof
    );
}

fn heliotwist() -> Command {
    Command::new(env!("CARGO_BIN_EXE_heliotwist"))
}

/// The CLI: a record written and read back gives the same modes; a bad CSV exits 2 naming it.
#[test]
fn identify_reads_what_it_writes_and_refuses_bad_series() {
    let dir = std::env::temp_dir().join(format!("heliotwist-identify-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let lab = [
        "--config",
        "scenarios/lab-hanging-blade.toml",
        "identify",
        "--duration",
        "200",
    ];
    let out = heliotwist()
        .args(lab)
        .args(["--json", "--write-series"])
        .arg(&dir)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let made: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let csv = dir.join("record_000.csv");
    let out = heliotwist()
        .args(["identify", "--json", "--series"])
        .arg(&csv)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let read: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    for k in 0..2 {
        let f = |v: &serde_json::Value, key: &str| v["modes"][k][key].as_f64().expect(key);
        assert!((f(&made, "freq_hz") / f(&read, "freq_hz") - 1.0).abs() < 1e-9);
        assert!((f(&made, "damping_ratio") / f(&read, "damping_ratio") - 1.0).abs() < 1e-4);
        assert!(read["modes"][k]["truth"].is_null());
    }
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "t_s,a\n0,1\n0.1,oops\n0.2,3\n").expect("writes");
    let out = heliotwist()
        .args(["identify", "--series"])
        .arg(&bad)
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("column `a`"));
    std::fs::remove_dir_all(&dir).ok();
}
