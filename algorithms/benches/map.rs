//! Harmonic map benchmarks (issue 2): building the map of the thesis
//! workspace at the default panel count, and evaluating q plus J_q at one
//! point, by the treecode (`eval`) and by the direct panel sum.

use criterion::{criterion_group, criterion_main, Criterion};
use hapf_proto::job::MapParams;
use hapf_proto::workspace::{Obstacle, Workspace};
use hapf_algorithms::map::harmonic_map::{HarmonicMap, DEFAULT_BOUNDARY_PANELS};
use nalgebra::Vector2;
use std::hint::black_box;

/// reference/thesis_scenario.md: the 10 m square and its three disks.
fn thesis_square() -> Workspace {
    let disk = |x: f64, y: f64, r: f64| Obstacle::Disk { center: [x, y], radius: r };
    Workspace::new(
        "thesis-square".into(),
        vec![[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]],
        vec![disk(-2.0, 0.5, 1.0), disk(0.5, 2.5, 0.8), disk(2.5, -1.5, 1.0)],
        "bench",
    )
    .expect("the thesis workspace is valid")
}

fn bench_map(c: &mut Criterion) {
    let ws = thesis_square();
    let params = MapParams::uniform(DEFAULT_BOUNDARY_PANELS);
    let mut g = c.benchmark_group("harmonic_map");
    g.sample_size(20);
    g.bench_function("build_thesis_square", |b| {
        b.iter(|| HarmonicMap::build(black_box(&ws), &params).expect("builds"))
    });
    g.finish();

    let map = HarmonicMap::build(&ws, &params).expect("builds");
    eprintln!(
        "panels {} (outer {}), tree nodes {}, panel length {:.4} m, condition estimate {:.3e}",
        map.panel_count(),
        map.outer_panel_count(),
        map.tree_node_count(),
        map.panel_length(),
        map.condition_estimate()
    );
    let mut g = c.benchmark_group("harmonic_map_eval");
    // The goal, a start, and a point 0.1 m (two panel lengths) from a wall.
    for (name, p) in [("goal_1_1", [1.0, 1.0]), ("start_-4_0", [-4.0, 0.0]), ("near_wall", [4.9, 0.3])] {
        let p = Vector2::new(p[0], p[1]);
        g.bench_function(format!("q_and_j_treecode/{name}"), |b| b.iter(|| map.eval(black_box(p))));
        g.bench_function(format!("q_and_j_direct/{name}"), |b| b.iter(|| map.eval_direct(black_box(p))));
    }
    g.finish();
}

criterion_group!(benches, bench_map);
criterion_main!(benches);
