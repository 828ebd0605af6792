//! The outer loop's differential-twist sensors behind one trait: the true value ([`IdealSensor`]),
//! the thesis's one-pixel quantiser ([`QuantizedSensor`]), and the camera itself
//! ([`image::ImageSensor`]: render the blade's state as the NanoCam sees it, measure the frame).
//!
//! A sensor says how often it samples; the simulation holds each measurement until the next one
//! and, for an invalid measurement, holds the last valid value. The loop is the same whatever the
//! sensor.

pub mod faults;
pub mod ideal;
pub mod image;

use serde::Serialize;

pub use ideal::{IdealSensor, QuantizedSensor};

/// Which sensor closes the outer loop (the CLI's `--sensor`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SensorKind {
    /// The true differential twist.
    Ideal,
    /// The true differential twist rounded to the quantiser step (0.71 deg: one pixel).
    Quantized,
    /// Rendered NanoCam frames measured by the OpenCV pipeline.
    Image,
}

impl crate::validate::Named for SensorKind {
    const NAMES: &'static [(&'static str, Self)] = &[
        ("ideal", Self::Ideal),
        ("quantized", Self::Quantized),
        ("image", Self::Image),
    ];
}

impl SensorKind {
    /// Short name for reports (`ideal`, `quantized`, `image`).
    pub fn name(self) -> &'static str {
        crate::validate::Named::word(self)
    }
}

/// What a sensor sees of the blade at one instant.
#[derive(Debug, Clone, Copy)]
pub struct BladeSnapshot<'a> {
    /// Absolute rung angles theta_n (rad), root first.
    pub rung_angle_rad: &'a [f64],
    /// Rung rates (rad/s).
    pub rung_rate_rad_s: &'a [f64],
    /// Span positions of the rungs (m).
    pub rung_span_m: &'a [f64],
    /// Index (0-based) of the sensing rung.
    pub station_index: usize,
    /// Indices (0-based) of further stations a frame law reads (empty for one station).
    pub extra_station_indices: &'a [usize],
}

impl BladeSnapshot<'_> {
    /// The true differential twist theta_station - theta_1 (rad).
    pub fn true_differential_twist_rad(&self) -> f64 {
        self.rung_angle_rad[self.station_index] - self.rung_angle_rad[0]
    }

    /// The true differential twist at each further station (rad).
    pub fn true_extra_twists_rad(&self) -> impl Iterator<Item = f64> + '_ {
        self.extra_station_indices
            .iter()
            .map(|&i| self.rung_angle_rad[i] - self.rung_angle_rad[0])
    }
}

/// A further station's reading in a frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StationTwist {
    /// The differential twist there (rad), or `None` when it could not be measured.
    pub twist_rad: Option<f64>,
    /// Its 1-sigma (rad), when reported.
    pub sigma_rad: Option<f64>,
}

/// One measurement of the differential twist.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Measurement {
    /// The estimate (rad), or `None` when the sensor could not measure.
    pub differential_twist_rad: Option<f64>,
    /// The measurement's own 1-sigma (rad), when the sensor reports one (the image pipeline does;
    /// the ideal and quantised sensors do not).
    pub sigma_rad: Option<f64>,
    /// The further stations' readings, in the snapshot's order (empty when it has none).
    pub extra: Vec<StationTwist>,
}

impl Measurement {
    /// No measurement.
    pub const NONE: Self = Self {
        differential_twist_rad: None,
        sigma_rad: None,
        extra: Vec::new(),
    };
}

/// A sensor for the outer loop: receives the blade state and time, returns a measurement.
pub trait Sensor {
    /// Which kind of sensor this is.
    fn kind(&self) -> SensorKind;
    /// How often it samples (Hz); `None`: at every integration step (a continuous sensor).
    fn sample_rate_hz(&self) -> Option<f64>;
    /// Measure at time `t_s`.
    fn measure(&mut self, t_s: f64, blade: &BladeSnapshot<'_>) -> Measurement;
}
