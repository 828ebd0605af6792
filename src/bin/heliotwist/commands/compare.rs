//! `heliotwist compare`: every root controller on one plant, with both friction laws.

use std::path::PathBuf;

use heliotwist::control::designs::ControllerKind;
use heliotwist::experiment::compare::{compare, robustness_of, to_table};
use heliotwist::experiment::progress_bar;
use heliotwist::experiment::simulate::SensorChoice;
use heliotwist::sensing::SensorKind;

use super::{create_dir, parse_probability, Context, JsonFlag};

/// `compare`'s flags.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The outer loop's differential-twist sensor for every design.
    #[arg(long, value_parser = super::named::<SensorKind>(), default_value = "ideal")]
    sensor: SensorKind,
    /// Simulated maneuver and free-decay time in s (default: the scenario's, 6000 s).
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
    #[command(flatten)]
    json: JsonFlag,
    /// Write the tip twist of every design on one plot (with --robustness: the damping over the
    /// changes) as PNG and SVG into this directory.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    /// Instead: modes 1-3 and the settling of every design over the robustness changes
    /// (material damping, tip mass, spin rate, sensing rung, latency, frame loss, an outage, the
    /// friction's parameters, the observer's model) with the scenario's friction, and each
    /// design's worst case.
    #[arg(long)]
    robustness: bool,
    /// With --robustness: only these designs (comma-separated, e.g. frame-lqg,wave-absorbing).
    #[arg(long, value_name = "KINDS", value_delimiter = ',', requires = "robustness", value_parser = super::named::<ControllerKind>())]
    design: Vec<ControllerKind>,
    /// Image sensor: probability that a frame is lost (0 to 1).
    #[arg(long, value_name = "P", default_value_t = 0.0, value_parser = parse_probability)]
    drop_frames: f64,
    /// Image sensor: seed of the first frame.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

impl Args {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        let mut scenario = ctx.scenario_for(self.duration)?;
        if let Some(d) = self.duration {
            scenario.simulation.free_decay_duration_s = d;
            scenario.validate()?;
        }
        let choice = SensorChoice::new(self.sensor, self.seed, self.drop_frames)
            .map_err(|e| super::flag_error("--drop-frames", e))?;
        let bar = progress_bar(!self.json.json, 1, "runs");
        let mut progress = |done: usize, total: usize| {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        };
        if self.robustness {
            let kinds = if self.design.is_empty() {
                ControllerKind::ALL.to_vec()
            } else {
                self.design.clone()
            };
            let rows = robustness_of(&scenario, &kinds, choice, &mut progress)?;
            bar.finish_and_clear();
            if let Some(dir) = &self.plot {
                create_dir(dir)?;
                let mut changes: Vec<String> = Vec::new();
                let mut designs: Vec<(String, Vec<Option<f64>>)> = Vec::new();
                for r in &rows {
                    if !changes.contains(&r.change) {
                        changes.push(r.change.clone());
                    }
                    if designs.last().is_none_or(|(c, _)| *c != r.controller) {
                        designs.push((r.controller.clone(), Vec::new()));
                    }
                    if let Some((_, cells)) = designs.last_mut() {
                        cells.push(r.first_mode_damping_ratio.filter(|_| r.stable));
                    }
                }
                heliotwist::viz::plot::robustness_plot(
                    &designs,
                    &changes,
                    &dir.join("robustness_first_mode_damping"),
                )?;
            }
            if self.json.json {
                println!("{}", serde_json::json!({ "rows": rows }));
            } else {
                let pct =
                    |z: Option<f64>| z.map_or("n/a".into(), |z| format!("{:.3} %", 100.0 * z));
                println!(
                    "{:<16} {:<52} {:>6} {:>10} {:>10} {:>10} {:>8} {:>6}",
                    "design", "change", "stable", "mode 1", "mode 2", "mode 3", "settle", "gated"
                );
                for r in &rows {
                    let mode = |i: usize| pct(r.mode_damping_ratios.get(i).copied().flatten());
                    println!(
                        "{:<16} {:<52} {:>6} {:>10} {:>10} {:>10} {:>8} {:>6}",
                        r.controller,
                        r.change,
                        r.stable,
                        mode(0),
                        mode(1),
                        mode(2),
                        r.settling_time_revs
                            .map_or("never".into(), |t| format!("{t:.2} rev")),
                        r.frames_gated
                    );
                }
            }
            return Ok(());
        }
        let heliotwist::experiment::compare::Comparison { rows, tips } =
            compare(&scenario, choice, &mut progress)?;
        bar.finish_and_clear();
        if let Some(dir) = &self.plot {
            create_dir(dir)?;
            heliotwist::viz::plot::compare_tip_plot(&tips, &dir.join("compare_tip_twist"))?;
        }
        if self.json.json {
            println!(
                "{}",
                serde_json::to_string_pretty(&serde_json::json!({ "rows": rows }))?
            );
        } else {
            print!("{}", to_table(&rows));
        }
        Ok(())
    }
}
