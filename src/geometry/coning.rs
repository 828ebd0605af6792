//! Coning of the blade under solar pressure (Eq. 4.1), and with the tip mass's tension too:
//! the coned centreline, its normal, and a twisted section's points with their derivatives.

use nalgebra::{Point3, Vector3};
use serde::Serialize;

/// Coning of the blade under solar pressure (Eq. 4.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Coning {
    /// Normal solar pressure p_n (Pa); zero for a flat blade.
    pub solar_pressure_pa: f64,
    /// Membrane thickness t (m).
    pub thickness_m: f64,
    /// Membrane density rho (kg/m^3).
    pub density_kg_m3: f64,
    /// Spin rate Omega (rad/s).
    pub spin_rate_rad_s: f64,
    /// Blade span R (m).
    pub span_m: f64,
    /// The tip mass's centrifugal tension per metre of chord, `m Omega^2 R / c` (N/m): 0 for Eq.
    /// 4.1, which holds the membrane up by its own tension alone. With it the tension is
    /// `T(r) / c = a (R^2 - r^2) + b`, `a = rho t Omega^2 / 2`, `b` this, and the coning slope
    /// balances the pressure outboard of r, `w'(r) = p (R - r) / (a (R^2 - r^2) + b)`, which
    /// integrates in closed form ([`Coning::deflection_m`]); the tip is then level.
    pub tip_tension_n_per_m: f64,
}

impl Coning {
    /// `a = rho t Omega^2 / 2`: the membrane's centrifugal tension per metre of chord per m^2 of
    /// `R^2 - r^2` (N/m^3).
    fn tension_coefficient(&self) -> f64 {
        0.5 * self.thickness_m * self.density_kg_m3 * self.spin_rate_rad_s.powi(2)
    }

    /// The slope and deflection per pascal with the tip mass's tension (a positive
    /// `tip_tension_n_per_m`): `w'(r) / p = (R - r) / Q(r)`, `Q(r) = a (R^2 - r^2) + b = a (D^2 - r^2)`,
    /// `D^2 = R^2 + b / a`; `w(r) / p = R / (2 a D) ln((D + r) / (D - r)) + ln(Q(r) / Q(0)) /
    /// (2 a)` (d/dr of the first term is R / Q, of the second -r / Q). At b = 0 it is Eq. 4.1.
    fn tip_mass_per_pa(&self, r_m: f64) -> (f64, f64) {
        let (a, b, big_r) = (
            self.tension_coefficient(),
            self.tip_tension_n_per_m,
            self.span_m,
        );
        let q = |r: f64| a * (big_r * big_r - r * r) + b;
        let d = (big_r * big_r + b / a).sqrt();
        let slope = (big_r - r_m) / q(r_m);
        let deflection = big_r / (2.0 * a * d) * ((d + r_m) / (d - r_m)).ln()
            + (q(r_m) / q(0.0)).ln() / (2.0 * a);
        (slope, deflection)
    }

    fn scale_m(&self) -> f64 {
        if self.solar_pressure_pa == 0.0 {
            return 0.0; // flat (also for a blade that does not spin: hanging in the lab)
        }
        2.0 * self.solar_pressure_pa
            / (self.thickness_m * self.density_kg_m3 * self.spin_rate_rad_s.powi(2))
    }

    /// Local coning slope beta(r) = dw/dr (rad).
    pub fn slope_rad(&self, r_m: f64) -> f64 {
        if self.solar_pressure_pa == 0.0 {
            return 0.0;
        }
        if self.tip_tension_n_per_m > 0.0 {
            return self.solar_pressure_pa * self.tip_mass_per_pa(r_m).0;
        }
        self.scale_m() / (self.span_m + r_m)
    }

    /// Flapwise deflection w(r) away from the camera (m), w(0) = 0.
    pub fn deflection_m(&self, r_m: f64) -> f64 {
        if self.solar_pressure_pa == 0.0 {
            return 0.0;
        }
        if self.tip_tension_n_per_m > 0.0 {
            return self.solar_pressure_pa * self.tip_mass_per_pa(r_m).1;
        }
        self.scale_m() * ((self.span_m + r_m) / self.span_m).ln()
    }

    /// The blade-frame point at span `r_m`, chordwise coordinate `s_m` (+c/2 leading edge), of a
    /// section twisted by `theta_rad` about the coned span axis (Eq. 4.2 applied locally).
    #[inline]
    pub fn section_point(&self, r_m: f64, s_m: f64, theta_rad: f64) -> Point3<f64> {
        let (centre, normal, _) = self.centre_and_normal(r_m);
        let (sin_t, cos_t) = theta_rad.sin_cos();
        centre + Vector3::x() * (s_m * cos_t) - normal * (s_m * sin_t)
    }

    /// The coned centreline's point (0, r, -w) at span `r_m`, the unit normal toward the camera
    /// side (0, w', 1) / |.| (the tangent is (0, 1, -w')), and the slope w'.
    #[inline]
    fn centre_and_normal(&self, r_m: f64) -> (Point3<f64>, Vector3<f64>, f64) {
        let w = self.deflection_m(r_m);
        let slope = self.slope_rad(r_m);
        let normal = Vector3::new(0.0, slope, 1.0).normalize();
        (Point3::new(0.0, r_m, -w), normal, slope)
    }

    /// [`Coning::section_point`] and its derivatives: per radian of the section's twist, and per
    /// pascal of solar pressure (the coning's scale grows linearly with it).
    #[inline]
    pub fn section_point_with_derivatives(
        &self,
        r_m: f64,
        s_m: f64,
        theta_rad: f64,
    ) -> (Point3<f64>, Vector3<f64>, Vector3<f64>) {
        let (centre, normal, slope) = self.centre_and_normal(r_m);
        let (sin_t, cos_t) = theta_rad.sin_cos();
        let point = centre + Vector3::x() * (s_m * cos_t) - normal * (s_m * sin_t);
        let grow = 1.0 + slope * slope;
        let per_theta = -Vector3::x() * (s_m * sin_t) - normal * (s_m * cos_t);
        // d scale / d pressure; the deflection is scale x ln((R + r) / R), the slope
        // scale / (R + r), and the unit normal (0, slope, 1) / sqrt(1 + slope^2) turns by
        // (0, 1, -slope) / (1 + slope^2)^(3/2) per unit of slope.
        let normal_per_slope = Vector3::new(0.0, 1.0, -slope) / (grow * grow.sqrt());
        if self.tip_tension_n_per_m > 0.0 {
            let (slope_per_pa, deflection_per_pa) = self.tip_mass_per_pa(r_m);
            let per_pa = Vector3::new(0.0, 0.0, -deflection_per_pa)
                - normal_per_slope * (s_m * sin_t * slope_per_pa);
            return (point, per_theta, per_pa);
        }
        let scale_per_pa =
            2.0 / (self.thickness_m * self.density_kg_m3 * self.spin_rate_rad_s.powi(2));
        let sum = self.span_m + r_m;
        let per_pa = (Vector3::new(0.0, 0.0, -((sum / self.span_m).ln()))
            - normal_per_slope * (s_m * sin_t / sum))
            * scale_per_pa;
        (point, per_theta, per_pa)
    }

    /// Deflection at the tip (m).
    pub fn tip_deflection_m(&self) -> f64 {
        self.deflection_m(self.span_m)
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::super::{PHYSICAL_SOLAR_PRESSURE_1AU_PA, THESIS_SOLAR_PRESSURE_PA};
    use super::*;

    /// Table 2.1's blade coned by `p` (Pa) as Eq. 4.1 has it.
    pub(in crate::geometry) fn thesis_coning(p: f64) -> Coning {
        Coning {
            solar_pressure_pa: p,
            thickness_m: 2.5e-6,
            density_kg_m3: 1500.0,
            spin_rate_rad_s: std::f64::consts::PI / 90.0,
            span_m: 200.0,
            tip_tension_n_per_m: 0.0,
        }
    }

    /// The section point's derivatives against central differences, at the thesis's coning and
    /// ten times it (where the normal's turn matters more), both edges, twists to 60 deg: to 1e-8
    /// relative (the differences' own error at the steps used is ~1e-10).
    #[test]
    fn section_derivatives_match_differences() {
        for p in [9.23e-7, 9.23e-6] {
            let c = thesis_coning(p);
            for (r, s, theta) in [
                (52.6, 0.375, 0.2),
                (10.0, -0.375, -1.05),
                (150.0, 0.375, 0.7),
            ] {
                let (point, per_theta, per_pa) = c.section_point_with_derivatives(r, s, theta);
                assert_eq!(point, c.section_point(r, s, theta));
                let h = 1e-6;
                let fd_theta = (c.section_point(r, s, theta + h)
                    - c.section_point(r, s, theta - h))
                    / (2.0 * h);
                let dp = p * 1e-4;
                let (up, down) = (thesis_coning(p + dp), thesis_coning(p - dp));
                let fd_pa =
                    (up.section_point(r, s, theta) - down.section_point(r, s, theta)) / (2.0 * dp);
                assert!(
                    (per_theta - fd_theta).norm() < 1e-8 * fd_theta.norm(),
                    "{per_theta:?} {fd_theta:?}"
                );
                assert!(
                    (per_pa - fd_pa).norm() < 1e-8 * fd_pa.norm(),
                    "{per_pa:?} {fd_pa:?}"
                );
            }
        }
    }

    /// The tip mass's coning against three independent values: the slope balance integrated by
    /// Simpson's rule (its own formula, not the closed form's; 1e-9 m), Eq. 4.1 as the tip
    /// tension vanishes (1e-9 relative at b = 1e-12 N/m), and the taut-string limit of a tip
    /// tension far above the membrane's, `w = p (R r - r^2 / 2) / b` (1e-3 relative at a
    /// million times the membrane's). The pressure derivative of a section point against a
    /// central difference (1e-6 relative). Table 2.1's blade with 100 g at the tip (b = m Omega^2
    /// R / c = 0.0325 N/m) cones 0.177 m at the thesis's pressure, flatter than Eq. 4.1's 0.28 m.
    #[test]
    fn tip_mass_coning() {
        let m_tip = 0.1;
        let omega = std::f64::consts::PI / 90.0;
        let b = m_tip * omega * omega * 200.0 / 0.75;
        let c = Coning {
            tip_tension_n_per_m: b,
            ..thesis_coning(THESIS_SOLAR_PRESSURE_PA)
        };
        let a = 0.5 * 2.5e-6 * 1500.0 * omega * omega;
        let slope =
            |r: f64| THESIS_SOLAR_PRESSURE_PA * (200.0 - r) / (a * (200.0f64.powi(2) - r * r) + b);
        let simpson = |end: f64| {
            let n = 2000;
            let h = end / n as f64;
            (0..=n)
                .map(|i| {
                    let w = if i == 0 || i == n {
                        1.0
                    } else if i % 2 == 1 {
                        4.0
                    } else {
                        2.0
                    };
                    w * slope(i as f64 * h)
                })
                .sum::<f64>()
                * h
                / 3.0
        };
        for r in [10.0, 52.63, 150.0, 200.0] {
            let (num, closed) = (simpson(r), c.deflection_m(r));
            assert!((num - closed).abs() < 1e-9, "{r}: {num} {closed}");
            assert!((slope(r) - c.slope_rad(r)).abs() < 1e-15);
        }
        // More tension holds the blade flatter than Eq. 4.1 everywhere.
        let eq41_tip = thesis_coning(THESIS_SOLAR_PRESSURE_PA).tip_deflection_m();
        assert!(c.tip_deflection_m() < eq41_tip);
        assert_eq!(c.slope_rad(200.0), 0.0);
        let eq41 = thesis_coning(THESIS_SOLAR_PRESSURE_PA);
        let faint = Coning {
            tip_tension_n_per_m: 1e-12,
            ..eq41
        };
        for r in [10.0, 100.0, 199.0] {
            assert!((faint.deflection_m(r) / eq41.deflection_m(r) - 1.0).abs() < 1e-9);
        }
        let taut = Coning {
            tip_tension_n_per_m: 1e6 * a * 200.0 * 200.0,
            ..eq41
        };
        let r = 120.0;
        let string =
            THESIS_SOLAR_PRESSURE_PA * (200.0 * r - 0.5 * r * r) / taut.tip_tension_n_per_m;
        assert!((taut.deflection_m(r) / string - 1.0).abs() < 1e-3);
        let (_, _, per_pa) = c.section_point_with_derivatives(80.0, 0.375, 0.3);
        let dp = 1e-9;
        let at = |p: f64| {
            Coning {
                solar_pressure_pa: p,
                ..c
            }
            .section_point(80.0, 0.375, 0.3)
        };
        let numeric = (at(c.solar_pressure_pa + dp) - at(c.solar_pressure_pa - dp)) / (2.0 * dp);
        assert!(
            (numeric - per_pa).norm() < 1e-6 * per_pa.norm(),
            "{numeric} {per_pa}"
        );
    }

    /// Eq. 4.1 integrated in closed form vs a numerical (Simpson) integral of the slope, and the
    /// thesis's 0.28 m at p_n = 9.23e-7 Pa; 2.75 m at the physical 9.08e-6 Pa.
    #[test]
    fn coning_deflection() {
        let c = thesis_coning(THESIS_SOLAR_PRESSURE_PA);
        let n = 1000;
        let h = 200.0 / n as f64;
        let simpson: f64 = (0..=n)
            .map(|i| {
                let wgt = if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                wgt * c.slope_rad(i as f64 * h)
            })
            .sum::<f64>()
            * h
            / 3.0;
        assert!((simpson - c.tip_deflection_m()).abs() < 1e-9);
        assert!(
            (c.tip_deflection_m() - 0.28).abs() < 0.001,
            "{}",
            c.tip_deflection_m()
        );
        let phys = thesis_coning(PHYSICAL_SOLAR_PRESSURE_1AU_PA).tip_deflection_m();
        assert!((phys - 2.75).abs() < 0.01, "{phys}");
    }
}
