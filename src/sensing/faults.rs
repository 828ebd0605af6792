//! The camera pipeline's faults between a sensor and the loop, for every sensor alike (ideal,
//! quantised, image): frames lost at a rate, alone or in bursts; a camera outage; frames whose
//! measurement is valid but wrong by a given amount (a glint, a passing star); and a constant bias
//! on every measurement (a mount that is slightly off). The sensor measures every frame as it
//! would (the image sensor's seeds and prior track are those of a run without faults); the link
//! then loses, corrupts or biases what it returns.
//!
//! Losses follow Gilbert's two-state model: after a received frame the next is lost with
//! probability `q`, after a lost one with probability `r = 1 - 1 / L`, L the mean length of a run
//! of lost frames. Its stationary loss rate is `q / (q + 1 - r)`; `q = p / (L (1 - p))` makes it
//! `p`. Independent losses are L = 1 / (1 - p) (then q = r = p).

use serde::Serialize;

use super::{BladeSnapshot, Measurement, Sensor, SensorKind, StationTwist};
use crate::render::noise::Rng;
use crate::validate::{check_finite, check_non_negative, check_range, InvalidValue};

/// The faults of the link, as values (the scenario's `[faults]` and `[sensing] bias_deg`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Faults {
    /// Share of frames lost (0 to 1).
    pub loss_probability: f64,
    /// Mean length of a run of lost frames (frames); 0 for independent losses.
    pub loss_burst_frames: f64,
    /// Start of a camera outage (s from the run's start).
    pub outage_start_s: f64,
    /// Its length (s); 0 for none.
    pub outage_length_s: f64,
    /// Share of the frames that arrive whose measurement is off by `wrong_frame_error_rad`.
    pub wrong_frame_probability: f64,
    /// How far off a wrong frame is (rad), with a random sign.
    pub wrong_frame_error_rad: f64,
    /// A constant bias added to every measurement (rad).
    pub bias_rad: f64,
    /// The frames' exposure-time jitter (s, 1 sigma, Gaussian): a frame is exposed that far
    /// from its timestamp, which the loop does not know. Applied to first order, the twist
    /// moved on by its rate times the offset (the frame period is 1 s; the twist's second
    /// derivative times a 0.1 s offset squared is below 1e-5 deg on the goal's runs).
    pub timestamp_jitter_s: f64,
    /// Seed of the faults' own random stream.
    pub seed: u64,
}

impl Default for Faults {
    /// No faults.
    fn default() -> Self {
        Self {
            loss_probability: 0.0,
            loss_burst_frames: 0.0,
            outage_start_s: 0.0,
            outage_length_s: 0.0,
            wrong_frame_probability: 0.0,
            wrong_frame_error_rad: 0.0,
            bias_rad: 0.0,
            timestamp_jitter_s: 0.0,
            seed: 1,
        }
    }
}

impl Faults {
    /// Whether the link changes nothing.
    pub fn is_none(&self) -> bool {
        self.loss_probability == 0.0
            && self.outage_length_s == 0.0
            && self.wrong_frame_probability == 0.0
            && self.bias_rad == 0.0
            && self.timestamp_jitter_s == 0.0
    }

    /// Check the values, naming each key under `section` (e.g. `faults`).
    pub fn validate(&self, section: &str) -> Result<(), InvalidValue> {
        let key = |k: &str| format!("{section}.{k}");
        let p = self.loss_probability;
        check_range(&key("loss_probability"), p, 0.0, 1.0, "(a probability)")?;
        check_non_negative(&key("loss_burst_frames"), self.loss_burst_frames)?;
        let shortest = 1.0 / (1.0 - p);
        if self.loss_burst_frames != 0.0 && (p >= 1.0 || self.loss_burst_frames < shortest) {
            return Err(InvalidValue::new(
                key("loss_burst_frames"),
                self.loss_burst_frames,
                format!(
                    "0 (independent losses) or at least 1 / (1 - loss_probability) = {shortest:.4} \
                     (the mean run of independent losses)"
                ),
            ));
        }
        check_non_negative(&key("outage_start_s"), self.outage_start_s)?;
        check_non_negative(&key("outage_length_s"), self.outage_length_s)?;
        check_range(
            &key("wrong_frame_probability"),
            self.wrong_frame_probability,
            0.0,
            1.0,
            "(a probability)",
        )?;
        check_finite(&key("wrong_frame_error_deg"), self.wrong_frame_error_rad)?;
        check_range(
            &key("timestamp_jitter_s"),
            self.timestamp_jitter_s,
            0.0,
            1.0,
            "(s, 1 sigma)",
        )?;
        check_finite("sensing.bias_deg", self.bias_rad)
    }

    /// Gilbert's transition probabilities (after a received frame, after a lost one).
    fn loss_transitions(&self) -> (f64, f64) {
        let p = self.loss_probability;
        if self.loss_burst_frames == 0.0 || p <= 0.0 || p >= 1.0 {
            return (p, p);
        }
        let l = self.loss_burst_frames;
        (p / (l * (1.0 - p)), 1.0 - 1.0 / l)
    }
}

/// What the link did to the frames.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct FaultStats {
    /// Frames lost (at the rate, in bursts or in the outage).
    pub frames_lost: usize,
    /// Of those, lost in the outage.
    pub frames_in_outage: usize,
    /// Frames delivered wrong by the wrong-frame error.
    pub frames_wrong: usize,
}

/// A sensor behind the camera pipeline's faults.
pub struct FaultyLink<S> {
    /// The sensor.
    pub inner: S,
    faults: Faults,
    rng: Rng,
    /// The exposure jitter's own stream (so the other faults' frames do not move with it).
    jitter_rng: Rng,
    /// Whether the last frame was lost (Gilbert's state).
    lost_last: bool,
    /// The counters so far.
    pub stats: FaultStats,
}

impl<S: Sensor> FaultyLink<S> {
    /// `sensor` behind `faults`.
    pub fn new(sensor: S, faults: Faults) -> Self {
        Self {
            inner: sensor,
            rng: Rng::new(faults.seed ^ 0x9E37_79B9_7F4A_7C15),
            jitter_rng: Rng::new(faults.seed ^ 0xC2B2_AE3D_27D4_EB4F),
            faults,
            lost_last: false,
            stats: FaultStats::default(),
        }
    }
}

impl<S: Sensor> Sensor for FaultyLink<S> {
    fn kind(&self) -> SensorKind {
        self.inner.kind()
    }

    fn sample_rate_hz(&self) -> Option<f64> {
        self.inner.sample_rate_hz()
    }

    fn measure(&mut self, t_s: f64, blade: &BladeSnapshot<'_>) -> Measurement {
        let measured = self.inner.measure(t_s, blade);
        if self.faults.is_none() {
            return measured;
        }
        let f = &self.faults;
        // Every draw is taken for every frame, so one fault's rate does not move another's frames.
        let (after_received, after_lost) = f.loss_transitions();
        let loss_draw = self.rng.uniform();
        let wrong_draw = self.rng.uniform();
        let sign_draw = self.rng.uniform();
        let lost = loss_draw
            < if self.lost_last {
                after_lost
            } else {
                after_received
            };
        self.lost_last = lost;
        let outage = f.outage_length_s > 0.0
            && t_s >= f.outage_start_s
            && t_s < f.outage_start_s + f.outage_length_s;
        if lost || outage {
            self.stats.frames_lost += 1;
            self.stats.frames_in_outage += outage as usize;
            return Measurement::NONE;
        }
        let Some(y) = measured.differential_twist_rad else {
            return measured;
        };
        let wrong = wrong_draw < f.wrong_frame_probability;
        self.stats.frames_wrong += wrong as usize;
        let error = if wrong {
            f.wrong_frame_error_rad * if sign_draw < 0.5 { -1.0 } else { 1.0 }
        } else {
            0.0
        };
        // A wrong frame is wrong at every station it reads; the bias is on every station; a
        // jittered exposure moves each station's twist by its rate times the offset.
        let off = f.bias_rad + error;
        let dt = if f.timestamp_jitter_s > 0.0 {
            f.timestamp_jitter_s * self.jitter_rng.normal()
        } else {
            0.0
        };
        let rate = |i: usize| blade.rung_rate_rad_s[i] - blade.rung_rate_rad_s[0];
        Measurement {
            differential_twist_rad: Some(y + off + dt * rate(blade.station_index)),
            sigma_rad: measured.sigma_rad,
            extra: measured
                .extra
                .iter()
                .zip(blade.extra_station_indices)
                .map(|(s, &i)| StationTwist {
                    twist_rad: s.twist_rad.map(|y| y + off + dt * rate(i)),
                    sigma_rad: s.sigma_rad,
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensing::IdealSensor;

    /// `n` frames at `rate_hz` of a blade with differential twist 0.01 rad.
    fn measure_n(link: &mut FaultyLink<IdealSensor>, n: usize, rate_hz: f64) -> Vec<Option<f64>> {
        let angles = [0.0, 0.01];
        let (rates, spans) = ([0.0; 2], [0.0, 52.63]);
        let snap = BladeSnapshot {
            rung_angle_rad: &angles,
            rung_rate_rad_s: &rates,
            rung_span_m: &spans,
            station_index: 1,
            extra_station_indices: &[],
        };
        (0..n)
            .map(|k| {
                link.measure(k as f64 / rate_hz, &snap)
                    .differential_twist_rad
            })
            .collect()
    }

    /// Lengths of the runs of lost frames.
    fn loss_runs(values: &[Option<f64>]) -> Vec<usize> {
        let mut runs = Vec::new();
        let mut run = 0;
        for v in values {
            if v.is_none() {
                run += 1;
            } else if run > 0 {
                runs.push(run);
                run = 0;
            }
        }
        runs
    }

    /// Independent losses at p = 0.25 over 8000 frames: the share lost within 4 binomial
    /// standard deviations, sqrt(p (1 - p) / n) = 0.0048; the mean run 1 / (1 - p) = 1.333
    /// within 4 of its standard errors (a geometric run's sd is sqrt(p) / (1 - p) = 0.67, over
    /// ~1500 runs 0.017).
    #[test]
    fn independent_losses_have_the_rate_and_geometric_runs() {
        let faults = Faults {
            loss_probability: 0.25,
            ..Faults::default()
        };
        let mut link = FaultyLink::new(IdealSensor::default(), faults);
        let values = measure_n(&mut link, 8000, 1.0);
        let lost = values.iter().filter(|v| v.is_none()).count();
        let share = lost as f64 / 8000.0;
        assert!(
            (share - 0.25).abs() < 4.0 * (0.25f64 * 0.75 / 8000.0).sqrt(),
            "{share}"
        );
        assert_eq!(link.stats.frames_lost, lost);
        let runs = loss_runs(&values);
        let mean = runs.iter().sum::<usize>() as f64 / runs.len() as f64;
        let se = 0.25f64.sqrt() / 0.75 / (runs.len() as f64).sqrt();
        assert!((mean - 1.0 / 0.75).abs() < 4.0 * se, "{mean}");
        // The frames that arrive are the sensor's, untouched.
        assert!(values.iter().flatten().all(|&v| v == 0.01));
    }

    /// Bursts of mean length 4 at p = 0.25: Gilbert's chain keeps the rate and the mean run is 4.
    /// The share's standard error grows with the chain's lag-one correlation lambda = r - q =
    /// 0.667: sqrt(p (1 - p) (1 + lambda) / ((1 - lambda) n)) = 0.0108 over 8000 frames; the runs
    /// are geometric of mean 4, sd sqrt(r) / (1 - r) = 3.46, over ~500 runs. Both within 4 of
    /// their standard errors.
    #[test]
    fn bursts_have_the_rate_and_the_mean_run_length() {
        let faults = Faults {
            loss_probability: 0.25,
            loss_burst_frames: 4.0,
            seed: 11,
            ..Faults::default()
        };
        let mut link = FaultyLink::new(IdealSensor::default(), faults);
        let values = measure_n(&mut link, 8000, 1.0);
        let share = values.iter().filter(|v| v.is_none()).count() as f64 / 8000.0;
        let (q, r) = faults.loss_transitions();
        assert!((q - 0.25 / 3.0).abs() < 1e-15 && (r - 0.75).abs() < 1e-15);
        let lambda = r - q;
        let sd = (0.25 * 0.75 * (1.0 + lambda) / ((1.0 - lambda) * 8000.0)).sqrt();
        assert!((share - 0.25).abs() < 4.0 * sd, "{share}");
        let runs = loss_runs(&values);
        let mean = runs.iter().sum::<usize>() as f64 / runs.len() as f64;
        let se = 0.75f64.sqrt() / 0.25 / (runs.len() as f64).sqrt();
        assert!(
            (mean - 4.0).abs() < 4.0 * se,
            "{mean} over {} runs",
            runs.len()
        );
    }

    /// An outage from 100 s for 60 s at 1 Hz loses exactly frames 100..159; a wrong-frame rate
    /// of 0.1 moves that share of the frames that arrive by exactly +/-0.5 deg; the bias moves
    /// every frame that arrives.
    #[test]
    fn outage_wrong_frames_and_bias() {
        let faults = Faults {
            outage_start_s: 100.0,
            outage_length_s: 60.0,
            wrong_frame_probability: 0.1,
            wrong_frame_error_rad: 0.5f64.to_radians(),
            bias_rad: 1e-3,
            ..Faults::default()
        };
        let mut link = FaultyLink::new(IdealSensor::default(), faults);
        let values = measure_n(&mut link, 4000, 1.0);
        for (k, v) in values.iter().enumerate() {
            assert_eq!(v.is_none(), (100..160).contains(&k), "frame {k}");
        }
        assert_eq!(link.stats.frames_in_outage, 60);
        let arrived: Vec<f64> = values.iter().flatten().copied().collect();
        let wrong: Vec<f64> = arrived
            .iter()
            .map(|v| v - 0.01 - 1e-3)
            .filter(|e| e.abs() > 1e-12)
            .collect();
        assert!(wrong
            .iter()
            .all(|e| (e.abs() - 0.5f64.to_radians()).abs() < 1e-15));
        assert_eq!(wrong.len(), link.stats.frames_wrong);
        let share = wrong.len() as f64 / arrived.len() as f64;
        let sd = (0.1f64 * 0.9 / arrived.len() as f64).sqrt();
        assert!((share - 0.1).abs() < 4.0 * sd, "{share}");
    }

    /// No faults: the link is the sensor.
    #[test]
    fn no_faults_pass_through() {
        let mut link = FaultyLink::new(IdealSensor::default(), Faults::default());
        assert!(measure_n(&mut link, 100, 1.0)
            .iter()
            .all(|v| *v == Some(0.01)));
    }

    /// A burst shorter than independent losses' own mean run is refused, naming the key.
    #[test]
    fn a_burst_too_short_for_the_rate_is_refused() {
        let faults = Faults {
            loss_probability: 0.5,
            loss_burst_frames: 1.5,
            ..Faults::default()
        };
        let e = faults.validate("faults").expect_err("a burst too short");
        assert_eq!(e.key, "faults.loss_burst_frames");
        assert!(e.allowed.contains("2.0000"), "{}", e.allowed);
        assert!(Faults {
            loss_burst_frames: 2.0,
            ..faults
        }
        .validate("faults")
        .is_ok());
    }

    /// Exposure jitter of 0.2 s on a station twisting at 0.01 rad/s (root still), 8000 frames:
    /// the measured twist is off by rate x offset, so its spread is 0.002 rad within 4 % (the
    /// standard error of a standard deviation from 8000 samples is 0.8 %), its mean within 4
    /// standard errors of zero; and the same frames without jitter are exact.
    #[test]
    fn a_jittered_exposure_moves_the_twist_by_its_rate() {
        let angles = [0.0, 0.01, 0.02];
        let (rates, spans) = ([0.0, 0.01, 0.03], [0.0, 52.63, 105.3]);
        let snap = BladeSnapshot {
            rung_angle_rad: &angles,
            rung_rate_rad_s: &rates,
            rung_span_m: &spans,
            station_index: 1,
            extra_station_indices: &[2],
        };
        let faults = Faults {
            timestamp_jitter_s: 0.2,
            ..Faults::default()
        };
        let mut link = FaultyLink::new(IdealSensor::default(), faults);
        let n = 8000;
        let (mut sum, mut sum2) = (0.0, 0.0);
        for k in 0..n {
            let m = link.measure(k as f64, &snap);
            let e = m.differential_twist_rad.expect("valid") - 0.01;
            let e2 = m.extra[0].twist_rad.expect("valid") - 0.02;
            // Both stations see the same offset, each times its own rate.
            assert!((e2 - 3.0 * e).abs() < 1e-15, "{e} {e2}");
            sum += e;
            sum2 += e * e;
        }
        let mean = sum / n as f64;
        let sd = (sum2 / n as f64 - mean * mean).sqrt();
        assert!((sd - 0.002).abs() < 0.04 * 0.002, "{sd}");
        assert!(mean.abs() < 4.0 * 0.002 / (n as f64).sqrt(), "{mean}");
        let mut clean = FaultyLink::new(IdealSensor::default(), Faults::default());
        assert_eq!(clean.measure(0.0, &snap).differential_twist_rad, Some(0.01));
    }
}
