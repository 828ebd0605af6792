//! The camera's attitude on its mount from the star field (issue 25, item 1's stretch): the
//! stars' directions in the blade frame N are known on board (a catalog, the vehicle's attitude
//! and the root's angle), so where the camera sees them gives the camera's rotation from N - its
//! roll, yaw and tilt - without a reference frame of a known twist (`calibrate::mount`).
//!
//! Each catalog star is looked for within `search_px` of where the nominal camera puts it: the
//! brightest pixel there, if it stands `MIN_PEAK_SIGMAS` above the read noise, and the
//! background-subtracted centroid of the 5 x 5 pixels around it. The mount is first turned so
//! the stars move by their median offset (robust to a window that caught another star), then
//! Gauss-Newton over (roll, yaw, tilt) moves the predicted pixels onto the centroids (every star
//! a direction at infinity, so the camera's offset does not enter), over the stars within 8, 3,
//! then 1 px of the last fit.
//! The covariance is the centroids' scatter through the fit. A principal point off by d px is a
//! yaw of atan(d / fx) to the stars as to the blade (the same pixel-to-direction map), so the
//! yaw found carries it, which is what the twist needs.

use nalgebra::{Matrix3, Point2, Vector3};
use serde::Serialize;

use crate::camera::MountedCamera;
use crate::render::starfield::{star_pixel, Star};
use crate::render::Frame;

/// A star's brightest pixel must stand this many read-noise sigmas above the dark level.
pub const MIN_PEAK_SIGMAS: f64 = 8.0;

/// The gates (px) of the fit's passes: stars farther than each from the last fit's prediction
/// are left out of the next (a window that held another star, a hot pixel).
const GATES_PX: [f64; 3] = [8.0, 3.0, 1.0];

/// The fewest stars for an attitude (three parameters, with redundancy to see the scatter).
pub const MIN_STARS: usize = 5;

/// The camera's attitude found from the stars.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StarAttitude {
    /// The mount's roll (rad).
    pub roll_rad: f64,
    /// Its yaw (rad).
    pub yaw_rad: f64,
    /// Its tilt (rad).
    pub tilt_rad: f64,
    /// One standard deviation of each (rad): roll, yaw, tilt.
    pub sigma_rad: [f64; 3],
    /// Stars found and used.
    pub stars_used: usize,
    /// Catalog stars in the frame that were looked for.
    pub stars_sought: usize,
    /// RMS of the centroids about the fitted projection (px).
    pub rms_px: f64,
}

/// Why no attitude.
#[derive(Debug, Clone, PartialEq, Serialize, thiserror::Error)]
pub enum StarFailure {
    /// Too few stars found.
    #[error("{found} of {sought} catalog stars found in the frame; at least {needed} are needed")]
    TooFewStars {
        /// Found.
        found: usize,
        /// Looked for.
        sought: usize,
        /// Needed.
        needed: usize,
    },
    /// The frame is not the camera's size.
    #[error(
        "the frame is {width} x {height}, the camera's is {expected_width} x {expected_height}"
    )]
    WrongSize {
        /// Frame width.
        width: u32,
        /// Frame height.
        height: u32,
        /// The camera's width.
        expected_width: u32,
        /// The camera's height.
        expected_height: u32,
    },
    /// The normal equations are singular (the stars lie on one point or a line).
    #[error("the stars found do not determine roll, yaw and tilt")]
    Singular,
}

impl StarFailure {
    /// A frame of the wrong size is the user's; too few stars or a degenerate set, the frame's.
    pub fn kind(&self) -> crate::validate::ErrorKind {
        match self {
            Self::WrongSize { .. } => crate::validate::ErrorKind::UserInput,
            _ => crate::validate::ErrorKind::Run,
        }
    }
}

/// The stars' centroids in `frame`: for each catalog star in view, its centroid (px) when found
/// within `search_px` of where `camera` predicts it.
fn centroids(
    frame: &Frame,
    camera: &MountedCamera,
    stars: &[Star],
    search_px: f64,
) -> (usize, Vec<(Star, Point2<f64>)>) {
    let (w, h) = frame.dimensions();
    let data = frame.as_raw();
    let (dark, noise) = dark_level(frame);
    let at = |u: i64, v: i64| f64::from(data[(v * i64::from(w) + u) as usize]) - dark;
    let mut sought = 0;
    let mut found = Vec::new();
    for star in stars {
        let Some(p) = star_pixel(camera, star) else {
            continue;
        };
        let reach = search_px.ceil() as i64;
        let (cu, cv) = (p.x.round() as i64, p.y.round() as i64);
        if cu - 2 < 0 || cv - 2 < 0 || cu + 2 >= i64::from(w) || cv + 2 >= i64::from(h) {
            continue;
        }
        sought += 1;
        let (mut best, mut peak) = ((cu, cv), f64::NEG_INFINITY);
        for v in (cv - reach).max(2)..=(cv + reach).min(i64::from(h) - 3) {
            for u in (cu - reach).max(2)..=(cu + reach).min(i64::from(w) - 3) {
                let value = at(u, v);
                if value > peak {
                    (best, peak) = ((u, v), value);
                }
            }
        }
        if peak < MIN_PEAK_SIGMAS * noise {
            continue;
        }
        let (mut sum, mut su, mut sv) = (0.0, 0.0, 0.0);
        for dv in -2..=2 {
            for du in -2..=2 {
                let value = at(best.0 + du, best.1 + dv);
                sum += value;
                su += value * (best.0 + du) as f64;
                sv += value * (best.1 + dv) as f64;
            }
        }
        if sum > 0.0 {
            found.push((*star, Point2::new(su / sum, sv / sum)));
        }
    }
    (sought, found)
}

/// The frame's dark level and read noise (DN): the median and the scaled median absolute
/// deviation of every 97th pixel (a star field is almost all dark sky).
fn dark_level(frame: &Frame) -> (f64, f64) {
    let mut sample: Vec<f64> = frame
        .as_raw()
        .iter()
        .step_by(97)
        .map(|&v| f64::from(v))
        .collect();
    let median = crate::measure::sample::median(&mut sample);
    let mut dev: Vec<f64> = sample.iter().map(|v| (v - median).abs()).collect();
    let mad = crate::measure::sample::median(&mut dev);
    (median, (1.4826 * mad).max(0.5))
}

/// The camera's roll, yaw and tilt from the stars of `catalog` seen in `frame`, starting from
/// `camera`'s mount and searching `search_px` around each predicted star.
pub fn attitude_from_stars(
    frame: &Frame,
    camera: &MountedCamera,
    catalog: &[Star],
    search_px: f64,
) -> Result<StarAttitude, StarFailure> {
    let (w, h) = frame.dimensions();
    if (w, h) != (camera.model.width_px, camera.model.height_px) {
        return Err(StarFailure::WrongSize {
            width: w,
            height: h,
            expected_width: camera.model.width_px,
            expected_height: camera.model.height_px,
        });
    }
    let (sought, found) = centroids(frame, camera, catalog, search_px);
    let mut x = Vector3::new(
        camera.mount.roll_rad,
        camera.mount.yaw_rad,
        camera.mount.tilt_rad,
    );
    let with = |x: &Vector3<f64>| {
        let mut c = camera.clone();
        c.mount.roll_rad = x[0];
        c.mount.yaw_rad = x[1];
        c.mount.tilt_rad = x[2];
        c
    };
    if found.len() < MIN_STARS {
        return Err(StarFailure::TooFewStars {
            found: found.len(),
            sought,
            needed: MIN_STARS,
        });
    }
    // A start that is robust to a window holding another star: the mount turned so the stars
    // move by their median offset (a yaw and a tilt), one step.
    let start = with(&x);
    let offsets: Vec<nalgebra::Vector2<f64>> = found
        .iter()
        .filter_map(|(s, q)| star_pixel(&start, s).map(|p| q - p))
        .collect();
    let (mut du, mut dv): (Vec<f64>, Vec<f64>) = offsets.iter().map(|d| (d.x, d.y)).unzip();
    let shift = nalgebra::Vector2::new(
        crate::measure::sample::median(&mut du),
        crate::measure::sample::median(&mut dv),
    );
    let (jtj, jtr, _) = normal_equations(&found, &with, &x, Some(shift));
    x += jtj.try_inverse().ok_or(StarFailure::Singular)? * jtr;
    // Then the fit over the stars within a narrowing gate of it (px).
    let mut used = Vec::new();
    let (mut rms_px, mut cov) = (f64::NAN, Matrix3::zeros());
    for gate in GATES_PX {
        let c = with(&x);
        used = found
            .iter()
            .filter(|(s, q)| star_pixel(&c, s).is_some_and(|p| (p - q).norm() <= gate))
            .copied()
            .collect::<Vec<_>>();
        if used.len() < MIN_STARS {
            return Err(StarFailure::TooFewStars {
                found: used.len(),
                sought,
                needed: MIN_STARS,
            });
        }
        for _ in 0..8 {
            let (jtj, jtr, ss) = normal_equations(&used, &with, &x, None);
            let inv = jtj.try_inverse().ok_or(StarFailure::Singular)?;
            let step = inv * jtr;
            x += step;
            let dof = (2 * used.len()).saturating_sub(3).max(1) as f64;
            rms_px = (ss / (2 * used.len()) as f64).sqrt();
            cov = inv * (ss / dof);
            if step.amax() < 1e-12 {
                break;
            }
        }
    }
    let found = used;
    Ok(StarAttitude {
        roll_rad: x[0],
        yaw_rad: x[1],
        tilt_rad: x[2],
        sigma_rad: [cov[(0, 0)].sqrt(), cov[(1, 1)].sqrt(), cov[(2, 2)].sqrt()],
        stars_used: found.len(),
        stars_sought: sought,
        rms_px,
    })
}

/// J^T J, J^T r and r^T r of the stars' pixel residuals (found - predicted, or `shift` for
/// every star) at attitude `x`, the Jacobian by central differences (1e-7 rad).
fn normal_equations(
    found: &[(Star, Point2<f64>)],
    with: &impl Fn(&Vector3<f64>) -> MountedCamera,
    x: &Vector3<f64>,
    shift: Option<nalgebra::Vector2<f64>>,
) -> (Matrix3<f64>, Vector3<f64>, f64) {
    const H: f64 = 1e-7;
    let base = with(x);
    let shifted: Vec<(MountedCamera, MountedCamera)> = (0..3)
        .map(|k| {
            let (mut a, mut b) = (*x, *x);
            a[k] += H;
            b[k] -= H;
            (with(&a), with(&b))
        })
        .collect();
    let (mut jtj, mut jtr, mut ss) = (Matrix3::zeros(), Vector3::zeros(), 0.0);
    for (star, q) in found {
        let Some(p) = star_pixel(&base, star) else {
            continue;
        };
        let r = shift.unwrap_or(q - p);
        let mut j = nalgebra::Matrix2x3::zeros();
        for (k, (a, b)) in shifted.iter().enumerate() {
            if let (Some(pa), Some(pb)) = (star_pixel(a, star), star_pixel(b, star)) {
                let d = (pa - pb) / (2.0 * H);
                j[(0, k)] = d.x;
                j[(1, k)] = d.y;
            }
        }
        jtj += j.transpose() * j;
        jtr += j.transpose() * r;
        ss += r.norm_squared();
    }
    (jtj, jtr, ss)
}
