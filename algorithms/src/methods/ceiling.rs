//! `ceiling`: the box projection on the fast-marching critic (`box_projection::ceiling`).

use super::{Plan, Ready};
use crate::box_projection::ceiling::CeilingPlan;
use crate::field::fielded::{failed_to_prepare, Field, Fielded};
use crate::box_projection::Hjb;
use crate::outcome::Outcome;
use crate::shared::Shared;
use crate::problem::Problem;
use hapf_proto::job::{CeilingParams, HapfParams, Method};

impl Plan for CeilingParams {
    type Prepared = Fielded<CeilingPlan>;
    const USES_MAP: bool = true;
    /// The coarse critic (and, without a band, the whole fine one); γ is
    /// the default's (it enters only `cost_native`).
    fn prepare(&self, problem: &Problem, shared: &Shared) -> Result<Ready<Self::Prepared>, String> {
        let cost = problem.cost();
        Fielded::prepare(problem, shared, HapfParams::DEFAULT.gamma, self.circulation > 0.0, |_, _| {
            CeilingPlan::prepare(problem.workspace, problem.goal, Hjb::new(problem.kind(), &cost), self).map_err(failed_to_prepare(Method::Ceiling))
        })
        .map(Ready::measured)
    }
    /// The start's banded critic, then the rollout: both in its plan_s.
    fn solve(&self, prepared: &Self::Prepared, problem: &Problem, shared: &Shared, at: usize) -> Outcome {
        prepared.fly(problem, shared, at)
    }
    fn field(prepared: &Self::Prepared) -> Option<&dyn Field> {
        Some(prepared)
    }
}
