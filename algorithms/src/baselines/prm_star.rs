//! PRM* baseline (DESIGN.md section 15, method `prm_star`): a multi-query
//! roadmap, the fair sampling-based peer of the HAPF policies, which also
//! serve every start after one training.
//!
//! Configured as OMPL's `PRMstar` (1.5):
//! - `milestones` points uniform in the open free space (rejection from the
//!   bounding box, one ChaCha8 stream of the job seed: [`roadmap_rng`]);
//!   OMPL's `UniformValidStateSampler` does the same;
//! - each milestone, in order, joined to its k nearest predecessors, with
//!   `k(n) = ⌈k_PRM ln n⌉`, `k_PRM = e (1 + 1/d)`, d = 2 ([`k_prm`]), n the
//!   milestone count *including* the new one (OMPL's `KStarStrategy` reads
//!   `milestoneCount()` after the vertex is added; its constant is
//!   `e + e/d`). OMPL's connection filter accepts every pair, so neighbours
//!   in the same component are joined too;
//! - edges checked by the workspace's exact validity checker
//!   ([`Workspace::segment_is_free`]) and costed by the common functional
//!   along the segment (`∫ c ds`, DESIGN.md section 8), as RRT* scores
//!   edges;
//! - the goal p0 joined last, as a milestone (k(n + 1) among the n), and a
//!   start after it (k(n + 2) among the milestones and the goal).
//!
//! Multi-query: one roadmap per (cost configuration, seed) answers every
//! start of the job. The goal is the same for every start, so one Dijkstra
//! from p0 gives every milestone its cost-to-go V ([`SampleGraph::values_from`],
//! lazy edge checks and costs, exact). A start's answer is then its
//! cheapest free link: min over its k nearest n of J(start, n) + V(n)
//! ([`cheapest_free_link`], branch and bound as RRT*'s choose-parent),
//! which is exactly the shortest start-to-goal path of the roadmap with the
//! start added (a cheapest path never returns to the start). So:
//! - `train_s` = the roadmap: milestones, graph, goal and the Dijkstra
//!   ([`Roadmap::build`]), once per job, the same in every row; or, when
//!   the process kept the job's milestones ([`Roadmap::shared`]), what the
//!   job actually spent: the goal joined and the Dijkstra;
//! - `plan_s` = one start's query ([`Roadmap::query`]);
//! - `iterations` = milestones.
//!
//! Multi-query across goals: the milestones, their edges and those edges'
//! validity do not depend on the goal (it is the last point, and each point
//! is joined to nearest *earlier* points only: [`Incremental`]), nor, under
//! path length, their costs. [`Milestones`] is that part;
//! [`Roadmap::shared`] keeps the last one the process built (as
//! `HarmonicMap::shared` keeps the map), keyed by workspace, milestone count
//! and seed, with every edge check (and, for the same functional, every
//! exact cost) the jobs on it resolved, so the next job of the sweep (the
//! next goal) joins its goal to it instead of building it again. Checks and
//! costs are pure functions of the edge, and the lazy Dijkstra gives the
//! eager one's values whatever is already resolved, so every row (path,
//! cost, iterations, reasons) is the one a fresh roadmap gives, in any
//! order of goals (tests): only the times change.
//!
//! A start the roadmap cannot reach is a row with `reached = false` and a
//! reason, never a panic.
//!
//! External documentation: S. Karaman and E. Frazzoli, "Sampling-based
//! algorithms for optimal motion planning", IJRR 30(7), 2011 (PRM*,
//! Algorithm 4 with k-nearest connections).

use super::roadmap_graph::{cheapest_free_link, near_candidates, Incremental, SampleGraph, Values};
use crate::cost::{Functional, Scored};
use hapf_proto::geometry::{self as g, Point};
use hapf_proto::workspace::Workspace;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use crate::kept::KeepLast;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// The ChaCha8 stream of the milestones ("prm" in ASCII): RRT* uses the
/// streams 0, 1, ... of the start indices, the HAPF samples stream 1.
const ROADMAP_STREAM: u64 = 0x70_72_6d;

/// The RNG of one job's roadmap: the job seed, its own stream.
pub fn roadmap_rng(seed: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(ROADMAP_STREAM);
    rng
}

/// `k_PRM = e (1 + 1/d)` for d = 2 (OMPL's `KStarStrategy`: `e + e/d`).
pub fn k_prm() -> f64 {
    let d = 2.0;
    std::f64::consts::E * (1.0 + 1.0 / d)
}

/// `k(n) = ⌈k_PRM ln n⌉`, n counting the point being joined (0 for n ≤ 1).
pub fn neighbours(n: usize) -> usize {
    if n <= 1 {
        return 0;
    }
    (k_prm() * (n as f64).ln()).ceil() as usize
}

/// `n` points uniform in the open free space, by rejection from the
/// bounding box; fails when 1000·n + 10⁴ draws give fewer.
pub fn draw_milestones(ws: &Workspace, n: usize, rng: &mut ChaCha8Rng) -> Result<Vec<Point>, String> {
    let [x0, y0, x1, y1] = ws.bbox();
    let max_draws = 1000 * n + 10_000;
    let mut out = Vec::with_capacity(n);
    let mut draws = 0;
    while out.len() < n {
        if draws == max_draws {
            return Err(format!("found only {} of {n} milestones in the free space in {max_draws} draws", out.len()));
        }
        draws += 1;
        let p = [x0 + (x1 - x0) * rng.random::<f64>(), y0 + (y1 - y0) * rng.random::<f64>()];
        if ws.is_free(p) {
            out.push(p);
        }
    }
    Ok(out)
}

/// The goal-independent part of a roadmap (module doc): the milestones of
/// a (workspace, count, seed), joined, and the validity (and, for one
/// functional, the exact cost) of every edge among them that a Dijkstra on
/// them resolved so far.
pub struct Milestones {
    graph: Incremental,
    cache: Mutex<EdgeCache>,
}

/// What the roadmaps on one [`Milestones`] resolved of its edges.
struct EdgeCache {
    /// By edge id: 0 unknown, 1 free, -1 blocked.
    state: Vec<i8>,
    /// By edge id, under `functional` (NaN before).
    cost: Vec<f64>,
    functional: Option<Scored>,
}

/// The last milestones this process built, with what they were drawn from
/// (the workspace, the count and the seed): the goals of a sweep are jobs
/// of their own, and each would otherwise draw and join the same
/// milestones again.
#[allow(clippy::type_complexity)]
static KEPT: KeepLast<(Workspace, usize, u64), Milestones> = KeepLast::new();

impl Milestones {
    /// Draws `milestones` points ([`draw_milestones`]) and joins each to its
    /// k(i + 1) nearest predecessors, no edge checked.
    pub fn build(ws: &Workspace, milestones: usize, rng: &mut ChaCha8Rng) -> Result<Milestones, String> {
        let points = draw_milestones(ws, milestones, rng)?;
        let graph = Incremental::new(points, ws.bbox(), neighbours);
        let m = graph.edges();
        Ok(Milestones { graph, cache: Mutex::new(EdgeCache { state: vec![0; m], cost: vec![f64::NAN; m], functional: None }) })
    }

    /// The milestones of `ws`, `milestones` and `seed` ([`roadmap_rng`]):
    /// the ones built last in this process if they match, else built now
    /// and kept in their place (a failed build keeps nothing; one set is
    /// kept at most). As `HarmonicMap::shared`, the lock is not held while
    /// building: two jobs that miss at once both build (the same points),
    /// and the second's is kept; jobs running at once on the same
    /// milestones share them, each with its own copy of the edge cache.
    pub fn shared(ws: &Workspace, milestones: usize, seed: u64) -> Result<Arc<Milestones>, String> {
        KEPT.get_or_build(&(ws.clone(), milestones, seed), || Milestones::build(ws, milestones, &mut roadmap_rng(seed)))
    }

    /// Drops the kept milestones.
    pub fn release_shared() {
        KEPT.release();
    }

    /// About how much memory the kept milestones hold [bytes], 0 when none.
    pub fn kept_bytes() -> u64 {
        KEPT.measure(Milestones::approx_bytes)
    }

    /// About how much memory these milestones hold [bytes]: points (twice,
    /// with the grid's entry) and edges (ends, cost, state).
    pub fn approx_bytes(&self) -> u64 {
        (self.graph.len() * (16 + 24) + self.graph.edges() * (8 + 8 + 8 + 1)) as u64
    }

    /// Number of milestones.
    pub fn len(&self) -> usize {
        self.graph.len()
    }

    pub fn is_empty(&self) -> bool {
        self.graph.is_empty()
    }

    /// Edges among the milestones whose validity is known so far.
    pub fn resolved(&self) -> usize {
        self.cache.lock().unwrap_or_else(|p| p.into_inner()).state.iter().filter(|s| **s != 0).count()
    }

    /// The roadmap of `goal`: the goal joined to its k(n + 1) nearest
    /// milestones, exactly as [`Roadmap::build`] joins it, the edges known
    /// from earlier goals taken as resolved (their costs too when `f` is
    /// the functional they were costed by), the Dijkstra from the goal, and
    /// what it resolved added to the cache. Same values, paths and costs
    /// as [`Roadmap::build`] of the same milestones (module doc).
    pub fn roadmap(&self, ws: &Workspace, goal: Point, f: &Scored) -> Result<Roadmap, String> {
        let clock = Instant::now();
        if !ws.is_free(goal) {
            return Err(format!("the goal ({}, {}) is not in the free space", goal[0], goal[1]));
        }
        let n = self.graph.len();
        let m = self.graph.edges();
        let mut graph = self.graph.with_last(goal, neighbours(n + 1));
        {
            let cache = self.cache.lock().unwrap_or_else(|p| p.into_inner());
            let costs = (cache.functional.as_ref() == Some(f)).then_some(&cache.cost[..]);
            graph.assume_edges(&cache.state, costs);
        }
        let values = graph.values_from(ws, f, n as u32);
        {
            let mut cache = self.cache.lock().unwrap_or_else(|p| p.into_inner());
            for (known, &got) in cache.state.iter_mut().zip(&graph.edge_states()[..m]) {
                if *known == 0 {
                    *known = got;
                }
            }
            if cache.functional.as_ref() == Some(f) {
                for (known, &got) in cache.cost.iter_mut().zip(&graph.edge_costs()[..m]) {
                    if known.is_nan() {
                        *known = got;
                    }
                }
            } else {
                cache.cost.clear();
                cache.cost.extend_from_slice(&graph.edge_costs()[..m]);
                cache.functional = Some(*f);
            }
        }
        Ok(Roadmap { graph, values, goal, milestones: n, build_s: clock.elapsed().as_secs_f64() })
    }
}

/// One job's roadmap: the milestones and the goal (the last point), its
/// graph, and every point's cost-to-go V to the goal.
pub struct Roadmap {
    graph: SampleGraph,
    values: Values,
    goal: Point,
    /// Milestones (the goal not counted).
    pub milestones: usize,
    /// Wall time of [`Roadmap::build`] [s].
    pub build_s: f64,
}

/// One start's answer.
#[derive(Debug, Clone)]
pub struct Query {
    /// Start, then milestones, then the goal; None when the roadmap does
    /// not reach the start.
    pub path: Option<Vec<Point>>,
    /// Its cost as accumulated on the roadmap (+∞ without a path).
    pub cost: f64,
    /// Wall time of the query [s].
    pub wall_s: f64,
}

impl Roadmap {
    /// Draws the milestones, joins them and the goal (module doc), and runs
    /// the Dijkstra from the goal. Fails when the goal is not in the free
    /// space or the free space is too small to hold the milestones.
    pub fn build<F: Functional + ?Sized>(ws: &Workspace, goal: Point, f: &F, milestones: usize, rng: &mut ChaCha8Rng) -> Result<Roadmap, String> {
        let clock = Instant::now();
        if !ws.is_free(goal) {
            return Err(format!("the goal ({}, {}) is not in the free space", goal[0], goal[1]));
        }
        let mut points = draw_milestones(ws, milestones, rng)?;
        points.push(goal);
        let mut graph = SampleGraph::incremental(points, ws.bbox(), neighbours);
        let values = graph.values_from(ws, f, milestones as u32);
        Ok(Roadmap { graph, values, goal, milestones, build_s: clock.elapsed().as_secs_f64() })
    }

    /// The cheapest roadmap path from `start` to the goal: the start joined
    /// to its k(n + 2) nearest points (milestones and goal), the cheapest
    /// free link plus that point's V (module doc).
    pub fn query<F: Functional + ?Sized>(&self, ws: &Workspace, f: &F, start: Point) -> Query {
        let clock = Instant::now();
        let answer = if g::dist(start, self.goal) == 0.0 {
            Some((vec![start], 0.0))
        } else {
            let (mut found, mut hint, mut near, mut heap) = (Vec::new(), f64::NAN, Vec::new(), Vec::new());
            self.graph.k_nearest(start, neighbours(self.graph.len() + 1), &mut hint, &mut found);
            near_candidates(f, start, self.graph.points(), &found, &mut near);
            cheapest_free_link(ws, f, start, self.graph.points(), &self.values.value, &mut near, None, &mut heap).and_then(|(id, _, through)| {
                let mut path = vec![start];
                path.extend(self.graph.path_to_source(&self.values, id)?);
                Some((path, through))
            })
        };
        let (path, cost) = match answer {
            Some((p, c)) => (Some(p), c),
            None => (None, f64::INFINITY),
        };
        Query { path, cost, wall_s: clock.elapsed().as_secs_f64() }
    }

    /// The roadmap of `goal` on the milestones of (`ws`, `milestones`,
    /// `seed`) that the process keeps ([`Milestones::shared`]): the same
    /// roadmap as [`Roadmap::build`] with [`roadmap_rng`]`(seed)` (the same
    /// errors too: the goal is checked first), built from the milestones
    /// and edge checks earlier goals left when they match. `build_s` is the
    /// time this call spent: the milestones too when it drew them, else the
    /// goal joined and the Dijkstra only.
    pub fn shared(ws: &Workspace, goal: Point, f: &Scored, milestones: usize, seed: u64) -> Result<Roadmap, String> {
        let clock = Instant::now();
        if !ws.is_free(goal) {
            return Err(format!("the goal ({}, {}) is not in the free space", goal[0], goal[1]));
        }
        let mut map = Milestones::shared(ws, milestones, seed)?.roadmap(ws, goal, f)?;
        map.build_s = clock.elapsed().as_secs_f64();
        Ok(map)
    }

    /// Points of the roadmap (milestones, then the goal).
    pub fn len(&self) -> usize {
        self.graph.len()
    }

    pub fn is_empty(&self) -> bool {
        self.graph.is_empty()
    }

    /// Candidate edges (k-nearest pairs), checked or not.
    pub fn edges(&self) -> usize {
        self.graph.edges()
    }

    /// Edge checks and exact costs the build did.
    pub fn work(&self) -> super::roadmap_graph::EdgeWork {
        self.graph.work()
    }

    /// The tree of cheapest paths to the goal, as segments (for a map plot).
    pub fn tree(&self) -> Vec<[Point; 2]> {
        self.graph.tree_segments(&self.values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cost::Quadratic;
    use crate::cost::PathLength;
    use hapf_proto::fixtures::{thesis_workspace, THESIS_GOAL, THESIS_STARTS, UNIT_COST};

    #[test]
    fn k_matches_ompls_kstar_strategy() {
        // OMPL KStarStrategy: ceil((e + e/d) log n), d = 2.
        let e = std::f64::consts::E;
        assert!((k_prm() - (e + e / 2.0)).abs() < 1e-15);
        assert_eq!(neighbours(1), 0);
        assert_eq!(neighbours(2), 3); // ⌈4.077 · 0.693⌉ = ⌈2.83⌉
        assert_eq!(neighbours(2001), 31); // ⌈4.077 · 7.601⌉ = ⌈30.99⌉
        assert_eq!(neighbours(20_001), 41);
    }

    #[test]
    fn round_one_disk_the_answer_approaches_tangent_plus_arc_from_above() {
        let ws = hapf_proto::fixtures::square("[[obstacle]]\ndisk = { center = [0.0, 0.0], radius = 1.0 }\n");
        let want = 2.0 * 8f64.sqrt() + (std::f64::consts::PI - 2.0 * (1.0f64 / 3.0).acos());
        let mut last = f64::INFINITY;
        for n in [500, 4000, 32_000] {
            let map = Roadmap::build(&ws, [3.0, 0.0], &PathLength, n, &mut roadmap_rng(5)).unwrap();
            let q = map.query(&ws, &PathLength, [-3.0, 0.0]);
            let path = q.path.expect("a path");
            assert!(path.windows(2).all(|w| ws.segment_is_free(w[0], w[1])));
            assert!((PathLength.path(&path) - q.cost).abs() < 1e-9 * q.cost);
            assert!(q.cost >= want - 1e-9, "{} below the optimum {want}", q.cost);
            println!("{n} milestones: {} ({:+.3}%)", q.cost, 100.0 * (q.cost / want - 1.0));
            last = last.min(q.cost);
        }
        assert!(last < want * 1.01, "{last} vs {want}");
    }

    /// J* for β = ρ = ū = 1 (tests/baselines.rs, from an independent
    /// fast-marching solver extrapolated to spacing 0; 46.333 is 139/3).
    const J_STAR: [f64; 4] = [54.775, 16.053, 46.333, 77.679];

    #[test]
    fn thesis_costs_converge_toward_j_star_as_milestones_grow_on_free_paths() {
        let ws = thesis_workspace();
        let f = Quadratic::new(&UNIT_COST, THESIS_GOAL);
        let mut gaps = Vec::new();
        for n in [1000, 4000, 16_000] {
            let map = Roadmap::build(&ws, THESIS_GOAL, &f, n, &mut roadmap_rng(1)).unwrap();
            let mut gap = 0.0;
            for (s, want) in THESIS_STARTS.iter().zip(J_STAR) {
                let q = map.query(&ws, &f, *s);
                let path = q.path.expect("a path");
                assert_eq!((path[0], *path.last().unwrap()), (*s, THESIS_GOAL));
                assert!(ws.path_clearance(&path) > 0.0, "{s:?}: the path touches an obstacle");
                let cost = f.path(&path);
                assert!((cost - q.cost).abs() < 1e-9 * cost);
                assert!(cost >= want * (1.0 - 2e-3), "{s:?}: {cost} below J* {want}");
                gap += (cost / want - 1.0) / 4.0;
            }
            println!("{n} milestones: mean gap {:+.3}% ({} edges, {:?})", 100.0 * gap, map.edges(), map.work());
            gaps.push(gap);
        }
        assert!(gaps[2] < gaps[0] && gaps[2] < 0.01, "{gaps:?}");
    }

    #[test]
    fn same_seed_gives_the_same_roadmap_and_another_seed_does_not() {
        let ws = thesis_workspace();
        let f = Quadratic::new(&UNIT_COST, THESIS_GOAL);
        let answer = |seed: u64| {
            let map = Roadmap::build(&ws, THESIS_GOAL, &f, 3000, &mut roadmap_rng(seed)).unwrap();
            THESIS_STARTS.iter().map(|s| map.query(&ws, &f, *s).path.unwrap()).collect::<Vec<_>>()
        };
        assert_eq!(answer(3), answer(3));
        assert_ne!(answer(3), answer(4));
    }

    /// Everything a row takes from a roadmap and a start, bit for bit, and
    /// the roadmap's values.
    fn answers(map: &Roadmap, ws: &Workspace, f: &Scored, starts: &[Point]) -> Vec<(Option<Vec<[u64; 2]>>, u64, usize, Vec<u64>, Vec<u32>)> {
        let bits = |p: &Point| [p[0].to_bits(), p[1].to_bits()];
        starts
            .iter()
            .map(|s| {
                let q = map.query(ws, f, *s);
                (q.path.map(|p| p.iter().map(bits).collect()), q.cost.to_bits(), neighbours(map.len() + 1), map.values.value.iter().map(|v| v.to_bits()).collect(), map.values.next.clone())
            })
            .collect()
    }

    #[test]
    fn goals_on_shared_milestones_answer_as_fresh_roadmaps_bit_for_bit_in_any_order() {
        use hapf_proto::job::{CostParams, Objective};
        let ws = thesis_workspace();
        let points: Vec<Point> = THESIS_STARTS.iter().copied().chain([THESIS_GOAL, [2.5, -4.0]]).collect();
        let params: CostParams = UNIT_COST;
        for objective in [Objective::Length, Objective::Quadratic] {
            let f_of = |goal: Point| Scored::new(objective, &params, goal);
            let fresh: Vec<_> = points
                .iter()
                .map(|&goal| {
                    let map = Roadmap::build(&ws, goal, &f_of(goal), 2500, &mut roadmap_rng(9)).unwrap();
                    (map.work(), answers(&map, &ws, &f_of(goal), &points))
                })
                .collect();
            let base = Milestones::build(&ws, 2500, &mut roadmap_rng(9)).unwrap();
            let orders: [Vec<usize>; 2] = [(0..points.len()).collect(), (0..points.len()).rev().collect()];
            for (pass, order) in orders.iter().enumerate() {
                for &i in order {
                    let goal = points[i];
                    let map = base.roadmap(&ws, goal, &f_of(goal)).unwrap();
                    assert_eq!(map.milestones, 2500);
                    assert!(answers(&map, &ws, &f_of(goal), &points) == fresh[i].1, "{objective:?}, pass {pass}, goal {i}: not the fresh roadmap's answers");
                    let (w, alone) = (map.work(), fresh[i].0);
                    // The first goal starts from nothing: the fresh work.
                    // Every later one re-checks no milestone edge an
                    // earlier one checked; the second pass repeats goals,
                    // so it checks at most the goal's own edges.
                    if pass == 0 && i == order[0] {
                        assert_eq!(w, alone);
                    } else {
                        assert!(w.checked < alone.checked, "{objective:?}, pass {pass}, goal {i}: {w:?} vs fresh {alone:?}");
                    }
                    if pass == 1 {
                        assert!(w.checked <= neighbours(2501) as u64, "{objective:?}, goal {i}: {w:?}");
                        if objective == Objective::Length {
                            assert!(w.costed <= neighbours(2501) as u64, "{objective:?}, goal {i}: {w:?}");
                        }
                    }
                }
            }
            assert!(base.resolved() > 0);
        }
    }

    #[test]
    fn the_process_keeps_the_last_milestones_and_a_shared_roadmap_is_the_fresh_one() {
        let ws = thesis_workspace();
        let f = Scored::Length(PathLength);
        let a = Milestones::shared(&ws, 1200, 4).unwrap();
        let b = Milestones::shared(&ws, 1200, 4).unwrap();
        assert!(Arc::ptr_eq(&a, &b), "the same key reuses the kept milestones");
        let map = Roadmap::shared(&ws, [2.5, -4.0], &f, 1200, 4).unwrap();
        let fresh = Roadmap::build(&ws, [2.5, -4.0], &f, 1200, &mut roadmap_rng(4)).unwrap();
        assert!(answers(&map, &ws, &f, &THESIS_STARTS) == answers(&fresh, &ws, &f, &THESIS_STARTS));
        assert!(!Arc::ptr_eq(&a, &Milestones::shared(&ws, 1200, 5).unwrap()), "another seed, other milestones");
        assert!(!Arc::ptr_eq(&a, &Milestones::shared(&ws, 1201, 4).unwrap()), "another count, other milestones");
        // A goal in an obstacle fails as the fresh build does.
        let blocked = [0.0, 0.0];
        if !ws.is_free(blocked) {
            assert_eq!(Roadmap::shared(&ws, blocked, &f, 1200, 4).err(), Roadmap::build(&ws, blocked, &f, 1200, &mut roadmap_rng(4)).err());
        }
        assert!(Milestones::kept_bytes() > 0);
    }
}
