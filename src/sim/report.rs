//! `heliotwist simulate`: a maneuver run and a free-decay run with the chosen sensor, summarised
//! with the figures of thesis Section 3.2-3.3.

use serde::Serialize;

use super::damping::{envelope_fit, EnvelopeFit};
use super::{
    loop_is_linear, run, summarise, ClosedLoop, Record, RunOptions, RunSummary, SensorStats,
    SimError,
};
use crate::control::{DifferentialTwistSensor, Reference};
use crate::scenario::{ManeuverKind, Scenario};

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
    /// Maneuver figures.
    #[serde(flatten)]
    pub summary: RunSummary,
    /// First-mode damping ratio from the free-decay record of theta_tip (envelope fit); null if the
    /// record had too few peaks.
    pub first_mode_damping_ratio: Option<f64>,
    /// First-mode damping ratio from the linearised closed loop's eigenvalues; null when the loop is
    /// not linear (quantised or sampled sensor, LuGre friction).
    pub first_mode_damping_ratio_eig: Option<f64>,
    /// First-mode frequency (cycles per rev), from the free decay.
    pub first_mode_freq_per_rev: Option<f64>,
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

/// Which sensor closes the outer loop.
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

/// The frames of an image-sensing run.
#[derive(Debug, Clone, Default)]
pub struct ImageRecords {
    /// Maneuver frames.
    pub maneuver: Vec<super::image_sensor::FrameRecord>,
    /// Free-decay frames.
    pub free_decay: Vec<super::image_sensor::FrameRecord>,
}

/// Run the scenario with a sensor choice. `hook` (image sensor only) sees every rendered frame of
/// the maneuver run, e.g. to log some to rerun.
pub fn simulate_with(
    scenario: &Scenario,
    choice: SensorChoice,
    duration_s: f64,
    hook: Option<super::image_sensor::FrameHook<'_>>,
    progress: &mut dyn FnMut(f64),
) -> Result<(SimulationReport, SimulationRecords, ImageRecords), SimError> {
    use super::image_sensor::ImageSensor;
    use crate::control::{IdealSensor, QuantizedSensor};
    match choice {
        SensorChoice::Ideal => {
            let (r, rec) = simulate_scenario(
                scenario,
                &mut IdealSensor,
                &mut IdealSensor,
                duration_s,
                progress,
            )?;
            Ok((r, rec, ImageRecords::default()))
        }
        SensorChoice::Quantized => {
            let step = scenario.sensing.quantizer_step_deg.to_radians();
            let (mut a, mut b) = (
                QuantizedSensor { step_rad: step },
                QuantizedSensor { step_rad: step },
            );
            let (r, rec) = simulate_scenario(scenario, &mut a, &mut b, duration_s, progress)?;
            Ok((r, rec, ImageRecords::default()))
        }
        SensorChoice::Image {
            seed,
            drop_probability,
        } => {
            let mut s = scenario.clone();
            s.sensing.sample_rate_hz = s.sensing.camera_rate_hz;
            let mut a = ImageSensor::new(&s, seed, drop_probability)?;
            if let Some(h) = hook {
                a = a.with_hook(h);
            }
            let frames_a = (duration_s * s.sensing.camera_rate_hz).ceil() as u64 + 1;
            let mut b = ImageSensor::new(&s, seed + frames_a, drop_probability)?;
            let (mut r, rec) = simulate_scenario(&s, &mut a, &mut b, duration_s, progress)?;
            let wall = rec.maneuver.wall_s + rec.free_decay.wall_s;
            let (sa, sb) = (a.stats(), b.stats());
            let frames = sa.frames + sb.frames;
            let rendered = (frames - sa.dropped_frames - sb.dropped_frames).max(1) as f64;
            let render_s = a.times.render_s + b.times.render_s;
            let measure_s = a.times.measure_s + b.times.measure_s;
            let valid_a = (sa.frames - sa.invalid_frames) as f64;
            let valid_b = (sb.frames - sb.invalid_frames) as f64;
            let rms = ((sa.measurement_rms_error_deg.powi(2) * valid_a
                + sb.measurement_rms_error_deg.powi(2) * valid_b)
                / (valid_a + valid_b).max(1.0))
            .sqrt();
            r.image = Some(ImageSummary {
                frames,
                invalid_frames: sa.invalid_frames + sb.invalid_frames,
                dropped_frames: sa.dropped_frames + sb.dropped_frames,
                measurement_rms_error_deg: rms,
                render_ms_per_frame: 1e3 * render_s / rendered,
                measure_ms_per_frame: 1e3 * measure_s / rendered,
                control_ms_per_frame: 1e3 * (wall - render_s - measure_s).max(0.0)
                    / frames.max(1) as f64,
            });
            let images = ImageRecords {
                maneuver: std::mem::take(&mut a.records),
                free_decay: std::mem::take(&mut b.records),
            };
            Ok((r, rec, images))
        }
    }
}

/// The maneuver run's record, for CSV and plots, and the free-decay record.
pub struct SimulationRecords {
    /// The maneuver.
    pub maneuver: Record,
    /// The free decay.
    pub free_decay: Record,
}

/// Run the scenario's maneuver for `duration_s` with `maneuver_sensor`, and a free decay from the
/// first closed-loop mode with `decay_sensor` (a second sensor of the same kind, so each run starts
/// fresh). `progress` follows the maneuver run.
pub fn simulate_scenario(
    scenario: &Scenario,
    maneuver_sensor: &mut dyn DifferentialTwistSensor,
    decay_sensor: &mut (dyn DifferentialTwistSensor + Send),
    duration_s: f64,
    progress: &mut dyn FnMut(f64),
) -> Result<(SimulationReport, SimulationRecords), SimError> {
    let system = ClosedLoop::from_scenario(scenario);
    let spin = scenario.blade_params().spin_rate_rad_s;
    let reference = Reference::from_section(&scenario.maneuver, spin);
    let mut opts = RunOptions::from_scenario(scenario);
    opts.duration_s = duration_s;
    let decay_opts = RunOptions {
        duration_s: scenario.simulation.free_decay_duration_s,
        ..opts
    };
    let name = maneuver_sensor.name().to_string();
    let x0 = system.first_mode_state(
        scenario
            .simulation
            .free_decay_tip_amplitude_deg
            .to_radians(),
    )?;
    let hold = Reference {
        kind: ManeuverKind::Collective,
        amplitude_rad: 0.0,
        ..reference
    };
    // The maneuver and the free decay are independent runs: the decay runs on a second thread
    // (same numbers as running them in turn; each has its own sensor and seeds).
    let (maneuver_result, decay_result) = std::thread::scope(|scope| {
        let decay = scope.spawn(|| {
            run(
                &system,
                &hold,
                decay_sensor,
                &decay_opts,
                Some(&x0),
                &mut |_| {},
            )
        });
        let maneuver = run(&system, &reference, maneuver_sensor, &opts, None, progress);
        (maneuver, decay.join())
    });
    let (maneuver, stats) = maneuver_result?;
    let (free_decay, _) = match decay_result {
        Ok(r) => r?,
        Err(panic) => std::panic::resume_unwind(panic),
    };
    let summary = summarise(&maneuver, &reference);
    let fit = envelope_fit(&free_decay.t_s, &free_decay.theta_tip);
    let eig = loop_is_linear(&system, &name, &opts)
        .then(|| system.first_mode_damping_eig())
        .flatten();
    Ok((
        SimulationReport {
            sensor: name,
            duration_s,
            step_s: opts.step_s,
            outer_loop: system.lag.gain > 0.0,
            summary,
            first_mode_damping_ratio: fit.map(|f| f.damping_ratio),
            first_mode_damping_ratio_eig: eig,
            first_mode_freq_per_rev: fit.map(|f| f.damped_freq_rad_s / spin),
            free_decay: fit,
            sensor_stats: stats,
            image: None,
        },
        SimulationRecords {
            maneuver,
            free_decay,
        },
    ))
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
        image + &format!(
            "sensor: {} ({} loop), {:.0} s simulated, step {} s\n\
             root tracking error (steady amplitude of theta_ref - theta_1): {:.4} rad\n\
             first-mode damping: {} (free decay of theta_tip), {} (closed-loop eigenvalues)\n\
             average power V I: {:.4} W; peak friction torque {:.4} N m; peak root torque on the blade {:.3e} N m\n\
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
