//! Charts drawn with plotters (PNG and SVG): the chart type here, the pictures in [`mod@camera_view`],
//! [`mod@sim_plots`] (time histories) and [`mod@loop_plots`] (Bode, Nyquist, pole-zero).

pub mod camera_view;
pub mod identify_plots;
pub mod loop_plots;
pub mod sim_plots;
pub mod sweep_plots;

use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;

pub use camera_view::camera_view;
pub use identify_plots::stabilisation_plot;
pub use loop_plots::loop_plots;
pub use sim_plots::{compare_tip_plot, robustness_plot, time_history_plots};
pub use sweep_plots::{focus_plot, sweep_heat_map, sweep_line, FocusCurve};

/// Where the DejaVu font is looked for (Debian's fonts-dejavu-core, installed by scripts/setup.sh).
pub const FONT_PATHS: [&str; 2] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
];

/// Why a plot could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// No usable font for the labels.
    #[error("no font for plot labels: install fonts-dejavu-core (looked in {0})")]
    NoFont(String),
    /// Drawing or writing failed.
    #[error("plotting {path} failed: {message}")]
    Draw {
        /// The output file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// Writing a data file failed.
    #[error("writing {path}: {error}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        error: std::io::Error,
    },
}

impl PlotError {
    /// A plot that cannot be drawn or written is the run's.
    pub fn kind(&self) -> crate::validate::ErrorKind {
        crate::validate::ErrorKind::Run
    }
}

pub(crate) fn ensure_font() -> Result<(), PlotError> {
    static FONT: OnceLock<bool> = OnceLock::new();
    let ok = *FONT.get_or_init(|| {
        FONT_PATHS.iter().any(|p| match std::fs::read(p) {
            Ok(bytes) => {
                let leaked: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                plotters::style::register_font("sans-serif", FontStyle::Normal, leaked).is_ok()
            }
            Err(_) => false,
        })
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::NoFont(FONT_PATHS.join(", ")))
    }
}

/// One line on a chart.
pub struct Series<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub colour: RGBColor,
    /// Draw markers instead of a line.
    pub markers: bool,
}

/// A 2D chart with labelled axes.
pub struct Chart<'a> {
    /// Title.
    pub title: &'a str,
    /// X axis label with unit.
    pub x_label: &'a str,
    /// Y axis label with unit.
    pub y_label: &'a str,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// The data.
    pub series: Vec<Series<'a>>,
    /// Fixed axis ranges; data outside is clipped. None fits the data.
    pub range: Option<PlotRange>,
}

/// Fixed axis ranges of a chart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotRange {
    /// Left end of the x axis.
    pub x_min: f64,
    /// Right end of the x axis.
    pub x_max: f64,
    /// Bottom of the y axis.
    pub y_min: f64,
    /// Top of the y axis.
    pub y_max: f64,
}

fn bounds(series: &[Series<'_>], log_x: bool) -> ((f64, f64), (f64, f64)) {
    let mut xr = (f64::INFINITY, f64::NEG_INFINITY);
    let mut yr = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for &(x, y) in &s.points {
            if x.is_finite() && y.is_finite() && (!log_x || x > 0.0) {
                xr = (xr.0.min(x), xr.1.max(x));
                yr = (yr.0.min(y), yr.1.max(y));
            }
        }
    }
    if !xr.0.is_finite() {
        xr = (if log_x { 1e-3 } else { 0.0 }, 1.0);
    }
    if !yr.0.is_finite() {
        yr = (-1.0, 1.0);
    }
    if yr.1 - yr.0 < 1e-300 {
        yr = (yr.0 - 1.0, yr.1 + 1.0);
    }
    let pad = 0.05 * (yr.1 - yr.0);
    (xr, (yr.0 - pad, yr.1 + pad))
}

fn draw_chart<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    chart: &Chart<'_>,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (xr, yr) = chart.range.map_or_else(
        || bounds(&chart.series, chart.log_x),
        |r| ((r.x_min, r.x_max), (r.y_min, r.y_max)),
    );
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(chart.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(80);
    macro_rules! body {
        ($ctx:expr) => {{
            let mut ctx = $ctx;
            ctx.configure_mesh()
                .x_desc(chart.x_label)
                .y_desc(chart.y_label)
                .x_labels(10)
                .x_label_formatter(&|v| significant(*v))
                .label_style(("sans-serif", 14))
                .draw()
                .map_err(|e| e.to_string())?;
            for s in &chart.series {
                let colour = s.colour;
                let pts: Vec<(f64, f64)> = s
                    .points
                    .iter()
                    .copied()
                    .filter(|(x, y)| x.is_finite() && y.is_finite() && (!chart.log_x || *x > 0.0))
                    .collect();
                if s.markers {
                    ctx.draw_series(pts.iter().map(|&p| Cross::new(p, 5, colour.stroke_width(2))))
                        .map_err(|e| e.to_string())?
                        .label(s.label)
                        .legend(move |(x, y)| Cross::new((x + 10, y), 5, colour.stroke_width(2)));
                } else {
                    // With fixed ranges, draw only the runs inside them (no lines along the border).
                    let inside = |p: &(f64, f64)| {
                        chart.range.is_none_or(|r| {
                            p.0 >= r.x_min && p.0 <= r.x_max && p.1 >= r.y_min && p.1 <= r.y_max
                        })
                    };
                    let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
                    for p in pts {
                        if inside(&p) {
                            if let Some(r) = runs.last_mut() {
                                r.push(p);
                            }
                        } else if runs.last().is_some_and(|r| !r.is_empty()) {
                            runs.push(Vec::new());
                        }
                    }
                    for (k, run) in runs.into_iter().enumerate() {
                        let drawn = ctx
                            .draw_series(LineSeries::new(run, colour.stroke_width(2)))
                            .map_err(|e| e.to_string())?;
                        if k == 0 {
                            drawn.label(s.label).legend(move |(x, y)| {
                                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                            });
                        }
                    }
                }
            }
            ctx.configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()
                .map_err(|e| e.to_string())?;
        }};
    }
    if chart.log_x {
        body!(builder
            .build_cartesian_2d((xr.0..xr.1).log_scale(), yr.0..yr.1)
            .map_err(|e| e.to_string())?);
    } else {
        body!(builder
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(|e| e.to_string())?);
    }
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

/// An axis label with at most 4 significant digits (no `0.30000000000000004`).
fn significant(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (3 - v.abs().log10().floor() as i32).max(0) as usize;
    let text = format!("{v:.digits$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// Write a chart as `stem.png` (1200 x 700) and `stem.svg`.
pub fn write_chart(chart: &Chart<'_>, stem: &Path) -> Result<(), PlotError> {
    ensure_font()?;
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let err = |p: &Path, message: String| PlotError::Draw {
        path: p.display().to_string(),
        message,
    };
    draw_chart(
        BitMapBackend::new(&png, (1200, 700)).into_drawing_area(),
        chart,
    )
    .map_err(|m| err(&png, m))?;
    draw_chart(
        SVGBackend::new(&svg, (1200, 700)).into_drawing_area(),
        chart,
    )
    .map_err(|m| err(&svg, m))?;
    Ok(())
}
