//! `online`: the thesis's adaptive law by the thesis runner
//! (`hapf::runner`). In a job with `offline`, the two run together
//! ([`crate::run_job`]), so the offline training is shared.

use super::Plan;
use hapf_proto::job::{Job, JobResult, Planner};
use hapf_proto::methods::online::Settings;

impl Plan for Settings {
    fn plan(&self, job: &Job) -> JobResult {
        crate::hapf::runner::run_hapf(job, &[&Planner::Online(*self)])
    }
}
