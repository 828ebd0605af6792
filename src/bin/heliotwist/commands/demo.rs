//! `heliotwist demo`: the closed loop with each sensor, summary, plots and recording in one folder.

use std::path::PathBuf;

use heliotwist::experiment::demo::run_demo;

use super::Context;

/// `demo`'s flags.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output folder (created).
    #[arg(long, value_name = "DIR", default_value = "out")]
    out: PathBuf,
    /// Simulated maneuver time (s) (default: simulation.duration_s).
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
}

impl Args {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        let scenario = ctx.scenario_for(self.duration)?;
        let summary = run_demo(&scenario, &self.out, &mut |line| eprintln!("{line}"))?;
        print!("{}", summary.to_table());
        Ok(())
    }
}
