//! The loop's Bode, Nyquist and pole-zero plots (thesis Figs. 3.12, 3.13, 3.17, 3.18).

use std::path::Path;

use plotters::prelude::*;

use super::{write_chart, Chart, PlotError, PlotRange, Series};

/// Bode (magnitude, phase), Nyquist (full and zoomed on -1) and the blade plant's pole-zero map
/// (thesis Figs. 3.12, 3.13, 3.17, 3.18) into `dir`, named after the loop.
pub fn loop_plots(
    system: &crate::sim::ClosedLoop,
    report: &crate::analysis::loops::LoopReport,
    dir: &Path,
) -> Result<(), PlotError> {
    let name = match report.kind {
        crate::analysis::loops::LoopKind::Inner => "inner",
        crate::analysis::loops::LoopKind::Outer => "outer",
    };
    let pts: Vec<_> = report
        .response
        .iter()
        .filter(|p| p.omega_rad_s > 0.0)
        .collect();
    write_chart(
        &Chart {
            title: &format!("Bode magnitude, {name} loop gain"),
            x_label: "frequency (rad/s)",
            y_label: "|L| (dB)",
            log_x: true,
            range: None,
            series: vec![Series {
                label: "|L(j omega)|",
                points: pts
                    .iter()
                    .map(|p| (p.omega_rad_s, p.magnitude_db()))
                    .collect(),
                colour: BLUE,
                markers: false,
            }],
        },
        &dir.join(format!("{name}-bode-magnitude")),
    )?;
    write_chart(
        &Chart {
            title: &format!("Bode phase, {name} loop gain"),
            x_label: "frequency (rad/s)",
            y_label: "phase of L (deg)",
            log_x: true,
            range: None,
            series: vec![Series {
                label: "angle L(j omega)",
                points: pts.iter().map(|p| (p.omega_rad_s, p.phase_deg())).collect(),
                colour: BLUE,
                markers: true,
            }],
        },
        &dir.join(format!("{name}-bode-phase")),
    )?;
    let unit: Vec<(f64, f64)> = (0..=360)
        .map(|k| {
            let a = (k as f64).to_radians();
            (a.cos(), a.sin())
        })
        .collect();
    let nyq: Vec<(f64, f64)> = pts.iter().map(|p| (p.re, p.im)).collect();
    for (suffix, range) in [
        ("nyquist", None),
        (
            "nyquist-zoom",
            Some(PlotRange {
                x_min: -2.5,
                x_max: 2.5,
                y_min: -2.0,
                y_max: 2.0,
            }),
        ),
    ] {
        let data = nyq.clone();
        write_chart(
            &Chart {
                title: &format!("Nyquist, {name} loop gain (critical point -1)"),
                x_label: "Re L",
                y_label: "Im L",
                log_x: false,
                series: vec![
                    Series {
                        label: "L(j omega), omega > 0",
                        points: data,
                        colour: BLUE,
                        markers: false,
                    },
                    Series {
                        label: "unit circle",
                        points: unit.clone(),
                        colour: RGBColor(160, 160, 160),
                        markers: false,
                    },
                    Series {
                        label: "-1",
                        points: vec![(-1.0, 0.0)],
                        colour: RED,
                        markers: true,
                    },
                ],
                range,
            },
            &dir.join(format!("{name}-{suffix}")),
        )?;
    }
    blade_pole_zero_plot(system, dir)
}

/// The blade plant's poles (free root) and zeros (clamped root), thesis Fig. 3.12, as
/// `blade-pole-zero` in `dir`.
fn blade_pole_zero_plot(system: &crate::sim::ClosedLoop, dir: &Path) -> Result<(), PlotError> {
    let pz = crate::analysis::loops::blade_poles_and_zeros(system);
    let (poles, zeros) = (pz.poles, pz.zeros);
    write_chart(
        &Chart {
            title: "Blade plant theta_1 / M_root: poles (free root) and zeros (clamped root)",
            x_label: "Re s (rad/s)",
            y_label: "Im s (rad/s)",
            log_x: false,
            range: None,
            series: vec![
                Series {
                    label: "poles",
                    points: poles.iter().map(|z| (z.re, z.im)).collect(),
                    colour: RED,
                    markers: true,
                },
                Series {
                    label: "zeros",
                    points: zeros.iter().map(|z| (z.re, z.im)).collect(),
                    colour: BLUE,
                    markers: true,
                },
            ],
        },
        &dir.join("blade-pole-zero"),
    )?;
    Ok(())
}
