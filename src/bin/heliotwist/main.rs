//! The `heliotwist` command line: parses flags, loads the scenario, calls the library, prints.
//! One file per subcommand under `commands/`; no physics here. Exit status: 0 success, 2 for an
//! input the user can fix (a bad flag, scenario value, camera file or frame), 3 for a simulation
//! whose closed loop is unstable (its report is printed first), 1 for anything else.

mod commands;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use commands::{
    analyze, calibrate, compare, config, dataset, demo, export, identify, lens, measure, modes,
    project, render, resolution, sequence, simulate, stars, sweep, Context, Failure,
};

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
    Config(config::Args),
    /// Twist modes of the membrane-ladder blade: clamped root (MacNeal's condition) and free root.
    Modes(modes::Args),
    /// Camera resolution at the sensing station (thesis ch. 4): pixel angle, mm per pixel, the
    /// one-pixel twist resolution, chord width in pixels, the visible span range.
    Resolution(resolution::Args),
    /// Projected leading- and trailing-edge pixels of every geometry rung for a static twist profile.
    Project(project::Args),
    /// Loop analysis: crossover, phase and gain margins, Nyquist vs eigenvalues, Bode/Nyquist/pole-zero plots.
    Analyze(analyze::Args),
    /// Write the state-space matrices (A, B, C, D with named states) as JSON for any control toolbox.
    ExportStateSpace(export::Args),
    /// Render a synthetic NanoCam frame (16-bit PNG of 10-bit values) with its ground truth.
    Render(render::Args),
    /// Measure the differential twist at the sensing station in a frame.
    Measure(measure::Args),
    /// Estimate the camera's roll, yaw and tilt on its mount from frames of a blade in a known state.
    Calibrate(calibrate::Args),
    /// Render a star field through the camera's mount (stars at infinity, directions in the blade
    /// frame) with its catalog, for `calibrate-stars`.
    RenderStars(stars::RenderArgs),
    /// The camera's roll, yaw and tilt on its mount from a frame of the star field and its catalog.
    CalibrateStars(stars::CalibrateArgs),
    /// Render views of a planar chessboard through the camera's lens, with the true corners, to
    /// check a lens calibration against.
    RenderTarget(lens::RenderArgs),
    /// Calibrate the lens with OpenCV (findChessboardCorners, cornerSubPix, calibrateCamera) from
    /// frames of a chessboard; write a camera file (TOML, or OpenCV's FileStorage YAML).
    CalibrateLens(lens::CalibrateArgs),
    /// Generate a dataset of frames over a documented range of states and noise levels.
    Dataset(dataset::Args),
    /// Measure a directory of frames (with their timestamps) at every station: the twist time
    /// series as a CSV record for `identify`.
    MeasureSequence(sequence::Args),
    /// Modes identified from free-decay time series (CSV records, or the scenario's blade released
    /// and sampled with noise): ERA's stabilisation diagram, then a weighted fit with each
    /// frequency's and damping's uncertainty; a Monte Carlo of how often its intervals hold.
    Identify(identify::Args),
    /// Closed-loop simulation of the maneuver, then a free decay that measures first-mode damping.
    Simulate(simulate::Args),
    /// The end-to-end demo: the closed loop with ideal, quantised and image sensing, a summary,
    /// the JSON, the plots and a rerun recording in one folder.
    Demo(demo::Args),
    /// Every root controller (MacNeal, Guerrant, Blomquist, Smith, wave-absorbing, LQG) on one plant
    /// with viscous friction and LuGre stiction: modal damping, settling, tracking, torque, power.
    Compare(compare::Args),
    /// Scenario keys over a grid or a Monte Carlo, sharded for a cluster; `merge`, `plot`.
    Sweep(sweep::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let ctx = Context {
        config: cli.config.clone(),
    };
    let result = match cli.command {
        Command::Config(a) => a.run(&ctx),
        Command::Modes(a) => a.run(&ctx),
        Command::Identify(a) => a.run(&ctx),
        Command::MeasureSequence(a) => a.run(&ctx),
        Command::Resolution(a) => a.run(&ctx),
        Command::Project(a) => a.run(&ctx),
        Command::Analyze(a) => a.run(&ctx),
        Command::ExportStateSpace(a) => a.run(&ctx),
        Command::Render(a) => a.run(&ctx),
        Command::Measure(a) => a.run(&ctx),
        Command::Calibrate(a) => a.run(&ctx),
        Command::RenderTarget(a) => a.run(&ctx),
        Command::CalibrateLens(a) => a.run(&ctx),
        Command::RenderStars(a) => a.run(&ctx),
        Command::CalibrateStars(a) => a.run(&ctx),
        Command::Dataset(a) => a.run(&ctx),
        Command::Simulate(a) => a.run(&ctx),
        Command::Demo(a) => a.run(&ctx),
        Command::Sweep(a) => a.run(&ctx),
        Command::Compare(a) => a.run(&ctx),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure { exit, error }) => {
            eprintln!("error: {error:#}");
            ExitCode::from(exit as u8)
        }
    }
}
