//! `optimal`: fast marching and the descended, polished path (`baselines::eikonal`).

use super::Plan;
use hapf_proto::job::{Job, JobResult, OptimalParams};

impl Plan for OptimalParams {
    fn plan(&self, job: &Job) -> JobResult {
        crate::baselines::run_optimal(job, self)
    }
}
