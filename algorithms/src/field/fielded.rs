//! A policy method prepared on the harmonic map: `harmonic`, `offline`,
//! `ceiling`, `energy` and `roadmap` (DESIGN.md sections 4-7, 13-15).
//!
//! Each prepares its policy once per job ([`crate::methods::Plan::prepare`])
//! and flies it from every start: one closed-loop rollout on the controller
//! u = P(p) k(p) of the shared map ([`Fielded::fly`]). The same prepared
//! policy is Python's `Policy` ([`Field`]): its gains, velocity and critic
//! anywhere in the workspace.

use crate::field::controller::{Controller, Policy};
use crate::field::rollout::{rollout, PolicyFlow};
use crate::outcome::{Outcome, Solution};
use crate::shared::Shared;
use crate::map::harmonic_map::HarmonicMap;
use crate::problem::Problem;
use hapf_proto::geometry::Point;
use nalgebra::Vector2;
use std::sync::Arc;

/// The reason a learned method's preparation failed, as every row of it
/// gives it: "`method` failed to prepare: …".
pub fn failed_to_prepare(method: hapf_proto::job::Method) -> impl FnOnce(String) -> String {
    move |e| format!("{} failed to prepare: {e}", method.name())
}

/// A prepared policy as one start flies it: the policy itself for every
/// method but `ceiling`, whose fine critic is solved per start in a band
/// around a coarse path ([`crate::box_projection::ceiling::CeilingPlan`]). Its
/// work is in the start's plan_s.
pub trait ForStart: Send + Sync {
    type Policy<'a>: Policy
    where
        Self: 'a;
    fn for_start(&self, start: Point) -> Result<Self::Policy<'_>, String>;
    /// The policy over the whole workspace (Python's field; `ceiling`
    /// solves its whole-workspace critic for it).
    fn whole(&self) -> Result<Self::Policy<'_>, String>;
    /// The critic's value at p relative to the goal's, where the method
    /// has one everywhere (`offline`, `ceiling`, `energy`); NaN otherwise.
    fn value(&self, _p: Vector2<f64>) -> f64 {
        f64::NAN
    }
}

/// A policy method after `prepare`: the shared map, the controller's γ and
/// circulation, and the policy.
pub struct Fielded<P> {
    pub map: Arc<HarmonicMap>,
    pub gamma: f64,
    pub circulation: bool,
    pub policy: P,
}

impl<P: ForStart> Fielded<P> {
    /// Checks that the controller can be built (its error is every row's),
    /// then keeps the policy `prepare` makes on it.
    pub fn prepare(problem: &Problem, shared: &Shared, gamma: f64, circulation: bool, prepare: impl FnOnce(&HarmonicMap, &Controller) -> Result<P, String>) -> Result<Fielded<P>, String> {
        let map = shared.map(problem)?;
        let ctl = shared.controller(&map, problem, gamma, circulation)?;
        let policy = prepare(&map, &ctl)?;
        drop(ctl);
        Ok(Fielded { map, gamma, circulation, policy })
    }

    pub fn controller(&self, problem: &Problem, shared: &Shared) -> Result<Controller<'_>, String> {
        shared.controller(&self.map, problem, self.gamma, self.circulation)
    }

    /// One rollout from start `at`, measured like every HAPF rollout
    /// (DESIGN.md section 7).
    pub fn fly(&self, problem: &Problem, shared: &Shared, at: usize) -> Outcome {
        let start = problem.starts[at];
        let flown = self.controller(problem, shared).and_then(|ctl| {
            let policy = self.policy.for_start(start)?;
            Ok(rollout(&PolicyFlow { ctl: &ctl, policy: &policy }, problem.workspace, start, problem.goal, &problem.cost(), &shared.rollout))
        });
        match flown {
            Ok(r) => Outcome::of(Solution::Flown(r)),
            Err(e) => Outcome::failed(e),
        }
    }
}

/// A prepared policy as a field over the workspace: Python's `Policy`.
pub trait Field: Send + Sync {
    /// The controller it flies on.
    fn controller<'s>(&'s self, problem: &Problem, shared: &Shared) -> Result<Controller<'s>, String>;
    /// Calls `f` with its whole-workspace policy.
    fn with_whole(&self, f: &mut dyn FnMut(&dyn Policy)) -> Result<(), String>;
    /// The critic's value relative to the goal's; NaN where it has none.
    fn value(&self, p: Vector2<f64>) -> f64;
    /// M + 1: one gain per obstacle, plus the goal's.
    fn gains_len(&self) -> usize;
    /// Whether its frames carry the vortex columns R.
    fn circulation(&self) -> bool;
}

impl<P: ForStart> Field for Fielded<P> {
    fn controller<'s>(&'s self, problem: &Problem, shared: &Shared) -> Result<Controller<'s>, String> {
        Fielded::controller(self, problem, shared)
    }
    fn with_whole(&self, f: &mut dyn FnMut(&dyn Policy)) -> Result<(), String> {
        let p = self.policy.whole()?;
        f(&p);
        Ok(())
    }
    fn value(&self, p: Vector2<f64>) -> f64 {
        self.policy.value(p)
    }
    fn gains_len(&self) -> usize {
        self.map.punctures().len() + 1
    }
    fn circulation(&self) -> bool {
        self.circulation
    }
}

/// `harmonic`'s policy, k = α(p)·1: the same from every start.
impl ForStart for crate::field::controller::Harmonic {
    type Policy<'a> = &'a crate::field::controller::Harmonic;
    fn for_start(&self, _: Point) -> Result<Self::Policy<'_>, String> {
        Ok(self)
    }
    fn whole(&self) -> Result<Self::Policy<'_>, String> {
        Ok(self)
    }
}

/// `offline`'s greedy policy on its trained value function, and V(p) − V(p0).
pub struct OfflinePolicy {
    pub training: Arc<crate::shared::OfflineTraining>,
    pub goal: Point,
}

impl ForStart for OfflinePolicy {
    type Policy<'a> = crate::field::controller::Greedy<'a>;
    fn for_start(&self, _: Point) -> Result<Self::Policy<'_>, String> {
        Ok(self.training.trained.policy())
    }
    fn whole(&self) -> Result<Self::Policy<'_>, String> {
        Ok(self.training.trained.policy())
    }
    fn value(&self, p: Vector2<f64>) -> f64 {
        let t = &self.training.trained;
        t.value(p) - t.value(Vector2::new(self.goal[0], self.goal[1]))
    }
}
