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
use crate::measure::video::read_video_frames;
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

/// Each station's measurer, its last valid estimate and what it has measured so far.
struct Stations {
    rungs: Vec<usize>,
    measurers: Vec<Measurer>,
    priors: Vec<Option<Prior>>,
    t_s: Vec<f64>,
    values: Vec<Vec<f64>>,
    sigmas: Vec<Vec<f64>>,
}

impl Stations {
    fn new(scenario: &Scenario, rungs: &[usize]) -> Result<Self, ExperimentError> {
        let base = scenario.measurer()?;
        Ok(Self {
            rungs: rungs.to_vec(),
            measurers: rungs
                .iter()
                .map(|&r| Measurer {
                    station_m: scenario.rung_span_m(r - 1),
                    ..base.clone()
                })
                .collect(),
            priors: vec![None; rungs.len()],
            t_s: Vec::new(),
            values: vec![Vec::new(); rungs.len()],
            sigmas: vec![Vec::new(); rungs.len()],
        })
    }

    /// Measure one (monochrome) frame at every station.
    fn push(&mut self, t: f64, frame: &crate::render::Frame) {
        self.t_s.push(t);
        for (k, m) in self.measurers.iter().enumerate() {
            let (v, s) = match m.measure(frame, self.priors[k]) {
                Ok(est) => {
                    self.priors[k] = Some(est.as_prior());
                    (est.differential_twist_rad, est.sigma_rad)
                }
                Err(_) => (f64::NAN, f64::NAN),
            };
            self.values[k].push(v);
            self.sigmas[k].push(s);
        }
    }

    fn record(self) -> Record {
        Record {
            t_s: self.t_s,
            channels: self
                .rungs
                .iter()
                .zip(self.values.into_iter().zip(self.sigmas))
                .map(|(r, (values, sigma))| Channel {
                    name: format!("rung_{r}_rad"),
                    values,
                    sigma: Some(sigma),
                })
                .collect(),
        }
    }
}

/// Measure `frames` at the rungs `rungs` (1-based, of the scenario's ladder); `tick` after each.
pub fn measure_sequence(
    scenario: &Scenario,
    frames: &[(PathBuf, f64)],
    rungs: &[usize],
    tick: &dyn Fn(),
) -> Result<Record, ExperimentError> {
    let mut stations = Stations::new(scenario, rungs)?;
    let base = &stations.measurers[0];
    let (model, max_dn) = (base.camera.model.clone(), base.max_dn);
    let scene = scenario.scene(max_dn, true);
    let fail = |path: &Path, message: String| ExperimentError::Read {
        path: path.to_path_buf(),
        message,
    };
    for (path, t) in frames {
        let raw = read_camera_frame(path, model.width_px, model.height_px, max_dn)
            .map_err(|e| fail(path, e.to_string()))?;
        let frame = to_mono(
            &raw,
            &scene.color_filter,
            scene.sensor.dark_offset_dn,
            max_dn,
            MosaicMethod::Balance,
        )
        .map_err(|e| fail(path, e.to_string()))?;
        stations.push(*t, &frame);
        tick();
    }
    Ok(stations.record())
}

/// Measure every frame of the video at `path` (its own timestamps) at the rungs `rungs`; `tick`
/// after each. A frame of another size than the camera's is an error naming both.
pub fn measure_video(
    scenario: &Scenario,
    path: &Path,
    rungs: &[usize],
    tick: &dyn Fn(),
) -> Result<Record, ExperimentError> {
    let mut stations = Stations::new(scenario, rungs)?;
    let base = &stations.measurers[0];
    let (w, h, max_dn) = (
        base.camera.model.width_px,
        base.camera.model.height_px,
        base.max_dn,
    );
    let mut wrong = None;
    read_video_frames(path, max_dn, |t, frame| {
        if frame.dimensions() != (w, h) {
            wrong = Some(frame.dimensions());
            return false;
        }
        stations.push(t, &frame);
        tick();
        true
    })
    .map_err(|e| ExperimentError::Read {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    if let Some((fw, fh)) = wrong {
        return Err(ExperimentError::Read {
            path: path.to_path_buf(),
            message: format!("its frames are {fw} x {fh} px, the camera's {w} x {h}"),
        });
    }
    Ok(stations.record())
}
