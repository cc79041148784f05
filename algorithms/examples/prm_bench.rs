//! One PRM* roadmap and one query on the thesis scenario, for the
//! side-by-side benchmark against OMPL's C++ PRMstar
//! (experiments/peers/bench_prm.sh, issue 18).
//!
//! `cargo run --release -p hapf-algorithms --example prm_bench -- START_INDEX SEED MILESTONES`
//! prints one CSV line
//! `start_x,start_y,seed,milestones,build_seconds,query_seconds,cost,edges`:
//! build_seconds is [`Roadmap::build`] (milestones, graph, goal and the
//! Dijkstra from it), query_seconds [`Roadmap::query`], cost the answer's
//! J_path (DESIGN.md section 8) with β = ρ = ū = 1, edges the free edges
//! the build checked (of the candidate k-nearest pairs).

use hapf_proto::fixtures::{thesis_workspace, THESIS_GOAL, THESIS_STARTS, UNIT_COST};
use hapf_algorithms::baselines::prm_star::{roadmap_rng, Roadmap};
use hapf_algorithms::cost::{Functional, Quadratic};
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let parsed = match args.as_slice() {
        [i, s, n] => i.parse::<usize>().ok().zip(s.parse::<u64>().ok()).zip(n.parse::<usize>().ok()),
        _ => None,
    };
    let Some(((index, seed), milestones)) = parsed.filter(|((i, _), _)| *i < THESIS_STARTS.len()) else {
        eprintln!("usage: prm_bench START_INDEX(0-3) SEED MILESTONES");
        return ExitCode::from(2);
    };
    let ws = thesis_workspace();
    let f = Quadratic::new(&UNIT_COST, THESIS_GOAL);
    let start = THESIS_STARTS[index];
    let map = match Roadmap::build(&ws, THESIS_GOAL, &f, milestones, &mut roadmap_rng(seed)) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("prm_bench: {e}");
            return ExitCode::from(1);
        }
    };
    let q = map.query(&ws, &f, start);
    let cost = q.path.as_deref().map_or(f64::INFINITY, |p| f.path(p));
    println!("{},{},{},{},{:.6},{:.6},{:.9},{}", start[0], start[1], seed, milestones, map.build_s, q.wall_s, cost, map.work().checked);
    ExitCode::SUCCESS
}
