//! Benchmarks of the method on the thesis scenario (DESIGN.md section 11;
//! targets from issue 3: training under 1 s and a rollout under 20 ms, on
//! one core). The global rayon pool has one thread, so the
//! numbers are single-core.
//!
//! - `offline_training_g15_n2000`: samples + policy iteration (G = 15,
//!   N = 2000, c = 4, at most 15 iterations), the map already built;
//! - `controller_frame_P_alpha_at_-4_0`: f, J_f⁻¹, P(p) and α(p) at one point;
//! - `harmonic_rollout_start_-4_0`: one rollout of the untrained controller;
//! - `offline_rollout_start_-4_0`: one rollout of the trained policy.

use criterion::{criterion_group, criterion_main, Criterion};
use hapf_proto::job::{CostParams, HapfParams, MapParams, RolloutParams};
use hapf_proto::fixtures::{thesis_workspace, THESIS_GOAL, UNIT_COST};
use hapf_algorithms::thesis::basis::RbfBasis;
use hapf_algorithms::field::controller::{Controller, Harmonic};
use hapf_algorithms::map::harmonic_map::HarmonicMap;
use hapf_algorithms::field::rollout::{rollout, PolicyFlow};
use hapf_algorithms::thesis::samples;
use hapf_algorithms::thesis::training::train;
use nalgebra::Vector2;
use std::hint::black_box;

const COST: CostParams = UNIT_COST;
const GOAL: [f64; 2] = THESIS_GOAL;
const ROLLOUT: RolloutParams = RolloutParams::DEFAULT;
const HAPF: HapfParams = HapfParams::DEFAULT;

fn bench(c: &mut Criterion) {
    // One core: the global pool gets one thread (criterion is not Send, so
    // a local pool's `install` cannot wrap it). Fails only if already set.
    let _ = rayon::ThreadPoolBuilder::new().num_threads(1).build_global();
    {
        let ws = thesis_workspace();
        let map = HarmonicMap::build(&ws, &MapParams::DEFAULT).expect("the thesis map builds");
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
        g.bench_function("controller_frame_P_alpha_at_-4_0", |b| b.iter(|| black_box(ctl.frame(Vector2::new(-4.0, 0.0)))));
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
