//! A record made from frames: the free decay rendered as the camera would see it at each sample
//! (the scenario's `[camera]`, `[render]` and its sensor noise), each frame measured at every
//! station by the loop's image sensor (each station's window, the whole frame when a window will
//! not do), the twist and the pipeline's own sigma kept. No frame is written.

use std::path::Path;
use std::sync::{Arc, Mutex};

use crate::identify::series::{Channel, Record};
use crate::render::truth::{write_encoded_image, Encoded};
use crate::render::Frame;
use crate::scenario::Scenario;
use crate::sensing::image::FrameHook;
use crate::sensing::{BladeSnapshot, Sensor};

use crate::experiment::ExperimentError;

use super::decay::{channel_names, rung_indices, visit_free_decay, DecayOptions};

/// Where each frame goes besides the measurement, when anywhere: rendered whole, then written to
/// `dir` (`frame_NNNNNN.png`, 16-bit, with `timestamps.csv` (`frame,t_s`) and `truth.csv` (the
/// true twist at each span, rad), for `measure-sequence`) and handed to `sink` (its time and the
/// frame; an error it returns stops the record).
#[derive(Default)]
pub struct FrameOutput<'a> {
    /// A directory for the frames as PNGs.
    pub dir: Option<&'a Path>,
    /// A consumer of each frame (a video writer).
    #[allow(clippy::type_complexity)]
    pub sink: Option<Box<dyn FnMut(f64, &Frame) -> Result<(), String> + Send + 'a>>,
}

/// The record of `opts`' free decay measured from rendered frames (module doc): `opts.loss` is the
/// share of frames lost, `seed` the first frame's noise; `tick` is called after each frame. With
/// `output` every frame is also rendered whole and handed on ([`FrameOutput`]).
pub fn frames_record(
    scenario: &Scenario,
    opts: &DecayOptions,
    seed: u64,
    output: FrameOutput<'_>,
    tick: &dyn Fn(),
) -> Result<Record, ExperimentError> {
    let FrameOutput {
        dir: write_dir,
        sink,
    } = output;
    let rungs = rung_indices(scenario, &opts.spans_m);
    let ladder = scenario.ladder();
    let mut s = scenario.clone();
    s.sensing.station_rung = rungs[0] + 1;
    s.sensing.camera_rate_hz = opts.rate_hz;
    let extra: Vec<f64> = rungs[1..].iter().map(|&r| ladder.rung_span_m[r]).collect();
    let mut sensor: crate::sensing::image::ImageSensor<'_> =
        s.image_sensor(seed, opts.loss)?.with_extra_stations(&extra);
    let written: Arc<Mutex<(Vec<String>, Option<String>)>> = Arc::default();
    if write_dir.is_some() || sink.is_some() {
        let (dir, written) = (write_dir.map(Path::to_path_buf), Arc::clone(&written));
        let mut sink = sink;
        let hook: FrameHook<'_> = Box::new(move |record, frame, _| {
            let mut w = written.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(dir) = &dir {
                let name = format!("frame_{:06}.png", record.index);
                match write_encoded_image(frame, &dir.join(&name), &Encoded::Png) {
                    Ok(()) => w.0.push(format!("{name},{}", record.t_s)),
                    Err(e) => w.1 = w.1.take().or(Some(e.to_string())),
                }
            }
            if let Some(sink) = sink.as_mut() {
                if let Err(e) = sink(record.t_s, frame) {
                    w.1 = w.1.take().or(Some(e));
                }
            }
        });
        sensor = sensor.with_hook_every(hook, 1);
    }
    let mut truth_rows = Vec::new();
    let extra_indices: Vec<usize> = rungs[1..].to_vec();
    let names = channel_names(scenario, &opts.spans_m);
    let mut t_s = Vec::new();
    let mut values = vec![Vec::new(); rungs.len()];
    let mut sigmas = vec![Vec::new(); rungs.len()];
    visit_free_decay(scenario, opts, |t, angles, rates| {
        let snapshot = BladeSnapshot {
            rung_angle_rad: angles,
            rung_rate_rad_s: rates,
            rung_span_m: &ladder.rung_span_m,
            station_index: rungs[0],
            extra_station_indices: &extra_indices,
        };
        let m = sensor.measure(t, &snapshot);
        if write_dir.is_some() {
            let row: Vec<String> = rungs.iter().map(|&r| format!("{:e}", angles[r])).collect();
            truth_rows.push(format!("{t},{}", row.join(",")));
        }
        t_s.push(t);
        let first = (m.differential_twist_rad, m.sigma_rad);
        let rest = m.extra.iter().map(|e| (e.twist_rad, e.sigma_rad));
        for (k, (twist, sigma)) in std::iter::once(first).chain(rest).enumerate() {
            values[k].push(twist.unwrap_or(f64::NAN));
            sigmas[k].push(sigma.unwrap_or(f64::NAN));
        }
        tick();
    });
    drop(sensor);
    if let Some(e) = &written.lock().unwrap_or_else(|e| e.into_inner()).1 {
        return Err(ExperimentError::Write {
            path: write_dir.map_or_else(|| "the frame sink".into(), Path::to_path_buf),
            message: e.clone(),
        });
    }
    if let Some(dir) = write_dir {
        let w = written.lock().unwrap_or_else(|e| e.into_inner());
        let fail = |message: String| ExperimentError::Write {
            path: dir.to_path_buf(),
            message,
        };
        let stamps = format!("frame,t_s\n{}\n", w.0.join("\n"));
        std::fs::write(dir.join("timestamps.csv"), stamps).map_err(|e| fail(e.to_string()))?;
        let header = std::iter::once("t_s".to_string()).chain(names.iter().cloned());
        let truth = format!(
            "{}\n{}\n",
            header.collect::<Vec<_>>().join(","),
            truth_rows.join("\n")
        );
        std::fs::write(dir.join("truth.csv"), truth).map_err(|e| fail(e.to_string()))?;
    }
    Ok(Record {
        t_s,
        channels: names
            .into_iter()
            .zip(values.into_iter().zip(sigmas))
            .map(|(name, (values, sigma))| Channel {
                name,
                values,
                sigma: Some(sigma),
            })
            .collect(),
    })
}
