//! The [`Measurer`]: one camera, blade and station, its tuning ([`MeasureConfig`]), and its model
//! of where the station's edges lie in the image for a set of fitted parameters (thesis Eqs.
//! 4.1-4.4 through the camera model). Every stage of the pipeline reads the model; the model
//! reads none of them.

use nalgebra::{Point2, Vector2};
use serde::Serialize;

use super::estimate::MountUncertainty;
use super::estimate::Prior;
use super::types::{
    Edge, IntensityModel, Params, SigmaMethod, TwistEstimator, MAX_SCALLOP_Z, PRESSURE_SCALE,
};
use crate::camera::{BladeProjector, MountedCamera};
use crate::geometry::{scallop_inset_m, Coning};
use crate::render::noise::SensorNoise;

/// Tuning of the pipeline (pixels of the frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeasureConfig {
    /// Half-length of the sampled stretch of each edge, along the edge (px), at most.
    pub window_half_px: f64,
    /// Half-length of the sampled stretch in span (m), at most: far from the camera the edge's image
    /// is short per metre, and beyond about +/-18 m the local quadratic twist model stops holding.
    pub window_half_span_m: f64,
    /// Spacing of the profiles along the edge (px).
    pub spacing_px: f64,
    /// Half-length of each profile across the edge (px).
    pub profile_half_px: f64,
    /// Smallest step across an edge that counts as an edge (DN).
    pub min_contrast_dn: f64,
    /// Fewest edge points per edge for a measurement.
    pub min_points_per_edge: usize,
    /// Largest RMS normal residual of a valid fit (px).
    pub max_residual_px: f64,
    /// Search the whole region the station can occupy when the prior finds no edges (tens of ms);
    /// false rejects the frame instead (a loop that would rather hold its last value).
    pub search_on_failure: bool,
    /// The edges' scallop between rungs (m, see [`crate::geometry::scallop_inset_m`]): the model's
    /// edges sag by it. 0 for straight edges.
    pub edge_scallop_m: f64,
    /// Spacing of the rungs the scallop hangs between (m).
    pub rung_spacing_m: f64,
    /// Largest |z| of the untold-scallop test accepted ([`Quality::scallop_z`];
    /// `measure::scallop`): 5 by default, infinity to lift the gate for a study.
    pub max_scallop_z: f64,
    /// The sensor's noise model (its photon-transfer calibration: gain, read noise, dark offset),
    /// from which the twist's sigma is propagated (`measure::sigma`). The scenario's `[render]`
    /// values; by default the thesis scene's (10 e-/DN, 2 DN, 20 DN).
    pub sensor: SensorNoise,
    /// How the twist's sigma is formed.
    pub sigma: SigmaMethod,
    /// Take the edge locator's predicted pixel-phase bias out of the twist (`measure::locking`,
    /// ~0.35 ms a frame): on by default, off for the closed loop's measurer.
    pub correct_locking: bool,
    /// Form the model's share of the error (`measure::systematic`): on by default, off for the
    /// closed loop's measurer (its filter estimates a mount's bias as a state).
    pub systematic: bool,
    /// What is known of the mount and the principal point, for the model's share.
    pub mount_uncertainty: MountUncertainty,
    /// How the twist is estimated: the edge fit alone (the default), or the intensity fit
    /// after it (needs [`Measurer::appearance`]).
    pub estimator: TwistEstimator,
}

impl Default for MeasureConfig {
    fn default() -> Self {
        Self {
            window_half_px: 30.0,
            window_half_span_m: 18.0,
            spacing_px: 0.5,
            profile_half_px: 6.0,
            min_contrast_dn: 60.0,
            min_points_per_edge: 30,
            max_residual_px: 0.5,
            search_on_failure: true,
            edge_scallop_m: 0.0,
            rung_spacing_m: 200.0 / 19.0,
            max_scallop_z: MAX_SCALLOP_Z,
            sensor: crate::render::Scene::thesis(1023).sensor,
            sigma: SigmaMethod::FromPixels,
            correct_locking: true,
            systematic: true,
            mount_uncertainty: MountUncertainty::default(),
            estimator: TwistEstimator::EdgeFit,
        }
    }
}

/// The measurement pipeline for one camera, blade and station.
#[derive(Debug, Clone)]
pub struct Measurer {
    /// The camera on its mount.
    pub camera: MountedCamera,
    /// Coning template (its solar pressure is the default prior; the fit replaces it).
    pub coning: Coning,
    /// Chord (m).
    pub chord_m: f64,
    /// Station span (m).
    pub station_m: f64,
    /// Largest sensor value.
    pub max_dn: u16,
    /// Tuning.
    pub config: MeasureConfig,
    /// The blade's appearance, for the intensity fit (`config.estimator`); None: not known.
    pub appearance: Option<IntensityModel>,
}

impl Measurer {
    /// The pipeline for a camera on its mount, a blade of `chord_m` coned as `coning` (whose solar
    /// pressure is the default prior), and the station at `station_m` of span.
    pub fn new(camera: MountedCamera, chord_m: f64, coning: Coning, station_m: f64) -> Self {
        Self {
            max_dn: camera.model.max_dn(),
            camera,
            coning,
            chord_m,
            station_m,
            config: MeasureConfig::default(),
            appearance: None,
        }
    }

    /// The default prior: no twist, the blade's default coning.
    pub fn default_prior(&self) -> Prior {
        Prior::new(0.0, self.coning.solar_pressure_pa)
    }

    pub(super) fn coning_for(&self, pressure: f64) -> Coning {
        Coning {
            solar_pressure_pa: pressure,
            ..self.coning
        }
    }

    /// The projected edge point at span r for the parameters.
    pub(super) fn edge_px(&self, edge: Edge, r: f64, p: &Params) -> Option<Point2<f64>> {
        self.edge_px_with(&self.camera.projector(), edge, r, p)
    }

    /// [`Measurer::edge_px`] through a projector made once (for many points).
    pub(super) fn edge_px_with(
        &self,
        projector: &BladeProjector<'_>,
        edge: Edge,
        r: f64,
        p: &Params,
    ) -> Option<Point2<f64>> {
        let (coning, s, theta) = self.edge_section(edge, r, p);
        projector
            .pixel_unbounded(&coning.section_point(r, s, theta))
            .ok()
    }

    /// Where the model's edge lies in the section at span r for the parameters: the coning, the
    /// edge's chordwise coordinate (the half chord less the scallop's inset, signed by the edge)
    /// and the section's twist ([`Params::twist_at`]).
    fn edge_section(&self, edge: Edge, r: f64, p: &Params) -> (Coning, f64, f64) {
        let theta = p.twist_at(r - self.station_m);
        let half = self.chord_m / 2.0
            - scallop_inset_m(self.config.rung_spacing_m, self.config.edge_scallop_m, r);
        (self.coning_for(p.pressure), edge.sign() * half, theta)
    }

    /// [`Measurer::edge_px_with`] and the point's motion (px) per unit step of the fit's twist and
    /// of its pressure (`PRESSURE_SCALE` Pa), from the section's and the projection's analytic
    /// derivatives (the same pixel as `edge_px_with`).
    pub(super) fn edge_px_with_motion(
        &self,
        projector: &BladeProjector<'_>,
        edge: Edge,
        r: f64,
        p: &Params,
    ) -> Option<(Point2<f64>, [Vector2<f64>; 2])> {
        let (coning, s, theta) = self.edge_section(edge, r, p);
        let (point, per_theta, per_pa) = coning.section_point_with_derivatives(r, s, theta);
        projector
            .pixel_with_motions(&point, &[per_theta, per_pa * PRESSURE_SCALE])
            .ok()
    }

    /// The span step (m) of the edge's image direction and speed at the station: 0.5 m of the
    /// thesis's 200 m blade, the same share of any other (2.2 mm of the lab's 0.88 m one).
    pub(super) fn fd_step_m(&self) -> f64 {
        self.coning.span_m / 400.0
    }

    /// The span distance (m) that moves the station's edge point `px` pixels along the image edge
    /// (the edge's image speed varies ~1/r^2 along the span), clamped to the blade.
    pub(super) fn span_for_px(&self, edge: Edge, p: &Params, px: f64) -> f64 {
        let speed = match (
            self.edge_px(edge, self.station_m - self.fd_step_m(), p),
            self.edge_px(edge, self.station_m + self.fd_step_m(), p),
        ) {
            // px per metre of span (the step is 1 m in all on the thesis's blade: exact there).
            (Some(a), Some(b)) => (b - a).norm() / (2.0 * self.fd_step_m()),
            _ => 1.0,
        };
        (px / speed.max(1e-3)).min(self.coning.span_m)
    }

    /// The sampled half-length along an edge (px): `window_half_px`, or less where that would span
    /// more than `window_half_span_m` of blade.
    pub(super) fn window_px(&self, edge: Edge, p: &Params) -> f64 {
        let px_per_m = self.config.window_half_px
            / self
                .span_for_px(edge, p, self.config.window_half_px)
                .max(1e-9);
        self.config
            .window_half_px
            .min(self.config.window_half_span_m * px_per_m)
            .max(8.0)
    }

    /// Spans from r_s - half to r_s + half, clamped inside the blade (and in front of the camera).
    pub(super) fn span_samples(&self, half: f64, n: usize) -> Vec<f64> {
        let lo = (self.station_m - half).max(self.fd_step_m());
        let hi = (self.station_m + half).min(self.coning.span_m);
        (0..=n)
            .map(|k| lo + (hi - lo) * k as f64 / n as f64)
            .collect()
    }

    /// Predicted station point and unit image tangent of an edge (toward increasing span).
    pub(super) fn edge_frame(&self, edge: Edge, p: &Params) -> Option<(Point2<f64>, Vector2<f64>)> {
        let q0 = self.edge_px(edge, self.station_m, p)?;
        let a = self.edge_px(edge, self.station_m - self.fd_step_m(), p)?;
        let b = self.edge_px(edge, self.station_m + self.fd_step_m(), p)?;
        let t = b - a;
        let n = t.norm();
        (n > 0.0 && n.is_finite()).then(|| (q0, t / n))
    }

    /// The largest displacement (px) of either predicted edge between two parameter sets, at the
    /// station and the ends of the sampled windows.
    pub(super) fn largest_edge_shift_px(&self, a: &Params, b: &Params) -> f64 {
        let mut worst: f64 = 0.0;
        for edge in Edge::BOTH {
            let half = self.span_for_px(edge, a, self.window_px(edge, a));
            for r in [self.station_m - half, self.station_m, self.station_m + half] {
                match (self.edge_px(edge, r, a), self.edge_px(edge, r, b)) {
                    (Some(p), Some(q)) => worst = worst.max((p - q).norm()),
                    _ => return f64::INFINITY,
                }
            }
        }
        worst
    }

    /// The unit normal to an edge's profile line through `q0` along `tangent`, pointing away from
    /// the other edge (out of the blade).
    pub(super) fn outward_normal(
        &self,
        edge: Edge,
        q0: Point2<f64>,
        tangent: Vector2<f64>,
        params: &Params,
    ) -> Vector2<f64> {
        let other = self.edge_px(edge.other(), self.station_m, params);
        let normal = Vector2::new(-tangent.y, tangent.x);
        match other {
            Some(o) if normal.dot(&(q0 - o)) < 0.0 => -normal,
            _ => normal,
        }
    }
}
