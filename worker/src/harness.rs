//! The harness: the one place where rows are made.
//!
//! For each planner of a job it calls the method's `prepare` once (timed:
//! the rows' `train_s`), then its `solve` from every start in parallel
//! (each timed: `plan_s`), scores every outcome under the problem's
//! objective, fills the row and collects the side data (paths, training
//! records, anytime curves, the value field). The methods themselves
//! ([`hapf_algorithms::methods`]) never touch a row.
//!
//! What the methods of one job share is kept in [`Shared`]: the harmonic
//! map (built here once, before any method's timing starts) and the
//! offline training of each `[hapf]` configuration (`offline` trains it,
//! and `online` started from the offline weights takes it), so the thesis
//! group runs through the same interface as every other method.
//!
//! Scoring (DESIGN.md section 8), whatever the method optimised:
//! - a rollout is measured as it was flown ([`hapf_algorithms::field::rollout`]):
//!   `cost` is J along the flown trajectory, `cost_native` the thesis's
//!   ∫ Q + γW;
//! - a path is scored by J_path ([`hapf_algorithms::cost::Functional::path`]), its
//!   length, its exact minimum clearance and its end's distance to the
//!   goal; it reached the goal when it ends exactly there.

use hapf_algorithms::cost::Functional;
use hapf_algorithms::field::rollout::Rollout;
use hapf_algorithms::methods::{self, Ready};
use hapf_algorithms::outcome::Solution;
use hapf_algorithms::problem::Problem;
use hapf_algorithms::shared::Shared;
use hapf_proto::geometry::{self as g, Point};
use hapf_proto::job::{Anytime, Job, JobResult, Planner, RunRow, Status, Trajectory};
use rayon::prelude::*;
use std::time::Instant;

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
    out.map = hapf_algorithms::map::picture::of_job(job);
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
            score_path(&mut row, problem, &path, outcome.exact_cost);
            (row.cost_native, row.grid_error) = (outcome.cost_native, outcome.grid_error);
            path.iter().map(|p| [f64::NAN, p[0], p[1]]).collect()
        }
        Solution::Flown(r) => {
            row = fill(row, problem, &r);
            r.points
        }
    };
    row.iterations = outcome.iterations.unwrap_or(ready.iterations);
    (row.train_s, row.plan_s) = (train_s, plan_s);
    (row, points, outcome.anytime)
}

/// Copies a rollout's measurements into a row, its cost under the
/// objective ([`Problem::flown_cost`]): a numerical failure makes it a
/// `failed` row.
fn fill(mut row: RunRow, problem: &Problem, r: &Rollout) -> RunRow {
    row.reached = r.reached;
    row.reason = r.reason.clone();
    if r.numerical_failure {
        row.status = Status::Failed;
    }
    row.cost = problem.flown_cost(r.cost, r.path_length, r.final_distance);
    row.cost_flown = r.cost_flown;
    row.cost_native = r.cost_native;
    row.path_length = r.path_length;
    row.min_clearance = r.min_clearance;
    row.final_distance = r.final_distance;
    row.max_speed = r.max_speed;
    row.sim_time = r.sim_time;
    row
}

/// Fills the measured path columns of a row: cost (the objective along the
/// path, or `exact`, the method's exact cost of the path the polyline
/// samples), path length, exact minimum clearance, final distance, reached.
fn score_path(row: &mut RunRow, problem: &Problem, path: &[Point], exact: Option<f64>) {
    row.cost = exact.unwrap_or_else(|| problem.objective.path(path));
    row.path_length = path.windows(2).map(|w| g::dist(w[0], w[1])).sum();
    row.min_clearance = problem.workspace.path_clearance(path);
    let end = path.last().copied().unwrap_or([f64::NAN; 2]);
    row.final_distance = g::dist(end, problem.goal);
    row.reached = row.final_distance == 0.0;
    if row.min_clearance.is_nan() || row.min_clearance <= 0.0 {
        row.reason = if exact.is_some() && row.min_clearance <= 0.0 {
            // The exact optimum wraps disks and corners: zero clearance is
            // the infimum of free paths' costs, reached by none.
            format!("the exact shortest path touches the obstacles (min clearance {:.1e}): the infimum of free paths, not a collision", row.min_clearance)
        } else {
            format!("the path touches an obstacle or the boundary (min clearance {:.3e})", row.min_clearance)
        };
    }
}

#[cfg(test)]
mod tests {
    use hapf_proto::job::*;

    /// J* from (-4, 0) for β = ρ = ū = 1 (tests/baselines.rs, from an
    /// independent fast-marching solver extrapolated to spacing 0).
    const THESIS_J_STAR: [f64; 1] = [54.775];

    

    #[test]
    fn each_planner_runs_once_and_its_rows_come_in_the_order_of_the_job() {
        let mut job = hapf_proto::fixtures::thesis_job(vec![Method::Harmonic, Method::Harmonic]);
        job.set_starts(job.starts[..2].to_vec());
        let out = super::run(&job);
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

    #[test]
    fn rows_share_the_roadmap_time_and_fail_with_a_reason() {
        use hapf_proto::job::{Planner, PrmParams};
        let mut job = hapf_proto::fixtures::thesis_job_with(vec![Planner::PrmStar(PrmParams { milestones: 2000 })]);
        job.set_starts(vec![[-4.0, 0.0], [-2.0, 0.5], [4.0, -4.0]]);
        let out = super::run(&job);
        assert_eq!(out.rows.len(), 3);
        let (a, b, c) = (&out.rows[0], &out.rows[1], &out.rows[2]);
        assert!(a.reached && c.reached && a.min_clearance > 0.0 && a.final_distance == 0.0);
        assert!(a.train_s > 0.0 && a.train_s == c.train_s && a.iterations == 2000);
        assert!(a.cost >= THESIS_J_STAR[0] * (1.0 - 2e-3) && a.cost < THESIS_J_STAR[0] * 1.05, "{}", a.cost);
        assert_eq!(b.status, hapf_proto::job::Status::Failed);
        assert!(b.reason.contains("not in the free space"), "{}", b.reason);
        assert_eq!(out.trajectories.len(), 2);
        let mut bad = job.clone();
        bad.goal = [-2.0, 0.5];
        bad.methods = vec![Planner::PrmStar(PrmParams { milestones: 100 })];
        let out = super::run(&bad);
        assert!(out.rows.iter().all(|r| r.status == hapf_proto::job::Status::Failed && r.reason.contains("goal")));
    }
}
