//! The baseline methods: `rrt_star` and `optimal` (DESIGN.md
//! section 9), each scored by the common functional (section 8).
//!
//! Every row's `cost` is J_path of the path the method produced
//! ([`crate::cost::path_cost`]), whatever the planner optimised internally.
//! Column use specific to the baselines:
//! - `rrt_star`: `iterations` = samples drawn; `plan_s` = wall time of the run.
//! - `optimal`: `cost_native` = the fast-marching value T(start), Richardson
//!   extrapolated (`2 T_h - T_2h`) when `[optimal].extrapolate` is set, else
//!   T_h; `cost` = J_path of the path found by descending T and polishing it
//!   ([`polish::refine_path`]): a feasible path, so `cost ≥ J*`, while
//!   `cost_native` may lie on either side of J* by the grid error; `iterations` = nodes of the fine
//!   grid; `plan_s` = wall time of the job's solve(s) (one fine grid, or the
//!   h/2h pair, serves every start) plus every start's descent and polish
//!   (starts run in parallel), the same in each of the job's rows.
//!
//! A failure (no path within the budget, an unreachable start) is a row with
//! `reached = false` and a reason, never a panic.

pub mod eikonal;
pub mod neighbours;
pub mod polish;
pub mod prm_star;
pub mod roadmap_graph;
pub mod rrt_star;

use crate::cost::{Functional, Quadratic};
use hapf_proto::geometry::{self as g, Point};
use hapf_proto::job::{Anytime, Job, JobResult, Method, OptimalParams, Planner, RrtParams, RunRow, Trajectory};
use hapf_proto::workspace::Workspace;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::time::Instant;

/// The RNG of one RRT* run: the job seed, one ChaCha stream per start,
/// numbered by the start's index in the sweep (its query's), so a run
/// depends neither on how starts are scheduled nor on how queries are
/// grouped into jobs.
pub fn rrt_rng(seed: u64, start_index: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(start_index as u64);
    rng
}

/// `rrt_star` from every start of the job, in parallel.
pub fn run_rrt_star(job: &Job, params: &RrtParams) -> JobResult {
    let planner = Planner::RrtStar(*params);
    let mut out = JobResult::new(&job.id);
    let f = Quadratic::new(&job.cost, job.goal);
    let results: Vec<_> = (0..job.starts.len())
        .into_par_iter()
        .map(|i| {
            let start = job.starts[i];
            let mut row = RunRow::template(job, &planner, i);
            if !job.workspace.is_free(start) {
                return (row.failed(format!("start ({}, {}) is not in the free space", start[0], start[1])), None, None);
            }
            let mut rng = rrt_rng(job.seed, job.start_index(i));
            let o = rrt_star::plan(&job.workspace, start, job.goal, &f, params, &mut rng);
            row.iterations = o.iterations;
            row.plan_s = o.wall_s;
            let anytime = Anytime { start_index: job.start_index(i), checkpoints: o.checkpoints, tree: o.tree };
            let traj = match o.path {
                Some(path) => {
                    score_path(&mut row, &job.workspace, &f, job.goal, &path);
                    Some(trajectory(Method::RrtStar, job.start_index(i), &path))
                }
                None => {
                    row.reached = false;
                    row.reason = format!("no path to the goal within {} iterations ({} vertices)", o.iterations, o.vertices);
                    None
                }
            };
            (row, traj, Some(anytime))
        })
        .collect();
    for (row, traj, any) in results {
        out.rows.push(row);
        out.trajectories.extend(traj);
        out.anytime.extend(any);
    }
    out
}

/// `optimal` from every start of the job: one solve (two with
/// extrapolation) serves every start.
pub fn run_optimal(job: &Job, params: &OptimalParams) -> JobResult {
    let planner = Planner::Optimal(*params);
    let mut out = JobResult::new(&job.id);
    let f = Quadratic::new(&job.cost, job.goal);
    let clock = Instant::now();
    let solved = eikonal::optimal_paths(&job.workspace, job.goal, &f, params.resolution, params.extrapolate, &job.starts);
    let wall = clock.elapsed().as_secs_f64();
    let nodes = grid_nodes(&job.workspace, params.resolution);
    for i in 0..job.starts.len() {
        let mut row = RunRow::template(job, &planner, i);
        row.iterations = nodes;
        row.plan_s = wall;
        match &solved {
            Err(e) => row = row.failed(format!("fast marching failed: {e}")),
            Ok(per_start) => match &per_start[i] {
                Err(e) => row = row.failed(e.clone()),
                Ok(sol) => {
                    row.cost_native = sol.extrapolated;
                    score_path(&mut row, &job.workspace, &f, job.goal, &sol.path);
                    out.trajectories.push(trajectory(Method::Optimal, job.start_index(i), &sol.path));
                }
            },
        }
        out.rows.push(row);
    }
    out
}

fn grid_nodes(ws: &Workspace, h: f64) -> u64 {
    let [x0, y0, x1, y1] = ws.bbox();
    let n = |a: f64, b: f64| ((b - a) / h).ceil() as u64 + 1;
    n(x0, x1) * n(y0, y1)
}

/// Fills the measured path columns of a row: cost (J_path), path length,
/// exact minimum clearance, final distance, reached.
fn score_path(row: &mut RunRow, ws: &Workspace, f: &dyn Functional, goal: Point, path: &[Point]) {
    row.cost = f.path(path);
    row.path_length = path.windows(2).map(|w| g::dist(w[0], w[1])).sum();
    row.min_clearance = ws.path_clearance(path);
    let end = path.last().copied().unwrap_or([f64::NAN; 2]);
    row.final_distance = g::dist(end, goal);
    row.reached = row.final_distance == 0.0;
    if row.min_clearance.is_nan() || row.min_clearance <= 0.0 {
        row.reason = format!("the path touches an obstacle or the boundary (min clearance {:.3e})", row.min_clearance);
    }
}

fn trajectory(method: Method, start_index: usize, path: &[Point]) -> Trajectory {
    Trajectory { method, start_index, points: path.iter().map(|p| [f64::NAN, p[0], p[1]]).collect() }
}

