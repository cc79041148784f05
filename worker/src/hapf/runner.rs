//! The HAPF methods of one job: `harmonic`, `offline` and `online`
//! (DESIGN.md sections 4-7).
//!
//! The map is built once per job, then the controller; offline training
//! runs once (when `offline`, or `online` started from the offline weights,
//! is requested); then every (method, start) pair is one rollout, in
//! parallel with rayon. A numerical failure is a `failed` row with the
//! reason, never a panic: a map failure fails every HAPF row, a training
//! failure fails the rows that need the trained weights, and the other
//! methods still run.

use crate::hapf::basis::RbfBasis;
use crate::hapf::controller::{Controller, Harmonic, Policy};
use crate::map::harmonic_map::HarmonicMap;
use crate::hapf::online::OnlineFlow;
use crate::hapf::rollout::{rollout, PolicyFlow, Rollout};
use crate::hapf::samples;
use crate::hapf::training::{train, Trained};
use hapf_proto::job::{HapfParams, Job, JobResult, LawParams, Method, OnlineInit, Planner, RunRow, TrainingIter, Trajectory, ValueField};
use nalgebra::{DVector, Vector2};
use rayon::prelude::*;
use std::time::Instant;

/// Grid points per axis of the value field.
const VALUE_GRID: usize = 40;

fn all_failed(job: &Job, planners: &[&Planner], reason: &str) -> JobResult {
    let mut out = JobResult::new(&job.id);
    out.rows = planners
        .iter()
        .flat_map(|p| (0..job.starts.len()).map(move |s| RunRow::template(job, p, s).failed(reason)))
        .collect();
    out
}

/// Copies a rollout's measurements into a row (every method's rollouts,
/// here and in the Python bindings' `plan`): a numerical failure makes it
/// a `failed` row.
pub fn fill(mut row: RunRow, r: &Rollout) -> RunRow {
    row.reached = r.reached;
    row.reason = r.reason.clone();
    if r.numerical_failure {
        row.status = hapf_proto::job::Status::Failed;
    }
    row.cost = r.cost;
    row.cost_flown = r.cost_flown;
    row.cost_native = r.cost_native;
    row.path_length = r.path_length;
    row.min_clearance = r.min_clearance;
    row.final_distance = r.final_distance;
    row.max_speed = r.max_speed;
    row.sim_time = r.sim_time;
    row
}

/// A prepared policy as one start flies it: the policy itself for every
/// method but `ceiling`, whose fine critic is solved per start in a band
/// around a coarse path ([`crate::hapf::ceiling::CeilingPlan`]). Its
/// work is in the start's plan_s.
pub trait ForStart: Sync {
    type Policy<'a>: Policy
    where
        Self: 'a;
    fn for_start(&self, start: hapf_proto::geometry::Point) -> Result<Self::Policy<'_>, String>;
}

impl<P: Policy> ForStart for P {
    type Policy<'a>
        = &'a P
    where
        P: 'a;
    fn for_start(&self, _: hapf_proto::geometry::Point) -> Result<&P, String> {
        Ok(self)
    }
}

/// What a method prepares once per job before its rollouts (`ceiling`: a
/// fast-marching critic; `energy`: its training): the policy, the training
/// record for training/, and the `iterations` column.
pub struct Prepared<P> {
    pub policy: P,
    pub training: Vec<TrainingIter>,
    pub iterations: u64,
}

/// Runs a method whose policy is prepared once per job: the map and the
/// controller, then `prepare` (its wall time is the rows' train_s), then
/// one rollout per start, in parallel, measured like every HAPF rollout.
/// The controller's γ is the default's: it enters only `cost_native`
/// (∫ Q + γW, the thesis's functional), never the policy. A failure of the
/// map or of `prepare` fails every row of the method with its reason.
pub fn run_prepared<P: ForStart>(
    job: &Job,
    planner: &Planner,
    prepare: impl FnOnce(&HarmonicMap, &Controller) -> Result<Prepared<P>, String>,
) -> JobResult {
    run_prepared_in(job, planner, false, prepare)
}

/// [`run_prepared`] in the thesis class (`circulation` false) or with the
/// vortex columns in every frame (DESIGN.md section 15).
pub fn run_prepared_in<P: ForStart>(
    job: &Job,
    planner: &Planner,
    circulation: bool,
    prepare: impl FnOnce(&HarmonicMap, &Controller) -> Result<Prepared<P>, String>,
) -> JobResult {
    let map = match HarmonicMap::shared(&job.workspace, &job.map) {
        Ok(m) => m,
        Err(e) => return all_failed(job, &[planner], &e.to_string()),
    };
    let map: &HarmonicMap = &map;
    let ctl = match Controller::new(map, job.goal, &job.cost, HapfParams::DEFAULT.gamma) {
        Ok(c) => c.with_circulation(circulation).with_tau(job.map.tau),
        Err(e) => return all_failed(job, &[planner], &e),
    };
    let t = Instant::now();
    let prepared = match prepare(map, &ctl) {
        Ok(p) => p,
        Err(e) => return all_failed(job, &[planner], &format!("{} failed to prepare: {e}", planner.method().name())),
    };
    let train_s = t.elapsed().as_secs_f64();
    let per_start: Vec<(RunRow, Trajectory)> = (0..job.starts.len())
        .into_par_iter()
        .map(|s| {
            let t = Instant::now();
            let template = RunRow::template(job, planner, s);
            let (mut row, points) = match prepared.policy.for_start(job.starts[s]) {
                Ok(policy) => {
                    let r = rollout(&PolicyFlow { ctl: &ctl, policy: &policy }, &job.workspace, job.starts[s], job.goal, &job.cost, &job.rollout);
                    (fill(template, &r), r.points)
                }
                Err(e) => (template.failed(e), Vec::new()),
            };
            (row.plan_s, row.train_s, row.iterations) = (t.elapsed().as_secs_f64(), train_s, prepared.iterations);
            (row, Trajectory { method: planner.method(), start_index: job.start_index(s), points })
        })
        .collect();
    let mut out = JobResult::new(&job.id);
    (out.rows, out.trajectories) = per_start.into_iter().unzip();
    out.training = prepared.training;
    out
}

/// Runs the thesis methods `planners` (each once; they share one HAPF
/// configuration) from every start of the job.
pub fn run_hapf(job: &Job, planners: &[&Planner]) -> JobResult {
    let mut planners: Vec<&Planner> = planners.to_vec();
    let mut seen = Vec::new();
    planners.retain(|p| !seen.contains(&p.method()) && {
        seen.push(p.method());
        true
    });
    if planners.is_empty() {
        return JobResult::new(&job.id);
    }
    // `harmonic` uses no HAPF setting (W ≡ 0 at k = α·1, whatever γ), so a
    // job of `harmonic` alone runs at the defaults.
    let hapf = planners.iter().find_map(|p| thesis_hapf(p)).unwrap_or(HapfParams::DEFAULT);
    if planners.iter().any(|p| thesis_hapf(p).is_some_and(|h| h != hapf)) {
        return all_failed(job, &planners, "the thesis methods of one job must share one [hapf] configuration");
    }
    let online = planners.iter().find_map(|p| if let Planner::Online(o) = p { Some(o.law) } else { None });
    let map = match HarmonicMap::shared(&job.workspace, &job.map) {
        Ok(m) => m,
        Err(e) => return all_failed(job, &planners, &e.to_string()),
    };
    let map: &HarmonicMap = &map;
    let ctl = match Controller::new(map, job.goal, &job.cost, hapf.gamma) {
        Ok(c) => c.with_tau(job.map.tau),
        Err(e) => return all_failed(job, &planners, &e),
    };
    let wants = |m: Method| planners.iter().any(|p| p.method() == m);
    let online_from_offline = online.is_some_and(|o| o.init == OnlineInit::Offline);
    let needs_training = wants(Method::Offline) || online_from_offline;
    let (trained, train_s) = if needs_training {
        let t = Instant::now();
        let result = train_offline(job, &hapf, map, &ctl);
        (Some(result), t.elapsed().as_secs_f64())
    } else {
        (None, f64::NAN)
    };
    let tasks: Vec<(&Planner, usize)> = planners.iter().flat_map(|p| (0..job.starts.len()).map(move |s| (*p, s))).collect();
    let ctx = Context { job, hapf, ctl: &ctl, trained: trained.as_ref(), train_s };
    let results: Vec<(RunRow, Option<Trajectory>)> = tasks.par_iter().map(|(p, s)| ctx.run(p, *s)).collect();
    let (rows, trajectories): (Vec<RunRow>, Vec<Option<Trajectory>>) = results.into_iter().unzip();
    let mut out = JobResult::new(&job.id);
    out.rows = rows;
    out.trajectories = trajectories.into_iter().flatten().collect();
    if let Some(Ok(t)) = &trained {
        out.training = t.iterations.clone();
        out.value = Some(value_field(job, &ctl, t));
    }
    out
}

/// The `[hapf]` configuration of a thesis method (`harmonic` has none).
fn thesis_hapf(p: &Planner) -> Option<HapfParams> {
    if let Planner::Offline(h) = p {
        Some(*h)
    } else if let Planner::Online(o) = p {
        Some(o.hapf)
    } else {
        None
    }
}

/// Samples, basis and policy iteration (DESIGN.md sections 5-6).
pub fn train_offline(job: &Job, hapf: &HapfParams, map: &HarmonicMap, ctl: &Controller) -> Result<Trained, String> {
    let inverse = |q: Vector2<f64>| map.inverse(q);
    let valid = |p: Vector2<f64>| ctl.frame(p).is_some();
    let pts = samples::draw(&job.workspace, hapf, job.seed, &inverse, &valid)?;
    let basis = RbfBasis::new(job.workspace.bbox(), hapf.grid, hapf.overlap, hapf.width_factor)?;
    train(ctl, basis, &pts, hapf)
}

/// What every (method, start) task shares.
struct Context<'a> {
    job: &'a Job,
    hapf: HapfParams,
    ctl: &'a Controller<'a>,
    trained: Option<&'a Result<Trained, String>>,
    train_s: f64,
}

impl Context<'_> {
    fn trained(&self) -> Result<&Trained, String> {
        match self.trained {
            Some(Ok(t)) => Ok(t),
            Some(Err(e)) => Err(format!("offline training failed: {e}")),
            None => Err("offline training did not run".into()),
        }
    }

    fn run(&self, planner: &Planner, start: usize) -> (RunRow, Option<Trajectory>) {
        let method = planner.method();
        let row = RunRow::template(self.job, planner, start);
        let t = Instant::now();
        let outcome = if let Planner::Harmonic(_) = planner {
            Ok(self.fly(&PolicyFlow { ctl: self.ctl, policy: &Harmonic }, start))
        } else if let Planner::Offline(_) = planner {
            self.trained().map(|tr| self.fly(&PolicyFlow { ctl: self.ctl, policy: &tr.policy() }, start))
        } else if let Planner::Online(o) = planner {
            self.online(&o.law, start)
        } else {
            Err(format!("{} is not a thesis method", method.name()))
        };
        let plan_s = t.elapsed().as_secs_f64();
        match outcome {
            Err(e) => (row.failed(e), None),
            Ok(r) => {
                let mut row = fill(row, &r);
                row.plan_s = plan_s;
                // train_s is each method's own preparation: the offline
                // training for `offline`, and for `online` only when it
                // starts from the offline weights.
                if let Planner::Offline(_) = planner {
                    row.train_s = self.train_s;
                    row.iterations = self.trained().map_or(0, |t| t.iterations.len() as u64);
                } else if let Planner::Online(o) = planner {
                    if o.law.init == OnlineInit::Offline {
                        row.train_s = self.train_s;
                    }
                }
                (row, Some(Trajectory { method, start_index: self.job.start_index(start), points: r.points }))
            }
        }
    }

    fn fly(&self, flow: &dyn crate::hapf::rollout::Flow, start: usize) -> Rollout {
        rollout(flow, &self.job.workspace, self.job.starts[start], self.job.goal, &self.job.cost, &self.job.rollout)
    }

    /// The online law from ŵ = 0 on the online basis (width factor c of
    /// [online]), or from the offline weights on the offline basis.
    fn online(&self, o: &LawParams, start: usize) -> Result<Rollout, String> {
        let hapf = self.hapf;
        let (basis, init) = match o.init {
            OnlineInit::Zero => {
                let b = RbfBasis::new(self.job.workspace.bbox(), hapf.grid, hapf.overlap, o.width_factor)?;
                let l = b.len();
                (b, DVector::zeros(l))
            }
            OnlineInit::Offline => {
                let t = self.trained()?;
                (t.basis.clone(), t.weights.clone())
            }
        };
        let flow = OnlineFlow { ctl: self.ctl, basis: &basis, learning_rate: o.learning_rate, init };
        Ok(self.fly(&flow, start))
    }
}

/// V(p) - V(p0) and u = P k on a VALUE_GRID² grid over the bounding box
/// (nodes on the box edges), NaN outside the free space or the map.
fn value_field(job: &Job, ctl: &Controller, t: &Trained) -> ValueField {
    let bbox = job.workspace.bbox();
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
            let frame = if job.workspace.is_free([p.x, p.y]) { ctl.frame(p) } else { None };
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
    use super::*;
    use hapf_proto::job::*;


    pub(crate) fn thesis_job(methods: Vec<Method>) -> Job {
        hapf_proto::fixtures::thesis_job(methods)
    }

    #[test]
    fn only_hapf_methods_run_once_each() {
        let mut job = thesis_job(vec![Method::RrtStar, Method::Harmonic, Method::Optimal, Method::Harmonic]);
        job.set_starts(job.starts[..2].to_vec());
        let thesis: Vec<&Planner> = job.methods.iter().filter(|p| matches!(p, Planner::Harmonic(_) | Planner::Offline(_) | Planner::Online(_))).collect();
        let out = run_hapf(&job, &thesis);
        assert_eq!(out.rows.len(), 2);
        assert!(out.rows.iter().all(|r| r.method == Method::Harmonic && r.status == Status::Ok && r.reached));
        assert_eq!(out.trajectories.len(), 2);
        assert!(out.training.is_empty() && out.value.is_none());
        assert!(run_hapf(&thesis_job(vec![Method::RrtStar]), &[]).rows.is_empty());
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
        assert!(online.train_s.is_finite() && offline.train_s == online.train_s);
        assert!(online.min_clearance > 0.0 && offline.iterations as usize == out.training.len());
        let v = out.value.unwrap();
        assert_eq!(v.value.len(), v.nx * v.ny);
        // The goal's cell is free and V - V(p0) is finite around it.
        assert!(v.value.iter().filter(|x| x.is_finite()).count() > v.nx * v.ny / 2);
    }
}
