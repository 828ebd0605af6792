//! The image-based sensor of the outer loop: at each camera sample, render the blade's current
//! state as the NanoCam sees it (sensor noise, a per-frame seed), measure the frame with the OpenCV
//! pipeline, and return the estimate. It plugs into the same [`Sensor`] interface as the ideal and
//! quantised sensors, so the loop is exactly the same; only the sensor differs.

use std::time::Instant;

use serde::Serialize;

use super::{BladeSnapshot, Measurement, Sensor, SensorKind, StationTwist};
use crate::camera::{EdgePixels, MountedCamera, Pixel};
use crate::geometry::{BladeGeometry, DeformedBlade};
use crate::measure::{MeasureResult, Measurer, Prior};
use crate::render::noise::Rng;
use crate::render::{Frame, Renderer, Scene};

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
    pub true_differential_twist_rad: f64,
    /// Measured differential twist (rad), if the frame gave one.
    pub measured_differential_twist_rad: Option<f64>,
    /// Detected edge points (px), leading then trailing.
    #[serde(skip)]
    pub edge_points_px: Vec<Pixel>,
    /// True station edge pixels.
    #[serde(skip)]
    pub true_edges: EdgePixels,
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
    /// Frames rendered and measured in the measurement's window alone.
    pub windowed_frames: usize,
}

/// Called with every rendered frame (for example to log some of them to rerun).
pub type FrameHook<'a> = Box<dyn FnMut(&FrameRecord, &Frame, &MeasureResult) + Send + 'a>;

/// What the image sensor renders and how often.
#[derive(Debug, Clone)]
pub struct ImageSensorConfig {
    /// The blade's shape parameters (geometry elements, chord, coning).
    pub geometry: BladeGeometry,
    /// The scene and sensor noise of the frames.
    pub scene: Scene,
    /// Frame rate (Hz): each frame is rendered and measured.
    pub frame_rate_hz: f64,
    /// Seed of frame 0; frame k uses seed + k.
    pub seed: u64,
    /// Probability that a frame is lost (0 to 1), drawn from its own seeded stream.
    pub drop_probability: f64,
    /// Render every frame whole. Off (the default), a frame with a prior renders only the window
    /// the measurement reads (bit for bit that window of the full frame) and falls back to the
    /// whole frame when the measurement needs more; a frame hook always sees whole frames.
    pub full_frames: bool,
    /// The camera as it really is, which renders the frames (`[plant.camera]`); none: the
    /// measurer's camera.
    pub render_camera: Option<MountedCamera>,
}

/// Render-and-measure sensor. The camera and station are the measurer's.
pub struct ImageSensor<'a> {
    config: ImageSensorConfig,
    measurer: Measurer,
    renderer: Renderer,
    frame: Frame,
    track: PriorTrack,
    drop_rng: Rng,
    index: u64,
    /// Every camera sample so far.
    pub records: Vec<FrameRecord>,
    /// Time spent per stage.
    pub times: StageTimes,
    hook: Option<FrameHook<'a>>,
    /// The hook sees frames whose index is a multiple of this (rendered whole).
    hook_every: u64,
    /// Further stations measured in each frame: each its measurer and its prior.
    extra: Vec<(Measurer, PriorTrack)>,
}

impl<'a> ImageSensor<'a> {
    /// The sensor that renders frames for `measurer`'s camera and measures them with it.
    pub fn new(config: ImageSensorConfig, measurer: Measurer) -> Self {
        let model = &measurer.camera.model;
        let frame = Frame::new(model.width_px, model.height_px);
        let drop_rng = Rng::new(config.seed ^ 0x5DEE_CE66_D1CE_4E5B);
        Self {
            config: ImageSensorConfig {
                drop_probability: config.drop_probability.clamp(0.0, 1.0),
                ..config
            },
            measurer,
            renderer: Renderer::new(),
            frame,
            track: PriorTrack::default(),
            drop_rng,
            index: 0,
            records: Vec::new(),
            times: StageTimes::default(),
            hook: None,
            hook_every: 1,
            extra: Vec::new(),
        }
    }

    /// Measure further stations in each frame too (span positions, m), for a frame law that
    /// reads several: each has its own measurer and prior and reads its own window (rendered
    /// into the same frame; the whole frame when it has no prior or its window will not do).
    pub fn with_extra_stations(mut self, stations_m: &[f64]) -> Self {
        self.extra = stations_m
            .iter()
            .map(|&station_m| {
                (
                    Measurer {
                        station_m,
                        ..self.measurer.clone()
                    },
                    PriorTrack::default(),
                )
            })
            .collect();
        self
    }

    /// The further stations' spans (m).
    pub fn extra_stations_m(&self) -> Vec<f64> {
        self.extra.iter().map(|(m, _)| m.station_m).collect()
    }

    /// A fresh sensor of the same configuration whose frame 0 has seed `seed` (no hook, no
    /// records): the free-decay run's, after the maneuver's frames.
    pub fn fresh(&self, seed: u64) -> ImageSensor<'static> {
        ImageSensor::new(
            ImageSensorConfig {
                seed,
                ..self.config.clone()
            },
            self.measurer.clone(),
        )
        .with_extra_stations(&self.extra_stations_m())
    }

    /// Render every frame whole (true) or only the measurement's window when it can (false).
    pub fn with_full_frames(mut self, full_frames: bool) -> Self {
        self.config.full_frames = full_frames;
        self
    }

    /// Call `hook` with every `every`-th frame (index a multiple of it), rendered whole; the
    /// others keep the windowed path (a recording that logs one frame in 300).
    pub fn with_hook_every(mut self, hook: FrameHook<'a>, every: u64) -> Self {
        self.hook = Some(hook);
        self.hook_every = every.max(1);
        self
    }

    /// The measurer (and through it the camera on its mount and the station).
    pub fn measurer(&self) -> &Measurer {
        &self.measurer
    }

    /// The measurement's camera on `mount` (a calibrated one), for every station.
    pub fn with_mount(mut self, mount: crate::camera::mount::CameraMount) -> Self {
        self.measurer.camera.mount = mount;
        for (m, _) in &mut self.extra {
            m.camera.mount = mount;
        }
        self
    }

    /// The camera that renders the frames: the true one, or the measurer's.
    pub fn render_camera(&self) -> &MountedCamera {
        self.config
            .render_camera
            .as_ref()
            .unwrap_or(&self.measurer.camera)
    }

    /// The sensor's configuration.
    pub fn config(&self) -> &ImageSensorConfig {
        &self.config
    }
}

impl Sensor for ImageSensor<'_> {
    fn kind(&self) -> SensorKind {
        SensorKind::Image
    }

    fn sample_rate_hz(&self) -> Option<f64> {
        Some(self.config.frame_rate_hz)
    }

    fn measure(&mut self, t_s: f64, blade: &BladeSnapshot<'_>) -> Measurement {
        let index = self.index;
        self.index += 1;
        let dropped = self.drop_rng.uniform() < self.config.drop_probability;
        let mut record = FrameRecord {
            t_s,
            index,
            dropped,
            true_differential_twist_rad: blade.true_differential_twist_rad(),
            measured_differential_twist_rad: None,
            edge_points_px: Vec::new(),
            true_edges: EdgePixels {
                leading_edge_px: None,
                trailing_edge_px: None,
            },
            rung_angle_rad: blade.rung_angle_rad.to_vec(),
        };
        let none = Measurement::NONE;
        if dropped {
            self.records.push(record);
            return none;
        }
        let Ok(shape) = DeformedBlade::from_rung_angles(
            &self.config.geometry,
            blade.rung_span_m,
            blade.rung_angle_rad,
        ) else {
            self.records.push(record);
            return none;
        };
        let station_m = self.measurer.station_m;
        let seed = self.config.seed + index;
        let hooked = self.hook.is_some() && index.is_multiple_of(self.hook_every);
        let prior = self.track.prior_for(index);
        let truth_camera = self
            .config
            .render_camera
            .as_ref()
            .unwrap_or(&self.measurer.camera);
        let mut job = FrameJob {
            renderer: &mut self.renderer,
            frame: &mut self.frame,
            times: &mut self.times,
            camera: truth_camera,
            shape: &shape,
            scene: &self.config.scene,
            batten_m: station_m,
            seed,
            whole: false,
        };
        let window_ok = !self.config.full_frames && !hooked;
        let (result, windowed) = job.measure(&self.measurer, prior, window_ok);
        job.times.windowed_frames += windowed as usize;
        if let Ok(m) = &result {
            self.track.update(index, m.as_prior());
            record.measured_differential_twist_rad = Some(m.differential_twist_rad);
            record.edge_points_px = m.edge_points_px().copied().collect();
        }
        record.true_edges = truth_camera.edge_pixels(&shape.edges_at(station_m));
        if let Some(hook) = self.hook.as_mut().filter(|_| hooked) {
            hook(&record, job.frame, &result);
        }
        let measured = record.measured_differential_twist_rad;
        self.records.push(record);
        // The further stations read the same frame: each its own window, or the whole frame
        // (rendered once) when it has no prior or its window will not do.
        let extra = self
            .extra
            .iter_mut()
            .map(|(measurer, track)| {
                let (result, _) = job.measure(measurer, track.prior_for(index), true);
                match result {
                    Ok(m) => {
                        track.update(index, m.as_prior());
                        StationTwist {
                            twist_rad: Some(m.differential_twist_rad),
                            sigma_rad: Some(m.sigma_rad),
                        }
                    }
                    Err(_) => StationTwist {
                        twist_rad: None,
                        sigma_rad: None,
                    },
                }
            })
            .collect();
        Measurement {
            differential_twist_rad: measured,
            sigma_rad: result.as_ref().ok().map(|m| m.sigma_rad),
            extra,
        }
    }
}

/// What one station's measurement of a frame needs from the sensor: its renderer, frame buffer
/// and clocks, and the frame's blade, scene and seed. The scene's batten is the sensing
/// station's, whichever station reads the frame.
struct FrameJob<'s> {
    renderer: &'s mut Renderer,
    frame: &'s mut Frame,
    times: &'s mut StageTimes,
    camera: &'s MountedCamera,
    shape: &'s DeformedBlade,
    scene: &'s Scene,
    batten_m: f64,
    seed: u64,
    /// Whether `frame` holds this frame whole.
    whole: bool,
}

impl FrameJob<'_> {
    /// `measurer`'s measurement of the frame from `prior`: when `window_ok`, the frame is not
    /// whole yet and there is a prior, only the window it reads is rendered and measured;
    /// otherwise, or when the window will not do, the whole frame (rendered once per frame).
    /// Second value: whether the window sufficed.
    fn measure(
        &mut self,
        measurer: &Measurer,
        prior: Option<Prior>,
        window_ok: bool,
    ) -> (MeasureResult, bool) {
        let window = prior
            .filter(|_| window_ok && !self.whole)
            .and_then(|p| measurer.read_rects(p).map(|rects| (p, rects)));
        if let Some((prior, rects)) = window {
            let t0 = Instant::now();
            self.renderer.render_window_into(
                self.camera,
                self.shape,
                self.scene,
                self.batten_m,
                self.seed,
                &rects,
                self.frame,
            );
            let t1 = Instant::now();
            let windowed = measurer.measure_within(self.frame, prior, &rects);
            self.times.render_s += (t1 - t0).as_secs_f64();
            self.times.measure_s += t1.elapsed().as_secs_f64();
            if let Some(result) = windowed {
                return (result, true);
            }
        }
        // The whole frame: no prior, a recording, or a measurement that needs more.
        let t0 = Instant::now();
        if !self.whole {
            self.renderer.render_into(
                self.camera,
                self.shape,
                self.scene,
                self.batten_m,
                self.seed,
                self.frame,
            );
            self.whole = true;
        }
        let t1 = Instant::now();
        let result = measurer.measure(self.frame, prior);
        self.times.render_s += (t1 - t0).as_secs_f64();
        self.times.measure_s += t1.elapsed().as_secs_f64();
        (result, false)
    }
}

/// The measurements' recent history, and the prior it predicts for the next frame: the last
/// estimate moved on by its change since the one before when the two are of consecutive frames
/// (a constant-rate prediction: the first twist mode turns ~0.055 rad per 1 Hz frame, so holding
/// the last value leaves the prediction ~5 % of the motion's amplitude off and this ~0.2 %), the
/// last estimate alone otherwise. The prior only centres the profiles and starts the fit: the
/// measurement's value does not depend on it beyond the fit's tolerance.
#[derive(Debug, Clone, Copy, Default)]
pub struct PriorTrack {
    last: Option<(u64, Prior)>,
    previous: Option<(u64, Prior)>,
}

impl PriorTrack {
    /// The prior for frame `index` (None before the first estimate).
    pub fn prior_for(&self, index: u64) -> Option<Prior> {
        let (k1, p1) = self.last?;
        match self.previous {
            Some((k0, p0)) if k1 == k0 + 1 && index == k1 + 1 => Some(Prior {
                differential_twist_rad: 2.0 * p1.differential_twist_rad - p0.differential_twist_rad,
                solar_pressure_pa: p1.solar_pressure_pa,
                twist_gradient_rad_per_m: 2.0 * p1.twist_gradient_rad_per_m
                    - p0.twist_gradient_rad_per_m,
                twist_curvature_rad_per_m2: 2.0 * p1.twist_curvature_rad_per_m2
                    - p0.twist_curvature_rad_per_m2,
                twist_third_derivative_rad_per_m3: 2.0 * p1.twist_third_derivative_rad_per_m3
                    - p0.twist_third_derivative_rad_per_m3,
            }),
            _ => Some(p1),
        }
    }

    /// Record frame `index`'s estimate.
    pub fn update(&mut self, index: u64, prior: Prior) {
        self.previous = self.last;
        self.last = Some((index, prior));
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
    /// Frames with a valid measurement.
    pub valid_frames: usize,
}

impl ImageSensor<'_> {
    /// Summarise the records so far.
    pub fn stats(&self) -> ImageStats {
        let errors: Vec<f64> = self
            .records
            .iter()
            .filter_map(|r| {
                r.measured_differential_twist_rad
                    .map(|e| (e - r.true_differential_twist_rad).to_degrees())
            })
            .collect();
        ImageStats {
            frames: self.records.len(),
            invalid_frames: self.records.len() - errors.len(),
            dropped_frames: self.records.iter().filter(|r| r.dropped).count(),
            measurement_rms_error_deg: (errors.iter().map(|e| e * e).sum::<f64>()
                / errors.len().max(1) as f64)
                .sqrt(),
            valid_frames: errors.len(),
        }
    }
}
