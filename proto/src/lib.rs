//! Wire and configuration types shared by the hapf coordinator and its workers.
//!
//! This crate holds what both sides of the sweep service must agree on, and
//! nothing that computes a plan:
//! - [`workspace`]: the workspace description (outer boundary and obstacles),
//!   parsed from TOML and validated, so that every later stage may assume a
//!   well-formed geometry;
//! - [`geometry`]: the exact planar predicates that validation, collision
//!   checks and clearances share;
//! - [`sweep`]: the sweep file (the experiment specification) and its axes;
//! - [`job`]: a [`job::Job`] (everything a worker needs, so a worker never
//!   reads a user's file) and a [`job::JobResult`] (the rows it produced);
//! - [`objective`]: what a sweep's rows are scored by (J or path length);
//! - [`resources`]: the up-front estimate of a job's peak memory, and the
//!   check that refuses a sweep whose jobs exceed `[service].max_job_memory`;
//! - [`wire`]: versioned, bincode-2 framed messages between the two sides.
//!   Decoding never panics.
//!
//! Every user-facing failure is an [`error::InputError`] that names the
//! file, the field and the problem; a command stops with an [`error::Error`]
//! (bad input, exit 2, or a failure while running, exit 1).

pub mod error;
pub mod fixtures;
pub mod geometry;
pub mod job;
pub mod map_settings;
pub mod methods;
pub mod objective;
pub mod starts;
pub mod resources;
pub mod row;
pub mod sweep;
pub mod wire;
pub mod workspace;

pub use error::{Error, InputError};
