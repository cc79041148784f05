//! A policy method prepared on the harmonic map: `harmonic`, `offline`,
//! `ceiling`, `energy` and `roadmap` (DESIGN.md sections 4-7, 13-15).
//!
//! Each prepares its policy once per job ([`crate::methods::Plan::prepare`])
//! and flies it from every start: one closed-loop rollout on the controller
//! u = P(p) k(p) of the shared map ([`Fielded::fly`]). The same prepared
//! policy is Python's `Policy` ([`Field`]): its gains, velocity and critic
//! anywhere in the workspace.

use crate::hapf::basis::RbfBasis;
use crate::hapf::controller::{Controller, Policy};
use crate::hapf::rollout::{rollout, PolicyFlow};
use crate::hapf::samples;
use crate::hapf::training::{train, Trained};
use crate::harness::{Outcome, Shared, Solution};
use crate::map::harmonic_map::HarmonicMap;
use crate::problem::Problem;
use hapf_proto::geometry::Point;
use hapf_proto::job::{HapfParams, ValueField};
use nalgebra::Vector2;
use rayon::prelude::*;
use std::sync::Arc;

/// Grid points per axis of the value field.
const VALUE_GRID: usize = 40;

/// The controller of the problem on `map`: weight γ (it enters `offline`'s
/// policy improvement and every row's `cost_native`, ∫ Q + γW), the vortex
/// columns R beside P when `circulation` (DESIGN.md section 15), and τ of
/// the job's `[map] tau` (section 16).
pub fn controller<'m>(map: &'m HarmonicMap, problem: &Problem, shared: &Shared, gamma: f64, circulation: bool) -> Result<Controller<'m>, String> {
    Ok(Controller::new(map, problem.goal, &problem.cost(), gamma)?.with_circulation(circulation).with_tau(shared.map_params.tau))
}

/// Samples, basis and policy iteration (DESIGN.md sections 5-6).
pub fn train_offline(problem: &Problem, seed: u64, hapf: &HapfParams, map: &HarmonicMap, ctl: &Controller) -> Result<Trained, String> {
    let inverse = |q: Vector2<f64>| map.inverse(q);
    let valid = |p: Vector2<f64>| ctl.frame(p).is_some();
    let pts = samples::draw(problem.workspace, hapf, seed, &inverse, &valid)?;
    let basis = RbfBasis::new(problem.workspace.bbox(), hapf.grid, hapf.overlap, hapf.width_factor)?;
    train(ctl, basis, &pts, hapf)
}

/// The reason a learned method's preparation failed, as every row of it
/// gives it: "`method` failed to prepare: …".
pub fn failed_to_prepare(method: hapf_proto::job::Method) -> impl FnOnce(String) -> String {
    move |e| format!("{} failed to prepare: {e}", method.name())
}

/// A prepared policy as one start flies it: the policy itself for every
/// method but `ceiling`, whose fine critic is solved per start in a band
/// around a coarse path ([`crate::hapf::ceiling::CeilingPlan`]). Its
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
        let ctl = controller(&map, problem, shared, gamma, circulation)?;
        let policy = prepare(&map, &ctl)?;
        drop(ctl);
        Ok(Fielded { map, gamma, circulation, policy })
    }

    pub fn controller(&self, problem: &Problem, shared: &Shared) -> Result<Controller<'_>, String> {
        controller(&self.map, problem, shared, self.gamma, self.circulation)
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
impl ForStart for crate::hapf::controller::Harmonic {
    type Policy<'a> = &'a crate::hapf::controller::Harmonic;
    fn for_start(&self, _: Point) -> Result<Self::Policy<'_>, String> {
        Ok(self)
    }
    fn whole(&self) -> Result<Self::Policy<'_>, String> {
        Ok(self)
    }
}

/// `offline`'s greedy policy on its trained value function, and V(p) − V(p0).
pub struct OfflinePolicy {
    pub training: Arc<crate::harness::OfflineTraining>,
    pub goal: Point,
}

impl ForStart for OfflinePolicy {
    type Policy<'a> = crate::hapf::controller::Greedy<'a>;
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

/// V(p) - V(p0) and u = P k on a VALUE_GRID² grid over the bounding box
/// (nodes on the box edges), NaN outside the free space or the map.
pub fn value_field(problem: &Problem, ctl: &Controller, t: &Trained) -> ValueField {
    let bbox = problem.workspace.bbox();
    let (nx, ny) = (VALUE_GRID, VALUE_GRID);
    let v0 = t.value(ctl.goal());
    let policy = t.policy();
    let cells: Vec<(f64, [f64; 2])> = (0..nx * ny)
        .into_par_iter()
        .map(|i| {
            let (ix, iy) = (i % nx, i / nx);
            let p = Vector2::new(
                bbox[0] + (bbox[2] - bbox[0]) * ix as f64 / (nx - 1) as f64,
                bbox[1] + (bbox[3] - bbox[1]) * iy as f64 / (ny - 1) as f64,
            );
            let frame = if problem.workspace.is_free([p.x, p.y]) { ctl.frame(p) } else { None };
            match frame {
                Some(fr) => {
                    let u = &fr.pm * policy.gains(ctl, &fr);
                    (t.value(p) - v0, [u.x, u.y])
                }
                None => (f64::NAN, [f64::NAN, f64::NAN]),
            }
        })
        .collect();
    let (value, velocity) = cells.into_iter().unzip();
    ValueField { bbox, nx, ny, value, velocity }
}

#[cfg(test)]
mod tests {
    use hapf_proto::job::*;

    #[test]
    fn each_planner_runs_once_and_its_rows_come_in_the_order_of_the_job() {
        let mut job = hapf_proto::fixtures::thesis_job(vec![Method::Harmonic, Method::Harmonic]);
        job.set_starts(job.starts[..2].to_vec());
        let out = crate::harness::run(&job);
        assert_eq!(out.rows.len(), 2);
        assert!(out.rows.iter().all(|r| r.method == Method::Harmonic && r.status == Status::Ok && r.reached));
        assert_eq!(out.trajectories.len(), 2);
        assert!(out.training.is_empty() && out.value.is_none());
        assert!(out.rows.iter().all(|r| r.train_s.is_nan() && r.plan_s.is_finite()), "harmonic trains nothing");
    }

    #[test]
    fn online_can_start_from_the_offline_weights() {
        let law = LawParams { init: OnlineInit::Offline, ..LawParams::DEFAULT };
        let mut job = hapf_proto::fixtures::thesis_job_with(vec![
            Planner::Offline(HapfParams::DEFAULT),
            Planner::Online(hapf_proto::methods::online::Settings { hapf: HapfParams::DEFAULT, law }),
        ]);
        job.set_starts(vec![[0.0, 4.0]]);
        let out = crate::run_job::run_job(&job);
        let online = out.rows.iter().find(|r| r.method == Method::Online).unwrap();
        let offline = out.rows.iter().find(|r| r.method == Method::Offline).unwrap();
        assert_eq!(online.status, Status::Ok, "{}", online.reason);
        assert!(online.train_s.is_finite() && offline.train_s == online.train_s, "the training is shared, not repeated");
        assert!(online.min_clearance > 0.0 && offline.iterations as usize == out.training.len());
        let v = out.value.unwrap();
        assert_eq!(v.value.len(), v.nx * v.ny);
        // The goal's cell is free and V - V(p0) is finite around it.
        assert!(v.value.iter().filter(|x| x.is_finite()).count() > v.nx * v.ny / 2);
    }

    /// Online alone from the offline weights trains them itself, once,
    /// and reports the training.
    #[test]
    fn online_alone_from_the_offline_weights_trains_them_once() {
        let law = LawParams { init: OnlineInit::Offline, ..LawParams::DEFAULT };
        let mut job = hapf_proto::fixtures::thesis_job_with(vec![Planner::Online(hapf_proto::methods::online::Settings { hapf: HapfParams::DEFAULT, law })]);
        job.set_starts(vec![[0.0, 4.0], [4.0, 0.0]]);
        let out = crate::run_job::run_job(&job);
        assert_eq!(out.rows.len(), 2);
        assert!(out.rows.iter().all(|r| r.status == Status::Ok && r.train_s.is_finite() && r.train_s == out.rows[0].train_s));
        assert!(!out.training.is_empty() && out.value.is_some());
    }
}
