//! `heliotwist calibrate`: the camera's roll on its mount, from frames of a settled blade.

use std::path::PathBuf;

use anyhow::Context as _;
use heliotwist::measure::calibrate::{CombinedRoll, RollCalibrator, RollEstimate};
use heliotwist::measure::read_camera_frame;

use super::{Context, JsonFlag, UsageError};

/// `calibrate`'s flags.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Frames of the blade at rest (no differential twist), from the camera to calibrate.
    #[arg(required = true, value_name = "FRAME.png")]
    frames: Vec<PathBuf>,
    #[command(flatten)]
    json: JsonFlag,
    /// Write a scenario fragment (`[camera] roll_deg = ...`) that `--config` accepts.
    #[arg(long, value_name = "FILE.toml")]
    out: Option<PathBuf>,
}

#[derive(serde::Serialize)]
struct FrameRoll {
    frame: String,
    #[serde(flatten)]
    estimate: RollEstimate,
}

#[derive(serde::Serialize)]
struct Output {
    roll_deg: f64,
    sigma_deg: f64,
    frames: Vec<FrameRoll>,
}

impl Args {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        let s = ctx.scenario()?;
        let camera = s.mounted_camera()?;
        let (w, h, max_dn) = (
            camera.model.width_px,
            camera.model.height_px,
            camera.model.max_dn(),
        );
        let calibrator = RollCalibrator::new(camera, s.blade.chord_m, s.coning());
        let mut frames = Vec::new();
        for path in &self.frames {
            let frame = read_camera_frame(path, w, h, max_dn)?;
            let estimate = calibrator
                .estimate(&frame)
                .map_err(|e| UsageError(format!("{}: {e}", path.display())))?;
            frames.push(FrameRoll {
                frame: path.display().to_string(),
                estimate,
            });
        }
        let estimates: Vec<RollEstimate> = frames.iter().map(|f| f.estimate).collect();
        let Some(CombinedRoll {
            roll_deg: roll,
            sigma_deg: sigma,
        }) = CombinedRoll::of(&estimates)
        else {
            return Err(UsageError("no frame to calibrate from".into()).into());
        };
        if let Some(path) = &self.out {
            let text = format!(
                "# Written by `heliotwist calibrate` from {} frame(s): the camera's roll on its mount,\n\
                 # {roll:.5} +/- {sigma:.5} deg. Pass with --config (other keys keep their defaults).\n\
                 [camera]\nroll_deg = {roll:.6}\n",
                frames.len()
            );
            std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
        }
        if self.json.json {
            let out = Output {
                roll_deg: roll,
                sigma_deg: sigma,
                frames,
            };
            println!("{}", serde_json::to_string_pretty(&out)?);
        } else {
            println!(
                "camera roll on its mount: {roll:.5} +/- {sigma:.5} deg from {} frame(s) (assumes a settled blade: no differential twist)",
                frames.len()
            );
            for f in &frames {
                println!(
                    "  {}: {:.5} +/- {:.5} deg ({} rows, residual {:.3} px)",
                    f.frame,
                    f.estimate.roll_deg,
                    f.estimate.sigma_deg,
                    f.estimate.rows,
                    f.estimate.residual_px
                );
            }
            if let Some(path) = &self.out {
                println!("wrote {} (use it with --config)", path.display());
            }
        }
        Ok(())
    }
}
