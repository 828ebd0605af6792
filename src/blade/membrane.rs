//! What the linear ladder leaves out, for a truth plant ([`crate::sim::ClosedLoop`]'s
//! `PlantEffects`): the membrane's slack limit, a structural (loss-factor) damping, and the exact
//! propeller moment.
//!
//! **Slack limit.** A strip of chord `c` twisted at rate `k` (rad/m) stretches a fibre at distance
//! `y` from the span axis by `k^2 y^2 / 2`. Under the tension `F` (mean strain
//! `eps0 = F / (E h c)`) the fibre on the axis carries `eps0 - k^2 c^2 / 24`; it goes slack, and the
//! twist stiffness `F c^2 / 12` of the ladder no longer holds, once `k > sqrt(24 eps0) / c`. At the
//! thesis's root (`F` = 0.093 N, `E` = 4 GPa) that is 0.0230 rad/m = 1.32 deg/m.
//!
//! **Structural damping.** A loss factor `eta` on the membrane's strain energy, flat over the band
//! (the form vacuum tests of thin films suggest): mode k of the free blade gets the viscous
//! equivalent `c_k = eta phi_k^T K_m phi_k / omega_k` (`K_m` the centrifugal, membrane stiffness;
//! the propeller stiffness is not the membrane's and is not damped), so its damping ratio is
//! `eta / 2` times the share of its stiffness the membrane holds. Assembled as
//! `C = M Phi diag(c_k) Phi^T M` (mass-normalised `Phi`): a dense matrix.
//!
//! **Propeller moment.** `-J Omega^2 sin(theta) cos(theta)` of the rung's absolute pitch; the ladder
//! holds its linearisation `-J Omega^2 theta`, and [`propeller_residual_nm`] is the rest.

use nalgebra::{DMatrix, SymmetricEigen};

use super::LadderModel;

/// The exact propeller (tennis-racquet) moment on a rung of twist inertia `j_kg_m2` at absolute
/// pitch `theta_rad` (N m): `-J Omega^2 sin(theta) cos(theta)`.
pub fn propeller_moment_nm(j_kg_m2: f64, spin_rate_rad_s: f64, theta_rad: f64) -> f64 {
    -j_kg_m2 * spin_rate_rad_s.powi(2) * 0.5 * (2.0 * theta_rad).sin()
}

/// What the exact moment adds to the ladder's linear `-J Omega^2 theta` (N m).
pub fn propeller_residual_nm(j_kg_m2: f64, spin_rate_rad_s: f64, theta_rad: f64) -> f64 {
    propeller_moment_nm(j_kg_m2, spin_rate_rad_s, theta_rad)
        + j_kg_m2 * spin_rate_rad_s.powi(2) * theta_rad
}

impl LadderModel {
    /// The spanwise tension in each element (N), the mean over the element the ladder's
    /// centrifugal stiffness is built on (`K_cent = F c^2 / (12 dx)`).
    pub fn element_tension_n(&self) -> Vec<f64> {
        let c2 = self.params.chord_m.powi(2);
        self.cent_stiffness_nm_per_rad
            .iter()
            .map(|k| 12.0 * self.element_length_m * k / c2)
            .collect()
    }

    /// The twist rate at which each element's membrane goes slack on its span axis (rad/m),
    /// `sqrt(24 eps0) / c` with `eps0 = F / (E h c)`, for the film's modulus `modulus_pa`.
    pub fn slack_twist_rate_rad_per_m(&self, modulus_pa: f64) -> Vec<f64> {
        let p = &self.params;
        let stiffness_n = modulus_pa * p.thickness_m * p.chord_m;
        self.element_tension_n()
            .iter()
            .map(|f| (24.0 * f / stiffness_n).sqrt() / p.chord_m)
            .collect()
    }

    /// The membrane's stiffness alone (the centrifugal part of K, no propeller term), dense.
    fn membrane_stiffness(&self) -> DMatrix<f64> {
        let n = self.rungs();
        let kc = &self.cent_stiffness_nm_per_rad;
        let mut k = DMatrix::zeros(n, n);
        for (e, &ke) in kc.iter().enumerate() {
            k[(e, e)] += ke;
            k[(e + 1, e + 1)] += ke;
            k[(e, e + 1)] -= ke;
            k[(e + 1, e)] -= ke;
        }
        k
    }

    /// The structural damping matrix of loss factor `loss_factor` (N m s/rad, dense; the module
    /// doc), from the modes of the free blade.
    pub fn structural_damping(&self, loss_factor: f64) -> DMatrix<f64> {
        let n = self.rungs();
        let km = self.membrane_stiffness();
        let k = self.stiffness();
        let inv_sqrt_j: Vec<f64> = self
            .rung_inertia_kg_m2
            .iter()
            .map(|j| 1.0 / j.sqrt())
            .collect();
        let s = DMatrix::from_fn(n, n, |i, j| {
            let kij = if i == j {
                k.diag[i]
            } else if i + 1 == j {
                k.off[i]
            } else if j + 1 == i {
                k.off[j]
            } else {
                0.0
            };
            kij * inv_sqrt_j[i] * inv_sqrt_j[j]
        });
        let eig = SymmetricEigen::new(s);
        // Mass-normalised modes phi = M^-1/2 psi; C = M Phi diag(c_k) Phi^T M = M^1/2 Psi diag Psi^T M^1/2.
        let mut c = DMatrix::zeros(n, n);
        for (idx, &lam) in eig.eigenvalues.iter().enumerate() {
            let omega = lam.max(0.0).sqrt();
            if omega <= 0.0 {
                continue;
            }
            let psi = eig.eigenvectors.column(idx);
            let phi: Vec<f64> = psi.iter().zip(&inv_sqrt_j).map(|(p, s)| p * s).collect();
            let phi_v = nalgebra::DVector::from_vec(phi);
            let strain = (phi_v.transpose() * &km * &phi_v)[(0, 0)];
            let ck = loss_factor * strain / omega;
            // M^1/2 psi = M phi.
            let m_phi: Vec<f64> = psi.iter().zip(&inv_sqrt_j).map(|(p, s)| p / s).collect();
            for i in 0..n {
                for j in 0..n {
                    c[(i, j)] += ck * m_phi[i] * m_phi[j];
                }
            }
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blade::BladeParams;

    /// The slack limit at the thesis's root against the closed form of the module doc, worked by
    /// hand: F(0) = Omega^2 (rho h c R^2 / 2 + m_tip R) = 0.0929 N, eps0 = F / (E h c) = 1.239e-5,
    /// sqrt(24 eps0) / c = 0.02299 rad/m. The first element's mean tension is a little below the
    /// root's (its mean of R^2 - x^2 over 0..dx), so the tolerance is that element's 0.1 %.
    #[test]
    fn slack_limit_at_the_root_is_the_closed_form() {
        let p = BladeParams::thesis();
        let m = LadderModel::new(&p);
        let limit = m.slack_twist_rate_rad_per_m(4.0e9)[0];
        let f0 = p.spin_rate_rad_s.powi(2)
            * (p.density_kg_m3 * p.thickness_m * p.chord_m * p.span_m.powi(2) / 2.0
                + p.tip_mass_kg * p.span_m);
        let closed = (24.0 * f0 / (4.0e9 * p.thickness_m * p.chord_m)).sqrt() / p.chord_m;
        assert!((f0 - 0.0929).abs() < 1e-4, "{f0}");
        assert!((closed - 0.02299).abs() < 1e-5, "{closed}");
        assert!((limit / closed - 1.0).abs() < 1e-3, "{limit} vs {closed}");
    }

    /// At small pitch the exact moment is its linearisation to third order: sin(2 theta) / (2 theta)
    /// = 1 - 2 theta^2 / 3 + ..., 2.03e-4 short at 1 deg (the next term, 2 theta^4 / 15, is 1e-8);
    /// at 45 deg it is J Omega^2 / 2 exactly.
    #[test]
    fn propeller_moment_small_and_large_pitch() {
        let (j, w) = (2.0e-3, 0.0349);
        let small = 1f64.to_radians();
        let lin = -j * w * w * small;
        let exact = propeller_moment_nm(j, w, small);
        let short = 2.0 * small * small / 3.0;
        assert!(
            ((1.0 - exact / lin) - short).abs() < 1e-7,
            "{} vs {short}",
            1.0 - exact / lin
        );
        let at45 = propeller_moment_nm(j, w, std::f64::consts::FRAC_PI_4);
        assert!((at45 + 0.5 * j * w * w).abs() < 1e-15);
        let resid = propeller_residual_nm(j, w, std::f64::consts::FRAC_PI_4);
        assert!((resid - j * w * w * (std::f64::consts::FRAC_PI_4 - 0.5)).abs() < 1e-15);
    }

    /// A loss factor gives each mode eta / 2 of its membrane share, checked on the exact
    /// eigenvalues of the damped state matrix (nalgebra's Schur form): the free blade's first
    /// elastic mode at 19 elements, to 2 % (the first-order modal estimate).
    #[test]
    fn structural_damping_gives_each_mode_half_the_loss_factor_of_its_strain() {
        let mut p = BladeParams::thesis();
        p.damping_n_m2_s_per_rad = 0.0;
        let mut m = LadderModel::new(&p);
        let eta = 0.02;
        m.extra_damping = Some(m.structural_damping(eta));
        let a = m.state_matrix(&m.rung_inertia_kg_m2.clone());
        let mut poles: Vec<_> = a
            .complex_eigenvalues()
            .iter()
            .filter(|z| z.im > 0.0)
            .copied()
            .collect();
        poles.sort_by(|a, b| a.im.total_cmp(&b.im));
        // The rigid mode (1 /rev) strains nothing: undamped.
        assert!(poles[0].re.abs() < 1e-12 * poles[0].im, "{:?}", poles[0]);
        // Mode 2: its membrane share is 1 - Omega^2 / omega^2 (the propeller holds Omega^2 / omega^2).
        let w = poles[1].norm();
        let share = 1.0 - (p.spin_rate_rad_s / w).powi(2);
        let zeta = -poles[1].re / w;
        assert!(
            (zeta / (eta / 2.0 * share) - 1.0).abs() < 0.02,
            "{zeta} vs {}",
            eta / 2.0 * share
        );
    }
}
