//! A star field through the camera (issue 25, item 1's stretch): stars at infinity, their
//! directions in the blade frame N (known on board from the vehicle's attitude, a star catalog and
//! the root's angle), drawn where the mounted camera sees them. Unlike the scene's decorative
//! stars (`Scene::stars`, seeded pixel positions), these move with the camera's attitude, so a
//! frame of them tells the mount's roll, yaw and tilt (`calibrate::stars`).

use nalgebra::{Point2, Vector3};
use serde::{Deserialize, Serialize};

use super::frame::Frame;
use super::noise::Rng;
use super::scene::Scene;
use crate::camera::MountedCamera;

/// A star: its direction in the blade frame N (unit) and its signal (DN above dark, summed over
/// its image).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Star {
    /// Unit direction toward the star in N.
    pub direction_in_blade: [f64; 3],
    /// Total signal of its image (DN above dark).
    pub signal_dn: f64,
}

/// `count` stars spread uniformly over what `camera` sees (directions through uniformly drawn
/// pixels at least `margin_px` inside the frame), their total signals log-uniform over
/// `[min_dn, max_dn]`; the same for the same seed.
pub fn synthetic_catalog(
    camera: &MountedCamera,
    count: usize,
    margin_px: f64,
    (min_dn, max_dn): (f64, f64),
    seed: u64,
) -> Vec<Star> {
    let mut rng = Rng::new(seed ^ 0x57A2_F1E1_D000_0001);
    let (w, h) = (
        f64::from(camera.model.width_px),
        f64::from(camera.model.height_px),
    );
    (0..count)
        .map(|_| {
            let px = Point2::new(
                margin_px + (w - 1.0 - 2.0 * margin_px) * rng.uniform(),
                margin_px + (h - 1.0 - 2.0 * margin_px) * rng.uniform(),
            );
            let d = camera.ray_in_blade(&px).direction_in_blade.normalize();
            let signal_dn = min_dn * (max_dn / min_dn).powf(rng.uniform());
            Star {
                direction_in_blade: [d.x, d.y, d.z],
                signal_dn,
            }
        })
        .collect()
}

/// Where `camera` sees a star at infinity (px, distortion included); None behind it.
pub fn star_pixel(camera: &MountedCamera, star: &Star) -> Option<Point2<f64>> {
    let d = Vector3::from(star.direction_in_blade);
    let in_camera = camera.mount.camera_from_blade_rotation() * d;
    camera
        .model
        .project_unbounded(&nalgebra::Point3::from(in_camera))
        .ok()
}

/// A frame of the stars alone (the blade out of view, or the part of the frame it does not
/// cover): the dark level with the sensor's read and shot noise, each star a Gaussian of the
/// scene's PSF (at least 0.5 px) integrated over each pixel (keyed by `seed`).
pub fn render_star_frame(
    camera: &MountedCamera,
    stars: &[Star],
    scene: &Scene,
    seed: u64,
) -> Frame {
    let (w, h) = (camera.model.width_px, camera.model.height_px);
    let mut signal = vec![0.0f64; (w * h) as usize];
    let sigma = scene.psf_sigma_px.max(0.5);
    let reach = (4.0 * sigma).ceil() as i64 + 1;
    let cdf = |x: f64| 0.5 * (1.0 + libm::erf(x / (sigma * std::f64::consts::SQRT_2)));
    for star in stars {
        let Some(p) = star_pixel(camera, star) else {
            continue;
        };
        let (cu, cv) = (p.x.round() as i64, p.y.round() as i64);
        for v in cv - reach..=cv + reach {
            if v < 0 || v >= i64::from(h) {
                continue;
            }
            let fy = cdf(v as f64 + 0.5 - p.y) - cdf(v as f64 - 0.5 - p.y);
            for u in cu - reach..=cu + reach {
                if u < 0 || u >= i64::from(w) {
                    continue;
                }
                let fx = cdf(u as f64 + 0.5 - p.x) - cdf(u as f64 - 0.5 - p.x);
                signal[(v * i64::from(w) + u) as usize] += star.signal_dn * fx * fy;
            }
        }
    }
    let mut rng = Rng::new(seed ^ 0x57A2_F1E1_D000_0002);
    let sensor = scene.sensor;
    let data: Vec<u16> = signal
        .iter()
        .map(|&s| {
            if scene.noise {
                sensor.sample(s, &mut rng)
            } else {
                sensor.quantise(sensor.dark_offset_dn + s)
            }
        })
        .collect();
    Frame::from_raw(w, h, data).expect("the buffer is the frame's size")
}
