//! Analyses built on the stages: camera resolution along the span, projected blade edges.

pub mod project;
pub mod resolution;
