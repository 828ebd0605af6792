//! One module per subcommand, each an `Args` struct with `run`; the flags they share.

pub mod analyze;
pub mod calibrate;
pub mod compare;
pub mod config;
pub mod dataset;
pub mod demo;
pub mod export;
pub mod identify;
pub mod lens;
pub mod measure;
pub mod modes;
pub mod project;
pub mod render;
pub mod resolution;
pub mod sequence;
pub mod simulate;
pub mod stars;
pub mod sweep;

use std::path::{Path, PathBuf};

use heliotwist::scenario::Scenario;
use heliotwist::validate::{ErrorKind, Named};

/// What every command gets: the global flags.
#[derive(Debug, Clone)]
pub struct Context {
    /// `--config FILE`.
    pub config: Option<PathBuf>,
}

impl Context {
    /// The scenario of `--config`, or the thesis default, of a spinning blade: every command but
    /// `modes`, `config` and `identify` works on the blade in flight (a hanging one is refused,
    /// naming `blade.tension`).
    pub fn scenario(&self) -> CmdResult<Scenario> {
        let scenario = self.any_scenario()?;
        scenario.require_spinning("this command")?;
        Ok(scenario)
    }

    /// The scenario of `--config` whatever tensions its blade (the spin or gravity).
    pub fn any_scenario(&self) -> CmdResult<Scenario> {
        Ok(Scenario::load_or_default(self.config.as_deref())?)
    }

    /// The scenario with `--duration S` applied to `simulation.duration_s` and re-validated (so a
    /// bad duration is reported against that key).
    pub fn scenario_for(&self, duration_s: Option<f64>) -> CmdResult<Scenario> {
        let mut scenario = self.scenario()?;
        if let Some(d) = duration_s {
            scenario.simulation.duration_s = d;
            scenario.validate()?;
        }
        Ok(scenario)
    }
}

/// An error the user can fix in their input, found by the CLI's own checks: exit status 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// A run that completed but whose closed loop is unstable: exit status 3 (the report was printed).
#[derive(Debug, thiserror::Error)]
#[error("the closed loop is unstable: {0} (the report above holds no damping figure; pass --keep-going to exit 0)")]
pub struct UnstableRun(pub String);

/// The exit status of a failed command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// Something the user gave and can fix: 2.
    Input = 2,
    /// The run completed with an unstable closed loop: 3.
    Unstable = 3,
    /// Anything else: 1.
    Other = 1,
}

/// A command's failure, its exit status decided where the error arose: the library's errors
/// carry their own [`ErrorKind`] (`kind()`), the CLI's checks are [`UsageError`]s, an unstable
/// run is [`UnstableRun`]; I/O and the CLI's other errors are [`Exit::Other`].
#[derive(Debug)]
pub struct Failure {
    /// The exit status.
    pub exit: Exit,
    /// What went wrong, with its context.
    pub error: anyhow::Error,
}

/// What a command returns.
pub type CmdResult<T = ()> = Result<T, Failure>;

impl Failure {
    pub fn of(kind: ErrorKind, error: impl Into<anyhow::Error>) -> Self {
        let exit = match kind {
            ErrorKind::UserInput => Exit::Input,
            ErrorKind::Run => Exit::Other,
        };
        Self {
            exit,
            error: error.into(),
        }
    }
}

/// The library's error types a command meets: each says its own kind.
macro_rules! from_library {
    ($($t:ty),* $(,)?) => {$(
        impl From<$t> for Failure {
            fn from(e: $t) -> Self {
                Self::of(e.kind(), e)
            }
        }
    )*};
}

from_library!(
    heliotwist::validate::InvalidValue,
    heliotwist::scenario::ScenarioError,
    heliotwist::camera::CameraFileError,
    heliotwist::measure::FrameReadError,
    heliotwist::experiment::ExperimentError,
    heliotwist::experiment::sweep::SweepError,
    heliotwist::experiment::dataset::DatasetError,
    heliotwist::viz::rerun_adapter::VizError,
    heliotwist::viz::plot::PlotError,
    heliotwist::sim::SimError,
    heliotwist::sim::record::CsvError,
    heliotwist::blade::BladeError,
    heliotwist::cv::CvError,
    heliotwist::calibrate::flat::FlatError,
    heliotwist::calibrate::stars::StarFailure,
    heliotwist::identify::series::SeriesError,
    heliotwist::identify::fit::FitError,
);

/// Errors of the run itself: I/O, serialisation, and whatever the CLI wrapped with context.
macro_rules! from_run {
    ($($t:ty),* $(,)?) => {$(
        impl From<$t> for Failure {
            fn from(e: $t) -> Self {
                Self::of(ErrorKind::Run, e)
            }
        }
    )*};
}

from_run!(anyhow::Error, std::io::Error, serde_json::Error);

impl From<UsageError> for Failure {
    fn from(e: UsageError) -> Self {
        Self::of(ErrorKind::UserInput, e)
    }
}

impl From<UnstableRun> for Failure {
    fn from(e: UnstableRun) -> Self {
        Self {
            exit: Exit::Unstable,
            error: e.into(),
        }
    }
}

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
    pub fn apply(&self, mut scenario: Scenario) -> CmdResult<Scenario> {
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

/// The flag parser of a library choice: its words ([`Named::NAMES`]) are the possible values
/// `--help` lists and clap checks; the word given is mapped onto the library's value.
pub fn named<T: Named + Send + Sync>() -> impl clap::builder::TypedValueParser<Value = T> {
    use clap::builder::TypedValueParser as _;
    clap::builder::PossibleValuesParser::new(T::NAMES.iter().map(|(word, _)| *word))
        .map(|word| T::from_word("flag", &word).expect("clap accepts only the listed words"))
}

/// A library's complaint about a value the CLI took from a flag, under the flag's name.
pub fn flag_error(
    flag: &str,
    e: heliotwist::validate::InvalidValue,
) -> heliotwist::validate::InvalidValue {
    heliotwist::validate::InvalidValue {
        key: flag.to_string(),
        ..e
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
pub fn create_dir(dir: &Path) -> CmdResult {
    use anyhow::Context as _;
    Ok(std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?)
}
