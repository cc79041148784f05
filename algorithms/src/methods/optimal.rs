//! `optimal`: fast marching on a grid (`baselines::eikonal`), the
//! yardstick of every gap.

use super::{Plan, Ready};
use crate::baselines::{eikonal::Solved, grid_nodes};
use crate::field::fielded::Field;
use crate::outcome::{Outcome, Solution};
use crate::shared::Shared;
use crate::problem::Problem;
use hapf_proto::job::OptimalParams;

impl Plan for OptimalParams {
    type Prepared = Solved;
    const USES_MAP: bool = false;
    /// One eikonal solve (two, at h and 2h, with extrapolation) serves
    /// every start (the rows' train_s); `iterations` is the fine grid's nodes.
    fn prepare(&self, problem: &Problem, _: &Shared) -> Result<Ready<Solved>, String> {
        let solved = Solved::new(problem.workspace, problem.goal, &problem.objective, self.resolution, self.extrapolate).map_err(|e| format!("fast marching failed: {e}"))?;
        Ok(Ready::measured(solved).with_iterations(grid_nodes(problem.workspace, self.resolution)))
    }
    /// The descended, polished path (`cost` is its J_path, so cost ≥ J*);
    /// `cost_native` is T(start), Richardson extrapolated (2 T_h − T_2h)
    /// with `extrapolate`, which may lie on either side of J* by the grid
    /// error.
    fn solve(&self, solved: &Solved, problem: &Problem, _: &Shared, at: usize) -> Outcome {
        match solved.path_from(problem.workspace, &problem.objective, problem.starts[at]) {
            Ok(sol) => Outcome { cost_native: sol.extrapolated, ..Outcome::of(Solution::Path(sol.path)) },
            Err(e) => Outcome::failed(e),
        }
    }
    fn field(_: &Solved) -> Option<&dyn Field> {
        None
    }
}
