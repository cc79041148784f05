//! A sample graph in the free space: k-nearest-neighbour edges between
//! points, each edge checked by the workspace's validity checker and costed
//! by the common functional along its segment, and a Dijkstra from one
//! source (DESIGN.md sections 8, 9 and 15).
//!
//! Two methods stand on it:
//! - `prm_star` ([`super::prm_star`]): the milestones and the goal, joined as
//!   OMPL's PRMstar joins them ([`SampleGraph::incremental`]: each point, in
//!   order, to its k(i + 1) nearest predecessors);
//! - `roadmap` ([`crate::box_projection::roadmap`]): the training samples and the
//!   goal, each joined to its k nearest among all ([`SampleGraph::symmetric`]).
//!
//! Both need the value V(v) = min over free paths from v to the source of
//! Σ J(edge), the cost-to-go of the deterministic shortest-path problem on
//! the graph (value iteration on a deterministic MDP is a Dijkstra).
//!
//! **Lazy edges.** An edge's free/blocked state and exact cost are computed
//! only when the Dijkstra needs them, and cached: relaxing u → v first
//! compares V(u) + a lower bound on J(u, v)
//! ([`Functional::segment_lower_bound`]) with V(v), then the exact J, and
//! checks the segment only when it would improve V(v). A blocked edge never
//! improves anything and a bound that loses implies the exact cost loses,
//! so every update is the one the eager Dijkstra (every edge checked and
//! costed first) makes: the values are the same bit for bit (a test). This
//! is OMPL's delayed collision checking (as in RRT*, and as Lazy PRM*
//! does), applied where it changes no answer.
//!
//! **Connecting a new point** (RRT*'s choose-parent, PRM*'s start) is the
//! same problem: among a point q's neighbours n with known costs c(n), the
//! one minimising c(n) + J(n, q) whose segment is free.
//! [`cheapest_free_link`] solves it by branch and bound on the floors
//! c(n) + lower bound, costing and checking only a neighbour that could win.

use crate::cost::Functional;
use hapf_proto::geometry::{self as g, Point};
use hapf_proto::workspace::Workspace;
use super::neighbours::{BucketGrid, Neighbour};
use std::collections::BinaryHeap;

/// "No node": the next node of the source, and of a node the source does
/// not reach.
pub const NONE: u32 = u32::MAX;

/// One neighbour n of a new point q: its id, a lower bound on J(n, q), the
/// exact J(n, q) once needed (NaN before), and whether the segment was
/// checked (0 unknown, 1 free, -1 blocked).
#[derive(Clone, Copy)]
pub(crate) struct Near {
    pub id: u32,
    pub lower: f64,
    pub edge: f64,
    pub valid: i8,
}

/// A cost and an index, ordered so that a max-heap pops the least cost
/// first (ties by the lower index): Dijkstra's queue and the branch and
/// bound's.
#[derive(Clone, Copy, PartialEq)]
pub(crate) struct Cheapest(pub f64, pub u32);

impl Eq for Cheapest {}

impl Ord for Cheapest {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

impl PartialOrd for Cheapest {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

/// The neighbour n of `q` minimising `cost[n.id] + J(pos[n.id], q)` over
/// free segments, as (id, J(n, q), cost through n), or `best` when none
/// beats it (None without an incumbent and without a free neighbour).
///
/// Branch and bound: pop the neighbour with the least floor
/// `cost[n.id] + n.lower`; if it is below the best so far, cost its edge
/// exactly (cached in `near`) and check the segment if it would win. Once
/// the least floor left is at least the best, so is every cost left: the
/// best is the minimum. Neighbours already checked (`valid != 0`) are not
/// candidates: the caller has accounted for them in `best`. `heap` is a
/// reused buffer.
#[allow(clippy::too_many_arguments)]
pub(crate) fn cheapest_free_link<F: Functional + ?Sized>(
    ws: &Workspace,
    f: &F,
    q: Point,
    pos: &[Point],
    cost: &[f64],
    near: &mut [Near],
    mut best: Option<(u32, f64, f64)>,
    heap: &mut Vec<Cheapest>,
) -> Option<(u32, f64, f64)> {
    let mut bound = best.map_or(f64::INFINITY, |b| b.2);
    heap.clear();
    heap.extend(near.iter().enumerate().filter_map(|(i, n)| {
        let floor = cost[n.id as usize] + n.lower;
        (n.valid == 0 && floor < bound).then_some(Cheapest(floor, i as u32))
    }));
    let mut queue = BinaryHeap::from(std::mem::take(heap)); // heapified in O(len)
    while let Some(Cheapest(floor, i)) = queue.pop() {
        if floor >= bound {
            break;
        }
        let n = &mut near[i as usize];
        let p = pos[n.id as usize];
        if n.edge.is_nan() {
            n.edge = f.segment(p, q);
        }
        let through = cost[n.id as usize] + n.edge;
        if through < bound {
            n.valid = if ws.segment_is_free(p, q) { 1 } else { -1 };
            if n.valid == 1 {
                bound = through;
                best = Some((n.id, n.edge, through));
            }
        }
    }
    *heap = queue.into_vec();
    heap.clear();
    best
}

/// The k nearest graph points of `q` as [`Near`] candidates (nothing
/// checked or costed yet), into `near`.
pub(crate) fn near_candidates<F: Functional + ?Sized>(f: &F, q: Point, pos: &[Point], found: &[Neighbour], near: &mut Vec<Near>) {
    near.clear();
    near.extend(found.iter().map(|nb| Near { id: nb.id, lower: f.segment_lower_bound(pos[nb.id as usize], q, nb.d2.sqrt()), edge: f64::NAN, valid: 0 }));
}

/// Cost-to-go on the graph: V(v) and the next node on a cheapest path from
/// v to the source ([`NONE`] at the source and where V = +∞).
#[derive(Debug, Clone, PartialEq)]
pub struct Values {
    pub value: Vec<f64>,
    pub next: Vec<u32>,
}

/// Work done on the edges so far (for the reports and the resource model).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EdgeWork {
    /// Segments checked by the validity checker.
    pub checked: u64,
    /// Edges costed exactly.
    pub costed: u64,
}

/// Points and their candidate edges (compressed adjacency), each edge's
/// state and cost filled in lazily (module doc).
pub struct SampleGraph {
    grid: BucketGrid,
    pos: Vec<Point>,
    /// The half-edges of node i are `offsets[i]..offsets[i + 1]` of `adj`.
    offsets: Vec<u32>,
    /// (neighbour, undirected edge id) per half-edge.
    adj: Vec<(u32, u32)>,
    /// End points (a < b) of each undirected edge.
    ends: Vec<(u32, u32)>,
    /// Exact J of each edge (NaN until costed).
    cost: Vec<f64>,
    /// 0 unknown, 1 free, -1 blocked.
    state: Vec<i8>,
    work: EdgeWork,
}

/// Bytes the graph holds per point (position twice, the grid's entry, the
/// adjacency offset) and per undirected edge (two half-edges, its ends,
/// cost and state), plus the Dijkstra's per-point value, next node and
/// queue entry: the resource model's figures (`proto/src/resources.rs`).
pub const BYTES_PER_POINT: usize = 16 + 24 + 16 + 4 + 8 + 4 + 16;
pub const BYTES_PER_EDGE: usize = 2 * 8 + 8 + 8 + 1;

/// An incremental graph ([`SampleGraph::incremental`]) before its last
/// point: PRM*'s milestones, joined, without the goal.
///
/// Point i is joined to its k(i + 1) nearest among points 0..i only, so
/// the edges among these points (their ids and order too) are the same
/// whatever point comes last: adding it ([`Incremental::with_last`]) gives
/// exactly the graph [`SampleGraph::incremental`] builds from all the
/// points (a test), its edges numbered after these. The k-nearest query of
/// the last point starts from the same `hint` as it would there (the
/// previous query's k-th distance), since the order of its neighbours, so
/// of its edges, depends on it.
pub struct Incremental {
    bbox: [f64; 4],
    grid: BucketGrid,
    pos: Vec<Point>,
    ends: Vec<(u32, u32)>,
    hint: f64,
}

impl Incremental {
    /// `points`, point i (in order) joined to its `k_of(i + 1)` nearest
    /// predecessors.
    pub fn new(points: Vec<Point>, bbox: [f64; 4], k_of: impl Fn(usize) -> usize) -> Incremental {
        let mut grid = BucketGrid::new(bbox);
        let (mut found, mut hint) = (Vec::new(), f64::NAN);
        let mut ends = Vec::new();
        for (i, &p) in points.iter().enumerate() {
            grid.k_nearest(p, k_of(i + 1), &mut hint, &mut found);
            ends.extend(found.iter().map(|nb| (nb.id, i as u32)));
            grid.push(p);
        }
        Incremental { bbox, grid, pos: points, ends, hint }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Number of edges among the points.
    pub fn edges(&self) -> usize {
        self.ends.len()
    }

    /// The graph of these points.
    pub fn graph(self) -> SampleGraph {
        SampleGraph::from_edges(self.grid, self.pos, self.ends)
    }

    /// The graph of these points and `p`, joined to its `k` nearest among
    /// them (the type doc): O(points + edges), no edge checked. The point
    /// set's grid is made again by the same pushes in the same order, so it
    /// is the same grid.
    pub fn with_last(&self, p: Point, k: usize) -> SampleGraph {
        let (mut found, mut hint) = (Vec::new(), self.hint);
        self.grid.k_nearest(p, k, &mut hint, &mut found);
        let i = self.pos.len() as u32;
        let mut ends = Vec::with_capacity(self.ends.len() + found.len());
        ends.extend_from_slice(&self.ends);
        ends.extend(found.iter().map(|nb| (nb.id, i)));
        let mut pos = Vec::with_capacity(self.pos.len() + 1);
        pos.extend_from_slice(&self.pos);
        pos.push(p);
        let mut grid = BucketGrid::new(self.bbox);
        for &q in &pos {
            grid.push(q);
        }
        SampleGraph::from_edges(grid, pos, ends)
    }
}

impl SampleGraph {
    /// OMPL PRMstar's graph: point i (in order) is joined to its
    /// `k_of(i + 1)` nearest among points 0..i (the count includes the new
    /// point, as OMPL's `milestoneCount()` does once the vertex is added).
    pub fn incremental(points: Vec<Point>, bbox: [f64; 4], k_of: impl Fn(usize) -> usize) -> SampleGraph {
        Incremental::new(points, bbox, k_of).graph()
    }

    /// The symmetric k-nearest-neighbour graph: every point joined to its
    /// k nearest others (an edge when either end chose it).
    ///
    /// With `hub = Some(h)`, every point is also joined to point h (the
    /// goal, for `roadmap`: a straight move to p0 is an action wherever its
    /// segment is free, and where it is, it is the optimum: J_free is a
    /// lower bound on the value everywhere and the segment attains it).
    pub fn symmetric(points: Vec<Point>, bbox: [f64; 4], k: usize, hub: Option<u32>) -> SampleGraph {
        let mut grid = BucketGrid::new(bbox);
        for &p in &points {
            grid.push(p);
        }
        let (mut found, mut hint) = (Vec::new(), f64::NAN);
        let mut ends = Vec::with_capacity(points.len() * k);
        for (i, &p) in points.iter().enumerate() {
            let i = i as u32;
            grid.k_nearest(p, k + 1, &mut hint, &mut found);
            found.sort_unstable_by(|a, b| (a.d2.to_bits(), a.id).cmp(&(b.d2.to_bits(), b.id)));
            ends.extend(found.iter().filter(|nb| nb.id != i).take(k).map(|nb| (nb.id.min(i), nb.id.max(i))));
        }
        if let Some(h) = hub {
            ends.extend((0..points.len() as u32).filter(|&i| i != h).map(|i| (i.min(h), i.max(h))));
        }
        ends.sort_unstable();
        ends.dedup();
        SampleGraph::from_edges(grid, points, ends)
    }

    /// The compressed adjacency of undirected edges `ends` (each pair once).
    fn from_edges(grid: BucketGrid, pos: Vec<Point>, ends: Vec<(u32, u32)>) -> SampleGraph {
        let n = pos.len();
        let ends: Vec<(u32, u32)> = ends.into_iter().map(|(a, b)| (a.min(b), a.max(b))).collect();
        let mut offsets = vec![0u32; n + 1];
        for &(a, b) in &ends {
            offsets[a as usize + 1] += 1;
            offsets[b as usize + 1] += 1;
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let mut fill: Vec<u32> = offsets[..n].to_vec();
        let mut adj = vec![(0u32, 0u32); 2 * ends.len()];
        for (e, &(a, b)) in ends.iter().enumerate() {
            adj[fill[a as usize] as usize] = (b, e as u32);
            fill[a as usize] += 1;
            adj[fill[b as usize] as usize] = (a, e as u32);
            fill[b as usize] += 1;
        }
        let m = ends.len();
        SampleGraph { grid, pos, offsets, adj, ends, cost: vec![f64::NAN; m], state: vec![0; m], work: EdgeWork::default() }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Number of candidate (undirected) edges, checked or not.
    pub fn edges(&self) -> usize {
        self.ends.len()
    }

    /// The points, by id.
    pub fn points(&self) -> &[Point] {
        &self.pos
    }

    /// The edge checks and exact costs done so far.
    pub fn work(&self) -> EdgeWork {
        self.work
    }

    /// Each edge's validity as resolved so far (0 unknown, 1 free, -1
    /// blocked), by edge id.
    pub fn edge_states(&self) -> &[i8] {
        &self.state
    }

    /// Each edge's exact cost as computed so far (NaN before), by edge id.
    pub fn edge_costs(&self) -> &[f64] {
        &self.cost
    }

    /// Takes the validity of edges `0..states.len()` as already resolved
    /// (0 still unknown): they are pure functions of the edge's segment, so
    /// a known state changes no value, only the work (the lazy search and
    /// the eager one agree, module doc). With `costs`, the same for the
    /// exact costs, which must be this functional's. Not counted in
    /// [`SampleGraph::work`].
    pub fn assume_edges(&mut self, states: &[i8], costs: Option<&[f64]>) {
        self.state[..states.len()].copy_from_slice(states);
        if let Some(c) = costs {
            self.cost[..c.len()].copy_from_slice(c);
        }
    }

    /// The `k` nearest graph points of q (unordered), into `out`; `hint`
    /// as in [`BucketGrid::k_nearest`].
    pub fn k_nearest(&self, q: Point, k: usize, hint: &mut f64, out: &mut Vec<Neighbour>) {
        self.grid.k_nearest(q, k, hint, out);
    }

    /// Edge e's exact cost, computed once (from its lower end to its higher,
    /// so the value does not depend on the direction of use).
    fn edge_cost<F: Functional + ?Sized>(&mut self, f: &F, e: usize) -> f64 {
        if self.cost[e].is_nan() {
            let (a, b) = self.ends[e];
            self.cost[e] = f.segment(self.pos[a as usize], self.pos[b as usize]);
            self.work.costed += 1;
        }
        self.cost[e]
    }

    /// Whether edge e's segment is free, checked once.
    fn edge_free(&mut self, ws: &Workspace, e: usize) -> bool {
        if self.state[e] == 0 {
            let (a, b) = self.ends[e];
            self.state[e] = if ws.segment_is_free(self.pos[a as usize], self.pos[b as usize]) { 1 } else { -1 };
            self.work.checked += 1;
        }
        self.state[e] == 1
    }

    /// Checks and costs every edge (the eager roadmap; the lazy Dijkstra
    /// needs none of it and gives the same values).
    pub fn resolve_all<F: Functional + ?Sized>(&mut self, ws: &Workspace, f: &F) {
        for e in 0..self.ends.len() {
            if self.edge_free(ws, e) {
                self.edge_cost(f, e);
            }
        }
    }

    /// The free edges known so far, as segments (all of them after
    /// [`SampleGraph::resolve_all`]).
    pub fn free_segments(&self) -> Vec<[Point; 2]> {
        self.ends.iter().zip(&self.state).filter(|(_, s)| **s == 1).map(|(&(a, b), _)| [self.pos[a as usize], self.pos[b as usize]]).collect()
    }

    /// V on every point: Dijkstra from `source` over the free edges, each
    /// edge costing J along its segment, with lazy checks and costs (module
    /// doc). O(E + V log V) heap work; each edge is checked and costed at
    /// most once over the graph's life.
    pub fn values_from<F: Functional + ?Sized>(&mut self, ws: &Workspace, f: &F, source: u32) -> Values {
        self.search(ws, f, source, false)
    }

    /// The any-angle values (Theta*'s relaxation, for `roadmap` only): the
    /// same Dijkstra, but relaxing u → v also tries the straight segment
    /// from u's next node n = next(u) to v,
    ///
    ///   V(v) ← min(V(v), V(u) + J(u, v), V(n) + J(n, v)),
    ///
    /// the second only when the segment n v is free. So a node's next node
    /// need not be a graph neighbour, and a path bends only where an
    /// obstacle makes it (the graph's zig-zag along the k directions is
    /// gone). Every value is still the cost of a free polyline from v to the
    /// source (a test), so never below the optimum; the n v segments are
    /// not cached (each (u, v) relaxation tries one at most), and count in
    /// [`SampleGraph::work`]. Bounds first, as for the edges: the segment
    /// is costed only when V(n) + its lower bound could improve V(v), and
    /// checked only when its exact cost does.
    pub fn values_any_angle_from<F: Functional + ?Sized>(&mut self, ws: &Workspace, f: &F, source: u32) -> Values {
        self.search(ws, f, source, true)
    }

    fn search<F: Functional + ?Sized>(&mut self, ws: &Workspace, f: &F, source: u32, any_angle: bool) -> Values {
        let n = self.pos.len();
        let mut value = vec![f64::INFINITY; n];
        let mut next = vec![NONE; n];
        let mut done = vec![false; n];
        let mut queue = BinaryHeap::with_capacity(n);
        value[source as usize] = 0.0;
        queue.push(Cheapest(0.0, source));
        while let Some(Cheapest(d, u)) = queue.pop() {
            let u = u as usize;
            if done[u] {
                continue;
            }
            done[u] = true;
            let pu = self.pos[u];
            let parent = if any_angle { next[u] } else { NONE };
            for h in self.offsets[u] as usize..self.offsets[u + 1] as usize {
                let (v, e) = self.adj[h];
                let (v, e) = (v as usize, e as usize);
                if done[v] {
                    continue;
                }
                let pv = self.pos[v];
                if parent != NONE {
                    let (np, nv) = (self.pos[parent as usize], value[parent as usize]);
                    if nv + f.segment_lower_bound(np, pv, g::dist(np, pv)) < value[v] {
                        let through = nv + f.segment(np, pv);
                        self.work.costed += 1;
                        if through < value[v] {
                            self.work.checked += 1;
                            if ws.segment_is_free(np, pv) {
                                value[v] = through;
                                next[v] = parent;
                                queue.push(Cheapest(through, v as u32));
                            }
                        }
                    }
                }
                if self.cost[e].is_nan() && d + f.segment_lower_bound(pu, pv, g::dist(pu, pv)) >= value[v] {
                    continue;
                }
                let through = d + self.edge_cost(f, e);
                if through < value[v] && self.edge_free(ws, e) {
                    value[v] = through;
                    next[v] = u as u32;
                    queue.push(Cheapest(through, v as u32));
                }
            }
        }
        Values { value, next }
    }

    /// The path from point v along `values.next` to the source (v first),
    /// or None where V(v) = +∞.
    pub fn path_to_source(&self, values: &Values, v: u32) -> Option<Vec<Point>> {
        if !values.value.get(v as usize)?.is_finite() {
            return None;
        }
        let mut out = vec![self.pos[v as usize]];
        let mut u = v;
        while values.next[u as usize] != NONE {
            u = values.next[u as usize];
            out.push(self.pos[u as usize]);
        }
        Some(out)
    }

    /// The tree of cheapest paths to the source, as (node, next) segments.
    pub fn tree_segments(&self, values: &Values) -> Vec<[Point; 2]> {
        (0..self.pos.len()).filter(|&v| values.next[v] != NONE).map(|v| [self.pos[v], self.pos[values.next[v] as usize]]).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cost::{PathLength, Quadratic};
    use hapf_proto::fixtures::{thesis_workspace, THESIS_GOAL, UNIT_COST};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn dijkstra_values_match_a_hand_worked_graph() {
        // Points (path length, so J = |ab|):
        //   0 (-2, 0)  1 (-1, 2)  2 (1, 2)  3 (2, 0)  4 (-1, -2)  5 (1, -2)  6 (0.5, 0)
        // The 2 nearest of each (ties by id): 0: 1, 4; 1: 2, 0; 2: 1, 6;
        // 3: 6, 2; 4: 5, 0; 5: 4, 6; 6: 3, 2. So the edges are 0-1, 0-4,
        // 1-2, 2-6, 3-6, 2-3, 4-5, 5-6 (3-5 is nobody's choice). A wall
        // x = 0, -1 ≤ y ≤ 2.5 blocks 1-2 only. By hand from source 3, with
        // s = |6 - 5| = √4.25:
        //   V(3) = 0, V(6) = 1.5, V(2) = √5 (direct beats 1.5 + s),
        //   V(5) = 1.5 + s, V(4) = V(5) + 2, V(0) = V(4) + √5,
        //   V(1) = V(0) + √5 (through 2 it would be √5 + 2, but 1-2 is blocked).
        let ws = hapf_proto::fixtures::square("[[obstacle]]\npolygon = [[-0.05, -1.0], [0.05, -1.0], [0.05, 2.5], [-0.05, 2.5]]\n");
        let pts = vec![[-2.0, 0.0], [-1.0, 2.0], [1.0, 2.0], [2.0, 0.0], [-1.0, -2.0], [1.0, -2.0], [0.5, 0.0]];
        let mut graph = SampleGraph::symmetric(pts, ws.bbox(), 2, None);
        assert_eq!(graph.edges(), 8);
        let v = graph.values_from(&ws, &PathLength, 3);
        let (s5, s) = (5f64.sqrt(), 4.25f64.sqrt());
        let want = [3.5 + s + s5, 3.5 + s + 2.0 * s5, s5, 0.0, 3.5 + s, 1.5 + s, 1.5];
        for (i, (&got, &w)) in v.value.iter().zip(&want).enumerate() {
            assert!((got - w).abs() < 1e-12, "V({i}) = {got}, want {w}");
        }
        assert_eq!(v.next, vec![4, 0, 3, NONE, 5, 6, 3]);
        let path = graph.path_to_source(&v, 1).unwrap();
        assert_eq!(path, vec![[-1.0, 2.0], [-2.0, 0.0], [-1.0, -2.0], [1.0, -2.0], [0.5, 0.0], [2.0, 0.0]]);
        // Only the edges the search needed were checked: 1-2 was, and found blocked.
        graph.resolve_all(&ws, &PathLength);
        assert_eq!(graph.free_segments().len(), 7);
    }

    #[test]
    fn any_angle_values_match_a_hand_worked_graph() {
        // Path length. Points 0 (0, 0) the source, 1 (1, 1), 2 (2, 0),
        // 3 (3, 1); each joined to its nearest (ties by id): 0-1, 1-0,
        // 2-1, 3-2, so the edges are 0-1, 1-2, 2-3, a zig-zag.
        // The graph: V(1) = √2, V(2) = 2√2, V(3) = 3√2.
        // Any-angle: popping 1 (next 0) tries 0 → 2 straight: V(2) = 2,
        // next 0; popping 2 (next 0) tries 0 → 3: V(3) = √10, next 0.
        // With a wall about (1, 0.1) the segment 0-2 is blocked: V(2) = 2√2
        // by the graph, next 1, and popping 2 (next 1) tries 1 → 3:
        // V(3) = √2 + 2, next 1 (0-3 passes above the wall, but only the
        // next node is tried, as in Theta*).
        let pts = vec![[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [3.0, 1.0]];
        let (r2, r10) = (2f64.sqrt(), 10f64.sqrt());
        let open = hapf_proto::fixtures::square("");
        let mut graph = SampleGraph::symmetric(pts.clone(), open.bbox(), 1, None);
        assert_eq!(graph.edges(), 3);
        let plain = graph.values_from(&open, &PathLength, 0);
        let want = [0.0, r2, 2.0 * r2, 3.0 * r2];
        assert!(plain.value.iter().zip(&want).all(|(a, b)| (a - b).abs() < 1e-12), "{:?}", plain.value);
        let aa = graph.values_any_angle_from(&open, &PathLength, 0);
        let want = [0.0, r2, 2.0, r10];
        assert!(aa.value.iter().zip(&want).all(|(a, b)| (a - b).abs() < 1e-12), "{:?}", aa.value);
        assert_eq!(aa.next, vec![NONE, 0, 0, 0]);
        let walled = hapf_proto::fixtures::square("[[obstacle]]\npolygon = [[0.95, -0.1], [1.05, -0.1], [1.05, 0.3], [0.95, 0.3]]\n");
        let mut graph = SampleGraph::symmetric(pts, walled.bbox(), 1, None);
        let aa = graph.values_any_angle_from(&walled, &PathLength, 0);
        let want = [0.0, r2, 2.0 * r2, r2 + 2.0];
        assert!(aa.value.iter().zip(&want).all(|(a, b)| (a - b).abs() < 1e-12), "{:?}", aa.value);
        assert_eq!(aa.next, vec![NONE, 0, 1, 1]);
    }

    #[test]
    fn any_angle_paths_are_free_cost_their_value_and_beat_the_graph() {
        // Every any-angle value is the cost of the free polyline along
        // `next` (so never below the optimum), bounded below by the
        // free-space value, and on the thesis square the values are
        // lower than the graph's at most points and higher at few.
        let ws = thesis_workspace();
        let f = Quadratic::new(&UNIT_COST, THESIS_GOAL);
        let mut pts = random_points(&ws, 2000, 4);
        pts.push(THESIS_GOAL);
        let mut graph = SampleGraph::symmetric(pts.clone(), ws.bbox(), 16, Some(2000));
        let plain = graph.values_from(&ws, &f, 2000);
        let mut graph = SampleGraph::symmetric(pts, ws.bbox(), 16, Some(2000));
        let aa = graph.values_any_angle_from(&ws, &f, 2000);
        assert!(aa.value.iter().all(|v| v.is_finite()));
        for v in 0..graph.len() as u32 {
            let path = graph.path_to_source(&aa, v).unwrap();
            assert!(path.windows(2).all(|s| ws.segment_is_free(s[0], s[1])), "point {v}");
            let value = aa.value[v as usize];
            assert!((f.path(&path) - value).abs() <= 1e-9 * value.max(1.0), "point {v}: path {} vs V {value}", f.path(&path));
            assert!(value >= f.segment(THESIS_GOAL, graph.points()[v as usize]) * (1.0 - 1e-12), "point {v} below the free-space value");
        }
        let (better, worse) = plain.value.iter().zip(&aa.value).fold((0, 0), |(b, w), (p, a)| (b + (a < &(p * (1.0 - 1e-9))) as usize, w + (a > &(p * (1.0 + 1e-9))) as usize));
        println!("any-angle vs graph: {better} lower, {worse} higher of 2001");
        assert!(better > 200 && worse * 20 < better, "{better} lower, {worse} higher");
    }

    fn random_points(ws: &Workspace, n: usize, seed: u64) -> Vec<Point> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let [x0, y0, x1, y1] = ws.bbox();
        let mut out = Vec::new();
        while out.len() < n {
            let p = [rng.random_range(x0..x1), rng.random_range(y0..y1)];
            if ws.is_free(p) {
                out.push(p);
            }
        }
        out
    }

    /// The plain Dijkstra on the eagerly resolved graph: every edge checked
    /// and costed before the search, no bounds.
    fn eager_values(graph: &mut SampleGraph, ws: &Workspace, f: &dyn Functional, source: u32) -> Values {
        graph.resolve_all(ws, f);
        let n = graph.len();
        let (mut value, mut next, mut done) = (vec![f64::INFINITY; n], vec![NONE; n], vec![false; n]);
        let mut queue = BinaryHeap::new();
        value[source as usize] = 0.0;
        queue.push(Cheapest(0.0, source));
        while let Some(Cheapest(d, u)) = queue.pop() {
            let u = u as usize;
            if std::mem::replace(&mut done[u], true) {
                continue;
            }
            for h in graph.offsets[u] as usize..graph.offsets[u + 1] as usize {
                let (v, e) = graph.adj[h];
                if graph.state[e as usize] == 1 && !done[v as usize] && d + graph.cost[e as usize] < value[v as usize] {
                    value[v as usize] = d + graph.cost[e as usize];
                    next[v as usize] = u as u32;
                    queue.push(Cheapest(value[v as usize], v));
                }
            }
        }
        Values { value, next }
    }

    #[test]
    fn lazy_dijkstra_equals_the_eager_one_bit_for_bit_and_does_less_work() {
        let ws = thesis_workspace();
        let f = Quadratic::new(&UNIT_COST, THESIS_GOAL);
        for (seed, symmetric) in [(1, true), (2, false)] {
            let mut pts = random_points(&ws, 3000, seed);
            pts.push(THESIS_GOAL);
            let source = (pts.len() - 1) as u32;
            let build = |pts: Vec<Point>| if symmetric { SampleGraph::symmetric(pts, ws.bbox(), 12, Some(3000)) } else { SampleGraph::incremental(pts, ws.bbox(), |n| (4.08 * (n as f64).ln()).ceil() as usize) };
            let (mut lazy, mut eager) = (build(pts.clone()), build(pts));
            let a = lazy.values_from(&ws, &f, source);
            let b = eager_values(&mut eager, &ws, &f, source);
            assert_eq!(a.next, b.next);
            assert_eq!(a.value.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), b.value.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
            assert!(a.value.iter().all(|v| v.is_finite()), "the thesis square's free space is connected");
            let (w, all) = (lazy.work(), eager.work());
            assert!(w.checked < all.checked / 2 && w.costed < all.costed, "lazy {w:?} vs eager {all:?}");
            // Every path along `next` is free and costs V.
            for v in (0..lazy.len() as u32).step_by(97) {
                let path = lazy.path_to_source(&a, v).unwrap();
                assert!(path.windows(2).all(|s| ws.segment_is_free(s[0], s[1])));
                assert!((f.path(&path) - a.value[v as usize]).abs() <= 1e-9 * a.value[v as usize].max(1.0));
            }
        }
    }

    #[test]
    fn incremental_graph_joins_each_point_to_its_k_nearest_predecessors() {
        let ws = thesis_workspace();
        let pts = random_points(&ws, 500, 3);
        let k_of = |n: usize| (4.08 * (n as f64).ln()).ceil() as usize;
        let graph = SampleGraph::incremental(pts.clone(), ws.bbox(), k_of);
        for i in [0usize, 1, 2, 10, 200, 499] {
            let mut d: Vec<(f64, u32)> = (0..i).map(|j| (g::dist(pts[i], pts[j]), j as u32)).collect();
            d.sort_by(|a, b| a.partial_cmp(b).unwrap());
            let mut want: Vec<u32> = d.iter().take(k_of(i + 1)).map(|x| x.1).collect();
            want.sort_unstable();
            let mut got: Vec<u32> = graph.adj[graph.offsets[i] as usize..graph.offsets[i + 1] as usize].iter().map(|h| h.0).filter(|&j| (j as usize) < i).collect();
            got.sort_unstable();
            assert_eq!(got, want, "point {i}");
        }
        let expected: usize = (0..500).map(|i| k_of(i + 1).min(i)).sum();
        assert_eq!(graph.edges(), expected);
    }

    #[test]
    fn milestone_edges_do_not_depend_on_the_last_point() {
        // The graph of the points and a last one, built at once or as the
        // points joined and then the last: the same edges, ids, adjacency
        // and grid; and the edges among the points are the same for any
        // last point (the first ones, in the same order).
        let ws = thesis_workspace();
        let pts = random_points(&ws, 1500, 6);
        let k_of = |n: usize| (4.08 * (n as f64).ln()).ceil() as usize;
        let base = Incremental::new(pts.clone(), ws.bbox(), k_of);
        let only = Incremental::new(pts.clone(), ws.bbox(), k_of).graph();
        assert_eq!(base.edges(), only.edges());
        for last in [THESIS_GOAL, [1.0, -3.0], pts[7]] {
            let mut all = pts.clone();
            all.push(last);
            let whole = SampleGraph::incremental(all, ws.bbox(), k_of);
            let joined = base.with_last(last, k_of(pts.len() + 1));
            assert_eq!((&whole.pos, &whole.ends, &whole.offsets, &whole.adj), (&joined.pos, &joined.ends, &joined.offsets, &joined.adj));
            assert_eq!(&whole.ends[..only.edges()], &only.ends[..]);
            for (q, k) in [(last, 40), ([0.3, 0.2], 7), (pts[100], 1)] {
                let (mut a, mut b, mut h1, mut h2) = (Vec::new(), Vec::new(), f64::NAN, f64::NAN);
                whole.k_nearest(q, k, &mut h1, &mut a);
                joined.k_nearest(q, k, &mut h2, &mut b);
                assert_eq!(a, b, "the grids answer alike, in the same order");
            }
        }
    }
}
