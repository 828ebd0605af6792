//! The sensors that read the simulation's own state: exact, or rounded to whole pixels.

use super::{BladeSnapshot, Measurement, Sensor, SensorKind, StationTwist};

/// The true differential twist, sampled at `sample_rate_hz` (`None`: every step).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct IdealSensor {
    /// Sample rate (Hz); `None` samples at every integration step.
    pub sample_rate_hz: Option<f64>,
}

impl Sensor for IdealSensor {
    fn kind(&self) -> SensorKind {
        SensorKind::Ideal
    }
    fn sample_rate_hz(&self) -> Option<f64> {
        self.sample_rate_hz
    }
    fn measure(&mut self, _t_s: f64, blade: &BladeSnapshot<'_>) -> Measurement {
        Measurement {
            differential_twist_rad: Some(blade.true_differential_twist_rad()),
            sigma_rad: None,
            extra: blade
                .true_extra_twists_rad()
                .map(|y| StationTwist {
                    twist_rad: Some(y),
                    sigma_rad: None,
                })
                .collect(),
        }
    }
}

/// The true differential twist rounded to a whole number of steps (the thesis's 0.71 deg pixel).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuantizedSensor {
    /// Quantiser step (rad).
    pub step_rad: f64,
    /// Sample rate (Hz); `None` samples at every integration step.
    pub sample_rate_hz: Option<f64>,
}

impl Sensor for QuantizedSensor {
    fn kind(&self) -> SensorKind {
        SensorKind::Quantized
    }
    fn sample_rate_hz(&self) -> Option<f64> {
        self.sample_rate_hz
    }
    fn measure(&mut self, _t_s: f64, blade: &BladeSnapshot<'_>) -> Measurement {
        let y = blade.true_differential_twist_rad();
        // A uniform quantiser's error: step / sqrt(12).
        let sigma = Some(self.step_rad / 12f64.sqrt());
        let round = |y: f64| (y / self.step_rad).round() * self.step_rad;
        Measurement {
            differential_twist_rad: Some(round(y)),
            sigma_rad: sigma,
            extra: blade
                .true_extra_twists_rad()
                .map(|y| StationTwist {
                    twist_rad: Some(round(y)),
                    sigma_rad: sigma,
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 0.02 rad over a 0.0124 rad step is 1.61 steps: two steps, 0.0248 rad.
    #[test]
    fn quantizer_rounds_to_steps() {
        let angles = [0.0, 0.0, 0.02];
        let rates = [0.0; 3];
        let spans = [0.0, 1.0, 2.0];
        let snap = BladeSnapshot {
            rung_angle_rad: &angles,
            rung_rate_rad_s: &rates,
            rung_span_m: &spans,
            station_index: 2,
            extra_station_indices: &[],
        };
        let mut q = QuantizedSensor {
            step_rad: 0.0124,
            sample_rate_hz: None,
        };
        assert_eq!(q.measure(0.0, &snap).differential_twist_rad, Some(0.0248));
    }
}
