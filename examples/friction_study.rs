//! The friction table of docs/validation.md: every friction model x compensation on the thesis's
//! loops (ideal sensor, 100-minute half-p, 6000 s free decay), and the micro-motion plot
//! docs/img/micro-motion.png (a 1e-4 rad, 0.01 rad/s reference on the inner loop with LuGre, with
//! and without the observer). Run: `cargo run --release --example friction_study`.
use heliotwist::actuator::StictionKind;
use heliotwist::control::{CompensationKind, ManeuverKind};
use heliotwist::experiment::simulate::{simulate, SensorChoice};
use heliotwist::scenario::Scenario;
use heliotwist::sim::run_ideal;
use heliotwist::viz::plot::{write_chart, Chart, Series};
use plotters::style::{RGBColor, BLACK, BLUE, RED};

fn friction(name: &str) -> Scenario {
    let mut s = Scenario::default();
    let a = &mut s.actuator;
    match name {
        "saturated-viscous" => {}
        "stribeck" => a.stiction = StictionKind::Stribeck,
        "lugre" => a.stiction = StictionKind::Lugre,
        _ => {
            a.stiction = StictionKind::Lugre;
            a.static_friction_root_nm = 2.0;
            a.stribeck_velocity_rad_s = 5e-4;
            a.bristle_stiffness_nm_per_rad = 1e4;
            a.bristle_damping_nm_s_per_rad = 100.0;
        }
    }
    s
}

fn main() {
    table();
    micro_motion();
}

/// Every friction model x compensation, as a markdown table.
fn table() {
    let comps: [(&str, CompensationKind, f64, f64); 9] = [
        ("none", CompensationKind::None, 0.0, 1.0),
        ("integral, k_I 0.05", CompensationKind::Integral, 0.05, 1.0),
        ("integral, k_I 5", CompensationKind::Integral, 5.0, 1.0),
        (
            "observer, k 0 (model open loop)",
            CompensationKind::Observer,
            0.0,
            1.0,
        ),
        ("observer, k 0.1", CompensationKind::Observer, 0.1, 1.0),
        (
            "observer, k 0.1, model x0.5",
            CompensationKind::Observer,
            0.1,
            0.5,
        ),
        (
            "observer, k 0.1, model x2",
            CompensationKind::Observer,
            0.1,
            2.0,
        ),
        (
            "observer, k 1 (chatters at micro-motion)",
            CompensationKind::Observer,
            1.0,
            1.0,
        ),
        ("dither 0.08 A, 1 Hz", CompensationKind::Dither, 0.0, 1.0),
    ];
    println!("| friction | compensation | stable | first-mode damping | root tracking (rad) | stuck | peak current (A) | power drawn (W) | net (W) |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for model in ["saturated-viscous", "stribeck", "lugre", "lugre, harsh"] {
        for (label, kind, gain, scale) in comps {
            let mut s = friction(model);
            s.controller.friction_compensation = kind;
            match kind {
                CompensationKind::Integral => s.controller.integral_gain_a_per_rad_s = gain,
                CompensationKind::Observer => {
                    s.controller.observer_correction_gain_per_s = gain;
                    s.controller.observer_model_scale = scale;
                }
                _ => {}
            }
            let r = simulate(&s, SensorChoice::Ideal, None, &mut |_| {})
                .expect("runs")
                .report;
            let zeta = r
                .first_mode_damping_ratio
                .map_or("n/a".into(), |z| format!("{:.4} %", 100.0 * z));
            println!(
                "| {model} | {label} | {} | {zeta} | {:.4} | {:.1} % | {:.4} | {:.4} | {:.4} |",
                r.stable,
                r.summary.root_tracking_error_rad,
                100.0 * r.stick_fraction,
                r.summary.peak_motor_current_a,
                r.summary.avg_power_drawn_w,
                r.summary.avg_power_w
            );
        }
    }
}

/// Micro-motion: theta_ref and theta_1 in micro-radians, plotted to docs/img.
fn micro_motion() {
    let mut series = Vec::new();
    let colours: [RGBColor; 3] = [BLUE, RED, BLACK];
    for (k, (label, kind)) in [
        (
            "theta_1, LuGre, observer (k 0.1)",
            Some(CompensationKind::Observer),
        ),
        (
            "theta_1, LuGre, no compensation",
            Some(CompensationKind::None),
        ),
        ("theta_ref", None),
    ]
    .into_iter()
    .enumerate()
    {
        let mut s = friction("lugre");
        s.controller.designs.smith_thesis.outer_gain = 0.0;
        s.controller.friction_compensation = kind.unwrap_or(CompensationKind::None);
        s.maneuver.kind = ManeuverKind::HalfP;
        s.maneuver.amplitude_deg = 1e-4f64.to_degrees();
        s.maneuver.frequency_per_rev = 0.01 / (std::f64::consts::PI / 90.0);
        let reference = s.reference();
        let mut opts = s.run_options();
        opts.duration_s = 2.0 * reference.period_s();
        let out = run_ideal(&s.closed_loop(), &reference, &opts);
        let rec = out.record;
        let y = if kind.is_none() {
            &rec.theta_ref_rad
        } else {
            &rec.theta_1_rad
        };
        let points = rec
            .t_s
            .iter()
            .zip(y)
            .step_by(20)
            .map(|(t, v)| (*t, v * 1e6))
            .collect();
        series.push(Series {
            label,
            points,
            colour: colours[k],
            markers: false,
        });
    }
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/img");
    std::fs::create_dir_all(&dir).expect("docs/img");
    write_chart(
        &Chart {
            title: "Micro-motion: a 1e-4 rad, 0.01 rad/s reference, inner loop, LuGre stiction",
            x_label: "t (s)",
            y_label: "root twist (micro-rad)",
            log_x: false,
            series,
            range: None,
        },
        &dir.join("micro-motion"),
    )
    .expect("plot");
    println!("\nwrote docs/img/micro-motion.png");
}
