//! `heliotwist simulate`: a maneuver run and a free-decay run with the chosen sensor, summarised
//! with the figures of thesis Section 3.2-3.3.

use super::poles::{band_damping, light_poles};
pub use super::report::{
    match_modes, CameraMountReport, ImageSummary, ModeMatch, MountAngles, SimulationReport,
    TruthPlantReport,
};
use super::settling::{
    all_rungs_settling_s, decay_grows, free_decay_settling_s, held_pitch_settling_s,
    pick_blade_modes, static_tip_per_root_pitch, REPORTED_MODES,
};
use super::ExperimentError;
use crate::control::law::RootLaw;
use crate::control::ManeuverKind;
use crate::identify::era::{era_modes, EraOptions, IdentifiedMode};
use crate::scenario::FreeDecayStart;
use crate::scenario::Scenario;
use crate::sensing::faults::{FaultStats, FaultyLink};
use crate::sensing::image::{FrameHook, FrameRecord, ImageSensor};
use crate::sensing::{Sensor, SensorKind};
use crate::sim::damping::{envelope_fit, EnvelopeFit};
use crate::sim::{
    loop_is_linear, run, summarise, ClosedLoop, MembraneCheck, Record, RunOutput, SimError,
    SimulationRecords,
};
use crate::validate::{check_range, InvalidValue, Named};

/// Which sensor closes the outer loop, with the image sensor's seed and frame loss.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SensorChoice {
    /// The true differential twist.
    Ideal,
    /// Quantised to `sensing.quantizer_step_deg`.
    Quantized,
    /// Rendered and measured frames at `sensing.camera_rate_hz`.
    Image {
        /// Seed of frame 0 (frame k uses seed + k; the free decay's frames continue after).
        seed: u64,
        /// Probability that a frame is lost.
        drop_probability: f64,
    },
}

impl SensorChoice {
    /// The choice for a sensor kind; `seed` and `drop_probability` (0 to 1) apply to the image
    /// sensor only, and a frame loss with another sensor is an error naming `drop_probability`
    /// (a program with its own name for it, the CLI's `--drop-frames`, renames the key).
    pub fn new(kind: SensorKind, seed: u64, drop_probability: f64) -> Result<Self, InvalidValue> {
        check_range(
            "drop_probability",
            drop_probability,
            0.0,
            1.0,
            "(a probability)",
        )?;
        match kind {
            SensorKind::Ideal | SensorKind::Quantized if drop_probability > 0.0 => {
                Err(InvalidValue::new(
                    "drop_probability",
                    drop_probability,
                    "0 unless the sensor is image (only camera frames can be lost)",
                ))
            }
            SensorKind::Ideal => Ok(Self::Ideal),
            SensorKind::Quantized => Ok(Self::Quantized),
            SensorKind::Image => Ok(Self::Image {
                seed,
                drop_probability,
            }),
        }
    }

    /// The kind of sensor.
    pub fn kind(&self) -> SensorKind {
        match self {
            Self::Ideal => SensorKind::Ideal,
            Self::Quantized => SensorKind::Quantized,
            Self::Image { .. } => SensorKind::Image,
        }
    }
}

/// The frames of an image-sensing run.
#[derive(Debug, Clone, Default)]
pub struct ImageRecords {
    /// Maneuver frames.
    pub maneuver: Vec<FrameRecord>,
    /// Free-decay frames.
    pub free_decay: Vec<FrameRecord>,
}

/// Everything one simulation produced.
#[derive(Debug, Clone)]
pub struct SimulationRun {
    /// The figures `simulate --json` prints.
    pub report: SimulationReport,
    /// The time histories.
    pub records: SimulationRecords,
    /// The camera samples (image sensor only).
    pub images: ImageRecords,
}

/// Run the scenario's maneuver and free decay with a sensor choice. `hook` (image sensor only)
/// sees every N-th frame of the maneuver run, whole (hook, N), e.g. to log some to rerun; the
/// others render only the measurement's window. `progress` follows the maneuver run (0 to 1).
pub fn simulate(
    scenario: &Scenario,
    choice: SensorChoice,
    hook: Option<(FrameHook<'_>, u64)>,
    progress: &mut dyn FnMut(f64),
) -> Result<SimulationRun, ExperimentError> {
    simulate_with_law(scenario, None, choice, hook, progress)
}

/// [`simulate`] with `law` in place of the scenario's `[controller]` design when one is given (a
/// robustness study runs the nominal design's law, unchanged, on a changed plant).
pub fn simulate_with_law(
    scenario: &Scenario,
    law: Option<&RootLaw>,
    choice: SensorChoice,
    hook: Option<(FrameHook<'_>, u64)>,
    progress: &mut dyn FnMut(f64),
) -> Result<SimulationRun, ExperimentError> {
    let system = match law {
        Some(law) => scenario.closed_loop_with_law(law.clone()),
        None => scenario.closed_loop(),
    };
    match choice {
        SensorChoice::Ideal => Ok(linked(
            scenario,
            &system,
            scenario.ideal_sensor(),
            scenario.ideal_sensor(),
            progress,
        )?
        .0),
        SensorChoice::Quantized => Ok(linked(
            scenario,
            &system,
            scenario.quantized_sensor(),
            scenario.quantized_sensor(),
            progress,
        )?
        .0),
        SensorChoice::Image {
            seed,
            drop_probability,
        } => {
            let mut a = scenario.image_sensor(seed, drop_probability)?;
            let mount = super::mount::calibrate_mount(scenario, &a, seed);
            if let Some(m) = mount.1 {
                a = a.with_mount(m);
            }
            let rate = scenario.sensing.camera_rate_hz;
            let frames_a = (scenario.simulation.duration_s * rate).ceil() as u64 + 1;
            let b = a.fresh(seed + frames_a);
            if let Some((h, every)) = hook {
                a = a.with_hook_every(h, every);
            }
            let (mut run, mut a, mut b) = linked(scenario, &system, a, b, progress)?;
            run.report.image = Some(image_summary(&a.inner, &b.inner, &run.records));
            let mut mount_report = mount.0;
            let errors: Vec<f64> = a
                .inner
                .records
                .iter()
                .chain(&b.inner.records)
                .filter_map(|r| {
                    Some(r.measured_differential_twist_rad? - r.true_differential_twist_rad)
                })
                .collect();
            mount_report.measurement_bias_deg = (!errors.is_empty())
                .then(|| (errors.iter().sum::<f64>() / errors.len() as f64).to_degrees());
            mount_report.root_offset_deg = mount_report
                .measurement_bias_deg
                .zip(run.report.root_offset_per_bias)
                .map(|(b, k)| b * k);
            run.report.camera_mount = Some(mount_report);
            run.images = ImageRecords {
                maneuver: std::mem::take(&mut a.inner.records),
                free_decay: std::mem::take(&mut b.inner.records),
            };
            Ok(run)
        }
    }
}

/// [`simulate_with_sensors`] with each sensor behind the scenario's camera-pipeline faults
/// (`Scenario::faults`: the maneuver's, and the free decay's without the outage), the maneuver's
/// fault counters in the report, and the links back (their sensors hold the image records).
fn linked<A: Sensor, B: Sensor + Send>(
    scenario: &Scenario,
    system: &ClosedLoop,
    maneuver_sensor: A,
    decay_sensor: B,
    progress: &mut dyn FnMut(f64),
) -> Result<(SimulationRun, FaultyLink<A>, FaultyLink<B>), SimError> {
    let mut a = FaultyLink::new(maneuver_sensor, scenario.faults(0));
    let mut b = FaultyLink::new(decay_sensor, scenario.faults(1));
    let mut run = simulate_with_sensors(scenario, system, &mut a, &mut b, progress)?;
    run.report.faults = a.stats;
    Ok((run, a, b))
}

/// The image figures of the two runs together.
fn image_summary(a: &ImageSensor, b: &ImageSensor, rec: &SimulationRecords) -> ImageSummary {
    let wall = rec.maneuver.wall_s + rec.free_decay.wall_s;
    let (sa, sb) = (a.stats(), b.stats());
    let frames = sa.frames + sb.frames;
    let rendered = (frames - sa.dropped_frames - sb.dropped_frames).max(1) as f64;
    let render_s = a.times.render_s + b.times.render_s;
    let measure_s = a.times.measure_s + b.times.measure_s;
    let (valid_a, valid_b) = (sa.valid_frames as f64, sb.valid_frames as f64);
    let rms = ((sa.measurement_rms_error_deg.powi(2) * valid_a
        + sb.measurement_rms_error_deg.powi(2) * valid_b)
        / (valid_a + valid_b).max(1.0))
    .sqrt();
    ImageSummary {
        frames,
        invalid_frames: sa.invalid_frames + sb.invalid_frames,
        dropped_frames: sa.dropped_frames + sb.dropped_frames,
        measurement_rms_error_deg: rms,
        render_ms_per_frame: 1e3 * render_s / rendered,
        measure_ms_per_frame: 1e3 * measure_s / rendered,
        control_ms_per_frame: 1e3 * (wall - render_s - measure_s).max(0.0) / frames.max(1) as f64,
    }
}

/// Run the scenario's maneuver on `system` (the scenario's closed loop, or another law's) with
/// `maneuver_sensor`, and a free decay from the first closed-loop mode with `decay_sensor` (a
/// second sensor of the same kind, so each run starts fresh). `progress` follows the maneuver
/// run. The result has no image records.
pub fn simulate_with_sensors(
    scenario: &Scenario,
    system: &ClosedLoop,
    maneuver_sensor: &mut dyn Sensor,
    decay_sensor: &mut (dyn Sensor + Send),
    progress: &mut dyn FnMut(f64),
) -> Result<SimulationRun, SimError> {
    let reference = scenario.reference();
    let opts = scenario.run_options();
    let name = maneuver_sensor.kind().name().to_string();
    let linear = loop_is_linear(system, maneuver_sensor, &opts);
    let start = scenario.simulation.free_decay_start;
    let (maneuver_run, decay_run) =
        run_both(scenario, system, maneuver_sensor, decay_sensor, progress)?;
    let summary = summarise(&maneuver_run.record, &reference);
    // At the latency the runs had (a frame law's loop at the design's is another loop).
    let eigenvalues = system.closed_loop_eigenvalues_at(Some(opts.delay_s));
    let unstable_eigen_modes = eigenvalues.iter().filter(|z| z.re > 0.0).count();
    let mut warnings = divergence_warnings(&maneuver_run, &decay_run, unstable_eigen_modes);
    let free_decay = decay_run.record;
    // Per revolution of the true spin (the truth plant's; [blade]'s without a [plant]).
    let spin = system.ladder.params.spin_rate_rad_s;
    let decay = free_decay_figures(&free_decay, start, &system.ladder, spin, &mut warnings);
    let stable = warnings.is_empty();
    let membrane_slack = slack_warning(maneuver_run.membrane, decay_run.membrane, &mut warnings);
    // A slack membrane is outside the ladder's model: no damping figure holds for it.
    let clean = stable && membrane_slack.is_none();
    let eig = (linear && clean)
        .then(|| system.first_mode_damping_eig())
        .flatten();
    let period = 2.0 * std::f64::consts::PI / spin;
    let held = scenario.maneuver.kind == ManeuverKind::Collective;
    let static_tip = reference.amplitude_rad * static_tip_per_root_pitch(&system.ladder);
    let settling_time_revs = (clean && held)
        .then(|| held_pitch_settling_s(&maneuver_run.record, period, static_tip))
        .flatten()
        .map(|t| t / period);
    let free_decay_settling_time_revs = clean
        .then(|| free_decay_settling_s(&free_decay))
        .flatten()
        .map(|t| t / period);
    let free_decay_settling_all_rungs_revs = clean
        .then(|| all_rungs_settling_s(&free_decay, period, 0.05))
        .flatten()
        .map(|t| t / period);
    let (membrane, membrane_free_decay) = (maneuver_run.membrane, decay_run.membrane);
    let (maneuver, stats) = (maneuver_run.record, maneuver_run.stats);
    Ok(SimulationRun {
        report: SimulationReport {
            sensor: name,
            duration_s: opts.duration_s,
            step_s: opts.step_s,
            outer_loop: system.law.uses_sensor(),
            stable,
            warnings,
            friction_model: system.actuator.friction.name().to_string(),
            friction_compensation: system.compensation.name().to_string(),
            stick_fraction: maneuver_run.stick_fraction,
            summary,
            free_decay_start: match start {
                FreeDecayStart::FirstMode => "first-mode".into(),
                FreeDecayStart::TipTwist => "tip-twist".into(),
            },
            first_mode_damping_ratio: decay.first.filter(|_| clean),
            second_mode_damping_ratio: decay.second.filter(|_| clean),
            third_mode_damping_ratio: decay.third.filter(|_| clean),
            mode_damping_ratios: decay.modes.iter().map(|z| z.filter(|_| clean)).collect(),
            settling_time_revs,
            free_decay_settling_time_revs,
            free_decay_settling_all_rungs_revs,
            root_offset_per_bias: system.root_offset_per_bias(),
            first_mode_damping_ratio_eig: eig,
            first_mode_freq_per_rev: decay.first_freq_per_rev.filter(|_| clean),
            mode_matches: if clean {
                match_modes(&decay.identified, &eigenvalues)
            } else {
                Vec::new()
            },
            identified_modes: decay.identified.into_iter().filter(|_| clean).collect(),
            first_mode_eig_freq_per_rev: system.first_mode().map(|z| z.im / spin),
            unstable_eigen_modes,
            free_decay: decay.fit.filter(|_| clean),
            sensor_stats: stats,
            faults: FaultStats::default(),
            membrane,
            membrane_free_decay,
            membrane_slack,
            truth_plant: truth_plant_report(scenario, system),
            eig_band_damping_ratios: band_damping(&eigenvalues, &system.ladder),
            light_poles: light_poles(&eigenvalues, &system.ladder, spin),
            command_margins: system
                .sampled_loop_at(opts.delay_s)
                .map(|s| s.command.margins()),
            image: None,
            camera_mount: None,
        },
        records: SimulationRecords {
            maneuver,
            free_decay,
        },
        images: ImageRecords::default(),
    })
}

/// The maneuver and the free decay, independent runs: the decay on a second thread (the same
/// numbers as running them in turn; each has its own sensor and seeds).
fn run_both(
    scenario: &Scenario,
    system: &ClosedLoop,
    maneuver_sensor: &mut dyn Sensor,
    decay_sensor: &mut (dyn Sensor + Send),
    progress: &mut dyn FnMut(f64),
) -> Result<(RunOutput, RunOutput), SimError> {
    let reference = scenario.reference();
    let (opts, decay_opts) = (scenario.run_options(), scenario.free_decay_options());
    let tip_amplitude = scenario
        .simulation
        .free_decay_tip_amplitude_deg
        .to_radians();
    let mut x0 = match scenario.simulation.free_decay_start {
        FreeDecayStart::FirstMode => system.first_mode_state(tip_amplitude)?,
        FreeDecayStart::TipTwist => system.released_tip_state(tip_amplitude),
    };
    // About a held collective, the blade starts in the linear ladder's static shape under the
    // root held there (its twist on top); the exact propeller moment's shape differs a little,
    // and the difference decays with the rest.
    if reference.collective_rad != 0.0 {
        let shape = system.held_root_shape(reference.collective_rad);
        for (i, theta) in shape.iter().enumerate() {
            x0[i] += theta;
        }
    }
    let hold = reference.hold();
    let (maneuver, decay) = std::thread::scope(|scope| {
        let decay = scope.spawn(|| {
            run(
                system,
                &hold,
                decay_sensor,
                &decay_opts,
                Some(&x0),
                &mut |_| {},
            )
        });
        let maneuver = run(system, &reference, maneuver_sensor, &opts, None, progress);
        (maneuver, decay.join())
    });
    match decay {
        Ok(decay) => Ok((maneuver, decay)),
        Err(panic) => std::panic::resume_unwind(panic),
    }
}

/// Why the runs are not stable so far: a run that diverged, a free decay that grows, an
/// unstable eigenvalue of the linearised loop.
fn divergence_warnings(
    maneuver: &RunOutput,
    decay: &RunOutput,
    unstable_eigen_modes: usize,
) -> Vec<String> {
    let mut warnings = Vec::new();
    for (name, r) in [("maneuver", maneuver), ("free decay", decay)] {
        if let Some(t) = r.diverged_at_s {
            warnings.push(format!(
                "the {name} diverged: twist beyond 100 rad at t = {t:.1} s"
            ));
        }
    }
    if decay_grows(&decay.record.theta_tip_rad) {
        warnings.push(
            "the free decay grows: the tip twist's last quarter peaks above 1.5 times its first"
                .into(),
        );
    }
    if unstable_eigen_modes > 0 {
        warnings.push(format!(
            "the linearised closed loop has {unstable_eigen_modes} eigenvalue(s) with a positive real part"
        ));
    }
    warnings
}

/// The first slack of either run, with its warning added to `warnings`.
fn slack_warning(
    maneuver: MembraneCheck,
    decay: MembraneCheck,
    warnings: &mut Vec<String>,
) -> Option<MembraneCheck> {
    let (name, m) = [("maneuver", maneuver), ("free decay", decay)]
        .into_iter()
        .find(|(_, m)| m.slack())?;
    warnings.push(format!(
        "membrane_slack: the {name}'s membrane went slack at t = {:.1} s; worst at element {} \
         ({:.1} m) at t = {:.1} s, twist rate {:.3} deg/m against its limit {:.3} deg/m",
        m.first_slack_s.unwrap_or(m.t_s),
        m.element,
        m.span_m,
        m.t_s,
        m.twist_rate_deg_per_m,
        m.limit_deg_per_m
    ));
    Some(m)
}

/// The truth plant `[plant]` made, or None when it has no key set.
fn truth_plant_report(scenario: &Scenario, system: &ClosedLoop) -> Option<TruthPlantReport> {
    if scenario.plant.is_empty() {
        return None;
    }
    Some(TruthPlantReport {
        elements: system.ladder.params.elements,
        station_rung: system.station_index + 1,
        station_m: system.ladder.rung_span_m[system.station_index],
        extra_station_rungs: system.extra_station_indices.iter().map(|i| i + 1).collect(),
        propeller_moment: scenario.plant.propeller_moment.word().into(),
        damping: scenario.plant.damping.word().into(),
        encoder_root_quantum_rad: system.effects.encoder.map(|e| e.root_quantum_rad),
    })
}

/// The free decay's damping figures, before the stability verdict hides them: the envelope fit,
/// ERA's modes and the first three blade modes among them.
struct DecayFigures {
    fit: Option<EnvelopeFit>,
    identified: Vec<IdentifiedMode>,
    first: Option<f64>,
    second: Option<f64>,
    third: Option<f64>,
    /// Blade modes 1 to [`REPORTED_MODES`] (ERA).
    modes: Vec<Option<f64>>,
    first_freq_per_rev: Option<f64>,
}

/// The free decay's envelope fit and ERA modes, adding to `warnings` a growing envelope (after a
/// first-mode start) and a growing identified mode. ERA runs only while no warning stands.
fn free_decay_figures(
    free_decay: &Record,
    start: FreeDecayStart,
    ladder: &crate::blade::LadderModel,
    spin: f64,
    warnings: &mut Vec<String>,
) -> DecayFigures {
    let fit = envelope_fit(&free_decay.t_s, &free_decay.theta_tip_rad);
    if let Some(f) = fit.filter(|f| f.damping_ratio < 0.0 && start == FreeDecayStart::FirstMode) {
        warnings.push(format!(
            "the free decay's envelope grows (fitted damping ratio {:.3e} < 0)",
            f.damping_ratio
        ));
    }
    let identified: Vec<IdentifiedMode> = if warnings.is_empty() {
        era_modes(
            &free_decay.t_s,
            &[
                &free_decay.theta_1_rad,
                &free_decay.theta_station_rad,
                &free_decay.theta_tip_rad,
            ],
            &EraOptions::default(),
        )
        .unwrap_or_default()
    } else {
        Vec::new()
    };
    let blade_modes = pick_blade_modes(&identified, ladder);
    if let Some(m) = identified.iter().find(|m| m.damping_ratio < -1e-4) {
        warnings.push(format!(
            "ERA identifies a growing mode in the free decay ({:.3} cycles/rev, damping ratio {:.2e})",
            m.freq_rad_s / spin,
            m.damping_ratio
        ));
    }
    let mode = |k: usize| blade_modes.get(k).copied().flatten();
    let zeta = |k: usize| mode(k).map(|m| m.damping_ratio);
    let (first, first_freq_per_rev) = match start {
        FreeDecayStart::FirstMode => (
            fit.map(|f| f.damping_ratio),
            fit.map(|f| f.damped_freq_rad_s / spin),
        ),
        FreeDecayStart::TipTwist => (zeta(0), mode(0).map(|m| m.freq_rad_s / spin)),
    };
    DecayFigures {
        fit,
        identified,
        first,
        second: zeta(1),
        third: zeta(2),
        modes: (0..REPORTED_MODES).map(zeta).collect(),
        first_freq_per_rev,
    }
}

/// [`simulate`], recorded to rerun when `recorder` is given (the blueprint, the camera, every
/// `frame_every`-th camera frame with its edges and the 3D blade, the time series), with a
/// progress bar when `show_progress`.
pub fn simulate_recorded(
    scenario: &Scenario,
    choice: SensorChoice,
    recorder: Option<&crate::viz::rerun_adapter::Recorder>,
    frame_every: u64,
    show_progress: bool,
) -> Result<SimulationRun, ExperimentError> {
    use crate::viz::rerun_adapter::SimRecording;
    let recording = match recorder {
        Some(rec) => Some(SimRecording::start(
            rec,
            scenario.mounted_camera()?,
            scenario.blade_geometry(),
            scenario.ladder().rung_span_m,
            scenario.station_m(),
            frame_every,
        )?),
        None => None,
    };
    let bar = super::progress_bar(show_progress, 1000, "");
    let hook = recording.as_ref().map(|r| (r.frame_hook(), frame_every));
    let result = simulate(scenario, choice, hook, &mut |f| {
        bar.set_position((f * 1000.0) as u64)
    });
    bar.finish_and_clear();
    let run = result?;
    if let Some(r) = recording {
        r.finish(&run.records.maneuver, &run.images.maneuver)?;
    }
    Ok(run)
}
