//! Runs one job: every requested method from every start, and collects the
//! rows and side data into a [`JobResult`]. This is the single entry point
//! that both `coordinator plan` (in-process) and the worker's job loop call,
//! so the two paths cannot drift apart.
//!
//! Each planner runs through its method's module ([`crate::methods::plan`]);
//! the methods of the thesis group (`offline`, `online`) of one job run
//! together in the thesis runner, because they share the map, the
//! controller and the offline training.

use crate::hapf::runner::run_hapf;
use hapf_proto::job::{Job, JobResult, Planner, Status};
use hapf_proto::methods::Group;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Runs a job to completion. Never panics on numerical trouble: a method
/// that fails produces `failed` rows with a reason, and the others still run.
pub fn run_job(job: &Job) -> JobResult {
    let mut out = JobResult::new(&job.id);
    let in_group = |p: &&Planner| p.method().info().group == Group::Thesis;
    let thesis: Vec<&Planner> = job.methods.iter().filter(in_group).collect();
    if thesis.len() > 1 {
        out.absorb(run_hapf(job, &thesis));
    }
    for planner in job.methods.iter().filter(|p| thesis.len() < 2 || !in_group(p)) {
        out.absorb(crate::methods::plan(job, planner));
    }
    // What the map figure draws, from the map the job used (issue 18).
    out.map = crate::map::picture::of_job(job);
    out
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
