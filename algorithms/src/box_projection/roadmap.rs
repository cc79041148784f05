//! Method `roadmap` (DESIGN.md section 15): a critic learned from the
//! training samples by Bellman backups on the samples themselves, and the
//! safe box projection actor of `ceiling`.
//!
//! **Critic.** The MDP on S ∪ {p0}, S the N training samples
//! ([`samples::uniform`], as `offline` draws them but with no controller
//! frame required, [`RoadmapPolicy::train`]): the states are the
//! points, an action is a move to one of the k nearest along a free
//! segment, and it costs the common functional J along that segment
//! (DESIGN.md section 8), as RRT* scores edges. The model is deterministic,
//! so value iteration is a Dijkstra from p0, giving V on every sample (the
//! same graph code as `prm_star`). One more action: the straight move to p0
//! wherever that segment is free. There it is the optimum (J_free is a
//! lower bound on the value everywhere and the segment attains it), so V is
//! exact wherever p0 is in sight, and the graph's polyline error (+3 to +7%
//! at k = 16 in free space, measured without it) is left only behind
//! obstacles. There the Dijkstra is any-angle
//! ([`SampleGraph::values_any_angle_from`], Theta*'s relaxation: relaxing
//! u → v also tries V(next(u)) + J(next(u) → v) along the straight segment
//! when it is free), so a path bends only where an obstacle makes it;
//! every V is still the cost of a free polyline, never below the optimum.
//! `prm_star` keeps the plain graph Dijkstra ([`SampleGraph::values_from`]).
//!
//! **∇V at a point p** (the rollout asks at every step): a local linear
//! least-squares fit, Gaussian-weighted, of the residual r = V - J_free
//! over the `fit` nearest samples that see p (free segment):
//!
//!   min over (a, g) of Σ w_i (r_i - a - g·(x_i - p))²,
//!
//! w_i = (1 - |x_i - p|²/h²)², h the distance of the first visible sample
//! left out (the (fit + 1)-th; the candidates' reach when fewer see p), and
//! ∇V(p) = ∇J_free(p) + g. The weight vanishes at h, so a sample enters or
//! leaves the fit at weight 0 and ∇V is continuous except where an
//! obstacle hides a sample (with h the farthest kept sample and a Gaussian
//! weight, the farthest entered at e^-1 and ∇V jumped: a test).
//! J_free(p) = J(p0 → p) along the straight segment (closed form of
//! [`Quadratic`]) is the exact value where obstacles do not matter, smooth,
//! and carries V's curvature near the goal (V ≈ √(βρ)|p - p0|² there), so
//! the fit only has to carry the obstacles' effect, which varies on the
//! scale of the obstacles. Within `exact_radius` of p0 the analytic
//! ∇J_free is used alone (the graph's polyline error is largest relative
//! to V there). Samples behind an obstacle are left out of the fit, so V's
//! kinks at obstacles do not leak across them.
//!
//! **Actor.** u* = -∇V/(2ρ) clipped to ū ([`desired_velocity`]), then the
//! box projection k = argmin over ε·α ≤ k_i ≤ K·α of |P k - u*|² + δ‖P‖²|k - α·1|²
//! with |P k| ≤ ū ([`GainBox::project_capped`]): every gain is positive, so
//! the thesis's safety argument holds (DESIGN.md section 13). Where no
//! sample sees p, the gains fall back to the box point nearest α·1 (the
//! harmonic controller, which is safe).
//! A rollout that stalls (a fitted ∇V that flips across an obstacle's
//! shadow) is supervised ([`crate::field::supervision`]): OMPL's 100
//! queries 91 → 95 reached, the rows reached without a stall unchanged.
//!
//! Defaults (`RoadmapParams::DEFAULT`), measured with
//! `examples/roadmap_measure.rs` on 12 seeded random starts (seed 7,
//! clearance ≥ 0.2 m) of each of the thesis square (goal (1, 1)), the
//! U-room and the cluttered room (goal (1.5, 1.5)), never on the thesis
//! starts or the 40 starts of experiments/nonconvex_random.toml; gaps
//! against fast marching at 0.02 m, median per workspace:
//! - K = `k_cap` 20: +0.66% / +2.99% / +10.1%; K = 100: +0.01% / +0.30% /
//!   +5.7%, every start reached at both, least clearance 0.073 / 0.139 /
//!   0.031 m at K = 100. Default 100 (the thesis square's one start
//!   worse than `harmonic` at K = 20 was not at K = 100).
//! - The straight move to p0 as an action: thesis square +0.83% → +0.66%
//!   (K = 20), U-room unchanged; it makes V exact in free space.
//! - Circulation W (`ceiling`'s vortex columns, the projection over (k, w)):
//!   medians W = 0 / 20 / 100 on the U-room +0.30 / +0.01 / +0.01%, the
//!   cluttered room +5.7 / +6.6 / +10.0%, the forest +2.9 / +2.5 / +1.4%
//!   (12 starts each, seed 7); starts worse than `harmonic` 0 / 2 / 1;
//!   least clearance 0.031 / 0.011 / 0.009 m. W = 100 mends the U-room's
//!   worst start (+66.6% at W = 0 to +0.34%) but doubles the cluttered
//!   room's median: the vortex columns follow the fitted ∇V's errors near
//!   obstacles as faithfully as its truths. Default W = 0, an axis.
//! - N = 2000, k = 16, fit 16, ε = 0.05, δ = 1e-4 are the prototype's
//!   (reference/class_ceiling.md) and `ceiling`'s; not swept for lack of time.
//! - Any-angle V and the compact weights (issue 20's time-to-match): 40
//!   seeded random starts (seed 7) of each workspace, roadmap alone, mean
//!   gap / worst / plan CPU a start / closed-loop evaluations a rollout;
//!   V's 90% quantile of V/T - 1 on the samples:
//!
//!   | workspace | before (graph V, Gaussian) | any-angle only | compact only | both (default) |
//!   |:---|---:|---:|---:|---:|
//!   | thesis square | 0.72% / 5.31% / 8.5 ms / 724 | 0.59% / 3.61% / 7.5 ms / 672 | 0.75% / 6.35% / 4.8 ms / 448 | 0.60% / 3.77% / 4.2 ms / 427 |
//!   | U-room | 8.53% / 66.6% / 20.1 ms / 1447 | 8.20% / 66.3% / 18.4 ms / 1410 | 8.63% / 67.6% / 5.1 ms / 470 | 8.35% / 67.6% / 4.6 ms / 425 |
//!   | cluttered | 6.28% / 21.9% / 26.1 ms / 1308 | 6.12% / 21.4% / 21.6 ms / 1109 | 6.42% / 23.6% / 19.2 ms / 820 | 6.14% / 23.1% / 13.4 ms / 721 |
//!   | forest (39 of 40 reached in every column) | median 2.92% / 38.7 ms / 1021 | 2.61% / 42.9 ms / 1084 | 3.09% / 26.2 ms / 749 | 2.63% / 23.6 ms / 755 |
//!   | thin walls | 7.34% / 40.9% / 25.2 ms / 1640 | 7.22% / 41.3% / 23.1 ms / 1403 | 7.37% / 40.7% / 15.5 ms / 986 | 7.24% / 41.2% / 15.3 ms / 860 |
//!
//!   V/T - 1 at 90%: thesis 5.07 → 2.91%, U-room 4.00 → 2.76%, cluttered
//!   7.42 → 4.91%, forest 4.88 → 2.39%, thin walls 9.69 → 7.71% (any-angle;
//!   the weights do not change V). Training CPU unchanged (0.02-0.04 s).
//!   The rough field of the Gaussian fit cost the integrator its steps
//!   behind obstacles (1,100-1,900 evaluations there against 250 in
//!   sight of the goal); the compact weights halve that. The visibility
//!   checks test only the obstacles near p (`Nearby`, exact), a further
//!   1.3-1.8x per evaluation on the thesis square and the forest.
//!   Read afterwards on the targets (not tuned there), before → after:
//!   thesis starts (seeds 0-2, median) +3.62 / +6.30 / 0.00 / +1.76% →
//!   +3.23 / +9.95 / 0.00 / +2.46% (the start (0, 4) worse at every seed);
//!   rollout CPU on the thesis starts 3-11 ms; the random-start sweeps
//!   (seed 0, 40 starts, all reached both times), median / worst:
//!   nonconvex 2.90 / 44.6% → 2.89 / 44.6%, forest 3.66 / 37.2% → 3.85 /
//!   37.0%, thin walls 6.82 / 29.2% → 6.97 / 29.3%.
//!
//! Nothing in training is a grid solve: drawing the samples, the k-NN
//! graph, and one Dijkstra. Training time is O(N k) edge work (lazy, see
//! [`crate::baselines::roadmap_graph`]; the any-angle tries add at most one
//! segment a relaxation) plus O(N log N); a gradient is one k-nearest
//! query, about `fit` segment checks against the obstacles near p and a
//! 3 x 3 solve.

use crate::baselines::neighbours::{BucketGrid, Neighbour};
use crate::baselines::roadmap_graph::SampleGraph;
use crate::cost::{Functional, Scored};
use crate::box_projection::{GainBox, Hjb};
use crate::field::controller::{Controller, Frame, Policy};
use crate::thesis::samples;
use hapf_proto::geometry::{self as g, Point};
pub use hapf_proto::job::RoadmapParams;
use hapf_proto::workspace::{Obstacle, Workspace};
use nalgebra::{DVector, Matrix3, Vector2, Vector3};

/// V on the samples and the local fit of ∇V (module doc).
pub struct RoadmapCritic {
    /// Samples with a finite V, V there, and the residual V - J_free there.
    points: Vec<Point>,
    values: Vec<f64>,
    residuals: Vec<f64>,
    grid: BucketGrid,
    /// The objective's functional: the free-space value the fit is a
    /// residual from.
    free: Scored,
    goal: Point,
    fit: usize,
    exact_radius: f64,
}

impl RoadmapCritic {
    /// The graph on `samples` ∪ {goal} with `k` neighbours and its
    /// any-angle Dijkstra from the goal
    /// ([`SampleGraph::values_any_angle_from`]). Fails when the goal is not
    /// free or no sample reaches it.
    pub fn build(ws: &Workspace, goal: Point, hjb: impl Into<Hjb>, samples: Vec<Point>, k: usize, fit: usize, exact_radius: f64) -> Result<RoadmapCritic, String> {
        let hjb = hjb.into();
        if !ws.is_free(goal) {
            return Err(format!("the goal ({}, {}) is not in the free space", goal[0], goal[1]));
        }
        let free = hjb.functional(goal);
        let mut points = samples;
        points.push(goal);
        let source = (points.len() - 1) as u32;
        let mut graph = SampleGraph::symmetric(points, ws.bbox(), k, Some(source));
        let v = graph.values_any_angle_from(ws, &free, source);
        let (points, values): (Vec<Point>, Vec<f64>) = graph.points().iter().zip(&v.value).filter(|(_, v)| v.is_finite()).map(|(p, v)| (*p, *v)).unzip();
        if points.len() < 2 {
            return Err(format!("no training sample reaches the goal along the {k}-nearest-neighbour graph"));
        }
        let residuals = points.iter().zip(&values).map(|(x, v)| v - free.segment(goal, *x)).collect();
        let mut grid = BucketGrid::new(ws.bbox());
        points.iter().for_each(|&p| {
            grid.push(p);
        });
        Ok(RoadmapCritic { points, values, residuals, grid, free, goal, fit: fit.max(3), exact_radius })
    }

    /// The samples reached and V there (the goal last but one is not
    /// guaranteed: order is the graph's).
    pub fn samples(&self) -> (&[Point], &[f64]) {
        (&self.points, &self.values)
    }

    /// ∇J_free(p) = c(r)·(p - p0)/r (0 at p0).
    fn free_gradient(&self, p: Point) -> Vector2<f64> {
        let d = Vector2::new(p[0] - self.goal[0], p[1] - self.goal[1]);
        let r = d.norm();
        if r > 0.0 { d * (self.free.rate_at_radius(r) / r) } else { Vector2::zeros() }
    }

    /// ∇V(p) (module doc), or None where fewer than 3 samples see p.
    ///
    /// The fit's weights have compact support: w_i = (1 - |x_i - p|²/h²)²
    /// with h the distance of the first visible sample left out (the
    /// (fit + 1)-th), so a sample enters or leaves the neighbourhood at
    /// weight 0 and ∇V is continuous in p except where an obstacle hides
    /// a sample.
    pub fn gradient(&self, ws: &Workspace, p: Point) -> Option<Vector2<f64>> {
        let grad_free = self.free_gradient(p);
        if hapf_proto::geometry::dist(p, self.goal) <= self.exact_radius {
            return Some(grad_free);
        }
        let (mut found, mut hint) = (Vec::<Neighbour>::with_capacity(2 * self.fit + 2), f64::NAN);
        // Twice the fit's count, so that samples hidden behind an obstacle
        // can be dropped and the fit still has its count where p sees most.
        self.grid.k_nearest(p, 2 * (self.fit + 1), &mut hint, &mut found);
        found.sort_unstable_by(|a, b| (a.d2.to_bits(), a.id).cmp(&(b.d2.to_bits(), b.id)));
        let reach2 = found.last()?.d2;
        let near = Nearby::new(ws, p, reach2.sqrt());
        let mut seen: Vec<&Neighbour> = found.iter().filter(|nb| near.sees(p, self.points[nb.id as usize])).take(self.fit + 1).collect();
        // h: the (fit + 1)-th visible sample's distance, else the candidates' reach.
        let h2 = if seen.len() > self.fit { seen.pop().map_or(reach2, |nb| nb.d2) } else { reach2 }.max(1e-12);
        if seen.len() < 3 {
            return None;
        }
        let (mut a, mut b) = (Matrix3::<f64>::zeros(), Vector3::<f64>::zeros());
        for nb in &seen {
            let x = self.points[nb.id as usize];
            let w = (1.0 - nb.d2 / h2).powi(2);
            let z = Vector3::new(1.0, x[0] - p[0], x[1] - p[1]);
            a += z * z.transpose() * w;
            b += z * (w * self.residuals[nb.id as usize]);
        }
        // A tiny ridge on the slope keeps collinear neighbourhoods solvable.
        let ridge = 1e-9 * a.trace();
        a[(1, 1)] += ridge;
        a[(2, 2)] += ridge;
        let sol = a.cholesky()?.solve(&b);
        Some(grad_free + Vector2::new(sol[1], sol[2]))
    }
}

/// What a segment from p of length at most r can meet: whether p is inside
/// the outer boundary, the boundary edges and the obstacles whose bounding
/// boxes meet the box p ± r (widened by 1e-9 m against rounding). For such
/// a segment, [`Nearby::sees`] is [`Workspace::segment_is_free`] exactly:
/// an edge or obstacle the segment meets has a bounding box that meets the
/// segment's, which lies in that box (a test). The gradient's visibility
/// checks all start at p and lie within its neighbourhood, so each tests
/// the few obstacles near p rather than all of them.
struct Nearby<'w> {
    inside: bool,
    edges: Vec<(Point, Point)>,
    obstacles: Vec<&'w Obstacle>,
}

impl<'w> Nearby<'w> {
    fn new(ws: &'w Workspace, p: Point, r: f64) -> Nearby<'w> {
        let r = r + 1e-9;
        let (lo, hi) = ([p[0] - r, p[1] - r], [p[0] + r, p[1] + r]);
        let meets = |b: [f64; 4]| b[0] <= hi[0] && b[2] >= lo[0] && b[1] <= hi[1] && b[3] >= lo[1];
        let edges = g::edges(&ws.boundary).filter(|(c, d)| meets([c[0].min(d[0]), c[1].min(d[1]), c[0].max(d[0]), c[1].max(d[1])])).collect();
        let obstacles = ws.obstacles.iter().filter(|o| meets(o.bbox())).collect();
        Nearby { inside: g::point_in_polygon(p, &ws.boundary), edges, obstacles }
    }

    /// Whether the segment ab (a = the p of [`Nearby::new`], |b - a| ≤ r) is free.
    fn sees(&self, a: Point, b: Point) -> bool {
        self.inside && !self.edges.iter().any(|&(c, d)| g::segments_intersect(a, b, c, d)) && !self.obstacles.iter().any(|o| o.hits_segment(a, b))
    }
}

/// The `roadmap` policy: the box projection of u* = -∇V/(2ρ) clipped to ū.
pub struct RoadmapPolicy {
    pub critic: RoadmapCritic,
    pub gains: GainBox,
    ws: Workspace,
    /// The improvement u*(∇V) and ū.
    hjb: Hjb,
}

impl RoadmapPolicy {
    /// The policy of one job: samples, graph, Dijkstra. Its wall time is
    /// the method's training time. The samples are uniform in the free
    /// space with clearance above `margin`, and unlike `offline`'s they are
    /// not required to have a controller frame: the critic reads no frame
    /// at a sample, and evaluating the map at every draw was 60% of the
    /// training (thesis square 0.017 → 0.007 s CPU; the same samples and
    /// rows, since at 0.1 m from every wall the map is valid).
    pub fn train(ws: &Workspace, goal: Point, hjb: impl Into<Hjb>, seed: u64, params: &RoadmapParams) -> Result<RoadmapPolicy, String> {
        let hjb = hjb.into();
        let gains = GainBox::new(params.k_floor, params.k_cap, params.tikhonov)?.with_circulation(params.circulation)?;
        hjb.check("roadmap")?;
        if params.neighbours == 0 || params.samples == 0 {
            return Err(format!("roadmap needs samples > 0 and neighbours > 0, got {} and {}", params.samples, params.neighbours));
        }
        let pts = samples::uniform(ws, params.samples, params.margin, seed, &|_| true)?;
        let pts: Vec<Point> = pts.iter().map(|p| [p.x, p.y]).collect();
        let critic = RoadmapCritic::build(ws, goal, hjb, pts, params.neighbours, params.fit, params.exact_radius)?;
        Ok(RoadmapPolicy { critic, gains, ws: ws.clone(), hjb })
    }

    /// u*(p), or None where the critic has no gradient.
    pub fn desired(&self, p: Vector2<f64>) -> Option<Vector2<f64>> {
        self.critic.gradient(&self.ws, [p.x, p.y]).map(|g| self.hjb.desired(g))
    }
}

impl Policy for RoadmapPolicy {
    fn gains(&self, _ctl: &Controller, frame: &Frame) -> DVector<f64> {
        match self.desired(frame.p) {
            Some(u) => self.gains.project_frame_capped(frame, u, self.hjb.cost.u_max),
            // The box point nearest α·1, with no circulation: the harmonic controller.
            None => self.gains.centre(frame.k_len, frame.pm.ncols(), frame.alpha),
        }
    }
    fn supervised_fallback(&self, frame: &Frame) -> Option<DVector<f64>> {
        Some(self.gains.centre(frame.k_len, frame.pm.ncols(), frame.alpha))
    }
}

/// `roadmap` flies the same policy from every start; its V is known at
/// its samples only (the policy fits ∇V), so its field has no value.
impl crate::field::fielded::ForStart for RoadmapPolicy {
    type Policy<'a> = &'a RoadmapPolicy;
    fn for_start(&self, _: Point) -> Result<&RoadmapPolicy, String> {
        Ok(self)
    }
    fn whole(&self) -> Result<&RoadmapPolicy, String> {
        Ok(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cost::Quadratic;
    use hapf_proto::fixtures::square;
    use hapf_proto::job::CostParams;

    fn workspace(name: &str) -> Workspace {
        Workspace::load(std::path::Path::new(&format!("{}/../experiments/workspaces/{name}.toml", env!("CARGO_MANIFEST_DIR")))).unwrap()
    }

    #[test]
    fn nearby_sees_exactly_what_the_workspace_check_does() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for name in ["thesis_square", "nonconvex", "cluttered", "forest", "thin_walls"] {
            let ws = workspace(name);
            let [x0, y0, x1, y1] = ws.bbox();
            let (mut blocked, mut free) = (0, 0);
            for _ in 0..20_000 {
                let p = [rng.random_range(x0..x1), rng.random_range(y0..y1)];
                let r = rng.random_range(0.01..2.0);
                let near = Nearby::new(&ws, p, r);
                for _ in 0..4 {
                    // b within r of p, the gradient's case (up to the end point exactly at r).
                    let (t, s) = (rng.random_range(0.0..std::f64::consts::TAU), rng.random_range(0.0..=1.0f64).sqrt() * r);
                    let b = [p[0] + s * t.cos(), p[1] + s * t.sin()];
                    let want = ws.segment_is_free(p, b);
                    assert_eq!(near.sees(p, b), want, "{name}: {p:?} -> {b:?}");
                    if want { free += 1 } else { blocked += 1 }
                }
            }
            assert!(blocked > 1000 && free > 1000, "{name}: {blocked} blocked, {free} free");
        }
    }

    #[test]
    fn fitted_gradient_is_continuous_where_visibility_does_not_change() {
        // The compact weights: along a segment that sees every sample near
        // it (in the shadow of the disk at (-2, 0.5), where V - J_free is
        // not zero, 1.5 m from it), ∇V moves by at most a
        // small amount between points 1e-4 m apart, although the
        // neighbourhood changes many times along the way (a Gaussian
        // weight with h the farthest neighbour jumps by e^-1 of a sample's
        // weight there).
        let ws = hapf_proto::fixtures::thesis_workspace();
        let cost = CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 };
        let p = RoadmapParams::DEFAULT;
        let pts = samples::uniform(&ws, p.samples, p.margin, 3, &|_| true).unwrap();
        let pts: Vec<Point> = pts.iter().map(|v| [v.x, v.y]).collect();
        let critic = RoadmapCritic::build(&ws, [1.0, 1.0], &cost, pts, p.neighbours, p.fit, p.exact_radius).unwrap();
        let (a, b) = ([-4.5, 0.0], [-4.5, 1.0]);
        let n = 10_000;
        let grads: Vec<Vector2<f64>> = (0..=n).map(|i| {
            let t = i as f64 / n as f64;
            critic.gradient(&ws, [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]).unwrap()
        }).collect();
        let jump = grads.windows(2).map(|w| (w[1] - w[0]).norm()).fold(0.0, f64::max);
        let scale = grads[0].norm();
        println!("largest change of ∇V over 1e-4 m: {jump:.3e} (|∇V| {scale:.3})");
        assert!(jump < 1e-3 * scale, "{jump} vs |∇V| {scale}");
    }

    #[test]
    fn free_space_value_matches_the_closed_form_within_two_percent() {
        // No obstacle: V = J(p0 → p) on the straight line (the capped closed
        // form of cost.rs), the value the critic must give wherever p0 is in
        // sight (the straight move to p0 is one of its actions), within 2%
        // (it is exact up to rounding).
        let ws = square("");
        let cost = CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 };
        let goal = [1.0, 1.0];
        let p = RoadmapParams::DEFAULT;
        let pts = samples::uniform(&ws, p.samples, p.margin, 3, &|_| true).unwrap();
        let pts: Vec<Point> = pts.iter().map(|v| [v.x, v.y]).collect();
        let critic = RoadmapCritic::build(&ws, goal, &cost, pts, p.neighbours, p.fit, p.exact_radius).unwrap();
        let f = Quadratic::new(&cost, goal);
        let (xs, vs) = critic.samples();
        assert_eq!(xs.len(), p.samples + 1, "every sample reaches the goal in free space");
        let mut errs: Vec<f64> = xs.iter().zip(vs).filter(|(x, _)| hapf_proto::geometry::dist(**x, goal) > 1.0).map(|(x, v)| v / f.segment(goal, *x) - 1.0).collect();
        assert!(errs.iter().all(|e| *e >= -1e-12), "a graph path is never cheaper than the straight line");
        errs.sort_by(|a, b| a.total_cmp(b));
        let (median, worst) = (errs[errs.len() / 2], errs[errs.len() - 1]);
        println!("free-space V / closed form - 1: median {:.3}%, worst {:.3}%", 100.0 * median, 100.0 * worst);
        assert!(worst < 0.02, "worst {worst}");
        // And the fitted gradient points along the free-space gradient.
        for q in [[-3.0, -2.0], [4.0, 3.5], [0.0, 4.0]] {
            let g = critic.gradient(&ws, q).unwrap();
            let want = critic.free_gradient(q);
            assert!((g - want).norm() < 0.05 * want.norm(), "{q:?}: {g} vs {want}");
        }
    }
}
