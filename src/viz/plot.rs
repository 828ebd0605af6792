//! Static pictures drawn with `image` and `imageproc`.

use image::{Rgb, RgbImage};
use imageproc::drawing::{draw_hollow_rect_mut, draw_line_segment_mut};
use imageproc::rect::Rect;

use crate::camera::MountedCamera;
use crate::geometry::DeformedBlade;

const LEADING: Rgb<u8> = Rgb([80, 200, 255]);
const TRAILING: Rgb<u8> = Rgb([255, 190, 60]);
const RUNG: Rgb<u8> = Rgb([150, 150, 150]);
const STATION: Rgb<u8> = Rgb([255, 40, 40]);
const FRAME: Rgb<u8> = Rgb([70, 70, 70]);

/// The camera's view of the blade edges and rungs, with the station marked (thesis Fig. 4.10): a
/// full-resolution image in pixel coordinates. Leading edge blue, trailing edge orange, rungs grey,
/// the station's edge points as red crosses.
pub fn camera_view(camera: &MountedCamera, blade: &DeformedBlade, station_m: f64) -> RgbImage {
    let (w, h) = (camera.model.width_px, camera.model.height_px);
    let mut img = RgbImage::new(w, h);
    draw_hollow_rect_mut(&mut img, Rect::at(0, 0).of_size(w, h), FRAME);
    let span = blade.coning.span_m;
    let samples = 4000;
    let mut prev: [Option<(f32, f32)>; 2] = [None, None];
    for i in 0..=samples {
        let r = span * i as f64 / samples as f64;
        let (le, te) = blade.edges_at(r);
        for (k, (p, colour)) in [(le, LEADING), (te, TRAILING)].into_iter().enumerate() {
            let q = camera
                .pixel_from_blade(&p)
                .ok()
                .map(|q| (q.x as f32, q.y as f32));
            if let (Some(a), Some(b)) = (prev[k], q) {
                draw_line_segment_mut(&mut img, a, b, colour);
            }
            prev[k] = q;
        }
    }
    for &r in &blade.rung_span_m {
        let (le, te) = blade.edges_at(r);
        if let (Ok(a), Ok(b)) = (camera.pixel_from_blade(&le), camera.pixel_from_blade(&te)) {
            draw_line_segment_mut(
                &mut img,
                (a.x as f32, a.y as f32),
                (b.x as f32, b.y as f32),
                RUNG,
            );
        }
    }
    // The station's edge points as thick red X markers, as in Fig. 4.10.
    let (le, te) = blade.edges_at(station_m);
    for p in [le, te] {
        if let Ok(q) = camera.pixel_from_blade(&p) {
            let (x, y) = (q.x as f32, q.y as f32);
            for d in [-1.0_f32, 0.0, 1.0] {
                draw_line_segment_mut(
                    &mut img,
                    (x - 10.0 + d, y - 10.0),
                    (x + 10.0 + d, y + 10.0),
                    STATION,
                );
                draw_line_segment_mut(
                    &mut img,
                    (x - 10.0 + d, y + 10.0),
                    (x + 10.0 + d, y - 10.0),
                    STATION,
                );
            }
        }
    }
    img
}

// ---------------------------------------------------------------------------------------------
// Charts (plotters): time histories, Bode, Nyquist, pole-zero maps. PNG and SVG.

use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;

use crate::sim::report::SimulationRecords;
use crate::sim::Record;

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

fn ensure_font() -> Result<(), PlotError> {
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
    /// Fixed axis ranges ((x0, x1), (y0, y1)); data outside is clipped. None fits the data.
    pub range: Option<((f64, f64), (f64, f64))>,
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
    let (xr, yr) = chart
        .range
        .unwrap_or_else(|| bounds(&chart.series, chart.log_x));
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
                    let inside = |p: &(f64, f64)| chart.range.map_or(true, |((x0, x1), (y0, y1))| {
                        p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1
                    });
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
                    points: xy(&r.t_s, &r.theta_ref, deg, n),
                    colour: BLACK,
                    markers: false,
                },
                Series {
                    label: "theta_1 (root)",
                    points: xy(&r.t_s, &r.theta_1, deg, n),
                    colour: BLUE,
                    markers: false,
                },
                Series {
                    label: "theta_station",
                    points: xy(&r.t_s, &r.theta_station, deg, n),
                    colour: GREEN,
                    markers: false,
                },
                Series {
                    label: "theta_tip",
                    points: xy(&r.t_s, &r.theta_tip, deg, n),
                    colour: RED,
                    markers: false,
                },
            ],
        },
        &dir.join("twist"),
    )?;
    let err: Vec<f64> = r
        .theta_ref
        .iter()
        .zip(&r.theta_1)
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
                    points: xy(&r.t_s, &r.diff_true, deg, n),
                    colour: BLACK,
                    markers: false,
                },
                Series {
                    label: "measured",
                    points: xy(&r.t_s, &r.diff_measured, deg, n),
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
                points: xy(&d.t_s, &d.theta_tip, deg, n),
                colour: RED,
                markers: false,
            }],
        },
        &dir.join("free-decay-tip"),
    )?;
    Ok(())
}

/// Write a record as CSV, one row every `every_s` seconds (SI units; header names the units).
pub fn write_record_csv(r: &Record, every_s: f64, path: &Path) -> Result<(), PlotError> {
    let dt = if r.t_s.len() > 1 {
        r.t_s[1] - r.t_s[0]
    } else {
        every_s
    };
    let every = ((every_s / dt).round() as usize).max(1);
    let mut out = String::from(
        "t_s,theta_ref_rad,theta_1_rad,theta_station_rad,theta_tip_rad,diff_true_rad,diff_measured_rad,current_a,voltage_v,power_w,friction_nm,root_torque_nm\n",
    );
    for i in (0..r.t_s.len()).step_by(every) {
        out.push_str(&format!(
            "{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}\n",
            r.t_s[i],
            r.theta_ref[i],
            r.theta_1[i],
            r.theta_station[i],
            r.theta_tip[i],
            r.diff_true[i],
            r.diff_measured[i],
            r.current_a[i],
            r.voltage_v[i],
            r.power_w[i],
            r.friction_nm[i],
            r.root_torque_nm[i]
        ));
    }
    std::fs::write(path, out).map_err(|error| PlotError::Io {
        path: path.display().to_string(),
        error,
    })
}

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
        ("nyquist-zoom", Some(((-2.5, 2.5), (-2.0, 2.0)))),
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
    let (poles, zeros) = crate::analysis::loops::blade_poles_and_zeros(system);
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
