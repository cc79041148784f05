//! The harness: the one place where rows are made.
//!
//! For each planner of a job it calls the method's `prepare` once (timed:
//! the rows' `train_s`), then its `solve` from every start in parallel
//! (each timed: `plan_s`), scores every outcome under the problem's
//! objective, fills the row and collects the side data (paths, training
//! records, anytime curves, the value field). The methods themselves
//! ([`crate::methods`]) never touch a row.
//!
//! What the methods of one job share is kept in [`Shared`]: the harmonic
//! map (built once, before any method's timing starts) and the offline
//! training of each `[hapf]` configuration (`offline` trains it, and
//! `online` started from the offline weights takes it), so the thesis
//! group runs through the same interface as every other method.
//!
//! Scoring (DESIGN.md section 8), whatever the method optimised:
//! - a rollout is measured as it was flown ([`crate::hapf::rollout`]):
//!   `cost` is J along the flown trajectory, `cost_native` the thesis's
//!   ∫ Q + γW;
//! - a path is scored by J_path ([`crate::cost::Functional::path`]), its
//!   length, its exact minimum clearance and its end's distance to the
//!   goal; it reached the goal when it ends exactly there.

use crate::cost::Functional;
use crate::hapf::rollout::Rollout;
use crate::hapf::training::Trained;
use crate::map::harmonic_map::HarmonicMap;
use crate::methods::{self, Ready};
use crate::problem::Problem;
use hapf_proto::geometry::{self as g, Point};
use hapf_proto::job::{Anytime, HapfParams, Job, JobResult, MapParams, Planner, RolloutParams, RunRow, Status, TrainingIter, Trajectory, ValueField};
use rayon::prelude::*;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

/// What one start's solve produced.
pub struct Outcome {
    pub solution: Solution,
    /// The row's `iterations`, where the start has its own (RRT*'s samples);
    /// None takes the prepared one.
    pub iterations: Option<u64>,
    /// The method's own figure of the cost (`optimal`'s T(start)); NaN for
    /// none. A rollout's comes from the rollout.
    pub cost_native: f64,
    /// RRT*'s anytime curve and tree from this start.
    pub anytime: Option<Anytime>,
}

/// A start's result, before scoring.
pub enum Solution {
    /// A closed-loop rollout, measured as flown.
    Flown(Rollout),
    /// A geometric path from the start, scored by the harness.
    Path(Vec<Point>),
    /// No path, for a reason that is no failure (a budget spent): an `ok`
    /// row with `reached` false.
    Unreached(String),
    /// A numerical failure or an unusable start: a `failed` row.
    Failed(String),
}

impl Outcome {
    pub fn of(solution: Solution) -> Outcome {
        Outcome { solution, iterations: None, cost_native: f64::NAN, anytime: None }
    }

    pub fn failed(reason: impl Into<String>) -> Outcome {
        Outcome::of(Solution::Failed(reason.into()))
    }
}

/// The offline training of one `[hapf]` configuration (DESIGN.md sections
/// 5-6), with its wall time and the value field drawn from it.
pub struct OfflineTraining {
    pub trained: Trained,
    pub train_s: f64,
    pub value: ValueField,
}

/// What the methods of one job share: the settings of how to solve (the
/// map's, the rollouts', the seed), the harmonic map built from them, and
/// each configuration's offline training.
pub struct Shared {
    pub map_params: MapParams,
    pub rollout: RolloutParams,
    pub seed: u64,
    map: OnceLock<Result<Arc<HarmonicMap>, String>>,
    #[allow(clippy::type_complexity)]
    offline: Mutex<Vec<(HapfParams, Arc<OnceLock<Result<Arc<OfflineTraining>, String>>>)>>,
}

impl Shared {
    pub fn of_job(job: &Job) -> Shared {
        Shared { map_params: job.map, rollout: job.rollout, seed: job.seed, map: OnceLock::new(), offline: Mutex::new(Vec::new()) }
    }

    /// The harmonic map of the problem's workspace at the job's map
    /// settings (the process keeps the last one built,
    /// [`HarmonicMap::shared`]); a failed build is every caller's reason.
    pub fn map(&self, problem: &Problem) -> Result<Arc<HarmonicMap>, String> {
        self.map.get_or_init(|| HarmonicMap::shared(problem.workspace, &self.map_params).map_err(|e| e.to_string())).clone()
    }

    /// The offline training of `hapf`, run on first use and kept. An error
    /// is the map's or the controller's as they give it, or the training's
    /// as "offline training failed: …".
    pub fn offline(&self, problem: &Problem, hapf: &HapfParams) -> Result<Arc<OfflineTraining>, String> {
        let cell = {
            let mut kept = self.offline.lock().unwrap_or_else(|e| e.into_inner());
            match kept.iter().find(|(h, _)| h == hapf) {
                Some((_, c)) => Arc::clone(c),
                None => {
                    let c = Arc::new(OnceLock::new());
                    kept.push((*hapf, Arc::clone(&c)));
                    c
                }
            }
        };
        cell.get_or_init(|| {
            let map = self.map(problem)?;
            let ctl = crate::hapf::fielded::controller(&map, problem, self, hapf.gamma, false)?;
            let t = Instant::now();
            let trained = crate::hapf::fielded::train_offline(problem, self.seed, hapf, &map, &ctl).map_err(|e| format!("offline training failed: {e}"))?;
            let train_s = t.elapsed().as_secs_f64();
            let value = crate::hapf::fielded::value_field(problem, &ctl, &trained);
            Ok(Arc::new(OfflineTraining { trained, train_s, value }))
        })
        .clone()
    }

    /// The training records and value field of every offline training that
    /// ran and succeeded, for the job's side files.
    fn offline_side(&self) -> (Vec<TrainingIter>, Option<ValueField>) {
        let kept = self.offline.lock().unwrap_or_else(|e| e.into_inner());
        let mut training = Vec::new();
        let mut value = None;
        for (_, cell) in kept.iter() {
            if let Some(Ok(t)) = cell.get() {
                training.extend(t.trained.iterations.iter().cloned());
                value = Some(t.value.clone());
            }
        }
        (training, value)
    }
}

/// Runs every planner of `job` (each distinct planner once) from every
/// start. Never panics on numerical trouble: a method that fails gives
/// `failed` rows with its reason, and the others still run.
pub fn run(job: &Job) -> JobResult {
    let problem = Problem::of_job(job);
    let shared = Shared::of_job(job);
    let mut planners: Vec<&Planner> = Vec::new();
    for p in &job.methods {
        if !planners.contains(&p) {
            planners.push(p);
        }
    }
    let mut out = JobResult::new(&job.id);
    for planner in planners {
        out.absorb(run_planner(job, &problem, &shared, planner, || methods::prepare(planner, &problem, &shared)));
    }
    finish(job, &shared, out)
}

/// One planner of `job`, as [`run`] runs it, but prepared by `prepare`
/// (a method's variant under test, e.g. `energy` with another tuning).
pub fn run_prepared(job: &Job, planner: &Planner, prepare: impl FnOnce(&Problem, &Shared) -> Result<Ready, String>) -> JobResult {
    let problem = Problem::of_job(job);
    let shared = Shared::of_job(job);
    let out = run_planner(job, &problem, &shared, planner, || prepare(&problem, &shared));
    finish(job, &shared, out)
}

/// The job's shared side data (offline training, value field) and the map
/// picture, added to its rows.
fn finish(job: &Job, shared: &Shared, mut out: JobResult) -> JobResult {
    let (training, value) = shared.offline_side();
    out.training.extend(training);
    if value.is_some() {
        out.value = value;
    }
    // What the map figure draws, from the map the job used (issue 18).
    out.map = crate::map::picture::of_job(job);
    out
}

/// One planner: `prepare`, then solve from every start in parallel.
fn run_planner(job: &Job, problem: &Problem, shared: &Shared, planner: &Planner, prepare: impl FnOnce() -> Result<Ready, String>) -> JobResult {
    let mut out = JobResult::new(&job.id);
    let (ready, train_s) = match timed_prepare(planner, problem, shared, prepare) {
        Ok(r) => r,
        Err(e) => {
            out.rows = (0..job.starts.len()).map(|s| RunRow::template(job, planner, s).failed(e.clone())).collect();
            return out;
        }
    };
    let per_start: Vec<_> = (0..job.starts.len()).into_par_iter().map(|s| solve_row(job, problem, shared, planner, &ready, s, train_s)).collect();
    for (row, points, anytime) in per_start {
        if !points.is_empty() {
            out.trajectories.push(Trajectory { method: row.method, start_index: row.start_index, points });
        }
        out.rows.push(row);
        out.anytime.extend(anytime);
    }
    out.training = ready.training;
    out
}

/// `planner` prepared on `problem` through its method's module, and the
/// rows' `train_s` [s] (what Python's `Policy.train` calls).
pub fn prepare(planner: &Planner, problem: &Problem, shared: &Shared) -> Result<(Ready, f64), String> {
    timed_prepare(planner, problem, shared, || methods::prepare(planner, problem, shared))
}

/// `prepare()`, timed. The map is built first, outside the timing, so that
/// no method's train_s carries it: it is every map method's.
fn timed_prepare(planner: &Planner, problem: &Problem, shared: &Shared, prepare: impl FnOnce() -> Result<Ready, String>) -> Result<(Ready, f64), String> {
    if methods::uses_map(planner) {
        let _ = shared.map(problem);
    }
    let t = Instant::now();
    let ready = prepare()?;
    let train_s = ready.train_s.seconds(t.elapsed().as_secs_f64());
    Ok((ready, train_s))
}

/// The row of one start: the solve, timed, scored under the objective; its
/// trajectory points ((t, x, y), t NaN for a path) and anytime curve.
pub fn solve_row(job: &Job, problem: &Problem, shared: &Shared, planner: &Planner, ready: &Ready, at: usize, train_s: f64) -> (RunRow, Vec<[f64; 3]>, Option<Anytime>) {
    let t = Instant::now();
    let outcome = ready.prepared.solve(problem, shared, at);
    let plan_s = t.elapsed().as_secs_f64();
    let mut row = RunRow::template(job, planner, at);
    let points = match outcome.solution {
        Solution::Failed(e) => {
            row = row.failed(e);
            Vec::new()
        }
        Solution::Unreached(reason) => {
            row.reached = false;
            row.reason = reason;
            Vec::new()
        }
        Solution::Path(path) => {
            score_path(&mut row, problem, &path);
            row.cost_native = outcome.cost_native;
            path.iter().map(|p| [f64::NAN, p[0], p[1]]).collect()
        }
        Solution::Flown(r) => {
            row = fill(row, &r);
            r.points
        }
    };
    row.iterations = outcome.iterations.unwrap_or(ready.iterations);
    (row.train_s, row.plan_s) = (train_s, plan_s);
    (row, points, outcome.anytime)
}

/// Copies a rollout's measurements into a row: a numerical failure makes
/// it a `failed` row.
fn fill(mut row: RunRow, r: &Rollout) -> RunRow {
    row.reached = r.reached;
    row.reason = r.reason.clone();
    if r.numerical_failure {
        row.status = Status::Failed;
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

/// Fills the measured path columns of a row: cost (J_path), path length,
/// exact minimum clearance, final distance, reached.
fn score_path(row: &mut RunRow, problem: &Problem, path: &[Point]) {
    row.cost = problem.objective.path(path);
    row.path_length = path.windows(2).map(|w| g::dist(w[0], w[1])).sum();
    row.min_clearance = problem.workspace.path_clearance(path);
    let end = path.last().copied().unwrap_or([f64::NAN; 2]);
    row.final_distance = g::dist(end, problem.goal);
    row.reached = row.final_distance == 0.0;
    if row.min_clearance.is_nan() || row.min_clearance <= 0.0 {
        row.reason = format!("the path touches an obstacle or the boundary (min clearance {:.3e})", row.min_clearance);
    }
}
