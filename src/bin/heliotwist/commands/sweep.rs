//! `heliotwist sweep`: scenario keys over a grid or a Monte Carlo, sharded; `sweep merge` joins
//! shards; `sweep plot` draws one- and two-key sweeps.

use std::path::PathBuf;

use heliotwist::experiment::progress_bar;
use heliotwist::experiment::sweep::{merge, plot_sweep, run_sweep, Plan, Shard};

use super::Context;

/// `sweep`'s flags.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Args {
    #[command(subcommand)]
    action: Option<Action>,
    /// The plan (TOML: [run], [grid], [monte_carlo]; see docs/sweeps.md). Cases start from the
    /// plan's `run.base`, else from --config, else from the thesis's scenario.
    #[arg(long, value_name = "FILE.toml", required = false)]
    plan: Option<PathBuf>,
    /// Results folder (created; cases already in it are skipped, so a run resumes).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Run only shard K of N (case k belongs to shard k mod N + 1).
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Threads (default: every core).
    #[arg(long, value_name = "J", value_parser = clap::value_parser!(u64).range(1..))]
    jobs: Option<u64>,
}

#[derive(Debug, clap::Subcommand)]
enum Action {
    /// Join the results folders of several shards into one.
    Merge {
        /// The shards' results folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The merged folder.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Plot an output against the sweep's one or two keys (line plot or heat map).
    Plot {
        /// The results folder.
        dir: PathBuf,
        /// Which output.
        #[arg(long, default_value = "first_mode_damping_ratio")]
        output: String,
    },
}

impl Args {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        match self.action {
            Some(Action::Merge { dirs, out }) => {
                let n = merge(&dirs, &out)?;
                println!(
                    "merged {n} cases from {} folders into {}",
                    dirs.len(),
                    out.display()
                );
                Ok(())
            }
            Some(Action::Plot { dir, output }) => {
                let path = plot_sweep(&dir, &output)?;
                println!("wrote {}", path.display());
                Ok(())
            }
            None => {
                let (Some(plan_path), Some(out)) = (self.plan, self.out) else {
                    return Err(super::UsageError(
                        "sweep needs --plan FILE and --out DIR (or `sweep merge`, `sweep plot`)"
                            .into(),
                    )
                    .into());
                };
                let plan = Plan::load(&plan_path, &ctx.scenario()?)?;
                let shard = self
                    .shard
                    .as_deref()
                    .map(Shard::parse)
                    .transpose()
                    .map_err(|e| super::UsageError(format!("--shard: {e}")))?;
                let bar = progress_bar(true, plan.len() as u64, "cases");
                let summary = run_sweep(
                    &plan,
                    &out,
                    shard,
                    self.jobs.map(|j| j as usize),
                    &|done, total| {
                        bar.set_length(total as u64);
                        bar.set_position(done as u64);
                    },
                )?;
                bar.finish_and_clear();
                println!(
                    "{} cases in the plan, {} in this shard: ran {}, {} already in {}; wrote {}/results.csv and results.parquet",
                    summary.cases,
                    summary.in_shard,
                    summary.ran,
                    summary.skipped,
                    out.display(),
                    out.display()
                );
                Ok(())
            }
        }
    }
}
