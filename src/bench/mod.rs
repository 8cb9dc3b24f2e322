//! Benchmarks of the renderer and the files they write.
//!
//! [`stats`] summarises timing samples (median and percentiles); [`report`] writes the results
//! as CSV, Markdown and PNG plots and shows progress while they are measured.

pub mod levels;
pub mod measure;
pub mod pareto;
pub mod report;
pub mod scale;
pub mod setting;
pub mod stats;
pub mod sweep;
pub mod sweep_options;
pub mod sweep_plot;
pub mod sweep_row;
