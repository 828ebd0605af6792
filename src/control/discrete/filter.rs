//! The running estimator and regulator of a [`DiscreteLaw`] (the module doc of [`super`]).

use nalgebra::{Complex, DMatrix, DVector};

use super::{DiscreteLaw, MAX_CONSECUTIVE_GATED};

/// Weight of the latest frame in the innovations' running scale (about the last 20 frames).
const SCALE_WEIGHT: f64 = 0.05;
use crate::control::Reference;

/// A station's reading of one frame, as the filter receives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reading {
    /// A valid measurement (rad) with its own sigma (rad), or None for the design's.
    Measured {
        /// The measured differential twist (rad).
        y_rad: f64,
        /// Its reported 1-sigma (rad).
        sigma_rad: Option<f64>,
    },
    /// No measurement: lost, invalid, or in an outage.
    Lost,
}

/// What became of the frames a filter was given.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct FilterStats {
    /// Updates (frames due, whatever came).
    pub updates: usize,
    /// Station readings that did not come (predicted through).
    pub lost: usize,
    /// Valid station readings rejected by the innovation gate (predicted through, as lost ones).
    pub gated: usize,
}

/// The running estimator and regulator of a [`DiscreteLaw`].
#[derive(Debug, Clone)]
pub struct DiscreteFilter<'a> {
    law: &'a DiscreteLaw,
    reference: Reference,
    /// A sine maneuver's forced response per unit amplitude (the phasor of xi).
    phasor: Option<DVector<Complex<f64>>>,
    /// The prior estimate of the next update.
    xi: DVector<f64>,
    /// Its covariance.
    p: DMatrix<f64>,
    /// Each station's gated readings in a row.
    consecutive_gated: Vec<usize>,
    /// Each station's recent innovations' mean of `nu^2 / S` (each clipped at the gate): the
    /// gate widens by it (at least 1) when the model is off for many frames, so a systematic
    /// mismatch is not gated away while a single wrong frame still is.
    innovation_scale: Vec<f64>,
    /// The counters.
    pub stats: FilterStats,
}

/// One update's outcome.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Update {
    /// The command to hold until the next update (rad of theta_cmd on top of theta_ref).
    pub u_rad: f64,
    /// The innovation (rad; 0 for a lost frame).
    pub innovation_rad: f64,
    /// Readings gated (stations).
    pub gated: usize,
}

impl<'a> DiscreteFilter<'a> {
    /// A filter at rest with the steady-state covariance, for a run following `reference`.
    pub fn new(law: &'a DiscreteLaw, reference: &Reference) -> Self {
        Self {
            law,
            reference: *reference,
            phasor: law.forced_phasor(reference),
            // At rest: at zero, or in the model's equilibrium at a held pitch the run starts at.
            xi: match reference.initial_pitch_rad() {
                0.0 => DVector::zeros(law.f.nrows()),
                pitch => law.held_state(pitch),
            },
            p: law.p_steady.clone(),
            consecutive_gated: vec![0; law.stations],
            innovation_scale: vec![1.0; law.stations],
            stats: FilterStats::default(),
        }
    }

    /// The frame period the law was designed for (s).
    pub fn period_s(&self) -> f64 {
        self.law.period_s
    }

    /// The prior estimate (the model's state expected at the next update).
    pub fn prior(&self) -> &DVector<f64> {
        &self.xi
    }

    /// The prior's covariance.
    pub fn prior_covariance(&self) -> &DMatrix<f64> {
        &self.p
    }

    /// The model state the reference makes at `t_s` (module doc): the rest under its held part
    /// ([`DiscreteLaw::held_state`]: the linear model's `xi_eq` per unit pitch, or the exact rest
    /// about a held collective), and a sine's forced response blended in over its first quarter
    /// period.
    pub fn reference_state(&self, t_s: f64) -> DVector<f64> {
        let r = &self.reference;
        let held_rad = self.held_pitch_rad(t_s);
        let Some(p) = &self.phasor else {
            return self.law.held_state(held_rad);
        };
        let e = Complex::from_polar(r.amplitude_rad, r.omega_rad_s * t_s + r.phase_rad);
        let forced = p.map(|z| (z * e).im);
        let s = (t_s / (0.25 * r.period_s())).clamp(0.0, 1.0);
        let blend = s * s * (3.0 - 2.0 * s);
        let sine = &self.law.xi_eq * (r.theta_ref(t_s) - held_rad);
        let moving = forced * blend + sine * (1.0 - blend);
        // The held collective is quasi-static; the sine blends into its response.
        if held_rad == 0.0 {
            moving
        } else {
            moving + self.law.held_state(held_rad)
        }
    }

    /// The held part of the reference at `t_s` (rad): a sine maneuver's collective, or the
    /// whole of a held or ramped pitch.
    fn held_pitch_rad(&self, t_s: f64) -> f64 {
        match self.phasor {
            Some(_) => self.reference.collective_at(t_s),
            None => self.reference.theta_ref(t_s),
        }
    }

    /// Update with a frame at the update instant `t_s` (one reading per station, in the law's
    /// order; a station missing from `readings` is lost), then predict to the next with the
    /// reference's value in the middle of the coming interval. The stations are taken one after
    /// the other (their noises are independent, so the sequential update is the joint one), each
    /// with its own gate.
    pub fn update(&mut self, readings: &[Reading], t_s: f64) -> Update {
        let law = self.law;
        let ref_mean_rad = self.reference.theta_ref(t_s + 0.5 * law.period_s);
        self.stats.updates += 1;
        let mut innovation = 0.0;
        let mut gated = 0;
        for j in 0..law.stations {
            let (nu, was_gated) = self.take(j, readings.get(j).copied().unwrap_or(Reading::Lost));
            if j == 0 {
                innovation = nu;
            }
            gated += was_gated as usize;
        }
        let u = -law.k.dot(&(&self.xi - self.reference_state(t_s)));
        self.xi = match &law.g_ref {
            // The roll-off filters the command; the reference reaches the inner loop as it is.
            Some(g_ref) => &law.f * &self.xi + g_ref * ref_mean_rad + &law.g * u,
            None => &law.f * &self.xi + &law.g * (ref_mean_rad + u),
        };
        // About a held collective the model is affine: its rest under the held pitch is the
        // exact one.
        if let Some(offset) = law.held_offset(self.held_pitch_rad(t_s + 0.5 * law.period_s)) {
            self.xi += offset;
        }
        self.p = &law.f * &self.p * law.f.transpose() + &law.qd;
        self.p = (&self.p + self.p.transpose()) * 0.5;
        Update {
            u_rad: u,
            innovation_rad: innovation,
            gated,
        }
    }

    /// Station `j`'s reading into the estimate: its innovation (0 when lost) and whether it was
    /// gated.
    fn take(&mut self, j: usize, reading: Reading) -> (f64, bool) {
        let law = self.law;
        let Reading::Measured { y_rad, sigma_rad } = reading else {
            self.stats.lost += 1;
            return (0.0, false);
        };
        if !y_rad.is_finite() {
            self.stats.lost += 1;
            return (0.0, false);
        }
        let r = sigma_rad
            .filter(|s| s.is_finite() && *s > 0.0)
            .map_or(law.r_nominal, |s| s * s);
        let h = law.h.row(j).transpose();
        let ph = &self.p * &h;
        let s = h.dot(&ph) + r;
        let innovation = y_rad - h.dot(&self.xi);
        let g2 = law.gate_sigmas * law.gate_sigmas;
        let z2 = innovation * innovation / s;
        let widened = self.innovation_scale[j].max(1.0);
        self.innovation_scale[j] += SCALE_WEIGHT * (z2.min(g2) - self.innovation_scale[j]);
        if z2 > g2 * widened && self.consecutive_gated[j] < MAX_CONSECUTIVE_GATED {
            self.consecutive_gated[j] += 1;
            self.stats.gated += 1;
            return (innovation, true);
        }
        self.consecutive_gated[j] = 0;
        let kk = &ph / s;
        self.xi += &kk * innovation;
        // P - K S K' (= (I - K h') P for the optimal gain), kept symmetric.
        self.p -= &kk * kk.transpose() * s;
        self.p = (&self.p + self.p.transpose()) * 0.5;
        (innovation, false)
    }
}
