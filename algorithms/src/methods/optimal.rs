//! `optimal`: the yardstick of every gap. Fast marching on a grid
//! (`baselines::eikonal`) under J; under path length, by default, the
//! exact shortest path on the visibility graph (`baselines::visibility`,
//! DESIGN.md section 16), fast marching only when `[optimal] solver =
//! "fast_marching"` asks for it as a cross-check.

use super::{Plan, Ready};
use crate::baselines::visibility::VisibilityGraph;
use crate::baselines::{eikonal::Solved, grid_nodes};
use crate::field::fielded::Field;
use crate::outcome::{Outcome, Solution};
use crate::problem::Problem;
use crate::shared::Shared;
use hapf_proto::job::OptimalParams;

/// What `optimal` prepared once a job.
pub enum Optimum {
    /// T on a grid (two, with extrapolation).
    Grid(Solved),
    /// The obstacles' visibility graph, shared by the jobs of every goal on
    /// the workspace in this process; each start adds its own edges.
    Exact(std::sync::Arc<VisibilityGraph>),
}

impl Plan for OptimalParams {
    type Prepared = Optimum;
    const USES_MAP: bool = false;
    /// Fast marching: one eikonal solve (two, at h and 2h, with
    /// extrapolation) serves every start (the rows' train_s);
    /// `iterations` is the fine grid's nodes. Exact: the graph of the
    /// obstacles' vertices and tangents; `iterations` is its nodes.
    fn prepare(&self, problem: &Problem, _: &Shared) -> Result<Ready<Optimum>, String> {
        if self.exact(problem.kind()) {
            let graph = VisibilityGraph::shared(problem.workspace).map_err(|e| format!("the visibility graph failed: {e}"))?;
            let nodes = graph.size().0 as u64;
            return Ok(Ready::measured(Optimum::Exact(graph)).with_iterations(nodes));
        }
        let solved = Solved::new(problem.workspace, problem.goal, &problem.objective, self.resolution, self.extrapolate).map_err(|e| format!("fast marching failed: {e}"))?;
        Ok(Ready::measured(Optimum::Grid(solved)).with_iterations(grid_nodes(problem.workspace, self.resolution)))
    }
    /// Fast marching: the descended, polished path (`cost` is its J_path,
    /// so cost ≥ J*); `cost_native` is T(start), Richardson extrapolated
    /// (2 T_h − T_2h) with `extrapolate`, which may lie on either side of
    /// J* by the grid error, estimated as `grid_error` = |T_h − T_2h|
    /// (the fine grid's error). Exact: `cost` and `cost_native` are the exact
    /// length (segments and arcs r·Δθ); the path samples the arcs just
    /// outside the disks.
    fn solve(&self, optimum: &Optimum, problem: &Problem, _: &Shared, at: usize) -> Outcome {
        let start = problem.starts[at];
        match optimum {
            Optimum::Grid(solved) => match solved.path_from(problem.workspace, &problem.objective, start) {
                Ok(sol) => {
                    let grid_error = sol.value_coarse.map_or(f64::NAN, |vc| (sol.value - vc).abs());
                    Outcome { cost_native: sol.extrapolated, grid_error, ..Outcome::of(Solution::Path(sol.path)) }
                }
                Err(e) => Outcome::failed(e),
            },
            Optimum::Exact(graph) => match graph.shortest(problem.workspace, start, problem.goal) {
                Ok(Some(s)) => Outcome { cost_native: s.length, exact_cost: Some(s.length), grid_error: 0.0, ..Outcome::of(Solution::Path(s.path)) },
                Ok(None) => Outcome::of(Solution::Unreached("no free path joins the start to the goal (the visibility graph has none)".into())),
                Err(e) => Outcome::failed(e),
            },
        }
    }
    fn field(_: &Optimum) -> Option<&dyn Field> {
        None
    }
}
