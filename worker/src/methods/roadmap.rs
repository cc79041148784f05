//! `roadmap`: Bellman backups on the training samples, ceiling's safe projection (`hapf::roadmap`).

use super::Plan;
use hapf_proto::job::{Job, JobResult, RoadmapParams};

impl Plan for RoadmapParams {
    fn plan(&self, job: &Job) -> JobResult {
        crate::hapf::roadmap::run(job, self)
    }
}
