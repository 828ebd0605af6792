//! `heliotwist export-state-space`: A, B, C, D with named states, as JSON.

use heliotwist::analysis::loops::{export_state_space, ExportKind};

use super::Context;

/// `export-state-space`'s flags.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Which system: plant (blade + actuator, current in), inner (theta_cmd in), outer (theta_ref in).
    #[arg(long = "loop", value_parser = super::named::<ExportKind>(), default_value = "plant")]
    loop_kind: ExportKind,
    /// JSON output (the only format; accepted for symmetry with the other commands).
    #[arg(long)]
    json: bool,
}

impl Args {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        let system = ctx.scenario()?.closed_loop();
        let exported = export_state_space(&system, self.loop_kind);
        println!("{}", serde_json::to_string_pretty(&exported)?);
        Ok(())
    }
}
