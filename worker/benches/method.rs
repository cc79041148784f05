//! Benchmarks of the method on the thesis scenario (DESIGN.md section 11;
//! targets from issue 3: training under 1 s and a rollout under 20 ms, on
//! one core). The global rayon pool has one thread, so the
//! numbers are single-core.
//!
//! - `offline_training_g15_n2000`: samples + policy iteration (G = 15,
//!   N = 2000, c = 4, at most 15 iterations), the map already built;
//! - `harmonic_rollout_start_-4_0`: one rollout of the untrained controller;
//! - `offline_rollout_start_-4_0`: one rollout of the trained policy.

use criterion::{criterion_group, criterion_main, Criterion};
use hapf_proto::job::{CostParams, HapfParams, MapParams, RolloutParams, Sampling};
use hapf_proto::workspace::Workspace;
use hapf_worker::basis::RbfBasis;
use hapf_worker::controller::{Controller, Harmonic};
use hapf_worker::harmonic_map::HarmonicMap;
use hapf_worker::rollout::{rollout, PolicyFlow};
use hapf_worker::samples;
use hapf_worker::training::train;
use nalgebra::Vector2;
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

const COST: CostParams = CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 };
const GOAL: [f64; 2] = [1.0, 1.0];
const ROLLOUT: RolloutParams =
    RolloutParams { goal_tolerance: 1e-2, time_limit: 3000.0, stall_speed: 1e-6, stall_time: 10.0, rtol: 1e-6, atol: 1e-9 };
const HAPF: HapfParams = HapfParams {
    grid: 15,
    overlap: 0.5,
    gamma: 1.0,
    samples: 2000,
    width_factor: 4.0,
    sampling: Sampling::Uniform,
    margin: 0.1,
    max_iterations: 15,
    tolerance: 1e-3,
    ridge: 1e-10,
};

fn bench(c: &mut Criterion) {
    // One core: the global pool gets one thread (criterion is not Send, so
    // a local pool's `install` cannot wrap it). Fails only if already set.
    let _ = rayon::ThreadPoolBuilder::new().num_threads(1).build_global();
    {
        let ws = Workspace::from_toml(THESIS, "thesis.toml").expect("the thesis workspace parses");
        let map = HarmonicMap::build(&ws, &MapParams { boundary_panels: 800 }).expect("the thesis map builds");
        let ctl = Controller::new(&map, GOAL, &COST, HAPF.gamma).expect("the controller builds");
        let train_once = || {
            let inverse = |q: Vector2<f64>| map.inverse(q);
            let valid = |p: Vector2<f64>| ctl.frame(p).is_some();
            let pts = samples::draw(&ws, &HAPF, 0, &inverse, &valid).expect("samples");
            let basis = RbfBasis::new(ws.bbox(), HAPF.grid, HAPF.overlap, HAPF.width_factor).expect("basis");
            train(&ctl, basis, &pts, &HAPF).expect("training")
        };
        let mut g = c.benchmark_group("thesis");
        g.sample_size(10);
        g.bench_function("offline_training_g15_n2000", |b| b.iter(|| black_box(train_once())));
        g.bench_function("harmonic_rollout_start_-4_0", |b| {
            b.iter(|| black_box(rollout(&PolicyFlow { ctl: &ctl, policy: &Harmonic }, &ws, [-4.0, 0.0], GOAL, &COST, &ROLLOUT)))
        });
        let trained = train_once();
        let policy = trained.policy();
        g.bench_function("offline_rollout_start_-4_0", |b| {
            b.iter(|| black_box(rollout(&PolicyFlow { ctl: &ctl, policy: &policy }, &ws, [-4.0, 0.0], GOAL, &COST, &ROLLOUT)))
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
