//! The `heliotwist` command line: thin, one function per subcommand, no physics.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context as _;
use clap::{Parser, Subcommand};

use heliotwist::analysis::loops::{analyze_loop, export_state_space, LoopKind};
use heliotwist::analysis::project::project_blade;
use heliotwist::analysis::resolution::resolution_report;
use heliotwist::blade::report::ModesReport;
use heliotwist::blade::LadderModel;
use heliotwist::geometry::{DeformedBlade, TwistProfile};
use heliotwist::scenario::{Scenario, ScenarioError, DEFAULT_SCENARIO_TOML};
use heliotwist::sim::report::{
    simulate_with, ImageRecords, SensorChoice, SimulationRecords, SimulationReport,
};
use heliotwist::sim::ClosedLoop;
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
    /// Camera resolution at the sensing station (thesis ch. 4): pixel angle, mm per pixel, the
    /// one-pixel twist resolution, chord width in pixels, the visible span range.
    Resolution {
        /// Sensing station span position in m (default: the scenario's sensing rung, 52.63 m).
        #[arg(
            long,
            value_name = "M",
            allow_negative_numbers = true,
            conflicts_with = "stations"
        )]
        station: Option<f64>,
        /// Several stations, comma-separated (m), for a table along the span.
        #[arg(
            long,
            value_name = "A,B,C",
            value_delimiter = ',',
            allow_negative_numbers = true
        )]
        stations: Option<Vec<f64>>,
        /// Also measure: render and measure --count frames (twist -45..45 deg, collective and
        /// cyclic, random coning, default noise) at the scenario's station and report the RMS error.
        #[arg(long)]
        measured: bool,
        /// Frames for --measured.
        #[arg(long, default_value_t = 200)]
        count: usize,
        /// Camera model file (overrides camera.model).
        #[arg(long, value_name = "FILE")]
        camera: Option<PathBuf>,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Projected leading- and trailing-edge pixels of every geometry rung for a static twist profile.
    Project {
        /// Twist amplitude in degrees (the profile's peak differential twist).
        #[arg(
            long,
            value_name = "DEG",
            allow_negative_numbers = true,
            default_value_t = 0.0
        )]
        twist_deg: f64,
        /// Twist profile along the span.
        #[arg(long, value_enum, default_value_t = TwistProfile::Collective)]
        profile: TwistProfile,
        /// Camera model file (overrides camera.model).
        #[arg(long, value_name = "FILE")]
        camera: Option<PathBuf>,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Draw the camera's view of the edges and rungs, station marked, to a PNG (thesis Fig. 4.10).
        #[arg(long, value_name = "FILE.png")]
        plot: Option<PathBuf>,
    },
    /// Loop analysis: crossover, phase and gain margins, Nyquist vs eigenvalues, Bode/Nyquist/pole-zero plots.
    Analyze {
        /// Which loop.
        #[arg(long = "loop", value_enum, default_value_t = LoopKind::Outer)]
        loop_kind: LoopKind,
        /// Print JSON instead of a summary.
        #[arg(long)]
        json: bool,
        /// Write Bode, Nyquist and pole-zero plots (PNG and SVG) into this directory.
        #[arg(long, value_name = "DIR")]
        plot: Option<PathBuf>,
    },
    /// Write the state-space matrices (A, B, C, D with named states) as JSON for any control toolbox.
    ExportStateSpace {
        /// Which system: plant (blade + actuator, current in), inner (theta_cmd in), outer (theta_ref in).
        #[arg(long = "loop", value_enum, default_value_t = ExportLoop::Plant)]
        loop_kind: ExportLoop,
        /// JSON output (the only format; accepted for symmetry with the other commands).
        #[arg(long)]
        json: bool,
    },
    /// Render a synthetic NanoCam frame (16-bit PNG of 10-bit values) with its ground truth.
    Render {
        /// Twist amplitude of a static profile (deg).
        #[arg(
            long,
            value_name = "DEG",
            allow_negative_numbers = true,
            default_value_t = 0.0
        )]
        twist_deg: f64,
        /// Static twist profile.
        #[arg(long, value_enum, default_value_t = TwistProfile::Collective)]
        profile: TwistProfile,
        /// Rung angles of the dynamics model instead of a profile: JSON {"rung_angle_rad": [...]},
        /// one value per rung of blade.elements + 1.
        #[arg(long, value_name = "FILE.json", conflicts_with = "twist_deg")]
        state: Option<PathBuf>,
        /// Noise seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Render without noise (the rounded noiseless signal).
        #[arg(long)]
        no_noise: bool,
        /// Output frame (16-bit PNG).
        #[arg(long, value_name = "FRAME.png")]
        out: PathBuf,
        /// Ground-truth JSON (default: FRAME.json beside the frame).
        #[arg(long, value_name = "FRAME.json")]
        truth: Option<PathBuf>,
        /// Also write an 8-bit preview PNG.
        #[arg(long, value_name = "FILE.png")]
        preview: Option<PathBuf>,
    },
    /// Measure the differential twist at the sensing station in a frame.
    Measure {
        /// The frame (16-bit PNG of the sensor's values).
        frame: PathBuf,
        /// Its ground truth, to report the error.
        #[arg(long, value_name = "FRAME.json")]
        truth: Option<PathBuf>,
        /// Print JSON instead of a summary.
        #[arg(long)]
        json: bool,
        /// Write a rerun recording of the frame with the detected (and, with --truth, true) edges.
        #[arg(long, value_name = "FILE.rrd")]
        rrd: Option<PathBuf>,
    },
    /// Generate a dataset of frames over a documented range of states and noise levels.
    Dataset {
        /// Number of frames.
        #[arg(long)]
        count: usize,
        /// Output directory (must not exist or be empty).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Base seed (frame k uses seed + k).
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Closed-loop simulation of the maneuver, then a free decay that measures first-mode damping.
    Simulate(SimulateArgs),
    /// The end-to-end demo: the closed loop with ideal, quantised and image sensing, a summary,
    /// the JSON, the plots and a rerun recording in one folder.
    Demo {
        /// Output folder (created).
        #[arg(long, value_name = "DIR", default_value = "out")]
        out: PathBuf,
        /// Simulated maneuver time (s) (default: simulation.duration_s).
        #[arg(long, value_name = "S")]
        duration: Option<f64>,
    },
}

/// Which system `export-state-space` writes.
type ExportLoop = heliotwist::analysis::loops::ExportKind;

/// The outer loop's sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum SensorKind {
    /// The true differential twist.
    Ideal,
    /// Rounded to sensing.quantizer_step_deg (0.71 deg).
    Quantized,
    /// Rendered NanoCam frames measured by the OpenCV pipeline, at sensing.camera_rate_hz.
    Image,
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
        Command::Render {
            twist_deg,
            profile,
            state,
            seed,
            no_noise,
            out,
            truth,
            preview,
        } => cmd_render(
            cli.config.as_deref(),
            twist_deg,
            profile,
            state.as_deref(),
            seed,
            no_noise,
            &out,
            truth.as_deref(),
            preview.as_deref(),
        ),
        Command::Dataset { count, out, seed } => {
            cmd_dataset(cli.config.as_deref(), count, &out, seed)
        }
        Command::Measure {
            frame,
            truth,
            json,
            rrd,
        } => cmd_measure(
            cli.config.as_deref(),
            &frame,
            truth.as_deref(),
            json,
            rrd.as_deref(),
        ),
        Command::Analyze {
            loop_kind,
            json,
            plot,
        } => cmd_analyze(cli.config.as_deref(), loop_kind, json, plot.as_deref()),
        Command::ExportStateSpace { loop_kind, json: _ } => {
            let scenario = Scenario::load_or_default(cli.config.as_deref())?;
            let system = ClosedLoop::from_scenario(&scenario);
            println!(
                "{}",
                serde_json::to_string_pretty(&export_state_space(&system, loop_kind))?
            );
            Ok(())
        }
        Command::Simulate(args) => cmd_simulate(cli.config.as_deref(), args),
        Command::Demo { out, duration } => cmd_demo(cli.config.as_deref(), &out, duration),
        Command::Resolution {
            station,
            stations,
            measured,
            count,
            camera,
            json,
        } => cmd_resolution(
            cli.config.as_deref(),
            station,
            stations,
            measured.then_some(count),
            camera.as_deref(),
            json,
        ),
        Command::Project {
            twist_deg,
            profile,
            camera,
            json,
            plot,
        } => cmd_project(
            cli.config.as_deref(),
            twist_deg,
            profile,
            camera.as_deref(),
            json,
            plot.as_deref(),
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

/// The scenario, with `--camera FILE` (a path relative to the working directory) applied.
fn scenario_with_camera(config: Option<&Path>, camera: Option<&Path>) -> anyhow::Result<Scenario> {
    let mut scenario = Scenario::load_or_default(config)?;
    if let Some(c) = camera {
        let absolute = std::env::current_dir()
            .context("working directory")?
            .join(c);
        scenario.camera.model = absolute.to_string_lossy().into_owned();
    }
    Ok(scenario)
}

fn cmd_resolution(
    config: Option<&Path>,
    station: Option<f64>,
    stations: Option<Vec<f64>>,
    measured: Option<usize>,
    camera: Option<&Path>,
    json: bool,
) -> anyhow::Result<()> {
    let scenario = scenario_with_camera(config, camera)?;
    let cam = scenario.mounted_camera()?;
    let stations = match (station, stations) {
        (_, Some(list)) if list.is_empty() => {
            return Err(UsageError("--stations needs at least one value".into()).into())
        }
        (_, Some(list)) => list,
        (Some(s), None) => vec![s],
        (None, None) => vec![scenario.station_m()],
    };
    let report = resolution_report(&cam, scenario.blade.chord_m, scenario.coning(), &stations)
        .map_err(|e| UsageError(e.to_string()))?;
    let mc = match measured {
        Some(0) => return Err(UsageError("--count must be at least 1".into()).into()),
        Some(n) => Some(heliotwist::analysis::accuracy::monte_carlo(
            &scenario,
            n,
            1,
            heliotwist::analysis::accuracy::PriorMode::None,
        )?),
        None => None,
    };
    if json {
        let mut v = serde_json::to_value(&report)?;
        if let (Some(m), Some(obj)) = (&mc, v.as_object_mut()) {
            obj.insert("measured_rms_deg".into(), m.measured_rms_deg.into());
            obj.insert("measured_bias_deg".into(), m.measured_bias_deg.into());
            obj.insert("measured".into(), serde_json::to_value(m)?);
        }
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print!("{}", report.to_table());
        if let Some(m) = &mc {
            println!(
                "\nMeasured on {} rendered frames ({} valid): RMS error {:.4} deg, bias {:+.4} deg, max {:.4} deg; one-pixel figure {:.4} deg.",
                m.count, m.valid, m.measured_rms_deg, m.measured_bias_deg, m.max_abs_error_deg, report.primary.twist_resolution_deg
            );
        }
    }
    Ok(())
}

fn cmd_project(
    config: Option<&Path>,
    twist_deg: f64,
    profile: TwistProfile,
    camera: Option<&Path>,
    json: bool,
    plot: Option<&Path>,
) -> anyhow::Result<()> {
    if !twist_deg.is_finite() || twist_deg.abs() > 90.0 {
        return Err(UsageError(format!(
            "--twist-deg {twist_deg}: allowed a finite twist from -90 to 90 deg"
        ))
        .into());
    }
    let scenario = scenario_with_camera(config, camera)?;
    let cam = scenario.mounted_camera()?;
    let blade = DeformedBlade::from_profile(
        scenario.geometry.elements,
        scenario.blade.chord_m,
        scenario.coning(),
        profile,
        twist_deg.to_radians(),
    );
    let station_m = scenario.station_m();
    let report = project_blade(&cam, &blade, station_m);
    if let Some(path) = plot {
        let img = heliotwist::viz::plot::camera_view(&cam, &blade, station_m);
        img.save(path)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", report.to_table());
        if let Some(path) = plot {
            println!("Camera view written to {}.", path.display());
        }
    }
    Ok(())
}

/// `simulate`'s options.
#[derive(Debug, clap::Args)]
struct SimulateArgs {
    /// The outer loop's differential-twist sensor.
    #[arg(long, value_enum, default_value_t = SensorKind::Ideal)]
    sensor: SensorKind,
    /// Simulated maneuver time in s (default: simulation.duration_s, 6000 s).
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
    /// Switch the outer loop off (inner position loop only).
    #[arg(long)]
    inner_only: bool,
    /// Print JSON instead of a summary.
    #[arg(long)]
    json: bool,
    /// Write the maneuver's time histories as CSV (one row per second).
    #[arg(long, value_name = "FILE.csv")]
    csv: Option<PathBuf>,
    /// Write time-history plots (PNG and SVG) into this directory.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    /// Image sensor: probability that a frame is lost (0 to 1); the loop holds the last value.
    #[arg(long, value_name = "P", default_value_t = 0.0)]
    drop_frames: f64,
    /// Image sensor: seed of the first frame.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write a rerun recording (3D blade and camera, the camera's frames and edges, time series).
    #[arg(long, value_name = "FILE.rrd")]
    rrd: Option<PathBuf>,
    /// Stream to a rerun viewer instead (needs `rerun` on the PATH: pip install rerun-sdk==0.36.3).
    #[arg(long, conflicts_with = "rrd")]
    spawn: bool,
    /// Log a full camera frame (and the 3D blade) every N camera samples.
    #[arg(long, value_name = "N", default_value_t = 300)]
    rrd_frame_every: u64,
}

fn sensor_choice(kind: SensorKind, seed: u64, drop_frames: f64) -> SensorChoice {
    match kind {
        SensorKind::Ideal => SensorChoice::Ideal,
        SensorKind::Quantized => SensorChoice::Quantized,
        SensorKind::Image => SensorChoice::Image {
            seed,
            drop_probability: drop_frames,
        },
    }
}

/// Run one simulation, optionally recording it to rerun.
fn run_and_record(
    scenario: &Scenario,
    choice: SensorChoice,
    recorder: Option<&Recorder>,
    frame_every: u64,
    show_progress: bool,
) -> anyhow::Result<(SimulationReport, SimulationRecords, ImageRecords)> {
    if let Some(rec) = recorder {
        rec.send_blueprint()?;
        rec.log_camera(&scenario.mounted_camera()?)?;
    }
    let camera = scenario.mounted_camera()?;
    let max_dn = camera.model.max_dn();
    let ladder = LadderModel::new(&scenario.blade_params());
    let station = scenario.station_m();
    let mut log_error: Option<heliotwist::viz::rerun_adapter::VizError> = None;
    let hook: Option<heliotwist::sim::image_sensor::FrameHook<'_>> = recorder.map(|rec| {
        let camera = camera.clone();
        let spans = ladder.rung_span_m.clone();
        let err = &mut log_error;
        Box::new(
            move |record: &heliotwist::sim::image_sensor::FrameRecord,
                  frame: &heliotwist::render::Frame,
                  _est: &heliotwist::measure::TwistEstimate| {
                if !record.index.is_multiple_of(frame_every.max(1)) || err.is_some() {
                    return;
                }
                let blade = DeformedBlade::from_rung_angles(
                    scenario.geometry.elements,
                    scenario.blade.chord_m,
                    scenario.coning(),
                    &spans,
                    &record.rung_angle_rad,
                );
                let result = rec
                    .log_frame(record.t_s, frame, max_dn)
                    .and_then(|_| rec.log_edges(record))
                    .and_then(|_| match &blade {
                        Ok(b) => rec.log_blade(record.t_s, &camera, b, station),
                        Err(_) => Ok(()),
                    });
                if let Err(e) = result {
                    *err = Some(e);
                }
            },
        ) as heliotwist::sim::image_sensor::FrameHook<'_>
    });
    let bar = progress_bar(show_progress);
    let result = simulate_with(
        scenario,
        choice,
        scenario.simulation.duration_s,
        hook,
        &mut |f| bar.set_position((f * 1000.0) as u64),
    );
    bar.finish_and_clear();
    let (report, records, images) = result?;
    if let Some(e) = log_error {
        return Err(e.into());
    }
    if let Some(rec) = recorder {
        rec.log_time_series(&records.maneuver, 1.0)?;
        rec.log_measurements(&images.maneuver)?;
    }
    Ok((report, records, images))
}

fn cmd_simulate(config: Option<&Path>, a: SimulateArgs) -> anyhow::Result<()> {
    let mut scenario = Scenario::load_or_default(config)?;
    if let Some(d) = a.duration {
        scenario.simulation.duration_s = d;
        scenario.validate()?;
    }
    if a.inner_only {
        scenario.controller.outer_gain = 0.0;
    }
    if !(0.0..=1.0).contains(&a.drop_frames) {
        return Err(UsageError(format!(
            "--drop-frames {}: allowed a probability from 0 to 1",
            a.drop_frames
        ))
        .into());
    }
    if a.drop_frames > 0.0 && a.sensor != SensorKind::Image {
        return Err(UsageError("--drop-frames applies to --sensor image only".into()).into());
    }
    let recorder = match (&a.rrd, a.spawn) {
        (Some(path), _) => Some(Recorder::to_file(path)?),
        (None, true) => Some(Recorder::spawn()?),
        (None, false) => None,
    };
    let choice = sensor_choice(a.sensor, a.seed, a.drop_frames);
    let (report, records, _) = run_and_record(
        &scenario,
        choice,
        recorder.as_ref(),
        a.rrd_frame_every,
        !a.json,
    )?;
    if let Some(rec) = recorder {
        rec.finish()?;
    }
    if let Some(path) = &a.csv {
        heliotwist::viz::plot::write_record_csv(&records.maneuver, 1.0, path)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(dir) = &a.plot {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        heliotwist::viz::plot::time_history_plots(&records, &report.sensor, dir)?;
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", report.to_table());
    }
    Ok(())
}

fn cmd_demo(config: Option<&Path>, out: &Path, duration: Option<f64>) -> anyhow::Result<()> {
    let mut scenario = Scenario::load_or_default(config)?;
    if let Some(d) = duration {
        scenario.simulation.duration_s = d;
        scenario.validate()?;
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let rrd = out.join("heliotwist.rrd");
    let mut reports = Vec::new();
    let t0 = std::time::Instant::now();
    for (name, kind) in [
        ("ideal", SensorKind::Ideal),
        ("quantized", SensorKind::Quantized),
        ("image", SensorKind::Image),
    ] {
        eprintln!("demo: closed loop with the {name} sensor ...");
        let recorder = if kind == SensorKind::Image {
            Some(Recorder::to_file(&rrd)?)
        } else {
            None
        };
        let (report, records, _) = run_and_record(
            &scenario,
            sensor_choice(kind, 1, 0.0),
            recorder.as_ref(),
            300,
            true,
        )?;
        if let Some(rec) = recorder {
            rec.finish()?;
        }
        let dir = out.join(format!("plots-{name}"));
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        heliotwist::viz::plot::time_history_plots(&records, name, &dir)?;
        reports.push(report);
    }
    let summary = serde_json::json!({
        "duration_s": scenario.simulation.duration_s,
        "runs": reports,
        "wall_time_s": t0.elapsed().as_secs_f64(),
    });
    let json_path = out.join("summary.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("writing {}", json_path.display()))?;
    println!("heliotwist demo: {:.0} s of the thesis's half-p maneuver, then a free decay, for each sensor", scenario.simulation.duration_s);
    println!("sensor     | first-mode damping (free decay) | (eigenvalues) | root tracking error | measurement RMS | frames (invalid) | ms/frame render+measure");
    for r in &reports {
        let pct = |z: Option<f64>| z.map_or("n/a".to_string(), |z| format!("{:.4} %", 100.0 * z));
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
        println!(
            "{:<10} | {:>31} | {:>13} | {:>15.4} rad | {:>15} | {:>16} | {}",
            r.sensor,
            pct(r.first_mode_damping_ratio),
            pct(r.first_mode_damping_ratio_eig),
            r.summary.root_tracking_error_rad,
            rms,
            frames,
            ms
        );
    }
    println!(
        "wrote {}, {} and plots-*/ (view the recording: pip install rerun-sdk==0.36.3; rerun {})",
        json_path.display(),
        rrd.display(),
        rrd.display()
    );
    Ok(())
}

/// A progress bar on stderr (hidden when `visible` is false or stderr is not a terminal).
fn progress_bar(visible: bool) -> indicatif::ProgressBar {
    let bar = if visible {
        indicatif::ProgressBar::new(1000)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {percent}% (eta {eta})",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

fn cmd_analyze(
    config: Option<&Path>,
    kind: LoopKind,
    json: bool,
    plot: Option<&Path>,
) -> anyhow::Result<()> {
    let scenario = Scenario::load_or_default(config)?;
    let system = ClosedLoop::from_scenario(&scenario);
    if kind == LoopKind::Outer && system.lag.gain == 0.0 {
        return Err(UsageError(
            "controller.outer_gain is 0: there is no outer loop to analyse".into(),
        )
        .into());
    }
    let report = analyze_loop(&system, kind);
    if let Some(dir) = plot {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        heliotwist::viz::plot::loop_plots(&system, &report, dir)?;
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", report.to_table());
    }
    Ok(())
}

/// The `--state` file.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct StateFile {
    rung_angle_rad: Vec<f64>,
}

#[allow(clippy::too_many_arguments)]
fn cmd_render(
    config: Option<&Path>,
    twist_deg: f64,
    profile: TwistProfile,
    state: Option<&Path>,
    seed: u64,
    no_noise: bool,
    out: &Path,
    truth: Option<&Path>,
    preview: Option<&Path>,
) -> anyhow::Result<()> {
    use heliotwist::render::{dataset::write_frame, render_frame, truth::FrameTruth};
    let scenario = Scenario::load_or_default(config)?;
    let camera = scenario.mounted_camera()?;
    let (blade, source) = match state {
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|e| {
                UsageError(format!("cannot read state file {}: {e}", path.display()))
            })?;
            let parsed: StateFile = serde_json::from_str(&text)
                .map_err(|e| UsageError(format!("state file {}: {e}", path.display())))?;
            let ladder = LadderModel::new(&scenario.blade_params());
            if parsed.rung_angle_rad.len() != ladder.rungs() {
                return Err(UsageError(format!(
                    "state file {}: rung_angle_rad has {} values; the scenario's blade has {} rungs (blade.elements + 1)",
                    path.display(),
                    parsed.rung_angle_rad.len(),
                    ladder.rungs()
                ))
                .into());
            }
            let blade = DeformedBlade::from_rung_angles(
                scenario.geometry.elements,
                scenario.blade.chord_m,
                scenario.coning(),
                &ladder.rung_span_m,
                &parsed.rung_angle_rad,
            )
            .map_err(|e| UsageError(format!("state file {}: {e}", path.display())))?;
            (blade, "state".to_string())
        }
        None => {
            if !twist_deg.is_finite() || twist_deg.abs() > 90.0 {
                return Err(UsageError(format!(
                    "--twist-deg {twist_deg}: allowed a finite twist from -90 to 90 deg"
                ))
                .into());
            }
            let blade = DeformedBlade::from_profile(
                scenario.geometry.elements,
                scenario.blade.chord_m,
                scenario.coning(),
                profile,
                twist_deg.to_radians(),
            );
            (
                blade,
                format!("profile:{profile:?}:{twist_deg}").to_lowercase(),
            )
        }
    };
    if out
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.eq_ignore_ascii_case("png"))
        != Some(true)
    {
        return Err(UsageError(format!(
            "--out {}: the frame must be a .png file",
            out.display()
        ))
        .into());
    }
    let truth_path = truth
        .map(Path::to_path_buf)
        .unwrap_or_else(|| out.with_extension("json"));
    for p in [Some(out), Some(truth_path.as_path()), preview]
        .into_iter()
        .flatten()
    {
        let dir = p
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if !dir.is_dir() {
            return Err(UsageError(format!(
                "{}: directory {} does not exist",
                p.display(),
                dir.display()
            ))
            .into());
        }
    }
    let scene = scenario.scene(camera.model.bit_depth, !no_noise);
    let station = scenario.station_m();
    let frame = render_frame(&camera, &blade, &scene, station, seed);
    let image_name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let t = FrameTruth::new(&camera, &blade, &scene, station, seed, &image_name, &source);
    write_frame(&frame, &t, out, &truth_path).map_err(|e| UsageError(e.to_string()))?;
    if let Some(p) = preview {
        heliotwist::render::preview(&frame, scene.sensor.max_dn)
            .save(p)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    println!(
        "wrote {} and {} (station {:.2} m, true differential twist {:.4} deg)",
        out.display(),
        truth_path.display(),
        station,
        t.station.true_differential_twist_deg
    );
    Ok(())
}

fn cmd_dataset(config: Option<&Path>, count: usize, out: &Path, seed: u64) -> anyhow::Result<()> {
    use heliotwist::render::dataset::{generate, DatasetError};
    if count == 0 {
        return Err(UsageError("--count must be at least 1".into()).into());
    }
    let scenario = Scenario::load_or_default(config)?;
    let bar = indicatif::ProgressBar::new(count as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} frames (eta {eta})",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let result = generate(&scenario, count, out, seed, &|done| {
        bar.set_position(done as u64)
    });
    bar.finish_and_clear();
    match result {
        Ok(m) => {
            println!(
                "wrote {} frames, their truth files and manifest.json to {}",
                m.frames.len(),
                out.display()
            );
            Ok(())
        }
        Err(e @ DatasetError::Exists(_)) => Err(UsageError(e.to_string()).into()),
        Err(e) => Err(e.into()),
    }
}

/// `measure --json` output.
#[derive(serde::Serialize)]
struct MeasureOutput<'a> {
    valid: bool,
    differential_twist_deg: Option<f64>,
    station_m: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    true_differential_twist_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    error_deg: Option<f64>,
    reason: Option<String>,
    estimate: &'a heliotwist::measure::TwistEstimate,
}

fn cmd_measure(
    config: Option<&Path>,
    frame_path: &Path,
    truth: Option<&Path>,
    json: bool,
    rrd: Option<&Path>,
) -> anyhow::Result<()> {
    use heliotwist::measure::Measurer;
    let scenario = Scenario::load_or_default(config)?;
    let measurer = Measurer::from_scenario(&scenario)?;
    let frame =
        heliotwist::measure::read_frame(frame_path).map_err(|e| UsageError(e.to_string()))?;
    let truth = match truth {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| UsageError(format!("cannot read truth file {}: {e}", p.display())))?;
            let t: heliotwist::render::truth::FrameTruth = serde_json::from_str(&text)
                .map_err(|e| UsageError(format!("truth file {}: {e}", p.display())))?;
            Some(t)
        }
        None => None,
    };
    let est = measurer.measure(&frame, None);
    if let Some(path) = rrd {
        let rec = Recorder::to_file(path)?;
        rec.log_camera(&measurer.camera)?;
        let record = heliotwist::sim::image_sensor::FrameRecord {
            t_s: 0.0,
            index: 0,
            dropped: false,
            true_rad: truth
                .as_ref()
                .map_or(f64::NAN, |t| t.station.true_differential_twist_rad),
            estimate_rad: est.differential_twist_rad,
            edge_points_px: est
                .leading_edge_points_px
                .iter()
                .chain(&est.trailing_edge_points_px)
                .copied()
                .collect(),
            true_edges_px: truth
                .as_ref()
                .and_then(|t| Some([t.station.leading_edge_px?, t.station.trailing_edge_px?])),
            rung_angle_rad: Vec::new(),
        };
        rec.log_frame(0.0, &frame, measurer.max_dn)?;
        rec.log_edges(&record)?;
        rec.finish()?;
    }
    let deg = est.differential_twist_rad.map(f64::to_degrees);
    let true_deg = truth
        .as_ref()
        .map(|t| t.station.true_differential_twist_deg);
    let error_deg = match (deg, true_deg) {
        (Some(a), Some(b)) => Some(a - b),
        _ => None,
    };
    let out = MeasureOutput {
        valid: est.valid,
        differential_twist_deg: deg,
        station_m: measurer.station_m,
        true_differential_twist_deg: true_deg,
        error_deg,
        reason: est.reason.as_ref().map(|r| r.to_string()),
        estimate: &est,
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        match deg {
            Some(d) => println!(
                "differential twist at {:.2} m: {:.4} deg ({} edge points, residual {:.3} px, contrast {:.0} DN{})",
                measurer.station_m,
                d,
                est.quality.edge_points,
                est.quality.fit_residual_px,
                est.quality.contrast_dn,
                if est.quality.fallback_used { ", after a full search" } else { "" }
            ),
            None => println!("invalid: {}", out.reason.as_deref().unwrap_or("unknown")),
        }
        if let (Some(t), Some(e)) = (true_deg, error_deg) {
            println!("truth {t:.4} deg, error {e:+.4} deg");
        }
    }
    Ok(())
}
