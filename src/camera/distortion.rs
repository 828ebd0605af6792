//! OpenCV's radial-tangential lens distortion model: the coefficients, the distortion of
//! normalised image coordinates, its derivative and its inverse.

use nalgebra::{Matrix2, Point2};
use serde::{Deserialize, Serialize};

/// OpenCV's radial-tangential lens distortion coefficients (dimensionless). All zero: ideal pinhole.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Distortion {
    /// Radial, r^2.
    pub k1: f64,
    /// Radial, r^4.
    pub k2: f64,
    /// Tangential.
    pub p1: f64,
    /// Tangential.
    pub p2: f64,
    /// Radial, r^6.
    pub k3: f64,
}

impl Distortion {
    /// The coefficients in OpenCV's order (k1, k2, p1, p2, k3).
    pub fn to_opencv(&self) -> [f64; 5] {
        [self.k1, self.k2, self.p1, self.p2, self.k3]
    }

    /// From coefficients in OpenCV's order; missing ones are zero, any beyond five ignored (the
    /// caller refuses a longer model it cannot represent).
    pub fn from_opencv(c: &[f64]) -> Self {
        let get = |i: usize| c.get(i).copied().unwrap_or(0.0);
        Self {
            k1: get(0),
            k2: get(1),
            p1: get(2),
            p2: get(3),
            k3: get(4),
        }
    }

    /// True when every coefficient is zero.
    pub fn is_zero(&self) -> bool {
        *self == Self::default()
    }

    /// Apply distortion to normalised image coordinates (x/z, y/z).
    #[inline]
    pub fn distort(&self, normalised: Point2<f64>) -> Point2<f64> {
        let (x, y) = (normalised.x, normalised.y);
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        Point2::new(
            x * radial + 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x),
            y * radial + self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y,
        )
    }

    /// The derivative of [`Distortion::distort`] at `normalised`: rows (x_d, y_d), columns (x, y).
    #[inline]
    pub fn jacobian(&self, normalised: Point2<f64>) -> Matrix2<f64> {
        let (x, y) = (normalised.x, normalised.y);
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        // d radial / d r2.
        let slope = self.k1 + r2 * (2.0 * self.k2 + 3.0 * r2 * self.k3);
        let cross = 2.0 * x * y * slope + 2.0 * self.p1 * x + 2.0 * self.p2 * y;
        Matrix2::new(
            radial + 2.0 * x * x * slope + 2.0 * self.p1 * y + 6.0 * self.p2 * x,
            cross,
            cross,
            radial + 2.0 * y * y * slope + 6.0 * self.p1 * y + 2.0 * self.p2 * x,
        )
    }

    /// Invert [`Distortion::distort`] by fixed-point iteration (as OpenCV's `undistortPoints`).
    pub fn undistort(&self, distorted: Point2<f64>) -> Point2<f64> {
        if self.is_zero() {
            return distorted;
        }
        let (xd, yd) = (distorted.x, distorted.y);
        let (mut x, mut y) = (xd, yd);
        for _ in 0..50 {
            let r2 = x * x + y * y;
            let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
            let dx = 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x);
            let dy = self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y;
            let (nx, ny) = ((xd - dx) / radial, (yd - dy) / radial);
            let done = (nx - x).abs() < 1e-15 && (ny - y).abs() < 1e-15;
            x = nx;
            y = ny;
            if done {
                break;
            }
        }
        Point2::new(x, y)
    }
}
