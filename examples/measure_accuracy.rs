//! Measured accuracy of the twist pipeline on freshly rendered frames, with and without a prior.
//! Run: `cargo run --release --example measure_accuracy -- [COUNT]` (`RUNG=k` moves the station).
use heliotwist::experiment::accuracy::{monte_carlo, PriorMode};
use heliotwist::scenario::Scenario;

fn main() {
    let count: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100);
    let mut s = Scenario::default();
    if let Some(r) = std::env::var("RUNG").ok().and_then(|v| v.parse().ok()) {
        s.sensing.station_rung = r;
    }
    for prior in [PriorMode::NearTruth, PriorMode::None] {
        let t = std::time::Instant::now();
        let r = monte_carlo(&s, count, 1000, prior).expect("scenario");
        println!(
            "{prior:?}: {}/{} valid, RMS {:.4} deg, bias {:+.4} deg, max {:.4} deg, {} fallbacks, mean sigma {:.4} deg, z-score variance {:.3} ({:.1} s)",
            r.valid, r.count, r.measured_rms_deg, r.measured_bias_deg, r.max_abs_error_deg, r.fallbacks, r.mean_sigma_deg, r.z_score_variance, t.elapsed().as_secs_f64()
        );
        for tr in r
            .trials
            .iter()
            .filter(|t| t.estimate_deg.is_none_or(|e| (e - t.true_deg).abs() > 0.1))
            .take(5)
        {
            println!("   outlier: {tr:?}");
        }
    }
}
