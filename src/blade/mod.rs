//! The membrane-ladder model of blade twist (thesis ch. 2, Eqs. 2.1-2.16; Guerrant's model).
//!
//! # The model
//!
//! The blade of span `R` is cut into `N` elements of length `dx = R / N`, joined at `N + 1` rigid
//! rungs at `x_n = (n - 1) dx`, n = 1 (root) ... N + 1 (tip). The massless membranes between rungs carry
//! the centrifugal tension; the rungs carry the inertia. Rung n twists by `theta_n` (rad, positive
//! leading edge up about the span axis x).
//!
//! **Inertia (Eq. 2.2).** An element's polar inertia about the span axis is
//! `J_e = dx rho h c^3 / 12`. It is lumped half on each of its two rungs, so interior rungs carry
//! `J_e` and the root and tip rungs `J_e / 2`; the total is the blade's inertia exactly. (The thesis
//! gives every rung `J_e`, which holds `(N + 1) / N` of the blade's inertia; see docs/validation.md.)
//!
//! **Gyroscopic (tennis-racquet) stiffness (Eq. 2.1).** `K_gyro_n = J_n Omega^2`, the linearisation of
//! `-J_n Omega^2 sin(theta) cos(theta)` about zero twist.
//!
//! **Centrifugal stiffness (Eqs. 2.3-2.10).** The spanwise tension is
//! `F(x) = Omega^2 [ rho A (R^2 - x^2) / 2 + m_tip R ]` with `A = h c`; the tip mass is a point mass on
//! the span axis, so it adds tension but no twist inertia. Across element e the twist rate is
//! `(theta_{e+1} - theta_e) / dx`, and the membrane's restoring moment is
//! `K_cent_e (theta_{e+1} - theta_e)` with `K_cent_e = sigma I / dx = F c^2 / (12 dx)` (Eq. 2.8, using
//! `I / A = c^2 / 12`). `F` is taken as its exact average over the element,
//! `R^2 - x^2 -> R^2 - (a^2 + a b + b^2) / 3` for an element from `a` to `b`: this is what the
//! element's strain energy `integral sigma I theta'^2 / 2 dx` gives for a piecewise-linear twist.
//! (The thesis evaluates `F` at the rung position `x_n`.)
//!
//! **Material damping (Eq. 2.11).** `M_damp_n = (d / dx)(thetadot_{n+1} - 2 thetadot_n + thetadot_{n-1})`,
//! with one neighbour only at the root and tip.
//!
//! **Rebuilt A* and D* (Eq. 2.15).** Collecting Eq. 2.12 for every rung gives
//! `M thetaddot + C thetadot + K theta = b M_root`, with `M = diag(J_n)`, `b = e_1` (root torque on rung 1),
//!
//! ```text
//! K[n][n]   = K_gyro_n + K_cent_{n-1} + K_cent_n   (K_cent_0 = K_cent_{N+1} = 0)
//! K[n][n+1] = K[n+1][n] = -K_cent_n
//! C = (d / dx) L,  L the path-graph Laplacian (1 at the two ends, 2 inside, -1 off the diagonal)
//! ```
//!
//! so that `A* = -M^-1 K` (gyroscopic diagonal, centrifugal neighbours) and `D* = -M^-1 C`, and the
//! state-space form of Eqs. 2.13-2.14 is `A = [[0, I], [A*, D*]]`, `B = [0; e_1 / J_1]`.
//!
//! **Check against MacNeal.** Without tip mass, the continuum limit divided by `rho h c^3 / 12` is
//! `theta_tt = Omega^2 [ d/dx( (R^2 - x^2)/2 d(theta)/dx ) - theta ]`, Legendre's equation in
//! `xi = x / R`, with twist frequencies `omega / Omega = sqrt(n (n + 1) / 2 + 1)`; a root clamped at
//! `xi = 0` keeps the odd n (MacNeal, thesis Tables 1.1 and 2.2). The tests check that limit.
//!
//! # Example
//!
//! ```
//! use heliotwist::blade::{BladeParams, LadderModel};
//! let mut params = BladeParams::thesis();
//! params.tip_mass_kg = 0.0;
//! params.elements = 200;
//! let model = LadderModel::new(&params);
//! let modes = model.clamped_root_modes(2).unwrap();
//! // MacNeal's first twist mode: sqrt(2) per revolution.
//! assert!((modes[0].freq_per_rev.unwrap() - 2f64.sqrt()).abs() < 0.005);
//! ```

pub mod hanging;
pub mod membrane;
mod params;
pub mod report;
pub mod tridiag;

use nalgebra::DMatrix;
use serde::Serialize;

pub use params::{BladeParams, PointMass, Tension};
use tridiag::{EigenError, SymTridiag};

/// Table 2.1's spin rate, 1/3 rpm (one revolution in 3 minutes).
pub const THESIS_SPIN_RATE_RPM: f64 = 1.0 / 3.0;

/// Convert revolutions per minute to rad/s.
pub fn rpm_to_rad_s(rpm: f64) -> f64 {
    rpm * 2.0 * std::f64::consts::PI / 60.0
}

/// The assembled membrane ladder: lumped rung inertias, stiffnesses and damping (Eqs. 2.1-2.12).
#[derive(Debug, Clone)]
pub struct LadderModel {
    /// The parameters it was built from.
    pub params: BladeParams,
    /// Element length dx = R / N (m).
    pub element_length_m: f64,
    /// Span position x_n of each rung (m), root first; N + 1 entries.
    pub rung_span_m: Vec<f64>,
    /// Lumped twist inertia J_n of each rung (kg m^2); N + 1 entries.
    pub rung_inertia_kg_m2: Vec<f64>,
    /// Gyroscopic stiffness K_gyro_n of each rung (N m/rad); N + 1 entries.
    pub gyro_stiffness_nm_per_rad: Vec<f64>,
    /// Centrifugal stiffness K_cent_e of each element (N m/rad); N entries.
    pub cent_stiffness_nm_per_rad: Vec<f64>,
    /// Damping coefficient d / dx coupling neighbouring rungs (N m s/rad).
    pub element_damping_nms_per_rad: f64,
    /// A dense damping matrix added to the tridiagonal one (N m s/rad): a truth plant's structural
    /// damping ([`LadderModel::structural_damping`]); None for the viscous law alone.
    pub extra_damping: Option<DMatrix<f64>>,
}

/// One twist mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mode {
    /// Mode number, 1 for the lowest.
    pub mode: usize,
    /// Undamped natural frequency in cycles per revolution, omega / Omega; None for a blade that
    /// does not spin (hanging under gravity).
    pub freq_per_rev: Option<f64>,
    /// Undamped natural frequency (Hz).
    pub freq_hz: f64,
    /// Undamped natural frequency (rad/s).
    pub omega_rad_s: f64,
    /// Modal damping ratio zeta (dimensionless; 1e-5 = 0.001 %), from the mass-normalised mode shape:
    /// `zeta = phi^T C phi / (2 omega)`, first order in the (very light) damping.
    pub damping_ratio: f64,
    /// Mode shape: twist of each rung of the analysed system, unit maximum, positive peak.
    #[serde(skip)]
    pub shape: Vec<f64>,
}

/// The linear state-space model of Eqs. 2.13-2.16, `xdot = A x + B u`, `y = C x + D u`.
///
/// State `x = [theta_1 .. theta_{N+1}, thetadot_1 .. thetadot_{N+1}]` (rad, rad/s); input `u` is the
/// root torque M_root (N m) on rung 1; outputs `y = [theta_1, theta_station, thetadot_1, theta_tip]`.
#[derive(Debug, Clone)]
pub struct StateSpace {
    /// State matrix, 2(N+1) x 2(N+1).
    pub a: DMatrix<f64>,
    /// Input matrix, 2(N+1) x 1.
    pub b: DMatrix<f64>,
    /// Output matrix, 4 x 2(N+1).
    pub c: DMatrix<f64>,
    /// Feed-through, 4 x 1 (zero).
    pub d: DMatrix<f64>,
    /// Names of the outputs, in order.
    pub output_names: [&'static str; 4],
    /// The 1-based rung whose twist is the second output.
    pub station_rung: usize,
}

/// Why a model request cannot be met.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BladeError {
    /// The sensing rung is not a rung of this ladder.
    #[error("sensing.station_rung = {rung} is not a rung of a {elements}-element ladder: allowed 2 to {max}", max = elements + 1)]
    StationOutOfRange {
        /// The rung asked for (1-based).
        rung: usize,
        /// The number of elements.
        elements: usize,
    },
    /// The eigen-solver failed.
    #[error("modal analysis failed: {0}")]
    Eigen(#[from] EigenError),
}

impl BladeError {
    /// A station off the ladder is the user's to fix; a failed eigen-solver the run's.
    pub fn kind(&self) -> crate::validate::ErrorKind {
        match self {
            Self::StationOutOfRange { .. } => crate::validate::ErrorKind::UserInput,
            Self::Eigen(_) => crate::validate::ErrorKind::Run,
        }
    }
}

impl LadderModel {
    /// Assemble the ladder. The parameters must already be validated (finite, positive, N >= 2);
    /// `Scenario::load` does that for user input.
    pub fn new(params: &BladeParams) -> Self {
        let n = params.elements;
        assert!(n >= 1, "a ladder needs at least one element");
        let dx = params.span_m / n as f64;
        let omega2 = params.spin_rate_rad_s.powi(2);
        let rung_span_m: Vec<f64> = (0..=n).map(|i| i as f64 * dx).collect();
        let element_inertia =
            dx * params.density_kg_m3 * params.thickness_m * params.chord_m.powi(3) / 12.0;
        let rung_inertia_kg_m2: Vec<f64> = (0..=n)
            .map(|i| {
                if i == 0 || i == n {
                    element_inertia / 2.0
                } else {
                    element_inertia
                }
            })
            .collect();
        let mut rung_inertia_kg_m2 = rung_inertia_kg_m2;
        for p in &params.point_masses {
            // Shared between the rungs either side, by distance (all of it on a rung it sits on).
            let at = (p.span_m / dx).clamp(0.0, n as f64);
            let lower = (at.floor() as usize).min(n - 1);
            let frac = at - lower as f64;
            rung_inertia_kg_m2[lower] += (1.0 - frac) * p.twist_inertia_kg_m2();
            rung_inertia_kg_m2[lower + 1] += frac * p.twist_inertia_kg_m2();
        }
        let omega2 = match params.tension {
            Tension::Centrifugal => omega2,
            Tension::Gravity { .. } => 0.0,
        };
        let gyro_stiffness_nm_per_rad = rung_inertia_kg_m2.iter().map(|j| j * omega2).collect();
        let cent_stiffness_nm_per_rad = (0..n)
            .map(|e| {
                let (a, b) = (rung_span_m[e], rung_span_m[e + 1]);
                params.mean_tension_n(a, b) * params.chord_m.powi(2) / (12.0 * dx)
            })
            .collect();
        Self {
            params: params.clone(),
            element_length_m: dx,
            rung_span_m,
            rung_inertia_kg_m2,
            gyro_stiffness_nm_per_rad,
            cent_stiffness_nm_per_rad,
            element_damping_nms_per_rad: params.damping_n_m2_s_per_rad / dx,
            extra_damping: None,
        }
    }

    /// Number of rungs, N + 1.
    pub fn rungs(&self) -> usize {
        self.rung_span_m.len()
    }

    /// The stiffness matrix K as a symmetric tridiagonal matrix (N m/rad).
    pub fn stiffness(&self) -> SymTridiag {
        let n = self.rungs();
        let kc = &self.cent_stiffness_nm_per_rad;
        let diag = (0..n)
            .map(|i| {
                let left = if i > 0 { kc[i - 1] } else { 0.0 };
                let right = if i + 1 < n { kc[i] } else { 0.0 };
                self.gyro_stiffness_nm_per_rad[i] + left + right
            })
            .collect();
        SymTridiag {
            diag,
            off: kc.iter().map(|k| -k).collect(),
        }
    }

    /// The stiffness matrix restricted to rungs 2 .. N + 1 (the root rung clamped), dense: the
    /// static problems of a held root (a released tip twist, the twist a held pitch leaves).
    pub fn clamped_root_stiffness(&self) -> nalgebra::DMatrix<f64> {
        without_root(&self.stiffness())
    }

    /// The damping matrix restricted to rungs 2 .. N + 1 (the root rung clamped), dense: the
    /// tridiagonal material damping and a truth plant's structural damping, if any.
    pub fn clamped_root_damping(&self) -> nalgebra::DMatrix<f64> {
        let mut c = without_root(&self.damping());
        if let Some(extra) = &self.extra_damping {
            let m = c.nrows();
            c += extra.view((1, 1), (m, m));
        }
        c
    }

    /// The damping matrix C as a symmetric tridiagonal matrix (N m s/rad).
    pub fn damping(&self) -> SymTridiag {
        let n = self.rungs();
        let c = self.element_damping_nms_per_rad;
        SymTridiag {
            diag: (0..n)
                .map(|i| if i == 0 || i + 1 == n { c } else { 2.0 * c })
                .collect(),
            off: vec![-c; n - 1],
        }
    }

    /// Total kinetic plus potential energy (J) of a state `theta` (rad), `theta_dot` (rad/s).
    pub fn energy_j(&self, theta: &[f64], theta_dot: &[f64]) -> f64 {
        let kinetic: f64 = self
            .rung_inertia_kg_m2
            .iter()
            .zip(theta_dot)
            .map(|(j, w)| 0.5 * j * w * w)
            .sum();
        let k_theta = self.stiffness().mul_vec(theta);
        let potential: f64 = 0.5 * theta.iter().zip(&k_theta).map(|(a, b)| a * b).sum::<f64>();
        kinetic + potential
    }

    /// The state matrix `[[0, I], [-M^-1 K, -M^-1 C]]` of the ladder with rung inertias `inertia_kg_m2`
    /// (the blade's own, or with an actuator's reflected inertia added at the root).
    pub fn state_matrix(&self, inertia_kg_m2: &[f64]) -> DMatrix<f64> {
        let n = self.rungs();
        assert_eq!(inertia_kg_m2.len(), n, "one inertia per rung");
        let (k, c, j) = (self.stiffness(), self.damping(), inertia_kg_m2);
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            a[(n + i, i)] = -k.diag[i] / j[i];
            a[(n + i, n + i)] = -c.diag[i] / j[i];
            if i + 1 < n {
                a[(n + i, i + 1)] = -k.off[i] / j[i];
                a[(n + i + 1, i)] = -k.off[i] / j[i + 1];
                a[(n + i, n + i + 1)] = -c.off[i] / j[i];
                a[(n + i + 1, n + i)] = -c.off[i] / j[i + 1];
            }
        }
        if let Some(extra) = &self.extra_damping {
            for i in 0..n {
                for k in 0..n {
                    a[(n + i, n + k)] -= extra[(i, k)] / j[i];
                }
            }
        }
        a
    }

    /// The state-space model with the given 1-based sensing rung (default 6, i.e. 52.63 m for N = 19).
    pub fn state_space(&self, station_rung: usize) -> Result<StateSpace, BladeError> {
        let n = self.rungs();
        if station_rung < 2 || station_rung > n {
            return Err(BladeError::StationOutOfRange {
                rung: station_rung,
                elements: n - 1,
            });
        }
        let j = &self.rung_inertia_kg_m2;
        let a = self.state_matrix(j);
        let mut b = DMatrix::zeros(2 * n, 1);
        b[(n, 0)] = 1.0 / j[0];
        let mut cm = DMatrix::zeros(4, 2 * n);
        cm[(0, 0)] = 1.0;
        cm[(1, station_rung - 1)] = 1.0;
        cm[(2, n)] = 1.0;
        cm[(3, n - 1)] = 1.0;
        Ok(StateSpace {
            a,
            b,
            c: cm,
            d: DMatrix::zeros(4, 1),
            output_names: ["theta_1", "theta_station", "theta_1_dot", "theta_tip"],
            station_rung,
        })
    }

    /// Twist modes with the root rung held (theta_1 = 0): the zeros of theta_1 / M_root and MacNeal's
    /// boundary condition. Returns the lowest `count` modes (fewer if the ladder has fewer).
    pub fn clamped_root_modes(&self, count: usize) -> Result<Vec<Mode>, BladeError> {
        self.modes_from(1, count)
    }

    /// Twist modes of the free blade (no root restraint): the poles of theta_1 / M_root. The lowest is
    /// the rigid pitching of the whole blade against the gyroscopic stiffness, at exactly 1 per rev.
    pub fn free_root_modes(&self, count: usize) -> Result<Vec<Mode>, BladeError> {
        self.modes_from(0, count)
    }

    /// Modes of the sub-ladder made of rungs `first..`, i.e. with rungs before `first` held at zero.
    fn modes_from(&self, first: usize, count: usize) -> Result<Vec<Mode>, BladeError> {
        let k = self.stiffness();
        let c = self.damping();
        let j = &self.rung_inertia_kg_m2[first..];
        let inv_sqrt_j: Vec<f64> = j.iter().map(|v| 1.0 / v.sqrt()).collect();
        let m = j.len();
        // Mass-normalised stiffness and damping: S = M^-1/2 K M^-1/2.
        let scale = |t: &SymTridiag| SymTridiag {
            diag: (0..m)
                .map(|i| t.diag[first + i] * inv_sqrt_j[i].powi(2))
                .collect(),
            off: (0..m - 1)
                .map(|i| t.off[first + i] * inv_sqrt_j[i] * inv_sqrt_j[i + 1])
                .collect(),
        };
        let s = scale(&k);
        let cs = scale(&c);
        let eigenvalues = s.eigenvalues()?;
        let top = eigenvalues.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
        let omega = match self.params.tension {
            Tension::Centrifugal => self.params.spin_rate_rad_s,
            Tension::Gravity { .. } => 0.0,
        };
        let modes = eigenvalues
            .iter()
            .take(count)
            .enumerate()
            .map(|(idx, &lam)| {
                let psi = s.eigenvector(lam);
                // A rigid mode (a hanging blade's free root turns against nothing) is 0 to round-off.
                let rigid = lam <= 1e-12 * top;
                let w = if rigid { 0.0 } else { lam.sqrt() };
                let c_psi = cs.mul_vec(&psi);
                let modal_damping: f64 = psi.iter().zip(&c_psi).map(|(a, b)| a * b).sum();
                let mut shape: Vec<f64> = psi.iter().zip(&inv_sqrt_j).map(|(p, s)| p * s).collect();
                let peak = shape
                    .iter()
                    .fold(0.0_f64, |acc, v| if v.abs() > acc.abs() { *v } else { acc });
                if peak != 0.0 {
                    shape.iter_mut().for_each(|v| *v /= peak);
                }
                Mode {
                    mode: idx + 1,
                    freq_per_rev: (omega > 0.0).then(|| w / omega),
                    freq_hz: w / (2.0 * std::f64::consts::PI),
                    omega_rad_s: w,
                    // C is positive semi-definite, so a negative value is round-off (the rigid mode).
                    // A rigid mode has no damping ratio; 0 is reported.
                    damping_ratio: if rigid {
                        0.0
                    } else {
                        (modal_damping / (2.0 * w)).max(0.0)
                    },
                    shape,
                }
            })
            .collect();
        Ok(modes)
    }
}

/// A symmetric tridiagonal matrix without its first row and column, dense.
fn without_root(t: &SymTridiag) -> nalgebra::DMatrix<f64> {
    let m = t.len() - 1;
    nalgebra::DMatrix::from_fn(m, m, |i, j| {
        let (a, b) = (i + 1, j + 1);
        if a == b {
            t.diag[a]
        } else if a + 1 == b {
            t.off[a]
        } else if b + 1 == a {
            t.off[b]
        } else {
            0.0
        }
    })
}

/// MacNeal's closed-form twist frequencies for a root-clamped blade without tip mass (thesis Table
/// 1.1): `sqrt(n (n + 1) / 2 + 1)` per rev for odd n = 1, 3, 5, ...; returns the first `count`.
pub fn macneal_twist_per_rev(count: usize) -> Vec<f64> {
    (0..count)
        .map(|k| {
            let n = (2 * k + 1) as f64;
            (n * (n + 1.0) / 2.0 + 1.0).sqrt()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The total lumped inertia equals the blade's polar inertia R rho h c^3 / 12 (closed form).
    #[test]
    fn inertia_sums_to_blade_inertia() {
        let p = BladeParams::thesis();
        let m = LadderModel::new(&p);
        let total: f64 = m.rung_inertia_kg_m2.iter().sum();
        let exact = p.span_m * p.density_kg_m3 * p.thickness_m * p.chord_m.powi(3) / 12.0;
        assert!((total - exact).abs() < 1e-15 * exact.max(1.0));
    }

    /// The root-clamped stiffness matrix is symmetric positive definite: all eigenvalues > 0, and the
    /// dense matrix equals its transpose; checked with nalgebra's Cholesky as a second method.
    #[test]
    fn clamped_stiffness_is_spd() {
        let m = LadderModel::new(&BladeParams::thesis());
        let k = m.stiffness();
        let n = k.len();
        let dense = DMatrix::from_fn(n - 1, n - 1, |i, j| {
            let (i, j) = (i + 1, j + 1);
            if i == j {
                k.diag[i]
            } else if j == i + 1 {
                k.off[i]
            } else if i == j + 1 {
                k.off[j]
            } else {
                0.0
            }
        });
        assert_eq!(dense, dense.transpose());
        assert!(
            dense.clone().cholesky().is_some(),
            "Cholesky failed: K not SPD"
        );
        let reduced = SymTridiag {
            diag: k.diag[1..].to_vec(),
            off: k.off[1..].to_vec(),
        };
        assert!(reduced.eigenvalues().expect("converges")[0] > 0.0);
    }

    /// Free root: uniform twist meets no centrifugal restoring moment, only the gyroscopic one, so the
    /// lowest free mode is exactly 1 per rev (closed form J Omega^2 / J), for any N and tip mass.
    #[test]
    fn free_root_first_mode_is_one_per_rev() {
        for n in [2, 19, 200] {
            let m = LadderModel::new(&BladeParams {
                elements: n,
                ..BladeParams::thesis()
            });
            let f = m.free_root_modes(1).expect("modes")[0]
                .freq_per_rev
                .expect("spinning");
            assert!((f - 1.0).abs() < 1e-9, "N={n}: {f}");
        }
    }

    /// The modal damping ratio against the exact complex eigenvalues of the state matrix (nalgebra's
    /// Schur decomposition, a second method) for N = 19: agreement to 1 % of zeta (the first-order
    /// modal estimate is exact to O(zeta^2)).
    #[test]
    fn modal_damping_matches_state_space_eigenvalues() {
        let mut p = BladeParams::thesis();
        p.damping_n_m2_s_per_rad = 2e-4; // heavier than the thesis so the poles are well resolved
        let m = LadderModel::new(&p);
        let ss = m.state_space(6).expect("station");
        let eig = ss.a.complex_eigenvalues();
        let mut poles: Vec<(f64, f64)> = eig
            .iter()
            .filter(|z| z.im > 0.0)
            .map(|z| (z.norm(), -z.re / z.norm()))
            .collect();
        poles.sort_by(|a, b| a.0.total_cmp(&b.0));
        let modes = m.free_root_modes(5).expect("modes");
        for (mode, (wn, zeta)) in modes.iter().zip(&poles) {
            // |lambda| differs from the undamped omega at O(zeta^2) for non-proportional damping.
            let tol = 2.0 * zeta * zeta + 1e-9;
            assert!(
                (mode.omega_rad_s / wn - 1.0).abs() < tol,
                "{} vs {}",
                mode.omega_rad_s,
                wn
            );
            assert!(
                (mode.damping_ratio - zeta).abs() < 0.01 * zeta + 1e-9,
                "mode {}: {} vs {}",
                mode.mode,
                mode.damping_ratio,
                zeta
            );
        }
    }
}
