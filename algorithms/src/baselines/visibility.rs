//! The exact shortest path under Euclidean length (issue 30, DESIGN.md
//! section 9: the optimum that `optimal`'s fast marching approaches at first
//! order in h, here without a grid).
//!
//! Among disjoint disks and simple polygons inside a simple outer
//! boundary, a shortest path in the closure of the free space is a chain of
//! straight segments and arcs of obstacle circles: each segment joins two of
//! {start, goal, a convex vertex of an obstacle polygon, a reflex vertex of
//! the outer boundary, a tangent point on a disk} and is tangent to whatever
//! it touches at its ends; an arc runs along a disk between two tangent
//! points. So it is a shortest path in the *tangent visibility graph* with
//! - nodes: the start, the goal, those vertices, and the tangent points on
//!   the disks that its edges create;
//! - segment edges, of length |ab|: vertex–vertex segments; vertex–disk and
//!   point–disk tangents, at angles `φ ± acos(r/d)` about the centre (φ the
//!   direction from the centre to the point, d the distance); disk–disk
//!   bitangents, both outer (the tangent points of both disks at
//!   `φ ± acos((r₁ − r₂)/d)`) and inner (disk 1 at `φ ± acos((r₁ + r₂)/d)`,
//!   disk 2 opposite, φ the direction from centre 1 to centre 2);
//! - arc edges between consecutive tangent points of a disk (angularly
//!   sorted, both ways round), of length `r·Δθ`.
//!
//! Dijkstra over it gives the length exactly (to rounding). A segment at a
//! polygon vertex is kept only if the vertex's two neighbours lie on one
//! side of its line (a shortest path can bend at a vertex only that way);
//! every edge is a feasible path, so the pruning only removes useless ones.
//! [`VisibilityGraph::build`] builds the start- and goal-independent part
//! once; [`VisibilityGraph::shortest`] adds the two endpoints' edges (and
//! their tangent points' arcs) as an overlay and runs Dijkstra.
//!
//! **Visibility.** The optimum is an infimum reached at zero clearance, so
//! an edge is free when it lies in the *closure* of the free space: it may
//! touch obstacles (at its tangent points, at polygon vertices it passes
//! through, along polygon or boundary edges it runs on), but it must not
//! enter an obstacle's interior nor leave the outer boundary
//! ([`Workspace::segment_is_free`], which counts touching as blocked, would
//! reject every edge of the optimum). The test, with the tolerance
//! `tol = TOLERANCE · size` (`TOLERANCE` = 1e-12, size the diagonal of the
//! bounding box of everything): a disk blocks when the segment comes closer
//! than `r − tol` to its centre; a polygon or boundary edge blocks when it
//! crosses the segment transversally with all four endpoints more than tol
//! from the other segment's line; otherwise the contacts (within tol) cut
//! the segment into pieces, and a piece blocks when its midpoint is inside
//! the obstacle (outside the boundary) by more than tol. Only items (disks
//! and polygon and boundary edges) in the cells of a uniform grid (about two
//! items a cell, at most 512 cells a side) along the segment are tested.
//!
//! **Arcs.** In a validated workspace obstacles are pairwise disjoint and
//! strictly inside the boundary, so a disk's circle is clear of everything
//! else and every arc on it is free; [`VisibilityGraph::build`] checks that
//! per disk (exactly: the centre's distance to every other obstacle and to
//! the boundary, against the radius). For a hand-built
//! workspace where it fails, an arc is checked at points 1e-3 rad apart.
//!
//! **The path polyline.** [`Shortest::path`] samples each arc of angle Δ in
//! m = ⌈Δ/δ_max⌉ equal steps δ = Δ/m, with one sample at the middle of each
//! step, pushed out radially to `r / cos(δ/2)`: the chord between two samples
//! then touches the circle at its middle, and the chord from a tangent point
//! (on the circle) to the first sample lies on the tangent line there, so
//! the polyline never enters the disk. `δ_max = 2 acos(1/(1 + ARC_SAGITTA))`
//! bounds the samples' offset from the circle, `r/cos(δ/2) − r`, by
//! `ARC_SAGITTA · r` = 1e-4 r; the polyline is then longer than the arc by
//! the factor `tan(δ/2)/(δ/2) ≤ 1 + 7e-5`. (The pushed-out samples could
//! enter another obstacle only where it is within 1e-4 r of the disk.)
//!
//! **Reachability.** The free space of a validated workspace is connected,
//! so a path always exists; `Ok(None)` arises only for hand-built
//! workspaces whose obstacles cut the room (overlap the boundary or each
//! other). Obstacles that *touch* each other or the boundary (also only
//! possible by hand) leave a zero-width gap that the closure semantics lets
//! a path through.
//!
//! **Cost.** The build tests every pair of vertex nodes that is tangent at
//! both ends (O(V²) candidates, each walked through the grid), V·D vertex–disk
//! tangents and 4·D(D−1)/2 bitangents, sequentially; a query tests the start
//! and the goal against the V vertices and the 2D tangent points and runs
//! Dijkstra on the result. (Superseded: see **Scale** below.) Measured (release, sequential, on the shared
//! 2-core machine at a load average near 4, two runs; the `#[ignore]` test
//! `timing::timings`, queries between random free points):
//! - 70 random disks (radius 0.25–0.6 m, `fixtures::random_disk_field`) in a
//!   60 m square: 12,354 nodes, 37,062 directed edges; build 11–23 ms, query
//!   2–4 ms;
//! - 300 random unit squares in a 60 m square (1,200 vertices): 38,926
//!   directed edges; build 136–197 ms, query 1.3–1.8 ms;
//! - 1,000 random unit squares in a 110 m square (4,000 vertices): 156,860
//!   directed edges; build 1.9–2.2 s, query 7–10 ms.
//!
//! **Scale** (issue 30, MovingAI maps). The vertex pairs are no longer all
//! tried: from each vertex an occlusion sweep
//! ([`VisibilityGraph::candidates`]) walks the index's cells in rings,
//! lets each edge it meets shadow the angular bins it crosses, skips
//! shadowed cells and stops at a ring with none left; only the vertices
//! it leaves are tested (bitangent at both ends, then `visible`), the
//! vertices in parallel (rayon). Its pruning provably removes only pairs
//! that `visible` rejects, so the graph is the same edge for edge. A query
//! sweeps from the start and the goal the same way and runs A* (the
//! straight-line distance to the goal) instead of Dijkstra. Measured by
//! `cargo run --release --example movingai_scaling` (a seeded 512 x 512
//! map of random 1-6 cell blocks, 20 % blocked: 13,278 vertices, 252,600
//! directed edges): build 15.5 s before, 2.3–3.8 s after; 1,000 queries
//! 3.2 s (load average about 4 on the 2 cores).

use hapf_proto::geometry::{self as g, Point};
use hapf_proto::workspace::{Obstacle, Workspace};
use rayon::prelude::*;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::f64::consts::TAU;
use std::sync::Arc;

/// The graph of the last workspace built in this process (every goal's job
/// on a workspace shares it: the graph does not depend on the goal).
static KEPT: crate::kept::KeepLast<Workspace, VisibilityGraph> = crate::kept::KeepLast::new();

/// Relative tolerance of the visibility test (times the workspace size).
pub const TOLERANCE: f64 = 1e-12;

/// Bound on the arc samples' radial offset, relative to the radius.
pub const ARC_SAGITTA: f64 = 1e-4;

/// Angular bins of the occlusion sweep ([`VisibilityGraph::candidates`]).
const BINS: usize = 1024;

/// Marks "no disk" in an edge and "the outer boundary" as an edge's owner.
const NONE: u32 = u32::MAX;

/// The result of one query.
#[derive(Debug, Clone, PartialEq)]
pub struct Shortest {
    /// The exact length: segment lengths plus arc lengths r·Δθ.
    pub length: f64,
    /// The polyline from start to goal, arcs sampled as in the module doc.
    pub path: Vec<Point>,
    /// Whether the path touches an obstacle or the boundary (at zero
    /// clearance): false only for a straight segment in the open free space.
    pub contact: bool,
}

/// One directed edge. `disk == NONE` for a segment; otherwise an arc on that
/// disk from angle `from_angle` through the signed angle `delta` (> 0
/// counter-clockwise).
#[derive(Debug, Clone, Copy)]
struct Edge {
    to: u32,
    len: f64,
    disk: u32,
    from_angle: f64,
    delta: f64,
}

impl Edge {
    fn segment(to: usize, len: f64) -> Edge {
        Edge { to: to as u32, len, disk: NONE, from_angle: 0.0, delta: 0.0 }
    }
}

#[derive(Debug, Clone)]
enum Item {
    Disk {
        c: Point,
        r: f64,
    },
    /// An edge of obstacle `owner`'s polygon, or of the boundary (`NONE`).
    Edge {
        owner: u32,
        a: Point,
        b: Point,
    },
}

/// A uniform grid of items (disks by bounding box, edges by the cells
/// within `margin` of them).
#[derive(Debug, Clone)]
struct Index {
    items: Vec<Item>,
    x0: f64,
    y0: f64,
    cell: f64,
    nx: usize,
    ny: usize,
    cells: Vec<Vec<u32>>,
    margin: f64,
}

impl Index {
    fn new(items: Vec<Item>, bbox: [f64; 4], margin: f64) -> Index {
        let (w, h) = ((bbox[2] - bbox[0]).max(margin), (bbox[3] - bbox[1]).max(margin));
        // About two items per cell, at most 512 cells a side.
        let cell = (w * h / (2.0 * items.len().max(1) as f64)).sqrt().max(w.max(h) / 512.0);
        let nx = ((w / cell).ceil() as usize).clamp(1, 512);
        let ny = ((h / cell).ceil() as usize).clamp(1, 512);
        let mut index = Index { items: Vec::new(), x0: bbox[0], y0: bbox[1], cell, nx, ny, cells: vec![Vec::new(); nx * ny], margin };
        for (id, item) in items.iter().enumerate() {
            let cells = match item {
                Item::Disk { c, r } => {
                    let (i0, i1) = (index.col(c[0] - r - margin), index.col(c[0] + r + margin));
                    let (j0, j1) = (index.row(c[1] - r - margin), index.row(c[1] + r + margin));
                    (j0..=j1).flat_map(|j| (i0..=i1).map(move |i| j * nx + i)).collect()
                }
                Item::Edge { a, b, .. } => index.cells_along(*a, *b),
            };
            for k in cells {
                index.cells[k].push(id as u32);
            }
        }
        index.items = items;
        index
    }

    fn col(&self, x: f64) -> usize {
        (((x - self.x0) / self.cell).floor().max(0.0) as usize).min(self.nx - 1)
    }

    fn row(&self, y: f64) -> usize {
        (((y - self.y0) / self.cell).floor().max(0.0) as usize).min(self.ny - 1)
    }

    /// The cells within `margin` of the segment ab (conservative: a column at
    /// a time, the segment's y-range over the column's inflated x-range).
    fn cells_along(&self, a: Point, b: Point) -> Vec<usize> {
        let mut out = Vec::new();
        self.visit_cells(a, b, |k| {
            out.push(k);
            true
        });
        out
    }

    /// Calls `f` on each cell within `margin` of ab; stops when it returns false.
    /// Returns false when stopped.
    fn visit_cells(&self, a: Point, b: Point, mut f: impl FnMut(usize) -> bool) -> bool {
        let m = self.margin;
        let (lo, hi) = (a[0].min(b[0]), a[0].max(b[0]));
        let (i0, i1) = (self.col(lo - m), self.col(hi + m));
        let dx = b[0] - a[0];
        for i in i0..=i1 {
            let cx0 = self.x0 + i as f64 * self.cell - m;
            let cx1 = cx0 + self.cell + 2.0 * m;
            let (x0, x1) = (cx0.max(lo), cx1.min(hi));
            let (y0, y1) = if dx.abs() <= f64::EPSILON * (hi - lo).max(1.0) || x0 > x1 {
                (a[1].min(b[1]), a[1].max(b[1]))
            } else {
                let y = |x: f64| a[1] + ((x - a[0]) / dx).clamp(0.0, 1.0) * (b[1] - a[1]);
                let (u, v) = (y(x0), y(x1));
                (u.min(v), u.max(v))
            };
            for j in self.row(y0 - m)..=self.row(y1 + m) {
                if !f(j * self.nx + i) {
                    return false;
                }
            }
        }
        true
    }
}

/// Per-thread working memory of the visibility test and of the occlusion
/// sweep (`seen`, `bins`: per bin, the distance beyond which it is shadowed).
struct Scratch {
    stamp: Vec<u32>,
    generation: u32,
    touches: Vec<(u32, f64)>,
    seen: Vec<u32>,
    seen_generation: u32,
    bins: Vec<f64>,
}

impl Scratch {
    fn new(items: usize) -> Scratch {
        Scratch { stamp: vec![0; items], generation: 0, touches: Vec::new(), seen: vec![0; items], seen_generation: 0, bins: vec![f64::INFINITY; BINS] }
    }
}

/// The pseudo-angle of direction v ≠ 0 in [0, 8): its place on the
/// perimeter of the square max(|x|, |y|) = 1, counter-clockwise from the
/// corner (1, −1); increasing with the angle, without trigonometry.
#[inline]
fn pseudo(v: Point) -> f64 {
    let (x, y) = (v[0], v[1]);
    let s = if x >= y.abs() {
        1.0 + y / x
    } else if y >= x.abs() {
        3.0 - x / y
    } else if -x >= y.abs() {
        5.0 + y / x
    } else {
        7.0 - x / y
    };
    if s >= 8.0 {
        0.0
    } else {
        s
    }
}

/// A direction of pseudo-angle s (any real, taken mod 8), not unit.
#[inline]
fn direction(s: f64) -> Point {
    let s = if s >= 8.0 { s - 8.0 } else if s < 0.0 { s + 8.0 } else { s };
    if s < 2.0 {
        [1.0, s - 1.0]
    } else if s < 4.0 {
        [3.0 - s, 1.0]
    } else if s < 6.0 {
        [-1.0, 5.0 - s]
    } else {
        [s - 7.0, -1.0]
    }
}

/// A pseudo-angle difference taken into [−4, 4] (its arguments differ by less than 12).
#[inline]
fn wrap(a: f64) -> f64 {
    if a > 4.0 {
        a - 8.0
    } else if a < -4.0 {
        a + 8.0
    } else {
        a
    }
}

/// The width of a bin in pseudo-angle.
const BIN: f64 = 8.0 / BINS as f64;

/// The bin of direction v ≠ 0.
#[inline]
fn bin_of(v: Point) -> usize {
    ((pseudo(v) / BIN) as usize).min(BINS - 1)
}

/// Shadows, seen from p, the bins that edge cd crosses transversally (see
/// [`VisibilityGraph::candidates`]): a bin within cd's pseudo-angular
/// range whose two bounding rays from p both pass more than 2m from c and
/// from d, with c and d on opposite sides, gets the squared distance
/// (1.002 r + m)², r the larger distance from p to cd's line along those
/// two rays (the distance along a ray to a line is convex in its angle,
/// so r bounds it over the bin); only when p is more than m from the line.
fn shadow(p: Point, c: Point, d: Point, m: f64, bins: &mut [f64]) {
    let f = g::sub(d, c);
    let lf = g::dot(f, f).sqrt();
    let (pc, pd) = (g::sub(c, p), g::sub(d, p));
    let h = g::cross(f, pc);
    if lf == 0.0 || (h / lf).abs() <= m {
        return;
    }
    let (sc, sd) = (pseudo(pc), pseudo(pd));
    let span = wrap(sd - sc);
    let (lo, hi) = if span < 0.0 { (sd, sd - span) } else { (sc, sc + span) };
    let (first, last) = ((lo / BIN).ceil() as i64, (hi / BIN).floor() as i64 - 1);
    // Per bounding ray u: whether c and d lie more than 2m on opposite sides of p + t u, and the distance along it to the line.
    let ray = |b: i64| -> Option<f64> {
        let u = direction(b as f64 * BIN);
        let lu = g::dot(u, u).sqrt();
        let (xc, xd) = (g::cross(u, pc) / lu, g::cross(u, pd) / lu);
        ((xc > 2.0 * m && xd < -2.0 * m) || (xc < -2.0 * m && xd > 2.0 * m)).then(|| h / g::cross(f, u) * lu)
    };
    if first > last {
        return;
    }
    let mut inner = ray(first);
    for b in first..=last {
        let outer = ray(b + 1);
        if let (Some(r0), Some(r1)) = (inner, outer) {
            let reach = 1.002 * r0.max(r1) + m;
            let k = b.rem_euclid(BINS as i64) as usize;
            if bins[k] > reach * reach {
                bins[k] = reach * reach;
            }
        }
        inner = outer;
    }
}

/// A vertex node: its position and its polygon neighbours (for the tangency
/// test).
#[derive(Debug, Clone, Copy)]
struct Vertex {
    p: Point,
    prev: Point,
    next: Point,
}

#[derive(Debug, Clone)]
struct Disk {
    c: Point,
    r: f64,
    /// Its index in `ws.obstacles`.
    obstacle: usize,
    /// Whether its circle is clear of every other obstacle and the boundary.
    clear: bool,
}

/// The start- and goal-independent tangent visibility graph of a workspace
/// (see the module doc).
#[derive(Debug, Clone)]
pub struct VisibilityGraph {
    tol: f64,
    index: Index,
    boundary: Vec<Point>,
    /// Polygon vertices by obstacle index (empty for disks).
    polygons: Vec<Vec<Point>>,
    bboxes: Vec<[f64; 4]>,
    disks: Vec<Disk>,
    /// Nodes `0..vertices.len()` are these vertices; tangent points follow.
    vertices: Vec<Vertex>,
    pos: Vec<Point>,
    adj: Vec<Vec<Edge>>,
    /// Tangent points on each disk: (angle in [0, 2π), node), sorted.
    on_disk: Vec<Vec<(f64, u32)>>,
    /// The vertex nodes in each cell of `index` (by position).
    vertex_cells: Vec<Vec<u32>>,
}

#[inline]
fn unit(theta: f64) -> Point {
    [theta.cos(), theta.sin()]
}

#[inline]
fn on_circle(c: Point, r: f64, theta: f64) -> Point {
    [c[0] + r * theta.cos(), c[1] + r * theta.sin()]
}

fn angle_of(v: Point) -> f64 {
    let a = v[1].atan2(v[0]).rem_euclid(TAU);
    if a >= TAU {
        0.0
    } else {
        a
    }
}

/// Contact of segment ab (length `le`) with segment cd: true for a
/// transversal crossing (every endpoint more than `tol` from the other
/// segment's line); otherwise false, with the parameters along ab of the
/// contacts within tol (none when they are further apart) pushed to `out`.
fn contact(a: Point, b: Point, le: f64, c: Point, d: Point, tol: f64, out: &mut Vec<f64>) -> bool {
    let e = g::sub(b, a);
    let f = g::sub(d, c);
    let lf = g::norm(f);
    if lf == 0.0 {
        return false;
    }
    let sa = g::cross(f, g::sub(a, c)) / lf;
    let sb = g::cross(f, g::sub(b, c)) / lf;
    let sc = g::cross(e, g::sub(c, a)) / le;
    let sd = g::cross(e, g::sub(d, a)) / le;
    let opposite = |u: f64, v: f64| (u > tol && v < -tol) || (u < -tol && v > tol);
    if opposite(sa, sb) && opposite(sc, sd) {
        return true;
    }
    let (te, tf) = (tol / le, tol / lf);
    for (s, p) in [(sc, c), (sd, d)] {
        if s.abs() <= tol {
            let t = g::dot(g::sub(p, a), e) / (le * le);
            if (-te..=1.0 + te).contains(&t) {
                out.push(t.clamp(0.0, 1.0));
            }
        }
    }
    for (s, p, t) in [(sa, a, 0.0), (sb, b, 1.0)] {
        if s.abs() <= tol {
            let u = g::dot(g::sub(p, c), f) / (lf * lf);
            if (-tf..=1.0 + tf).contains(&u) {
                out.push(t);
            }
        }
    }
    false
}

/// Whether the ray from vertex v in direction w leaves v tangentially: v's
/// two polygon neighbours are not strictly on opposite sides of its line.
fn tangent_at(v: &Vertex, w: Point, tol: f64) -> bool {
    let lw = g::norm(w);
    if lw == 0.0 {
        return false;
    }
    let sp = g::cross(w, g::sub(v.prev, v.p)) / lw;
    let sn = g::cross(w, g::sub(v.next, v.p)) / lw;
    !((sp > tol && sn < -tol) || (sp < -tol && sn > tol))
}

/// The two tangent points on disk (c, r) seen from p, with their angles.
fn point_tangents(p: Point, c: Point, r: f64) -> Option<[(f64, Point); 2]> {
    let d = g::dist(p, c);
    if d.is_nan() || d <= r {
        return None;
    }
    let phi = (p[1] - c[1]).atan2(p[0] - c[0]);
    let a = (r / d).acos();
    Some([-1.0, 1.0].map(|s| {
        let th = phi + s * a;
        (th, on_circle(c, r, th))
    }))
}

/// A min-heap entry of Dijkstra.
#[derive(PartialEq)]
struct Queued(f64, u32);

impl Eq for Queued {}

impl PartialOrd for Queued {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Queued {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then_with(|| other.1.cmp(&self.1))
    }
}

fn finite(p: Point) -> bool {
    p[0].is_finite() && p[1].is_finite()
}

impl VisibilityGraph {
    /// Builds the obstacle nodes and their mutual edges. Err when the
    /// workspace is malformed (fewer than 3 boundary or polygon vertices,
    /// non-finite coordinates, a radius that is not positive); a validated
    /// workspace never is.
    pub fn build(ws: &Workspace) -> Result<VisibilityGraph, String> {
        if ws.boundary.len() < 3 || !ws.boundary.iter().all(|&p| finite(p)) {
            return Err(format!("workspace `{}`: the boundary needs at least 3 finite vertices", ws.name));
        }
        let mut bbox = ws.bbox();
        let mut polygons = Vec::with_capacity(ws.obstacles.len());
        let mut bboxes = Vec::with_capacity(ws.obstacles.len());
        for (i, o) in ws.obstacles.iter().enumerate() {
            match o {
                Obstacle::Disk { center, radius } => {
                    if !finite(*center) || !radius.is_finite() || *radius <= 0.0 {
                        return Err(format!("workspace `{}`: obstacle[{i}] needs a finite centre and a positive radius", ws.name));
                    }
                    polygons.push(Vec::new());
                }
                Obstacle::Polygon { vertices } => {
                    if vertices.len() < 3 || !vertices.iter().all(|&p| finite(p)) {
                        return Err(format!("workspace `{}`: obstacle[{i}] needs at least 3 finite vertices", ws.name));
                    }
                    polygons.push(vertices.clone());
                }
            }
            let b = o.bbox();
            bbox = [bbox[0].min(b[0]), bbox[1].min(b[1]), bbox[2].max(b[2]), bbox[3].max(b[3])];
            bboxes.push(b);
        }
        let size = (bbox[2] - bbox[0]).hypot(bbox[3] - bbox[1]);
        if !(size > 0.0 && size.is_finite()) {
            return Err(format!("workspace `{}` has no extent", ws.name));
        }
        let tol = TOLERANCE * size;

        let mut items = Vec::new();
        let mut disks = Vec::new();
        for (i, o) in ws.obstacles.iter().enumerate() {
            match o {
                Obstacle::Disk { center, radius } => {
                    items.push(Item::Disk { c: *center, r: *radius });
                    disks.push(Disk { c: *center, r: *radius, obstacle: i, clear: true });
                }
                Obstacle::Polygon { vertices } => {
                    items.extend(g::edges(vertices).map(|(a, b)| Item::Edge { owner: i as u32, a, b }));
                }
            }
        }
        items.extend(g::edges(&ws.boundary).map(|(a, b)| Item::Edge { owner: NONE, a, b }));
        let index = Index::new(items, bbox, 1e3 * tol);

        let mut graph = VisibilityGraph {
            tol,
            index,
            boundary: ws.boundary.clone(),
            polygons,
            bboxes,
            disks,
            vertices: Vec::new(),
            pos: Vec::new(),
            adj: Vec::new(),
            on_disk: Vec::new(),
            vertex_cells: Vec::new(),
        };
        for k in 0..graph.disks.len() {
            graph.disks[k].clear = graph.circle_clear(k);
        }
        graph.on_disk = vec![Vec::new(); graph.disks.len()];

        // Vertex nodes: convex vertices of obstacle polygons, reflex ones of the boundary.
        let mut vertices = Vec::new();
        let mut corners = |poly: &[Point], convex: bool, skip: Option<usize>, graph: &VisibilityGraph| {
            let sigma = g::signed_area(poly).signum();
            let n = poly.len();
            for i in 0..n {
                let (prev, p, next) = (poly[(i + n - 1) % n], poly[i], poly[(i + 1) % n]);
                let turn = sigma * g::cross(g::sub(p, prev), g::sub(next, p));
                if ((convex && turn > 0.0) || (!convex && turn < 0.0)) && graph.node_ok(p, skip) {
                    vertices.push(Vertex { p, prev, next });
                }
            }
        };
        for (i, poly) in graph.polygons.iter().enumerate() {
            if !poly.is_empty() {
                corners(poly, true, Some(i), &graph);
            }
        }
        corners(&graph.boundary, false, None, &graph);
        graph.pos = vertices.iter().map(|v| v.p).collect();
        graph.adj = vec![Vec::new(); vertices.len()];
        graph.vertex_cells = vec![Vec::new(); graph.index.cells.len()];
        for (i, v) in vertices.iter().enumerate() {
            let k = graph.index.row(v.p[1]) * graph.index.nx + graph.index.col(v.p[0]);
            graph.vertex_cells[k].push(i as u32);
        }
        graph.vertices = vertices;

        let items = graph.index.items.len();
        let mut scratch = Scratch::new(items);
        let nv = graph.vertices.len();
        // Vertex–vertex segments: for each vertex, the later vertices the
        // occlusion sweep leaves, tangent at both ends and visible (in
        // parallel; pushed in the order of the all-pairs loop).
        let found: Vec<Vec<(u32, f64)>> = (0..nv)
            .into_par_iter()
            .map_init(
                || (Scratch::new(items), Vec::new()),
                |(s, cand), i| {
                    let vi = graph.vertices[i];
                    graph.candidates(vi.p, s, cand);
                    let mut out = Vec::new();
                    for &j in cand.iter().filter(|&&j| j as usize > i) {
                        let vj = graph.vertices[j as usize];
                        let w = g::sub(vj.p, vi.p);
                        if tangent_at(&vi, w, tol) && tangent_at(&vj, [-w[0], -w[1]], tol) && graph.visible(vi.p, vj.p, s) {
                            out.push((j, g::norm(w)));
                        }
                    }
                    out
                },
            )
            .collect();
        for (i, list) in found.into_iter().enumerate() {
            for (j, len) in list {
                graph.adj[i].push(Edge::segment(j as usize, len));
                graph.adj[j as usize].push(Edge::segment(i, len));
            }
        }
        // Vertex–disk tangents.
        for i in 0..nv {
            let v = graph.vertices[i];
            for k in 0..graph.disks.len() {
                let Disk { c, r, .. } = graph.disks[k];
                for (th, t) in point_tangents(v.p, c, r).into_iter().flatten() {
                    if tangent_at(&v, g::sub(t, v.p), tol) && graph.tangent_point_ok(k, t) && graph.visible(v.p, t, &mut scratch) {
                        let n = graph.add_tangent_node(k, th, t);
                        graph.link(i, n, g::dist(v.p, t));
                    }
                }
            }
        }
        // Disk–disk bitangents, outer and inner.
        for k in 0..graph.disks.len() {
            for l in (k + 1)..graph.disks.len() {
                let (a, b) = (graph.disks[k].clone(), graph.disks[l].clone());
                let d = g::dist(a.c, b.c);
                let phi = (b.c[1] - a.c[1]).atan2(b.c[0] - a.c[0]);
                let mut pairs = Vec::with_capacity(4);
                if d > (a.r - b.r).abs() + tol {
                    let al = ((a.r - b.r) / d).acos();
                    for s in [-1.0, 1.0] {
                        pairs.push((phi + s * al, phi + s * al));
                    }
                }
                if d > a.r + b.r + tol {
                    let be = ((a.r + b.r) / d).acos();
                    for s in [-1.0, 1.0] {
                        pairs.push((phi + s * be, phi + s * be + std::f64::consts::PI));
                    }
                }
                for (ta, tb) in pairs {
                    let (pa, pb) = (on_circle(a.c, a.r, ta), on_circle(b.c, b.r, tb));
                    if graph.tangent_point_ok(k, pa) && graph.tangent_point_ok(l, pb) && graph.visible(pa, pb, &mut scratch) {
                        let na = graph.add_tangent_node(k, ta, pa);
                        let nb = graph.add_tangent_node(l, tb, pb);
                        graph.link(na, nb, g::dist(pa, pb));
                    }
                }
            }
        }
        // Arcs between consecutive tangent points of each disk.
        for k in 0..graph.disks.len() {
            graph.on_disk[k].sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            let list = graph.on_disk[k].clone();
            for (from, to, a0, delta) in graph.consecutive_arcs(k, &list, |_, _| true) {
                let (ea, eb) = graph.arc_edges(k, from, to, a0, delta);
                graph.adj[from as usize].push(ea);
                graph.adj[to as usize].push(eb);
            }
        }
        Ok(graph)
    }

    /// Node count and (directed) edge count of the graph, for measurements.
    pub fn size(&self) -> (usize, usize) {
        (self.pos.len(), self.adj.iter().map(Vec::len).sum())
    }

    /// [`VisibilityGraph::build`] of `ws`, or the graph this process built
    /// for the same workspace last (a sweep's jobs are one per goal; the
    /// graph is the same for all). Each query adds its start and goal to
    /// its own search, so jobs at once may share it.
    pub fn shared(ws: &Workspace) -> Result<Arc<VisibilityGraph>, String> {
        KEPT.get_or_build(ws, || VisibilityGraph::build(ws))
    }

    /// Drops the kept graph.
    pub fn release_shared() {
        KEPT.release();
    }

    /// About how much memory the kept graph holds [bytes], 0 when none.
    pub fn kept_bytes() -> u64 {
        KEPT.measure(VisibilityGraph::approx_bytes)
    }

    /// About how much memory this graph holds [bytes]: its nodes (vertex,
    /// position, adjacency and cell entries), its edges and the obstacles'
    /// copies (the spatial index is not counted).
    pub fn approx_bytes(&self) -> u64 {
        let (nodes, edges) = self.size();
        let per_node = std::mem::size_of::<Vertex>() + std::mem::size_of::<Point>() + 2 * std::mem::size_of::<Vec<u32>>() + 4;
        let corners: usize = self.polygons.iter().map(Vec::len).sum::<usize>() + self.boundary.len();
        (nodes * per_node + edges * std::mem::size_of::<Edge>() + corners * std::mem::size_of::<Point>()) as u64
    }

    fn link(&mut self, i: usize, j: usize, len: f64) {
        self.adj[i].push(Edge::segment(j, len));
        self.adj[j].push(Edge::segment(i, len));
    }

    fn add_tangent_node(&mut self, k: usize, theta: f64, p: Point) -> usize {
        let n = self.pos.len();
        self.pos.push(p);
        self.adj.push(Vec::new());
        self.on_disk[k].push((angle_of(unit(theta)), n as u32));
        n
    }

    /// Consecutive pairs (circularly) of an angle-sorted list of tangent
    /// points of disk k for which `want` holds, as (from, to, from angle,
    /// counter-clockwise Δ), keeping only free arcs.
    fn consecutive_arcs(&self, k: usize, list: &[(f64, u32)], want: impl Fn(u32, u32) -> bool) -> Vec<(u32, u32, f64, f64)> {
        let n = list.len();
        let mut out = Vec::new();
        if n < 2 {
            return out;
        }
        for i in 0..n {
            let (a0, u) = list[i];
            let (a1, v) = list[(i + 1) % n];
            if !want(u, v) {
                continue;
            }
            let delta = if i + 1 < n { a1 - a0 } else { a1 + TAU - a0 };
            if self.arc_free(k, a0, delta) {
                out.push((u, v, a0, delta));
            }
        }
        out
    }

    fn arc_edges(&self, k: usize, from: u32, to: u32, a0: f64, delta: f64) -> (Edge, Edge) {
        let len = self.disks[k].r * delta;
        (Edge { to, len, disk: k as u32, from_angle: a0, delta }, Edge { to: from, len, disk: k as u32, from_angle: a0 + delta, delta: -delta })
    }

    /// Whether the circle of disk k keeps a positive distance (> tol) from
    /// every other obstacle and from the boundary.
    fn circle_clear(&self, k: usize) -> bool {
        let Disk { c, r, obstacle, .. } = self.disks[k];
        let tol = self.tol;
        if !g::point_in_polygon(c, &self.boundary) || g::distance_to_polygon_boundary(c, &self.boundary) <= r + tol {
            return false;
        }
        for (i, poly) in self.polygons.iter().enumerate() {
            if i == obstacle {
                continue;
            }
            if poly.is_empty() {
                let Some(other) = self.disks.iter().find(|d| d.obstacle == i) else { continue };
                if g::dist(c, other.c) <= r + other.r + tol {
                    return false;
                }
            } else if g::point_in_polygon(c, poly) || g::distance_to_polygon_boundary(c, poly) <= r + tol {
                return false;
            }
        }
        true
    }

    /// Whether the arc of disk k from angle a0 through the signed angle
    /// delta avoids every other obstacle's interior and stays in the boundary.
    fn arc_free(&self, k: usize, a0: f64, delta: f64) -> bool {
        if self.disks[k].clear {
            return true;
        }
        let Disk { c, r, .. } = self.disks[k];
        let n = (delta.abs() / 1e-3).ceil().max(1.0) as usize;
        (0..=n).all(|i| self.node_ok(on_circle(c, r, a0 + delta * i as f64 / n as f64), Some(self.disks[k].obstacle)))
    }

    fn tangent_point_ok(&self, k: usize, p: Point) -> bool {
        self.disks[k].clear || self.node_ok(p, Some(self.disks[k].obstacle))
    }

    /// Whether p is in the closed boundary and not inside any obstacle other
    /// than `skip` by more than tol.
    fn node_ok(&self, p: Point, skip: Option<usize>) -> bool {
        let tol = self.tol;
        if !g::point_in_polygon(p, &self.boundary) && g::distance_to_polygon_boundary(p, &self.boundary) > tol {
            return false;
        }
        for (i, b) in self.bboxes.iter().enumerate() {
            if Some(i) == skip || p[0] < b[0] - tol || p[0] > b[2] + tol || p[1] < b[1] - tol || p[1] > b[3] + tol {
                continue;
            }
            let inside = if self.polygons[i].is_empty() {
                let d = self.disks.iter().find(|d| d.obstacle == i).map_or(f64::INFINITY, |d| g::dist(p, d.c) - d.r);
                d < -tol
            } else {
                let poly = &self.polygons[i];
                g::point_in_polygon(p, poly) && g::distance_to_polygon_boundary(p, poly) > tol
            };
            if inside {
                return false;
            }
        }
        true
    }

    /// The vertex nodes that may be visible from p, ascending, into `out`:
    /// every vertex v with `visible(p, v)` is among them (the others are
    /// only pruned by the caller's own tests). The occlusion sweep walks
    /// the cells of the index in square rings round p's cell; each edge of
    /// a cell it enters shadows the angular bins (`BINS` round p) that it
    /// crosses ([`shadow`]); a cell is skipped when every bin of its angular
    /// range is shadowed nearer than the cell, and the sweep ends at a ring
    /// with no cell left. A vertex is kept unless its bin is shadowed nearer
    /// than it.
    ///
    /// Why a pruned v is invisible: its bin was shadowed by an edge cd with
    /// p more than m (= 1e3 tol) from cd's line, the direction pv at least
    /// δ = 2m / min(|pc|, |pd|) inside the angle cpd, so c and d are about
    /// 2m from the line pv and the ray pv crosses cd at a point x with
    /// |px| ≤ r (the bin's farthest crossing); and |pv| > 1.002 r + m, so v lies beyond
    /// cd's line by at least (|pv| − |px|)·m/|px| > 2 tol. The segment pv
    /// then crosses cd transversally with all four endpoints more than tol
    /// from the other's line, which [`contact`] (and so `visible`) calls
    /// blocked. A skipped cell's vertices are pruned the same way (their
    /// bins are shadowed nearer than the cell, inflated by m); its edges
    /// only shadow nothing, which prunes less, never wrongly.
    fn candidates(&self, p: Point, s: &mut Scratch, out: &mut Vec<u32>) {
        out.clear();
        let ix = &self.index;
        let m = ix.margin;
        s.bins.iter_mut().for_each(|b| *b = f64::INFINITY);
        s.seen_generation = s.seen_generation.wrapping_add(1);
        if s.seen_generation == 0 {
            s.seen.iter_mut().for_each(|x| *x = 0);
            s.seen_generation = 1;
        }
        let (nx, ny) = (ix.nx as i64, ix.ny as i64);
        let (ci, cj) = (ix.col(p[0]) as i64, ix.row(p[1]) as i64);
        let rings = ci.max(nx - 1 - ci).max(cj).max(ny - 1 - cj);
        let Scratch { seen, seen_generation, bins, .. } = s;
        for k in 0..=rings {
            let mut open = false;
            for j in (cj - k).max(0)..=(cj + k).min(ny - 1) {
                let whole_row = j == cj - k || j == cj + k;
                let step = if whole_row || k == 0 { 1 } else { 2 * k };
                let mut i = ci - k;
                while i <= ci + k {
                    if i >= 0 && i < nx && !self.hidden(p, i as usize, j as usize, bins) {
                        open = true;
                        let cell = j as usize * ix.nx + i as usize;
                        out.extend_from_slice(&self.vertex_cells[cell]);
                        for &id in &ix.cells[cell] {
                            if seen[id as usize] == *seen_generation {
                                continue;
                            }
                            seen[id as usize] = *seen_generation;
                            if let Item::Edge { a: c, b: d, .. } = &ix.items[id as usize] {
                                shadow(p, *c, *d, m, bins);
                            }
                        }
                    }
                    i += step;
                }
            }
            if !open {
                break;
            }
        }
        out.retain(|&v| {
            let q = g::sub(self.vertices[v as usize].p, p);
            let d2 = g::dot(q, q);
            d2 == 0.0 || d2 <= bins[bin_of(q)]
        });
        out.sort_unstable();
    }

    /// Whether cell (i, j) of the index, inflated by the margin, is shadowed
    /// from p: p is outside it and every bin of its angular range (taken
    /// from its corners) is shadowed nearer than the cell's nearest point.
    fn hidden(&self, p: Point, i: usize, j: usize, bins: &[f64]) -> bool {
        let ix = &self.index;
        let m = ix.margin;
        let (x0, y0) = (ix.x0 + i as f64 * ix.cell - m - p[0], ix.y0 + j as f64 * ix.cell - m - p[1]);
        let (x1, y1) = (x0 + ix.cell + 2.0 * m, y0 + ix.cell + 2.0 * m);
        let (dx, dy) = (x0.max(-x1).max(0.0), y0.max(-y1).max(0.0));
        let near2 = dx * dx + dy * dy;
        if near2 <= m * m {
            return false;
        }
        let centre = pseudo([(x0 + x1) / 2.0, (y0 + y1) / 2.0]);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for q in [[x0, y0], [x1, y0], [x1, y1], [x0, y1]] {
            let a = wrap(pseudo(q) - centre);
            lo = lo.min(a);
            hi = hi.max(a);
        }
        // (centre + lo ≥ −4: the cast floors.)
        let (first, last) = (((centre + lo + 8.0) / BIN) as usize, ((centre + hi + 8.0) / BIN) as usize);
        (first..=last).all(|b| bins[b % BINS] < near2)
    }

    /// Whether the closed segment ab lies in the closure of the free space
    /// (the module doc's test), for a and b in that closure.
    fn visible(&self, a: Point, b: Point, s: &mut Scratch) -> bool {
        let tol = self.tol;
        let le = g::dist(a, b);
        if le <= tol {
            return true;
        }
        s.generation = s.generation.wrapping_add(1);
        if s.generation == 0 {
            s.stamp.iter_mut().for_each(|x| *x = 0);
            s.generation = 1;
        }
        s.touches.clear();
        let mut params = Vec::with_capacity(4);
        let items = &self.index.items;
        let Scratch { stamp, generation, touches, .. } = s;
        let clear = self.index.visit_cells(a, b, |cell| {
            for &id in &self.index.cells[cell] {
                if stamp[id as usize] == *generation {
                    continue;
                }
                stamp[id as usize] = *generation;
                match &items[id as usize] {
                    Item::Disk { c, r } => {
                        if g::point_segment_distance(*c, a, b) < r - tol {
                            return false;
                        }
                    }
                    Item::Edge { owner, a: c, b: d } => {
                        params.clear();
                        if contact(a, b, le, *c, *d, tol, &mut params) {
                            return false;
                        }
                        touches.extend(params.iter().map(|&t| (*owner, t)));
                    }
                }
            }
            true
        });
        if !clear {
            return false;
        }
        if touches.is_empty() {
            return true;
        }
        touches.sort_by(|x, y| x.0.cmp(&y.0).then(x.1.total_cmp(&y.1)));
        let mut start = 0;
        while start < touches.len() {
            let owner = touches[start].0;
            let end = start + touches[start..].iter().take_while(|t| t.0 == owner).count();
            let poly: &[Point] = if owner == NONE { &self.boundary } else { &self.polygons[owner as usize] };
            let cuts = std::iter::once(0.0).chain(touches[start..end].iter().map(|t| t.1)).chain(std::iter::once(1.0));
            let mut prev = 0.0;
            for t in cuts {
                if (t - prev) * le > tol {
                    let m = (prev + t) / 2.0;
                    let mid = [a[0] + m * (b[0] - a[0]), a[1] + m * (b[1] - a[1])];
                    let inside = g::point_in_polygon(mid, poly);
                    if inside == (owner != NONE) && g::distance_to_polygon_boundary(mid, poly) > tol {
                        return false;
                    }
                }
                prev = t;
            }
            start = end;
        }
        true
    }

    /// The shortest path from start to goal. Err when either is not a point
    /// of the open free space, or the graph was built for another workspace;
    /// Ok(None) when no path exists (only possible for a hand-built
    /// workspace whose obstacles cut the room, see the module doc).
    pub fn shortest(&self, ws: &Workspace, start: Point, goal: Point) -> Result<Option<Shortest>, String> {
        if ws.boundary != self.boundary || ws.obstacles.len() != self.polygons.len() {
            return Err(format!("the visibility graph was built for another workspace than `{}`", ws.name));
        }
        if let Some(why) = ws.why_not_free(start) {
            return Err(format!("start {start:?} {why}"));
        }
        if let Some(why) = ws.why_not_free(goal) {
            return Err(format!("goal {goal:?} {why}"));
        }
        let tol = self.tol;
        let mut scratch = Scratch::new(self.index.items.len());
        if self.visible(start, goal, &mut scratch) {
            return Ok(Some(Shortest {
                length: g::dist(start, goal),
                path: vec![start, goal],
                contact: start != goal && !ws.segment_is_free(start, goal),
            }));
        }

        // The overlay: start, goal and their tangent points, after the base nodes.
        let n0 = self.pos.len();
        let mut pos = vec![start, goal];
        let mut extra: Vec<Vec<Edge>> = vec![Vec::new(); n0 + 2];
        let mut pending: Vec<Vec<(f64, u32)>> = vec![Vec::new(); self.disks.len()];
        let link = |extra: &mut Vec<Vec<Edge>>, i: usize, j: usize, len: f64| {
            extra[i].push(Edge::segment(j, len));
            extra[j].push(Edge::segment(i, len));
        };
        let mut cand = Vec::new();
        for (id, p) in [(n0, start), (n0 + 1, goal)] {
            self.candidates(p, &mut scratch, &mut cand);
            for &j in &cand {
                let v = &self.vertices[j as usize];
                if tangent_at(v, g::sub(p, v.p), tol) && self.visible(p, v.p, &mut scratch) {
                    link(&mut extra, id, j as usize, g::dist(p, v.p));
                }
            }
            for (k, d) in self.disks.iter().enumerate() {
                for (th, t) in point_tangents(p, d.c, d.r).into_iter().flatten() {
                    if self.tangent_point_ok(k, t) && self.visible(p, t, &mut scratch) {
                        let n = n0 + pos.len();
                        pos.push(t);
                        extra.push(Vec::new());
                        pending[k].push((angle_of(unit(th)), n as u32));
                        link(&mut extra, id, n, g::dist(p, t));
                    }
                }
            }
        }
        for (k, new) in pending.iter().enumerate() {
            if new.is_empty() {
                continue;
            }
            let mut list = self.on_disk[k].clone();
            list.extend_from_slice(new);
            list.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            for (from, to, a0, delta) in self.consecutive_arcs(k, &list, |u, v| u as usize >= n0 || v as usize >= n0) {
                let (ea, eb) = self.arc_edges(k, from, to, a0, delta);
                extra[from as usize].push(ea);
                extra[to as usize].push(eb);
            }
        }

        let total = n0 + pos.len();
        let position = |i: usize| if i < n0 { self.pos[i] } else { pos[i - n0] };
        // A* with the straight-line distance to the goal, a consistent
        // heuristic (every edge, segment or arc, is at least as long as its
        // chord), so the goal's first pop is its shortest distance.
        let mut dist = vec![f64::INFINITY; total];
        let mut done = vec![false; total];
        let mut back: Vec<Option<(u32, Edge)>> = vec![None; total];
        let mut heap = BinaryHeap::new();
        let (s, t) = (n0, n0 + 1);
        dist[s] = 0.0;
        heap.push(Queued(g::dist(start, goal), s as u32));
        while let Some(Queued(_, u)) = heap.pop() {
            let u = u as usize;
            if done[u] {
                continue;
            }
            done[u] = true;
            if u == t {
                break;
            }
            let d = dist[u];
            let base = if u < n0 { &self.adj[u][..] } else { &[][..] };
            for e in base.iter().chain(extra[u].iter()) {
                let nd = d + e.len;
                let v = e.to as usize;
                if nd < dist[v] && !done[v] {
                    dist[v] = nd;
                    back[v] = Some((u as u32, *e));
                    heap.push(Queued(nd + g::dist(position(v), goal), e.to));
                }
            }
        }
        if !dist[t].is_finite() {
            return Ok(None);
        }
        let mut hops = Vec::new();
        let mut v = t;
        while let Some((u, e)) = back[v] {
            hops.push(e);
            v = u as usize;
        }
        hops.reverse();
        let mut path = vec![start];
        for e in hops {
            if e.disk != NONE {
                let Disk { c, r, .. } = self.disks[e.disk as usize];
                sample_arc(c, r, e.from_angle, e.delta, &mut path);
            }
            path.push(position(e.to as usize));
        }
        Ok(Some(Shortest { length: dist[t], path, contact: true }))
    }
}

/// Pushes the interior samples of the arc of (c, r) from angle a0 through
/// the signed angle delta (the module doc's pushed-out midpoints).
fn sample_arc(c: Point, r: f64, a0: f64, delta: f64, out: &mut Vec<Point>) {
    if delta == 0.0 {
        return;
    }
    let step_max = 2.0 * (1.0 / (1.0 + ARC_SAGITTA)).acos();
    let m = (delta.abs() / step_max).ceil().max(1.0) as usize;
    let step = delta / m as f64;
    let radius = r / (step / 2.0).cos();
    for i in 0..m {
        out.push(on_circle(c, radius, a0 + step * (i as f64 + 0.5)));
    }
}

/// The shortest path from start to goal in ws: [`VisibilityGraph::build`]
/// then [`VisibilityGraph::shortest`].
pub fn shortest_path(ws: &Workspace, start: Point, goal: Point) -> Result<Option<Shortest>, String> {
    VisibilityGraph::build(ws)?.shortest(ws, start, goal)
}

#[cfg(test)]
mod tests {
    use super::*;
    use hapf_proto::fixtures;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::f64::consts::PI;

    fn room(boundary: Vec<Point>, obstacles: Vec<Obstacle>) -> Workspace {
        Workspace::new("t".into(), boundary, obstacles, "test").unwrap()
    }

    fn square_room(obstacles: Vec<Obstacle>) -> Workspace {
        room(vec![[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]], obstacles)
    }

    /// The kept graph serves every goal of its workspace with the fresh
    /// graph's answers bit for bit, and another workspace builds its own.
    #[test]
    fn the_shared_graph_is_reused_per_workspace_and_answers_as_a_fresh_one() {
        let ws = fixtures::thesis_workspace();
        let other = square_room(vec![Obstacle::Disk { center: [0.0, 0.0], radius: 1.0 }]);
        VisibilityGraph::release_shared();
        let (a, b) = (VisibilityGraph::shared(&ws).unwrap(), VisibilityGraph::shared(&ws).unwrap());
        assert!(Arc::ptr_eq(&a, &b), "the same workspace reuses the kept graph");
        assert!(VisibilityGraph::kept_bytes() >= a.approx_bytes() && a.approx_bytes() > 0);
        let fresh = VisibilityGraph::build(&ws).unwrap();
        for goal in [[1.0, 1.0], [-4.0, 4.0], [4.5, 0.0]] {
            for start in fixtures::THESIS_STARTS {
                let (x, y) = (a.shortest(&ws, start, goal).unwrap().unwrap(), fresh.shortest(&ws, start, goal).unwrap().unwrap());
                assert_eq!(x.length.to_bits(), y.length.to_bits(), "{start:?} -> {goal:?}");
                assert_eq!(x.path, y.path);
            }
        }
        let c = VisibilityGraph::shared(&other).unwrap();
        assert!(!Arc::ptr_eq(&a, &c), "another workspace builds its own");
        VisibilityGraph::release_shared();
        assert_eq!(VisibilityGraph::kept_bytes(), 0);
    }

    fn disk(c: Point, r: f64) -> Obstacle {
        Obstacle::Disk { center: c, radius: r }
    }

    fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Obstacle {
        Obstacle::Polygon { vertices: vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]] }
    }

    fn solve(ws: &Workspace, s: Point, t: Point) -> Shortest {
        let r = shortest_path(ws, s, t).unwrap().expect("a path exists");
        check_path(ws, s, t, &r);
        r
    }

    fn polyline_length(p: &[Point]) -> f64 {
        p.windows(2).map(|w| g::dist(w[0], w[1])).sum()
    }

    /// The returned path runs from s to t, stays free (every sample and every
    /// piece between samples at clearance ≥ −1e-9), and its polyline is as
    /// long as `length` to 1e-4 relative (never shorter).
    fn check_path(ws: &Workspace, s: Point, t: Point, r: &Shortest) {
        assert_eq!(r.path.first(), Some(&s));
        assert_eq!(r.path.last(), Some(&t));
        for p in &r.path {
            assert!(ws.clearance(*p) >= -1e-9, "sample {p:?} at clearance {}", ws.clearance(*p));
        }
        assert!(ws.path_clearance(&r.path) >= -1e-9, "path clearance {}", ws.path_clearance(&r.path));
        let l = polyline_length(&r.path);
        assert!(l >= r.length * (1.0 - 1e-12) && l <= r.length * (1.0 + 1e-4), "polyline {l} vs length {}", r.length);
    }

    #[test]
    fn visibility_straight_line_when_free() {
        let ws = square_room(vec![disk([0.0, 2.0], 1.0)]);
        let (s, t) = ([-3.0, -1.0], [4.0, 0.5]);
        let r = solve(&ws, s, t);
        assert_eq!(r.length, g::dist(s, t));
        assert!(!r.contact);
        assert_eq!(r.path, vec![s, t]);
    }

    #[test]
    fn visibility_one_disk_is_two_tangents_and_an_arc() {
        let (r0, d) = (1.0, 3.0);
        let ws = square_room(vec![disk([0.0, 0.0], r0)]);
        let r = solve(&ws, [-d, 0.0], [d, 0.0]);
        // Tangent length sqrt(d² − r²) on each side; each tangent point is
        // acos(r/d) from its endpoint's direction, which are π apart.
        let exact = 2.0 * (d * d - r0 * r0).sqrt() + r0 * (PI - 2.0 * (r0 / d).acos());
        assert!((r.length - exact).abs() <= 1e-9 * exact, "{} vs {exact}", r.length);
        assert!(r.contact);
    }

    /// The tangent from circle 1 (radius r1, going round it with orientation
    /// s1: +1 counter-clockwise) to circle 2 (r2, s2); radius 0 is a point.
    /// With m the unit normal to the right of the direction w, the tangent
    /// points are c + r s m and (c2 − c1)·m = r1 s1 − r2 s2.
    fn tangent(c1: Point, r1: f64, s1: f64, c2: Point, r2: f64, s2: f64) -> Option<(Point, Point)> {
        let dv = g::sub(c2, c1);
        let d = g::norm(dv);
        let k = (r1 * s1 - r2 * s2) / d;
        if k.abs() > 1.0 {
            return None;
        }
        let phi = dv[1].atan2(dv[0]);
        for psi in [phi + k.acos(), phi - k.acos()] {
            let m = [psi.cos(), psi.sin()];
            let w = [-m[1], m[0]];
            let p1 = [c1[0] + r1 * s1 * m[0], c1[1] + r1 * s1 * m[1]];
            let p2 = [c2[0] + r2 * s2 * m[0], c2[1] + r2 * s2 * m[1]];
            if g::dot(g::sub(p2, p1), w) > 0.0 {
                return Some((p1, p2));
            }
        }
        None
    }

    /// The length of the path start → tangent → (arc, tangent)* → goal around
    /// the disks `seq` (index, orientation), when every segment keeps out of
    /// every disk's interior (to 1e-9) and inside the square [-5, 5]².
    fn candidate(disks: &[(Point, f64)], seq: &[(usize, f64)], s: Point, t: Point) -> Option<f64> {
        let mut circles = vec![(s, 0.0, 1.0)];
        circles.extend(seq.iter().map(|&(i, o)| (disks[i].0, disks[i].1, o)));
        circles.push((t, 0.0, 1.0));
        let mut segs = Vec::new();
        for w in circles.windows(2) {
            segs.push(tangent(w[0].0, w[0].1, w[0].2, w[1].0, w[1].1, w[1].2)?);
        }
        let mut len = 0.0;
        for &(a, b) in &segs {
            for &(c, r) in disks {
                if g::point_segment_distance(c, a, b) < r - 1e-9 {
                    return None;
                }
            }
            if a.iter().chain(b.iter()).any(|x| x.abs() > 5.0) {
                return None;
            }
            len += g::dist(a, b);
        }
        for (i, &(_, r, o)) in circles.iter().enumerate().skip(1).take(seq.len()) {
            let c = circles[i].0;
            let th_in = angle_of(g::sub(segs[i - 1].1, c));
            let th_out = angle_of(g::sub(segs[i].0, c));
            len += r * (o * (th_out - th_in)).rem_euclid(TAU);
        }
        Some(len)
    }

    /// The shortest of the straight segment and every tangent-and-arc path
    /// round a sequence of distinct disks, each either way round.
    fn brute_force(ws: &Workspace, disks: &[(Point, f64)], s: Point, t: Point) -> f64 {
        let mut best = if ws.segment_is_free(s, t) { g::dist(s, t) } else { f64::INFINITY };
        let mut seqs: Vec<Vec<(usize, f64)>> = vec![vec![]];
        for _ in 0..disks.len() {
            let mut next = Vec::new();
            for q in &seqs {
                for i in (0..disks.len()).filter(|i| q.iter().all(|e| e.0 != *i)) {
                    for o in [-1.0, 1.0] {
                        let mut q2 = q.clone();
                        q2.push((i, o));
                        next.push(q2);
                    }
                }
            }
            for q in &next {
                if let Some(l) = candidate(disks, q, s, t) {
                    best = best.min(l);
                }
            }
            seqs = next;
        }
        best
    }

    fn disks_of(ws: &Workspace) -> Vec<(Point, f64)> {
        ws.obstacles
            .iter()
            .map(|o| match o {
                Obstacle::Disk { center, radius } => (*center, *radius),
                _ => unreachable!("disks only"),
            })
            .collect()
    }

    /// Among disjoint disks in a convex room the optimum is one of the brute
    /// force's sequences, so the lengths agree (to 1e-9) both ways.
    fn assert_matches_brute_force(ws: &Workspace, graph: &VisibilityGraph, s: Point, t: Point) {
        let best = brute_force(ws, &disks_of(ws), s, t);
        let r = graph.shortest(ws, s, t).unwrap().unwrap();
        check_path(ws, s, t, &r);
        assert!(r.length >= g::dist(s, t) - 1e-12);
        assert!(r.length <= best + 1e-9, "{s:?} → {t:?}: {} > brute force {best}", r.length);
        assert!(r.length >= best - 1e-9, "{s:?} → {t:?}: {} < brute force {best}", r.length);
    }

    #[test]
    fn visibility_thesis_starts_match_brute_force_over_tangent_sequences() {
        let ws = fixtures::thesis_workspace();
        assert_eq!(disks_of(&ws).len(), 3);
        let graph = VisibilityGraph::build(&ws).unwrap();
        for start in fixtures::THESIS_STARTS {
            assert_matches_brute_force(&ws, &graph, start, fixtures::THESIS_GOAL);
        }
    }

    #[test]
    fn visibility_random_disk_rooms_match_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(31);
        let mut inner = 0;
        for _ in 0..30 {
            let mut disks: Vec<Obstacle> = Vec::new();
            while disks.len() < 4 {
                let o = disk([rng.random_range(-3.5..3.5), rng.random_range(-3.5..3.5)], rng.random_range(0.6..1.6));
                let mut trial = disks.clone();
                trial.push(o);
                if Workspace::new("r".into(), square_room(vec![]).boundary, trial.clone(), "test").is_ok() {
                    disks = trial;
                }
            }
            let ws = square_room(disks);
            let graph = VisibilityGraph::build(&ws).unwrap();
            for _ in 0..4 {
                let mut free = || loop {
                    let p = [rng.random_range(-4.9..4.9), rng.random_range(-4.9..4.9)];
                    if ws.is_free(p) {
                        return p;
                    }
                };
                let (s, t) = (free(), free());
                assert_matches_brute_force(&ws, &graph, s, t);
                // Count paths that switch sides between two disks (an inner bitangent).
                let r = graph.shortest(&ws, s, t).unwrap().unwrap();
                // (A tangent point is collinear with its neighbours: skip zero turns.)
                let turns: Vec<f64> =
                    r.path.windows(3).map(|w| g::cross(g::sub(w[1], w[0]), g::sub(w[2], w[1]))).filter(|x| x.abs() > 1e-12).collect();
                inner += turns.windows(2).any(|w| w[0] * w[1] < 0.0) as usize;
            }
        }
        assert!(inner >= 5, "only {inner} paths used an inner bitangent");
    }

    #[test]
    fn visibility_square_obstacle_path_runs_over_two_corners() {
        let ws = square_room(vec![rect(-1.0, -1.0, 1.0, 1.0)]);
        let (s, t) = ([-3.0, 0.5], [3.0, -0.2]);
        let r = solve(&ws, s, t);
        let top = g::dist(s, [-1.0, 1.0]) + 2.0 + g::dist([1.0, 1.0], t);
        let bottom = g::dist(s, [-1.0, -1.0]) + 2.0 + g::dist([1.0, -1.0], t);
        let exact = top.min(bottom);
        assert!((r.length - exact).abs() <= 1e-9 * exact, "{} vs {exact}", r.length);
        assert!(r.path.contains(&[-1.0, 1.0]) && r.path.contains(&[1.0, 1.0]), "{:?}", r.path);
        assert!(r.contact);
        // Along the diagonal the straight line touches the square only at two
        // corners yet crosses its inside: round one far corner instead.
        let (s, t) = ([-3.0, -3.0], [3.0, 3.0]);
        let r = solve(&ws, s, t);
        let exact = 2.0 * 20f64.sqrt();
        assert!((r.length - exact).abs() <= 1e-9 * exact, "{} vs {exact}", r.length);
    }

    #[test]
    fn visibility_polygon_corner_to_disk_tangent() {
        // Start → corner (−3, 1) of the block → tangent to the disk → arc →
        // tangent to the goal (or its mirror image below).
        let (c, r0) = ([1.0, 0.0], 1.0);
        let ws = square_room(vec![rect(-3.0, -1.0, -2.0, 1.0), disk(c, r0)]);
        let (s, t, q) = ([-4.0, 0.0], [4.0, 0.0], [-3.0, 1.0]);
        let r = solve(&ws, s, t);
        let (dq, dt) = (g::dist(q, c), g::dist(t, c));
        // At the centre: the direction to q is π − atan(1/4) from the direction
        // to the goal; each tangent point lies acos(r/d) inside that angle.
        let arc = r0 * (PI - (0.25f64).atan() - (r0 / dq).acos() - (r0 / dt).acos());
        let exact = g::dist(s, q) + (dq * dq - r0 * r0).sqrt() + arc + (dt * dt - r0 * r0).sqrt();
        assert!((r.length - exact).abs() <= 1e-9 * exact, "{} vs {exact}", r.length);
        assert!(r.path.contains(&q) || r.path.contains(&[-3.0, -1.0]), "{:?}", r.path);
    }

    #[test]
    fn visibility_l_room_bends_at_its_reflex_corner() {
        let l = vec![[0.0, 0.0], [4.0, 0.0], [4.0, 2.0], [2.0, 2.0], [2.0, 4.0], [0.0, 4.0]];
        let ws = room(l, vec![]);
        let (s, t) = ([3.5, 1.5], [1.5, 3.5]);
        let r = solve(&ws, s, t);
        let exact = g::dist(s, [2.0, 2.0]) + g::dist([2.0, 2.0], t);
        assert!((r.length - exact).abs() <= 1e-9 * exact, "{} vs {exact}", r.length);
        assert_eq!(r.path, vec![s, [2.0, 2.0], t]);
    }

    #[test]
    fn visibility_u_room_runs_along_the_inner_wall() {
        let u = vec![[0.0, 0.0], [5.0, 0.0], [5.0, 4.0], [4.0, 4.0], [4.0, 1.0], [1.0, 1.0], [1.0, 4.0], [0.0, 4.0]];
        let ws = room(u, vec![]);
        let (s, t) = ([4.5, 3.5], [0.5, 3.5]);
        let r = solve(&ws, s, t);
        let exact = 2.0 * (0.25f64 + 6.25).sqrt() + 3.0;
        assert!((r.length - exact).abs() <= 1e-9 * exact, "{} vs {exact}", r.length);
        assert_eq!(r.path, vec![s, [4.0, 1.0], [1.0, 1.0], t]);
    }

    /// Length of a shortest path on the 8-connected grid of spacing h over
    /// [-5, 5]² through nodes of clearance > h (so every grid edge is free),
    /// the start and goal joined to free-visible nodes within 2h. Any such
    /// path is a free polyline, so its length bounds the optimum from above.
    fn grid_length(ws: &Workspace, s: Point, t: Point, h: f64) -> Option<f64> {
        let n = (10.0 / h).round() as usize + 1;
        let at = |i: usize, j: usize| [-5.0 + i as f64 * h, -5.0 + j as f64 * h];
        let ok: Vec<bool> = (0..n * n).map(|k| ws.clearance(at(k % n, k / n)) > h).collect();
        let total = n * n + 2;
        let mut dist = vec![f64::INFINITY; total];
        let near = |p: Point| {
            let (i0, j0) = (((p[0] + 5.0) / h) as isize, ((p[1] + 5.0) / h) as isize);
            let mut v = Vec::new();
            for j in j0 - 2..=j0 + 3 {
                for i in i0 - 2..=i0 + 3 {
                    if i >= 0 && j >= 0 && (i as usize) < n && (j as usize) < n {
                        let k = j as usize * n + i as usize;
                        let q = at(i as usize, j as usize);
                        if ok[k] && ws.segment_is_free(p, q) {
                            v.push((k, g::dist(p, q)));
                        }
                    }
                }
            }
            v
        };
        let goal_links = near(t);
        let mut heap = BinaryHeap::new();
        for (k, d) in near(s) {
            dist[k] = d;
            heap.push(Queued(d, k as u32));
        }
        let goal = n * n + 1;
        while let Some(Queued(d, u)) = heap.pop() {
            let u = u as usize;
            if d > dist[u] || u == goal {
                if u == goal {
                    break;
                }
                continue;
            }
            let (i, j) = ((u % n) as isize, (u / n) as isize);
            let mut push = |v: usize, nd: f64, heap: &mut BinaryHeap<Queued>| {
                if nd < dist[v] {
                    dist[v] = nd;
                    heap.push(Queued(nd, v as u32));
                }
            };
            for (di, dj) in [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)] {
                let (a, b) = (i + di, j + dj);
                if a >= 0 && b >= 0 && (a as usize) < n && (b as usize) < n {
                    let v = b as usize * n + a as usize;
                    if ok[v] {
                        push(v, d + h * ((di * di + dj * dj) as f64).sqrt(), &mut heap);
                    }
                }
            }
            if let Some(&(_, l)) = goal_links.iter().find(|(k, _)| *k == u) {
                push(goal, d + l, &mut heap);
            }
        }
        dist[goal].is_finite().then_some(dist[goal])
    }

    /// Obstacles that Workspace::new accepts, added one at a time.
    fn random_workspace(rng: &mut ChaCha8Rng) -> Workspace {
        let mut obstacles = Vec::new();
        let want = rng.random_range(6..12);
        for _ in 0..500 {
            if obstacles.len() == want {
                break;
            }
            let c = [rng.random_range(-4.0..4.0), rng.random_range(-4.0..4.0)];
            let o = if rng.random_bool(0.5) {
                disk(c, rng.random_range(0.3..1.2))
            } else {
                let (k, rad, rot) = (rng.random_range(3..7), rng.random_range(0.4..1.3), rng.random_range(0.0..TAU));
                Obstacle::Polygon { vertices: (0..k).map(|i| on_circle(c, rad, rot + TAU * i as f64 / k as f64)).collect() }
            };
            let mut trial = obstacles.clone();
            trial.push(o);
            let ok = Workspace::new("r".into(), square_room(vec![]).boundary, trial.clone(), "test")
                .is_ok_and(|w| w.obstacles.iter().all(|o| o.bbox()[0] > -4.9));
            if ok {
                obstacles = trial;
            }
        }
        square_room(obstacles)
    }

    #[test]
    fn visibility_random_workspaces_beat_a_grid_path_and_stay_free() {
        let mut rng = ChaCha8Rng::seed_from_u64(30);
        let (mut compared, mut bent) = (0, 0);
        for case in 0..20 {
            let ws = random_workspace(&mut rng);
            let graph = VisibilityGraph::build(&ws).unwrap();
            // The start on the left, the goal on the right, so most paths bend.
            let mut free = |x0: f64, x1: f64| loop {
                let p = [rng.random_range(x0..x1), rng.random_range(-4.8..4.8)];
                if ws.clearance(p) > 0.15 {
                    return p;
                }
            };
            for _ in 0..3 {
                let (s, t) = (free(-4.8, -2.0), free(2.0, 4.8));
                let r = graph.shortest(&ws, s, t).unwrap().unwrap_or_else(|| panic!("case {case}: no path {s:?} → {t:?}"));
                check_path(&ws, s, t, &r);
                assert!(r.length >= g::dist(s, t) - 1e-12);
                assert_eq!(r.contact, r.path.len() > 2 || !ws.segment_is_free(s, t));
                if let Some(l) = grid_length(&ws, s, t, 0.05) {
                    assert!(r.length <= l + 1e-9, "case {case} {s:?} → {t:?}: {} > grid {l}", r.length);
                    compared += 1;
                    bent += (r.path.len() > 2) as usize;
                }
            }
        }
        assert!(compared >= 50 && bent >= 30, "only {compared} grid comparisons, {bent} of them bent");
    }

    #[test]
    fn visibility_bad_endpoints_are_errors_and_a_cut_room_is_unreached() {
        let ws = fixtures::thesis_workspace();
        let graph = VisibilityGraph::build(&ws).unwrap();
        let e = graph.shortest(&ws, [-2.0, 0.5], [1.0, 1.0]).unwrap_err();
        assert!(e.starts_with("start") && e.contains("obstacle"), "{e}");
        let e = graph.shortest(&ws, [0.0, 0.0], [6.0, 0.0]).unwrap_err();
        assert!(e.starts_with("goal") && e.contains("bounds"), "{e}");
        assert!(graph.shortest(&ws, [f64::NAN, 0.0], [1.0, 1.0]).is_err());
        assert!(graph.shortest(&ws, [0.0, 0.0], [-1.0, 0.5]).is_err(), "a point on a disk's circle is not free");
        let other = square_room(vec![]);
        assert!(graph.shortest(&other, [0.0, 0.0], [1.0, 1.0]).is_err());

        // A wall across the room, overlapping the boundary (only possible by
        // hand: validation forbids it), closes off the top half.
        let wall = Workspace {
            name: "cut".into(),
            boundary: vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]],
            obstacles: vec![rect(-1.0, 4.5, 11.0, 5.5), disk([5.0, 2.0], 1.0)],
        };
        assert_eq!(shortest_path(&wall, [2.0, 2.0], [8.0, 8.0]).unwrap(), None);
        let r = shortest_path(&wall, [2.0, 2.0], [8.0, 2.5]).unwrap().unwrap();
        assert!(r.contact && r.length > 6.0);
    }
}

#[cfg(test)]
mod timing {
    use super::*;
    use rand::{Rng, SeedableRng};
    use std::time::Instant;

    /// `count` axis-aligned unit squares in the square [0, side]², pairwise at
    /// least 0.2 m apart (bounding boxes) and 0.2 m from the walls.
    fn random_squares(seed: u64, side: f64, count: usize) -> Workspace {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut corners: Vec<Point> = Vec::new();
        while corners.len() < count {
            let p = [rng.random_range(0.2..side - 1.2), rng.random_range(0.2..side - 1.2)];
            if corners.iter().all(|q| (p[0] - q[0]).abs() >= 1.2 || (p[1] - q[1]).abs() >= 1.2) {
                corners.push(p);
            }
        }
        let obstacles =
            corners.iter().map(|&[x, y]| Obstacle::Polygon { vertices: vec![[x, y], [x + 1.0, y], [x + 1.0, y + 1.0], [x, y + 1.0]] }).collect();
        Workspace::new("squares".into(), vec![[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]], obstacles, "timing").unwrap()
    }

    fn measure(ws: &Workspace, seed: u64) {
        let t0 = Instant::now();
        let graph = VisibilityGraph::build(ws).unwrap();
        let build = t0.elapsed().as_secs_f64();
        let (nodes, edges) = graph.size();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let [x0, y0, x1, y1] = ws.bbox();
        let mut free = || loop {
            let p = [rng.random_range(x0..x1), rng.random_range(y0..y1)];
            if ws.is_free(p) {
                return p;
            }
        };
        let queries = 20;
        let pairs: Vec<(Point, Point)> = (0..queries).map(|_| (free(), free())).collect();
        let t1 = Instant::now();
        let mut total = 0.0;
        for &(s, t) in &pairs {
            total += graph.shortest(ws, s, t).unwrap().unwrap().length;
        }
        let query = t1.elapsed().as_secs_f64() / queries as f64;
        println!(
            "{}: {} obstacles, {nodes} nodes, {edges} directed edges: build {:.1} ms, query {:.2} ms (mean of {queries}, mean length {:.2} m)",
            ws.name,
            ws.obstacles.len(),
            build * 1e3,
            query * 1e3,
            total / queries as f64
        );
    }

    /// The figures of the module doc: `cargo test --release -p
    /// hapf-algorithms --lib visibility::timing -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn timings() {
        let disks = hapf_proto::fixtures::random_disk_field(7, 60.0, 70, 0.1).unwrap();
        measure(&disks, 1);
        measure(&random_squares(7, 60.0, 300), 2);
        measure(&random_squares(7, 110.0, 1000), 3);
    }
}

/// The occlusion sweep's pruning against the exhaustive test: from every
/// vertex of 200 random unit squares, every vertex that `visible` accepts
/// is a candidate (and a failure names the edge whose shadow pruned it).
#[cfg(test)]
mod sweep_tests {
    use super::*;
    #[test]
    fn visibility_candidates_hold_every_visible_vertex() {
        let mut corners: Vec<Point> = Vec::new();
        let mut x = 7u64;
        let mut r = || { x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407); ((x >> 11) as f64) / ((1u64 << 53) as f64) };
        while corners.len() < 200 {
            let p = [0.2 + r() * 38.6, 0.2 + r() * 38.6];
            if corners.iter().all(|q| (p[0] - q[0]).abs() >= 1.2 || (p[1] - q[1]).abs() >= 1.2) { corners.push(p); }
        }
        let obstacles = corners.iter().map(|&[x, y]| Obstacle::Polygon { vertices: vec![[x, y], [x + 1.0, y], [x + 1.0, y + 1.0], [x, y + 1.0]] }).collect();
        let ws = Workspace::new("sq".into(), vec![[0.0, 0.0], [40.0, 0.0], [40.0, 40.0], [0.0, 40.0]], obstacles, "t").unwrap();
        let gr = VisibilityGraph::build(&ws).unwrap();
        let mut s = Scratch::new(gr.index.items.len());
        let mut cand = Vec::new();
        for i in 0..gr.vertices.len() {
            let p = gr.vertices[i].p;
            gr.candidates(p, &mut s, &mut cand);
            for j in 0..gr.vertices.len() {
                if gr.visible(p, gr.vertices[j].p, &mut s) && !cand.contains(&(j as u32)) {
                    let q = gr.vertices[j].p;
                    // Which edge shadows it?
                    for it in &gr.index.items {
                        if let Item::Edge { a: c, b: d, .. } = it {
                            let mut bins = vec![f64::INFINITY; BINS];
                            shadow(p, *c, *d, gr.index.margin, &mut bins);
                            let v = g::sub(q, p);
                            if g::dot(v, v) > bins[bin_of(v)] {
                                panic!("{p:?} -> {q:?} visible but shadowed by {c:?} {d:?}: bin {} reach² {} d² {}", bin_of(v), bins[bin_of(v)], g::dot(v, v));
                            }
                        }
                    }
                    panic!("{p:?} -> {q:?} visible, not a candidate, no single shadow");
                }
            }
        }
    }
}
