//! Runs one job: every requested method from every start, and collects the
//! rows and side data into a [`JobResult`]. This is the single entry point
//! that both `coordinator plan` (in-process) and the worker's job loop call,
//! so the two paths cannot drift apart.

use crate::baselines::run_baselines;
use crate::hapf::runner::run_hapf;
use hapf_proto::job::{Job, JobResult};

/// Runs a job to completion. Never panics on numerical trouble: a method
/// that fails produces `failed` rows with a reason, and the others still run.
/// The HAPF methods and the baselines of one job are disjoint sets (see
/// the coordinator's expansion), but a hand-made job may ask for both.
pub fn run_job(job: &Job) -> JobResult {
    let hapf = run_hapf(job);
    let base = run_baselines(job);
    let mut rows = hapf.rows;
    rows.extend(base.rows);
    let mut trajectories = hapf.trajectories;
    trajectories.extend(base.trajectories);
    JobResult { job: job.id.clone(), rows, training: hapf.training, trajectories, anytime: base.anytime, value: hapf.value }
}
