//! The table in docs/validation.md: measured RMS twist error against noise level, blur and sensing
//! station, beside the thesis's one-pixel figure. Run: `cargo run --release --example accuracy_table`
use heliotwist::analysis::resolution::station_resolution;
use heliotwist::experiment::accuracy::{monte_carlo, PriorMode};
use heliotwist::scenario::Scenario;

fn row(label: &str, s: &Scenario, n: usize) {
    let r = monte_carlo(s, n, 77, PriorMode::None).expect("scenario");
    let cam = s.mounted_camera().expect("camera");
    let one_px = station_resolution(&cam, s.blade.chord_m, s.coning(), s.station_m())
        .map(|r| r.twist_resolution_deg)
        .unwrap_or(f64::NAN);
    println!(
        "| {label} | {:.1} m | {}/{} | {:.4} | {:+.4} | {:.4} | {:.3} |",
        s.station_m(),
        r.valid,
        r.count,
        r.measured_rms_deg,
        r.measured_bias_deg,
        r.max_abs_error_deg,
        one_px
    );
}

fn main() {
    let n = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100);
    println!("| case | station | valid | RMS (deg) | bias (deg) | max (deg) | one-pixel (deg) |");
    println!("| --- | --- | --- | --- | --- | --- | --- |");
    row(
        "default (read 2 DN, membrane 580 DN, PSF 0.5 px)",
        &Scenario::default(),
        n,
    );
    for read in [4.0, 8.0] {
        let mut s = Scenario::default();
        s.render.read_noise_dn = read;
        row(&format!("read noise {read} DN"), &s, n);
    }
    for exposure in [5.0, 2.5] {
        let mut s = Scenario::default();
        s.render.exposure_ms = exposure;
        row(
            &format!("exposure {exposure} ms (membrane {} DN)", 58.0 * exposure),
            &s,
            n,
        );
    }
    for psf in [0.3, 1.0] {
        let mut s = Scenario::default();
        s.render.psf_sigma_px = psf;
        row(&format!("PSF sigma {psf} px"), &s, n);
    }
    for rung in [3, 10] {
        let mut s = Scenario::default();
        s.sensing.station_rung = rung;
        row(&format!("station rung {rung}"), &s, n);
    }
    let mut s = Scenario::default();
    s.render.edge_tape_width_m = 0.02;
    row("2 cm edge tape", &s, n);
}
