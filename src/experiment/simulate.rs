//! `heliotwist simulate`: a maneuver run and a free-decay run with the chosen sensor, summarised
//! with the figures of thesis Section 3.2-3.3.

use serde::Serialize;

use super::ExperimentError;
use crate::control::law::RootLaw;
use crate::scenario::FreeDecayStart;
use crate::scenario::Scenario;
use crate::sensing::image::{FrameHook, FrameRecord, ImageSensor};
use crate::sensing::{Sensor, SensorKind};
use crate::sim::damping::{envelope_fit, EnvelopeFit};
use crate::sim::identify::{era_modes, EraOptions, IdentifiedMode};
use crate::sim::{
    loop_is_linear, run, summarise, ClosedLoop, Record, RunOutput, RunSummary, SensorStats,
    SimError, SimulationRecords,
};
use crate::validate::{check_range, InvalidValue};

/// Everything `simulate --json` prints.
#[derive(Debug, Clone, Serialize)]
pub struct SimulationReport {
    /// Sensor name.
    pub sensor: String,
    /// Simulated maneuver time (s).
    pub duration_s: f64,
    /// Integration step (s).
    pub step_s: f64,
    /// Whether the outer loop is on (outer gain > 0).
    pub outer_loop: bool,
    /// False when a run diverged, the free decay grew, or the linearised loop has an unstable
    /// eigenvalue; the damping figures are then null.
    pub stable: bool,
    /// Why the run is not stable, or what else the reader should know.
    pub warnings: Vec<String>,
    /// The root's friction law (`saturated-viscous`, `lugre`).
    pub friction_model: String,
    /// The inner loop's friction compensation (`none`, `integral`, `observer`, `dither`).
    pub friction_compensation: String,
    /// Share of the maneuver during which the root was stuck (0 to 1).
    pub stick_fraction: f64,
    /// Maneuver figures.
    #[serde(flatten)]
    pub summary: RunSummary,
    /// How the free decay started (`first-mode` or `tip-twist`).
    pub free_decay_start: String,
    /// First-mode damping ratio from the free-decay record: the envelope fit of theta_tip after a
    /// first-mode start, the ERA's lowest identified mode after a tip-twist start; null if neither
    /// could be made.
    pub first_mode_damping_ratio: Option<f64>,
    /// Second mode's damping ratio, identified by ERA from the free decay's root, station and tip
    /// twist; null when ERA does not see a second mode.
    pub second_mode_damping_ratio: Option<f64>,
    /// Third mode's damping ratio (ERA).
    pub third_mode_damping_ratio: Option<f64>,
    /// Every mode ERA identified in the free decay (frequency order); the first, second and third
    /// mode figures are the strongest of these near the blade's clamped-root modes.
    pub identified_modes: Vec<IdentifiedMode>,
    /// First-mode damping ratio from the linearised closed loop's eigenvalues; null when the loop is
    /// not linear (quantised or sampled sensor, LuGre friction).
    pub first_mode_damping_ratio_eig: Option<f64>,
    /// First-mode frequency (cycles per rev), from the free decay.
    pub first_mode_freq_per_rev: Option<f64>,
    /// The mode `first_mode_damping_ratio_eig` belongs to: the linearised loop's oscillatory
    /// eigenvalue of lowest frequency (cycles per rev).
    pub first_mode_eig_freq_per_rev: Option<f64>,
    /// Eigenvalues of the linearised loop with a positive real part (any mode).
    pub unstable_eigen_modes: usize,
    /// Details of the envelope fit.
    pub free_decay: Option<EnvelopeFit>,
    /// Sensor counters over the maneuver run.
    pub sensor_stats: SensorStats,
    /// Image sensing figures (maneuver and free decay together), with the image sensor only.
    #[serde(flatten)]
    pub image: Option<ImageSummary>,
}

/// Image-in-the-loop figures: frames, invalid frames, measurement error and per-stage time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ImageSummary {
    /// Camera samples (frames) in both runs.
    pub frames: usize,
    /// Frames without a valid measurement (the loop held the last valid value).
    pub invalid_frames: usize,
    /// Of those, lost to the injected frame drop.
    pub dropped_frames: usize,
    /// RMS of the estimate against the true differential twist over the valid frames (deg).
    pub measurement_rms_error_deg: f64,
    /// Mean time to render a frame (ms).
    pub render_ms_per_frame: f64,
    /// Mean time to measure a frame (ms).
    pub measure_ms_per_frame: f64,
    /// Mean time of the control (integration) per frame: the runs' wall time less render and
    /// measure (ms). The maneuver and the free decay run in parallel, so the wall clock is shorter.
    pub control_ms_per_frame: f64,
}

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
    let (report, records, images) = match choice {
        SensorChoice::Ideal => {
            let (mut a, mut b) = (scenario.ideal_sensor(), scenario.ideal_sensor());
            return Ok(simulate_with_sensors(
                scenario, &system, &mut a, &mut b, progress,
            )?);
        }
        SensorChoice::Quantized => {
            let (mut a, mut b) = (scenario.quantized_sensor(), scenario.quantized_sensor());
            return Ok(simulate_with_sensors(
                scenario, &system, &mut a, &mut b, progress,
            )?);
        }
        SensorChoice::Image {
            seed,
            drop_probability,
        } => {
            let mut a = scenario.image_sensor(seed, drop_probability)?;
            let rate = scenario.sensing.camera_rate_hz;
            let frames_a = (scenario.simulation.duration_s * rate).ceil() as u64 + 1;
            let mut b = a.fresh(seed + frames_a);
            if let Some((h, every)) = hook {
                a = a.with_hook_every(h, every);
            }
            let SimulationRun {
                report: mut r,
                records: rec,
                ..
            } = simulate_with_sensors(scenario, &system, &mut a, &mut b, progress)?;
            r.image = Some(image_summary(&a, &b, &rec));
            let images = ImageRecords {
                maneuver: std::mem::take(&mut a.records),
                free_decay: std::mem::take(&mut b.records),
            };
            (r, rec, images)
        }
    };
    Ok(SimulationRun {
        report,
        records,
        images,
    })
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
    let unstable_eigen_modes = system
        .closed_loop_eigenvalues()
        .iter()
        .filter(|z| z.re > 0.0)
        .count();
    let mut warnings = divergence_warnings(&maneuver_run, &decay_run, unstable_eigen_modes);
    let free_decay = decay_run.record;
    let spin = scenario.blade_params().spin_rate_rad_s;
    let decay = free_decay_figures(&free_decay, start, &system.ladder, spin, &mut warnings);
    let stable = warnings.is_empty();
    let eig = (linear && stable)
        .then(|| system.first_mode_damping_eig())
        .flatten();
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
            first_mode_damping_ratio: decay.first.filter(|_| stable),
            second_mode_damping_ratio: decay.second.filter(|_| stable),
            third_mode_damping_ratio: decay.third.filter(|_| stable),
            first_mode_damping_ratio_eig: eig,
            first_mode_freq_per_rev: decay.first_freq_per_rev.filter(|_| stable),
            identified_modes: decay.identified.into_iter().filter(|_| stable).collect(),
            first_mode_eig_freq_per_rev: system.first_mode().map(|z| z.im / spin),
            unstable_eigen_modes,
            free_decay: decay.fit.filter(|_| stable),
            sensor_stats: stats,
            image: None,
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
    let x0 = match scenario.simulation.free_decay_start {
        FreeDecayStart::FirstMode => system.first_mode_state(tip_amplitude)?,
        FreeDecayStart::TipTwist => system.released_tip_state(tip_amplitude),
    };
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

/// The free decay's damping figures, before the stability verdict hides them: the envelope fit,
/// ERA's modes and the first three blade modes among them.
struct DecayFigures {
    fit: Option<EnvelopeFit>,
    identified: Vec<IdentifiedMode>,
    first: Option<f64>,
    second: Option<f64>,
    third: Option<f64>,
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
        first_freq_per_rev,
    }
}

/// The first three blade modes among ERA's: mode k is the strongest identified mode whose frequency
/// lies in the k-th window between the midpoints of the blade's clamped-root mode frequencies
/// (the first from 0.6 times the first clamped mode). Controller modes and stick-slip artefacts lie
/// outside or are weaker; a window with no mode gives None.
fn pick_blade_modes(
    identified: &[IdentifiedMode],
    ladder: &crate::blade::LadderModel,
) -> Vec<Option<IdentifiedMode>> {
    let Ok(clamped) = ladder.clamped_root_modes(4) else {
        return vec![None; 3];
    };
    let w: Vec<f64> = clamped.iter().map(|m| m.omega_rad_s).collect();
    (0..3.min(w.len()))
        .map(|k| {
            let lo = if k == 0 {
                0.6 * w[0]
            } else {
                0.5 * (w[k - 1] + w[k])
            };
            let hi = w
                .get(k + 1)
                .map_or(f64::INFINITY, |next| 0.5 * (w[k] + next));
            identified
                .iter()
                .filter(|m| m.freq_rad_s >= lo && m.freq_rad_s < hi)
                .max_by(|a, b| a.relative_amplitude.total_cmp(&b.relative_amplitude))
                .copied()
        })
        .collect()
}

/// Whether a free decay grows: the largest |tip twist| over its last quarter above 1.5 times that
/// over its first (a stable decay, however lightly damped, only shrinks; 1.5 leaves room for a
/// quantised or image-sensed loop's bounded limit cycle).
fn decay_grows(tip_rad: &[f64]) -> bool {
    let q = tip_rad.len() / 4;
    if q == 0 {
        return false;
    }
    let peak = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let (first, last) = (peak(&tip_rad[..q]), peak(&tip_rad[tip_rad.len() - q..]));
    last.is_nan() || last > 1.5 * first
}

impl SimulationReport {
    /// A readable summary.
    pub fn to_table(&self) -> String {
        let pct = |z: Option<f64>| z.map_or("n/a".to_string(), |z| format!("{:.5} %", 100.0 * z));
        let image = self.image.map_or(String::new(), |i| {
            format!(
                "image sensing: {} frames, {} invalid ({} dropped), measurement RMS error {:.4} deg; per frame: render {:.2} ms, measure {:.2} ms, control {:.2} ms\n",
                i.frames, i.invalid_frames, i.dropped_frames, i.measurement_rms_error_deg, i.render_ms_per_frame, i.measure_ms_per_frame, i.control_ms_per_frame
            )
        });
        let warnings: String = self
            .warnings
            .iter()
            .map(|w| format!("UNSTABLE: {w}\n"))
            .collect();
        let friction = format!(
            "friction: {} (compensation: {}), root stuck {:.1} % of the maneuver; peak motor current {:.4} A; power drawn {:.4} W\n",
            self.friction_model,
            self.friction_compensation,
            100.0 * self.stick_fraction,
            self.summary.peak_motor_current_a,
            self.summary.avg_power_drawn_w
        );
        warnings + &image + &friction + &format!(
            "sensor: {} ({} loop), {:.0} s simulated, step {} s\n\
             root tracking error (steady amplitude of theta_ref - theta_1): {:.4} rad\n\
             first-mode damping: {} (free decay of theta_tip), {} (closed-loop eigenvalues)\n\
             average power V I (net): {:.4} W; peak friction torque {:.4} N m; peak root torque on the blade {:.3e} N m\n\
             sensor samples {}, invalid {}\n",
            self.sensor,
            if self.outer_loop { "inner + outer" } else { "inner only" },
            self.duration_s,
            self.step_s,
            self.summary.root_tracking_error_rad,
            pct(self.first_mode_damping_ratio),
            pct(self.first_mode_damping_ratio_eig),
            self.summary.avg_power_w,
            self.summary.peak_friction_torque_nm,
            self.summary.peak_root_torque_nm,
            self.sensor_stats.samples,
            self.sensor_stats.invalid,
        )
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
