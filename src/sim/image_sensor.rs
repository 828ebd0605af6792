//! The image-based sensor of the outer loop: at each camera sample, render the blade's current
//! state as the NanoCam sees it (sensor noise, a per-frame seed), measure the frame with the OpenCV
//! pipeline, and return the estimate. It plugs into the same [`DifferentialTwistSensor`] interface
//! as the ideal and quantised sensors, so the loop is exactly the same; only the sensor differs.

use std::time::Instant;

use serde::Serialize;

use crate::camera::MountedCamera;
use crate::control::{BladeSnapshot, DifferentialTwistSensor, Measurement};
use crate::geometry::{Coning, DeformedBlade};
use crate::measure::{Measurer, Prior, TwistEstimate};
use crate::render::noise::Rng;
use crate::render::{Frame, Renderer, Scene};
use crate::scenario::{Scenario, ScenarioError};

/// One camera sample, for statistics and visualisation.
#[derive(Debug, Clone, Serialize)]
pub struct FrameRecord {
    /// Time (s).
    pub t_s: f64,
    /// Frame index (its seed is the base seed plus this).
    pub index: u64,
    /// Dropped by the injected frame loss.
    pub dropped: bool,
    /// True differential twist (rad).
    pub true_rad: f64,
    /// Estimate (rad), if valid.
    pub estimate_rad: Option<f64>,
    /// Detected edge points (px), leading then trailing.
    #[serde(skip)]
    pub edge_points_px: Vec<[f64; 2]>,
    /// True station edge pixels (leading, trailing), when in the frame.
    #[serde(skip)]
    pub true_edges_px: Option<[[f64; 2]; 2]>,
    /// Absolute rung angles at the sample (rad), for the 3D view.
    #[serde(skip)]
    pub rung_angle_rad: Vec<f64>,
}

/// Per-stage wall time, summed over the frames (s).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StageTimes {
    /// Rendering.
    pub render_s: f64,
    /// Measuring.
    pub measure_s: f64,
}

/// Called with every rendered frame (for example to log some of them to rerun).
pub type FrameHook<'a> = Box<dyn FnMut(&FrameRecord, &Frame, &TwistEstimate) + Send + 'a>;

/// Render-and-measure sensor.
pub struct ImageSensor<'a> {
    camera: MountedCamera,
    scene: Scene,
    coning: Coning,
    chord_m: f64,
    geometry_elements: usize,
    station_m: f64,
    measurer: Measurer,
    renderer: Renderer,
    frame: Frame,
    prior: Option<Prior>,
    seed: u64,
    drop_probability: f64,
    drop_rng: Rng,
    index: u64,
    /// Every camera sample so far.
    pub records: Vec<FrameRecord>,
    /// Time spent per stage.
    pub times: StageTimes,
    hook: Option<FrameHook<'a>>,
}

impl<'a> ImageSensor<'a> {
    /// The sensor for a scenario; frame k uses seed `seed + k`, and a frame is lost with
    /// probability `drop_probability` (drawn from its own seeded stream).
    pub fn new(
        scenario: &Scenario,
        seed: u64,
        drop_probability: f64,
    ) -> Result<Self, ScenarioError> {
        let camera = scenario.mounted_camera()?;
        let scene = scenario.scene(camera.model.bit_depth, true);
        let frame = Frame::new(camera.model.width_px, camera.model.height_px);
        Ok(Self {
            measurer: Measurer::from_scenario(scenario)?,
            scene,
            coning: scenario.coning(),
            chord_m: scenario.blade.chord_m,
            geometry_elements: scenario.geometry.elements,
            station_m: scenario.station_m(),
            renderer: Renderer::new(),
            frame,
            camera,
            prior: None,
            seed,
            drop_probability: drop_probability.clamp(0.0, 1.0),
            drop_rng: Rng::new(seed ^ 0x5DEE_CE66_D1CE_4E5B),
            index: 0,
            records: Vec::new(),
            times: StageTimes::default(),
            hook: None,
        })
    }

    /// Call `hook` with every rendered frame.
    pub fn with_hook(mut self, hook: FrameHook<'a>) -> Self {
        self.hook = Some(hook);
        self
    }

    /// The camera on its mount.
    pub fn camera(&self) -> &MountedCamera {
        &self.camera
    }
}

impl DifferentialTwistSensor for ImageSensor<'_> {
    fn name(&self) -> &str {
        "image"
    }

    fn measure(&mut self, t_s: f64, blade: &BladeSnapshot<'_>) -> Measurement {
        let index = self.index;
        self.index += 1;
        let dropped = self.drop_rng.uniform() < self.drop_probability;
        let true_rad = blade.true_differential_twist_rad();
        let mut record = FrameRecord {
            t_s,
            index,
            dropped,
            true_rad,
            estimate_rad: None,
            edge_points_px: Vec::new(),
            true_edges_px: None,
            rung_angle_rad: blade.rung_angle_rad.to_vec(),
        };
        if dropped {
            self.records.push(record);
            return Measurement {
                differential_twist_rad: None,
            };
        }
        let shape = DeformedBlade::from_rung_angles(
            self.geometry_elements,
            self.chord_m,
            self.coning,
            blade.rung_span_m,
            blade.rung_angle_rad,
        );
        let Ok(shape) = shape else {
            self.records.push(record);
            return Measurement {
                differential_twist_rad: None,
            };
        };
        let t0 = Instant::now();
        self.renderer.render_into(
            &self.camera,
            &shape,
            &self.scene,
            self.station_m,
            self.seed + index,
            &mut self.frame,
        );
        let t1 = Instant::now();
        let est = self.measurer.measure(&self.frame, self.prior);
        let t2 = Instant::now();
        self.times.render_s += (t1 - t0).as_secs_f64();
        self.times.measure_s += (t2 - t1).as_secs_f64();
        if let Some(p) = est.as_prior() {
            self.prior = Some(p);
        }
        record.estimate_rad = est.differential_twist_rad;
        record.edge_points_px = est
            .leading_edge_points_px
            .iter()
            .chain(&est.trailing_edge_points_px)
            .copied()
            .collect();
        let (le, te) = shape.edges_at(self.station_m);
        if let (Ok(a), Ok(b)) = (
            self.camera.pixel_from_blade(&le),
            self.camera.pixel_from_blade(&te),
        ) {
            record.true_edges_px = Some([[a.x, a.y], [b.x, b.y]]);
        }
        if let Some(hook) = self.hook.as_mut() {
            hook(&record, &self.frame, &est);
        }
        self.records.push(record);
        Measurement {
            differential_twist_rad: est.differential_twist_rad,
        }
    }
}

/// Statistics of an image-sensing run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ImageStats {
    /// Camera samples (frames requested).
    pub frames: usize,
    /// Frames that gave no valid measurement (dropped or invalid).
    pub invalid_frames: usize,
    /// Of those, dropped by the injected frame loss.
    pub dropped_frames: usize,
    /// RMS of estimate - truth over the valid frames (deg).
    pub measurement_rms_error_deg: f64,
    /// Mean render time per rendered frame (ms).
    pub render_ms_per_frame: f64,
    /// Mean measurement time per rendered frame (ms).
    pub measure_ms_per_frame: f64,
}

impl ImageSensor<'_> {
    /// Summarise the records so far.
    pub fn stats(&self) -> ImageStats {
        let rendered = self.records.iter().filter(|r| !r.dropped).count().max(1) as f64;
        let errors: Vec<f64> = self
            .records
            .iter()
            .filter_map(|r| r.estimate_rad.map(|e| (e - r.true_rad).to_degrees()))
            .collect();
        ImageStats {
            frames: self.records.len(),
            invalid_frames: self
                .records
                .iter()
                .filter(|r| r.estimate_rad.is_none())
                .count(),
            dropped_frames: self.records.iter().filter(|r| r.dropped).count(),
            measurement_rms_error_deg: (errors.iter().map(|e| e * e).sum::<f64>()
                / errors.len().max(1) as f64)
                .sqrt(),
            render_ms_per_frame: 1e3 * self.times.render_s / rendered,
            measure_ms_per_frame: 1e3 * self.times.measure_s / rendered,
        }
    }
}
