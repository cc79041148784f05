//! `offline`: thesis Algorithm 2 by the thesis runner (`hapf::runner`).
//! In a job with `online`, the two run together ([`crate::run_job`]), so the
//! offline training is shared.

use super::Plan;
use hapf_proto::job::{HapfParams, Job, JobResult, Planner};

impl Plan for HapfParams {
    fn plan(&self, job: &Job) -> JobResult {
        crate::hapf::runner::run_hapf(job, &[&Planner::Offline(*self)])
    }
}
