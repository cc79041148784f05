//! `harmonic`: the untrained field k = α·1, rolled out from every start by
//! the thesis runner (`hapf::runner`).

use super::Plan;
use hapf_proto::job::{Job, JobResult, Planner};
use hapf_proto::methods::harmonic::Settings;

impl Plan for Settings {
    fn plan(&self, job: &Job) -> JobResult {
        crate::hapf::runner::run_hapf(job, &[&Planner::Harmonic(*self)])
    }
}
