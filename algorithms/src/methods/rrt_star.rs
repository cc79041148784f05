//! `rrt_star`: RRT* under the objective (`baselines::rrt_star`), the
//! reference every method under test is paired with.

use super::{Plan, Ready};
use crate::baselines::{rrt_rng, rrt_star};
use crate::field::fielded::Field;
use crate::outcome::{Outcome, Solution};
use crate::shared::Shared;
use crate::problem::Problem;
use hapf_proto::job::{Anytime, RrtParams};

impl Plan for RrtParams {
    type Prepared = ();
    const USES_MAP: bool = false;
    /// A single-query planner: nothing to prepare.
    fn prepare(&self, _: &Problem, _: &Shared) -> Result<Ready<()>, String> {
        Ok(Ready::untrained(()))
    }
    /// One run from the start on its own random stream (the job seed, the
    /// start's sweep index); `iterations` is the samples drawn, and every
    /// run keeps its anytime curve and tree.
    fn solve(&self, _: &(), problem: &Problem, shared: &Shared, at: usize) -> Outcome {
        let start = problem.starts[at];
        if !problem.workspace.is_free(start) {
            return Outcome::failed(format!("start ({}, {}) is not in the free space", start[0], start[1]));
        }
        let index = problem.start_index(at);
        let o = rrt_star::plan(problem.workspace, start, problem.goal, &problem.objective, self, &mut rrt_rng(shared.seed, index));
        let solution = match o.path {
            Some(path) => Solution::Path(path),
            None => Solution::Unreached(format!("no path to the goal within {} iterations ({} vertices)", o.iterations, o.vertices)),
        };
        Outcome { iterations: Some(o.iterations), anytime: Some(Anytime { start_index: index, checkpoints: o.checkpoints, tree: o.tree }), ..Outcome::of(solution) }
    }
    fn field(_: &()) -> Option<&dyn Field> {
        None
    }
}
