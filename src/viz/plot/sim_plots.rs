//! Time histories of a simulation (thesis Figs. 3.14-3.21): twist, differential twist, current,
//! power, friction, and the free decay.

use std::path::Path;

use plotters::prelude::*;

use super::{write_chart, Chart, PlotError, Series};
use crate::sim::{Record, SimulationRecords};

/// Decimate a record to about `max_points` points for plotting.
fn xy(t: &[f64], y: &[f64], scale: f64, max_points: usize) -> Vec<(f64, f64)> {
    let every = (t.len() / max_points.max(1)).max(1);
    t.iter()
        .zip(y)
        .step_by(every)
        .map(|(t, y)| (*t, y * scale))
        .collect()
}

/// Time-history plots of a simulation (thesis Figs. 3.14, 3.15, 3.19, 3.20, 3.21) into `dir`.
pub fn time_history_plots(
    records: &SimulationRecords,
    sensor: &str,
    dir: &Path,
) -> Result<(), PlotError> {
    let r = &records.maneuver;
    let deg = 180.0 / std::f64::consts::PI;
    let n = 4000;
    write_chart(
        &Chart {
            title: &format!("Twist time histories ({sensor} sensor)"),
            x_label: "time (s)",
            y_label: "twist (deg)",
            log_x: false,
            range: None,
            series: vec![
                Series {
                    label: "theta_ref",
                    points: xy(&r.t_s, &r.theta_ref_rad, deg, n),
                    colour: BLACK,
                    markers: false,
                },
                Series {
                    label: "theta_1 (root)",
                    points: xy(&r.t_s, &r.theta_1_rad, deg, n),
                    colour: BLUE,
                    markers: false,
                },
                Series {
                    label: "theta_station",
                    points: xy(&r.t_s, &r.theta_station_rad, deg, n),
                    colour: GREEN,
                    markers: false,
                },
                Series {
                    label: "theta_tip",
                    points: xy(&r.t_s, &r.theta_tip_rad, deg, n),
                    colour: RED,
                    markers: false,
                },
            ],
        },
        &dir.join("twist"),
    )?;
    let err: Vec<f64> = r
        .theta_ref_rad
        .iter()
        .zip(&r.theta_1_rad)
        .map(|(a, b)| a - b)
        .collect();
    write_chart(
        &Chart {
            title: "Root tracking error theta_ref - theta_1",
            x_label: "time (s)",
            y_label: "error (rad)",
            log_x: false,
            range: None,
            series: vec![Series {
                label: "theta_ref - theta_1",
                points: xy(&r.t_s, &err, 1.0, n),
                colour: BLUE,
                markers: false,
            }],
        },
        &dir.join("root-error"),
    )?;
    write_chart(
        &Chart {
            title: "Root torques",
            x_label: "time (s)",
            y_label: "torque (N m)",
            log_x: false,
            range: None,
            series: vec![
                Series {
                    label: "friction at the root",
                    points: xy(&r.t_s, &r.friction_nm, 1.0, n),
                    colour: RED,
                    markers: false,
                },
                Series {
                    label: "torque on the blade",
                    points: xy(&r.t_s, &r.root_torque_nm, 1.0, n),
                    colour: BLUE,
                    markers: false,
                },
            ],
        },
        &dir.join("torques"),
    )?;
    differential_and_decay_plots(records, dir)
}

/// The measured and true differential twist of the maneuver and the free decay's tip twist
/// (thesis Figs. 3.20, 3.21) into `dir`.
fn differential_and_decay_plots(records: &SimulationRecords, dir: &Path) -> Result<(), PlotError> {
    let r = &records.maneuver;
    let deg = 180.0 / std::f64::consts::PI;
    let n = 4000;
    write_chart(
        &Chart {
            title: "Differential twist theta_station - theta_1",
            x_label: "time (s)",
            y_label: "differential twist (deg)",
            log_x: false,
            range: None,
            series: vec![
                Series {
                    label: "true",
                    points: xy(&r.t_s, &r.differential_twist_true_rad, deg, n),
                    colour: BLACK,
                    markers: false,
                },
                Series {
                    label: "measured",
                    points: xy(&r.t_s, &r.differential_twist_measured_rad, deg, n),
                    colour: RED,
                    markers: false,
                },
            ],
        },
        &dir.join("differential-twist"),
    )?;
    let d = &records.free_decay;
    write_chart(
        &Chart {
            title: "Free decay of the first mode: tip twist",
            x_label: "time (s)",
            y_label: "theta_tip (deg)",
            log_x: false,
            range: None,
            series: vec![Series {
                label: "theta_tip",
                points: xy(&d.t_s, &d.theta_tip_rad, deg, n),
                colour: RED,
                markers: false,
            }],
        },
        &dir.join("free-decay-tip"),
    )?;
    Ok(())
}

/// The tip twist of every design's maneuver on one chart (`compare --plot`), as `stem`.png/.svg.
pub fn compare_tip_plot(runs: &[(String, Record)], stem: &Path) -> Result<(), PlotError> {
    let deg = 180.0 / std::f64::consts::PI;
    let palette = [
        BLACK,
        BLUE,
        RED,
        GREEN,
        MAGENTA,
        CYAN,
        RGBColor(230, 140, 0),
        RGBColor(120, 60, 160),
        RGBColor(100, 100, 100),
        RGBColor(0, 120, 60),
        RGBColor(160, 30, 60),
        RGBColor(60, 160, 200),
    ];
    let series = runs
        .iter()
        .enumerate()
        .map(|(i, (label, rec))| Series {
            label,
            points: xy(&rec.t_s, &rec.theta_tip_rad, deg, 3000),
            colour: palette[i % palette.len()],
            markers: false,
        })
        .collect();
    write_chart(
        &Chart {
            title: "Tip twist after the collective maneuver, every design",
            x_label: "time (s)",
            y_label: "theta_tip (deg)",
            log_x: false,
            range: None,
            series,
        },
        stem,
    )
}

/// The robustness table as a chart: first-mode damping (%) of each design (one marker series)
/// over the changes (x = the change's index, listed in `changes`); an unstable cell is left out.
pub fn robustness_plot(
    designs: &[(String, Vec<Option<f64>>)],
    changes: &[String],
    stem: &Path,
) -> Result<(), PlotError> {
    let palette = [BLACK, BLUE, RED, GREEN, MAGENTA, CYAN];
    let title = "First-mode damping of each design over the robustness changes";
    // The x axis's key, beside the chart.
    let key: String = changes
        .iter()
        .enumerate()
        .map(|(i, c)| format!("{i}\t{c}\n"))
        .collect();
    let key_path = stem.with_extension("changes.txt");
    std::fs::write(&key_path, key).map_err(|error| PlotError::Io {
        path: key_path.display().to_string(),
        error,
    })?;
    let series = designs
        .iter()
        .enumerate()
        .map(|(i, (label, cells))| Series {
            label,
            points: cells
                .iter()
                .enumerate()
                .filter_map(|(x, z)| z.map(|z| (x as f64, 100.0 * z)))
                .collect(),
            colour: palette[i % palette.len()],
            markers: true,
        })
        .collect();
    write_chart(
        &Chart {
            title,
            x_label:
                "change (index into the .changes.txt beside this chart; unstable cells left out)",
            y_label: "first-mode damping (%)",
            log_x: false,
            range: None,
            series,
        },
        stem,
    )
}
