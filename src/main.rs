//! The `heliotwist` command line: thin, one function per subcommand, no physics.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context as _;
use clap::{Parser, Subcommand};

use heliotwist::blade::report::ModesReport;
use heliotwist::blade::LadderModel;
use heliotwist::scenario::{Scenario, ScenarioError, DEFAULT_SCENARIO_TOML};
use heliotwist::viz::rerun_adapter::Recorder;

/// Sense and control the twist of a heliogyro blade with a root-mounted camera (after Smith 2015).
#[derive(Debug, Parser)]
#[command(name = "heliotwist", version, about, long_about = None)]
struct Cli {
    /// Scenario file (TOML). Without it, the thesis defaults (`heliotwist config --print-default`).
    #[arg(long, global = true, value_name = "FILE")]
    config: Option<PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print or check scenario files.
    Config {
        /// Print the documented default scenario (the thesis's values).
        #[arg(long)]
        print_default: bool,
        /// Validate the scenario given with --config and print it with every value resolved.
        #[arg(long)]
        check: bool,
    },
    /// Twist modes of the membrane-ladder blade: clamped root (MacNeal's condition) and free root.
    Modes {
        /// Number of elements N (overrides blade.elements; the station keeps its span position).
        #[arg(long, value_name = "N")]
        elements: Option<usize>,
        /// Tip mass in kg (overrides blade.tip_mass_kg).
        #[arg(long, value_name = "KG", allow_negative_numbers = true)]
        tip_mass: Option<f64>,
        /// How many modes of each family to list.
        #[arg(long, value_name = "K", default_value_t = 8)]
        count: usize,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Also write the mode shapes to a rerun recording.
        #[arg(long, value_name = "FILE.rrd")]
        rrd: Option<PathBuf>,
    },
}

/// An error the user can fix in their input: exit status 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
struct UsageError(String);

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            if err.downcast_ref::<ScenarioError>().is_some()
                || err.downcast_ref::<UsageError>().is_some()
            {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Config {
            print_default,
            check,
        } => cmd_config(cli.config.as_deref(), print_default, check),
        Command::Modes {
            elements,
            tip_mass,
            count,
            json,
            rrd,
        } => cmd_modes(
            cli.config.as_deref(),
            elements,
            tip_mass,
            count,
            json,
            rrd.as_deref(),
        ),
    }
}

fn cmd_config(config: Option<&Path>, print_default: bool, check: bool) -> anyhow::Result<()> {
    if print_default {
        print!("{DEFAULT_SCENARIO_TOML}");
        return Ok(());
    }
    if check {
        let scenario = Scenario::load_or_default(config)?;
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

fn cmd_modes(
    config: Option<&Path>,
    elements: Option<usize>,
    tip_mass: Option<f64>,
    count: usize,
    json: bool,
    rrd: Option<&Path>,
) -> anyhow::Result<()> {
    let mut scenario = Scenario::load_or_default(config)?;
    if let Some(n) = elements {
        scenario.set_elements(n)?;
    }
    if let Some(m) = tip_mass {
        scenario.blade.tip_mass_kg = m;
        scenario.validate()?;
    }
    if count == 0 {
        return Err(UsageError("--count must be at least 1".into()).into());
    }
    let model = LadderModel::new(&scenario.blade_params());
    let report = ModesReport::compute(&model, count)?;
    if let Some(path) = rrd {
        let rec = Recorder::to_file(path)?;
        let y_scale = scenario.blade.span_m / 20.0;
        rec.log_mode_shapes(
            "clamped",
            &model.rung_span_m,
            &report.clamped_root_modes,
            y_scale,
        )?;
        rec.log_mode_shapes("free", &model.rung_span_m, &report.free_root_modes, y_scale)?;
        rec.finish()?;
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", report.to_table());
        if let Some(path) = rrd {
            println!(
                "Mode shapes written to {} (view with `rerun {}`).",
                path.display(),
                path.display()
            );
        }
    }
    Ok(())
}
