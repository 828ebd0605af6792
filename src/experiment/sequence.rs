//! `heliotwist measure-sequence`: a directory of frames in, the twist time series of every station
//! out (a [`Record`], for `identify`).
//!
//! The frames are the directory's image files (any encoding `measure` reads), in name order. Their
//! times come from a `timestamps.csv` beside them (columns `frame`, the file name, and `t_s`), or
//! from a frame rate. Each frame is measured at every station with the scenario's measurer (the
//! pipeline `measure` runs, from the station's last valid estimate), its twist and its sigma from
//! the noise kept; a frame a station cannot measure leaves an empty sample there.

use std::path::{Path, PathBuf};

use crate::identify::series::{Channel, Record};
use crate::measure::mosaic::{to_mono, MosaicMethod};
use crate::measure::{read_camera_frame, Measurer, Prior};
use crate::render::encoding::FrameEncoding;
use crate::scenario::Scenario;

use super::ExperimentError;

/// Where the frames' times come from.
#[derive(Debug, Clone, PartialEq)]
pub enum FrameTimes {
    /// A CSV of `frame,t_s` (the file name and its time in seconds).
    File(PathBuf),
    /// Frame i at i / rate (Hz).
    Rate(f64),
}

/// The image files of `dir` in name order, with their times.
pub fn list_frames(dir: &Path, times: &FrameTimes) -> Result<Vec<(PathBuf, f64)>, String> {
    let mut frames: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && FrameEncoding::of_path(p).is_some())
        .collect();
    frames.sort();
    if frames.is_empty() {
        return Err(format!(
            "{}: no frame ({} files)",
            dir.display(),
            FrameEncoding::EXTENSIONS
        ));
    }
    let stamped: Vec<(PathBuf, f64)> = match times {
        FrameTimes::Rate(hz) => frames
            .into_iter()
            .enumerate()
            .map(|(i, p)| (p, i as f64 / hz))
            .collect(),
        FrameTimes::File(csv) => {
            let text =
                std::fs::read_to_string(csv).map_err(|e| format!("{}: {e}", csv.display()))?;
            let mut map = std::collections::HashMap::new();
            let mut lines = text.lines().filter(|l| !l.trim().is_empty());
            let header: Vec<&str> = lines
                .next()
                .unwrap_or("")
                .split(',')
                .map(str::trim)
                .collect();
            let (fc, tc) = match (
                header.iter().position(|h| *h == "frame"),
                header.iter().position(|h| *h == "t_s"),
            ) {
                (Some(f), Some(t)) => (f, t),
                _ => {
                    return Err(format!(
                        "{}: the header needs `frame` and `t_s`",
                        csv.display()
                    ))
                }
            };
            for (n, line) in lines.enumerate() {
                let cells: Vec<&str> = line.split(',').map(str::trim).collect();
                let (Some(f), Some(t)) = (cells.get(fc), cells.get(tc)) else {
                    return Err(format!("{}: data line {} is short", csv.display(), n + 1));
                };
                let t: f64 = t.parse().map_err(|_| {
                    format!(
                        "{}: data line {}, t_s = {t:?} is not a number",
                        csv.display(),
                        n + 1
                    )
                })?;
                map.insert(f.to_string(), t);
            }
            frames
                .into_iter()
                .filter_map(|p| {
                    let name = p.file_name()?.to_string_lossy().into_owned();
                    map.get(&name).map(|t| (p, *t))
                })
                .collect()
        }
    };
    if stamped.is_empty() {
        return Err("no frame of the directory is in the timestamps file".into());
    }
    let mut sorted = stamped;
    sorted.sort_by(|a, b| a.1.total_cmp(&b.1));
    if let Some(w) = sorted.windows(2).find(|w| w[1].1 <= w[0].1) {
        return Err(format!(
            "{} and {} have the same time {} s",
            w[0].0.display(),
            w[1].0.display(),
            w[0].1
        ));
    }
    Ok(sorted)
}

/// Measure `frames` at the rungs `rungs` (1-based, of the scenario's ladder); `tick` after each.
pub fn measure_sequence(
    scenario: &Scenario,
    frames: &[(PathBuf, f64)],
    rungs: &[usize],
    tick: &dyn Fn(),
) -> Result<Record, ExperimentError> {
    let base = scenario.measurer()?;
    let measurers: Vec<Measurer> = rungs
        .iter()
        .map(|&r| Measurer {
            station_m: scenario.rung_span_m(r - 1),
            ..base.clone()
        })
        .collect();
    let model = &base.camera.model;
    let scene = scenario.scene(base.max_dn, true);
    let mut priors: Vec<Option<Prior>> = vec![None; rungs.len()];
    let mut values = vec![Vec::new(); rungs.len()];
    let mut sigmas = vec![Vec::new(); rungs.len()];
    for (path, _) in frames {
        let raw =
            read_camera_frame(path, model.width_px, model.height_px, base.max_dn).map_err(|e| {
                ExperimentError::Write {
                    path: path.clone(),
                    message: e.to_string(),
                }
            })?;
        let frame = to_mono(
            &raw,
            &scene.color_filter,
            scene.sensor.dark_offset_dn,
            base.max_dn,
            MosaicMethod::Balance,
        )
        .map_err(|e| ExperimentError::Write {
            path: path.clone(),
            message: e.to_string(),
        })?;
        for (k, m) in measurers.iter().enumerate() {
            match m.measure(&frame, priors[k]) {
                Ok(est) => {
                    priors[k] = Some(est.as_prior());
                    values[k].push(est.differential_twist_rad);
                    sigmas[k].push(est.sigma_rad);
                }
                Err(_) => {
                    values[k].push(f64::NAN);
                    sigmas[k].push(f64::NAN);
                }
            }
        }
        tick();
    }
    Ok(Record {
        t_s: frames.iter().map(|f| f.1).collect(),
        channels: rungs
            .iter()
            .zip(values.into_iter().zip(sigmas))
            .map(|(r, (values, sigma))| Channel {
                name: format!("rung_{r}_rad"),
                values,
                sigma: Some(sigma),
            })
            .collect(),
    })
}
