//! `heliotwist modes`: the blade's twist modes, clamped and free root.

use std::path::PathBuf;

use heliotwist::blade::report::ModesReport;
use heliotwist::viz::rerun_adapter::Recorder;

use super::{Context, JsonFlag};

/// `modes`' flags.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Number of elements N (overrides blade.elements; the station keeps its span position).
    #[arg(long, value_name = "N")]
    elements: Option<usize>,
    /// Tip mass in kg (overrides blade.tip_mass_kg).
    #[arg(long, value_name = "KG", allow_negative_numbers = true)]
    tip_mass: Option<f64>,
    /// How many modes of each family to list (at least 1).
    #[arg(long, value_name = "K", default_value_t = 8, value_parser = clap::value_parser!(u64).range(1..))]
    count: u64,
    #[command(flatten)]
    json: JsonFlag,
    /// Also write the mode shapes to a rerun recording.
    #[arg(long, value_name = "FILE.rrd")]
    rrd: Option<PathBuf>,
}

impl Args {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        let mut scenario = ctx.any_scenario()?;
        if let Some(n) = self.elements {
            scenario.set_elements(n)?;
        }
        if let Some(m) = self.tip_mass {
            scenario.blade.tip_mass_kg = m;
            scenario.validate()?;
        }
        let model = scenario.ladder();
        let report = ModesReport::compute(&model, self.count as usize)?;
        if let Some(path) = &self.rrd {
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
        if self.json.json {
            println!("{}", serde_json::to_string_pretty(&report)?);
        } else {
            print!("{}", report.to_table());
            if let Some(path) = &self.rrd {
                println!(
                    "Mode shapes written to {} (view with `rerun {}`).",
                    path.display(),
                    path.display()
                );
            }
        }
        Ok(())
    }
}
