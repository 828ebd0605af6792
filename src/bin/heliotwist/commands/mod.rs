//! One module per subcommand, each an `Args` struct with `run`; the flags they share.

pub mod analyze;
pub mod calibrate;
pub mod compare;
pub mod config;
pub mod dataset;
pub mod demo;
pub mod export;
pub mod measure;
pub mod modes;
pub mod project;
pub mod render;
pub mod resolution;
pub mod simulate;
pub mod sweep;

use std::path::{Path, PathBuf};

use heliotwist::scenario::Scenario;

/// What every command gets: the global flags.
#[derive(Debug, Clone)]
pub struct Context {
    /// `--config FILE`.
    pub config: Option<PathBuf>,
}

impl Context {
    /// The scenario of `--config`, or the thesis default.
    pub fn scenario(&self) -> anyhow::Result<Scenario> {
        Ok(Scenario::load_or_default(self.config.as_deref())?)
    }

    /// The scenario with `--duration S` applied to `simulation.duration_s` and re-validated (so a
    /// bad duration is reported against that key).
    pub fn scenario_for(&self, duration_s: Option<f64>) -> anyhow::Result<Scenario> {
        let mut scenario = self.scenario()?;
        if let Some(d) = duration_s {
            scenario.simulation.duration_s = d;
            scenario.validate()?;
        }
        Ok(scenario)
    }
}

/// An error the user can fix in their input: exit status 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// A run that completed but whose closed loop is unstable: exit status 3 (the report was printed).
#[derive(Debug, thiserror::Error)]
#[error("the closed loop is unstable: {0} (the report above holds no damping figure; pass --keep-going to exit 0)")]
pub struct UnstableRun(pub String);

/// `--json`.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct JsonFlag {
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `--camera FILE`: another camera model file for this run.
#[derive(Debug, Clone, clap::Args)]
pub struct CameraFlag {
    /// Camera model file (overrides camera.model; relative to the working directory).
    #[arg(long, value_name = "FILE")]
    pub camera: Option<PathBuf>,
}

impl CameraFlag {
    /// The scenario with the camera file applied (made absolute against the working directory).
    pub fn apply(&self, mut scenario: Scenario) -> anyhow::Result<Scenario> {
        use anyhow::Context as _;
        if let Some(c) = &self.camera {
            let absolute = std::env::current_dir()
                .context("working directory")?
                .join(c);
            scenario.camera.model = absolute.to_string_lossy().into_owned();
        }
        Ok(scenario)
    }
}

/// A `--twist-deg` value: a finite twist from -90 to 90 deg.
pub fn parse_twist_deg(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if v.is_finite() && v.abs() <= 90.0 {
        Ok(v)
    } else {
        Err(format!("{v}: allowed a finite twist from -90 to 90 deg"))
    }
}

/// A probability from 0 to 1.
pub fn parse_probability(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v}: allowed a probability from 0 to 1"))
    }
}

/// Create an output folder, naming it in the error.
pub fn create_dir(dir: &Path) -> anyhow::Result<()> {
    use anyhow::Context as _;
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))
}
