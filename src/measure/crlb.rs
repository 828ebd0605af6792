//! The resolution limit (issue 25, item 6): the Cramer-Rao lower bound of the differential twist
//! at the station from the frame's own signal, blur and noise model.
//!
//! The noiseless, blurred signal `S_p(theta)` of every pixel p the measurement reads (within 6 px
//! of either edge over the edge fit's span, [`super::model::Measurer::read_band`]) is rendered at the parameters the measurement
//! fits - the station's twist, its span gradient, curvature and third derivative, and the coning's
//! solar pressure - and at each parameter stepped either way; central differences give the
//! Jacobian `J_pk = dS_p / dtheta_k`. With the sensor's noise model (Gaussian, variance
//! `S / gain + read^2 + 1/12` for the shot noise, the read noise and the 1 DN rounding), the Fisher
//! information is `F = J^T W J` (`W = diag(1 / variance)`), and the bound on the twist with the
//! other four as nuisance is `sqrt((F^-1)_00)`; with them known, `1 / sqrt(F_00)`. No estimator
//! that reads the same pixels and is unbiased does better.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::reads::ReadBand;
use super::types::twist_basis;
use crate::camera::MountedCamera;
use crate::geometry::DeformedBlade;
use crate::render::{Renderer, Scene};

/// The bound.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TwistBound {
    /// The twist's bound with the other fitted parameters as nuisance (rad).
    pub sigma_rad: f64,
    /// The bound with the other parameters known (rad).
    pub sigma_known_shape_rad: f64,
    /// Pixels in the windows.
    pub pixels: usize,
}

/// Steps of the five parameters: twist (rad), gradient (rad/m), curvature (rad/m^2), third
/// derivative (rad/m^3), pressure (Pa). Small against the parameters' own scales and large against
/// the renderer's rounding (its coverage is exact in double precision).
const STEPS: [f64; 5] = [1e-4, 1e-5, 1e-6, 1e-7, 1e-8];

/// The bound for `blade` seen by `camera` in `scene` (its sensor's noise model), over the pixels
/// `band` reads; `None` when the blade leaves them dark or the information is singular.
pub fn twist_bound(
    camera: &MountedCamera,
    blade: &DeformedBlade,
    scene: &Scene,
    station_m: f64,
    band: &ReadBand,
) -> Option<TwistBound> {
    let pixels = band.count();
    if pixels == 0 {
        return None;
    }
    let mut renderer = Renderer::new();
    let mut render = |b: &DeformedBlade| {
        let mut out = Vec::new();
        renderer.signal_within(camera, b, scene, station_m, &band.rects, &mut out);
        out.into_iter()
            .zip(&band.read)
            .filter_map(|(s, &read)| read.then_some(s))
            .collect::<Vec<f64>>()
    };
    let base = render(blade);
    let mut perturbed = |k: usize, h: f64| {
        let mut b = blade.clone();
        if k < 4 {
            for (t, r) in b.twist_rad.iter_mut().zip(&blade.rung_span_m) {
                *t += h * twist_basis(r - station_m)[k];
            }
        } else {
            b.coning.solar_pressure_pa += h;
        }
        render(&b)
    };
    let mut jac = DMatrix::<f64>::zeros(pixels, STEPS.len());
    for (k, h) in STEPS.iter().enumerate() {
        let (plus, minus) = (perturbed(k, *h), perturbed(k, -*h));
        for i in 0..pixels {
            jac[(i, k)] = (plus[i] - minus[i]) / (2.0 * h);
        }
    }
    if base.iter().all(|&s| s == 0.0) {
        return None;
    }
    let sensor = scene.sensor;
    let weight = DVector::from_iterator(
        pixels,
        base.iter().map(|&s| {
            1.0 / (s.max(0.0) / sensor.gain_e_per_dn + sensor.read_noise_dn.powi(2) + 1.0 / 12.0)
        }),
    );
    let weighted = DMatrix::from_fn(pixels, STEPS.len(), |i, k| jac[(i, k)] * weight[i]);
    let fisher = jac.transpose() * weighted;
    if fisher[(0, 0)].is_nan() || fisher[(0, 0)] <= 0.0 {
        return None;
    }
    let inverse = fisher.clone().try_inverse()?;
    let var = inverse[(0, 0)];
    (var.is_finite() && var > 0.0).then(|| TwistBound {
        sigma_rad: var.sqrt(),
        sigma_known_shape_rad: fisher[(0, 0)].sqrt().recip(),
        pixels,
    })
}
