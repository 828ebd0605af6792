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
}

/// The maneuver run's record, for CSV and plots, and the free-decay record.
pub struct SimulationRecords {
    /// The maneuver.
    pub maneuver: Record,
    /// The free decay.
    pub free_decay: Record,
}

/// Run the scenario's maneuver for `duration_s`, then a free decay from the first closed-loop mode,
/// both with sensors made by `make_sensor`.
pub fn simulate_scenario(
    scenario: &Scenario,
    make_sensor: &mut dyn FnMut() -> Box<dyn DifferentialTwistSensor>,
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
    let total = opts.duration_s + decay_opts.duration_s;
    let mut sensor = make_sensor();
    let name = sensor.name().to_string();
    let (maneuver, stats) = run(
        &system,
        &reference,
        sensor.as_mut(),
        &opts,
        None,
        &mut |f| progress(f * opts.duration_s / total),
    )?;
    let summary = summarise(&maneuver, &reference);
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
    let mut decay_sensor = make_sensor();
    let (free_decay, _) = run(
        &system,
        &hold,
        decay_sensor.as_mut(),
        &decay_opts,
        Some(&x0),
        &mut |f| progress((opts.duration_s + f * decay_opts.duration_s) / total),
    )?;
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
        format!(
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
