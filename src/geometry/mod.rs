//! The deformed blade in 3D: coning from solar pressure (Eq. 4.1) and twist (Eq. 4.2), in the
//! blade frame N of [`crate::camera::mount`] (x chordwise to the leading edge, y spanwise, z toward
//! the camera).
//!
//! # Coning (Eq. 4.1)
//!
//! The local coning slope is `beta(r) = 2 p_n / (t rho Omega^2 (R + r))`; integrating from the root,
//! the flapwise deflection is `w(r) = 2 p_n / (t rho Omega^2) ln((R + r) / R)`, away from the camera
//! (the Sun-lit side is the camera side), so the coned centreline is `(0, r, -w(r))`. Eq. 4.1 uses the
//! membrane's own centrifugal stress only, so the tip mass does not enter it. With Table 2.1's blade
//! the tip deflection is `2 ln 2 p_n / (t rho Omega^2) = 3.03e5 m/Pa * p_n`: the thesis's 0.28 m needs
//! p_n = 9.23e-7 Pa; a perfect reflector facing the Sun at 1 AU feels 9.08e-6 Pa and cones 2.75 m.
//! With the tip mass's tension as well (`Coning::tip_tension_n_per_m`, `[geometry] coning =
//! "tip-mass"`) the slope balances the pressure outboard against the whole tension and the tip
//! is level: 100 g flattens the thesis's 0.28 m to 0.18 m, and 1 AU's 2.75 m to 1.74 m.
//!
//! # Twist (Eq. 4.2)
//!
//! A chord point at chordwise coordinate `s` (m, +c/2 = leading edge) of a section twisted by
//! `theta` (rad, differential twist theta_i - theta_1) sits at
//! `centre(r) + s cos(theta) x_N - s sin(theta) n(r)`, Eq. 4.2's rotation about the span axis applied
//! about the *coned* local span axis, `n(r)` being the coned surface normal. (Applying Eq. 4.2 about
//! the root's y axis after coning, literally, would swing the coned centreline sideways by
//! `w sin(theta)`, which a twist does not do.) Between the geometry's sections the twist is a smooth
//! cubic through them ([`DeformedBlade::twist_at`]); the dynamics ladder's rung angles reach the
//! sections linearly in span ([`DeformedBlade::from_rung_angles`]), as in the membrane ladder.

mod coning;

pub use coning::Coning;

use nalgebra::Point3;
use serde::{Deserialize, Serialize};

/// Thesis value of the solar pressure that reproduces its 0.28 m tip deflection (Pa).
pub const THESIS_SOLAR_PRESSURE_PA: f64 = 9.23e-7;
/// Radiation pressure on a perfect reflector facing the Sun at 1 AU, 2 * 1361 W/m^2 / c (Pa).
pub const PHYSICAL_SOLAR_PRESSURE_1AU_PA: f64 = 2.0 * 1361.0 / 299_792_458.0;

/// Static differential-twist profiles along the span, in the spirit of thesis Fig. 4.4, as functions
/// of `xi = r / R` with amplitude `A` (the twist at the profile's peak).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TwistProfile {
    /// `A xi`: a constant twist rate, root to tip.
    Uniform,
    /// `A (2 xi - xi^2)`: rises from the root and flattens at the free tip, as the blade lags a
    /// collective pitch command.
    Collective,
    /// `A sin(pi xi)`: peaks mid-span and returns at the tip, as in a cyclic maneuver.
    Cyclic,
}

impl crate::validate::Named for TwistProfile {
    const NAMES: &'static [(&'static str, Self)] = &[
        ("uniform", Self::Uniform),
        ("collective", Self::Collective),
        ("cyclic", Self::Cyclic),
    ];
}

impl TwistProfile {
    /// Twist (rad) at span fraction `xi` for amplitude `amplitude_rad`.
    pub fn twist_rad(self, xi: f64, amplitude_rad: f64) -> f64 {
        amplitude_rad
            * match self {
                TwistProfile::Uniform => xi,
                TwistProfile::Collective => 2.0 * xi - xi * xi,
                TwistProfile::Cyclic => (std::f64::consts::PI * xi).sin(),
            }
    }
}

/// Why a blade shape cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// A rung-angle vector does not match the rung positions.
    #[error("rung angles: got {got} values, expected {expected} (one per rung)")]
    WrongLength {
        /// Values given.
        got: usize,
        /// Values expected.
        expected: usize,
    },
    /// A value is NaN or infinite.
    #[error("{what} has a non-finite value at index {index}")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Where.
        index: usize,
    },
}

/// The two edge points of a blade section, in the blade frame N (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionEdges {
    /// Leading edge (+c/2).
    pub leading: Point3<f64>,
    /// Trailing edge (-c/2).
    pub trailing: Point3<f64>,
}

/// What a blade shape is built on: how finely it is sampled, its chord and its coning.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BladeGeometry {
    /// Geometry elements (rungs - 1) along the span, equally spaced.
    pub elements: usize,
    /// Chord c (m).
    pub chord_m: f64,
    /// The coning (Eq. 4.1); its span is the blade's.
    pub coning: Coning,
}

impl BladeGeometry {
    /// The geometry rungs' span positions (m), root to tip.
    pub fn rung_span_m(&self) -> Vec<f64> {
        let span = self.coning.span_m;
        (0..=self.elements)
            .map(|i| span * i as f64 / self.elements as f64)
            .collect()
    }

    /// The same geometry with another solar pressure behind the coning.
    pub fn with_solar_pressure(&self, solar_pressure_pa: f64) -> Self {
        Self {
            coning: Coning {
                solar_pressure_pa,
                ..self.coning
            },
            ..*self
        }
    }
}

/// The coned, twisted blade: rung positions and differential twists plus the coning and chord.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeformedBlade {
    /// Span position of each geometry rung (m), root first, ascending, last = span.
    pub rung_span_m: Vec<f64>,
    /// Differential twist theta_i - theta_1 of each rung (rad); the root's is zero.
    pub twist_rad: Vec<f64>,
    /// Chord (m).
    pub chord_m: f64,
    /// Coning.
    pub coning: Coning,
}

impl DeformedBlade {
    /// The geometry's equal elements with a static profile of amplitude `amplitude_rad`.
    pub fn from_profile(
        geometry: &BladeGeometry,
        profile: TwistProfile,
        amplitude_rad: f64,
    ) -> Self {
        let span = geometry.coning.span_m;
        let rung_span_m = geometry.rung_span_m();
        let twist_rad = rung_span_m
            .iter()
            .map(|r| profile.twist_rad(r / span, amplitude_rad))
            .collect();
        Self {
            rung_span_m,
            twist_rad,
            chord_m: geometry.chord_m,
            coning: geometry.coning,
        }
    }

    /// The geometry's equal elements whose twist is interpolated (linearly in span) from the
    /// absolute rung angles of the dynamics model, minus the root's: the camera pitches with the root.
    pub fn from_rung_angles(
        geometry: &BladeGeometry,
        dynamics_rung_span_m: &[f64],
        dynamics_rung_angle_rad: &[f64],
    ) -> Result<Self, GeometryError> {
        if dynamics_rung_angle_rad.len() != dynamics_rung_span_m.len()
            || dynamics_rung_span_m.len() < 2
        {
            return Err(GeometryError::WrongLength {
                got: dynamics_rung_angle_rad.len(),
                expected: dynamics_rung_span_m.len(),
            });
        }
        if let Some(index) = dynamics_rung_angle_rad.iter().position(|v| !v.is_finite()) {
            return Err(GeometryError::NonFinite {
                what: "rung angles",
                index,
            });
        }
        let root = dynamics_rung_angle_rad[0];
        let rung_span_m = geometry.rung_span_m();
        let twist_rad = rung_span_m
            .iter()
            .map(|&r| interpolate(dynamics_rung_span_m, dynamics_rung_angle_rad, r) - root)
            .collect();
        Ok(Self {
            rung_span_m,
            twist_rad,
            chord_m: geometry.chord_m,
            coning: geometry.coning,
        })
    }

    /// Differential twist at span position `r_m` (rad): a cubic through the rungs' twists with
    /// each rung's slope from the parabola through it and its neighbours ([`smooth_interpolate`]),
    /// so a smooth profile sampled at the rungs comes back smooth (a quadratic exactly) and the
    /// membrane has no kink in its twist at a section. (Linear between the sections, until
    /// 2026-12-15, the membrane's twist sagged between them by 1e-4 of a sine's amplitude on the
    /// default 51 sections, which a smooth model of the twist read as a bias; docs/validation.md,
    /// "Where the error comes from".)
    pub fn twist_at(&self, r_m: f64) -> f64 {
        smooth_interpolate(&self.rung_span_m, &self.twist_rad, r_m)
    }

    /// The blade-frame point at span `r_m` and chordwise coordinate `s_m` (+c/2 leading edge).
    pub fn point_in_blade(&self, r_m: f64, s_m: f64) -> Point3<f64> {
        self.coning.section_point(r_m, s_m, self.twist_at(r_m))
    }

    /// Leading- and trailing-edge points of the section at span `r_m`.
    pub fn edges_at(&self, r_m: f64) -> SectionEdges {
        let half = self.chord_m / 2.0;
        SectionEdges {
            leading: self.point_in_blade(r_m, half),
            trailing: self.point_in_blade(r_m, -half),
        }
    }
}

/// The edge scallop: how far the membrane's edge lies inside +/-c/2 at span `r_m` (m) when it sags
/// between rungs `rung_spacing_m` apart (rungs at its multiples, the root's at 0): `depth_m
/// sin^2(pi r / spacing)`, zero at each rung and the depth midway. Zero for no depth or spacing.
pub fn scallop_inset_m(rung_spacing_m: f64, depth_m: f64, r_m: f64) -> f64 {
    if depth_m == 0.0 || rung_spacing_m <= 0.0 {
        return 0.0;
    }
    depth_m * (std::f64::consts::PI * r_m / rung_spacing_m).sin().powi(2)
}

/// Piecewise-cubic (Hermite) interpolation of `values` at `x` over ascending `xs`, clamped at the
/// ends: through every value, each node's slope that of the parabola through it and its two
/// neighbours (at an end, through the end's three nodes), so the curve and its slope are
/// continuous and a quadratic is reproduced exactly. Two nodes give the straight line.
pub fn smooth_interpolate(xs: &[f64], values: &[f64], x: f64) -> f64 {
    let n = xs.len();
    if n < 3 {
        return interpolate(xs, values, x);
    }
    if x <= xs[0] {
        return values[0];
    }
    if x >= xs[n - 1] {
        return values[n - 1];
    }
    let secant = |i: usize| (values[i + 1] - values[i]) / (xs[i + 1] - xs[i]);
    // The parabola through nodes j - 1, j, j + 1: its slope at node i (one of the three).
    let slope = |i: usize| {
        let j = i.clamp(1, n - 2);
        let (left, right) = (secant(j - 1), secant(j));
        let c = (right - left) / (xs[j + 1] - xs[j - 1]);
        left + c * (2.0 * xs[i] - xs[j - 1] - xs[j])
    };
    let i = xs.partition_point(|&v| v <= x).clamp(1, n - 1) - 1;
    let h = xs[i + 1] - xs[i];
    let t = (x - xs[i]) / h;
    let (t2, t3) = (t * t, t * t * t);
    (2.0 * t3 - 3.0 * t2 + 1.0) * values[i]
        + (t3 - 2.0 * t2 + t) * h * slope(i)
        + (3.0 * t2 - 2.0 * t3) * values[i + 1]
        + (t3 - t2) * h * slope(i + 1)
}

/// Piecewise-linear interpolation of `values` at `x` over ascending `xs`, clamped at the ends.
fn interpolate(xs: &[f64], values: &[f64], x: f64) -> f64 {
    let n = xs.len();
    if x <= xs[0] {
        return values[0];
    }
    if x >= xs[n - 1] {
        return values[n - 1];
    }
    let i = xs.partition_point(|&v| v <= x).clamp(1, n - 1);
    let t = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
    values[i - 1] + t * (values[i] - values[i - 1])
}

#[cfg(test)]
mod tests {
    use super::coning::tests::thesis_coning;
    use super::*;

    /// Edges stay a chord apart, and the twist of the section is recovered from them.
    #[test]
    fn edges_span_the_chord_with_the_twist() {
        let geometry = BladeGeometry {
            elements: 51,
            chord_m: 0.75,
            coning: thesis_coning(THESIS_SOLAR_PRESSURE_PA),
        };
        let blade =
            DeformedBlade::from_profile(&geometry, TwistProfile::Collective, 45f64.to_radians());
        for r in [10.0, 52.63, 150.0, 200.0] {
            let SectionEdges {
                leading: le,
                trailing: te,
            } = blade.edges_at(r);
            assert!(((le - te).norm() - 0.75).abs() < 1e-12);
            let d = le - te;
            // Twist about the (nearly y) span axis: angle of the chord line below x_N.
            let measured = (-d.z).atan2(d.x);
            let slope = thesis_coning(THESIS_SOLAR_PRESSURE_PA).slope_rad(r);
            assert!((measured - blade.twist_at(r)).abs() < slope.powi(2) + 1e-12);
        }
    }

    /// The smooth interpolation against closed forms: a quadratic on uneven nodes to 1e-12 (the
    /// parabola slopes make it exact); a sine on the default 51 even sections over 200 m at its
    /// leading-order error (below), where the straight chords sag by more than 1e-4 of the
    /// amplitude; two nodes give the line.
    #[test]
    fn smooth_interpolation_holds_quadratics_and_sines() {
        let xs = [0.0, 1.0, 2.5, 3.0, 4.5, 7.0];
        let q = |x: f64| 0.3 - 1.7 * x + 0.45 * x * x;
        let ys: Vec<f64> = xs.iter().map(|&x| q(x)).collect();
        for k in 0..=700 {
            let x = k as f64 * 0.01;
            assert!(
                (smooth_interpolate(&xs, &ys, x) - q(x)).abs() < 1e-12,
                "{x}"
            );
        }
        let nodes: Vec<f64> = (0..=51).map(|i| 200.0 * i as f64 / 51.0).collect();
        let sine = |x: f64| (std::f64::consts::PI * x / 200.0).sin();
        let ys: Vec<f64> = nodes.iter().map(|&x| sine(x)).collect();
        let (mut ends, mut inner, mut sag) = (0.0f64, 0.0f64, 0.0f64);
        for k in 0..=2000 {
            let x = 0.1 * k as f64;
            let e = (smooth_interpolate(&nodes, &ys, x) - sine(x)).abs();
            if (nodes[1]..=nodes[50]).contains(&x) {
                inner = inner.max(e);
            } else {
                ends = ends.max(e);
            }
            sag = sag.max((interpolate(&nodes, &ys, x) - sine(x)).abs());
        }
        // Inside, each slope errs by h^2 f''' / 6 and the segment carries it as h e t (1 - t)
        // (1 - 2 t), at most 0.0962 h e: (pi h / 200)^3 0.0962 / 6 = 3.75e-6 of the amplitude. At
        // the ends the one-sided slopes err twice as much, carried by up to 4/27 h e: 1.2e-5,
        // plus the next node's share.
        let bound = (std::f64::consts::PI / 51.0).powi(3) * 0.0962 / 6.0;
        assert!(
            inner < 1.01 * bound && inner > 0.9 * bound,
            "{inner} vs {bound}"
        );
        assert!(ends < 2e-5, "{ends}");
        assert!(sag > 1e-4, "{sag}");
        assert!((smooth_interpolate(&[0.0, 2.0], &[1.0, 3.0], 0.5) - 1.5).abs() < 1e-15);
    }

    #[test]
    fn interpolates_dynamics_rungs_relative_to_root() {
        let spans = [0.0, 100.0, 200.0];
        let angles = [0.1, 0.3, 0.2];
        let geometry = BladeGeometry {
            elements: 4,
            chord_m: 0.75,
            coning: thesis_coning(0.0),
        };
        let blade = DeformedBlade::from_rung_angles(&geometry, &spans, &angles).expect("ok");
        let expected = [0.0, 0.1, 0.2, 0.15, 0.1];
        for (t, e) in blade.twist_rad.iter().zip(expected) {
            assert!((t - e).abs() < 1e-12, "{t} vs {e}");
        }
        let err = DeformedBlade::from_rung_angles(&geometry, &spans, &angles[..2]);
        assert!(matches!(err, Err(GeometryError::WrongLength { .. })));
    }
}
