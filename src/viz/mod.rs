//! Visualisation: rerun recordings and static plots.
//!
//! rerun is reached only through [`rerun_adapter`].

pub mod plot;
pub mod rerun_adapter;
