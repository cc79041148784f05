//! `rrt_star`: RRT* from every start (`baselines::rrt_star`).

use super::Plan;
use hapf_proto::job::{Job, JobResult, RrtParams};

impl Plan for RrtParams {
    fn plan(&self, job: &Job) -> JobResult {
        crate::baselines::run_rrt_star(job, self)
    }
}
