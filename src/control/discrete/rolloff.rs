//! The frame law's command roll-off: a cascade of `order` first-order lags `w / (s + w)` between
//! the frame law's held command u and the inner loop, `theta_cmd = theta_ref + F(s) u`. The
//! staircase a frame law holds at 1 Hz drives the blade's modes far above the design model's
//! band, which the model does not know and the sampling folds back; the roll-off keeps the loop's
//! gain off them. The reference goes to the inner loop unfiltered, so the maneuver is not lagged.
//! The design model carries the filter's states (after the plant's), so the regulator and the
//! filter know its phase; the sampled loop and the simulation put the same filter on any truth.

use nalgebra::{DMatrix, DVector};

use crate::control::plant::InnerLoopPlant;

/// `order` first-order lags of corner `rate_rad_s` in cascade.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandFilter {
    /// Lags in cascade (at least 1).
    pub order: usize,
    /// Each lag's corner (rad/s).
    pub rate_rad_s: f64,
}

impl CommandFilter {
    /// `plant` with the filter on its input: states `[x, f_1 .. f_order]`,
    /// `f_1' = w (u - f_1)`, `f_i' = w (f_{i-1} - f_i)`, the plant driven by `f_order`. Returns the
    /// augmented plant (its `b` the filter's input u, its `c` padded) and the input column of the
    /// unfiltered reference.
    pub fn augment(&self, plant: &InnerLoopPlant) -> (InnerLoopPlant, DVector<f64>) {
        let (np, m) = (plant.a.nrows(), self.order);
        let w = self.rate_rad_s;
        let mut a = DMatrix::zeros(np + m, np + m);
        a.view_mut((0, 0), (np, np)).copy_from(&plant.a);
        a.view_mut((np, np), (m, m)).copy_from(&self.cascade());
        for r in 0..np {
            a[(r, np + m - 1)] = plant.b[r];
        }
        let mut b = DVector::zeros(np + m);
        b[np] = w;
        let b_ref = self.pad(&plant.b);
        let augmented = InnerLoopPlant {
            a,
            b,
            c: self.pad(&plant.c),
            ..plant.clone()
        };
        (augmented, b_ref)
    }

    /// The cascade's own state matrix (order square): `-w` on the diagonal, `w` below it.
    pub fn cascade(&self) -> DMatrix<f64> {
        let (m, w) = (self.order, self.rate_rad_s);
        DMatrix::from_fn(m, m, |i, j| {
            if i == j {
                -w
            } else if i == j + 1 {
                w
            } else {
                0.0
            }
        })
    }

    /// A row or column on the plant's state, with zeros for the filter's states.
    pub fn pad(&self, v: &DVector<f64>) -> DVector<f64> {
        let mut out = DVector::zeros(v.len() + self.order);
        out.rows_mut(0, v.len()).copy_from(v);
        out
    }

    /// A square matrix on the plant's state, with zeros for the filter's states.
    pub fn pad_square(&self, m: &DMatrix<f64>) -> DMatrix<f64> {
        let n = m.nrows();
        let mut out = DMatrix::zeros(n + self.order, n + self.order);
        out.view_mut((0, 0), (n, n)).copy_from(m);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cascade's response at any frequency is `(w / (j omega + w))^order` (closed form), read
    /// off the augmented state matrix of a plant that is a pure gain (x' = -x + u, y = x is a
    /// first-order lag of corner 1; the filter adds its own).
    #[test]
    fn the_cascade_is_the_closed_form() {
        let plant = InnerLoopPlant {
            a: -DMatrix::identity(1, 1),
            b: DVector::from_element(1, 1.0),
            c: DVector::from_element(1, 1.0),
            stiffness_diag_nm_per_rad: vec![],
            stiffness_off_nm_per_rad: vec![],
            rung_inertia_kg_m2: vec![],
            root_inertia_kg_m2: 1.0,
        };
        let f = CommandFilter {
            order: 3,
            rate_rad_s: 0.25,
        };
        let (aug, b_ref) = f.augment(&plant);
        assert_eq!(b_ref.len(), 4);
        assert_eq!(b_ref[0], 1.0);
        for omega in [0.01, 0.25, 2.0] {
            let s = nalgebra::Complex::new(0.0, omega);
            let m = aug.a.map(|v| nalgebra::Complex::new(-v, 0.0)) + DMatrix::identity(4, 4) * s;
            let x = m
                .lu()
                .solve(&aug.b.map(|v| nalgebra::Complex::new(v, 0.0)))
                .expect("regular");
            let y = aug.c.map(|v| nalgebra::Complex::new(v, 0.0)).dot(&x);
            let lag = nalgebra::Complex::new(0.25, 0.0) / (s + 0.25);
            let expect = lag * lag * lag / (s + 1.0);
            assert!(
                (y - expect).norm() < 1e-12 * expect.norm(),
                "{y} vs {expect}"
            );
        }
    }
}
