//! `heliotwist export-state-space`: A, B, C, D with named states, as JSON.

use heliotwist::analysis::loops::{export_continuous, export_frame_law, ExportKind};

use super::{Context, UsageError};

/// `export-state-space`'s flags.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Which system: plant (blade + actuator, current in), inner (theta_cmd in), outer (theta_ref
    /// in), frame (a frame-lqg law's discrete matrices and its sampled loop).
    #[arg(long = "loop", value_parser = super::named::<ExportKind>(), default_value = "plant")]
    loop_kind: ExportKind,
    /// JSON output (the only format; accepted for symmetry with the other commands).
    #[arg(long)]
    json: bool,
}

impl Args {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        let scenario = ctx.scenario()?;
        let system = scenario.closed_loop();
        if self.loop_kind == ExportKind::Frame {
            let exported = export_frame_law(&system).ok_or_else(|| {
                UsageError(format!(
                    "controller.kind = \"{}\" is a continuous design: --loop frame exports a frame-lqg law",
                    scenario.controller.kind.name()
                ))
            })?;
            println!("{}", serde_json::to_string_pretty(&exported)?);
        } else {
            let exported = export_continuous(&system, self.loop_kind)
                .map_err(|e| super::flag_error("--loop", e))?;
            println!("{}", serde_json::to_string_pretty(&exported)?);
        }
        Ok(())
    }
}
