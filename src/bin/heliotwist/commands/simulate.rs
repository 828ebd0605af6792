//! `heliotwist simulate`: the maneuver and the free decay with a chosen sensor.

use std::path::PathBuf;

use heliotwist::experiment::simulate::{simulate_recorded, SensorChoice};
use heliotwist::sensing::SensorKind;
use heliotwist::viz::rerun_adapter::Recorder;

use super::{create_dir, parse_probability, Context, JsonFlag, UnstableRun};

/// `simulate`'s flags.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The outer loop's differential-twist sensor.
    #[arg(long, value_parser = super::named::<SensorKind>(), default_value = "ideal")]
    sensor: SensorKind,
    /// Simulated maneuver time in s (default: simulation.duration_s, 6000 s).
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
    /// Switch the outer loop off (inner position loop only).
    #[arg(long)]
    inner_only: bool,
    #[command(flatten)]
    json: JsonFlag,
    /// Write the maneuver's time histories as CSV (one row per second).
    #[arg(long, value_name = "FILE.csv")]
    csv: Option<PathBuf>,
    /// Write time-history plots (PNG and SVG) into this directory.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    /// Image sensor: probability that a frame is lost (0 to 1); the loop holds the last value.
    #[arg(long, value_name = "P", default_value_t = 0.0, value_parser = parse_probability)]
    drop_frames: f64,
    /// Image sensor: seed of the first frame.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write a rerun recording (3D blade and camera, the camera's frames and edges, time series).
    #[arg(long, value_name = "FILE.rrd")]
    rrd: Option<PathBuf>,
    /// Stream to a rerun viewer instead (needs `rerun` on the PATH: pip install rerun-sdk==0.36.3).
    #[arg(long, conflicts_with = "rrd")]
    spawn: bool,
    /// Log a full camera frame (and the 3D blade) every N camera samples (at least 1).
    #[arg(long, value_name = "N", default_value_t = 300, value_parser = clap::value_parser!(u64).range(1..))]
    rrd_frame_every: u64,
    /// Exit 0 even when the closed loop is unstable (the report says `stable: false` either way;
    /// without this flag an unstable run exits with status 3).
    #[arg(long)]
    keep_going: bool,
}

impl Args {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        let mut scenario = ctx.scenario_for(self.duration)?;
        if self.inner_only {
            scenario
                .switch_outer_loop_off()
                .map_err(|e| super::UsageError(format!("--inner-only: {e}")))?;
        }
        let choice = SensorChoice::new(self.sensor, self.seed, self.drop_frames)
            .map_err(|e| super::flag_error("--drop-frames", e))?;
        let recorder = match (&self.rrd, self.spawn) {
            (Some(path), _) => Some(Recorder::to_file(path)?),
            (None, true) => Some(Recorder::spawn()?),
            (None, false) => None,
        };
        let run = simulate_recorded(
            &scenario,
            choice,
            recorder.as_ref(),
            self.rrd_frame_every,
            !self.json.json,
        )?;
        if let Some(rec) = recorder {
            rec.finish()?;
        }
        if let Some(path) = &self.csv {
            run.records.maneuver.write_csv(1.0, path)?;
        }
        if let Some(dir) = &self.plot {
            create_dir(dir)?;
            heliotwist::viz::plot::time_history_plots(&run.records, &run.report.sensor, dir)?;
        }
        if self.json.json {
            println!("{}", serde_json::to_string_pretty(&run.report)?);
        } else {
            print!("{}", run.report.to_table());
        }
        if !run.report.stable {
            let why = run.report.warnings.join("; ");
            if self.keep_going {
                eprintln!("warning: the closed loop is unstable: {why}");
            } else {
                return Err(UnstableRun(why).into());
            }
        }
        Ok(())
    }
}
