//! A closed-loop simulation recorded as it runs.

use std::sync::Mutex;

use super::{Recorder, VizError};
use crate::camera::MountedCamera;
use crate::geometry::{BladeGeometry, DeformedBlade};
use crate::measure::MeasureResult;
use crate::render::Frame;
use crate::sensing::image::{FrameHook, FrameRecord};
use crate::sim::Record;

/// A closed-loop simulation being recorded: the blueprint and camera up front, every
/// `frame_every`-th camera frame (with its edges and the 3D blade) while it runs, the time series
/// at the end.
pub struct SimRecording<'r> {
    recorder: &'r Recorder,
    camera: MountedCamera,
    geometry: BladeGeometry,
    rung_span_m: Vec<f64>,
    station_m: f64,
    frame_every: u64,
    error: Mutex<Option<VizError>>,
}

impl<'r> SimRecording<'r> {
    /// Send the blueprint and the camera; frames will show `camera`'s view of blades of
    /// `geometry` built from the dynamics rungs at `rung_span_m`.
    pub fn start(
        recorder: &'r Recorder,
        camera: MountedCamera,
        geometry: BladeGeometry,
        rung_span_m: Vec<f64>,
        station_m: f64,
        frame_every: u64,
    ) -> Result<Self, VizError> {
        recorder.send_blueprint()?;
        recorder.log_camera(&camera)?;
        Ok(Self {
            recorder,
            camera,
            geometry,
            rung_span_m,
            station_m,
            frame_every: frame_every.max(1),
            error: Mutex::new(None),
        })
    }

    /// The image sensor's hook: logs every `frame_every`-th frame; the first logging error is kept
    /// for [`SimRecording::finish`] and stops further logging.
    pub fn frame_hook(&self) -> FrameHook<'_> {
        Box::new(
            move |record: &FrameRecord, frame: &Frame, _: &MeasureResult| {
                if !record.index.is_multiple_of(self.frame_every) {
                    return;
                }
                let Ok(mut error) = self.error.lock() else {
                    return;
                };
                if error.is_some() {
                    return;
                }
                let rec = self.recorder;
                let result = rec
                    .log_frame(record.t_s, frame, self.camera.model.max_dn())
                    .and_then(|_| {
                        rec.log_edge_points(
                            record.t_s,
                            &record.edge_points_px,
                            Some(&record.true_edges),
                        )
                    })
                    .and_then(|_| {
                        match DeformedBlade::from_rung_angles(
                            &self.geometry,
                            &self.rung_span_m,
                            &record.rung_angle_rad,
                        ) {
                            Ok(b) => rec.log_blade(record.t_s, &self.camera, &b, self.station_m),
                            Err(_) => Ok(()),
                        }
                    });
                if let Err(e) = result {
                    *error = Some(e);
                }
            },
        )
    }

    /// Log the maneuver's time series and the image sensor's estimates, and report the first
    /// error a frame hook met.
    pub fn finish(self, maneuver: &Record, frames: &[FrameRecord]) -> Result<(), VizError> {
        if let Some(e) = self.error.into_inner().ok().flatten() {
            return Err(e);
        }
        self.recorder.log_time_series(maneuver, 1.0)?;
        self.recorder.log_measurements(frames)
    }
}
