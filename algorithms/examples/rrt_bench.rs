//! One RRT* run, for the side-by-side benchmarks against OMPL's C++ RRTstar.
//!
//! Thesis scenario under J (experiments/peers/bench_rrt.sh, issue 4):
//! `cargo run --release -p hapf-algorithms --example rrt_bench -- START_INDEX SEED ITERATIONS`
//! prints one CSV line `start_x,start_y,seed,iterations,seconds,cost`:
//! seconds is the wall time of `rrt_star::plan`, cost its best J_path
//! (DESIGN.md section 8) with β = ρ = ū = 1 and OMPL's RRTstar defaults.
//!
//! OMPL's circles under length (experiments/peers/bench_length.sh, issue 30):
//! `rrt_bench --circles WORKSPACE_TOML QUERIES_TXT QUERY SEED ITERATIONS`
//! (peer_circles: the imported workspace, OMPL's query file) prints
//! `query,start_x,start_y,goal_x,goal_y,seed,iterations,seconds,cost`, cost
//! the best path length ([`PathLength`]), the same defaults, the random
//! stream [`rrt_rng`]`(SEED, QUERY)` as a sweep's row of that query.

mod peer_circles;

use hapf_proto::fixtures::{thesis_workspace, THESIS_GOAL, THESIS_STARTS, UNIT_COST};
use hapf_proto::job::RrtParams;
use hapf_algorithms::baselines::rrt_rng;
use hapf_algorithms::cost::{PathLength, Quadratic};
use hapf_algorithms::baselines::rrt_star;
use std::process::ExitCode;

fn circles(args: &[String]) -> ExitCode {
    let [ws, queries, q, s, n] = args else {
        eprintln!("usage: rrt_bench --circles WORKSPACE_TOML QUERIES_TXT QUERY SEED ITERATIONS");
        return ExitCode::from(2);
    };
    let (Ok(index), Ok(seed), Ok(iterations)) = (q.parse::<usize>(), s.parse::<u64>(), n.parse::<usize>()) else {
        eprintln!("rrt_bench: QUERY, SEED and ITERATIONS are integers");
        return ExitCode::from(2);
    };
    let (ws, queries) = match peer_circles::load(ws, queries) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("rrt_bench: {e}");
            return ExitCode::from(1);
        }
    };
    let Some(query) = queries.get(index) else {
        eprintln!("rrt_bench: query {index} out of range ({} queries)", queries.len());
        return ExitCode::from(2);
    };
    let params = RrtParams { iterations, ..RrtParams::DEFAULT };
    let (start, goal) = (query.start, query.goal);
    let out = rrt_star::plan(&ws, start, goal, &PathLength, &params, &mut rrt_rng(seed, index));
    println!("{index},{},{},{},{},{seed},{},{:.6},{:.9}", start[0], start[1], goal[0], goal[1], out.iterations, out.wall_s, out.best_cost);
    ExitCode::SUCCESS
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("--circles") {
        return circles(&args[1..]);
    }
    let parsed = match args.as_slice() {
        [i, s, n] => i.parse::<usize>().ok().zip(s.parse::<u64>().ok()).zip(n.parse::<usize>().ok()),
        _ => None,
    };
    let Some(((index, seed), iterations)) = parsed.filter(|((i, _), _)| *i < THESIS_STARTS.len()) else {
        eprintln!("usage: rrt_bench START_INDEX(0-3) SEED ITERATIONS | --circles WORKSPACE_TOML QUERIES_TXT QUERY SEED ITERATIONS");
        return ExitCode::from(2);
    };
    let ws = thesis_workspace();
    let f = Quadratic::new(&UNIT_COST, THESIS_GOAL);
    let params = RrtParams { iterations, ..RrtParams::DEFAULT };
    let start = THESIS_STARTS[index];
    let mut rng = rrt_rng(seed, index);
    let out = rrt_star::plan(&ws, start, THESIS_GOAL, &f, &params, &mut rng);
    println!("{},{},{},{},{:.6},{:.9}", start[0], start[1], seed, out.iterations, out.wall_s, out.best_cost);
    ExitCode::SUCCESS
}
