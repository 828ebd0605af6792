//! # heliotwist
//!
//! Sense and control the twist of a heliogyro solar-sail blade with a root-mounted camera,
//! after S. M. Smith, *Proximal Blade Twist Feedback Control for Heliogyro Solar Sails*
//! (M.S. thesis, University of Colorado, 2015).
//!
//! The crate follows the data flow of the thesis, one module per stage:
//!
//! | stage | module | thesis |
//! | --- | --- | --- |
//! | scenario: parameters with units, defaults, validation | [`scenario`] | Tables 2.1, 3.1, 4.1 |
//! | membrane-ladder blade dynamics, state space, modes | [`blade`] | ch. 2, Eqs. 2.1-2.16 |
//! | pinhole NanoCam, camera files, the root mount | [`camera`] | Table 4.1, Eqs. 4.3-4.4 |
//! | the coned, twisted blade in 3D | [`geometry`] | Eqs. 4.1-4.2 |
//! | root actuator and friction | [`actuator`] | Table 3.1, Eqs. 3.1-3.5, Fig. 3.9 |
//! | maneuvers, inner and outer loops, sensor models | [`control`] | Figs. 3.4, 3.11, 3.16 |
//! | the closed-loop simulation | [`sim`] | Section 3.2-3.3 |
//! | resolution, projected edges, loop analysis | [`analysis`] | ch. 3-4 |
//! | synthetic frames with ground truth | [`render`] | ch. 4 |
//! | frame measurement (the OpenCV adapter lives here) | [`measure`] | ch. 4 |
//! | visualisation (the rerun adapter lives here) | [`viz`] | - |
//!
//! Third-party types stay at the edges: OpenCV's `Mat` only inside [`measure::cv`], rerun's
//! archetypes only inside [`viz::rerun_adapter`]. See `ARCHITECTURE.md` for what each module may
//! depend on.
#![deny(missing_docs)]

pub mod actuator;
pub mod analysis;
pub mod blade;
pub mod camera;
pub mod control;
pub mod geometry;
pub mod measure;
pub mod render;
pub mod scenario;
pub mod sim;
pub mod viz;
