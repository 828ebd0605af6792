//! The identification's stabilisation diagram.

use std::path::Path;

use plotters::prelude::*;

use super::{write_chart, Chart, PlotError, PlotRange, Series};

/// ERA's poles as (natural frequency in Hz, model order, stable), drawn as frequency against
/// order: a mode is a column of stable poles. Written as STEM.png and STEM.svg.
pub fn stabilisation_plot(poles: &[(f64, usize, bool)], stem: &Path) -> Result<(), PlotError> {
    let pick = |stable: bool| -> Vec<(f64, f64)> {
        poles
            .iter()
            .filter(|p| p.2 == stable && p.0 > 0.0)
            .map(|p| (p.0, p.1 as f64))
            .collect()
    };
    let freqs = poles
        .iter()
        .map(|p| p.0)
        .filter(|f| *f > 0.0 && f.is_finite());
    let (lo, hi) = freqs.fold((f64::INFINITY, 0.0_f64), |(a, b), f| (a.min(f), b.max(f)));
    let top = poles.iter().map(|p| p.1).max().unwrap_or(2) as f64;
    let range = (hi > 0.0).then(|| PlotRange {
        x_min: lo / 1.5,
        x_max: hi * 1.5,
        y_min: 0.0,
        y_max: top + 2.0,
    });
    write_chart(
        &Chart {
            title: "Stabilisation diagram (ERA): a mode is a column of stable poles",
            x_label: "natural frequency (Hz)",
            y_label: "model order (states)",
            log_x: true,
            series: vec![
                Series {
                    label: "stable (1 % in frequency, 20 % in damping of the order below)",
                    points: pick(true),
                    colour: BLUE,
                    markers: true,
                },
                Series {
                    label: "not stable",
                    points: pick(false),
                    colour: RGBColor(190, 190, 190),
                    markers: true,
                },
            ],
            range,
        },
        stem,
    )
}
