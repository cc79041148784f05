//! The phases of a job that the memory estimate and the run-time order
//! are built from (see the parent module's model): each helper states its
//! formula and where in the worker the memory is allocated. A method's
//! module (`crate::methods`) lists its phases from these.

use crate::map_settings::{DiskRule, MapParams, MapSolver, PanelRule};
use crate::methods::hapf::HapfParams;
use crate::workspace::{Obstacle, Workspace};

/// What the phases need to know of a job: its workspace, its number of
/// starts and the map's discretisation.
#[derive(Debug, Clone, Copy)]
pub struct JobSizes<'a> {
    pub workspace: &'a Workspace,
    pub starts: usize,
    pub map: MapParams,
    /// The sweep's objective (which solver `optimal` runs).
    pub objective: crate::objective::Objective,
}

/// Bytes of an f64.
const F64: f64 = 8.0;

/// Resident memory of a worker before its first job, measured: the binary,
/// its libraries, the rayon pool and the iceoryx2 segments it has touched
/// (VmHWM of an idle `worker`, about 9 MB, rounded up).
pub const PROCESS_BASE: f64 = 10e6;

/// Retained bytes of the built map per panel: the panel arrays (6 f64) and
/// the treecode (about P/4 nodes, each with 32 complex expansion terms for
/// q_x and q_y and their derivatives: about 3 KB a node).
pub(crate) const MAP_BYTES_PER_PANEL: f64 = 1024.0;

/// Bytes of one rollout's buffers: the recorded path, (t, p) = 24 bytes a
/// point, for a typical 40,000 recorded points (the ODE's hard cap of
/// 500,000 steps is rarely approached; a rollout that runs long is slow
/// before it is large), and the decimated output of at most 2000 points.
const ROLLOUT_BYTES: f64 = 1e6;

/// Bytes per RRT* tree node: the tree's arrays (position 16, parent 4,
/// edge cost 8, cost 8, three child-list links 12 = 48), the bucket grid of
/// `algorithms/src/baselines/neighbours.rs` (a point copy 16; an entry of 24 in
/// a cell vector grown by doubling, and the cell headers: about 64; its old
/// and new cells both alive while it is rebuilt: 144 then), the edge list
/// of the result (32) and its encoded copy on the way to the coordinator
/// (32): the larger of 48 + 144 and 48 + 80 + 64, rounded up.
const RRT_BYTES_PER_NODE: f64 = 200.0;

/// Bytes per fast-marching grid node at the solver's high point: the state
/// (1), the rate (8) and the arrival times T (8), plus the heap's share and
/// rayon's collect of the rate into chunks before the final vector (3).
const FMM_BYTES_PER_NODE: f64 = 20.0;

/// Bytes per training sample besides the matrices: the sample (16), its
/// controller frame (p, f, α and the 2 x (M+1) matrix P: 64 + 16(M+1) plus
/// a vector header) and its gain vector k (8(M+1) plus a header), before
/// and after improvement.
fn sample_bytes(obstacles: usize) -> f64 {
    let m1 = (obstacles + 1) as f64;
    16.0 + 64.0 + 24.0 + 16.0 * m1 + 2.0 * (24.0 + 8.0 * m1)
}

/// One phase of a planner: what is alive at its high point, and roughly
/// how long it runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Phase {
    /// What runs, in words: "the panel system (1201 x 1201, LU)".
    pub what: String,
    /// The sweep field that sets its size, for the message.
    pub field: &'static str,
    pub bytes: f64,
    /// Seconds of one core, from the leading term of its work with a
    /// constant fitted to the README's Performance table: good to a factor
    /// of about 2, used only to hand out long jobs first ([`work_seconds`]).
    pub seconds: f64,
}


/// Panels the harmonic map cuts the workspace into, as
/// `algorithms/src/map/harmonic_map.rs` (`cut_workspace`) and `panels.rs`
/// (`Panels::cut`) do: target length L = S/n for the outer perimeter S and
/// n = `boundary_panels`; an outer edge gets max(1, round(len/L)) panels, an
/// obstacle edge max(1, ceil(len/L)); a disk of radius r is the
/// circumscribed polygon of max(8, ceil(2πr/L)) sides of length
/// 2r·tan(π/sides); every corner that is graded adds 6 panels on each side
/// (GRADING_LEVELS): every outer corner turning more than 0.17 rad, and
/// every polygon-obstacle vertex turning more than that (counted whichever
/// way it turns, which can only overestimate).
///
/// Under `panels = "feature"` it is an estimate from above instead: each
/// edge or disk, in pieces of length about L, needs 1.1 Σ L_piece / h + 1
/// panels with h = max(L/64, min(L, f · (lfs(mid) - L/2))), lfs(mid) the
/// distance from the piece's midpoint to the nearest other boundary (module
/// `algorithms/src/map/harmonic_map/feature_size.rs`): lfs is 1-Lipschitz, so
/// lfs(mid) - L/2 bounds it from below on the whole piece (on a disk of
/// radius r, h is also at most f·r and 2πr/64: at least 64 sides).
///
/// Under `disks = "series"` the disks have no panels: they are counted
/// by [`series_unknowns`] instead.
pub fn panel_count(ws: &Workspace, map: &MapParams) -> usize {
    panel_counts(ws, map).0
}

/// [`panel_count`], and the count `panels = "uniform"` would give the same
/// boundaries: equal under uniform panels, and under feature panels when
/// the feature rule adds nothing to what `boundary_panels` sets (beyond
/// [`MapParams::MAX_PANELS`] it is not evaluated).
fn panel_counts(ws: &Workspace, map: &MapParams) -> (usize, usize) {
    if map.disks == DiskRule::Series && ws.obstacles.iter().any(|o| matches!(o, Obstacle::Disk { .. })) {
        let polygons = Workspace {
            obstacles: ws.obstacles.iter().filter(|o| matches!(o, Obstacle::Polygon { .. })).cloned().collect(),
            ..ws.clone()
        };
        return panel_counts(&polygons, map);
    }
    let uniform = uniform_panel_count(ws, map.boundary_panels);
    let count = match map.panels {
        PanelRule::Uniform => uniform,
        // Beyond MAX_PANELS the worker refuses the map anyway: the uniform
        // count suffices (and the finer estimate would take long).
        PanelRule::Feature if uniform > MapParams::MAX_PANELS => uniform,
        PanelRule::Feature => feature_panel_bound(ws, map).max(uniform),
    };
    (count, uniform)
}

/// Items of the boundary for the feature-size bound: (loop, edge or None
/// for a disk, the distance from a point).
fn feature_panel_bound(ws: &Workspace, map: &MapParams) -> usize {
    const GRADED: usize = 12;
    let dist = |a: [f64; 2], b: [f64; 2]| (b[0] - a[0]).hypot(b[1] - a[1]);
    let b = &ws.boundary;
    let perimeter: f64 = (0..b.len()).map(|i| dist(b[i], b[(i + 1) % b.len()])).sum();
    let target = perimeter / map.boundary_panels.max(1) as f64;
    if !(target.is_finite() && target > 0.0) {
        return 0;
    }
    let f = map.feature_fraction;
    // Every polygon (outer first) and every disk.
    let mut polygons: Vec<(usize, &[[f64; 2]])> = vec![(0, b)];
    let mut disks: Vec<(usize, [f64; 2], f64)> = Vec::new();
    for (k, o) in ws.obstacles.iter().enumerate() {
        match o {
            Obstacle::Polygon { vertices } => polygons.push((k + 1, vertices)),
            Obstacle::Disk { center, radius } => disks.push((k + 1, *center, *radius)),
        }
    }
    let seg = |p: [f64; 2], a: [f64; 2], c: [f64; 2]| {
        let d = [c[0] - a[0], c[1] - a[1]];
        let l2 = d[0] * d[0] + d[1] * d[1];
        let t = if l2 > 0.0 { (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0) } else { 0.0 };
        dist(p, [a[0] + t * d[0], a[1] + t * d[1]])
    };
    // Every edge (loop, index, edges in loop, a, b) and disk (loop, c, r),
    // in a grid of cells of the largest distance that matters.
    let cap = target / f + target; // beyond: h = L after the L/2 margin
    let mut items: Vec<(usize, usize, usize, [f64; 2], [f64; 2], f64)> = Vec::new();
    for &(k, v) in &polygons {
        let n = v.len();
        items.extend((0..n).map(|i| (k, i, n, v[i], v[(i + 1) % n], -1.0)));
    }
    items.extend(disks.iter().map(|&(k, c, r)| (k, 0, 0, c, c, r)));
    // Cells of at least 1/1024 of the box, so that a tiny L does not make
    // the grid huge (a 3 x 3 search still covers the cap).
    let [x0, y0, x1, y1] = ws.bbox();
    let cell = cap.max((x1 - x0).max(y1 - y0) / 1024.0);
    let cell_of = |x: f64| (x / cell).floor() as i64;
    let mut grid: std::collections::HashMap<(i64, i64), Vec<usize>> = std::collections::HashMap::new();
    for (idx, &(_, _, _, a, b, r)) in items.iter().enumerate() {
        let pad = r.max(0.0);
        for cx in cell_of(a[0].min(b[0]) - pad)..=cell_of(a[0].max(b[0]) + pad) {
            for cy in cell_of(a[1].min(b[1]) - pad)..=cell_of(a[1].max(b[1]) + pad) {
                grid.entry((cx, cy)).or_default().push(idx);
            }
        }
    }
    // lfs at p on loop `own` (edge `edge` of a polygon, None on a disk),
    // capped at `cap`.
    let lfs = |p: [f64; 2], own: usize, edge: Option<usize>| -> f64 {
        let mut best = cap;
        let (px, py) = (cell_of(p[0]), cell_of(p[1]));
        for cx in px - 1..=px + 1 {
            for cy in py - 1..=py + 1 {
                for &idx in grid.get(&(cx, cy)).map_or(&[][..], |v| &v[..]) {
                    let (k, i, n, a, b, r) = items[idx];
                    let d = if r >= 0.0 {
                        if k == own {
                            continue;
                        }
                        dist(p, a) - r
                    } else {
                        if let (true, Some(e)) = (k == own, edge) {
                            let gap = (i + n - e) % n;
                            if gap == 0 || gap == 1 || gap == n - 1 {
                                continue;
                            }
                        }
                        seg(p, a, b)
                    };
                    best = best.min(d);
                }
            }
        }
        best
    };
    // Panels a piece of length `len` needs: len / h with h the lower bound
    // of the module doc (on a disk also ≤ 2πr/64, the least number of
    // sides, and ≤ f·r).
    let per_piece = |mid: [f64; 2], own: usize, edge: Option<usize>, len: f64, disk_cap: f64| -> f64 {
        let h = (f * (lfs(mid, own, edge) - 0.5 * target)).min(disk_cap).min(target).max(target / 64.0);
        len / h
    };
    // The walk's steps: at most 10% more than ∫ ds/h (its look-ahead and
    // final rescaling), plus one.
    let steps = |sum: f64| (1.1 * sum).ceil() as usize + 1;
    let mut total = 0usize;
    for &(k, v) in &polygons {
        let n = v.len();
        for i in 0..n {
            let (a, c) = (v[i], v[(i + 1) % n]);
            let len = dist(a, c);
            let chunks = (len / target).ceil().max(1.0) as usize;
            let sum: f64 = (0..chunks)
                .map(|q| {
                    let t = (q as f64 + 0.5) / chunks as f64;
                    let mid = [a[0] + t * (c[0] - a[0]), a[1] + t * (c[1] - a[1])];
                    per_piece(mid, k, Some(i), len / chunks as f64, f64::INFINITY)
                })
                .sum();
            total = total.saturating_add(steps(sum) + GRADED); // every vertex counted as graded
        }
    }
    for &(k, c, r) in &disks {
        let circumference = 2.0 * std::f64::consts::PI * r;
        let chunks = (circumference / target).ceil().max(8.0) as usize;
        let cap = (f * r).max(target / 64.0).min(circumference / 64.0);
        let sum: f64 = (0..chunks)
            .map(|q| {
                let phi = 2.0 * std::f64::consts::PI * (q as f64 + 0.5) / chunks as f64;
                let mid = [c[0] + r * phi.cos(), c[1] + r * phi.sin()];
                per_piece(mid, k, None, circumference / chunks as f64, cap)
            })
            .sum();
        total = total.saturating_add(steps(sum).max(64)); // MIN_DISK_SIDES
    }
    total
}

/// [`panel_count`] under `panels = "uniform"` (exact, up to concave
/// vertices counted as graded).
fn uniform_panel_count(ws: &Workspace, boundary_panels: usize) -> usize {
    const GRADED: usize = 12;
    const CORNER_ANGLE: f64 = 0.17;
    let dist = |a: [f64; 2], b: [f64; 2]| (b[0] - a[0]).hypot(b[1] - a[1]);
    let ring = |v: &[[f64; 2]], edge_pieces: &dyn Fn(f64) -> usize| -> usize {
        let n = v.len();
        (0..n)
            .map(|i| {
                let (a, b, c) = (v[(i + n - 1) % n], v[i], v[(i + 1) % n]);
                let (u, w) = ([b[0] - a[0], b[1] - a[1]], [c[0] - b[0], c[1] - b[1]]);
                let turn = (u[0] * w[1] - u[1] * w[0]).atan2(u[0] * w[0] + u[1] * w[1]);
                edge_pieces(dist(b, c)) + if turn.abs() > CORNER_ANGLE { GRADED } else { 0 }
            })
            .sum()
    };
    let b = &ws.boundary;
    let perimeter: f64 = (0..b.len()).map(|i| dist(b[i], b[(i + 1) % b.len()])).sum();
    let target = perimeter / boundary_panels.max(1) as f64;
    if !(target.is_finite() && target > 0.0) {
        return 0;
    }
    let pieces = |len: f64, ceil: bool| -> usize {
        let r = len / target;
        (if ceil { r.ceil() } else { r.round() }).max(1.0) as usize
    };
    let mut total = ring(b, &|len| pieces(len, false));
    for o in &ws.obstacles {
        total = total.saturating_add(match o {
            Obstacle::Polygon { vertices } => ring(vertices, &|len| pieces(len, true)),
            Obstacle::Disk { radius, .. } => {
                let sides = ((2.0 * std::f64::consts::PI * radius / target).ceil() as usize).max(8);
                let side = 2.0 * radius * (std::f64::consts::PI / sides as f64).tan();
                sides.saturating_mul(pieces(side, true))
            }
        });
    }
    total
}

/// Bytes per unknown of the iterative solve (`harmonic_map.rs`,
/// `solve_iterative`) at its high point, besides the retained map: the
/// near field (about 30 entries of 12 bytes, built as 16-byte pairs and
/// copied: 1.4 kB), the far lists (about 55 of 5 bytes, built as 8: 0.7
/// kB), two Krylov bases of 100 vectors (1.6 kB), the block-Jacobi LU
/// factors (128 values: 1 kB), the moments of two products (0.2 kB) and
/// vectors: measured 4.4 kB per unknown at 17,700, rounded up.
pub(crate) const ITERATIVE_BYTES_PER_UNKNOWN: f64 = 6000.0;

/// Building the map (`harmonic_map.rs`, `solve_system`). Dense LU (the
/// solver `auto` picks up to [`MapParams::DENSE_LIMIT`] unknowns): the
/// (P+M)² collocation matrix A and the copy that faer's LU factors in
/// place (`lu.rs`), 2·(P+M)²·8 bytes; GMRES: (P+M) ·
/// [`ITERATIVE_BYTES_PER_UNKNOWN`]; plus the map's retained part.
pub fn map_build(job: &JobSizes) -> Phase {
    let series = series_unknowns(job.workspace, &job.map);
    if series.0 > 0 {
        return series_build(job, series);
    }
    let (count, uniform) = panel_counts(job.workspace, &job.map);
    let p = count as f64;
    let s = p + job.workspace.obstacles.len() as f64;
    let dense = match job.map.solver {
        MapSolver::Dense => true,
        MapSolver::Iterative => false,
        MapSolver::Auto => s <= MapParams::DENSE_LIMIT as f64,
    };
    if dense {
        Phase {
            what: format!("the harmonic map's panel system ({s} x {s}, and its LU copy)"),
            field: panels_field(count, uniform),
            bytes: 2.0 * s * s * F64 + map_retained(job),
            // LU is (2/3) s³ flops: 71–81 ms at s = 1204.
            seconds: 4.5e-11 * s * s * s,
        }
    } else {
        Phase {
            what: format!("the harmonic map's panel system ({s} unknowns, GMRES)"),
            field: panels_field(count, uniform),
            bytes: s * ITERATIVE_BYTES_PER_UNKNOWN + map_retained(job),
            // About 50 products of 10 µs per unknown (measured at 5,000).
            seconds: 5e-4 * s,
        }
    }
}

/// The setting that sets the panel count, from the count and the one
/// `panels = "uniform"` gives the same boundaries ([`panel_counts`]): the
/// walls' feature size when the feature rule more than doubles the count
/// (a grid map's corners every few cells: 4x on a comb of 40 teeth), so
/// the message names `[map].panels`; else `boundary_panels`, whose L caps
/// every panel. With nothing close, as on the thesis square, the feature
/// estimate is 1.1x the uniform count (its slack, at any boundary_panels),
/// and beyond MAX_PANELS it is the uniform count itself.
fn panels_field(count: usize, uniform: usize) -> &'static str {
    if count as f64 > FEATURE_SETS_THE_COUNT * uniform as f64 {
        "[map].panels = \"feature\", whose panels follow every corner; \"uniform\" with boundary_panels sets their count"
    } else {
        "[map].boundary_panels"
    }
}

/// How many times the uniform count the feature estimate must be before a
/// message blames the feature rule rather than `boundary_panels`.
const FEATURE_SETS_THE_COUNT: f64 = 2.0;

/// Under `disks = "series"`, the disks' unknowns Σ (2p_k + 1) and their
/// count, p_k by `crate::map_settings::disk_series_order`; (0, 0) otherwise.
pub fn series_unknowns(ws: &Workspace, map: &MapParams) -> (usize, usize) {
    if map.disks != DiskRule::Series {
        return (0, 0);
    }
    (0..ws.obstacles.len())
        .filter_map(|k| crate::map_settings::disk_series_order(ws, k))
        .fold((0, 0), |(u, d), p| (u + 2 * p + 1, d + 1))
}

/// Building a map with series disks (`harmonic_map.rs`, `solve_hybrid`):
/// the panel part as [`map_build`] has it (dense when small); the fast
/// multipole lists, multipoles and locals (`harmonic_map/disk_fmm.rs`:
/// about 50 far pairs and 4 near ones a disk, two nodes a disk of 81
/// complex terms each; 4 kB a disk, rounded up); and per unknown two
/// Krylov bases of 100 vectors, the right-hand sides and solutions (about
/// 2 kB); plus the retained map. Measured peaks (the whole process,
/// `map_scaling`): 30 MB on OMPL's circles (10,226 unknowns), 90 MB at
/// 1,600 disks (95,309), 109 MB at 2,000 (119,214); this estimate with
/// [`PROCESS_BASE`]: 44, 232 and 286 MB.
fn series_build(job: &JobSizes, (unknowns, disks): (usize, usize)) -> Phase {
    let (count, uniform) = panel_counts(job.workspace, &job.map);
    let p = count as f64;
    let pp = p + (job.workspace.obstacles.len() - disks) as f64;
    let dense = match job.map.solver {
        MapSolver::Dense => true,
        MapSolver::Iterative => false,
        MapSolver::Auto => pp <= MapParams::DENSE_LIMIT as f64,
    };
    let panel_part = if dense { 2.0 * pp * pp * F64 } else { pp * ITERATIVE_BYTES_PER_UNKNOWN };
    let u = unknowns as f64;
    let series_bytes = 4096.0 * disks as f64 + 2048.0 * u;
    Phase {
        what: format!("the harmonic map's system ({pp} panel and {u} disk-series unknowns, GMRES)"),
        // What makes it large: the panels (their count is boundary_panels'
        // doing) or the disks' series.
        field: if panel_part + 2048.0 * pp >= series_bytes { panels_field(count, uniform) } else { "[map].disks" },
        bytes: panel_part + series_bytes + 2048.0 * pp + map_retained(job),
        // The fast multipole product is linear in the unknowns: 0.73 s on
        // OMPL's circles (10,226 unknowns, 40 iterations a component), 0.8 s
        // at 400 disks (25,000, 24 iterations), 3.2 s at 1,600 (95,000).
        seconds: 7e-5 * (p + u) + if dense { 4.5e-11 * pp * pp * pp } else { 5e-4 * pp },
    }
}

/// The built map that every later HAPF phase keeps: P · [`MAP_BYTES_PER_PANEL`],
/// and 40 bytes a series term.
pub fn map_retained(job: &JobSizes) -> f64 {
    let (series, disks) = series_unknowns(job.workspace, &job.map);
    panel_count(job.workspace, &job.map) as f64 * MAP_BYTES_PER_PANEL + 20.0 * (series - disks) as f64
}

/// Offline training (`algorithms/src/thesis/training.rs`) with N samples and
/// L = G² Gaussians: ∂φ/∂x, ∂φ/∂y and Φ - φ(p0) (three N x L matrices,
/// `precompute`), the regression matrix X (one more, which nalgebra's QR
/// factors in place), R (L x L), and the SVD of R with U, Vᵀ and its work
/// copy (four more L x L): 8·(4NL + 5L²), plus the per-sample frames and
/// gains, plus the map.
pub fn training(job: &JobSizes, h: &HapfParams) -> Phase {
    let (n, l) = (h.samples as f64, (h.grid as f64).powi(2));
    Phase {
        what: format!("offline training's least squares ({n} samples x {l} basis functions)"),
        field: "[hapf].samples",
        bytes: F64 * (4.0 * n * l + 5.0 * l * l) + n * sample_bytes(job.workspace.obstacles.len()) + map_retained(job),
        // A QR of the N x L regression per iteration: 0.86 s for 15
        // iterations at N = 2000, L = 225.
        seconds: 5.7e-10 * h.max_iterations as f64 * n * l * l,
    }
}

/// Rollouts of a policy from every start (`rollout.rs`): each start's
/// buffers, all starts at once (rayon may run them together), plus the
/// trained weights (L) and the map. `extra` is the ODE state beyond the
/// five path states (the online law's ŵ: L more), held in about 16 vectors
/// by Dormand–Prince (7 stages, y, the error and the dense output).
pub fn rollouts(job: &JobSizes, grid: usize, extra: f64, field: &'static str) -> Phase {
    let starts = job.starts as f64;
    let l = (grid as f64).powi(2);
    Phase {
        what: format!("rollouts from {starts} starts"),
        field,
        bytes: starts * (ROLLOUT_BYTES + 16.0 * (5.0 + extra) * F64) + l * F64 + map_retained(job),
        // 1.3–6 ms a rollout; the online law's extra states cost about
        // 0.1 ms each (10–30 ms at L = 225).
        seconds: starts * (4e-3 + 1e-4 * extra),
    }
}

/// RRT* (`algorithms/src/baselines/rrt_star.rs`) from every start at once: up
/// to iterations + 1 nodes a tree, [`RRT_BYTES_PER_NODE`] each, times the
/// growth slack of a vector past its initial capacity of 4,000,000 nodes
/// (at most 2, about 1.5 on average). The wall-time budget may end a run
/// earlier, but the iteration budget is the only bound known in advance.
pub fn rrt_tree(job: &JobSizes, iterations: usize) -> Phase {
    let nodes = iterations as f64 + 1.0;
    let slack = if nodes > 4e6 { 1.5 } else { 1.0 };
    Phase {
        what: format!("RRT* trees of {nodes} nodes from {} starts", job.starts),
        field: "[rrt_star].iterations",
        bytes: job.starts as f64 * nodes * RRT_BYTES_PER_NODE * slack,
        // k ∝ ln n neighbours a sample: 0.23 s for 20,000 iterations.
        seconds: job.starts as f64 * nodes * nodes.ln() * 1.2e-6,
    }
}

/// Fast marching (`algorithms/src/baselines/eikonal.rs`, `solve`) at spacing h
/// on the bounding box: (⌈w/h⌉+1)(⌈H/h⌉+1) nodes of [`FMM_BYTES_PER_NODE`];
/// with extrapolation the 2h grid is solved at the same time (a quarter as
/// many nodes more).
/// The exact shortest paths' visibility graph (`baselines::visibility`):
/// nodes are the polygon vertices and the disks' tangent points (about 4
/// per other disk and vertex, and a few per disk); edges are at most a few
/// per node pair that sees each other, ~40 bytes each with the grid of
/// obstacles. Build time is O(V²) visibility tests. Measured: 70 disks,
/// 12,354 nodes and 37,062 edges in 11-23 ms; 1,000 unit squares, 4,000
/// nodes and 156,860 edges in 1.9-2.2 s.
pub fn visibility_graph(job: &JobSizes) -> Phase {
    let (mut disks, mut vertices) = (0.0, job.workspace.boundary.len() as f64);
    for o in &job.workspace.obstacles {
        match o {
            crate::workspace::Obstacle::Disk { .. } => disks += 1.0,
            crate::workspace::Obstacle::Polygon { vertices: v } => vertices += v.len() as f64,
        }
    }
    let nodes = vertices + 4.0 * disks * (disks + vertices) + 2.0 * job.starts as f64;
    Phase {
        what: format!("the visibility graph (about {nodes} nodes)"),
        field: "workspace obstacles",
        // Edges: a node sees at most all others; 40 bytes each, with
        // ~3 edges a node for disks measured, capped at every pair.
        bytes: 40.0 * (40.0 * nodes).min(nodes * nodes) + 64.0 * nodes,
        seconds: 1.3e-7 * vertices.max(1.0).powi(2) + 2e-7 * nodes + 0.01 * job.starts as f64,
    }
}

pub fn fast_marching(job: &JobSizes, resolution: f64, extrapolate: bool) -> Phase {
    let [x0, y0, x1, y1] = job.workspace.bbox();
    let nodes = |h: f64| (((x1 - x0) / h).ceil() + 1.0) * (((y1 - y0) / h).ceil() + 1.0);
    let n = nodes(resolution) + if extrapolate { nodes(2.0 * resolution) } else { 0.0 };
    Phase {
        what: format!("the fast-marching grid ({n} nodes)"),
        field: "[optimal].resolution",
        bytes: n * FMM_BYTES_PER_NODE,
        // A heap of n nodes: 0.38 s for 1001² nodes; then about 10 ms a
        // start for the descent and its polish.
        seconds: 2.8e-8 * n * n.max(2.0).ln() + 0.01 * job.starts as f64,
    }
}

