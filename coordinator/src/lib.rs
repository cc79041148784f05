//! The hapf coordinator: expands a sweep into jobs, runs them (in-process
//! with `plan`, or across worker processes over iceoryx2 with `run`),
//! journals every row, and writes summary.csv, report.md and the plots.
//!
//! It does not depend on the worker crate (the algorithms): what it needs
//! of it, running a job in-process and building a map for `probe`, the root
//! binary passes in ([`cli::Backend`]); `run` talks to worker processes
//! through `hapf-ipc` and `hapf_proto::wire`; the report and plots read the
//! output folder alone.

pub mod cli;
pub mod expand;
pub mod export;
pub mod import;
pub mod kept;
pub mod output;
pub mod plan;
pub mod probe;

pub mod journal;
pub mod service;
pub mod shard;
pub mod sweep_dir;

pub mod axes;
pub mod ctx;
pub mod format;
pub mod plots;
pub mod report;
pub mod stats;
pub mod summary;
