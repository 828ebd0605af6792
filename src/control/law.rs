//! The root law in state-space form: whatever the design, the simulation sees one linear law from
//! the reference, the sensed differential twist and the root's angle and rate to the actuator's
//! command, with the law's own states.
//!
//! * [`LinearLaw`]: `xc' = A xc + B v`, `command = c . xc + d . v`, with
//!   `v = [theta_ref, theta_ref', y, theta_1, theta_1']` (rad, rad/s; y = theta_station - theta_1).
//!   The command is the motor current (A) of a motor drive, the torque (N m) of a passive mechanism.
//! * [`OuterLaw`]: the outer loop of a position-source design, `u = K(s) y` (rad of root command per
//!   rad of differential twist), with the reference as a second input for an estimator.
//! * [`RootLaw`]: a position-source design (`I = k_i (theta_ref + u - theta_1)`, Smith's inner loop)
//!   or a general law.

use nalgebra::{Complex, DMatrix, DVector};

use super::discrete::{CommandFilter, DiscreteLaw};

/// Index of theta_ref in the law's input v.
pub const V_REF: usize = 0;
/// Index of theta_ref'.
pub const V_REF_RATE: usize = 1;
/// Index of the sensed differential twist y.
pub const V_Y: usize = 2;
/// Index of the root angle theta_1.
pub const V_ROOT: usize = 3;
/// Index of the root rate theta_1'.
pub const V_ROOT_RATE: usize = 4;
/// Inputs of a law.
pub const LAW_INPUTS: usize = 5;

/// A linear law `xc' = a xc + b v`, `command = c . xc + d . v`.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearLaw {
    /// State matrix (states x states).
    pub a: DMatrix<f64>,
    /// Input matrix (states x 5).
    pub b: DMatrix<f64>,
    /// Output row (states).
    pub c: DVector<f64>,
    /// Feed-through (5).
    pub d: [f64; LAW_INPUTS],
}

impl LinearLaw {
    /// A static law (no states): `command = d . v`.
    pub fn static_gain(d: [f64; LAW_INPUTS]) -> Self {
        Self {
            a: DMatrix::zeros(0, 0),
            b: DMatrix::zeros(0, LAW_INPUTS),
            c: DVector::zeros(0),
            d,
        }
    }

    /// Number of states.
    pub fn states(&self) -> usize {
        self.a.nrows()
    }

    /// The command for law state `xc` and input `v`.
    pub fn command(&self, xc: &[f64], v: &[f64; LAW_INPUTS]) -> f64 {
        let states: f64 = self.c.iter().zip(xc).map(|(c, x)| c * x).sum();
        states + self.d.iter().zip(v).map(|(d, v)| d * v).sum::<f64>()
    }

    /// Whether the command depends on the sensed differential twist at all.
    pub fn uses_sensor(&self) -> bool {
        self.d[V_Y] != 0.0 || self.b.column(V_Y).iter().any(|b| *b != 0.0)
    }
}

/// A position-source design's outer loop: `xo' = a xo + b_y y + b_r theta_ref`,
/// `u = c . xo + d y + d_r theta_ref`.
#[derive(Debug, Clone, PartialEq)]
pub struct OuterLaw {
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Input column for y.
    pub b_y: DVector<f64>,
    /// Input column for theta_ref (an estimator's model input; zero otherwise).
    pub b_r: DVector<f64>,
    /// Output row.
    pub c: DVector<f64>,
    /// Feed-through from y.
    pub d: f64,
    /// Feed-through from theta_ref (a reference scaling; 0 for most designs).
    pub d_r: f64,
}

impl OuterLaw {
    /// No outer loop (u = 0).
    pub fn off() -> Self {
        Self {
            a: DMatrix::zeros(0, 0),
            b_y: DVector::zeros(0),
            b_r: DVector::zeros(0),
            c: DVector::zeros(0),
            d: 0.0,
            d_r: 0.0,
        }
    }

    /// Whether u depends on y.
    pub fn is_on(&self) -> bool {
        self.d != 0.0 || (self.c.iter().any(|c| *c != 0.0) && self.b_y.iter().any(|b| *b != 0.0))
    }

    /// Frequency response from y to u at s = j omega.
    pub fn response(&self, omega_rad_s: f64) -> Complex<f64> {
        let n = self.a.nrows();
        if n == 0 {
            return Complex::new(self.d, 0.0);
        }
        let s = Complex::new(0.0, omega_rad_s);
        let m = DMatrix::<Complex<f64>>::identity(n, n) * s - self.a.map(|v| Complex::new(v, 0.0));
        let b = self.b_y.map(|v| Complex::new(v, 0.0));
        match m.lu().solve(&b) {
            Some(x) => {
                x.iter()
                    .zip(self.c.iter())
                    .map(|(x, c)| x * *c)
                    .sum::<Complex<f64>>()
                    + self.d
            }
            None => Complex::new(f64::INFINITY, 0.0),
        }
    }
}

/// The root law of a design.
#[derive(Debug, Clone, PartialEq)]
pub enum RootLaw {
    /// A position source: the motor current is `k_i (theta_ref + u - theta_1)`, u from the outer law.
    Position {
        /// Inner-loop gain k_i (A/rad).
        inner_gain_a_per_rad: f64,
        /// The outer loop.
        outer: OuterLaw,
    },
    /// Any linear law on v.
    General(LinearLaw),
    /// A position source whose outer loop runs at the camera's frames ([`DiscreteLaw`]): the motor
    /// current is `k_i (theta_ref + u_k - theta_1)`, `u_k` set at each frame's arrival and held.
    /// The continuous part sees the held `u_k` where the other designs see the held measurement.
    Discrete {
        /// Inner-loop gain k_i (A/rad).
        inner_gain_a_per_rad: f64,
        /// The discrete outer loop.
        law: Box<DiscreteLaw>,
    },
}

impl RootLaw {
    /// The law as a [`LinearLaw`].
    pub fn linear(&self) -> LinearLaw {
        match self {
            Self::General(l) => l.clone(),
            Self::Discrete {
                inner_gain_a_per_rad,
                law,
            } => match &law.command_filter {
                Some(cf) => command_filter_law(cf, *inner_gain_a_per_rad),
                None => Self::Position {
                    inner_gain_a_per_rad: *inner_gain_a_per_rad,
                    outer: OuterLaw {
                        d: 1.0,
                        ..OuterLaw::off()
                    },
                }
                .linear(),
            },
            Self::Position {
                inner_gain_a_per_rad: ki,
                outer,
            } => {
                let n = outer.a.nrows();
                let mut b = DMatrix::zeros(n, LAW_INPUTS);
                b.column_mut(V_Y).copy_from(&outer.b_y);
                b.column_mut(V_REF).copy_from(&outer.b_r);
                let mut d = [0.0; LAW_INPUTS];
                d[V_REF] = ki * (1.0 + outer.d_r);
                d[V_Y] = ki * outer.d;
                d[V_ROOT] = -ki;
                LinearLaw {
                    a: outer.a.clone(),
                    b,
                    c: &outer.c * *ki,
                    d,
                }
            }
        }
    }

    /// The same design with its sensor feedback cut (a position design's inner loop alone); a
    /// general law is returned as it is.
    pub fn without_outer_loop(&self) -> Self {
        match self {
            Self::Position {
                inner_gain_a_per_rad,
                ..
            }
            | Self::Discrete {
                inner_gain_a_per_rad,
                ..
            } => Self::Position {
                inner_gain_a_per_rad: *inner_gain_a_per_rad,
                outer: OuterLaw::off(),
            },
            Self::General(_) => self.clone(),
        }
    }

    /// The inner gain of a position design.
    pub fn inner_gain(&self) -> Option<f64> {
        match self {
            Self::Position {
                inner_gain_a_per_rad,
                ..
            }
            | Self::Discrete {
                inner_gain_a_per_rad,
                ..
            } => Some(*inner_gain_a_per_rad),
            Self::General(_) => None,
        }
    }

    /// The outer law of a position design.
    pub fn outer(&self) -> Option<&OuterLaw> {
        match self {
            Self::Position { outer, .. } => Some(outer),
            Self::General(_) | Self::Discrete { .. } => None,
        }
    }

    /// The frame law of a sampled design.
    pub fn frame(&self) -> Option<&DiscreteLaw> {
        match self {
            Self::Discrete { law, .. } => Some(law),
            Self::Position { .. } | Self::General(_) => None,
        }
    }

    /// Whether the law feeds back the sensed differential twist.
    pub fn uses_sensor(&self) -> bool {
        match self {
            Self::Position { outer, .. } => outer.is_on(),
            Self::General(l) => l.uses_sensor(),
            Self::Discrete { .. } => true,
        }
    }
}

/// A frame law's continuous part with a command roll-off ([`CommandFilter`]): the filter's states
/// read the held command (the law's input y), and the inner loop
/// `I = k_i (theta_ref + f_order - theta_1)`.
fn command_filter_law(cf: &CommandFilter, inner_gain_a_per_rad: f64) -> LinearLaw {
    let (m, w, ki) = (cf.order, cf.rate_rad_s, inner_gain_a_per_rad);
    let a = cf.cascade();
    let mut b = DMatrix::zeros(m, LAW_INPUTS);
    b[(0, V_Y)] = w;
    let mut c = DVector::zeros(m);
    c[m - 1] = ki;
    let mut d = [0.0; LAW_INPUTS];
    d[V_REF] = ki;
    d[V_ROOT] = -ki;
    LinearLaw { a, b, c, d }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A first-order outer law k/(s + a): its response is the closed form at any frequency, and the
    /// position design's linear law feeds k_i through from the reference and -k_i from the root.
    #[test]
    fn outer_response_and_position_law() {
        let outer = OuterLaw {
            a: DMatrix::from_element(1, 1, -0.5),
            b_y: DVector::from_element(1, 1.0),
            b_r: DVector::zeros(1),
            c: DVector::from_element(1, 2.0),
            d: 0.0,
            d_r: 0.0,
        };
        for w in [0.01, 0.5, 3.0] {
            let expect = Complex::new(2.0, 0.0) / Complex::new(0.5, w);
            assert!((outer.response(w) - expect).norm() < 1e-12);
        }
        let law = RootLaw::Position {
            inner_gain_a_per_rad: 3.0,
            outer,
        }
        .linear();
        assert_eq!(law.d, [3.0, 0.0, 0.0, -3.0, 0.0]);
        assert_eq!(law.c[0], 6.0);
        assert!(
            (law.command(&[0.1], &[1.0, 0.0, 0.0, 0.5, 0.0]) - (3.0 * 0.5 + 0.6)).abs() < 1e-12
        );
    }
}
