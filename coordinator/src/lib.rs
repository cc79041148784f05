//! The hapf coordinator: expands a sweep into jobs, runs them (in-process
//! with `plan`, or across worker processes over iceoryx2 with `run`),
//! journals every row, merges shards and imports maps; the report, plots
//! and export are the `hapf-report` crate's, called on the output folder.
//!
//! It does not depend on the worker or algorithms crates: what it needs of
//! them, running a job in-process and building a map for `probe`, the root
//! binary passes in ([`cli::Backend`]); `run` talks to worker processes
//! through `hapf-ipc` and `hapf_proto::wire`.

pub mod cli;
pub mod expand;
pub mod import;
pub mod plan;
pub mod probe;

pub mod journal;
pub mod service;
pub mod shard;
pub mod sweep_dir;

