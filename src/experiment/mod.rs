//! Runs that need a whole scenario: the simulate report ([`simulate`]), the measured-resolution
//! Monte Carlo ([`accuracy`]), datasets of frames ([`dataset`]), the render command's frame and
//! state file ([`frame`]), the end-to-end demo ([`demo`]), every design side by side and the
//! robustness table ([`compare`]), sweeps over scenario keys ([`sweep`]), and the progress bar
//! they share ([`progress_bar`]). Above [`crate::scenario`]: each builds its stages from the
//! scenario's builders and runs them; nothing here rewrites the user's configuration (a
//! robustness case that keeps the nominal law passes it to [`simulate::simulate_with_law`]).

pub mod accuracy;
pub mod compare;
pub mod dataset;
pub mod demo;
pub mod focus;
pub mod frame;
pub mod identify;
mod mount;
pub mod poles;
pub mod report;
pub mod sequence;
pub mod settling;
pub mod simulate;
pub mod sweep;

/// Why an experiment could not run.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// The scenario (or its camera file) cannot be used.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// The simulation could not run (a diverged run is a result: `stable: false`).
    #[error(transparent)]
    Sim(#[from] crate::sim::SimError),
    /// A recording, plot or output file could not be written.
    #[error(transparent)]
    Viz(#[from] crate::viz::rerun_adapter::VizError),
    /// A plot could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] crate::viz::plot::PlotError),
    /// An input file (a frame, a video) could not be read or is not what the scenario's camera
    /// delivers.
    #[error("reading {path}: {message}")]
    Read {
        /// The file.
        path: std::path::PathBuf,
        /// What went wrong.
        message: String,
    },
    /// An output file could not be written.
    #[error("writing {path}: {message}")]
    Write {
        /// The file or folder.
        path: std::path::PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl ExperimentError {
    /// Whose fault: the scenario's error says (the user's); the others are the run's.
    pub fn kind(&self) -> crate::validate::ErrorKind {
        match self {
            Self::Scenario(e) => e.kind(),
            Self::Sim(e) => e.kind(),
            Self::Viz(e) => e.kind(),
            Self::Plot(e) => e.kind(),
            Self::Read { .. } => crate::validate::ErrorKind::UserInput,
            Self::Write { .. } => crate::validate::ErrorKind::Run,
        }
    }
}

/// A progress bar on stderr (hidden when `visible` is false or stderr is not a terminal), with
/// `len` steps and `unit` after the counts ("frames"), or a percentage when `unit` is empty.
pub fn progress_bar(visible: bool, len: u64, unit: &str) -> indicatif::ProgressBar {
    let bar = if visible {
        indicatif::ProgressBar::new(len)
    } else {
        indicatif::ProgressBar::hidden()
    };
    let template = if unit.is_empty() {
        "{spinner} [{elapsed_precise}] {wide_bar} {percent}% (eta {eta})".to_string()
    } else {
        format!(
            "{{spinner}} [{{elapsed_precise}}] {{wide_bar}} {{pos}}/{{len}} {unit} (eta {{eta}})"
        )
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(&template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}
