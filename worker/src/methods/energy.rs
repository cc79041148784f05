//! `energy`: policy iteration with the physical energy and a barrier (`hapf::energy`).

use super::Plan;
use hapf_proto::job::{Job, JobResult};
use hapf_proto::methods::energy::Settings;

impl Plan for Settings {
    fn plan(&self, job: &Job) -> JobResult {
        crate::hapf::energy::run(job, &self.hapf, &self.energy)
    }
}
