//! The baselines on the thesis scenario (DESIGN.md section 9): the optimal
//! reference and RRT* against independent reference values, RRT* paths
//! re-checked for collisions by an independent distance computation, and
//! determinism under a seed.

use hapf_proto::geometry::Point;
use hapf_proto::job::{CostParams, Job, MapParams, Method, OptimalParams, Planner, RolloutParams, RrtParams, RunRow, Status, Trajectory};
use hapf_proto::fixtures::{thesis_workspace, THESIS_STARTS};
use hapf_worker::run_job::run_job;

const DISKS: [(Point, f64); 3] = [([-2.0, 0.5], 1.0), ([0.5, 2.5], 0.8), ([2.5, -1.5], 1.0)];
const STARTS: [Point; 4] = THESIS_STARTS;

/// J* for β = ρ = ū = 1, extrapolated to spacing 0 from an independent
/// second-order fast-marching solver (scikit-fmm) on grids of 1001, 2001 and
/// 4001 points a side (reference/thesis_scenario.md); 46.333 is 139/3.
const J_STAR: [f64; 4] = [54.775, 16.053, 46.333, 77.679];

fn job(methods: Vec<Method>, seed: u64, iterations: usize) -> Job {
    let mut j = Job {
        id: String::new(),
        config: "baselines-test".into(),
        workspace: thesis_workspace(),
        goal: [1.0, 1.0],
        starts: STARTS.to_vec(),
        start_indices: (0..STARTS.len()).collect(),
        methods: methods
            .into_iter()
            .map(|m| match m {
                Method::RrtStar => Planner::RrtStar(RrtParams { iterations, ..RrtParams::DEFAULT }),
                Method::Optimal => Planner::Optimal(OptimalParams { resolution: 0.01, ..OptimalParams::DEFAULT }),
                m => Planner::default_for(m),
            })
            .collect(),
        seed,
        cost: CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 },
        objective: hapf_proto::job::Objective::Quadratic,
        map: MapParams::uniform(400),
        rollout: RolloutParams::DEFAULT,
    };
    j.id = j.content_id().unwrap();
    j
}

fn rows_of(rows: &[RunRow], method: Method) -> Vec<&RunRow> {
    let mut r: Vec<&RunRow> = rows.iter().filter(|r| r.method == method).collect();
    r.sort_by_key(|r| r.start_index);
    r
}

/// Clearance of p computed here, independently of hapf's geometry module:
/// the distance to the nearest disk and to the square's sides.
fn independent_clearance(p: Point) -> f64 {
    let square = (5.0 - p[0].abs()).min(5.0 - p[1].abs());
    DISKS.iter().map(|(c, r)| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt() - r).fold(square, f64::min)
}

/// The smallest clearance at points every 1e-3 m along a polyline.
fn dense_min_clearance(points: &[[f64; 3]]) -> f64 {
    let mut worst = f64::INFINITY;
    for w in points.windows(2) {
        let (a, b) = ([w[0][1], w[0][2]], [w[1][1], w[1][2]]);
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let n = (len / 1e-3).ceil().max(1.0) as usize;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            worst = worst.min(independent_clearance([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]));
        }
    }
    worst
}

#[test]
fn optimal_reference_matches_independent_fast_marching_within_half_percent() {
    let out = run_job(&job(vec![Method::Optimal], 0, 0));
    let rows = rows_of(&out.rows, Method::Optimal);
    assert_eq!(rows.len(), 4);
    for (row, want) in rows.iter().zip(J_STAR) {
        assert_eq!(row.status, Status::Ok, "{}", row.reason);
        assert!(row.reached, "{}", row.reason);
        println!("optimal start {}: T extrapolated {:.4}, descended path J {:.4}, reference {want}", row.start_index, row.cost_native, row.cost);
        assert!((row.cost_native / want - 1.0).abs() < 5e-3, "T(start) = {} vs {want}", row.cost_native);
        assert!((row.cost / want - 1.0).abs() < 5e-3, "J_path of the descended path = {} vs {want}", row.cost);
        assert!(row.min_clearance > 0.0);
    }
    for t in &out.trajectories {
        assert!(dense_min_clearance(&t.points) > 0.0, "optimal path {} collides", t.start_index);
    }
}

#[test]
fn rrt_star_20k_iterations_is_within_two_percent_of_optimal_and_collision_free() {
    let seeds = 5u64;
    let mut sums = [0.0; 4];
    for seed in 0..seeds {
        let out = run_job(&job(vec![Method::RrtStar], seed, 20_000));
        let rows = rows_of(&out.rows, Method::RrtStar);
        assert_eq!(rows.len(), 4);
        for row in &rows {
            assert_eq!(row.status, Status::Ok, "{}", row.reason);
            assert!(row.reached, "seed {seed} start {}: {}", row.start_index, row.reason);
            assert!(row.cost >= J_STAR[row.start_index] * (1.0 - 2e-3), "cheaper than the optimum: {}", row.cost);
            assert!(row.min_clearance > 0.0);
            assert_eq!(row.iterations, 20_000);
            sums[row.start_index] += row.cost;
        }
        println!("seed {seed}: {:?}", rows.iter().map(|r| (r.cost, r.plan_s)).collect::<Vec<_>>());
        for t in &out.trajectories {
            let c = dense_min_clearance(&t.points);
            assert!(c > 0.0, "seed {seed} start {}: the path comes within {c} of an obstacle", t.start_index);
            let first = t.points.first().unwrap();
            let last = t.points.last().unwrap();
            assert_eq!([first[1], first[2]], STARTS[t.start_index]);
            assert_eq!([last[1], last[2]], [1.0, 1.0]);
        }
        assert_eq!(out.anytime.len(), 4);
    }
    for (i, want) in J_STAR.iter().enumerate() {
        let mean = sums[i] / seeds as f64;
        println!("rrt_star start {i}: mean cost {mean:.4} over {seeds} seeds, optimum {want}, gap {:.3}%", 100.0 * (mean / want - 1.0));
        assert!(mean < want * 1.02, "start {i}: mean {mean} vs {want}");
    }
}

#[test]
fn rrt_star_same_seed_gives_the_same_path_and_another_seed_does_not() {
    // Compare the (x, y) points: t is NaN for geometric paths, and NaN != NaN.
    let xy = |t: &Trajectory| t.points.iter().map(|p| (p[1], p[2])).collect::<Vec<_>>();
    let path = |seed| -> Vec<Vec<(f64, f64)>> { run_job(&job(vec![Method::RrtStar], seed, 2000)).trajectories.iter().map(xy).collect() };
    let (a, b, c) = (path(11), path(11), path(12));
    assert_eq!(a.len(), 4);
    assert_eq!(a, b);
    assert_ne!(a, c);
}
