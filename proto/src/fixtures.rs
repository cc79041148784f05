//! The thesis scenario (chapter 5) as ready-made values, for tests and
//! benchmarks across the workspace, so that no test carries its own copy.
//!
//! The workspace is the file the project ships,
//! `experiments/workspaces/thesis_square.toml` (a reconstruction: the
//! thesis's figures are lost), compiled in so tests need no path.

use crate::geometry::Point;
use crate::job::{CostParams, Job, MapParams, Method, Planner, RolloutParams};
use crate::workspace::Workspace;

/// The text of experiments/workspaces/thesis_square.toml.
pub const THESIS_SQUARE_TOML: &str = include_str!("../../experiments/workspaces/thesis_square.toml");

/// The goal p0 of every run in the thesis.
pub const THESIS_GOAL: Point = [1.0, 1.0];

/// The four starts of thesis Table 5.1.
pub const THESIS_STARTS: [Point; 4] = [[-4.0, 0.0], [0.0, 4.0], [1.0, -4.0], [4.0, -4.0]];

/// β = ρ = ū = 1, as in the reference values.
pub const UNIT_COST: CostParams = CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 };

/// The thesis workspace: the square [-5, 5]² with three disks.
pub fn thesis_workspace() -> Workspace {
    // The file is part of this repository and checked by tests/bad_inputs
    // and the workspace tests; it always parses.
    Workspace::from_toml(THESIS_SQUARE_TOML, "experiments/workspaces/thesis_square.toml")
        .unwrap_or_else(|e| panic!("the shipped thesis workspace is invalid: {e}"))
}

/// The 10 m square [-5, 5]² with these `[[obstacle]]` tables (TOML text),
/// for tests that need a workspace of their own.
pub fn square(obstacles: &str) -> Workspace {
    let text = format!("name = \"t\"\n[boundary]\npolygon = [[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]]\n{obstacles}");
    Workspace::from_toml(&text, "inline.toml").unwrap_or_else(|e| panic!("a test's square workspace is invalid: {e}"))
}

/// The disk of radius 5 about the origin as an inscribed regular polygon
/// of `sides` sides, with no obstacle: the domain of the synthetic disk map
/// (`algorithms/src/field/controller.rs`, `synthetic::DiskMap`), where the
/// harmonic field is radial and the straight line is the optimum.
pub fn disk(sides: usize) -> Workspace {
    let poly: Vec<Point> = (0..sides)
        .map(|i| {
            let t = i as f64 * std::f64::consts::TAU / sides as f64;
            [5.0 * t.cos(), 5.0 * t.sin()]
        })
        .collect();
    Workspace::new("disk".into(), poly, vec![], "disk").unwrap_or_else(|e| panic!("a test's disk workspace is invalid: {e}"))
}

/// A job on the thesis scenario with every setting at the sweep file's
/// default (G = 15, λ = 0.5, γ = 1, N = 2000, a = 10, 20,000 RRT*
/// iterations, fast marching at 0.01 m), seed 0, its id set.
pub fn thesis_job(methods: Vec<Method>) -> Job {
    thesis_job_with(methods.into_iter().map(Planner::default_for).collect())
}

/// The thesis scenario's job with these planners (settings as given).
pub fn thesis_job_with(methods: Vec<Planner>) -> Job {
    let mut j = Job {
        id: String::new(),
        config: "thesis".into(),
        workspace: thesis_workspace(),
        goal: THESIS_GOAL,
        starts: THESIS_STARTS.to_vec(),
        start_indices: (0..THESIS_STARTS.len()).collect(),
        methods,
        seed: 0,
        cost: UNIT_COST,
        objective: crate::objective::Objective::Quadratic,
        // experiments/thesis.toml's pinned map and field: uniform panels, dense LU, the thesis's τ.
        map: MapParams { solver: crate::job::MapSolver::Dense, tau: crate::job::Tau::Thesis, ..MapParams::uniform(800) },
        rollout: RolloutParams::DEFAULT,
    };
    j.id = j.content_id().unwrap_or_else(|e| panic!("the thesis fixture job encodes: {e}"));
    j
}

/// A small job for bookkeeping tests: the unit square without obstacles,
/// goal (0.5, 0.5), two starts, short limits, default method settings. `id`
/// and `config` are as given (not a content hash), so tests can name jobs.
pub fn unit_square_job(id: &str, config: &str, methods: Vec<Method>) -> Job {
    let square = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let workspace = Workspace::new("w".into(), square, vec![], "fixture")
        .unwrap_or_else(|e| panic!("the unit square is a valid workspace: {e}"));
    Job {
        id: id.into(),
        config: config.into(),
        workspace,
        goal: [0.5, 0.5],
        starts: vec![[0.1, 0.1], [0.9, 0.9]],
        start_indices: vec![0, 1],
        methods: methods.into_iter().map(Planner::default_for).collect(),
        seed: 0,
        cost: UNIT_COST,
        objective: crate::objective::Objective::Quadratic,
        map: MapParams::uniform(100),
        rollout: RolloutParams { time_limit: 10.0, stall_time: 1.0, ..RolloutParams::DEFAULT },
    }
}

/// A seeded random disk field for the map's tests and measurements
/// (issue 28): `count` disks of radius in [0.25, 0.6] m in the square
/// [0, side]², drawn by rejection so that every pairwise gap and every
/// wall clearance is at least `gap`. None when 10⁷ draws do not place them.
pub fn random_disk_field(seed: u64, side: f64, count: usize, gap: f64) -> Option<Workspace> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut disks: Vec<([f64; 2], f64)> = Vec::new();
    for _ in 0..10_000_000 {
        if disks.len() == count {
            break;
        }
        let r = rng.random_range(0.25..0.6);
        let lo = r + gap;
        let c = [rng.random_range(lo..side - lo), rng.random_range(lo..side - lo)];
        if disks.iter().all(|(d, s)| (c[0] - d[0]).hypot(c[1] - d[1]) - r - s >= gap) {
            disks.push((c, r));
        }
    }
    if disks.len() < count {
        return None;
    }
    let obstacles = disks.into_iter().map(|(center, radius)| crate::workspace::Obstacle::Disk { center, radius }).collect();
    let boundary = vec![[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]];
    Workspace::new(format!("random-disks-{seed}"), boundary, obstacles, "random_disk_field").ok()
}
