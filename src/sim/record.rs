//! The time histories of a run, and their CSV form.

use std::path::Path;

use serde::Serialize;

/// One simulated run, sampled at every step (SI units).
#[derive(Debug, Clone, Default, Serialize)]
pub struct Record {
    /// Time (s).
    pub t_s: Vec<f64>,
    /// Reference theta_ref (rad).
    pub theta_ref_rad: Vec<f64>,
    /// Root twist theta_1 (rad).
    pub theta_1_rad: Vec<f64>,
    /// Station twist (rad).
    pub theta_station_rad: Vec<f64>,
    /// Tip twist (rad).
    pub theta_tip_rad: Vec<f64>,
    /// True differential twist theta_station - theta_1 (rad).
    pub differential_twist_true_rad: Vec<f64>,
    /// Measured (held) differential twist fed to the outer loop (rad).
    pub differential_twist_measured_rad: Vec<f64>,
    /// Motor current (A).
    pub current_a: Vec<f64>,
    /// Motor terminal voltage (V).
    pub voltage_v: Vec<f64>,
    /// Electrical power V I (W).
    pub power_w: Vec<f64>,
    /// Friction torque at the root (N m).
    pub friction_nm: Vec<f64>,
    /// Torque the root applies to the blade (N m).
    pub root_torque_nm: Vec<f64>,
    /// Wall time of the run, sensor included (s).
    #[serde(skip)]
    pub wall_s: f64,
    /// When every rung's differential twist was kept (s): once a second of simulated time.
    #[serde(skip)]
    pub rung_twist_t_s: Vec<f64>,
    /// Every rung's differential twist theta_i - theta_1 at those instants (rad; rungs 2 to N + 1).
    #[serde(skip)]
    pub rung_twist_rad: Vec<Vec<f32>>,
}

/// The maneuver run's record and the free-decay record of one simulation.
#[derive(Debug, Clone, Default)]
pub struct SimulationRecords {
    /// The maneuver.
    pub maneuver: Record,
    /// The free decay.
    pub free_decay: Record,
}

/// One CSV row: the header is these field names, so it cannot drift from the values.
#[derive(Debug, Serialize)]
struct CsvRow {
    t_s: f64,
    theta_ref_rad: f64,
    theta_1_rad: f64,
    theta_station_rad: f64,
    theta_tip_rad: f64,
    differential_twist_true_rad: f64,
    differential_twist_measured_rad: f64,
    current_a: f64,
    voltage_v: f64,
    power_w: f64,
    friction_nm: f64,
    root_torque_nm: f64,
}

/// Why a CSV file could not be written.
#[derive(Debug, thiserror::Error)]
#[error("writing {path}: {message}")]
pub struct CsvError {
    /// The file.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

impl CsvError {
    /// A CSV file that cannot be written is the run's.
    pub fn kind(&self) -> crate::validate::ErrorKind {
        crate::validate::ErrorKind::Run
    }
}

impl Record {
    /// Write the record as CSV, one row every `every_s` seconds (SI units; the header names them).
    pub fn write_csv(&self, every_s: f64, path: &Path) -> Result<(), CsvError> {
        let err = |e: &dyn std::fmt::Display| CsvError {
            path: path.display().to_string(),
            message: e.to_string(),
        };
        let dt = if self.t_s.len() > 1 {
            self.t_s[1] - self.t_s[0]
        } else {
            every_s
        };
        let every = ((every_s / dt).round() as usize).max(1);
        let mut w = csv::Writer::from_path(path).map_err(|e| err(&e))?;
        for i in (0..self.t_s.len()).step_by(every) {
            w.serialize(CsvRow {
                t_s: self.t_s[i],
                theta_ref_rad: self.theta_ref_rad[i],
                theta_1_rad: self.theta_1_rad[i],
                theta_station_rad: self.theta_station_rad[i],
                theta_tip_rad: self.theta_tip_rad[i],
                differential_twist_true_rad: self.differential_twist_true_rad[i],
                differential_twist_measured_rad: self.differential_twist_measured_rad[i],
                current_a: self.current_a[i],
                voltage_v: self.voltage_v[i],
                power_w: self.power_w[i],
                friction_nm: self.friction_nm[i],
                root_torque_nm: self.root_torque_nm[i],
            })
            .map_err(|e| err(&e))?;
        }
        w.flush().map_err(|e| err(&e))
    }
}
