//! Runs one job: every requested method from every start, and collects the
//! rows and side data into a [`JobResult`]. This is the single entry point
//! that both `coordinator plan` (in-process) and the worker's job loop call,
//! so the two paths cannot drift apart.
//!
//! The one match from a [`Planner`] to the code that runs it is here.

use crate::baselines;
use crate::hapf::runner::run_hapf;
use crate::hapf::{ceiling, energy};
use hapf_proto::job::{Job, JobResult, Planner, Status};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Runs a job to completion. Never panics on numerical trouble: a method
/// that fails produces `failed` rows with a reason, and the others still run.
/// The thesis methods of a job run together, because they share the map,
/// the controller and the offline training.
pub fn run_job(job: &Job) -> JobResult {
    let mut out = JobResult::new(&job.id);
    let thesis: Vec<&Planner> = job.methods.iter().filter(|p| p.method().is_hapf()).collect();
    if !thesis.is_empty() {
        out.absorb(run_hapf(job, &thesis));
    }
    for planner in &job.methods {
        match planner {
            Planner::Harmonic | Planner::Offline(_) | Planner::Online(..) => {} // with the thesis methods above
            Planner::Ceiling(params) => out.absorb(ceiling::run(job, params)),
            Planner::Energy(hapf, params) => out.absorb(energy::run(job, hapf, params)),
            Planner::RrtStar(params) => out.absorb(baselines::run_rrt_star(job, params)),
            Planner::Optimal(params) => out.absorb(baselines::run_optimal(job, params)),
        }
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
