//! `heliotwist analyze`: margins of the inner or outer loop, and their plots.

use std::path::PathBuf;

use heliotwist::analysis::loops::{analyze_loop, LoopKind};

use super::{create_dir, Context, JsonFlag, UsageError};

/// `analyze`'s flags.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Which loop.
    #[arg(long = "loop", value_parser = super::named::<LoopKind>(), default_value = "outer")]
    loop_kind: LoopKind,
    #[command(flatten)]
    json: JsonFlag,
    /// Write Bode, Nyquist and pole-zero plots (PNG and SVG) into this directory.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
}

impl Args {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        let scenario = ctx.scenario()?;
        let system = scenario.closed_loop();
        if system.law.inner_gain().is_none() {
            return Err(UsageError(format!(
                "controller.kind = \"{}\" is not a position-source design: the inner and outer loop analyses apply to smith-thesis, wave-absorbing and lqg",
                scenario.controller.kind.name()
            ))
            .into());
        }
        if self.loop_kind == LoopKind::Outer && system.law.frame().is_some() {
            return Err(UsageError(
                "controller.kind = \"frame-lqg\" is sampled at the camera's frames: its margins are not a continuous loop's; its modes are in `simulate` and `export-state-space --loop frame`".into(),
            )
            .into());
        }
        if self.loop_kind == LoopKind::Outer && !system.law.uses_sensor() {
            return Err(UsageError(
                "the outer loop is off (controller.outer_gain is 0, or the design's gain is 0): there is no outer loop to analyse".into(),
            )
            .into());
        }
        let report = analyze_loop(&system, self.loop_kind);
        if let Some(dir) = &self.plot {
            create_dir(dir)?;
            heliotwist::viz::plot::loop_plots(&system, &report, dir)?;
        }
        if self.json.json {
            println!("{}", serde_json::to_string_pretty(&report)?);
        } else {
            print!("{}", report.to_table());
        }
        Ok(())
    }
}
