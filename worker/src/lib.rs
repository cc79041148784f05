//! The worker: the harness that turns a job into rows through the
//! planning interface of `hapf_algorithms`, and the worker process.
//! - [`harness`]: the one place where rows are made: it times `prepare` and
//!   `solve` and scores every outcome under the objective;
//! - [`run_job`]: one job to one result, the single entry point of `plan`
//!   and of the worker;
//! - [`service`]: the worker process and the iceoryx2 transport that the
//!   coordinator shares.

pub mod harness;
pub mod run_job;
pub mod service;
