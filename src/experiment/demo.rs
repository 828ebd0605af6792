//! `heliotwist demo`: the thesis's closed loop with the ideal, quantised and image sensors, a
//! summary table, `summary.json`, time-history plots per sensor and a rerun recording of the image
//! run, all in one folder.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::simulate::{simulate_recorded, SensorChoice, SimulationReport};
use super::ExperimentError;
use crate::scenario::Scenario;
use crate::sensing::SensorKind;
use crate::viz::plot::time_history_plots;
use crate::viz::rerun_adapter::Recorder;

/// What the demo wrote and found.
#[derive(Debug, Clone, Serialize)]
pub struct DemoSummary {
    /// Simulated maneuver time (s).
    pub duration_s: f64,
    /// One report per sensor: ideal, quantized, image.
    pub runs: Vec<SimulationReport>,
    /// Wall time of the three runs (s).
    pub wall_time_s: f64,
    /// The summary file.
    #[serde(skip)]
    pub json_path: PathBuf,
    /// The rerun recording of the image run.
    #[serde(skip)]
    pub rrd_path: PathBuf,
}

/// Run the demo into `out` (created). `log` receives a line as each run starts.
pub fn run_demo(
    scenario: &Scenario,
    out: &Path,
    log: &mut dyn FnMut(&str),
) -> Result<DemoSummary, ExperimentError> {
    let write_err = |path: &Path, e: &dyn std::fmt::Display| ExperimentError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    std::fs::create_dir_all(out).map_err(|e| write_err(out, &e))?;
    let rrd_path = out.join("heliotwist.rrd");
    let t0 = std::time::Instant::now();
    let mut runs = Vec::new();
    for kind in [SensorKind::Ideal, SensorKind::Quantized, SensorKind::Image] {
        let name = kind.name();
        log(&format!("demo: closed loop with the {name} sensor ..."));
        let recorder = match kind {
            SensorKind::Image => Some(Recorder::to_file(&rrd_path)?),
            _ => None,
        };
        let choice = match kind {
            SensorKind::Ideal => SensorChoice::Ideal,
            SensorKind::Quantized => SensorChoice::Quantized,
            SensorKind::Image => SensorChoice::Image {
                seed: 1,
                drop_probability: 0.0,
            },
        };
        let run = simulate_recorded(scenario, choice, recorder.as_ref(), 300, true)?;
        if let Some(rec) = recorder {
            rec.finish()?;
        }
        let dir = out.join(format!("plots-{name}"));
        std::fs::create_dir_all(&dir).map_err(|e| write_err(&dir, &e))?;
        time_history_plots(&run.records, name, &dir)?;
        runs.push(run.report);
    }
    let summary = DemoSummary {
        duration_s: scenario.simulation.duration_s,
        runs,
        wall_time_s: t0.elapsed().as_secs_f64(),
        json_path: out.join("summary.json"),
        rrd_path,
    };
    let text = serde_json::to_string_pretty(&summary).map_err(|e| write_err(out, &e))?;
    std::fs::write(&summary.json_path, text).map_err(|e| write_err(&summary.json_path, &e))?;
    Ok(summary)
}

impl DemoSummary {
    /// The table the demo prints.
    pub fn to_table(&self) -> String {
        let mut out = format!(
            "heliotwist demo: {:.0} s of the thesis's half-p maneuver, then a free decay, for each sensor\n",
            self.duration_s
        );
        out += "sensor     | first-mode damping (free decay) | (eigenvalues) | root tracking error | measurement RMS | frames (invalid) | ms/frame render+measure\n";
        let pct = |z: Option<f64>| z.map_or("n/a".to_string(), |z| format!("{:.4} %", 100.0 * z));
        for r in &self.runs {
            let (rms, frames, ms) = match r.image {
                Some(i) => (
                    format!("{:.4} deg", i.measurement_rms_error_deg),
                    format!("{} ({})", i.frames, i.invalid_frames),
                    format!(
                        "{:.2} + {:.2}",
                        i.render_ms_per_frame, i.measure_ms_per_frame
                    ),
                ),
                None => ("-".into(), "-".into(), "-".into()),
            };
            out += &format!(
                "{:<10} | {:>31} | {:>13} | {:>15.4} rad | {:>15} | {:>16} | {}\n",
                r.sensor,
                pct(r.first_mode_damping_ratio),
                pct(r.first_mode_damping_ratio_eig),
                r.summary.root_tracking_error_rad,
                rms,
                frames,
                ms
            );
        }
        out += &format!(
            "wrote {}, {} and plots-*/ (view the recording: pip install rerun-sdk==0.36.3; rerun {})\n",
            self.json_path.display(),
            self.rrd_path.display(),
            self.rrd_path.display()
        );
        out
    }
}
