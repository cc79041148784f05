//! `energy`: the structured critic's policy iteration (`box_projection::energy`).

use super::{Plan, Ready};
use crate::box_projection::energy::{prepare, EnergyPolicy, Tuning};
use crate::field::fielded::{Field, Fielded};
use crate::outcome::Outcome;
use crate::shared::Shared;
use crate::problem::Problem;
use hapf_proto::methods::energy::Settings;

impl Plan for Settings {
    type Prepared = Fielded<EnergyPolicy>;
    const USES_MAP: bool = true;
    /// Training on the `[hapf]` grid, overlap and samples (its train_s;
    /// every iteration goes to training/).
    fn prepare(&self, problem: &Problem, shared: &Shared) -> Result<Ready<Self::Prepared>, String> {
        prepare(problem, shared, &self.hapf, &self.energy, &Tuning::DEFAULT)
    }
    /// One rollout with the kept policy.
    fn solve(&self, prepared: &Self::Prepared, problem: &Problem, shared: &Shared, at: usize) -> Outcome {
        prepared.fly(problem, shared, at)
    }
    fn field(prepared: &Self::Prepared) -> Option<&dyn Field> {
        Some(prepared)
    }
}
