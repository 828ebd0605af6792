//! `heliotwist sweep`: any scenario key over a grid or a Monte Carlo, sharded, on every core, and
//! resumable; results as CSV and Parquet, one row per case with its parameters and scenario hash.
//!
//! Each finished case is written at once to `DIR/cases/NNNNNN.json`, so an interrupted run resumes
//! where it stopped (cases already in `DIR` with the same hash are skipped) and shards run anywhere
//! (case k belongs to shard `k mod N + 1` of `--shard K/N`). `DIR/results.csv` and
//! `DIR/results.parquet` are rebuilt from every case file in `DIR`, sorted by case, so the merge
//! of the shards equals the unsharded run byte for byte.

pub mod plan;
mod table;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::simulate::{simulate, SensorChoice};
pub use plan::{Case, Plan};
pub use table::{write_tables, ResultTable};

/// Why a sweep could not run.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The plan has a bad key or value.
    #[error("invalid sweep plan: {key}: {message}")]
    Plan {
        /// The plan key.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A case's scenario does not validate.
    #[error("sweep case {index} ({params}): {message}")]
    Case {
        /// Case index.
        index: usize,
        /// Its plan keys and values.
        params: String,
        /// The scenario's complaint.
        message: String,
    },
    /// The plan's base scenario cannot be used.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// A shard `K/N` out of range (the CLI's `--shard`).
    #[error("shard {0}: allowed K/N with 1 <= K <= N")]
    Shard(String),
    /// A results folder holds a different sweep, or two folders disagree.
    #[error("{path}: {message}")]
    Conflict {
        /// The folder or file.
        path: PathBuf,
        /// What disagrees.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl SweepError {
    /// A plan, a case, a shard or a results folder the user named is theirs to fix; a file that
    /// cannot be read or written is the run's.
    pub fn kind(&self) -> crate::validate::ErrorKind {
        match self {
            Self::Plan { .. }
            | Self::Case { .. }
            | Self::Scenario(_)
            | Self::Shard(_)
            | Self::Conflict { .. } => crate::validate::ErrorKind::UserInput,
            Self::Io { .. } => crate::validate::ErrorKind::Run,
        }
    }
}

/// One finished case, as stored in `DIR/cases/`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseResult {
    /// Case index.
    pub case: usize,
    /// Hash of the case's scenario.
    pub hash: String,
    /// Plan key -> value.
    pub params: BTreeMap<String, serde_json::Value>,
    /// The plan's keys in order (the column order).
    pub keys: Vec<String>,
    /// Output -> value (null where the run has none, e.g. no damping for an unstable run).
    pub outputs: BTreeMap<String, serde_json::Value>,
    /// The outputs in the plan's order.
    pub output_names: Vec<String>,
}

/// `--shard K/N`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 1-based.
    pub k: usize,
    /// Number of shards.
    pub n: usize,
}

impl Shard {
    /// Parse `K/N`.
    pub fn parse(text: &str) -> Result<Self, SweepError> {
        let bad = || SweepError::Shard(text.to_string());
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if n == 0 || k == 0 || k > n {
            return Err(bad());
        }
        Ok(Self { k, n })
    }

    /// Whether case `index` is this shard's.
    pub fn owns(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }
}

/// What a sweep run did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SweepSummary {
    /// Cases in the plan.
    pub cases: usize,
    /// Of those, this shard's.
    pub in_shard: usize,
    /// Run now.
    pub ran: usize,
    /// Already in the folder (resumed).
    pub skipped: usize,
}

fn io(path: &Path, e: impl std::fmt::Display) -> SweepError {
    SweepError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn case_path(dir: &Path, index: usize) -> PathBuf {
    dir.join("cases").join(format!("{index:06}.json"))
}

/// Read every case file in `dir/cases`.
pub fn read_cases(dir: &Path) -> Result<Vec<CaseResult>, SweepError> {
    let cases_dir = dir.join("cases");
    let mut out = Vec::new();
    if !cases_dir.is_dir() {
        return Ok(out);
    }
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&cases_dir)
        .map_err(|e| io(&cases_dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    paths.sort();
    for p in paths {
        let text = std::fs::read_to_string(&p).map_err(|e| io(&p, e))?;
        out.push(serde_json::from_str(&text).map_err(|e| io(&p, e))?);
    }
    Ok(out)
}

/// Run the plan's cases of `shard` (all without) into `dir`, on `jobs` threads (all cores
/// without), skipping cases already there; `progress` gets (done, total) of this shard's cases.
pub fn run_sweep(
    plan: &Plan,
    dir: &Path,
    shard: Option<Shard>,
    jobs: Option<usize>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<SweepSummary, SweepError> {
    let cases = plan.cases()?;
    let cases_dir = dir.join("cases");
    std::fs::create_dir_all(&cases_dir).map_err(|e| io(&cases_dir, e))?;
    let existing: BTreeMap<usize, CaseResult> =
        read_cases(dir)?.into_iter().map(|c| (c.case, c)).collect();
    let mine: Vec<&Case> = cases
        .iter()
        .filter(|c| shard.is_none_or(|s| s.owns(c.index)))
        .collect();
    let mut todo = Vec::new();
    for c in &mine {
        match existing.get(&c.index) {
            Some(done) if done.hash == c.hash => {}
            Some(done) => {
                return Err(SweepError::Conflict {
                    path: case_path(dir, c.index),
                    message: format!(
                        "case {} was run for another scenario (hash {} there, {} in this plan): use a new folder",
                        c.index, done.hash, c.hash
                    ),
                })
            }
            None => todo.push(*c),
        }
    }
    let skipped = mine.len() - todo.len();
    let done = AtomicUsize::new(skipped);
    progress(skipped, mine.len());
    let run_all = || -> Result<(), SweepError> {
        todo.par_iter().try_for_each(|case| {
            let result = run_case(plan, case)?;
            let path = case_path(dir, case.index);
            let tmp = path.with_extension("json.partial");
            let text = serde_json::to_string_pretty(&result).map_err(|e| io(&path, e))?;
            std::fs::write(&tmp, text).map_err(|e| io(&tmp, e))?;
            std::fs::rename(&tmp, &path).map_err(|e| io(&path, e))?;
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, mine.len());
            Ok(())
        })
    };
    match jobs {
        Some(j) => rayon::ThreadPoolBuilder::new()
            .num_threads(j.max(1))
            .build()
            .map_err(|e| io(dir, e))?
            .install(run_all)?,
        None => run_all()?,
    }
    write_tables(dir, &read_cases(dir)?)?;
    Ok(SweepSummary {
        cases: cases.len(),
        in_shard: mine.len(),
        ran: todo.len(),
        skipped,
    })
}

/// Simulate one case and keep the plan's outputs.
fn run_case(plan: &Plan, case: &Case) -> Result<CaseResult, SweepError> {
    let choice = SensorChoice::new(plan.sensor, plan.seed, 0.0).map_err(|e| SweepError::Plan {
        key: "run.sensor".into(),
        message: e.to_string(),
    })?;
    let fail = |message: String| SweepError::Case {
        index: case.index,
        params: case
            .params
            .iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect::<Vec<_>>()
            .join(", "),
        message,
    };
    let run =
        simulate(&case.scenario, choice, None, &mut |_| {}).map_err(|e| fail(e.to_string()))?;
    let json = serde_json::to_value(&run.report).map_err(|e| fail(e.to_string()))?;
    let outputs = plan
        .outputs
        .iter()
        .map(|o| {
            (
                o.clone(),
                json.get(o).cloned().unwrap_or(serde_json::Value::Null),
            )
        })
        .collect();
    let params = case
        .params
        .iter()
        .map(|(k, v)| (k.clone(), toml_to_json(v)))
        .collect();
    Ok(CaseResult {
        case: case.index,
        hash: case.hash.clone(),
        params,
        keys: case.params.iter().map(|(k, _)| k.clone()).collect(),
        outputs,
        output_names: plan.outputs.clone(),
    })
}

fn toml_to_json(v: &toml::Value) -> serde_json::Value {
    match v {
        toml::Value::Integer(i) => serde_json::Value::from(*i),
        toml::Value::Float(f) => serde_json::Value::from(*f),
        toml::Value::Boolean(b) => serde_json::Value::from(*b),
        toml::Value::String(s) => serde_json::Value::from(s.clone()),
        other => serde_json::Value::from(other.to_string()),
    }
}

/// Join the case files of several folders (shards) into `out`: the same case in two folders must
/// agree. Returns the number of cases.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<usize, SweepError> {
    let mut all: BTreeMap<usize, CaseResult> = BTreeMap::new();
    for d in dirs {
        if !d.join("cases").is_dir() {
            return Err(SweepError::Conflict {
                path: d.clone(),
                message: "no cases/ folder: not a sweep results folder".into(),
            });
        }
        for c in read_cases(d)? {
            match all.get(&c.case) {
                Some(prev) if *prev != c => {
                    return Err(SweepError::Conflict {
                        path: d.clone(),
                        message: format!("case {} differs from another folder's", c.case),
                    })
                }
                _ => {
                    all.insert(c.case, c);
                }
            }
        }
    }
    let cases_dir = out.join("cases");
    std::fs::create_dir_all(&cases_dir).map_err(|e| io(&cases_dir, e))?;
    for c in all.values() {
        let path = case_path(out, c.case);
        let text = serde_json::to_string_pretty(c).map_err(|e| io(&path, e))?;
        std::fs::write(&path, text).map_err(|e| io(&path, e))?;
    }
    let cases: Vec<CaseResult> = all.into_values().collect();
    write_tables(out, &cases)?;
    Ok(cases.len())
}

/// Plot `output` of the sweep in `dir` against its plan keys: a line for one key, a heat map for
/// two (the first key across, the second up); writes `dir/plot-<output>.png` and returns its path.
pub fn plot_sweep(dir: &Path, output: &str) -> Result<PathBuf, SweepError> {
    let cases = read_cases(dir)?;
    let table = ResultTable::new(&cases);
    let first = cases.first().ok_or_else(|| SweepError::Conflict {
        path: dir.to_path_buf(),
        message: "no cases to plot".into(),
    })?;
    let keys = first.keys.clone();
    let z = table.column(output).ok_or_else(|| SweepError::Plan {
        key: "--output".into(),
        message: format!(
            "{output} is not a column of this sweep (outputs: {})",
            first.output_names.join(", ")
        ),
    })?;
    let as_f64 = |v: &serde_json::Value| v.as_f64().or_else(|| v.as_bool().map(|b| b as u8 as f64));
    let stem = dir.join(format!("plot-{output}"));
    let plot_err = |e: crate::viz::plot::PlotError| io(&stem, e);
    match keys.as_slice() {
        [x] => {
            let xs = table.column(x).unwrap_or_default();
            let points = xs
                .iter()
                .zip(&z)
                .filter_map(|(a, b)| Some((a.as_f64()?, as_f64(b)?)))
                .collect::<Vec<_>>();
            let log_x = points.iter().all(|p| p.0 > 0.0) && {
                let (lo, hi) = points.iter().fold((f64::INFINITY, 0.0f64), |(l, h), p| {
                    (l.min(p.0), h.max(p.0))
                });
                hi / lo > 50.0
            };
            crate::viz::plot::sweep_line(x, output, points, log_x, &stem).map_err(plot_err)?;
        }
        [x, y] => {
            let distinct = |name: &str| {
                let mut v: Vec<String> = Vec::new();
                for c in table.column(name).unwrap_or_default() {
                    let s = c.to_string();
                    if !v.contains(&s) {
                        v.push(s);
                    }
                }
                v
            };
            let (xv, yv) = (distinct(x), distinct(y));
            let mut grid = vec![vec![None; xv.len()]; yv.len()];
            let (xs, ys) = (
                table.column(x).unwrap_or_default(),
                table.column(y).unwrap_or_default(),
            );
            for ((a, b), v) in xs.iter().zip(&ys).zip(&z) {
                let (j, i) = (
                    xv.iter().position(|s| *s == a.to_string()),
                    yv.iter().position(|s| *s == b.to_string()),
                );
                if let (Some(i), Some(j)) = (i, j) {
                    grid[i][j] = as_f64(v);
                }
            }
            crate::viz::plot::sweep_heat_map(x, y, output, &xv, &yv, &grid, &stem)
                .map_err(plot_err)?;
        }
        _ => {
            return Err(SweepError::Plan {
                key: "plot".into(),
                message: format!(
                    "a plot needs a sweep of one or two keys; this one has {} ({})",
                    keys.len(),
                    keys.join(", ")
                ),
            })
        }
    }
    Ok(stem.with_extension("png"))
}
