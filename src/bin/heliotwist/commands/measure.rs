//! `heliotwist measure`: the differential twist at the station in a frame file.

use std::path::PathBuf;

use heliotwist::measure::mosaic::{to_mono, MosaicMethod};
use heliotwist::measure::{read_camera_frame, TwistEstimator};
use heliotwist::render::truth::FrameTruth;
use heliotwist::viz::rerun_adapter::Recorder;

use super::{Context, JsonFlag, UsageError};

/// `measure`'s flags.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The frame: 16-bit PNG of the sensor's values, RAW10 (.raw10 packed, .raw/.raw16 in 16 bits;
    /// the camera file gives the size) or the camera's 8-bit JPEG (.jpg).
    frame: PathBuf,
    /// Its ground truth, to report the error.
    #[arg(long, value_name = "FRAME.json")]
    truth: Option<PathBuf>,
    #[command(flatten)]
    json: JsonFlag,
    /// Write a rerun recording of the frame with the detected (and, with --truth, true) edges.
    #[arg(long, value_name = "FILE.rrd")]
    rrd: Option<PathBuf>,
    /// Also measure every rung of the dynamics model in view (the twist along the whole span).
    #[arg(long)]
    all_stations: bool,
    /// With `[render] color_filter = "rggb"`: how the mosaic is made monochrome, `balance` (each
    /// pixel by its channel's response) or `opencv` (OpenCV's demosaicing to grey).
    #[arg(long, value_parser = super::named::<MosaicMethod>(), default_value = "balance")]
    demosaic: MosaicMethod,
    /// A dark frame of the same camera and exposure (capped): subtracted first, taking the hot
    /// pixels and the dark signal's non-uniformity out (any encoding the frame may have).
    #[arg(long, value_name = "DARK.png")]
    dark: Option<PathBuf>,
    /// A flat frame (uniform light, same camera): each pixel's response normalised to the mean.
    #[arg(long, value_name = "FLAT.png")]
    flat: Option<PathBuf>,
    /// How the twist is estimated (default: the scenario's `[sensing] twist_estimator`):
    /// `edge-fit`, or `intensity-fit` (then the pixels fitted by the blade rendered with the
    /// scenario's `[render]` appearance: at the Cramer-Rao bound, ~4 ms more).
    #[arg(long, value_parser = super::named::<TwistEstimator>())]
    estimator: Option<TwistEstimator>,
}

impl Args {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        let scenario = ctx.any_scenario()?;
        let mut measurer = scenario.measurer()?;
        if let Some(e) = self.estimator {
            measurer.config.estimator = e;
        }
        let model = &measurer.camera.model;
        let frame = read_camera_frame(
            &self.frame,
            model.width_px,
            model.height_px,
            measurer.max_dn,
        )?;
        let scene = scenario.scene(measurer.max_dn, true);
        let read =
            |p: &PathBuf| read_camera_frame(p, model.width_px, model.height_px, measurer.max_dn);
        let (dark, flat) = (
            self.dark.as_ref().map(read).transpose()?,
            self.flat.as_ref().map(read).transpose()?,
        );
        let frame = if dark.is_some() || flat.is_some() {
            heliotwist::calibrate::flat::correct(
                &frame,
                dark.as_ref(),
                flat.as_ref(),
                scene.sensor.dark_offset_dn,
                measurer.max_dn,
            )?
        } else {
            frame
        };
        let frame = to_mono(
            &frame,
            &scene.color_filter,
            scene.sensor.dark_offset_dn,
            measurer.max_dn,
            self.demosaic,
        )?;
        let truth = match &self.truth {
            Some(p) => {
                let text = std::fs::read_to_string(p).map_err(|e| {
                    UsageError(format!("cannot read truth file {}: {e}", p.display()))
                })?;
                let t: FrameTruth = serde_json::from_str(&text)
                    .map_err(|e| UsageError(format!("truth file {}: {e}", p.display())))?;
                Some(t)
            }
            None => None,
        };
        let stations = scenario.rung_stations();
        let (result, report) = measurer.report(
            &frame,
            truth
                .as_ref()
                .map(|t| t.station.true_differential_twist_rad),
            self.all_stations.then_some(&stations[..]),
        );
        if let Some(path) = &self.rrd {
            let rec = Recorder::to_file(path)?;
            rec.log_camera(&measurer.camera)?;
            rec.log_frame(0.0, &frame, measurer.max_dn)?;
            rec.log_estimate(0.0, &result, truth.as_ref().map(|t| &t.station.edges))?;
            rec.finish()?;
        }
        if self.json.json {
            println!("{}", serde_json::to_string_pretty(&report)?);
        } else {
            print!("{}", report.to_text(&result));
            for s in report.stations.iter().flatten() {
                match (s.differential_twist_deg, s.sigma_deg, s.total_sigma_deg) {
                    (Some(d), Some(sd), Some(total)) => println!(
                        "  rung {:>3} at {:>7.2} m: {d:>9.4} +/- {sd:.4} deg (total +/- {total:.4})",
                        s.rung, s.station_m
                    ),
                    _ => println!(
                        "  rung {:>3} at {:>7.2} m: invalid ({})",
                        s.rung,
                        s.station_m,
                        s.reason.as_deref().unwrap_or("")
                    ),
                }
            }
        }
        Ok(())
    }
}
