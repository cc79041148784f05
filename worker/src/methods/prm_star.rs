//! `prm_star`: one PRM* roadmap per job answering every start (`baselines::prm_star`).

use super::Plan;
use hapf_proto::job::{Job, JobResult, Planner, PrmParams};

impl Plan for PrmParams {
    fn plan(&self, job: &Job) -> JobResult {
        crate::baselines::prm_star::run(job, &Planner::PrmStar(*self), self)
    }
}
