//! `ceiling`: the box projection on the fast-marching critic (`hapf::ceiling`).

use super::Plan;
use hapf_proto::job::{CeilingParams, Job, JobResult};

impl Plan for CeilingParams {
    fn plan(&self, job: &Job) -> JobResult {
        crate::hapf::ceiling::run(job, self)
    }
}
