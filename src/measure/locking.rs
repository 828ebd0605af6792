//! The edge locator's pixel-phase bias ("locking"), predicted from the pixels' physics and
//! removed from the twist.
//!
//! A sharp edge is undersampled: where it crosses the pixel grid moves the located point by up to
//! ~0.1 px at the default blur (the first harmonic of the bias against the crossing's phase is
//! 0.05-0.095 px in the renderer's frames, and a blurred step integrated over each pixel gives the
//! same). Along a long window that crosses many phases the bias averages out of the twist; on the
//! far stations' short windows (+/-7-10 px), on an edge running along the pixel rows, it does
//! not, and it is several times the noise there (docs/validation/measurement.md, "Honest uncertainty").
//!
//! The correction relocates each edge point on a synthetic profile: the same sample positions
//! through pixels whose values are a straight step through the point, along its edge's normal,
//! blurred by a Gaussian and integrated over each pixel's square (closed form,
//! [`pixel_fraction`]); the located minus the true position is the point's bias, and the twist
//! moves by the least-squares influence of those biases. The blur is the lens's that gives the
//! measured profile width ([`lens_for_blur`]). About 0.35 ms a frame; off for the closed loop's
//! measurer, whose station is where the two edges' locking cancels.

use nalgebra::{Point2, Vector2};

use super::edges::{gaussian_peak, quartile_width, PEAK_HALF_SAMPLES};
use super::model::Measurer;
use super::sigma::{PeakSamples, SampledEdge};
use super::types::PROFILE_STEP_PX;

impl Measurer {
    /// The twist's change (rad) that removes the locator's pixel-phase bias from the fit of the
    /// points of `edges` (leading, trailing: the fit's residual order), given their shares of the
    /// twist, `influence` (`noise::twist_influence`), for profiles of measured blur `blur_px`.
    /// None when the shares are not the points' or a synthetic profile holds no peak.
    pub(super) fn locking_correction(
        &self,
        edges: &[SampledEdge<'_>; 2],
        influence: &[f64],
        blur_px: f64,
    ) -> Option<f64> {
        self.locking_correction_for(edges, influence, blur_px, PixelModel::Box)
    }

    /// [`Measurer::locking_correction`] for pixels of the given model.
    pub(super) fn locking_correction_for(
        &self,
        edges: &[SampledEdge<'_>; 2],
        influence: &[f64],
        blur_px: f64,
        pixel: PixelModel,
    ) -> Option<f64> {
        if influence.len() != edges[0].points.len() + edges[1].points.len() {
            return None;
        }
        let footprint = pixel.footprint();
        let lens = lens_for_blur_with(self.config.profile_half_px, blur_px, footprint)?;
        let mut shares = influence.iter();
        let mut correction = 0.0;
        for edge in edges {
            // A residual is the point's distance from the model curve signed toward the curve's
            // left (its nodes run tipward, as the points do along their profile line): `side`
            // says whether that is the outward normal's way.
            let (first, last) = (edge.points.first()?, edge.points.last()?);
            let run = last - first;
            let side = Vector2::new(-run.y, run.x).dot(&edge.normal).signum();
            let step = StepTable::new(edge.normal * footprint, lens);
            for p in edge.points {
                let influence = *shares.next()?;
                let bias = self.point_bias(edge.origin, edge.normal, p, &step)?;
                // The point without its bias moves its residual by -side * bias, and the
                // least-squares twist by minus its influence times that.
                correction += side * influence * bias;
            }
        }
        correction.is_finite().then_some(correction)
    }

    /// The locator's bias (px along `normal`) at the edge point `p` of a profile line from
    /// `origin`: a straight step through `p` sampled at the real profile's positions (the 2 H + 3
    /// around its peak, H = `PEAK_HALF_SAMPLES`), the pixels' values from `step`, located by the
    /// same peak fit.
    fn point_bias(
        &self,
        origin: Point2<f64>,
        normal: Vector2<f64>,
        p: &Point2<f64>,
        step: &StepTable,
    ) -> Option<f64> {
        const H: usize = PEAK_HALF_SAMPLES;
        const N: usize = 2 * H + 3;
        let PeakSamples {
            centre_px: c,
            along,
            start,
            ..
        } = PeakSamples::new(origin, normal, p, self.config.profile_half_px);
        let pixel = |x: f64, y: f64| step.at((Point2::new(x, y) - p).dot(&normal));
        let mut profile = [0.0; N];
        for (j, v) in profile.iter_mut().enumerate() {
            let q = c + normal * (start + PROFILE_STEP_PX * j as f64);
            let (x, y) = (q.x.floor(), q.y.floor());
            let (fx, fy) = (q.x - x, q.y - y);
            *v = (1.0 - fy) * ((1.0 - fx) * pixel(x, y) + fx * pixel(x + 1.0, y))
                + fy * ((1.0 - fx) * pixel(x, y + 1.0) + fx * pixel(x + 1.0, y + 1.0));
        }
        // The blade's side is lit (the gradient along the step, as `edges::profile_gradient`
        // takes it for a lit blade).
        let mut grad = [0.0; N];
        for i in 1..N - 1 {
            grad[i] = -(profile[i + 1] - profile[i - 1]) / (2.0 * PROFILE_STEP_PX);
        }
        let offset = gaussian_peak(&grad, |i| grad[i].ln(), H + 1, H)?;
        Some(start + PROFILE_STEP_PX * ((H + 1) as f64 + offset) - along)
    }
}

/// What a pixel integrates: the measurement's model is a box (the pixel's square, as the
/// renderer's exact coverage); a point (all the blur in a Gaussian response: a path tracer's
/// Gaussian-like reconstruction filter, a sensor's charge diffusion) is the other end of what a
/// pixel can be, which `measure::systematic` compares it with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PixelModel {
    /// The pixel's square.
    Box,
    /// A point: the response is the Gaussian alone.
    Point,
}

impl PixelModel {
    /// The pixel's side (px) in [`pixel_fraction`]'s footprint.
    fn footprint(self) -> f64 {
        match self {
            Self::Box => 1.0,
            Self::Point => 0.0,
        }
    }
}

/// [`pixel_fraction`] tabulated against the distance for one edge direction and blur, every
/// 0.025 px over +/-`REACH_PX`, read through a cubic (Catmull-Rom) between the entries: a pixel's
/// value for a few multiplications instead of 8 transcendental functions. The cubic's error at
/// this spacing is below 1e-6 of the step for blurs from 0.3 px (unit test).
struct StepTable {
    values: Vec<f64>,
}

/// How far from the step (px) the table reaches: the profile's 1.75 px either side of the peak
/// and a bilinear sample's next pixel along a diagonal.
const REACH_PX: f64 = 3.5;

/// The table's spacing (px).
const TABLE_STEP_PX: f64 = 0.025;

impl StepTable {
    fn new(normal: Vector2<f64>, lens_px: f64) -> Self {
        let n = (2.0 * REACH_PX / TABLE_STEP_PX).round() as usize + 3;
        let values = (0..n)
            .map(|i| {
                let d = -REACH_PX + TABLE_STEP_PX * (i as f64 - 1.0);
                pixel_fraction(d, normal.x.abs(), normal.y.abs(), lens_px)
            })
            .collect();
        Self { values }
    }

    /// The lit fraction at distance `d` (px beyond the step); 1 and 0 beyond the table's reach
    /// (and 1 for a distance that is not a number).
    fn at(&self, d: f64) -> f64 {
        let u = (d + REACH_PX) / TABLE_STEP_PX + 1.0;
        let i = u.floor();
        if i.is_nan() || i < 1.0 {
            return 1.0;
        }
        let i = i as usize;
        if i + 2 >= self.values.len() {
            return 0.0;
        }
        let t = u - i as f64;
        let (p0, p1, p2, p3) = (
            self.values[i - 1],
            self.values[i],
            self.values[i + 1],
            self.values[i + 2],
        );
        p1 + 0.5
            * t
            * (p2 - p0
                + t * (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3 + t * (3.0 * (p1 - p2) + p3 - p0)))
    }
}

/// The lit fraction of a pixel whose centre lies `d` px beyond a straight step (positive on the
/// dark side, along the step's unit normal), the step blurred by a Gaussian of `sigma` px and
/// integrated over the pixel's square: the mean of `Q((d + s) / sigma)` over `s = n . u` for `u`
/// uniform on the square, whose distribution is the convolution of two boxes `|n_x|` and `|n_y|`
/// wide (a trapezoid). In closed form through the second antiderivative of `Q`.
pub fn pixel_fraction(d: f64, footprint_x: f64, footprint_y: f64, sigma: f64) -> f64 {
    let (a, b) = (footprint_x.max(footprint_y), footprint_x.min(footprint_y));
    if a < 1e-9 {
        // A point pixel: the blurred step itself.
        return normal_parts(d / sigma).0;
    }
    if b < 1e-6 {
        // One box: the edge runs along the pixel grid.
        return (antiderivative(d + 0.5 * a, sigma) - antiderivative(d - 0.5 * a, sigma)) / a;
    }
    let f2 = |x: f64| second_antiderivative(x, sigma);
    (f2(d + 0.5 * (a + b)) - f2(d + 0.5 * (a - b)) - f2(d - 0.5 * (a - b)) + f2(d - 0.5 * (a + b)))
        / (a * b)
}

/// `Q(z)`, `Phi(z)` and `phi(z)` of the standard normal.
fn normal_parts(z: f64) -> (f64, f64, f64) {
    let q = 0.5 * libm::erfc(z / std::f64::consts::SQRT_2);
    (
        q,
        1.0 - q,
        (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt(),
    )
}

/// An antiderivative of `Q(x / sigma)`: `sigma (z Q(z) - phi(z))`, `z = x / sigma`.
fn antiderivative(x: f64, sigma: f64) -> f64 {
    let z = x / sigma;
    let (q, _, phi) = normal_parts(z);
    sigma * (z * q - phi)
}

/// A second antiderivative of `Q(x / sigma)`: `sigma^2 / 2 (z^2 Q - Phi - z phi)`.
fn second_antiderivative(x: f64, sigma: f64) -> f64 {
    let z = x / sigma;
    let (q, cdf, phi) = normal_parts(z);
    0.5 * sigma * sigma * (z * z * q - cdf - z * phi)
}

/// The lens blur (Gaussian sigma, px) whose step, integrated over the pixels and sampled like
/// `edge_points` (0.25 px over +/-`half_px`, linear between pixels, an edge along the pixel
/// columns a quarter pixel off a pixel centre), has the measured blur `blur_px` (its quartile
/// width / 1.349, `Quality::blur_sigma_px`): bisection over 0.05-3 px to 5e-5 px. None when the blur is not
/// finite or no lens in the range gives it.
pub fn lens_for_blur(half_px: f64, blur_px: f64) -> Option<f64> {
    lens_for_blur_with(half_px, blur_px, 1.0)
}

/// [`lens_for_blur`] for square pixels of side `footprint` px (0: a point pixel, where the lens
/// alone gives the blur).
pub fn lens_for_blur_with(half_px: f64, blur_px: f64, footprint: f64) -> Option<f64> {
    if !blur_px.is_finite() {
        return None;
    }
    let n = (2.0 * half_px / PROFILE_STEP_PX).round() as usize + 1;
    let edge = 0.25;
    // The pixels the profile reads, from the one left of its first sample.
    let first = (edge - half_px).floor();
    let pixels = (half_px * 2.0).ceil() as usize + 3;
    let width = |lens: f64| {
        let values: Vec<f64> = (0..pixels)
            .map(|k| pixel_fraction(first + k as f64 - edge, footprint, 0.0, lens))
            .collect();
        let profile: Vec<f64> = (0..n)
            .map(|i| {
                let x = edge - half_px + PROFILE_STEP_PX * i as f64;
                let (x0, f) = (x.floor(), x - x.floor());
                let k = (x0 - first) as usize;
                (1.0 - f) * values[k] + f * values[k + 1]
            })
            .collect();
        quartile_width(&profile, n / 2, PROFILE_STEP_PX).map(|w| w / 1.349)
    };
    let (mut lo, mut hi) = (0.05f64, 3.0f64);
    if !(width(lo)? <= blur_px && width(hi)? >= blur_px) {
        return None;
    }
    for _ in 0..16 {
        let mid = 0.5 * (lo + hi);
        if width(mid)? > blur_px {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed-form lit fraction against a 200 x 200 midpoint integration over the pixel's
    /// square, oblique and along the grid, sharp and wide blurs, either side of the step: to 1e-5
    /// (the midpoint rule's error at 0.005 px cells).
    #[test]
    fn pixel_fraction_matches_a_numerical_integral() {
        for (angle, sigma) in [
            (0.0f64, 0.4),
            (17.0, 0.4),
            (45.0, 0.25),
            (71.0, 1.2),
            (90.0, 0.6),
        ] {
            let (nx, ny) = (angle.to_radians().cos(), angle.to_radians().sin());
            for d in [-1.3, -0.4, 0.0, 0.21, 0.9] {
                let mut sum = 0.0;
                let cells = 200;
                for i in 0..cells {
                    for j in 0..cells {
                        let u = (i as f64 + 0.5) / cells as f64 - 0.5;
                        let v = (j as f64 + 0.5) / cells as f64 - 0.5;
                        let (q, _, _) = normal_parts((d + nx * u + ny * v) / sigma);
                        sum += q;
                    }
                }
                let numeric = sum / (cells * cells) as f64;
                let closed = pixel_fraction(d, nx.abs(), ny.abs(), sigma);
                assert!(
                    (closed - numeric).abs() < 1e-5,
                    "{angle} {sigma} {d}: {closed} vs {numeric}"
                );
            }
        }
    }

    /// The table's cubic against the closed form between its entries, oblique and along the grid:
    /// within 2e-6 of the step for blurs of 0.3 px and more (measured 9e-7 at 0.3 px, 9e-8 at
    /// 1 px: a thousandth of a DN on the default 580 DN step, far below the sensor's 2 DN read
    /// noise); 1 and 0 beyond its reach.
    #[test]
    fn step_table_follows_the_closed_form() {
        for (angle, sigma) in [(3.0f64, 0.3), (30.0, 0.4), (62.0, 1.0)] {
            let normal = Vector2::new(angle.to_radians().cos(), angle.to_radians().sin());
            let table = StepTable::new(normal, sigma);
            let mut worst = 0.0f64;
            for k in 0..=2000 {
                let d = -3.2 + 6.4 * k as f64 / 2000.0 + 0.0031;
                let exact = pixel_fraction(d, normal.x.abs(), normal.y.abs(), sigma);
                worst = worst.max((table.at(d) - exact).abs());
            }
            assert!(worst < 2e-6, "{angle} {sigma}: {worst}");
            assert_eq!((table.at(-10.0), table.at(10.0)), (1.0, 0.0));
            assert_eq!(table.at(f64::NAN), 1.0);
        }
    }

    /// The lens for a measured blur inverts the blur of that lens's step, and a blur no lens gives
    /// is None.
    #[test]
    fn lens_for_blur_inverts_the_profile_width() {
        for lens in [0.3, 0.4, 0.8, 1.5] {
            let n = 49;
            let profile: Vec<f64> = (0..n)
                .map(|i| {
                    let x = 0.25 - 6.0 + 0.25 * i as f64;
                    let (x0, f) = (x.floor(), x - x.floor());
                    let at = |i: f64| pixel_fraction(i - 0.25, 1.0, 0.0, lens);
                    (1.0 - f) * at(x0) + f * at(x0 + 1.0)
                })
                .collect();
            let blur = quartile_width(&profile, n / 2, 0.25).expect("width") / 1.349;
            let back = lens_for_blur(6.0, blur).expect("lens");
            assert!((back - lens).abs() < 1e-4, "{lens}: {back}");
        }
        assert!(lens_for_blur(6.0, 0.01).is_none());
        assert!(lens_for_blur(6.0, f64::NAN).is_none());
    }
}
