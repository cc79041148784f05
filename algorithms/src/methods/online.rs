//! `online`: the adaptive law of thesis chapter 5 (DESIGN.md section 7),
//! from ŵ = 0 or from the offline weights.

use super::{Plan, Ready, TrainTime};
use crate::field::fielded::Field;
use crate::thesis::online::Law;
use crate::outcome::Outcome;
use crate::shared::Shared;
use crate::problem::Problem;
use hapf_proto::job::OnlineInit;
use hapf_proto::methods::online::Settings;

impl Plan for Settings {
    type Prepared = Law;
    const USES_MAP: bool = true;
    /// The basis and ŵ(0). Started from the offline weights, its train_s is
    /// the offline training's (shared, not repeated); from zero, nothing.
    fn prepare(&self, problem: &Problem, shared: &Shared) -> Result<Ready<Law>, String> {
        let law = Law::prepare(problem, shared, &self.hapf, &self.law)?;
        Ok(match self.law.init {
            OnlineInit::Offline => Ready { train_s: TrainTime::Shared(law.train_s), ..Ready::untrained(law) },
            OnlineInit::Zero => Ready::untrained(law),
        })
    }
    fn solve(&self, law: &Law, problem: &Problem, shared: &Shared, at: usize) -> Outcome {
        law.fly(problem, shared, at)
    }
    /// The law adapts along each rollout: no fixed policy.
    fn field(_: &Law) -> Option<&dyn Field> {
        None
    }
}
