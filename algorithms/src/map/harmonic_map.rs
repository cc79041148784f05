//! The harmonic map q: W -> punctured unit disk, by the panel
//! (single-layer boundary-element) method of Vlantis et al., ICRA 2018,
//! "Robot navigation in complex workspaces using harmonic maps"
//! (DESIGN.md section 2).
//!
//! Every boundary is cut into straight panels with constant densities σ_j,
//! and each component of q is `q_i(p) = Σ_j σ_ij w_j(p)` with
//! `w_j(p) = ∫_panel log|p - s|² ds` in closed form. Collocated at the panel
//! midpoints c_l, with θ_l = 2π s_l / S along the counter-clockwise outer
//! boundary:
//!
//! - outer panel l: `Σ_j σ_j w_j(c_l) = cos θ_l` (sin θ_l for q_y);
//! - panel l of obstacle k: `Σ_j σ_j w_j(c_l) - Q_k = 0`, the puncture Q_k
//!   being an unknown;
//! - obstacle k, zero flux: `Σ_{j on k} L_j σ_j = 0` (length-weighted, the
//!   exact condition; hntf2d's unweighted sum is wrong for unequal panels).
//!
//! That is one (N+M)x(N+M) system with two right-hand sides. The unknowns
//! are the panel charges μ_j = L_j σ_j (a column scaling that keeps the
//! entries O(1)).
//!
//! **Solvers** (`[map] solver`, DESIGN.md section 16, "The map at scale"):
//! - `dense`: one LU factorisation (N³ time, 2 (N+M)² doubles), with Hager's
//!   condition estimate;
//! - `iterative`: restarted GMRES(100) to ‖r‖₂ ≤ 1e-12 ‖b‖₂ (module
//!   `gmres`), the product by a treecode whose near field is precomputed
//!   (module `collocation`, O(N log N) a product, within 1e-13 ‖μ‖₁ of the
//!   dense one), preconditioned by block-Jacobi LU of 128-panel blocks with
//!   each obstacle's puncture and zero-flux row (module `precondition`); no
//!   condition estimate (NaN);
//! - `auto` (default): dense up to [`DENSE_LIMIT`] = 3000 unknowns, where
//!   both take about 3 s on the 140-disk field (dense 144 MB, GMRES 14 MB),
//!   iterative beyond.
//!
//! Both accept a solution only below the relative residual
//! ‖A x - b‖∞ / (max|A_lj| ‖x‖∞ + ‖b‖∞) ≤ 1e-9 (GMRES's with the same
//! product). On the thesis square (1201 panels) GMRES takes 35 iterations
//! and gives the dense map to 1.2e-12 in q and 2.3e-11 in J_q; iterations
//! grow with the panel count (31 at 1,460 unknowns, 59 at 9,700, 149 at
//! 28,000 on the 140-disk field): block-Jacobi does not couple the
//! obstacles.
//!
//! Decisions recorded here (DESIGN.md leaves them open):
//! - **Panels** (`[map] panels`). Under `"feature"` (the default) a panel
//!   is at most max(L/64, min(L, fraction · lfs)), lfs the distance to the
//!   nearest other boundary (module `feature_size`, DESIGN.md section 16),
//!   on a disk also at most fraction · r, and a disk is a circumscribed
//!   polygon of at least 64 sides whose edges touch it at the walk's
//!   angles. Default fraction 0.5, measured on two seeded 140-disk fields
//!   (20 m, gaps ≥ 0.093 m, L = 0.1 m): valid at 3 mm from the disks at 0.1:
//!   88–89%, 0.25: 90–92%, 0.5: 92–94%, 1.0: 92–94%, against 71% with
//!   uniform panels; at equal L, what limits validity there is the disk
//!   panel length (100% with 25 mm panels), not the gaps. Under
//!   `"uniform"`, today's rule below.
//! - **Panel count.** `MapParams::boundary_panels` is the number of panels
//!   on the outer boundary, so the target panel length is L = S / n for the
//!   outer perimeter S. Each outer edge gets `max(1, round(len/L))` equal
//!   panels; each obstacle edge `max(1, ceil(len/L))`, so no obstacle panel
//!   is longer than L; a disk of radius r becomes the polygon circumscribing
//!   it with `max(8, ceil(2πr/L))` sides (its error r(1/cos(π/n) - 1) is
//!   about 3e-4 m for r = 1 m at the default). The default
//!   [`DEFAULT_BOUNDARY_PANELS`] = 800 gives L = 0.05 m on the thesis
//!   square, so the 0.1 m sample margin is two panel lengths and the
//!   robot's clearances (≥ 0.4 m) are eight or more.
//! - **Corner grading.** At every corner of the outer boundary, and at every
//!   convex vertex of a polygon obstacle (a re-entrant corner of W), the
//!   panel next to the vertex is split geometrically into 1/2, 1/4, ...,
//!   1/64 of its length (6 more panels per side of the corner). The density
//!   is singular there; with uniform panels q was 1.5e-2 off the boundary
//!   values within 1 mm of the U-room's corners, graded it is below 4e-3.
//!   So the outer boundary has `boundary_panels` + 12 per corner panels.
//! - **Scale.** The geometry is translated to its bounding-box centre and
//!   scaled so that the box's half-diagonal is [`NORMALISED_HALF_DIAGONAL`]
//!   (0.5). W then lies in a disk of radius 0.5, so its logarithmic capacity
//!   is below 0.5, far from the degenerate value 1. World J_q is the
//!   normalised J_q times the scale factor.
//! - **Evaluation.** [`HarmonicMap::eval`] uses a treecode (module
//!   `treecode`) that agrees with the direct panel sum
//!   ([`HarmonicMap::eval_direct`], the reference) to a bounded error of
//!   about 1e-12; a test holds it to 1e-9.

// `!(x < 1.0)` is meant: it is true for NaN too, which must be refused.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Panel data is a struct of arrays, indexed together by panel number.
#![allow(clippy::needless_range_loop)]

mod collocation;
mod disk_fmm;
mod disk_series;
mod disk_tree;
mod feature_size;
mod gmres;
mod inverse;
mod lu;
mod panels;
mod precondition;
mod treecode;

use hapf_proto::job::{DiskRule, MapParams, MapSolver, PanelRule};
use hapf_proto::workspace::{Obstacle, Workspace};
use nalgebra::DMatrix;
/// The point and matrix types of this module's interface, re-exported so
/// that callers need no nalgebra dependency of their own.
pub use nalgebra::{Matrix2, Vector2};
use panels::{Loop, Panels};
use rayon::prelude::*;
use std::sync::{Arc, Mutex, OnceLock};
use treecode::{Accum, Tree};

/// Panels on the outer boundary unless a sweep says otherwise: the one
/// default, [`hapf_proto::job::MapParams::DEFAULT`].
pub const DEFAULT_BOUNDARY_PANELS: usize = hapf_proto::job::MapParams::DEFAULT.boundary_panels;

/// Half-diagonal of the bounding box in the normalised frame.
pub const NORMALISED_HALF_DIAGONAL: f64 = 0.5;

/// Largest accepted relative residual of the solved system,
/// ‖A x - b‖∞ / (max|A_lj| ‖x‖∞ + ‖b‖∞), either solver.
const MAX_RELATIVE_RESIDUAL: f64 = 1e-9;

/// Most panels a map may have ([`MapParams::MAX_PANELS`]).
pub const MAX_PANELS: usize = MapParams::MAX_PANELS;

/// `solver = "auto"` solves by dense LU up to this many unknowns N + M,
/// by GMRES beyond (the resource estimate follows the same rule).
pub const DENSE_LIMIT: usize = MapParams::DENSE_LIMIT;

/// GMRES stops at ‖b - A x‖₂ ≤ this · ‖b‖₂.
const GMRES_TOLERANCE: f64 = 1e-12;
/// Krylov vectors kept before a restart.
const GMRES_RESTART: usize = 100;
/// Products with A before giving up.
const GMRES_MAX_ITERATIONS: usize = 2000;

/// Why a map could not be built.
#[derive(Debug, Clone, PartialEq)]
pub struct MapError(pub String);

impl std::fmt::Display for MapError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "harmonic map: {}", self.0)
    }
}
impl std::error::Error for MapError {}

/// The similarity from the workspace frame to the normalised frame:
/// `p_n = (p - centre) · scale`.
#[derive(Debug, Clone, Copy)]
struct Frame {
    centre: [f64; 2],
    scale: f64,
}

impl Frame {
    fn of(ws: &Workspace) -> Frame {
        let [x0, y0, x1, y1] = ws.bbox();
        let half_diag = 0.5 * (x1 - x0).hypot(y1 - y0);
        Frame { centre: [0.5 * (x0 + x1), 0.5 * (y0 + y1)], scale: NORMALISED_HALF_DIAGONAL / half_diag }
    }

    fn to_normalised(self, p: [f64; 2]) -> [f64; 2] {
        [(p[0] - self.centre[0]) * self.scale, (p[1] - self.centre[1]) * self.scale]
    }
}

/// A built harmonic map of one workspace.
#[derive(Debug, Clone)]
pub struct HarmonicMap {
    ws: Workspace,
    frame: Frame,
    panels: Panels,
    /// Densities σ_ij for q_x (i = 0) and q_y (i = 1), normalised frame.
    sigma: [Vec<f64>; 2],
    punctures: Vec<Vector2<f64>>,
    /// Disks as exact circles with Fourier series (`[map] disks = "series"`).
    series: disk_series::Series,
    tree: Tree,
    condition: f64,
    iterations: Option<[usize; 2]>,
    /// The coarse (p, q(p)) table for the inverse, made on first use.
    lookup: OnceLock<Vec<(Vector2<f64>, Vector2<f64>)>>,
}

/// The last map this process built, with what it was built from: the jobs
/// of a sweep share one workspace, so a worker (or `plan`) builds the map
/// once rather than once a job (71–81 ms each on the thesis square).
static SHARED: Mutex<Option<(Workspace, MapParams, Arc<HarmonicMap>)>> = Mutex::new(None);

impl HarmonicMap {
    /// The map of `ws` at `params`: the one built last if it matches, else
    /// built now and kept in its place (a failed build keeps nothing). The
    /// map is a pure function of its inputs, so sharing changes no result.
    ///
    /// The lock is not held while building: the build runs rayon tasks, and
    /// a thread waiting in one may be handed another job (in `plan`) that
    /// asks for a map here; holding the lock would deadlock it. Two jobs
    /// that miss at once both build, and the second's map is kept.
    pub fn shared(ws: &Workspace, params: &MapParams) -> Result<Arc<HarmonicMap>, MapError> {
        let lock = || SHARED.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some((w, p, map)) = lock().as_ref() {
            if w == ws && p == params {
                return Ok(Arc::clone(map));
            }
        }
        let map = Arc::new(HarmonicMap::build(ws, params)?);
        *lock() = Some((ws.clone(), *params, Arc::clone(&map)));
        Ok(map)
    }

    /// Drops the kept map (a job that needs none should not carry it under
    /// the worker's address-space cap).
    pub fn release_shared() {
        *SHARED.lock().unwrap_or_else(|poisoned| poisoned.into_inner()) = None;
    }

    /// About how much memory the kept map holds [bytes], 0 when none is
    /// kept: [`HarmonicMap::approx_bytes`] of it.
    pub fn kept_bytes() -> u64 {
        SHARED.lock().unwrap_or_else(|poisoned| poisoned.into_inner()).as_ref().map_or(0, |(_, _, m)| m.approx_bytes())
    }

    /// An upper estimate of the memory this map holds [bytes]: a built map
    /// keeps its panels (6 arrays of f64), the two densities and the
    /// treecode (at most 2N/8 nodes of 4·32 complex coefficients and about
    /// 100 bytes each: about 525 bytes a panel), so 1,200 bytes a panel,
    /// plus the inverse's lookup table once made. The dense system is not
    /// kept.
    pub fn approx_bytes(&self) -> u64 {
        const BYTES_PER_PANEL: u64 = 1_200;
        let lookup = self.lookup.get().map_or(0, |l| l.len() * std::mem::size_of::<(Vector2<f64>, Vector2<f64>)>());
        // A series term: two complex coefficients and a tail bound.
        const BYTES_PER_TERM: u64 = 40;
        self.panel_count() as u64 * BYTES_PER_PANEL
            + self.series.coefficient_count() as u64 * BYTES_PER_TERM
            + lookup as u64
    }

    /// Builds the map: panels, the (N+M)x(N+M) system, one factorisation,
    /// then the treecode over the solved densities.
    pub fn build(ws: &Workspace, params: &MapParams) -> Result<HarmonicMap, MapError> {
        if params.boundary_panels < 3 {
            return Err(MapError(format!("boundary_panels must be at least 3, got {}", params.boundary_panels)));
        }
        if !(params.feature_fraction > 0.0 && params.feature_fraction <= 1.0) {
            return Err(MapError(format!("feature_fraction must be in (0, 1], got {}", params.feature_fraction)));
        }
        let frame = Frame::of(ws);
        if !(frame.scale.is_finite() && frame.scale > 0.0) {
            return Err(MapError("the outer boundary has no extent".into()));
        }
        let (panels, loop_obstacles, disks) = cut_workspace(ws, &frame, params);
        if panels.count() > MAX_PANELS {
            return Err(MapError(format!(
                "{} panels exceed the limit of {MAX_PANELS}; lower boundary_panels or raise feature_fraction",
                panels.count()
            )));
        }
        let solved = if disks.is_empty() {
            solve_system(&panels, params.solver)?
        } else {
            solve_hybrid(&panels, disks, params.solver)?
        };
        let sigma = solved.sigma;
        let tree = Tree::build(&panels, &sigma);
        // Punctures in obstacle order: the panel loops' (loop k + 1 is
        // obstacle loop_obstacles[k]), then the disks' own.
        let mut punctures = vec![Vector2::zeros(); ws.obstacles.len()];
        for (k, &o) in loop_obstacles.iter().enumerate() {
            punctures[o] = solved.punctures[k];
        }
        for (d, q) in solved.series.disks.iter().zip(&solved.series.punctures) {
            punctures[d.obstacle] = Vector2::new(q[0], q[1]);
        }
        if let Some(k) = punctures.iter().position(|q| !(q.norm() < 1.0)) {
            return Err(MapError(format!(
                "puncture of obstacle[{k}] is at |Q| = {:.4} ≥ 1; the discretisation is too coarse",
                punctures[k].norm()
            )));
        }
        let map = HarmonicMap {
            ws: ws.clone(),
            frame,
            panels,
            sigma,
            punctures,
            series: solved.series,
            tree,
            condition: solved.condition,
            iterations: solved.iterations,
            lookup: OnceLock::new(),
        };
        map.check_circles()?;
        Ok(map)
    }

    /// Under `disks = "series"`, refuses the map when q is off Q_k by more
    /// than disk_series::MAX_CIRCLE_ERROR half-way between the collocation
    /// points of disk k: the series' order was too low for its gap.
    fn check_circles(&self) -> Result<(), MapError> {
        for d in &self.series.disks {
            let worst = self.circle_error_of(d);
            if !(worst <= disk_series::MAX_CIRCLE_ERROR) {
                return Err(MapError(format!(
                    "obstacle[{}] (a disk): its series of order {} leaves q {worst:.1e} off its puncture on the circle; \
                     the disk is too close to a neighbour for {} terms",
                    d.obstacle, d.order, disk_series::MAX_ORDER
                )));
            }
        }
        Ok(())
    }

    /// The largest |q - Q_k| on disk k's circle half-way between its
    /// collocation points.
    fn circle_error_of(&self, d: &disk_series::Disk) -> f64 {
        let q_k = self.punctures[d.obstacle];
        (0..d.points())
            .into_par_iter()
            .map(|i| {
                let z = d.point_at(i as f64 + 0.5);
                let (acc, _) = self.sum_at(z);
                (acc.q[0] - q_k.x).hypot(acc.q[1] - q_k.y)
            })
            .reduce(|| 0.0, f64::max)
    }

    /// The largest |q - Q_k| on the disks' circles half-way between the
    /// collocation points (0 without series disks).
    pub fn circle_error(&self) -> f64 {
        self.series.disks.iter().map(|d| self.circle_error_of(d)).fold(0.0, f64::max)
    }

    /// q and ∇q at z (normalised frame): the panels' treecode and the
    /// disks' series, with the disk z lies in if any (the sum is then
    /// meaningless there: q is that disk's puncture).
    fn sum_at(&self, z: nalgebra::Complex<f64>) -> (Accum, Option<usize>) {
        let mut acc = self.tree.eval(&self.panels, &self.sigma, z.re, z.im);
        let inside = self.series.add_to(&mut acc, z, false);
        (acc, inside)
    }

    /// The map's validity (|q| < 1 and det J_q > 0) at `per_disk` points a
    /// distance d from every disk of the workspace, those in W: the points
    /// where it fails, and how many were tried.
    pub fn invalid_near_disks(&self, d: f64, per_disk: usize) -> (Vec<Vector2<f64>>, usize) {
        let (mut invalid, mut total) = (Vec::new(), 0);
        for o in &self.ws.obstacles {
            let Obstacle::Disk { center, radius } = o else { continue };
            for k in 0..per_disk {
                let phi = 2.0 * std::f64::consts::PI * (k as f64 + 0.5) / per_disk as f64;
                let p = Vector2::new(center[0] + (radius + d) * phi.cos(), center[1] + (radius + d) * phi.sin());
                if self.ws.clearance([p.x, p.y]) <= 0.0 {
                    continue;
                }
                total += 1;
                let (q, j) = self.eval(p);
                if !(q.norm() < 1.0 && j.determinant() > 0.0) {
                    invalid.push(p);
                }
            }
        }
        (invalid, total)
    }

    /// Orders of the disks' series, in disk order (empty under panels).
    pub fn series_orders(&self) -> Vec<usize> {
        self.series.disks.iter().map(|d| d.order).collect()
    }

    /// q(p) and J_q(p) = ∂q/∂p at a point p of the workspace frame, by the
    /// treecode (within about 1e-12 of [`Self::eval_direct`]).
    pub fn eval(&self, p: Vector2<f64>) -> (Vector2<f64>, Matrix2<f64>) {
        let [x, y] = self.frame.to_normalised([p.x, p.y]);
        match self.sum_at(nalgebra::Complex::new(x, y)) {
            (_, Some(k)) => (self.punctures[self.series.disks[k].obstacle], Matrix2::zeros()),
            (acc, None) => self.to_world(acc),
        }
    }

    /// q(p) and J_q(p) by the direct sum over every panel: the reference
    /// that any speed-up must match.
    pub fn eval_direct(&self, p: Vector2<f64>) -> (Vector2<f64>, Matrix2<f64>) {
        let [x, y] = self.frame.to_normalised([p.x, p.y]);
        let mut acc = Accum::default();
        acc.add_direct(&self.panels, &self.sigma, 0, self.panels.count(), x, y);
        match self.series.add_to(&mut acc, nalgebra::Complex::new(x, y), true) {
            Some(k) => (self.punctures[self.series.disks[k].obstacle], Matrix2::zeros()),
            None => self.to_world(acc),
        }
    }

    /// World J_q = normalised J_q · scale, since p_n = (p - centre) · scale.
    fn to_world(&self, acc: Accum) -> (Vector2<f64>, Matrix2<f64>) {
        let s = self.frame.scale;
        let j = Matrix2::new(acc.j[0][0], acc.j[0][1], acc.j[1][0], acc.j[1][1]) * s;
        (Vector2::new(acc.q[0], acc.q[1]), j)
    }

    /// q(p) alone.
    pub fn q(&self, p: Vector2<f64>) -> Vector2<f64> {
        self.eval(p).0
    }

    /// The computed punctures Q_k, one per obstacle, in obstacle order.
    pub fn punctures(&self) -> &[Vector2<f64>] {
        &self.punctures
    }

    /// The shortest panel length, in workspace units.
    pub fn shortest_panel_length(&self) -> f64 {
        self.panels.len.iter().fold(f64::INFINITY, |m, &l| m.min(l)) / self.frame.scale
    }

    /// The longest panel length, in workspace units.
    pub fn panel_length(&self) -> f64 {
        self.panels.len.iter().fold(0.0f64, |m, &l| m.max(l)) / self.frame.scale
    }

    /// Number of panels, all boundaries together (N).
    pub fn panel_count(&self) -> usize {
        self.panels.count()
    }

    /// Number of panels on the outer boundary.
    pub fn outer_panel_count(&self) -> usize {
        self.panels.loops.first().map_or(0, |r| r.len())
    }

    /// Nodes of the evaluation treecode.
    pub fn tree_node_count(&self) -> usize {
        self.tree.node_count()
    }

    /// Hager's estimate of the 1-norm condition number of the (N+M)x(N+M)
    /// system (columns scaled to charges μ_j = L_j σ_j). It needs the LU
    /// factors, so it is NaN when the system was solved iteratively.
    pub fn condition_estimate(&self) -> f64 {
        self.condition
    }

    /// GMRES iterations for q_x and q_y, or None when solved by dense LU.
    pub fn solver_iterations(&self) -> Option<[usize; 2]> {
        self.iterations
    }

    /// The workspace the map was built for.
    pub fn workspace(&self) -> &Workspace {
        &self.ws
    }

    /// Clearance of p in panel lengths: the map is trustworthy beyond about
    /// 3 (DESIGN.md section 2, "Validity").
    pub fn clearance_in_panels(&self, p: Vector2<f64>) -> f64 {
        self.ws.clearance([p.x, p.y]) / self.panel_length()
    }

    /// q⁻¹(target) by damped Newton, or None when it does not converge to a
    /// point of W.
    pub fn inverse(&self, target: Vector2<f64>) -> Option<Vector2<f64>> {
        inverse::inverse(self, target)
    }
}

/// The workspace's boundaries in the normalised frame, cut into panels by
/// `params.panels`: uniform ones of length L = S / boundary_panels, or
/// ones sized by the local feature size (module `feature_size`), at most L.
///
/// Under `disks = "series"` the disks are not cut: they come back as
/// [`disk_series::Disk`]s with their orders, and the second value lists
/// the obstacle of each panel loop after the outer one.
fn cut_workspace(ws: &Workspace, frame: &Frame, params: &MapParams) -> (Panels, Vec<usize>, Vec<disk_series::Disk>) {
    let outer: Vec<[f64; 2]> = ws.boundary.iter().map(|&p| frame.to_normalised(p)).collect();
    let perimeter: f64 = hapf_proto::geometry::edges(&outer).map(|(a, b)| hapf_proto::geometry::dist(a, b)).sum();
    let target = perimeter / params.boundary_panels as f64;
    let obstacles: Vec<Shape> = ws
        .obstacles
        .iter()
        .map(|o| match o {
            Obstacle::Polygon { vertices } => Shape::Polygon(vertices.iter().map(|&p| frame.to_normalised(p)).collect()),
            Obstacle::Disk { center, radius } => Shape::Disk(frame.to_normalised(*center), radius * frame.scale),
        })
        .collect();
    let feature = (params.panels == PanelRule::Feature).then(|| {
        let mut shapes = vec![feature_size::Shape::Polygon(&outer)];
        shapes.extend(obstacles.iter().map(|s| match s {
            Shape::Polygon(v) => feature_size::Shape::Polygon(v),
            Shape::Disk(c, r) => feature_size::Shape::Disk(*c, *r),
        }));
        feature_size::FeatureSize::new(&shapes, target, params.feature_fraction)
    });
    let breaks_of = |v: &[[f64; 2]], loop_id: usize| {
        feature.as_ref().map(|fs| {
            (0..v.len()).map(|i| fs.edge_breaks(v[i], v[(i + 1) % v.len()], loop_id, i)).collect::<Vec<_>>()
        })
    };
    // The single layer on the outer boundary is harmonic on both sides of
    // it, so every corner is singular from one side: grade them all.
    let graded = sharp_corners(&outer, |turn| turn.abs() > CORNER_ANGLE);
    let breaks = breaks_of(&outer, 0);
    let disks = match params.disks {
        DiskRule::Series => series_disks(ws, frame),
        DiskRule::Panels => Vec::new(),
    };
    let mut loops = vec![Loop { vertices: outer, ceil: false, graded, breaks }];
    let mut loop_obstacles = Vec::new();
    for (k, o) in obstacles.into_iter().enumerate() {
        if params.disks == DiskRule::Series && matches!(o, Shape::Disk(..)) {
            continue;
        }
        loop_obstacles.push(k);
        let lp = match o {
            Shape::Polygon(v) => {
                // Inside an obstacle the potential is the constant Q_k, so
                // only W's side matters. Obstacles are counter-clockwise,
                // W on the right: a left turn (a convex vertex of the
                // obstacle) is a re-entrant corner of W.
                let graded = sharp_corners(&v, |turn| turn > CORNER_ANGLE);
                let breaks = breaks_of(&v, k + 1);
                Loop { vertices: v, ceil: true, graded, breaks }
            }
            Shape::Disk(c, r) => {
                let vertices = match &feature {
                    Some(fs) => circumscribed_polygon_at(c, r, &fs.disk_angles(c, r, k + 1)),
                    None => circumscribed_polygon(c, r, target),
                };
                // Its corners only approximate a smooth circle; under the
                // feature rule each edge is one panel.
                let n = vertices.len();
                let breaks = feature.as_ref().map(|_| vec![vec![0.0, 1.0]; n]);
                Loop { vertices, ceil: true, graded: vec![false; n], breaks }
            }
        };
        loops.push(lp);
    }
    (Panels::cut(&loops, target), loop_obstacles, disks)
}

/// The disks of `ws` in the normalised frame, each with the order that
/// `hapf_proto::map_settings::disk_series_order` gives it.
fn series_disks(ws: &Workspace, frame: &Frame) -> Vec<disk_series::Disk> {
    let disks: Vec<usize> =
        (0..ws.obstacles.len()).filter(|&k| matches!(ws.obstacles[k], Obstacle::Disk { .. })).collect();
    disks
        .par_iter()
        .filter_map(|&k| {
            let Obstacle::Disk { center, radius } = ws.obstacles[k] else {
                return None;
            };
            let order = hapf_proto::map_settings::disk_series_order(ws, k)?;
            let centre = frame.to_normalised(center);
            Some(disk_series::Disk {
                centre: nalgebra::Complex::new(centre[0], centre[1]),
                radius: radius * frame.scale,
                order,
                obstacle: k,
            })
        })
        .collect()
}

/// An obstacle in the normalised frame, before it is cut.
enum Shape {
    Polygon(Vec<[f64; 2]>),
    Disk([f64; 2], f64),
}

/// Turns (radians) below this are treated as straight: not graded.
const CORNER_ANGLE: f64 = 0.17; // about 10°

/// Marks the vertices whose turn (the signed angle from the incoming to the
/// outgoing edge, positive to the left) satisfies `sharp`.
fn sharp_corners(v: &[[f64; 2]], sharp: impl Fn(f64) -> bool) -> Vec<bool> {
    let n = v.len();
    (0..n)
        .map(|i| {
            let (a, b, c) = (v[(i + n - 1) % n], v[i], v[(i + 1) % n]);
            let (u, w) = ([b[0] - a[0], b[1] - a[1]], [c[0] - b[0], c[1] - b[1]]);
            sharp((u[0] * w[1] - u[1] * w[0]).atan2(u[0] * w[0] + u[1] * w[1]))
        })
        .collect()
}

/// The regular polygon with `max(8, ceil(2πr/L))` sides that circumscribes
/// the disk (DESIGN.md section 2: circumscribed, not inscribed, so that the
/// guarantees hold on a set containing the true disk).
fn circumscribed_polygon(c: [f64; 2], r: f64, target: f64) -> Vec<[f64; 2]> {
    let n = ((2.0 * std::f64::consts::PI * r / target).ceil() as usize).max(8);
    let big_r = r / (std::f64::consts::PI / n as f64).cos();
    (0..n)
        .map(|i| {
            let phi = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            [c[0] + big_r * phi.cos(), c[1] + big_r * phi.sin()]
        })
        .collect()
}

/// The polygon circumscribing the disk (c, r) whose edges touch it at the
/// angles θ_0 = 0 < θ_1 < ... < θ_n = 2π: vertex i, where the tangents at
/// θ_i and θ_{i+1} meet, is at angle (θ_i + θ_{i+1})/2 and radius
/// r / cos((θ_{i+1} - θ_i)/2). Every θ step must be below π.
fn circumscribed_polygon_at(c: [f64; 2], r: f64, theta: &[f64]) -> Vec<[f64; 2]> {
    theta
        .windows(2)
        .map(|w| {
            let (mid, half) = (0.5 * (w[0] + w[1]), 0.5 * (w[1] - w[0]));
            let big_r = r / half.cos();
            [c[0] + big_r * mid.cos(), c[1] + big_r * mid.sin()]
        })
        .collect()
}

struct Solved {
    sigma: [Vec<f64>; 2],
    /// The panel loops' punctures, loop order.
    punctures: Vec<Vector2<f64>>,
    series: disk_series::Series,
    condition: f64,
    iterations: Option<[usize; 2]>,
}

/// Assembles and solves the collocation system of the module doc, by dense
/// LU or by GMRES as `solver` says.
fn solve_system(panels: &Panels, solver: MapSolver) -> Result<Solved, MapError> {
    let size = panels.count() + panels.loops.len() - 1;
    let dense = match solver {
        MapSolver::Dense => true,
        MapSolver::Iterative => false,
        MapSolver::Auto => size <= DENSE_LIMIT,
    };
    if dense {
        solve_dense(panels)
    } else {
        solve_iterative(panels)
    }
}

fn solve_dense(panels: &Panels) -> Result<Solved, MapError> {
    let m = panels.loops.len() - 1;
    let a = assemble(panels);
    let rhs = right_hand_sides(panels, m);
    let lu = lu::Lu::factor(a.clone()).ok_or_else(|| MapError("the collocation matrix is singular".into()))?;
    let mut x = rhs.clone();
    lu.solve_in_place(&mut x);
    check_residual(&x, &rhs, a.amax(), &(&a * &x))?;
    let condition = condition_1norm(&a, &lu);
    unpack(panels, &x, condition, None)
}

/// GMRES on both right-hand sides at once (one per core), with the treecode
/// product of module `collocation` and the block-Jacobi preconditioner of
/// module `precondition`; the residual is checked with that product.
fn solve_iterative(panels: &Panels) -> Result<Solved, MapError> {
    let m = panels.loops.len() - 1;
    let op = collocation::Collocation::build(panels);
    let pre = precondition::BlockJacobi::build(panels)
        .ok_or_else(|| MapError("a preconditioner block is singular".into()))?;
    let rhs = right_hand_sides(panels, m);
    let size = op.size();
    let solve_one = |c: usize| {
        let b: Vec<f64> = rhs.column(c).iter().copied().collect();
        gmres::solve(|v, o| op.apply(v, o), |v| pre.apply(v), &b, GMRES_TOLERANCE, GMRES_RESTART, GMRES_MAX_ITERATIONS)
    };
    let ((x0, o0), (x1, o1)) = rayon::join(|| solve_one(0), || solve_one(1));
    let x = DMatrix::from_fn(size, 2, |i, c| if c == 0 { x0[i] } else { x1[i] });
    let mut ax = DMatrix::<f64>::zeros(size, 2);
    for c in 0..2 {
        let xc: Vec<f64> = x.column(c).iter().copied().collect();
        let mut out = vec![0.0; size];
        op.apply(&xc, &mut out);
        ax.set_column(c, &nalgebra::DVector::from_vec(out));
    }
    check_residual(&x, &rhs, op.max_abs_entry(), &ax)?;
    unpack(panels, &x, f64::NAN, Some([o0.iterations, o1.iterations]))
}

/// The panels with series disks (module `disk_series`): GMRES on both
/// right-hand sides at once, the panel part dense (its LU the
/// preconditioner's) when `solver` says so or it is small, else the
/// treecode product and block-Jacobi.
fn solve_hybrid(panels: &Panels, disks: Vec<disk_series::Disk>, solver: MapSolver) -> Result<Solved, MapError> {
    let m = panels.loops.len() - 1;
    let pp = panels.count() + m;
    let dense = match solver {
        MapSolver::Dense => true,
        MapSolver::Iterative => false,
        MapSolver::Auto => pp <= DENSE_LIMIT,
    };
    let part = if dense {
        let a = assemble(panels);
        let lu = lu::Lu::factor(a.clone()).ok_or_else(|| MapError("the collocation matrix is singular".into()))?;
        disk_series::PanelPart::Dense { a, lu }
    } else {
        let op = collocation::Collocation::build(panels);
        let pre = precondition::BlockJacobi::build(panels)
            .ok_or_else(|| MapError("a preconditioner block is singular".into()))?;
        disk_series::PanelPart::Tree { op, pre }
    };
    let op = disk_series::Hybrid::build(panels, &disks, part);
    let size = op.size();
    let panel_rhs = right_hand_sides(panels, m);
    let rhs = DMatrix::from_fn(size, 2, |i, c| if i < pp { panel_rhs[(i, c)] } else { 0.0 });
    let solve_one = |c: usize| {
        let b: Vec<f64> = rhs.column(c).iter().copied().collect();
        gmres::solve(
            |v, o| op.apply(v, o),
            |v| op.precondition(v),
            &b,
            GMRES_TOLERANCE,
            GMRES_RESTART,
            GMRES_MAX_ITERATIONS,
        )
    };
    let ((x0, o0), (x1, o1)) = rayon::join(|| solve_one(0), || solve_one(1));
    let x = DMatrix::from_fn(size, 2, |i, c| if c == 0 { x0[i] } else { x1[i] });
    let mut ax = DMatrix::<f64>::zeros(size, 2);
    for (c, xc) in [&x0, &x1].into_iter().enumerate() {
        let mut out = vec![0.0; size];
        op.apply(xc, &mut out);
        ax.set_column(c, &nalgebra::DVector::from_vec(out));
    }
    check_residual(&x, &rhs, op.max_abs_entry(), &ax)?;
    let head = DMatrix::from_fn(pp, 2, |i, c| x[(i, c)]);
    let mut solved = unpack(panels, &head, f64::NAN, Some([o0.iterations, o1.iterations]))?;
    let offsets = op.offsets.clone();
    drop(op);
    solved.series = disk_series::Series::from_solution(disks, &offsets, [&x0, &x1]);
    Ok(solved)
}

/// Refuses non-finite solutions and relative residuals
/// ‖A x - b‖∞ / (max|A| ‖x‖∞ + ‖b‖∞) above [`MAX_RELATIVE_RESIDUAL`].
fn check_residual(x: &DMatrix<f64>, rhs: &DMatrix<f64>, a_max: f64, ax: &DMatrix<f64>) -> Result<(), MapError> {
    if !x.iter().all(|v| v.is_finite()) {
        return Err(MapError("the solve produced non-finite densities".into()));
    }
    let residual = (ax - rhs).amax() / (a_max * x.amax() + rhs.amax());
    if !(residual <= MAX_RELATIVE_RESIDUAL) {
        return Err(MapError(format!("the solve is inaccurate (relative residual {residual:.2e})")));
    }
    Ok(())
}

/// Densities σ_j = μ_j / L_j and punctures from the solution columns.
fn unpack(panels: &Panels, x: &DMatrix<f64>, condition: f64, iterations: Option<[usize; 2]>) -> Result<Solved, MapError> {
    let n = panels.count();
    let m = panels.loops.len() - 1;
    let sigma = [0, 1].map(|c| (0..n).map(|j| x[(j, c)] / panels.len[j]).collect::<Vec<_>>());
    let punctures: Vec<Vector2<f64>> = (0..m).map(|k| Vector2::new(x[(n + k, 0)], x[(n + k, 1)])).collect();
    Ok(Solved { sigma, punctures, series: disk_series::Series::default(), condition, iterations })
}

/// The (N+M)x(N+M) matrix with unknowns [μ_1..μ_N, Q_1..Q_M]:
/// rows l < N hold w_j(c_l)/L_j (and -1 in column N+k when panel l is on
/// obstacle k), rows N+k the zero-flux condition Σ_{j on k} μ_j = 0.
fn assemble(panels: &Panels) -> DMatrix<f64> {
    let n = panels.count();
    let m = panels.loops.len() - 1;
    let size = n + m;
    let mids: Vec<[f64; 2]> = (0..n).map(|l| panels.midpoint(l)).collect();
    let mut owner = vec![usize::MAX; n];
    for (k, r) in panels.loops.iter().enumerate().skip(1) {
        owner[r.clone()].iter_mut().for_each(|o| *o = k - 1);
    }
    let mut a = DMatrix::<f64>::zeros(size, size);
    // Column-major: column j is one contiguous chunk.
    a.as_mut_slice().par_chunks_mut(size).enumerate().for_each(|(j, col)| {
        if j < n {
            for (l, c) in mids.iter().enumerate() {
                col[l] = collocation::entry(panels, l, j, *c);
            }
            if owner[j] != usize::MAX {
                col[n + owner[j]] = 1.0;
            }
        } else {
            let k = j - n;
            for l in panels.loops[k + 1].clone() {
                col[l] = -1.0;
            }
        }
    });
    a
}

/// Right-hand sides (cos θ_l, sin θ_l) on outer panels, θ_l = 2π s_l / S
/// with s_l the arc length to the midpoint c_l; zero elsewhere.
fn right_hand_sides(panels: &Panels, m: usize) -> DMatrix<f64> {
    let n = panels.count();
    let mut rhs = DMatrix::<f64>::zeros(n + m, 2);
    let outer = panels.loops[0].clone();
    let perimeter: f64 = panels.len[outer.clone()].iter().sum();
    let mut s = 0.0;
    for l in outer {
        let theta = 2.0 * std::f64::consts::PI * (s + 0.5 * panels.len[l]) / perimeter;
        rhs[(l, 0)] = theta.cos();
        rhs[(l, 1)] = theta.sin();
        s += panels.len[l];
    }
    rhs
}

/// κ₁(A) ≈ ‖A‖₁ · est(‖A⁻¹‖₁), Hager's estimator (Higham, "Accuracy and
/// Stability of Numerical Algorithms", alg. 15.1), using the LU factors
/// P A = L U for solves with A and Aᵀ.
fn condition_1norm(a: &DMatrix<f64>, lu: &lu::Lu) -> f64 {
    let n = a.nrows();
    let norm_a = (0..n).map(|j| a.column(j).iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max);
    let mut x = DMatrix::<f64>::from_element(n, 1, 1.0 / n as f64);
    let mut estimate = 0.0;
    for iteration in 0..5 {
        let mut y = x.clone();
        lu.solve_in_place(&mut y);
        estimate = y.iter().map(|v| v.abs()).sum::<f64>();
        let mut z = y.map(|v| if v >= 0.0 { 1.0 } else { -1.0 });
        lu.solve_transpose_in_place(&mut z);
        let (jmax, zmax) =
            z.iter().enumerate().fold((0, 0.0f64), |b, (i, v)| if v.abs() > b.1 { (i, v.abs()) } else { b });
        if iteration > 0 && zmax <= z.dot(&x) {
            break;
        }
        x.fill(0.0);
        x[jmax] = 1.0;
    }
    norm_a * estimate
}

#[cfg(test)]
mod tests;
