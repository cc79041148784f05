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
//!
//! OMPL's circles under length (experiments/peers/bench_length.sh, issue 30):
//! `prm_bench --circles WORKSPACE_TOML QUERIES_TXT SEED MILESTONES QUERIES`
//! answers queries 0 .. QUERIES-1 as a sweep does in one worker
//! (peer_circles: the imported workspace, OMPL's query file): each query
//! has its own goal, so its own job and roadmap, [`Roadmap::shared`] for
//! that goal under [`PathLength`]: the first query draws and joins the
//! milestones (from [`roadmap_rng`]`(SEED)` alone, the same for every
//! query), every later one joins its goal to the milestones the process
//! kept, with the edge checks earlier goals did; then [`Roadmap::query`] of
//! its start. `--circles-fresh` builds every query's roadmap from nothing
//! ([`Roadmap::build`], as a sweep did before the milestones were shared):
//! the same answers, bit for bit. Prints one line per query,
//! `query,start_x,start_y,goal_x,goal_y,seed,milestones,build_seconds,query_seconds,cost,edges`
//! (build_seconds: what that query's roadmap took; edges: segments it
//! checked).

use hapf_proto::fixtures::{thesis_workspace, THESIS_GOAL, THESIS_STARTS, UNIT_COST};
use hapf_algorithms::baselines::prm_star::{roadmap_rng, Roadmap};
use hapf_algorithms::cost::{Functional, Quadratic};
use hapf_algorithms::cost::{PathLength, Scored};
use std::process::ExitCode;

mod peer_circles;

fn circles(args: &[String], fresh: bool) -> ExitCode {
    let [ws, queries, s, n, count] = args else {
        eprintln!("usage: prm_bench --circles[-fresh] WORKSPACE_TOML QUERIES_TXT SEED MILESTONES QUERIES");
        return ExitCode::from(2);
    };
    let (Ok(seed), Ok(milestones), Ok(count)) = (s.parse::<u64>(), n.parse::<usize>(), count.parse::<usize>()) else {
        eprintln!("prm_bench: SEED, MILESTONES and QUERIES are integers");
        return ExitCode::from(2);
    };
    let (ws, queries) = match peer_circles::load(ws, queries) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("prm_bench: {e}");
            return ExitCode::from(1);
        }
    };
    if count > queries.len() {
        eprintln!("prm_bench: {count} queries asked, {} in the file", queries.len());
        return ExitCode::from(2);
    }
    for (i, q) in queries.iter().take(count).enumerate() {
        let built = if fresh { Roadmap::build(&ws, q.goal, &PathLength, milestones, &mut roadmap_rng(seed)) } else { Roadmap::shared(&ws, q.goal, &Scored::Length(PathLength), milestones, seed) };
        let map = match built {
            Ok(m) => m,
            Err(e) => {
                eprintln!("prm_bench: query {i}: {e}");
                return ExitCode::from(1);
            }
        };
        let a = map.query(&ws, &PathLength, q.start);
        let cost = a.path.as_deref().map_or(f64::INFINITY, |p| PathLength.path(p));
        let (s, g) = (q.start, q.goal);
        println!("{i},{},{},{},{},{seed},{milestones},{:.6},{:.6},{:.9},{}", s[0], s[1], g[0], g[1], map.build_s, a.wall_s, cost, map.work().checked);
    }
    ExitCode::SUCCESS
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("--circles") => return circles(&args[1..], false),
        Some("--circles-fresh") => return circles(&args[1..], true),
        _ => {}
    }
    let parsed = match args.as_slice() {
        [i, s, n] => i.parse::<usize>().ok().zip(s.parse::<u64>().ok()).zip(n.parse::<usize>().ok()),
        _ => None,
    };
    let Some(((index, seed), milestones)) = parsed.filter(|((i, _), _)| *i < THESIS_STARTS.len()) else {
        eprintln!("usage: prm_bench START_INDEX(0-3) SEED MILESTONES | --circles[-fresh] WORKSPACE_TOML QUERIES_TXT SEED MILESTONES QUERIES");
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
