//! Benchmarks of the baselines on the thesis scenario (DESIGN.md section 9):
//! RRT* samples per second at 20,000 iterations (criterion reports it as
//! throughput, elements = iterations); one fast-marching solve at spacings
//! 0.02 and 0.01 (experiments/peers/bench_fmm.py compares the 0.01 median
//! with scikit-fmm); and the `optimal` method's work for one job of the
//! thesis sweep (solves at 0.01 and 0.02 m, then descent and polish per
//! start) with one start and with the four thesis starts, whose difference
//! is the cost of the extra starts. Run with
//! `cargo bench -p hapf-algorithms --bench baselines`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hapf_proto::fixtures::{thesis_workspace, THESIS_GOAL, THESIS_STARTS, UNIT_COST};
use hapf_proto::job::{OptimalParams, RrtParams};
use hapf_proto::workspace::Workspace;
use hapf_algorithms::baselines::rrt_rng;
use hapf_algorithms::cost::Quadratic;
use hapf_algorithms::baselines::{eikonal, rrt_star};
use std::hint::black_box;

fn setup() -> (Workspace, Quadratic) {
    (thesis_workspace(), Quadratic::new(&UNIT_COST, THESIS_GOAL))
}

fn rrt(c: &mut Criterion) {
    let (ws, f) = setup();
    let iterations = 20_000;
    let params = RrtParams { iterations, ..RrtParams::DEFAULT };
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

fn optimal(c: &mut Criterion) {
    let (ws, f) = setup();
    let OptimalParams { resolution, extrapolate, .. } = OptimalParams::DEFAULT;
    let mut group = c.benchmark_group("optimal");
    group.sample_size(10);
    for n in [1, THESIS_STARTS.len()] {
        let starts = &THESIS_STARTS[..n];
        group.bench_function(format!("thesis_{n}_starts"), |b| {
            b.iter(|| black_box(eikonal::optimal_paths(&ws, THESIS_GOAL, &f, resolution, extrapolate, starts).map(|v| v.len())))
        });
    }
    group.finish();
}

criterion_group!(benches, rrt, fmm, optimal);
criterion_main!(benches);
