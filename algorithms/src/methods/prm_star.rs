//! `prm_star`: PRM* under the objective (`baselines::prm_star`): one
//! roadmap per job, one query per start; the milestones (and their edge
//! checks) shared with the process's earlier jobs on the same workspace,
//! milestone count and seed ([`Roadmap::shared`]), which changes no row.

use super::{Plan, Ready};
use crate::baselines::prm_star::{neighbours, Roadmap};
use crate::field::fielded::Field;
use crate::outcome::{Outcome, Solution};
use crate::shared::Shared;
use crate::problem::Problem;
use hapf_proto::job::PrmParams;

impl Plan for PrmParams {
    type Prepared = Roadmap;
    const USES_MAP: bool = false;
    /// The roadmap; `iterations` is its milestones. The rows' `train_s` is
    /// the time this job spent on it: the whole roadmap when the process
    /// kept no matching milestones, else only the goal joined to them and
    /// the Dijkstra from it (the milestones, their edges and the checks
    /// earlier goals did are reused, [`Roadmap::shared`]; every other
    /// column is the same either way).
    fn prepare(&self, problem: &Problem, shared: &Shared) -> Result<Ready<Roadmap>, String> {
        let roadmap = Roadmap::shared(problem.workspace, problem.goal, &problem.objective, self.milestones, shared.seed).map_err(|e| format!("the PRM* roadmap failed: {e}"))?;
        let milestones = roadmap.milestones as u64;
        Ok(Ready::measured(roadmap).with_iterations(milestones))
    }
    /// The start joined to the roadmap and the best path on it.
    fn solve(&self, roadmap: &Roadmap, problem: &Problem, _: &Shared, at: usize) -> Outcome {
        let start = problem.starts[at];
        if !problem.workspace.is_free(start) {
            return Outcome::failed(format!("start ({}, {}) is not in the free space", start[0], start[1]));
        }
        Outcome::of(match roadmap.query(problem.workspace, &problem.objective, start).path {
            Some(path) => Solution::Path(path),
            None => Solution::Unreached(format!("no free edge from the start to the {} nearest roadmap points that reach the goal ({} milestones)", neighbours(roadmap.len() + 1), roadmap.milestones)),
        })
    }
    fn field(_: &Roadmap) -> Option<&dyn Field> {
        None
    }
}
