//! What `heliotwist simulate` reports: [`SimulationReport`] (the `--json` keys) and its table.

use serde::Serialize;

use crate::control::discrete::margins::CommandMargins;
use crate::experiment::poles::LightPoles;
use crate::identify::era::IdentifiedMode;
use crate::sensing::faults::FaultStats;
use crate::sim::damping::EnvelopeFit;
use crate::sim::{MembraneCheck, RunSummary, SensorStats};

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
    /// The damping ratios of blade modes 1 to 6 (ERA on the free decay's root, station and tip
    /// twist; a mode ERA does not see is null; all null when the loop is not stable). Modes 1-3
    /// are those of `first_mode_damping_ratio` and the next two after a tip-twist start; after a
    /// first-mode start the first entry is ERA's, the envelope fit is `first_mode_damping_ratio`.
    pub mode_damping_ratios: Vec<Option<f64>>,
    /// Revolutions from the maneuver's start until the tip twist is within 5 % of its final value
    /// for good: the collective's settling to its held pitch. Null for the sine maneuvers (no held
    /// pitch), when the root never reached the pitch, when the tip is outside the band at the end,
    /// or when the loop is not stable.
    pub settling_time_revs: Option<f64>,
    /// Revolutions from the free decay's release until the tip twist is within 5 % of its value at
    /// the release for good (every mode the start excites); null if never, or when not stable.
    pub free_decay_settling_time_revs: Option<f64>,
    /// The free decay's settling from every rung (revolutions): each rung's differential twist
    /// within 5 % of the largest initial departure from where it comes to rest (its mean over the
    /// last revolution), for good (read once a second); null when it does not settle or the run
    /// is not clean.
    pub free_decay_settling_all_rungs_revs: Option<f64>,
    /// The root's static offset per degree of a constant bias on the measurement (deg/deg), from
    /// the linearised loop with an ideal sensor: how far a camera mount that is slightly off
    /// walks the held pitch. Null when the loop has no static equilibrium under a bias (the root
    /// walks away without bound).
    pub root_offset_per_bias: Option<f64>,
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
    /// What the camera pipeline's faults (`[faults]`, `sensing.bias_deg`) did to the maneuver's
    /// frames.
    pub faults: FaultStats,
    /// The membrane's slack check over the maneuver run (the largest twist rate between
    /// neighbouring rungs against its element's slack limit, where and when).
    pub membrane: MembraneCheck,
    /// The same over the free decay.
    pub membrane_free_decay: MembraneCheck,
    /// Where and when the membrane first went slack (either run); null when it never did. A
    /// slack run is not a clean result: its damping figures are null, as an unstable run's.
    pub membrane_slack: Option<MembraneCheck>,
    /// The truth plant the runs were made on, where `[plant]` makes it differ from `[blade]`;
    /// null with no `[plant]`.
    pub truth_plant: Option<TruthPlantReport>,
    /// Each mode ERA identified, matched to the linearised loop's nearest eigenvalue (the
    /// sampled loop's at the run's latency for a frame law): where both exist, how far apart.
    pub mode_matches: Vec<ModeMatch>,
    /// The least damped pole of the linearised loop in each blade mode's band (the bands
    /// `mode_damping_ratios` reads ERA's modes in; [`crate::experiment::poles`]): modes 1-6 from
    /// the eigenvalues, strict (every pole in the band counts), with no identification between;
    /// null for a band with no oscillatory pole.
    pub eig_band_damping_ratios: Vec<Option<f64>>,
    /// The linearised loop's poles below 40 /rev against the least of 0.5 % and the truth's own
    /// open-loop damping of its nearest mode.
    pub light_poles: LightPoles,
    /// A frame law's margins at the actuator command (the sampled loop on the truth at the run's
    /// latency, cut at the plant's input); null for a continuous law.
    pub command_margins: Option<CommandMargins>,
    /// Image sensing figures (maneuver and free decay together), with the image sensor only.
    #[serde(flatten)]
    pub image: Option<ImageSummary>,
    /// The image sensor's camera: the true mount that rendered the frames, the one the
    /// measurement took, and how it was known (`[sensing] mount_calibration`); image sensor only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub camera_mount: Option<CameraMountReport>,
}

/// A mount: roll, yaw, tilt (deg) and the principal point (px).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MountAngles {
    /// Roll (deg).
    pub roll_deg: f64,
    /// Yaw (deg).
    pub yaw_deg: f64,
    /// Tilt (deg).
    pub tilt_deg: f64,
    /// Principal point (px).
    pub principal_point_px: [f64; 2],
}

impl MountAngles {
    /// Of a camera on its mount.
    pub fn of(camera: &crate::camera::MountedCamera) -> Self {
        Self {
            roll_deg: camera.mount.roll_rad.to_degrees(),
            yaw_deg: camera.mount.yaw_rad.to_degrees(),
            tilt_deg: camera.mount.tilt_rad.to_degrees(),
            principal_point_px: [camera.model.cx, camera.model.cy],
        }
    }
}

/// `camera_mount` of the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CameraMountReport {
    /// The camera as it is (`[plant.camera]` over `[camera]`): what rendered the frames.
    pub truth: MountAngles,
    /// What the measurement took: `[camera]`, or the calibration's result.
    pub measured_with: MountAngles,
    /// `none` or `settled-frame`.
    pub calibration: String,
    /// The calibration's fit residual (px) and rows, when one ran.
    pub calibration_residual_px: Option<f64>,
    /// Image rows the calibration fitted.
    pub calibration_rows: Option<usize>,
    /// Why the calibration failed (the measurement then took `[camera]`).
    pub calibration_error: Option<String>,
    /// The measured differential twist's mean error over the valid frames of both runs (deg): what
    /// the mount the measurement took leaves as a bias.
    pub measurement_bias_deg: Option<f64>,
    /// The root's static offset that bias causes (deg; `root_offset_per_bias` times it).
    pub root_offset_deg: Option<f64>,
}

/// An identified mode and the eigenvalue nearest it in the s-plane.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ModeMatch {
    /// ERA's damped frequency (rad/s) and damping ratio.
    pub era_freq_rad_s: f64,
    /// ERA's damping ratio.
    pub era_damping_ratio: f64,
    /// The nearest eigenvalue's damped frequency (rad/s).
    pub eig_freq_rad_s: f64,
    /// Its damping ratio.
    pub eig_damping_ratio: f64,
    /// Their distance in the s-plane (rad/s).
    pub distance_rad_s: f64,
}

/// Match each identified mode to the eigenvalue (of positive imaginary part) nearest it.
pub fn match_modes(
    identified: &[IdentifiedMode],
    eigenvalues: &[nalgebra::Complex<f64>],
) -> Vec<ModeMatch> {
    identified
        .iter()
        .filter_map(|m| {
            let zeta = m.damping_ratio.clamp(-0.999, 0.999);
            let wn = m.freq_rad_s / (1.0 - zeta * zeta).sqrt();
            let s = nalgebra::Complex::new(-zeta * wn, m.freq_rad_s);
            let nearest = eigenvalues
                .iter()
                .filter(|z| z.im > 0.0)
                .min_by(|a, b| (*a - s).norm().total_cmp(&(*b - s).norm()))?;
            Some(ModeMatch {
                era_freq_rad_s: m.freq_rad_s,
                era_damping_ratio: m.damping_ratio,
                eig_freq_rad_s: nearest.im,
                eig_damping_ratio: -nearest.re / nearest.norm(),
                distance_rad_s: (nearest - s).norm(),
            })
        })
        .collect()
}

/// The truth plant of a run, as `[plant]` made it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TruthPlantReport {
    /// Its elements.
    pub elements: usize,
    /// Its sensing rung (1-based) and that rung's span (m): the design's station moved to the
    /// truth's nearest rung.
    pub station_rung: usize,
    /// The span of that rung (m).
    pub station_m: f64,
    /// The further stations' rungs on the truth (a frame law's).
    pub extra_station_rungs: Vec<usize>,
    /// The propeller moment: linear or nonlinear.
    pub propeller_moment: String,
    /// The damping: viscous or structural.
    pub damping: String,
    /// One encoder count at the root (rad); null for the exact root.
    pub encoder_root_quantum_rad: Option<f64>,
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

impl SimulationReport {
    /// A readable summary.
    pub fn to_table(&self) -> String {
        let pct = |z: Option<f64>| z.map_or("n/a".to_string(), |z| format!("{:.5} %", 100.0 * z));
        let revs = |t: Option<f64>| t.map_or("n/a".to_string(), |t| format!("in {t:.2} rev"));
        let mut image = self.image.map_or(String::new(), |i| {
            format!(
                "image sensing: {} frames, {} invalid ({} dropped), measurement RMS error {:.4} deg; per frame: render {:.2} ms, measure {:.2} ms, control {:.2} ms\n",
                i.frames, i.invalid_frames, i.dropped_frames, i.measurement_rms_error_deg, i.render_ms_per_frame, i.measure_ms_per_frame, i.control_ms_per_frame
            )
        });
        if let Some(c) = &self.camera_mount {
            let m = |a: &MountAngles| {
                format!(
                    "roll {:.4}, yaw {:.4}, tilt {:.4} deg, principal point ({:.2}, {:.2}) px",
                    a.roll_deg,
                    a.yaw_deg,
                    a.tilt_deg,
                    a.principal_point_px[0],
                    a.principal_point_px[1]
                )
            };
            image.push_str(&format!(
                "camera mount: true {}; measured with {} ({}{}); twist bias {} deg, root offset {} deg\n",
                m(&c.truth),
                m(&c.measured_with),
                c.calibration,
                c.calibration_error
                    .as_ref()
                    .map_or(String::new(), |e| format!(": failed, {e}")),
                c.measurement_bias_deg.map_or("n/a".into(), |b| format!("{b:+.4}")),
                c.root_offset_deg.map_or("n/a".into(), |b| format!("{b:+.4}")),
            ));
        }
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
             sensor samples {}, invalid {}, gated {}\n\
             modes 1-6 damping (ERA): {}; settled within 5 %: the held pitch {} (collective only), the free decay {}\n             modes 1-6 damping (the linearised loop's least damped pole in each band): {}; poles below 40 /rev short of min(0.5 %, open loop): {} of {}\n",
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
            self.sensor_stats.frames_gated,
            self.mode_damping_ratios
                .iter()
                .map(|z| pct(*z))
                .collect::<Vec<_>>()
                .join(" / "),
            revs(self.settling_time_revs),
            revs(self.free_decay_settling_time_revs),
            self.eig_band_damping_ratios
                .iter()
                .map(|z| pct(*z))
                .collect::<Vec<_>>()
                .join(" / "),
            self.light_poles.short.len(),
            self.light_poles.checked,
        )
    }
}
