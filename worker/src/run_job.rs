//! Runs one job: every requested method from every start, through the
//! harness ([`crate::harness::run`]), which collects the rows and side data
//! into a [`JobResult`]. This is the single entry point that both
//! `coordinator plan` (in-process) and the worker's job loop call, so the
//! two paths cannot drift apart.

use hapf_proto::job::{Job, JobResult, Status};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Runs a job to completion. Never panics on numerical trouble: a method
/// that fails produces `failed` rows with a reason, and the others still run.
pub fn run_job(job: &Job) -> JobResult {
    crate::harness::run(job)
}

/// [`run_job`], with a panic turned into one `failed` row per (method,
/// start) carrying its message, so one broken job does not end a sweep:
/// `plan` and the worker process both call this.
pub fn run_job_guarded(job: &Job) -> JobResult {
    guarded(job, || run_job(job))
}

/// `run()` for `job`, with a panic turned into its failed rows.
pub fn guarded(job: &Job, run: impl FnOnce() -> JobResult) -> JobResult {
    match catch_unwind(AssertUnwindSafe(run)) {
        Ok(r) => r,
        Err(p) => JobResult::given_up(job, Status::Failed, &format!("the job panicked: {}", panic_message(p.as_ref()))),
    }
}

/// The message of a panic payload (a `&str` or a `String`; anything else unnamed).
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}
