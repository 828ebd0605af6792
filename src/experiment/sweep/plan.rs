//! A sweep plan: scenario keys over a grid and/or a Monte Carlo, the sensor, the outputs to keep.
//! Every case becomes a full scenario and is validated before anything runs.
//!
//! ```toml
//! [run]                       # optional
//! base = "stiction.toml"      # the scenario every case starts from (relative to the plan)
//! sensor = "ideal"            # ideal | quantized | image
//! seed = 1                    # the image sensor's seed
//! outputs = ["first_mode_damping_ratio", "root_tracking_error_rad", "stable"]
//!
//! [grid]                      # every combination, the first key slowest
//! "controller.smith-thesis.outer_gain" = [0.4, 4.0]
//! "blade.damping_n_m2_s_per_rad" = [2e-7, 2e-6]
//!
//! [monte_carlo]               # samples drawn for every grid point
//! seed = 7
//! samples = 20
//! "blade.tip_mass_kg" = { uniform = [0.0, 0.2] }
//! "blade.spin_rate_rpm" = { normal = [0.3333, 0.02] }
//! "actuator.stiction" = { choice = ["off", "lugre"] }
//! ```

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::SweepError;
use crate::render::noise::Rng;
use crate::scenario::{keys, Scenario};
use crate::sensing::SensorKind;

/// Outputs a plan may keep: top-level fields of `simulate --json`.
pub const KNOWN_OUTPUTS: &[&str] = &[
    "stable",
    "first_mode_damping_ratio",
    "first_mode_damping_ratio_eig",
    "second_mode_damping_ratio",
    "third_mode_damping_ratio",
    "first_mode_freq_per_rev",
    "first_mode_eig_freq_per_rev",
    "unstable_eigen_modes",
    "root_tracking_error_rad",
    "avg_power_w",
    "avg_power_drawn_w",
    "peak_motor_current_a",
    "peak_friction_torque_nm",
    "peak_root_torque_nm",
    "stick_fraction",
    "measurement_rms_error_deg",
    "invalid_frames",
];

/// The outputs kept when a plan names none.
const DEFAULT_OUTPUTS: &[&str] = &[
    "stable",
    "first_mode_damping_ratio",
    "first_mode_damping_ratio_eig",
    "root_tracking_error_rad",
    "avg_power_drawn_w",
    "peak_motor_current_a",
    "stick_fraction",
];

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PlanFile {
    #[serde(default)]
    run: RunFile,
    #[serde(default)]
    grid: toml::Table,
    monte_carlo: Option<toml::Table>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RunFile {
    base: Option<String>,
    sensor: Option<SensorKind>,
    seed: Option<u64>,
    outputs: Option<Vec<String>>,
}

/// A distribution of a Monte Carlo key.
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution {
    /// Uniform on [lo, hi].
    Uniform {
        /// Low end.
        lo: f64,
        /// High end.
        hi: f64,
    },
    /// Normal with mean and standard deviation.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation.
        sd: f64,
    },
    /// One of the listed values, equally likely.
    Choice(Vec<toml::Value>),
}

/// A validated plan.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The scenario every case starts from.
    pub base: Scenario,
    /// Whether the plan named it (`run.base`).
    pub base_given: bool,
    /// The sensor every case simulates with.
    pub sensor: SensorKind,
    /// The image sensor's seed.
    pub seed: u64,
    /// The outputs kept, in order.
    pub outputs: Vec<String>,
    /// Grid keys and their values, the first slowest.
    pub grid: Vec<(String, Vec<toml::Value>)>,
    /// Monte Carlo keys and distributions.
    pub monte_carlo: Vec<(String, Distribution)>,
    /// Monte Carlo samples per grid point (1 without a Monte Carlo).
    pub samples: usize,
    /// Monte Carlo seed.
    pub mc_seed: u64,
}

/// One case: its index, the plan keys' values and the full scenario.
#[derive(Debug, Clone)]
pub struct Case {
    /// Index in the plan (0-based).
    pub index: usize,
    /// Plan key and value, in the plan's key order (grid, then Monte Carlo).
    pub params: Vec<(String, toml::Value)>,
    /// The scenario.
    pub scenario: Scenario,
    /// FNV-1a hash of the scenario's TOML (16 hex digits).
    pub hash: String,
}

fn invalid(key: &str, value: impl std::fmt::Display, allowed: &str) -> SweepError {
    SweepError::Plan {
        key: key.to_string(),
        message: format!("{value} (allowed: {allowed})"),
    }
}

impl Plan {
    /// Read and validate a plan file; every case's scenario is built and validated too. Without a
    /// `run.base`, cases start from `default_base` (the `--config` scenario, or the thesis's).
    pub fn load(path: &Path, default_base: &Scenario) -> Result<Self, SweepError> {
        let text = std::fs::read_to_string(path).map_err(|e| SweepError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let mut plan = Self::from_toml_str(&text, &dir)?;
        if !plan.base_given {
            plan.base = default_base.clone();
        }
        plan.cases()?;
        Ok(plan)
    }

    /// Parse a plan; `dir` resolves `run.base`.
    pub fn from_toml_str(text: &str, dir: &Path) -> Result<Self, SweepError> {
        let file: PlanFile = toml::from_str(text).map_err(|e| SweepError::Plan {
            key: "plan".into(),
            message: e.to_string(),
        })?;
        let base = match &file.run.base {
            Some(b) => {
                let p: PathBuf = dir.join(b);
                Scenario::load(&p)?
            }
            None => Scenario::default(),
        };
        let outputs: Vec<String> = match file.run.outputs {
            Some(o) => o,
            None => DEFAULT_OUTPUTS.iter().map(|s| s.to_string()).collect(),
        };
        for o in &outputs {
            if !KNOWN_OUTPUTS.contains(&o.as_str()) {
                return Err(invalid("run.outputs", o, &KNOWN_OUTPUTS.join(", ")));
            }
        }
        let mut grid = Vec::new();
        for (key, values) in file.grid {
            let list = values
                .as_array()
                .filter(|a| !a.is_empty())
                .ok_or_else(|| invalid(&format!("grid.\"{key}\""), &values, "a non-empty array"))?;
            grid.push((key, list.clone()));
        }
        let (mut monte_carlo, mut samples, mut mc_seed) = (Vec::new(), 1, 0);
        if let Some(mc) = file.monte_carlo {
            for (key, value) in mc {
                match key.as_str() {
                    "seed" => {
                        mc_seed =
                            value.as_integer().filter(|v| *v >= 0).ok_or_else(|| {
                                invalid("monte_carlo.seed", &value, "an integer >= 0")
                            })? as u64;
                    }
                    "samples" => {
                        samples = value
                            .as_integer()
                            .filter(|v| (1..=1_000_000).contains(v))
                            .ok_or_else(|| {
                                invalid(
                                    "monte_carlo.samples",
                                    &value,
                                    "an integer from 1 to 1000000",
                                )
                            })? as usize;
                    }
                    _ => monte_carlo.push((key.clone(), distribution(&key, &value)?)),
                }
            }
        }
        Ok(Self {
            base,
            base_given: file.run.base.is_some(),
            sensor: file.run.sensor.unwrap_or(SensorKind::Ideal),
            seed: file.run.seed.unwrap_or(1),
            outputs,
            grid,
            monte_carlo,
            samples,
            mc_seed,
        })
    }

    /// The plan's keys, grid then Monte Carlo.
    pub fn keys(&self) -> Vec<String> {
        self.grid
            .iter()
            .map(|(k, _)| k.clone())
            .chain(self.monte_carlo.iter().map(|(k, _)| k.clone()))
            .collect()
    }

    /// Number of cases.
    pub fn len(&self) -> usize {
        self.grid.iter().map(|(_, v)| v.len()).product::<usize>() * self.samples
    }

    /// Whether the plan has no case (never: every key has at least one value).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every case, validated: a bad key or value is an error naming it.
    pub fn cases(&self) -> Result<Vec<Case>, SweepError> {
        let base_value = toml::Value::try_from(&self.base).map_err(|e| SweepError::Plan {
            key: "run.base".into(),
            message: e.to_string(),
        })?;
        (0..self.len()).map(|k| self.case(k, &base_value)).collect()
    }

    /// Case `index`: grid point `index / samples` (the first key slowest), Monte Carlo sample
    /// `index % samples` drawn from its own stream (seed, index), whatever the thread or shard.
    fn case(&self, index: usize, base: &toml::Value) -> Result<Case, SweepError> {
        let mut params = Vec::new();
        let mut rest = index / self.samples;
        let mut strides: Vec<usize> = Vec::new();
        let mut s = 1;
        for (_, values) in self.grid.iter().rev() {
            strides.push(s);
            s *= values.len();
        }
        strides.reverse();
        for ((key, values), stride) in self.grid.iter().zip(strides) {
            params.push((key.clone(), values[rest / stride].clone()));
            rest %= stride;
        }
        let mut rng = Rng::new(self.mc_seed ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        for (key, dist) in &self.monte_carlo {
            let v = match dist {
                Distribution::Uniform { lo, hi } => {
                    toml::Value::Float(lo + (hi - lo) * rng.uniform())
                }
                Distribution::Normal { mean, sd } => toml::Value::Float(mean + sd * rng.normal()),
                Distribution::Choice(list) => {
                    list[((rng.uniform() * list.len() as f64) as usize).min(list.len() - 1)].clone()
                }
            };
            params.push((key.clone(), v));
        }
        let mut value = base.clone();
        for (key, v) in &params {
            set_key(&mut value, key, v)?;
        }
        let text = toml::to_string(&value).map_err(|e| SweepError::Plan {
            key: "case".into(),
            message: e.to_string(),
        })?;
        let mut scenario = Scenario::from_toml_str(&text).map_err(|e| SweepError::Case {
            index,
            params: describe(&params),
            message: e.to_string(),
        })?;
        scenario.base_dir = self.base.base_dir.clone();
        Ok(Case {
            index,
            params,
            scenario,
            hash: format!("{:016x}", fnv1a(text.as_bytes())),
        })
    }
}

/// `key = value, ...` for messages.
fn describe(params: &[(String, toml::Value)]) -> String {
    params
        .iter()
        .map(|(k, v)| format!("{k} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn distribution(key: &str, value: &toml::Value) -> Result<Distribution, SweepError> {
    let allowed = "{ uniform = [lo, hi] }, { normal = [mean, sd] } or { choice = [...] }";
    let table = value
        .as_table()
        .filter(|t| t.len() == 1)
        .ok_or_else(|| invalid(&format!("monte_carlo.\"{key}\""), value, allowed))?;
    let (kind, args) = table
        .iter()
        .next()
        .ok_or_else(|| invalid(key, value, allowed))?;
    let pair = || -> Option<(f64, f64)> {
        let a = args.as_array().filter(|a| a.len() == 2)?;
        let f = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
        Some((f(&a[0])?, f(&a[1])?)).filter(|(x, y)| x.is_finite() && y.is_finite())
    };
    let bad = || invalid(&format!("monte_carlo.\"{key}\""), value, allowed);
    match kind.as_str() {
        "uniform" => {
            let (lo, hi) = pair().filter(|(lo, hi)| lo <= hi).ok_or_else(bad)?;
            Ok(Distribution::Uniform { lo, hi })
        }
        "normal" => {
            let (mean, sd) = pair().filter(|(_, sd)| *sd >= 0.0).ok_or_else(bad)?;
            Ok(Distribution::Normal { mean, sd })
        }
        "choice" => {
            let list = args.as_array().filter(|a| !a.is_empty()).ok_or_else(bad)?;
            Ok(Distribution::Choice(list.clone()))
        }
        _ => Err(bad()),
    }
}

/// Set the dotted scenario key `key` to `value` ([`keys::set`]).
fn set_key(root: &mut toml::Value, key: &str, value: &toml::Value) -> Result<(), SweepError> {
    keys::set(root, key, value).map_err(|e| invalid(&e.key, &e.value, &e.allowed))
}

/// FNV-1a, 64 bits: a stable hash of a case's scenario text.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}
