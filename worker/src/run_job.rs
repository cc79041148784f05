//! Runs one job: every requested method from every start, and collects the
//! rows and side data into a [`JobResult`]. This is the single entry point
//! that both `coordinator plan` (in-process) and the worker's job loop call,
//! so the two paths cannot drift apart.

use hapf_proto::job::{Job, JobResult, RunRow};

/// Runs a job to completion. Never panics on numerical trouble: a method
/// that fails produces `failed` rows with a reason.
pub fn run_job(job: &Job) -> JobResult {
    // TEMPORARY (lead): replaced once hapf_job::run_hapf and
    // baselines::run_baselines exist.
    let mut rows = Vec::new();
    for &m in &job.methods {
        for s in 0..job.starts.len() {
            rows.push(RunRow::template(job, m, s).failed("method not wired yet"));
        }
    }
    JobResult { job: job.id.clone(), rows, training: vec![], trajectories: vec![], anytime: vec![], value: None }
}
