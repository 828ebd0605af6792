//! The plant a root-law design is made on: the blade and actuator with an inner position loop of
//! gain k_i closed, from the commanded root angle theta_cmd to the differential twist y. The
//! scenario builds it from the simulation's closed loop and hands it to a design as values, so
//! the designs here need nothing of the simulation.

use nalgebra::{DMatrix, DVector};

/// `x' = a x + b theta_cmd`, `y = c . x`, x = [theta (N+1), thetadot (N+1)], with the ladder's
/// stiffness and inertias a design weights the blade's energy with.
#[derive(Debug, Clone, PartialEq)]
pub struct InnerLoopPlant {
    /// State matrix (2 (N + 1) square).
    pub a: DMatrix<f64>,
    /// Input column for theta_cmd.
    pub b: DVector<f64>,
    /// Output row picking y = theta_station - theta_1.
    pub c: DVector<f64>,
    /// The ladder's stiffness matrix K (N m/rad): its diagonal, N + 1 values.
    pub stiffness_diag_nm_per_rad: Vec<f64>,
    /// K's off-diagonal, N values.
    pub stiffness_off_nm_per_rad: Vec<f64>,
    /// Each rung's twist inertia, the blade's alone (kg m^2).
    pub rung_inertia_kg_m2: Vec<f64>,
    /// The root rung's inertia with the actuator's reflected armature (kg m^2).
    pub root_inertia_kg_m2: f64,
}

impl InnerLoopPlant {
    /// Rungs N + 1.
    pub fn rungs(&self) -> usize {
        self.rung_inertia_kg_m2.len()
    }

    /// The static differential twist a held root pitch causes (rad/rad): `-c . a^-1 b`, the DC
    /// gain from theta_cmd to y; 0 when `a` is singular.
    pub fn static_twist_per_root_pitch(&self) -> f64 {
        match self.a.clone().lu().solve(&self.b) {
            Some(x) => -self.c.dot(&x),
            None => 0.0,
        }
    }

    /// The blade's energy as a quadratic form in x: `1/2 theta' K theta + 1/2 thetadot' J
    /// thetadot` (J the blade's rung inertias), the matrix of it.
    pub fn energy_matrix(&self) -> DMatrix<f64> {
        let n = self.rungs();
        let (kd, ko) = (
            &self.stiffness_diag_nm_per_rad,
            &self.stiffness_off_nm_per_rad,
        );
        let mut q = DMatrix::zeros(2 * n, 2 * n);
        for i in 0..n {
            q[(i, i)] = 0.5 * kd[i];
            if i + 1 < n {
                q[(i, i + 1)] = 0.5 * ko[i];
                q[(i + 1, i)] = 0.5 * ko[i];
            }
            q[(n + i, n + i)] = 0.5 * self.rung_inertia_kg_m2[i];
        }
        q
    }

    /// The covariance of a white torque of spectral density `torque_nm2_s` on every rung, on x'
    /// (the rates' rows: torque over inertia, the root's with the armature).
    pub fn torque_noise_covariance(&self, torque_nm2_s: f64) -> DMatrix<f64> {
        let n = self.rungs();
        let mut w = DMatrix::zeros(2 * n, 2 * n);
        for i in 0..n {
            let ji = if i == 0 {
                self.root_inertia_kg_m2
            } else {
                self.rung_inertia_kg_m2[i]
            };
            w[(n + i, n + i)] = torque_nm2_s / (ji * ji);
        }
        w
    }
}

/// The exact propeller moment's part beyond the ladder's linear one on a rung of twist inertia
/// `j_kg_m2` at pitch `theta_rad`: `J Omega^2 (theta - sin theta cos theta)` (N m), and its
/// derivative `J Omega^2 (1 - cos 2 theta)` (N m/rad).
fn propeller_excess(j_kg_m2: f64, spin_rate_rad_s: f64, theta_rad: f64) -> (f64, f64) {
    let jw2 = j_kg_m2 * spin_rate_rad_s * spin_rate_rad_s;
    (
        jw2 * (theta_rad - 0.5 * (2.0 * theta_rad).sin()),
        jw2 * (1.0 - (2.0 * theta_rad).cos()),
    )
}

impl InnerLoopPlant {
    /// The inertia a torque on rung `i` accelerates (the root's with the armature).
    fn loop_inertia_kg_m2(&self, i: usize) -> f64 {
        if i == 0 {
            self.root_inertia_kg_m2
        } else {
            self.rung_inertia_kg_m2[i]
        }
    }

    /// `x' = a x + b theta_ref` with each rung's exact propeller moment
    /// `-J Omega^2 sin(theta) cos(theta)` in place of the ladder's `-J Omega^2 theta`, and its
    /// Jacobian in x.
    fn exact_field(
        &self,
        spin_rate_rad_s: f64,
        theta_ref_rad: f64,
        x: &DVector<f64>,
    ) -> (DVector<f64>, DMatrix<f64>) {
        let n = self.rungs();
        let mut f = &self.a * x + &self.b * theta_ref_rad;
        let mut jac = self.a.clone();
        for i in 0..n {
            let (excess, slope) =
                propeller_excess(self.rung_inertia_kg_m2[i], spin_rate_rad_s, x[i]);
            let ji = self.loop_inertia_kg_m2(i);
            f[n + i] += excess / ji;
            jac[(n + i, i)] += slope / ji;
        }
        (f, jac)
    }

    /// The state at rest under a held `theta_ref_rad` with the exact propeller moment at spin
    /// `spin_rate_rad_s` (the blade's static shape: the root at the inner loop's pitch, each rung
    /// where its tension and its exact moment balance), by Newton's method from the linear
    /// ladder's `-a^-1 b theta_ref`; None if it does not converge (the state matrix of the plant
    /// must be 2 (N + 1) square, no roll-off).
    pub fn held_pitch_equilibrium(
        &self,
        spin_rate_rad_s: f64,
        theta_ref_rad: f64,
    ) -> Option<DVector<f64>> {
        let lu = self.a.clone().lu();
        let mut x = -lu.solve(&(&self.b * theta_ref_rad))?;
        for _ in 0..50 {
            let (f, jac) = self.exact_field(spin_rate_rad_s, theta_ref_rad, &x);
            let step = jac.lu().solve(&f)?;
            x -= &step;
            if step.amax() <= 1e-14 * (1.0 + x.amax()) {
                return x.iter().all(|v| v.is_finite()).then_some(x);
            }
        }
        None
    }

    /// The plant linearised about the state `x_eq` with the exact propeller moment: each rung's
    /// stiffness `J Omega^2 cos 2 theta` at its pitch there in place of `J Omega^2` (the energy
    /// weight's stiffness stays the ladder's).
    pub fn tangent_about(&self, spin_rate_rad_s: f64, x_eq: &DVector<f64>) -> Self {
        let (_, jac) = self.exact_field(spin_rate_rad_s, 0.0, x_eq);
        Self {
            a: jac,
            ..self.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two rungs, a spring k between them and one to ground at the root: the energy matrix holds
    /// K / 2 and J / 2, the DC gain of a plant with a known inverse is exact.
    #[test]
    fn energy_and_dc_gain_of_a_two_rung_plant() {
        let plant = InnerLoopPlant {
            // x' = -x + b u: the steady state is x = b u, y = x_1 - x_0 = 3 - 1 (per unit u).
            a: -DMatrix::identity(4, 4),
            b: DVector::from_vec(vec![1.0, 3.0, 0.0, 0.0]),
            c: DVector::from_vec(vec![-1.0, 1.0, 0.0, 0.0]),
            stiffness_diag_nm_per_rad: vec![2.0, 1.0],
            stiffness_off_nm_per_rad: vec![-1.0],
            rung_inertia_kg_m2: vec![0.5, 0.25],
            root_inertia_kg_m2: 2.0,
        };
        // -c . a^-1 b = c . b = 2.
        assert!((plant.static_twist_per_root_pitch() - 2.0).abs() < 1e-12);
        let q = plant.energy_matrix();
        assert_eq!(q[(0, 0)], 1.0);
        assert_eq!(q[(0, 1)], -0.5);
        assert_eq!(q[(1, 0)], -0.5);
        assert_eq!(q[(3, 3)], 0.125);
        let w = plant.torque_noise_covariance(4.0);
        assert_eq!(w[(2, 2)], 1.0);
        assert_eq!(w[(3, 3)], 64.0);
        assert_eq!(w[(0, 0)], 0.0);
    }
}
