//! The hapf coordinator: expands a sweep into jobs, runs them (in-process
//! with `plan`, or across worker processes over iceoryx2 with `run`),
//! journals every row, and writes summary.csv, report.md and the plots.

pub mod cli;
pub mod expand;
pub mod export;
pub mod output;
pub mod plan;
pub mod probe;

pub mod journal;
pub mod service;
pub mod shard;

pub mod axes;
pub mod ctx;
pub mod format;
pub mod plots;
pub mod report;
pub mod stats;
pub mod summary;
