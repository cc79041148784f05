//! What to solve, apart from how: OMPL's `ProblemDefinition`.
//!
//! A [`Problem`] is the workspace (which is also the validity checker:
//! `is_free`, `segment_is_free`), the objective, the goal and the starts
//! (with their indices in the sweep). Every method prepares on one and
//! solves it start by start ([`crate::methods::Plan`]); the harness scores
//! every outcome under its objective (`hapf_worker::harness`). The job
//! ([`hapf_proto::job::Job`]) is its wire form, with the settings of how to
//! solve it beside it.

use crate::cost::Scored;
use hapf_proto::geometry::Point;
use hapf_proto::job::{CostParams, Job, Objective};
use hapf_proto::workspace::Workspace;

/// One goal, its starts and the objective, on one workspace.
pub struct Problem<'a> {
    /// The workspace: the free space and its validity checker.
    pub workspace: &'a Workspace,
    /// The objective every method optimises and is scored by (DESIGN.md
    /// section 16): J = ∫ (β|p − p0|² + ρ|u|²) dt with |u| ≤ ū (section 8),
    /// or path length.
    pub objective: Scored,
    /// β, ρ, ū: J's parameters (what the thesis's methods train on under
    /// either objective) and ū, the speed bound of every rollout.
    pub params: CostParams,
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
            objective: Scored::new(job.objective, &job.cost, job.goal),
            params: job.cost,
            goal: job.goal,
            starts: &job.starts,
            start_indices: &job.start_indices,
        }
    }

    /// J's parameters (β, ρ, ū): what the thesis's critics solve the HJB
    /// equation of and the rollouts integrate.
    pub fn cost(&self) -> CostParams {
        self.params
    }

    /// Which objective, by name.
    pub fn kind(&self) -> Objective {
        self.objective.kind()
    }

    /// A flown rollout's `cost` under the objective: J as flown (its
    /// `cost`, §8), or the length of its trajectory closed by the straight
    /// segment from where it stopped to the goal (`final_distance`, within
    /// the goal tolerance for a rollout that reached it), so that a
    /// rollout is not 0.01 m shorter than the path it stands for. Under J
    /// that last stretch costs O(tolerance²) and is left out, as the
    /// thesis does.
    pub fn flown_cost(&self, j: f64, length: f64, final_distance: f64) -> f64 {
        match self.kind() {
            Objective::Quadratic => j,
            Objective::Length => length + final_distance,
        }
    }

    /// The sweep's index of the start at place `at`; `at` itself for a
    /// problem without indices (as [`Job::start_index`]).
    pub fn start_index(&self, at: usize) -> usize {
        self.start_indices.get(at).copied().unwrap_or(at)
    }
}
