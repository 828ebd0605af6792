//! The rerun adapter: the only module that touches the `rerun` crate.
//!
//! A [`Recorder`] wraps a `rerun::RecordingStream` writing to an `.rrd` file or to memory, and logs
//! heliotwist's own types; a [`SimRecording`] records a closed-loop run. [`read_rrd`] decodes a recording with rerun's own decoder, so tests and
//! users can check what a file holds without a viewer.

mod decode;
mod sim_recording;

use std::path::{Path, PathBuf};

use crate::blade::Mode;
use crate::camera::{EdgePixels, MountedCamera, Pixel};
use crate::geometry::DeformedBlade;
use crate::measure::MeasureResult;
use crate::render::Frame;
use crate::sensing::image::FrameRecord;
use crate::sim::Record;
pub use decode::{read_rrd, summarize_rrd_bytes, RrdSummary};
pub use sim_recording::SimRecording;

/// Timeline of simulated time (s).
pub const SIM_TIME: &str = "sim_time";

/// Application id of every heliotwist recording.
pub const APP_ID: &str = "heliotwist";

/// Why a recording could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum VizError {
    /// The recording stream could not be created (file not writable, viewer not found, ...).
    #[error("cannot open rerun recording {target}: {message}")]
    Open {
        /// File path or sink name.
        target: String,
        /// rerun's message.
        message: String,
    },
    /// Logging or flushing failed.
    #[error("rerun logging failed: {0}")]
    Log(String),
    /// An `.rrd` file could not be read or decoded.
    #[error("cannot read rerun recording {path}: {message}")]
    Read {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl VizError {
    /// A recording that cannot be written or read is the run's.
    pub fn kind(&self) -> crate::validate::ErrorKind {
        crate::validate::ErrorKind::Run
    }
}

/// A rerun recording in progress.
pub struct Recorder {
    rec: rerun::RecordingStream,
}

/// The in-memory messages of a recording made with [`Recorder::in_memory`].
pub struct MemoryRecording {
    storage: rerun::sink::MemorySinkStorage,
}

impl MemoryRecording {
    /// Flush and encode everything logged so far as the bytes of an `.rrd` file.
    pub fn rrd_bytes(&self) -> Result<Vec<u8>, VizError> {
        self.storage
            .drain_as_bytes()
            .map_err(|e| VizError::Log(e.to_string()))
    }
}

impl Recorder {
    /// Record to an `.rrd` file (created or truncated).
    pub fn to_file(path: &Path) -> Result<Self, VizError> {
        let rec = rerun::RecordingStreamBuilder::new(APP_ID)
            .save(path)
            .map_err(|e| VizError::Open {
                target: path.display().to_string(),
                message: e.to_string(),
            })?;
        Ok(Self { rec })
    }

    /// Record to memory; the second value reads the messages back.
    pub fn in_memory() -> Result<(Self, MemoryRecording), VizError> {
        let (rec, storage) = rerun::RecordingStreamBuilder::new(APP_ID)
            .memory()
            .map_err(|e| VizError::Open {
                target: "memory".to_string(),
                message: e.to_string(),
            })?;
        Ok((Self { rec }, MemoryRecording { storage }))
    }

    /// Log mode shapes as 2D line strips under `modes/{family}/mode_{k}`: span position (m) on x,
    /// normalised twist on y (scaled by `y_scale_m` so the shapes read at the span's scale).
    pub fn log_mode_shapes(
        &self,
        family: &str,
        rung_span_m: &[f64],
        modes: &[Mode],
        y_scale_m: f64,
    ) -> Result<(), VizError> {
        let offset = rung_span_m.len() - modes.first().map_or(0, |m| m.shape.len());
        for mode in modes {
            let strip: Vec<[f32; 2]> = rung_span_m[offset..]
                .iter()
                .zip(&mode.shape)
                .map(|(x, s)| [*x as f32, (-s * y_scale_m) as f32])
                .collect();
            self.rec
                .log(
                    format!("modes/{family}/mode_{}", mode.mode),
                    &rerun::LineStrips2D::new([strip]).with_labels([match mode.freq_per_rev {
                        Some(per_rev) => format!(
                            "mode {}: {per_rev:.4}/rev, zeta {:.3e}",
                            mode.mode, mode.damping_ratio
                        ),
                        None => format!(
                            "mode {}: {:.4} Hz, zeta {:.3e}",
                            mode.mode, mode.freq_hz, mode.damping_ratio
                        ),
                    }]),
                )
                .map_err(|e| VizError::Log(e.to_string()))?;
        }
        Ok(())
    }

    /// Record to a viewer spawned from the `rerun` binary on the PATH (`pip install rerun-sdk==0.36.3`).
    pub fn spawn() -> Result<Self, VizError> {
        let rec = rerun::RecordingStreamBuilder::new(APP_ID)
            .spawn()
            .map_err(|e| VizError::Open {
                target: "viewer (is `rerun` installed? pip install rerun-sdk==0.36.3)".to_string(),
                message: e.to_string(),
            })?;
        Ok(Self { rec })
    }

    fn log<A: rerun::AsComponents + ?Sized>(&self, path: &str, a: &A) -> Result<(), VizError> {
        self.rec
            .log(path, a)
            .map_err(|e| VizError::Log(e.to_string()))
    }

    fn log_static<A: rerun::AsComponents + ?Sized>(
        &self,
        path: &str,
        a: &A,
    ) -> Result<(), VizError> {
        self.rec
            .log_static(path, a)
            .map_err(|e| VizError::Log(e.to_string()))
    }

    /// The layout: the 3D blade and camera, the camera's image with edge points, and the time series.
    pub fn send_blueprint(&self) -> Result<(), VizError> {
        use rerun::blueprint::{
            Blueprint, Horizontal, Spatial2DView, Spatial3DView, TimeSeriesView, Vertical,
        };
        let bp = Blueprint::new(Vertical::new([
            Horizontal::new([
                Spatial3DView::new("blade and camera")
                    .with_origin("/world")
                    .into(),
                Spatial2DView::new("camera image")
                    .with_origin("/world/camera/image")
                    .into(),
            ])
            .into(),
            Horizontal::new([
                TimeSeriesView::new("twist")
                    .with_origin("/timeseries/twist")
                    .into(),
                TimeSeriesView::new("differential twist: measured vs true")
                    .with_origin("/timeseries/differential")
                    .into(),
            ])
            .into(),
        ]));
        bp.send(&self.rec, rerun::blueprint::BlueprintActivation::default())
            .map_err(|e| VizError::Log(e.to_string()))
    }

    /// The camera at the root: its pose in the blade frame and its pinhole (OpenCV axes), static.
    pub fn log_camera(&self, camera: &MountedCamera) -> Result<(), VizError> {
        let r = camera.mount.camera_from_blade_rotation().inverse();
        let m = r.matrix();
        let cols = [
            [m[(0, 0)] as f32, m[(1, 0)] as f32, m[(2, 0)] as f32],
            [m[(0, 1)] as f32, m[(1, 1)] as f32, m[(2, 1)] as f32],
            [m[(0, 2)] as f32, m[(1, 2)] as f32, m[(2, 2)] as f32],
        ];
        let c = camera.mount.camera_in_blade();
        self.log_static(
            "world/camera",
            &rerun::Transform3D::from_translation_mat3x3(
                [c.x as f32, c.y as f32, c.z as f32],
                rerun::datatypes::Mat3x3::from(cols),
            ),
        )?;
        let k = &camera.model;
        self.log_static(
            "world/camera/image",
            &rerun::Pinhole::from_focal_length_and_resolution(
                [k.fx as f32, k.fy as f32],
                [k.width_px as f32, k.height_px as f32],
            )
            .with_principal_point([k.cx as f32 + 0.5, k.cy as f32 + 0.5])
            .with_camera_xyz(rerun::components::ViewCoordinates::RDF)
            .with_image_plane_distance(5.0),
        )
    }

    /// The blade at one instant: its surface coloured by differential twist (blue -20 deg, white 0,
    /// red +20 deg), the rungs, the sensing rung, and rays from the camera to the station's edges.
    pub fn log_blade(
        &self,
        t_s: f64,
        camera: &MountedCamera,
        blade: &DeformedBlade,
        station_m: f64,
    ) -> Result<(), VizError> {
        self.rec.set_duration_secs(SIM_TIME, t_s);
        let half = blade.chord_m / 2.0;
        let span = blade.coning.span_m;
        let n = 100;
        let mut positions = Vec::with_capacity(2 * (n + 1));
        let mut colours = Vec::with_capacity(2 * (n + 1));
        for i in 0..=n {
            let r = span * i as f64 / n as f64;
            let twist = blade.twist_at(r).to_degrees();
            let colour = twist_colour(twist);
            for s in [half, -half] {
                let p = blade.point_in_blade(r, s);
                positions.push([p.x as f32, p.y as f32, p.z as f32]);
                colours.push(colour);
            }
        }
        let triangles: Vec<[u32; 3]> = (0..n as u32)
            .flat_map(|i| {
                [
                    [2 * i, 2 * i + 1, 2 * i + 2],
                    [2 * i + 1, 2 * i + 3, 2 * i + 2],
                ]
            })
            .collect();
        self.log(
            "world/blade/surface",
            &rerun::Mesh3D::new(positions)
                .with_triangle_indices(triangles)
                .with_vertex_colors(colours),
        )?;
        let rungs: Vec<Vec<[f32; 3]>> = blade
            .rung_span_m
            .iter()
            .map(|&r| {
                let e = blade.edges_at(r);
                let (a, b) = (e.leading, e.trailing);
                vec![
                    [a.x as f32, a.y as f32, a.z as f32],
                    [b.x as f32, b.y as f32, b.z as f32],
                ]
            })
            .collect();
        self.log(
            "world/blade/rungs",
            &rerun::LineStrips3D::new(rungs).with_colors([rerun::Color::from_rgb(160, 160, 160)]),
        )?;
        let station = blade.edges_at(station_m);
        let (le, te) = (station.leading, station.trailing);
        let p = |q: nalgebra::Point3<f64>| [q.x as f32, q.y as f32, q.z as f32];
        self.log(
            "world/blade/station",
            &rerun::LineStrips3D::new([[p(le), p(te)]])
                .with_colors([rerun::Color::from_rgb(255, 40, 40)])
                .with_radii([0.02])
                .with_labels(["sensing station"]),
        )?;
        let c = p(camera.mount.camera_in_blade());
        self.log(
            "world/rays",
            &rerun::LineStrips3D::new([[c, p(le)], [c, p(te)]])
                .with_colors([rerun::Color::from_rgb(255, 200, 0)]),
        )
    }

    /// A camera frame at time `t_s`, as an 8-bit PNG scaled from the sensor's `max_dn` to 255 (the
    /// viewer would show 10-bit values in a 16-bit image as nearly black). The measured frame itself
    /// is the 16-bit one; this is its display copy.
    pub fn log_frame(&self, t_s: f64, frame: &Frame, max_dn: u16) -> Result<(), VizError> {
        self.rec.set_duration_secs(SIM_TIME, t_s);
        let mut png = Vec::new();
        crate::render::preview(frame, max_dn)
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .map_err(|e| VizError::Log(e.to_string()))?;
        self.log(
            "world/camera/image/frame",
            &rerun::EncodedImage::from_file_contents(png),
        )
    }

    /// A measurement's edge points, and the true station edges when known, at time `t_s`.
    pub fn log_estimate(
        &self,
        t_s: f64,
        result: &MeasureResult,
        truth: Option<&EdgePixels>,
    ) -> Result<(), VizError> {
        let points: Vec<Pixel> = match result {
            Ok(m) => m.edge_points_px().copied().collect(),
            Err(_) => Vec::new(),
        };
        self.log_edge_points(t_s, &points, truth)
    }

    /// Detected edge points (px) and the true station edges, at time `t_s`.
    pub fn log_edge_points(
        &self,
        t_s: f64,
        points: &[Pixel],
        truth: Option<&EdgePixels>,
    ) -> Result<(), VizError> {
        self.rec.set_duration_secs(SIM_TIME, t_s);
        // rerun's pixel frame puts pixel centres at +0.5.
        let viewer = |p: &Pixel| [p.x as f32 + 0.5, p.y as f32 + 0.5];
        let detected: Vec<[f32; 2]> = points.iter().map(viewer).collect();
        self.log(
            "world/camera/image/detected_edges",
            &rerun::Points2D::new(detected)
                .with_colors([rerun::Color::from_rgb(0, 220, 255)])
                .with_radii([0.6]),
        )?;
        if let Some([a, b]) = truth.and_then(EdgePixels::both) {
            self.log(
                "world/camera/image/true_edges",
                &rerun::Points2D::new([viewer(&a), viewer(&b)])
                    .with_colors([rerun::Color::from_rgb(255, 40, 40)])
                    .with_radii([3.0]),
            )?;
        }
        Ok(())
    }

    /// The time series of a run, every `every_s` seconds: theta_ref, theta_1, theta_station,
    /// theta_tip (deg) and the true and fed-back differential twist (deg).
    pub fn log_time_series(&self, record: &Record, every_s: f64) -> Result<(), VizError> {
        let dt = if record.t_s.len() > 1 {
            record.t_s[1] - record.t_s[0]
        } else {
            1.0
        };
        let every = ((every_s / dt).round() as usize).max(1);
        let deg = 180.0 / std::f64::consts::PI;
        for i in (0..record.t_s.len()).step_by(every) {
            self.rec.set_duration_secs(SIM_TIME, record.t_s[i]);
            for (name, v) in [
                ("twist/theta_ref", record.theta_ref_rad[i]),
                ("twist/theta_1", record.theta_1_rad[i]),
                ("twist/theta_station", record.theta_station_rad[i]),
                ("twist/theta_tip", record.theta_tip_rad[i]),
                ("differential/true", record.differential_twist_true_rad[i]),
                (
                    "differential/fed_back",
                    record.differential_twist_measured_rad[i],
                ),
            ] {
                self.log(
                    &format!("timeseries/{name}"),
                    &rerun::Scalars::new([v * deg]),
                )?;
            }
        }
        Ok(())
    }

    /// The image sensor's estimates (deg) at each valid frame, beside the truth.
    pub fn log_measurements(&self, frames: &[FrameRecord]) -> Result<(), VizError> {
        let deg = 180.0 / std::f64::consts::PI;
        for f in frames {
            if let Some(e) = f.measured_differential_twist_rad {
                self.rec.set_duration_secs(SIM_TIME, f.t_s);
                self.log(
                    "timeseries/differential/measured",
                    &rerun::Scalars::new([e * deg]),
                )?;
            }
        }
        Ok(())
    }

    /// Flush everything to the sink and close the recording.
    pub fn finish(self) -> Result<(), VizError> {
        self.rec
            .flush_blocking()
            .map_err(|e| VizError::Log(e.to_string()))
    }
}

/// Blue (-20 deg) through white (0) to red (+20 deg).
fn twist_colour(twist_deg: f64) -> rerun::Color {
    let t = (twist_deg / 20.0).clamp(-1.0, 1.0);
    let (r, g, b) = if t >= 0.0 {
        (1.0, 1.0 - t, 1.0 - t)
    } else {
        (1.0 + t, 1.0 + t, 1.0)
    };
    rerun::Color::from_rgb((255.0 * r) as u8, (255.0 * g) as u8, (255.0 * b) as u8)
}
