//! Modes identified from time series: a free decay's twist at the visible rungs, measured from
//! frames or by another instrument (a vibrometer), one record or several.
//!
//! - [`era`]: the Eigensystem Realization Algorithm (Juang and Pappa 1985), the realization of any
//!   order from one SVD (so a stabilisation diagram costs one SVD);
//! - [`fit`]: the modes refined by weighted nonlinear least squares on the records themselves
//!   (damped sines with shared frequencies and decay rates, each record its own amplitudes), and
//!   their covariance from the samples' sigmas;
//! - [`series`]: the time series in and out (CSV).
//!
//! Depends on nothing of the crate but [`crate::validate`]: a series from anywhere goes in.

pub mod era;
pub mod fit;
pub mod series;
