//! `heliotwist resolution`: the camera's resolution at the station, optionally measured.

use heliotwist::analysis::resolution::{resolution_report, ResolutionReport};
use heliotwist::experiment::accuracy::{monte_carlo, twist_bound, AccuracyReport, PriorMode};
use heliotwist::experiment::focus::{focus_study, FocusPlan};
use heliotwist::scenario::{FocusDistance, MIN_FOCUS_M};

/// A focus distance: metres above 0.05, or "inf" / "infinity".
fn parse_focus(s: &str) -> Result<FocusDistance, String> {
    match s.parse()? {
        FocusDistance::Metres(m) if !(m.is_finite() && m >= MIN_FOCUS_M) => Err(format!(
            "{s:?}: a focus distance is metres ({MIN_FOCUS_M} or more) or \"inf\""
        )),
        f => Ok(f),
    }
}

use super::{parse_twist_deg, CameraFlag, Context, JsonFlag, UsageError};

/// `resolution`'s flags.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Sensing station span position in m (default: the scenario's sensing rung, 52.63 m).
    #[arg(
        long,
        value_name = "M",
        allow_negative_numbers = true,
        conflicts_with = "stations"
    )]
    station: Option<f64>,
    /// Several stations, comma-separated (m), for a table along the span.
    #[arg(
        long,
        value_name = "A,B,C",
        value_delimiter = ',',
        num_args = 1..,
        allow_negative_numbers = true
    )]
    stations: Option<Vec<f64>>,
    /// Also measure: render and measure --count frames (twist -45..45 deg, collective and
    /// cyclic, random coning, default noise) at the scenario's station and report the RMS error.
    #[arg(long)]
    measured: bool,
    /// Frames for --measured (at least 1).
    #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u64).range(1..))]
    count: u64,
    /// Also the Cramer-Rao bound of the station's twist from the frame's own signal, blur and noise
    /// model (the pixels the measurement reads; the twist's span derivatives and the coning as
    /// nuisance), at a collective of --crlb-twist-deg.
    #[arg(long)]
    crlb: bool,
    /// The collective twist (deg) the bound is taken at.
    #[arg(long, value_name = "DEG", default_value_t = 5.0, allow_negative_numbers = true, value_parser = parse_twist_deg)]
    crlb_twist_deg: f64,
    /// Where to focus: for each focus distance of --focus-m and each station of --rungs, the blur
    /// disc, the Cramer-Rao bound (at --crlb-twist-deg collective) through each pixel's own
    /// defocus, the twist measured on --focus-frames rendered frames, and the focus recommended
    /// for all the stations. The lens's f-number is the camera file's (or `[camera] f_number`).
    #[arg(long, conflicts_with_all = ["measured", "crlb", "station", "stations"])]
    focus: bool,
    /// Focus distances for --focus (m, or "inf"), comma-separated.
    #[arg(
        long,
        value_name = "M,M,...",
        value_delimiter = ',',
        num_args = 1..,
        value_parser = parse_focus,
        default_value = "20,30,40,52.6,60,72,85,100,130,170,210,inf"
    )]
    focus_m: Vec<FocusDistance>,
    /// Stations for --focus (rungs, 1 = root); default the scenario's sensing rung and its
    /// further stations (`[sensing] extra_station_rungs`).
    #[arg(long, value_name = "R,R,...", value_delimiter = ',', num_args = 1..)]
    rungs: Option<Vec<usize>>,
    /// Frames measured per focus and station for --focus (0: the bound alone).
    #[arg(long, value_name = "N", default_value_t = 40)]
    focus_frames: usize,
    /// With --focus, also draw the bound and the measured RMS against the focus as STEM.png and
    /// STEM.svg.
    #[arg(long, value_name = "STEM", requires = "focus")]
    plot: Option<std::path::PathBuf>,
    #[command(flatten)]
    camera: CameraFlag,
    #[command(flatten)]
    json: JsonFlag,
}

/// `resolution --json`: the geometric report, with the measured figures when `--measured`.
#[derive(serde::Serialize)]
struct Output<'a> {
    #[serde(flatten)]
    report: &'a ResolutionReport,
    #[serde(skip_serializing_if = "Option::is_none")]
    measured_rms_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    measured_bias_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    measured: Option<&'a AccuracyReport>,
    /// The bound (deg), with the nuisance parameters.
    #[serde(skip_serializing_if = "Option::is_none")]
    crlb_deg: Option<f64>,
    /// The bound (deg) with the twist's shape and the coning known.
    #[serde(skip_serializing_if = "Option::is_none")]
    crlb_known_shape_deg: Option<f64>,
}

impl Args {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        let scenario = self.camera.apply(ctx.any_scenario()?)?;
        if self.focus {
            return self.run_focus(&scenario);
        }
        let cam = scenario.mounted_camera()?;
        let stations = match (self.station, self.stations) {
            (_, Some(list)) => list,
            (Some(s), None) => vec![s],
            (None, None) => vec![scenario.station_m()],
        };
        let report = resolution_report(&cam, scenario.blade.chord_m, scenario.coning(), &stations)
            .map_err(|e| UsageError(e.to_string()))?;
        let mc = if self.measured {
            Some(monte_carlo(
                &scenario,
                self.count as usize,
                1,
                PriorMode::None,
            )?)
        } else {
            None
        };
        let bound = if self.crlb {
            Some(twist_bound(&scenario, self.crlb_twist_deg)?.ok_or_else(|| {
                UsageError(format!(
                    "--crlb: the station's edges are not in the frame at {} deg",
                    self.crlb_twist_deg
                ))
            })?)
        } else {
            None
        };
        if self.json.json {
            let out = Output {
                report: &report,
                measured_rms_deg: mc.as_ref().map(|m| m.measured_rms_deg),
                measured_bias_deg: mc.as_ref().map(|m| m.measured_bias_deg),
                measured: mc.as_ref(),
                crlb_deg: bound.map(|b| b.sigma_rad.to_degrees()),
                crlb_known_shape_deg: bound.map(|b| b.sigma_known_shape_rad.to_degrees()),
            };
            println!("{}", serde_json::to_string_pretty(&out)?);
        } else {
            print!("{}", report.to_table());
            if let Some(m) = &mc {
                println!(
                    "\nMeasured on {} rendered frames ({} valid): RMS error {:.4} deg, bias {:+.4} deg, max {:.4} deg; one-pixel figure {:.4} deg.",
                    m.count, m.valid, m.measured_rms_deg, m.measured_bias_deg, m.max_abs_error_deg, report.primary.twist_resolution_deg
                );
            }
            if let Some(b) = bound {
                println!(
                    "\nCramer-Rao bound of the station's twist at {} deg collective: {:.5} deg (the twist's span derivatives and the coning as nuisance; {:.5} deg with them known), from the {} pixels the measurement reads.",
                    self.crlb_twist_deg,
                    b.sigma_rad.to_degrees(),
                    b.sigma_known_shape_rad.to_degrees(),
                    b.pixels
                );
            }
        }
        Ok(())
    }

    /// `resolution --focus`.
    fn run_focus(&self, scenario: &heliotwist::scenario::Scenario) -> super::CmdResult {
        let rungs = self.rungs.clone().unwrap_or_else(|| {
            let mut r = vec![scenario.sensing.station_rung];
            r.extend(&scenario.sensing.extra_station_rungs);
            r
        });
        let top = scenario.blade.elements + 1;
        if let Some(bad) = rungs.iter().find(|&&r| r < 2 || r > top) {
            return Err(UsageError(format!(
                "--rungs: rung {bad} is not a station on this blade (2 to {top}; 1 is the root)"
            ))
            .into());
        }
        let plan = FocusPlan {
            focus: self.focus_m.clone(),
            rungs,
            frames: self.focus_frames,
            twist_deg: self.crlb_twist_deg,
            seed: 1,
        };
        let bar = heliotwist::experiment::progress_bar(
            !self.json.json,
            (plan.focus.len() * plan.rungs.len()) as u64,
            "focus x station",
        );
        let study = focus_study(scenario, &plan, || bar.inc(1))?;
        bar.finish_and_clear();
        if let Some(stem) = &self.plot {
            let x =
                |r: &heliotwist::experiment::focus::FocusRow| r.focus_m.map_or(0.0, |m| 1.0 / m);
            let curves: Vec<heliotwist::viz::plot::FocusCurve> = plan
                .rungs
                .iter()
                .enumerate()
                .map(|(k, rung)| heliotwist::viz::plot::FocusCurve {
                    label: format!("rung {rung} ({:.1} m)", study.rows[0].cells[k].station_m),
                    bound: study
                        .rows
                        .iter()
                        .filter_map(|r| Some((x(r), r.cells[k].crlb_deg?)))
                        .collect(),
                    measured: study
                        .rows
                        .iter()
                        .filter_map(|r| Some((x(r), r.cells[k].measured_rms_deg?)))
                        .collect(),
                })
                .collect();
            heliotwist::viz::plot::focus_plot(&curves, stem)?;
        }
        if self.json.json {
            println!("{}", serde_json::to_string_pretty(&study)?);
        } else {
            print!("{}", study.to_table());
        }
        Ok(())
    }
}
