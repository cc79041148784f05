//! The baseline planners: RRT*, PRM* and the fast-marching optimum
//! (DESIGN.md section 9), and what they are built of: the eikonal solver,
//! the neighbour grid, the sample graph and the path polish. Each is a
//! planner of its own; its method module (`crate::methods`) adapts it to
//! the one interface, and the harness scores its path under the objective
//! (DESIGN.md section 8), whatever it optimised internally.
//! `visibility` is the exact shortest path for length (issue 30), a library function.
//!
//! Column use specific to the baselines:
//! - `rrt_star`: `iterations` = samples drawn from the start;
//! - `prm_star`: `iterations` = milestones; `train_s` = the roadmap's build;
//! - `optimal`: `iterations` = nodes of the fine grid; `train_s` = the
//!   solve(s) (one fine grid, or the h/2h pair, serves every start);
//!   `plan_s` = the start's descent and polish; `cost_native` = T(start).
//!
//! A failure (no path within the budget, an unreachable start) is a row with
//! `reached = false` and a reason, never a panic.

pub mod eikonal;
pub mod neighbours;
pub mod polish;
pub mod prm_star;
pub mod roadmap_graph;
pub mod rrt_star;
pub mod visibility;

use hapf_proto::workspace::Workspace;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The RNG of one RRT* run: the job seed, one ChaCha stream per start,
/// numbered by the start's index in the sweep (its query's), so a run
/// depends neither on how starts are scheduled nor on how queries are
/// grouped into jobs.
pub fn rrt_rng(seed: u64, start_index: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(start_index as u64);
    rng
}

/// The nodes of the grid of spacing `h` over the workspace's bounding box
/// (`optimal`'s `iterations`).
pub fn grid_nodes(ws: &Workspace, h: f64) -> u64 {
    let [x0, y0, x1, y1] = ws.bbox();
    let n = |a: f64, b: f64| ((b - a) / h).ceil() as u64 + 1;
    n(x0, x1) * n(y0, y1)
}
