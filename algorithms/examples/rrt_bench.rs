//! One RRT* run on the thesis scenario, for the side-by-side benchmark
//! against OMPL's C++ RRTstar (experiments/peers/bench_rrt.sh, issue 4).
//!
//! `cargo run --release -p hapf-algorithms --example rrt_bench -- START_INDEX SEED ITERATIONS`
//! prints one CSV line `start_x,start_y,seed,iterations,seconds,cost`:
//! seconds is the wall time of `rrt_star::plan`, cost its best J_path
//! (DESIGN.md section 8) with β = ρ = ū = 1 and OMPL's RRTstar defaults.

use hapf_proto::fixtures::{thesis_workspace, THESIS_GOAL, THESIS_STARTS, UNIT_COST};
use hapf_proto::job::RrtParams;
use hapf_algorithms::baselines::rrt_rng;
use hapf_algorithms::cost::Quadratic;
use hapf_algorithms::baselines::rrt_star;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let parsed = match args.as_slice() {
        [i, s, n] => i.parse::<usize>().ok().zip(s.parse::<u64>().ok()).zip(n.parse::<usize>().ok()),
        _ => None,
    };
    let Some(((index, seed), iterations)) = parsed.filter(|((i, _), _)| *i < THESIS_STARTS.len()) else {
        eprintln!("usage: rrt_bench START_INDEX(0-3) SEED ITERATIONS");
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
