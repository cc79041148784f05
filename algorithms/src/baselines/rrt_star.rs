//! RRT* baseline (DESIGN.md section 9, method `rrt_star`).
//!
//! An asymptotically optimal sampling planner, configured like OMPL's
//! `RRTstar` with its defaults:
//! - uniform samples in the bounding box of the outer boundary, the goal p0
//!   itself with probability `goal_bias` (0.05);
//! - steering from the nearest node by at most `range = range_factor · extent`,
//!   where the extent is the bounding box diagonal (OMPL's "maximum extent" of a
//!   real vector space; 0.2 · 10√2 ≈ 2.83 m on the thesis square);
//! - k-nearest neighbourhoods, `k = ceil(k_rrt ln(n + 1))` with n the tree
//!   size and `k_rrt = rewire_factor · 2^(d+1) e (1 + 1/d)`, d = 2, from a
//!   bucket grid ([`super::neighbours`]);
//! - choose-parent: the neighbour with the least cost through it whose edge
//!   is free, segments checked lazily, only for a neighbour that would win
//!   (OMPL's delayed collision checking); then rewiring of the neighbours
//!   through the new node, in order of cost through them, with the cost
//!   change propagated to every descendant;
//! - exact edge costs only where they can matter: a neighbour whose cost
//!   plus a lower bound on its edge ([`Functional::segment_lower_bound`])
//!   already loses is never costed exactly. Choose-parent is a branch and
//!   bound on those bounds; in rewiring, costs in the tree only fall, so a
//!   neighbour ruled out before the loop stays ruled out. The bounds change
//!   no choice, only the work: the tree is the one the plain algorithm
//!   (every edge costed, all neighbours sorted) builds, bit for bit, but
//!   where two parents give exactly equal costs (collinear nodes);
//! - exact segment collision checks ([`Workspace::segment_is_free`]);
//! - edge costs from a [`Functional`], exact per segment (`∫ c ds`).
//!
//! The tree grows from the start; the goal is the point p0 exactly. A
//! goal-biased sample within range of the nearest node becomes a node at
//! p0, and a second one is never added (it would duplicate that node, which
//! rewiring improves instead). This is OMPL's `GoalState` with its default
//! (numerical) threshold; since c(p0) = 0 the path's cost needs no tolerance.
//!
//! External documentation: S. Karaman and E. Frazzoli, "Sampling-based
//! algorithms for optimal motion planning", IJRR 30(7), 2011.

use crate::cost::Functional;
use hapf_proto::geometry::{self as g, Point};
use hapf_proto::job::RrtParams;
use hapf_proto::workspace::Workspace;
use super::neighbours::{BucketGrid, Neighbour};
use super::roadmap_graph::{cheapest_free_link, near_candidates, Cheapest, Near, NONE};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

/// What one RRT* run produced.
#[derive(Debug, Clone)]
pub struct RrtOutcome {
    /// The best path from the start to p0, if one was found.
    pub path: Option<Vec<Point>>,
    /// Its cost as accumulated in the tree (+∞ without a path).
    pub best_cost: f64,
    /// Samples drawn (every loop iteration counts, as in OMPL).
    pub iterations: u64,
    /// Tree vertices at the end.
    pub vertices: usize,
    /// (iteration, wall seconds, best cost so far; +∞ before a solution).
    pub checkpoints: Vec<(u64, f64, f64)>,
    /// Every (parent, child) edge of the final tree.
    pub tree: Vec<[Point; 2]>,
    /// Wall time of the run [s].
    pub wall_s: f64,
}

/// The iterations at which the anytime curve is recorded: 100, 200, 500,
/// 1000, 2000, 5000, ... up to the budget (the final iteration is added by
/// the planner).
pub fn checkpoint_schedule(budget: u64) -> Vec<u64> {
    let mut out = Vec::new();
    let mut decade = 100u64;
    'outer: loop {
        for m in [1, 2, 5] {
            let it = decade.saturating_mul(m);
            if it >= budget {
                break 'outer;
            }
            out.push(it);
        }
        decade = decade.saturating_mul(10);
    }
    out
}

/// `k_rrt = rewire_factor · 2^(d+1) e (1 + 1/d)` for d = 2 (OMPL RRTstar).
pub fn k_rrt(rewire_factor: f64) -> f64 {
    let d = 2.0f64;
    rewire_factor * 2f64.powf(d + 1.0) * std::f64::consts::E * (1.0 + 1.0 / d)
}

/// The tree: positions, parents, accumulated costs, and child lists as
/// doubly linked sibling lists (so that detaching a rewired child is O(1)).
struct Tree {
    pos: Vec<Point>,
    parent: Vec<u32>,
    /// Cost of the edge from the parent.
    inc: Vec<f64>,
    cost: Vec<f64>,
    first_child: Vec<u32>,
    next_sibling: Vec<u32>,
    prev_sibling: Vec<u32>,
    grid: BucketGrid,
}

impl Tree {
    fn new(root: Point, bbox: [f64; 4], capacity: usize) -> Tree {
        let mut t = Tree {
            pos: Vec::with_capacity(capacity),
            parent: Vec::with_capacity(capacity),
            inc: Vec::with_capacity(capacity),
            cost: Vec::with_capacity(capacity),
            first_child: Vec::with_capacity(capacity),
            next_sibling: Vec::with_capacity(capacity),
            prev_sibling: Vec::with_capacity(capacity),
            grid: BucketGrid::new(bbox),
        };
        t.push(root, NONE, 0.0, 0.0);
        t
    }

    fn len(&self) -> usize {
        self.pos.len()
    }

    fn push(&mut self, p: Point, parent: u32, inc: f64, cost: f64) -> u32 {
        let id = self.pos.len() as u32;
        self.pos.push(p);
        self.parent.push(NONE);
        self.inc.push(inc);
        self.cost.push(cost);
        self.first_child.push(NONE);
        self.next_sibling.push(NONE);
        self.prev_sibling.push(NONE);
        if parent != NONE {
            self.attach(id, parent);
        }
        self.grid.push(p);
        id
    }

    fn attach(&mut self, child: u32, parent: u32) {
        let (c, p) = (child as usize, parent as usize);
        self.parent[c] = parent;
        let head = self.first_child[p];
        self.next_sibling[c] = head;
        self.prev_sibling[c] = NONE;
        if head != NONE {
            self.prev_sibling[head as usize] = child;
        }
        self.first_child[p] = child;
    }

    fn detach(&mut self, child: u32) {
        let c = child as usize;
        let (prev, next) = (self.prev_sibling[c], self.next_sibling[c]);
        if prev != NONE {
            self.next_sibling[prev as usize] = next;
        } else {
            self.first_child[self.parent[c] as usize] = next;
        }
        if next != NONE {
            self.prev_sibling[next as usize] = prev;
        }
        self.parent[c] = NONE;
    }

    /// Re-accumulates `cost = cost(parent) + inc` below `root` (OMPL's
    /// updateChildCosts), depth first with a reused stack.
    fn propagate(&mut self, root: u32, stack: &mut Vec<u32>) {
        stack.clear();
        stack.push(root);
        while let Some(n) = stack.pop() {
            let mut ch = self.first_child[n as usize];
            while ch != NONE {
                let c = ch as usize;
                self.cost[c] = self.cost[n as usize] + self.inc[c];
                stack.push(ch);
                ch = self.next_sibling[c];
            }
        }
    }

    fn path_to(&self, node: u32) -> Vec<Point> {
        let mut out = Vec::new();
        let mut n = node;
        while n != NONE {
            out.push(self.pos[n as usize]);
            n = self.parent[n as usize];
        }
        out.reverse();
        out
    }

    fn edges(&self) -> Vec<[Point; 2]> {
        (0..self.len()).filter(|&i| self.parent[i] != NONE).map(|i| [self.pos[self.parent[i] as usize], self.pos[i]]).collect()
    }
}

/// Reused buffers of [`extend`]: the neighbours, the rewiring order and
/// choose-parent's heap.
#[derive(Default)]
struct Scratch {
    found: Vec<Neighbour>,
    /// The last k-nearest query's k-th distance (see [`BucketGrid::k_nearest`]).
    radius: f64,
    near: Vec<Near>,
    order: Vec<(f64, u32)>,
    cheapest: Vec<Cheapest>,
    stack: Vec<u32>,
}

/// Runs RRT* from `start` to `goal` under the functional `f`.
///
/// Stops after `params.iterations` samples, or earlier when the optional
/// wall-time budget runs out. The outcome has no path when none was found;
/// that is a result, not an error.
pub fn plan<F: Functional + ?Sized>(ws: &Workspace, start: Point, goal: Point, f: &F, params: &RrtParams, rng: &mut ChaCha8Rng) -> RrtOutcome {
    let clock = Instant::now();
    let [x0, y0, x1, y1] = ws.bbox();
    let range = params.range_factor * (x1 - x0).hypot(y1 - y0);
    let k_rrt = k_rrt(params.rewire_factor);
    let budget = params.iterations as u64;
    let schedule = checkpoint_schedule(budget);
    let mut next_checkpoint = 0usize;
    let mut checkpoints = Vec::with_capacity(schedule.len() + 1);

    let mut tree = Tree::new(start, [x0, y0, x1, y1], (params.iterations + 1).min(4_000_000));
    let mut goal_node = if g::dist(start, goal) == 0.0 { 0 } else { NONE };
    let mut scratch = Scratch::default();
    let mut iterations = 0u64;

    while iterations < budget {
        if iterations & 255 == 0 {
            if let Some(t) = params.time_budget_s {
                if clock.elapsed().as_secs_f64() >= t {
                    break;
                }
            }
        }
        iterations += 1;
        let sample = if rng.random::<f64>() < params.goal_bias {
            goal
        } else {
            [x0 + (x1 - x0) * rng.random::<f64>(), y0 + (y1 - y0) * rng.random::<f64>()]
        };
        extend(ws, f, &mut tree, sample, goal, range, k_rrt, &mut goal_node, &mut scratch);
        if next_checkpoint < schedule.len() && iterations == schedule[next_checkpoint] {
            checkpoints.push((iterations, clock.elapsed().as_secs_f64(), best_cost(&tree, goal_node)));
            next_checkpoint += 1;
        }
    }
    let best = best_cost(&tree, goal_node);
    let wall_s = clock.elapsed().as_secs_f64();
    checkpoints.push((iterations, wall_s, best));
    RrtOutcome {
        path: (goal_node != NONE).then(|| tree.path_to(goal_node)),
        best_cost: best,
        iterations,
        vertices: tree.len(),
        checkpoints,
        tree: tree.edges(),
        wall_s,
    }
}

fn best_cost(tree: &Tree, goal_node: u32) -> f64 {
    if goal_node == NONE {
        f64::INFINITY
    } else {
        tree.cost[goal_node as usize]
    }
}

/// One RRT* iteration towards `sample`: steer, check, choose the parent,
/// insert, rewire (Karaman & Frazzoli 2011, Alg. 6).
#[allow(clippy::too_many_arguments)]
fn extend<F: Functional + ?Sized>(
    ws: &Workspace,
    f: &F,
    tree: &mut Tree,
    sample: Point,
    goal: Point,
    range: f64,
    k_rrt: f64,
    goal_node: &mut u32,
    scratch: &mut Scratch,
) {
    let Some(nearest) = tree.grid.nearest(sample) else { return };
    let nearest = nearest.id;
    let from = tree.pos[nearest as usize];
    let d = g::dist(from, sample);
    let new = if d > range {
        let s = range / d;
        [from[0] + s * (sample[0] - from[0]), from[1] + s * (sample[1] - from[1])]
    } else {
        sample
    };
    let is_goal = new == goal;
    if g::dist(from, new) == 0.0 || (is_goal && *goal_node != NONE) {
        return; // a duplicate node adds nothing that rewiring does not
    }
    if !ws.segment_is_free(from, new) {
        return;
    }

    let k = (k_rrt * ((tree.len() + 1) as f64).ln()).ceil() as usize;
    let Scratch { found, radius, near, order, cheapest, stack } = scratch;
    tree.grid.k_nearest(new, k.max(1), radius, found);
    near_candidates(f, new, &tree.pos, found, near);
    // The nearest node (known free) is the parent to beat, and the cost
    // through it bounds the parent's.
    let mut parent = None;
    if let Some(n) = near.iter_mut().find(|n| n.id == nearest) {
        n.edge = f.segment(tree.pos[nearest as usize], new);
        n.valid = 1;
        parent = Some((nearest, n.edge, tree.cost[nearest as usize] + n.edge));
    }

    // Choose the parent: the neighbour with the least cost through it whose
    // edge is free, by branch and bound on the floors (cost plus lower
    // bound), the nearest node the incumbent.
    let parent = cheapest_free_link(ws, f, new, &tree.pos, &tree.cost, near, parent, cheapest);
    let Some((parent, edge, cost)) = parent else {
        return; // every neighbour blocked and the nearest not among them
    };
    let id = tree.push(new, parent, edge, cost);
    if is_goal {
        *goal_node = id;
    }

    // Rewire: route neighbours through the new node where that is cheaper,
    // in order of their cost through themselves (as choose-parent sorted).
    order.clear();
    for (i, n) in near.iter_mut().enumerate() {
        let c = tree.cost[n.id as usize];
        if n.id == parent || cost + n.lower >= c {
            continue;
        }
        if n.edge.is_nan() {
            n.edge = f.segment(tree.pos[n.id as usize], new);
        }
        if cost + n.edge < c {
            order.push((c + n.edge, i as u32));
        }
    }
    order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    for &(_, i) in order.iter() {
        let n = &mut near[i as usize];
        let through_new = cost + n.edge;
        if through_new >= tree.cost[n.id as usize] {
            continue;
        }
        if n.valid == 0 {
            n.valid = if ws.segment_is_free(tree.pos[n.id as usize], new) { 1 } else { -1 };
        }
        if n.valid != 1 {
            continue;
        }
        tree.detach(n.id);
        tree.attach(n.id, id);
        tree.inc[n.id as usize] = n.edge;
        tree.cost[n.id as usize] = through_new;
        tree.propagate(n.id, stack);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cost::{PathLength, Quadratic};
    use rand::SeedableRng;

    fn params(iterations: usize) -> RrtParams {
        RrtParams { iterations, ..RrtParams::DEFAULT }
    }

    fn one_disk() -> Workspace {
        let text = "name = \"t\"\n[boundary]\npolygon = [[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]]\n\
                    [[obstacle]]\ndisk = { center = [0.0, 0.0], radius = 1.0 }\n";
        Workspace::from_toml(text, "inline.toml").unwrap()
    }

    #[test]
    fn k_rrt_matches_ompl_default() {
        // 1.1 · 8 · e · 1.5 (OMPL RRTstar::setup)
        assert!((k_rrt(1.1) - 1.1 * 8.0 * std::f64::consts::E * 1.5).abs() < 1e-12);
        assert_eq!(checkpoint_schedule(20_000), vec![100, 200, 500, 1000, 2000, 5000, 10_000]);
    }

    #[test]
    fn shortest_path_round_one_disk_approaches_tangent_plus_arc() {
        let ws = one_disk();
        let want = 2.0 * 8f64.sqrt() + (std::f64::consts::PI - 2.0 * (1.0f64 / 3.0).acos());
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let out = plan(&ws, [-3.0, 0.0], [3.0, 0.0], &PathLength, &params(10_000), &mut rng);
        let path = out.path.expect("a path");
        let len = PathLength.path(&path);
        assert!((len - out.best_cost).abs() < 1e-9 * len, "tree cost {} vs path {len}", out.best_cost);
        assert!(len >= want - 1e-9 && len < want * 1.02, "{len} vs {want}");
        assert!(path.windows(2).all(|w| ws.segment_is_free(w[0], w[1])));
        assert_eq!(path.first(), Some(&[-3.0, 0.0]));
        assert_eq!(path.last(), Some(&[3.0, 0.0]));
        // The anytime curve never gets worse.
        assert!(out.checkpoints.windows(2).all(|w| w[1].2 <= w[0].2));
    }

    /// The plain RRT* iteration that the bounds must not change: every
    /// neighbour's edge costed exactly, all sorted by the cost through
    /// them, the first free one the parent, then rewiring in that order.
    fn plain_extend<F: Functional>(ws: &Workspace, f: &F, tree: &mut Tree, sample: Point, range: f64, stack: &mut Vec<u32>) {
        let nearest = tree.grid.nearest(sample).unwrap().id;
        let from = tree.pos[nearest as usize];
        let d = g::dist(from, sample);
        let new = if d > range { [from[0] + range / d * (sample[0] - from[0]), from[1] + range / d * (sample[1] - from[1])] } else { sample };
        if g::dist(from, new) == 0.0 || !ws.segment_is_free(from, new) {
            return;
        }
        let k = (k_rrt(1.1) * ((tree.len() + 1) as f64).ln()).ceil() as usize;
        let (mut found, mut hint) = (Vec::new(), f64::NAN);
        tree.grid.k_nearest(new, k, &mut hint, &mut found);
        let mut near: Vec<(u32, f64, f64)> = found
            .iter()
            .map(|nb| {
                let edge = f.segment(tree.pos[nb.id as usize], new);
                (nb.id, edge, tree.cost[nb.id as usize] + edge)
            })
            .collect();
        near.sort_by(|a, b| a.2.total_cmp(&b.2));
        let free = |id: u32, tree: &Tree| id == nearest || ws.segment_is_free(tree.pos[id as usize], new);
        let Some(&(parent, edge, cost)) = near.iter().find(|n| free(n.0, tree)) else { return };
        let id = tree.push(new, parent, edge, cost);
        for &(n, e, _) in &near {
            if n != parent && cost + e < tree.cost[n as usize] && free(n, tree) {
                tree.detach(n);
                tree.attach(n, id);
                (tree.inc[n as usize], tree.cost[n as usize]) = (e, cost + e);
                tree.propagate(n, stack);
            }
        }
    }

    #[test]
    fn the_bounds_change_no_choice_the_tree_equals_the_plain_algorithms() {
        // The quadratic functional (cap radius 1, goal off the start) round
        // a disk, and path length: the same samples give the same parents
        // and costs, bit for bit, with and without the lower bounds.
        let ws = one_disk();
        let quadratic = Quadratic::new(&hapf_proto::job::CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 }, [3.0, 0.5]);
        fn grow<F: Functional>(ws: &Workspace, f: &F, bounded: bool) -> Tree {
            let mut rng = ChaCha8Rng::seed_from_u64(11);
            let mut tree = Tree::new([-3.0, 0.0], [-5.0, -5.0, 5.0, 5.0], 100);
            let (mut goal_node, mut scratch, mut stack) = (NONE, Scratch::default(), Vec::new());
            for _ in 0..2500 {
                let s = [-5.0 + 10.0 * rng.random::<f64>(), -5.0 + 10.0 * rng.random::<f64>()];
                if bounded {
                    extend(ws, f, &mut tree, s, [9.0, 9.0], 2.0, k_rrt(1.1), &mut goal_node, &mut scratch);
                } else {
                    plain_extend(ws, f, &mut tree, s, 2.0, &mut stack);
                }
            }
            tree
        }
        for (bounded, plain) in [(grow(&ws, &quadratic, true), grow(&ws, &quadratic, false)), (grow(&ws, &PathLength, true), grow(&ws, &PathLength, false))] {
            assert!(bounded.len() > 2000);
            assert_eq!(bounded.pos, plain.pos);
            assert_eq!(bounded.parent, plain.parent);
            assert_eq!(bounded.cost.iter().map(|c| c.to_bits()).collect::<Vec<_>>(), plain.cost.iter().map(|c| c.to_bits()).collect::<Vec<_>>());
        }
    }

    #[test]
    fn tree_costs_stay_consistent_after_rewiring() {
        let ws = one_disk();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (x0, y0) = (-5.0, -5.0);
        let mut tree = Tree::new([-3.0, 0.0], [-5.0, -5.0, 5.0, 5.0], 100);
        let mut goal_node = NONE;
        let mut scratch = Scratch::default();
        for _ in 0..3000 {
            let s = [x0 + 10.0 * rng.random::<f64>(), y0 + 10.0 * rng.random::<f64>()];
            extend(&ws, &PathLength, &mut tree, s, [3.0, 0.0], 2.0, k_rrt(1.1), &mut goal_node, &mut scratch);
        }
        for i in 1..tree.len() {
            let p = tree.parent[i] as usize;
            assert!((tree.cost[i] - tree.cost[p] - tree.inc[i]).abs() < 1e-9, "node {i}");
            assert!((tree.inc[i] - g::dist(tree.pos[p], tree.pos[i])).abs() < 1e-12);
        }
    }
}
