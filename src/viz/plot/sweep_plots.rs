//! Pictures of a parameter sweep: an output against one parameter, a heat map over two, and the
//! focus study's bound and RMS against the focus.

use std::path::Path;

use plotters::prelude::*;

use super::{ensure_font, write_chart, Chart, PlotError, Series};

/// An output against one swept parameter, as `stem.png` and `stem.svg`.
pub fn sweep_line(
    x_label: &str,
    y_label: &str,
    points: Vec<(f64, f64)>,
    log_x: bool,
    stem: &Path,
) -> Result<(), PlotError> {
    write_chart(
        &Chart {
            title: &format!("{y_label} against {x_label}"),
            x_label,
            y_label,
            log_x,
            series: vec![Series {
                label: y_label,
                points,
                colour: BLUE,
                markers: true,
            }],
            range: None,
        },
        stem,
    )
}

/// A heat map of `z[i][j]` (row i: the i-th y value; column j: the j-th x value; None: no value,
/// drawn grey) as `stem.png`, with the values written in the cells.
pub fn sweep_heat_map(
    x_label: &str,
    y_label: &str,
    z_label: &str,
    x_values: &[String],
    y_values: &[String],
    z: &[Vec<Option<f64>>],
    stem: &Path,
) -> Result<(), PlotError> {
    ensure_font()?;
    let png = stem.with_extension("png");
    let err = |m: String| PlotError::Draw {
        path: png.display().to_string(),
        message: m,
    };
    let root = BitMapBackend::new(&png, (1000, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let (nx, ny) = (x_values.len().max(1), y_values.len().max(1));
    let finite: Vec<f64> = z
        .iter()
        .flatten()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("{z_label} over {x_label} x {y_label}"),
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(110)
        .build_cartesian_2d(
            // plotters' segmented range includes its end: n segments for 0..n-1.
            (0..nx - 1).into_segmented(),
            (0..ny - 1).into_segmented(),
        )
        .map_err(|e| err(e.to_string()))?;
    let label = |values: &[String], v: &SegmentValue<usize>| match v {
        SegmentValue::CenterOf(i) => values.get(*i).cloned().unwrap_or_default(),
        _ => String::new(),
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_labels(nx)
        .y_labels(ny)
        .x_label_formatter(&|v| label(x_values, v))
        .y_label_formatter(&|v| label(y_values, v))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    for (i, row) in z.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            let colour = match v {
                Some(v) if v.is_finite() && hi > lo => {
                    let t = (v - lo) / (hi - lo);
                    RGBColor(
                        (40.0 + 215.0 * t) as u8,
                        (60.0 + 140.0 * t) as u8,
                        (160.0 - 120.0 * t) as u8,
                    )
                }
                Some(v) if v.is_finite() => RGBColor(120, 130, 100),
                _ => RGBColor(200, 200, 200),
            };
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [
                        (SegmentValue::Exact(j), SegmentValue::Exact(i)),
                        (SegmentValue::Exact(j + 1), SegmentValue::Exact(i + 1)),
                    ],
                    colour.filled(),
                )))
                .map_err(|e| err(e.to_string()))?;
        }
    }
    for (i, row) in z.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            let text = v.map_or("n/a".to_string(), |v| format!("{v:.3e}"));
            chart
                .draw_series(std::iter::once(Text::new(
                    text,
                    (SegmentValue::CenterOf(j), SegmentValue::CenterOf(i)),
                    ("sans-serif", 14).into_font().color(&BLACK),
                )))
                .map_err(|e| err(e.to_string()))?;
        }
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// One station of a focus study ([`focus_plot`]): its label, the bound and the measured RMS
/// (deg) against the inverse focus distance (1/m; 0 is infinity).
pub struct FocusCurve {
    /// "rung 6 (52.6 m)".
    pub label: String,
    /// (1 / focus m, bound deg).
    pub bound: Vec<(f64, f64)>,
    /// (1 / focus m, RMS deg) where frames were measured.
    pub measured: Vec<(f64, f64)>,
}

/// The focus study's picture: each station's Cramer-Rao bound (line) and measured RMS (markers)
/// against the inverse focus distance, as `stem.png` and `stem.svg`.
pub fn focus_plot(curves: &[FocusCurve], stem: &Path) -> Result<(), PlotError> {
    const COLOURS: [RGBColor; 4] = [BLUE, RED, RGBColor(0, 140, 0), MAGENTA];
    let labels: Vec<(String, String)> = curves
        .iter()
        .map(|c| {
            (
                format!("{}: bound", c.label),
                format!("{}: measured RMS", c.label),
            )
        })
        .collect();
    let mut series = Vec::new();
    for (k, (c, (lb, lm))) in curves.iter().zip(&labels).enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        series.push(Series {
            label: lb,
            points: c.bound.clone(),
            colour,
            markers: false,
        });
        series.push(Series {
            label: lm,
            points: c.measured.clone(),
            colour,
            markers: true,
        });
    }
    write_chart(
        &Chart {
            title: "Where to focus: the twist's bound and measured RMS at each station",
            x_label: "1 / focus distance (1/m; 0 = infinity)",
            y_label: "twist (deg, 1 sigma)",
            log_x: false,
            series,
            range: None,
        },
        stem,
    )
}
