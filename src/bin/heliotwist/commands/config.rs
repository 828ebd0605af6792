//! `heliotwist config`: print the documented default scenario, or check one.

use anyhow::Context as _;
use heliotwist::scenario::DEFAULT_SCENARIO_TOML;

use super::{Context, UsageError};

/// `config`'s flags.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print the documented default scenario (the thesis's values).
    #[arg(long)]
    print_default: bool,
    /// Validate the scenario given with --config and print it with every value resolved.
    #[arg(long)]
    check: bool,
}

impl Args {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        if self.print_default {
            print!("{DEFAULT_SCENARIO_TOML}");
            return Ok(());
        }
        if self.check {
            let scenario = ctx.any_scenario()?;
            print!(
                "{}",
                toml::to_string_pretty(&scenario).context("serialising the scenario")?
            );
            return Ok(());
        }
        Err(UsageError(
            "config needs --print-default or --check (see `heliotwist config --help`)".into(),
        )
        .into())
    }
}
