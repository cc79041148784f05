//! What to solve, apart from how: OMPL's `ProblemDefinition`.
//!
//! A [`Problem`] is the workspace (which is also the validity checker:
//! `is_free`, `segment_is_free`), the objective, the goal and the starts
//! (with their indices in the sweep). Every method prepares on one and
//! solves it start by start ([`crate::methods::Plan`]); the harness scores
//! every outcome under its objective (`hapf_worker::harness`). The job
//! ([`hapf_proto::job::Job`]) is its wire form, with the settings of how to
//! solve it beside it.

use crate::cost::Quadratic;
use hapf_proto::geometry::Point;
use hapf_proto::job::{CostParams, Job};
use hapf_proto::workspace::Workspace;

/// One goal, its starts and the objective, on one workspace.
pub struct Problem<'a> {
    /// The workspace: the free space and its validity checker.
    pub workspace: &'a Workspace,
    /// The objective every method is scored by: J = ∫ (β|p − p0|² + ρ|u|²) dt
    /// with |u| ≤ ū (DESIGN.md section 8).
    pub objective: Quadratic,
    /// p0.
    pub goal: Point,
    pub starts: &'a [Point],
    /// Each start's index in the sweep (its query's): the rows'
    /// `start_index` and the key of RRT*'s random stream.
    pub start_indices: &'a [usize],
}

impl<'a> Problem<'a> {
    /// The problem a job carries.
    pub fn of_job(job: &'a Job) -> Problem<'a> {
        Problem {
            workspace: &job.workspace,
            objective: Quadratic::new(&job.cost, job.goal),
            goal: job.goal,
            starts: &job.starts,
            start_indices: &job.start_indices,
        }
    }

    /// The objective's parameters (β, ρ, ū): what the critics solve the
    /// HJB equation of and the rollouts integrate.
    pub fn cost(&self) -> CostParams {
        CostParams { beta: self.objective.beta, rho: self.objective.rho, u_max: self.objective.u_max }
    }

    /// The sweep's index of the start at place `at`; `at` itself for a
    /// problem without indices (as [`Job::start_index`]).
    pub fn start_index(&self, at: usize) -> usize {
        self.start_indices.get(at).copied().unwrap_or(at)
    }
}
