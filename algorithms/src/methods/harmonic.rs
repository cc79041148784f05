//! `harmonic`: the untrained field k = α(p)·1 (thesis eq. 3.10).

use super::{Plan, Ready};
use crate::field::controller::Harmonic;
use crate::field::fielded::{Field, Fielded};
use crate::outcome::Outcome;
use crate::shared::Shared;
use crate::problem::Problem;
use hapf_proto::job::HapfParams;
use hapf_proto::methods::harmonic::Settings;

impl Plan for Settings {
    type Prepared = Fielded<Harmonic>;
    const USES_MAP: bool = true;
    /// Nothing is trained. `harmonic` uses no HAPF setting (W ≡ 0 at
    /// k = α·1, whatever γ), so its controller has the default γ.
    fn prepare(&self, problem: &Problem, shared: &Shared) -> Result<Ready<Self::Prepared>, String> {
        Fielded::prepare(problem, shared, HapfParams::DEFAULT.gamma, false, |_, _| Ok(Harmonic)).map(Ready::untrained)
    }
    fn solve(&self, prepared: &Self::Prepared, problem: &Problem, shared: &Shared, at: usize) -> Outcome {
        prepared.fly(problem, shared, at)
    }
    fn field(prepared: &Self::Prepared) -> Option<&dyn Field> {
        Some(prepared)
    }
}
