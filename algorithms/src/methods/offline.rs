//! `offline`: policy iteration on the RBF value function (thesis chapter
//! 4, DESIGN.md sections 5-6), trained once per `[hapf]` configuration and
//! shared with `online` through the job's [`Shared`].

use super::{Plan, Ready, TrainTime};
use crate::field::fielded::{Field, Fielded, OfflinePolicy};
use crate::outcome::Outcome;
use crate::shared::Shared;
use crate::problem::Problem;
use hapf_proto::job::HapfParams;

impl Plan for HapfParams {
    type Prepared = Fielded<OfflinePolicy>;
    const USES_MAP: bool = true;
    /// The training (its wall time is the rows' train_s; its records go to
    /// training/ once per job), on a controller of the configuration's γ.
    fn prepare(&self, problem: &Problem, shared: &Shared) -> Result<Ready<Self::Prepared>, String> {
        let training = shared.offline(problem, self)?;
        let (iterations, train_s) = (training.trained.iterations.len() as u64, training.train_s);
        let fielded = Fielded::prepare(problem, shared, self.gamma, false, |_, _| Ok(OfflinePolicy { training, goal: problem.goal }))?;
        Ok(Ready { train_s: TrainTime::Shared(train_s), ..Ready::measured(fielded).with_iterations(iterations) })
    }
    fn solve(&self, prepared: &Self::Prepared, problem: &Problem, shared: &Shared, at: usize) -> Outcome {
        prepared.fly(problem, shared, at)
    }
    fn field(prepared: &Self::Prepared) -> Option<&dyn Field> {
        Some(prepared)
    }
}
