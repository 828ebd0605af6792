//! The blade's physical parameters: Table 2.1's, what tensions the membrane, and the point masses.

use serde::Serialize;

use super::{rpm_to_rad_s, THESIS_SPIN_RATE_RPM};

/// Physical parameters of the blade (thesis Table 2.1). All SI units, named in the field.
#[derive(Debug, Clone, PartialEq)]
pub struct BladeParams {
    /// Number of membrane elements N; the ladder has N + 1 rungs.
    pub elements: usize,
    /// Heliogyro spin rate Omega (rad/s).
    pub spin_rate_rad_s: f64,
    /// Blade span R from root to tip (m).
    pub span_m: f64,
    /// Blade chord c (m).
    pub chord_m: f64,
    /// Tip mass m_tip (kg), a point mass on the span axis.
    pub tip_mass_kg: f64,
    /// Membrane thickness h (m).
    pub thickness_m: f64,
    /// Membrane density rho (kg/m^3).
    pub density_kg_m3: f64,
    /// Linearised material damping constant d (N m^2 s/rad), Eq. 2.11.
    pub damping_n_m2_s_per_rad: f64,
    /// What tensions the membrane: the spin (in flight) or gravity (a blade hanging in the lab).
    pub tension: Tension,
    /// Point masses on the blade (battens, weights), each with its own twist inertia.
    pub point_masses: Vec<PointMass>,
}

/// What holds the membrane taut, and so gives it its twist stiffness `F c^2 / 12`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum Tension {
    /// The spin: `F(x) = Omega^2 [rho A (R^2 - x^2) / 2 + m_tip R + sum m_p x_p]` (outboard of x),
    /// and each rung's propeller stiffness `J Omega^2`.
    Centrifugal,
    /// Gravity on a blade hanging from its root (x downward from the root): `F(x) = g [rho A (R - x)
    /// + m_tip + sum m_p]` (below x). No spin, so no propeller stiffness; `spin_rate_rad_s` is 0.
    Gravity {
        /// Gravitational acceleration g (m/s^2).
        g_m_s2: f64,
    },
}

/// A mass fixed to the blade at one span (a batten, a weight): it adds tension to every element
/// between it and the root, and twist inertia `m r^2` where it sits (shared between the two rungs
/// either side of it, in proportion to its distance from each, so a mass on a rung is on that rung).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PointMass {
    /// Span from the root (m), 0 < x <= R.
    pub span_m: f64,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Radius of gyration about the span axis (m): `c / sqrt(12)` for a batten of uniform mass across
    /// the chord, the distance from the axis for a pair of weights on the two edges, 0 on the axis.
    pub gyration_radius_m: f64,
}

impl PointMass {
    /// Its twist inertia about the span axis, `m r^2` (kg m^2).
    pub fn twist_inertia_kg_m2(&self) -> f64 {
        self.mass_kg * self.gyration_radius_m.powi(2)
    }

    /// The share of its weight element `[a, b]` carries (0 to 1): all of it for an element between
    /// it and the root, none beyond it, the part of the element inboard of it where it sits inside.
    /// This is the element's mean of the step in tension the mass makes.
    fn tension_share(&self, a: f64, b: f64) -> f64 {
        if self.span_m >= b {
            1.0
        } else if self.span_m <= a {
            0.0
        } else {
            (self.span_m - a) / (b - a)
        }
    }
}

impl BladeParams {
    /// Thesis Table 2.1: 19 elements, 1/3 rpm, 200 m, 0.75 m chord, 100 g tip mass, 2.5 um Mylar at
    /// 1.5 g/cm^3, d = 2e-6 N m^2 s/rad.
    pub fn thesis() -> Self {
        Self {
            elements: 19,
            spin_rate_rad_s: rpm_to_rad_s(THESIS_SPIN_RATE_RPM),
            span_m: 200.0,
            chord_m: 0.75,
            tip_mass_kg: 0.1,
            thickness_m: 2.5e-6,
            density_kg_m3: 1500.0,
            damping_n_m2_s_per_rad: 2.0e-6,
            tension: Tension::Centrifugal,
            point_masses: Vec::new(),
        }
    }

    /// The membrane's line density rho h c (kg/m).
    pub fn line_density_kg_m(&self) -> f64 {
        self.density_kg_m3 * self.thickness_m * self.chord_m
    }

    /// The mean tension over the span `[a, b]` (N): the film outboard of (below) it, the tip mass
    /// and the point masses, under the spin or gravity.
    pub fn mean_tension_n(&self, a: f64, b: f64) -> f64 {
        let r = self.span_m;
        let rho_a = self.line_density_kg_m();
        match self.tension {
            Tension::Centrifugal => {
                let mean_r2_minus_x2 = r * r - (a * a + a * b + b * b) / 3.0;
                let area = self.thickness_m * self.chord_m;
                let points: f64 = self
                    .point_masses
                    .iter()
                    .map(|p| p.mass_kg * p.span_m * p.tension_share(a, b))
                    .sum();
                self.spin_rate_rad_s.powi(2)
                    * (0.5 * self.density_kg_m3 * area * mean_r2_minus_x2
                        + self.tip_mass_kg * r
                        + points)
            }
            Tension::Gravity { g_m_s2 } => {
                let points: f64 = self
                    .point_masses
                    .iter()
                    .map(|p| p.mass_kg * p.tension_share(a, b))
                    .sum();
                g_m_s2 * (rho_a * (r - 0.5 * (a + b)) + self.tip_mass_kg + points)
            }
        }
    }

    /// Speed of twist waves at the root (m/s): `sqrt(G / I)` with `G = F(0) c^2 / 12` and
    /// `I = rho h c^3 / 12`, so `sqrt(F(0) / (rho h c))`; in flight without point masses
    /// `Omega sqrt(R^2 / 2 + m_tip R / (rho h c))`.
    pub fn root_wave_speed_m_s(&self) -> f64 {
        if self.tension == Tension::Centrifugal && self.point_masses.is_empty() {
            let r = self.span_m;
            let line_density = self.line_density_kg_m();
            return self.spin_rate_rad_s
                * (0.5 * r * r + self.tip_mass_kg * r / line_density).sqrt();
        }
        (self.mean_tension_n(0.0, 0.0) / self.line_density_kg_m()).sqrt()
    }
}
