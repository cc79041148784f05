//! `roadmap`: the box projection on the sample-graph critic (`box_projection::roadmap`).

use super::{Plan, Ready};
use crate::field::fielded::{failed_to_prepare, Field, Fielded};
use crate::box_projection::roadmap::RoadmapPolicy;
use crate::box_projection::Hjb;
use crate::outcome::Outcome;
use crate::shared::Shared;
use crate::problem::Problem;
use hapf_proto::job::{HapfParams, Method, RoadmapParams};

impl Plan for RoadmapParams {
    type Prepared = Fielded<RoadmapPolicy>;
    const USES_MAP: bool = true;
    /// Samples, graph, Dijkstra (the rows' train_s); `iterations` is the
    /// samples.
    fn prepare(&self, problem: &Problem, shared: &Shared) -> Result<Ready<Self::Prepared>, String> {
        let cost = problem.cost();
        Fielded::prepare(problem, shared, HapfParams::DEFAULT.gamma, self.circulation > 0.0, |_, _| {
            RoadmapPolicy::train(problem.workspace, problem.goal, Hjb::new(problem.kind(), &cost), shared.seed, self).map_err(failed_to_prepare(Method::Roadmap))
        })
        .map(|f| Ready::measured(f).with_iterations(self.samples as u64))
    }
    fn solve(&self, prepared: &Self::Prepared, problem: &Problem, shared: &Shared, at: usize) -> Outcome {
        prepared.fly(problem, shared, at)
    }
    fn field(prepared: &Self::Prepared) -> Option<&dyn Field> {
        Some(prepared)
    }
}
