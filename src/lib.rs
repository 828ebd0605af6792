//! # heliotwist
//!
//! Sense and control the twist of a heliogyro solar-sail blade with a root-mounted camera,
//! after S. M. Smith, *Proximal Blade Twist Feedback Control for Heliogyro Solar Sails*
//! (M.S. thesis, University of Colorado, 2015).
//!
//! The crate follows the data flow of the thesis, one module per stage; configuration stays at the
//! edge: the stages take values, and [`scenario`] is the only module that turns TOML into them.
//!
//! | stage | module | thesis |
//! | --- | --- | --- |
//! | range and finiteness checks, one error type | [`validate`] | - |
//! | membrane-ladder blade dynamics, state space, modes | [`blade`] | ch. 2, Eqs. 2.1-2.16 |
//! | the coned, twisted blade in 3D | [`geometry`] | Eqs. 4.1-4.2 |
//! | pinhole NanoCam, camera files, the root mount | [`camera`] | Table 4.1, Eqs. 4.3-4.4 |
//! | synthetic frames with ground truth | [`render`] | ch. 4 |
//! | the OpenCV adapter: the only code that touches `opencv` | [`cv`] | - |
//! | the per-frame measurement of the differential twist | [`measure`] | ch. 4 |
//! | calibration: the mount, the star field, the lens, dark and flat frames | [`calibrate`] | ch. 4 |
//! | root actuator and friction | [`actuator`] | Table 3.1, Eqs. 3.1-3.5, Fig. 3.9 |
//! | maneuvers, the lag compensator | [`control`] | Figs. 3.4, 3.11, 3.16 |
//! | the outer loop's sensors: ideal, quantised, image | [`sensing`] | ch. 4 |
//! | the closed-loop simulation | [`sim`] | Section 3.2-3.3 |
//! | resolution, projected edges, loop analysis | [`analysis`] | ch. 3-4 |
//! | visualisation (the rerun adapter lives here) | [`viz`] | - |
//! | scenario: TOML sections, validation, builders of the values above | [`scenario`] | Tables 2.1, 3.1, 4.1 |
//! | runs that need a whole scenario: simulate, accuracy, datasets, demo | [`experiment`] | - |
//!
//! Third-party types stay at the edges: OpenCV's `Mat` only inside [`cv`], rerun's
//! archetypes only inside [`viz::rerun_adapter`]. See `ARCHITECTURE.md` for what each module may
//! import; `tests/architecture.rs` enforces it. `examples/library_loop.rs` builds a camera, renders,
//! measures and closes a loop with the library alone.
#![deny(missing_docs)]

pub mod actuator;
pub mod analysis;
pub mod blade;
pub mod calibrate;
pub mod camera;
pub mod control;
pub mod cv;
pub mod experiment;
pub mod geometry;
pub mod identify;
pub mod measure;
pub mod render;
pub mod scenario;
pub mod sensing;
pub mod sim;
pub mod validate;
pub mod viz;
