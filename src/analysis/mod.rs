//! Analyses built on the stages: loop margins and frequency responses, camera resolution along the
//! span, projected blade edges.

pub mod export;
pub mod loops;
pub mod project;
pub mod resolution;
