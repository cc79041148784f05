//! Benchmarks of methods `ceiling` and `energy` on the thesis scenario
//! (DESIGN.md section 13; issue 11 targets: energy training under 2 s at
//! G = 15, N = 2000, a rollout under 5 ms, one core). The global rayon pool
//! has one thread, so the numbers are single-core.
//!
//! - `box_projection_m3`: one exact box projection, M + 1 = 4 gains;
//! - `ceiling_build_fmm_0.01`: the fast-marching critic at 0.01 m plus its
//!   node gradients (the method's train_s);
//! - `ceiling_rollout_start_-4_0`, `energy_rollout_start_-4_0`: one rollout;
//! - `energy_training_g15_n2000`: samples + policy iteration with the
//!   default [energy] settings, the map already built.

use criterion::{criterion_group, criterion_main, Criterion};
use hapf_proto::job::{CeilingParams, EnergyParams};
use hapf_proto::fixtures::{thesis_workspace, THESIS_GOAL, UNIT_COST};
use hapf_proto::job::{HapfParams, MapParams, RolloutParams};
use hapf_algorithms::box_projection::GainBox;
use hapf_algorithms::box_projection::ceiling::CeilingPolicy;
use hapf_algorithms::field::controller::Controller;
use hapf_algorithms::box_projection::energy::{train_energy_on_map, EnergySetup};
use hapf_algorithms::field::rollout::{rollout, PolicyFlow};
use hapf_algorithms::map::harmonic_map::HarmonicMap;
use nalgebra::Vector2;
use std::hint::black_box;

const ROLLOUT: RolloutParams = RolloutParams::DEFAULT;
const HAPF: HapfParams = HapfParams::DEFAULT;

fn bench(c: &mut Criterion) {
    let _ = rayon::ThreadPoolBuilder::new().num_threads(1).build_global();
    let ws = thesis_workspace();
    let map = HarmonicMap::build(&ws, &MapParams::DEFAULT).expect("the thesis map builds");
    let ctl = Controller::new(&map, THESIS_GOAL, &UNIT_COST, HAPF.gamma).expect("the controller builds");
    let mut g = c.benchmark_group("beyond");
    g.sample_size(10);
    let frame = ctl.frame(Vector2::new(-4.0, 0.0)).expect("a frame at (-4, 0)");
    let bx = GainBox::new(0.05, 1000.0, 1e-4).expect("a valid box");
    g.bench_function("box_projection_m3", |b| b.iter(|| black_box(bx.project(&frame.pm, frame.alpha, Vector2::new(0.6, -0.8)))));
    let build = || CeilingPolicy::build(&ws, THESIS_GOAL, &UNIT_COST, &CeilingParams::DEFAULT).expect("ceiling builds");
    g.bench_function("ceiling_build_fmm_0.01", |b| b.iter(|| black_box(build())));
    let ceiling = build();
    g.bench_function("ceiling_rollout_start_-4_0", |b| {
        b.iter(|| black_box(rollout(&PolicyFlow { ctl: &ctl, policy: &ceiling }, &ws, [-4.0, 0.0], THESIS_GOAL, &UNIT_COST, &ROLLOUT)))
    });
    let params = EnergyParams::DEFAULT;
    let setup = EnergySetup { ws: &ws, cost: &UNIT_COST, rollout: &ROLLOUT, hapf: &HAPF, params: &params };
    let train = || train_energy_on_map(&map, &ctl, &setup, 0).expect("energy trains");
    g.bench_function("energy_training_g15_n2000", |b| b.iter(|| black_box(train())));
    let trained = train();
    g.bench_function("energy_rollout_start_-4_0", |b| {
        b.iter(|| black_box(rollout(&PolicyFlow { ctl: &ctl, policy: &trained.policy }, &ws, [-4.0, 0.0], THESIS_GOAL, &UNIT_COST, &ROLLOUT)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
