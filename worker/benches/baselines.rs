//! Benchmarks of the baselines on the thesis scenario (DESIGN.md section 9):
//! RRT* samples per second at 20,000 iterations (criterion reports it as
//! throughput, elements = iterations), and one fast-marching solve at
//! spacings 0.02 and 0.01. Run with `cargo bench -p hapf-worker --bench baselines`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hapf_proto::job::{CostParams, RrtParams};
use hapf_proto::workspace::Workspace;
use hapf_worker::baselines::rrt_rng;
use hapf_worker::cost::Quadratic;
use hapf_worker::{eikonal, rrt_star};
use std::hint::black_box;

const THESIS: &str = r#"
name = "thesis-square"
[boundary]
polygon = [[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]]
[[obstacle]]
disk = { center = [-2.0, 0.5], radius = 1.0 }
[[obstacle]]
disk = { center = [0.5, 2.5], radius = 0.8 }
[[obstacle]]
disk = { center = [2.5, -1.5], radius = 1.0 }
"#;

fn setup() -> (Workspace, Quadratic) {
    let ws = Workspace::from_toml(THESIS, "thesis_square.toml").expect("valid workspace");
    (ws, Quadratic::new(&CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 }, [1.0, 1.0]))
}

fn rrt(c: &mut Criterion) {
    let (ws, f) = setup();
    let iterations = 20_000;
    let params = RrtParams { iterations, time_budget_s: None, range_factor: 0.2, goal_bias: 0.05, rewire_factor: 1.1 };
    let mut group = c.benchmark_group("rrt_star");
    group.sample_size(10).throughput(Throughput::Elements(iterations as u64));
    for (i, start) in [[-4.0, 0.0], [4.0, -4.0]].into_iter().enumerate() {
        let mut seed = 0u64;
        group.bench_function(format!("20k_iterations_from_{start:?}"), |b| {
            b.iter(|| {
                seed += 1;
                let mut rng = rrt_rng(seed, i);
                black_box(rrt_star::plan(&ws, start, [1.0, 1.0], &f, &params, &mut rng).best_cost)
            })
        });
    }
    group.finish();
}

fn fmm(c: &mut Criterion) {
    let (ws, f) = setup();
    let mut group = c.benchmark_group("fast_marching");
    group.sample_size(10);
    for h in [0.02, 0.01] {
        group.bench_function(format!("solve_h{h}"), |b| b.iter(|| black_box(eikonal::solve(&ws, [1.0, 1.0], &f, h).map(|t| t.nodes()))));
    }
    group.finish();
}

criterion_group!(benches, rrt, fmm);
criterion_main!(benches);
