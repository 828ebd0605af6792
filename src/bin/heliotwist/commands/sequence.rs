//! `heliotwist measure-sequence`: a directory of frames measured at every station, the twist time
//! series written as a record for `identify`.

use std::path::PathBuf;

use heliotwist::experiment::progress_bar;
use heliotwist::experiment::sequence::{list_frames, measure_sequence, measure_video, FrameTimes};
use heliotwist::measure::video::is_video;

use super::{Context, JsonFlag, UsageError};

/// `measure-sequence`'s flags.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The directory of frames (any encoding `measure` reads), measured in time order; or a video
    /// file (.mp4, .avi, .mkv, .mov, .webm: H.264, MJPEG, ... through OpenCV), its frames the
    /// camera's size, measured at their own timestamps.
    dir: PathBuf,
    /// The frames' times: a CSV with columns `frame` (the file name) and `t_s` (default: the
    /// directory's timestamps.csv when there is one).
    #[arg(long, value_name = "FILE.csv", conflicts_with = "rate_hz")]
    timestamps: Option<PathBuf>,
    /// Or a frame rate: frame i (in name order) at i / rate.
    #[arg(long, value_name = "HZ")]
    rate_hz: Option<f64>,
    /// Rungs measured (1 = root), comma-separated; default the sensing rung and
    /// `[sensing] extra_station_rungs`.
    #[arg(long, value_name = "R,R,...", value_delimiter = ',', num_args = 1..)]
    rungs: Option<Vec<usize>>,
    /// Where the series goes (CSV: `t_s`, each rung's twist in rad and its sigma).
    #[arg(long, value_name = "FILE.csv", default_value = "series.csv")]
    out: PathBuf,
    #[command(flatten)]
    json: JsonFlag,
}

impl Args {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        let scenario = ctx.any_scenario()?;
        let rungs = self.rungs.clone().unwrap_or_else(|| {
            std::iter::once(scenario.sensing.station_rung)
                .chain(scenario.sensing.extra_station_rungs.iter().copied())
                .collect()
        });
        let top = scenario.blade.elements + 1;
        if let Some(r) = rungs.iter().find(|r| **r < 2 || **r > top) {
            return Err(UsageError(format!("--rungs {r}: a rung from 2 to {top}")).into());
        }
        if is_video(&self.dir) {
            let bar = indicatif::ProgressBar::new_spinner();
            if self.json.json {
                bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
            }
            let record = measure_video(&scenario, &self.dir, &rungs, &|| bar.inc(1))?;
            bar.finish_and_clear();
            return self.report(&record, record.t_s.len());
        }
        let times = match (&self.timestamps, self.rate_hz) {
            (Some(p), _) => FrameTimes::File(p.clone()),
            (None, Some(hz)) if hz > 0.0 && hz.is_finite() => FrameTimes::Rate(hz),
            (None, Some(hz)) => {
                return Err(UsageError(format!("--rate-hz {hz}: a rate > 0")).into())
            }
            (None, None) if self.dir.join("timestamps.csv").is_file() => {
                FrameTimes::File(self.dir.join("timestamps.csv"))
            }
            (None, None) => {
                return Err(UsageError(format!(
                    "{}: no timestamps.csv there; give --timestamps FILE.csv or --rate-hz HZ",
                    self.dir.display()
                ))
                .into())
            }
        };
        let frames = list_frames(&self.dir, &times).map_err(UsageError)?;
        let bar = progress_bar(!self.json.json, frames.len() as u64, "frames");
        let record = measure_sequence(&scenario, &frames, &rungs, &|| bar.inc(1))?;
        bar.finish_and_clear();
        self.report(&record, frames.len())
    }

    /// Write the record and say what it holds.
    fn report(
        &self,
        record: &heliotwist::identify::series::Record,
        frames: usize,
    ) -> super::CmdResult {
        if record.t_s.is_empty() {
            return Err(UsageError(format!("{}: no frame in it", self.dir.display())).into());
        }
        record.write_csv(&self.out)?;
        let valid: Vec<usize> = record
            .channels
            .iter()
            .map(|c| c.values.iter().filter(|v| v.is_finite()).count())
            .collect();
        if self.json.json {
            let channels: Vec<serde_json::Value> = record
                .channels
                .iter()
                .zip(&valid)
                .map(|(c, v)| serde_json::json!({"name": c.name, "valid_frames": v}))
                .collect();
            println!(
                "{}",
                serde_json::to_string_pretty(&serde_json::json!({
                    "frames": frames,
                    "first_t_s": record.t_s[0],
                    "last_t_s": record.t_s[record.t_s.len() - 1],
                    "channels": channels,
                    "out": self.out,
                }))?
            );
        } else {
            println!(
                "{} frames from {} s to {} s; valid per rung: {}; written to {}",
                frames,
                record.t_s[0],
                record.t_s[record.t_s.len() - 1],
                record
                    .channels
                    .iter()
                    .zip(&valid)
                    .map(|(c, v)| format!("{} {v}", c.name))
                    .collect::<Vec<_>>()
                    .join(", "),
                self.out.display()
            );
        }
        Ok(())
    }
}
