//! Method `ceiling` (DESIGN.md section 13): the safe controller class
//! u = P(p) k driven by the exact critic, the fast-marching value T of the
//! common functional, through the box projection actor.
//!
//! For ṗ = u and J = ∫ (β|p - p0|² + ρ|u|²) dt with |u| ≤ ū, T (the
//! viscosity solution of |∇T| = c(p), DESIGN.md sections 8-9) is the exact
//! value function, and its Hamiltonian min over |u| ≤ ū of
//! ∇T·u + β|p - p0|² + ρ|u|² is attained at
//!
//!   u*(p) = -∇T(p)/(2ρ), clipped to |u*| ≤ ū   ([`desired_velocity`]).
//!
//! The actor is k(p) = argmin over ε·α ≤ k_i ≤ K·α of |P k - u*|² (plus the
//! Tikhonov term δ of [`GainBox`]), ε = `k_floor`, K = `k_cap`: the class
//! ceiling, the best a k-field of this structure reaches given a perfect
//! critic. With `circulation` W > 0 (the default) the class is the wider one
//! of DESIGN.md section 15, u = P k + R w with |w_j| ≤ W·α, projected over
//! (k, w) ([`GainBox::project_frame_capped`]; the frames carry [P | R],
//! [`crate::field::fielded::Fielded::prepare`]).
//!
//! **The critic** ([`FmmCritic`]): T from [`eikonal::solve`] at `resolution`
//! (0.01 m); node gradients by central differences, one-sided beside a
//! blocked node and never across one (the solver's upwind differences jump
//! at shocks, which Dormand–Prince's error control rejects), bilinear
//! between nodes; the analytic 2√(βρ)(p - p0) inside the seeded disk round
//! the goal; where no corner of p's cell is finite, the box point nearest
//! α·1 (the harmonic controller, which is safe).
//!
//! Decisions, each with its deciding figure (the measurements, the rejected
//! variants and their numbers: docs/ceiling.md):
//! - K = W = 3·10⁷: the smallest box that saturates on 57 seeded starts
//!   near the outer boundary's corners (median gaps 0.003-0.04%, worst
//!   0.48%, against 3.3-32% and 7 unreached at 3·10⁴).
//! - δ = 1e-6: better than 1e-4 on all four tuning rooms with circulation.
//! - **Corner margin** 0.01 m ([`eikonal::solve_clear_of_corners`]): 0.005
//!   m still left two cluttered starts where the map fails, 0.02 m only
//!   added detour. **Wall correction** ([`CeilingPolicy::off_walls`]): 4 of
//!   1,000 forest starts stopped without it.
//! - **Narrow band** ([`CeilingPlan`]): the whole grid at `coarse` (0.04 m)
//!   once per job, then `resolution` within `band` (0.2 m) of each start's
//!   coarse descent: preparation 0.25-0.41 s → 0.02-0.03 s, every gap within
//!   0.03 points of the whole grid's but one start (1.00% against 0.64%).

use crate::baselines::eikonal::{self, Field};
use crate::box_projection::{GainBox, Hjb};
use crate::field::controller::{Controller, Frame, Policy};
use hapf_proto::job::CeilingParams;
use hapf_proto::geometry::Point;
use hapf_proto::workspace::Workspace;
use nalgebra::{DVector, Vector2};
use std::sync::{Arc, OnceLock};

/// The fast-marching critic T and its smooth gradient (module doc).
#[derive(Debug, Clone)]
pub struct FmmCritic {
    pub field: Field,
    goal: Vector2<f64>,
    /// The equation T solves; its free-space gradient serves the seed disk.
    hjb: Hjb,
    /// When `field` is solved in a band: the band, and the coarse critic
    /// that serves the points outside it.
    outside: Option<Box<(eikonal::Band, Arc<FmmCritic>)>>,
}

impl FmmCritic {
    /// Solves T at spacing h.
    pub fn solve(ws: &Workspace, goal: Point, hjb: impl Into<Hjb>, h: f64) -> Result<FmmCritic, String> {
        FmmCritic::solve_clear_of_corners(ws, goal, hjb, h, 0.0)
    }

    /// [`FmmCritic::solve`] with every polygon vertex's disk of radius
    /// `corner_margin` blocked ([`eikonal::solve_clear_of_corners`]).
    pub fn solve_clear_of_corners(ws: &Workspace, goal: Point, hjb: impl Into<Hjb>, h: f64, corner_margin: f64) -> Result<FmmCritic, String> {
        let hjb = hjb.into();
        let field = eikonal::solve_clear_of_corners(ws, goal, &hjb.functional(goal), h, corner_margin)?;
        Ok(FmmCritic::from_field(field, hjb))
    }

    /// The critic of a solved field. Its node gradients are taken on
    /// demand ([`FmmCritic::node_gradient`]): a rollout reads a few hundred
    /// cells, so a table over every node (a million at 0.01 m on the thesis
    /// square, 16 MB) was preparation time spent on nodes never read.
    pub fn from_field(field: Field, hjb: impl Into<Hjb>) -> FmmCritic {
        let goal = Vector2::new(field.source[0], field.source[1]);
        FmmCritic { field, goal, hjb: hjb.into(), outside: None }
    }

    /// The critic of a field solved in `band`, with `coarse` outside it.
    pub fn in_band(field: Field, band: eikonal::Band, coarse: Arc<FmmCritic>, hjb: impl Into<Hjb>) -> FmmCritic {
        FmmCritic { outside: Some(Box::new((band, coarse))), ..FmmCritic::from_field(field, hjb) }
    }

    /// ∇T at node (i, j): central differences where both neighbours along
    /// an axis are finite, one-sided towards the finite one where only one
    /// is, 0 along an axis with none (module doc); None where T is not
    /// finite.
    fn node_gradient(&self, i: usize, j: usize) -> Option<[f64; 2]> {
        let (nx, ny, h) = (self.field.nx, self.field.ny, self.field.h);
        let t = &self.field.t;
        let k = self.field.index(i, j);
        if !t[k].is_finite() {
            return None;
        }
        let axis = |lo: Option<usize>, hi: Option<usize>| -> f64 {
            let lo = lo.map(|i| t[i]).filter(|v| v.is_finite());
            let hi = hi.map(|i| t[i]).filter(|v| v.is_finite());
            match (lo, hi) {
                (Some(a), Some(b)) => (b - a) / (2.0 * h),
                (Some(a), None) => (t[k] - a) / h,
                (None, Some(b)) => (b - t[k]) / h,
                (None, None) => 0.0,
            }
        };
        let gx = axis((i > 0).then(|| k - 1), (i + 1 < nx).then(|| k + 1));
        let gy = axis((j > 0).then(|| k - nx), (j + 1 < ny).then(|| k + nx));
        Some([gx, gy])
    }

    /// T(p) (bilinear, as the `optimal` method reads it).
    pub fn value(&self, p: Vector2<f64>) -> Option<f64> {
        self.field.value_at([p.x, p.y])
    }

    /// ∇T(p): analytic in the seed disk, else the bilinear interpolation of
    /// the node gradients; None where no corner of p's cell is finite.
    pub fn gradient(&self, p: Vector2<f64>) -> Option<Vector2<f64>> {
        let d = p - self.goal;
        if d.norm() <= self.field.seed_radius {
            return Some(self.hjb.seed_gradient(d));
        }
        match (self.field.interpolate([p.x, p.y], |i, j| self.node_gradient(i, j)), &self.outside) {
            (Some(g), _) => Some(Vector2::new(g[0], g[1])),
            (None, Some(o)) if !o.0.contains([p.x, p.y]) => o.1.gradient(p),
            (None, _) => None,
        }
    }
}

/// The `ceiling` policy: k(p) = box projection of u* = -∇T/(2ρ) clipped to ū.
#[derive(Debug, Clone)]
pub struct CeilingPolicy {
    pub critic: FmmCritic,
    pub gains: GainBox,
    /// The improvement u*(∇T) and ū.
    hjb: Hjb,
    /// The workspace, for the wall correction of [`CeilingPolicy::desired`].
    ws: Workspace,
    /// b: within clearance b of a wall, u*'s component into it is removed
    /// (in part, fully at the wall); 2h.
    wall_band: f64,
}

impl CeilingPolicy {
    /// Builds the policy of one job: one fast-marching solve at
    /// `params.resolution` (the method's training time).
    pub fn build(ws: &Workspace, goal: Point, hjb: impl Into<Hjb>, params: &CeilingParams) -> Result<CeilingPolicy, String> {
        let hjb = hjb.into();
        let critic = FmmCritic::solve_clear_of_corners(ws, goal, hjb, params.resolution, params.corner_margin)?;
        CeilingPolicy::with_critic(ws, critic, hjb, params)
    }

    /// The policy of a solved critic.
    pub fn with_critic(ws: &Workspace, critic: FmmCritic, hjb: impl Into<Hjb>, params: &CeilingParams) -> Result<CeilingPolicy, String> {
        let hjb = hjb.into();
        let gains = CeilingPolicy::gain_box(&hjb, params)?;
        let wall_band = 2.0 * critic.field.h;
        Ok(CeilingPolicy { critic, gains, hjb, ws: ws.clone(), wall_band })
    }

    /// The actor's gain box, or why the settings allow none (ρ must be
    /// positive: u* = -∇T/(2ρ)).
    fn gain_box(hjb: &Hjb, params: &CeilingParams) -> Result<GainBox, String> {
        let gains = GainBox::new(params.k_floor, params.k_cap, params.tikhonov)?.with_circulation(params.circulation)?;
        hjb.check("ceiling")?;
        Ok(gains)
    }

    /// The desired velocity u*(p), or None where the critic has no gradient.
    pub fn desired(&self, p: Vector2<f64>) -> Option<Vector2<f64>> {
        self.critic.gradient(p).map(|g| self.off_walls(p, self.hjb.desired(g)))
    }

    /// u*'s wall correction: with c the clearance of p and n = ∇c its
    /// outward wall normal, within c < b
    ///
    ///   u ← u - s·min(0, u·n)·n,   s = 1 - c/b,
    ///
    /// so u points into no wall at the wall itself, and is unchanged from
    /// c = b on (continuous in p). The exact value's optimal velocity never
    /// points into an obstacle (a geodesic meets a wall tangentially); the
    /// staircased grid's interpolated gradient does, within a cell or two
    /// of a wall. Where the normal is ill-defined (|∇c| < 1/2, on the
    /// clearance's ridge at a corner) u is left alone.
    fn off_walls(&self, p: Vector2<f64>, u: Vector2<f64>) -> Vector2<f64> {
        let b = self.wall_band;
        let c = self.ws.clearance([p.x, p.y]);
        if !(c < b) {
            return u;
        }
        const E: f64 = 1e-6;
        let at = |dx: f64, dy: f64| self.ws.clearance([p.x + dx, p.y + dy]);
        let n = Vector2::new(at(E, 0.0) - at(-E, 0.0), at(0.0, E) - at(0.0, -E)) / (2.0 * E);
        let (len, inward) = (n.norm(), u.dot(&n));
        if len < 0.5 || inward >= 0.0 {
            return u;
        }
        let n = n / len;
        u - n * ((1.0 - (c / b).max(0.0)) * u.dot(&n))
    }
}

impl Policy for CeilingPolicy {
    fn gains(&self, _ctl: &Controller, frame: &Frame) -> DVector<f64> {
        match self.desired(frame.p) {
            Some(u) => self.gains.project_frame_capped(frame, u, self.hjb.cost.u_max),
            // The box point nearest α·1, with no circulation.
            None => self.gains.centre(frame.k_len, frame.pm.ncols(), frame.alpha),
        }
    }
    fn supervised_fallback(&self, frame: &Frame) -> Option<DVector<f64>> {
        Some(self.gains.centre(frame.k_len, frame.pm.ncols(), frame.alpha))
    }
}

/// `ceiling`'s preparation for one job (the rows' train_s) and its policy
/// for each start (module doc, "Narrow band"): with `band` r > 0, a coarse
/// solve at `coarse` once per job, and per start the fine critic on the
/// nodes within r of the start's descent down the coarse T
/// ([`eikonal::band_around`], [`eikonal::solve_in_band`]); with r = 0, one
/// fine solve over the whole grid.
#[derive(Debug, Clone)]
pub enum CeilingPlan {
    Whole(CeilingPolicy),
    /// The coarse critic is shared by every start's policy; the whole
    /// fine grid's policy is built once, on first use ([`CeilingPlan::whole`]).
    Banded { coarse: Arc<FmmCritic>, whole: OnceLock<Result<CeilingPolicy, String>>, ws: Workspace, goal: Point, hjb: Hjb, params: CeilingParams },
}

/// A start's `ceiling` policy: the job's whole-grid one, or its own.
pub enum StartPolicy<'a> {
    Shared(&'a CeilingPolicy),
    Own(Box<CeilingPolicy>),
}

impl StartPolicy<'_> {
    pub fn policy(&self) -> &CeilingPolicy {
        match self {
            StartPolicy::Shared(p) => p,
            StartPolicy::Own(p) => p,
        }
    }
}

impl Policy for StartPolicy<'_> {
    fn gains(&self, ctl: &Controller, frame: &Frame) -> DVector<f64> {
        self.policy().gains(ctl, frame)
    }
    fn supervised_fallback(&self, frame: &Frame) -> Option<DVector<f64>> {
        self.policy().supervised_fallback(frame)
    }
}

impl CeilingPlan {
    /// The job's preparation: the coarse solve, or the whole fine one.
    pub fn prepare(ws: &Workspace, goal: Point, hjb: impl Into<Hjb>, params: &CeilingParams) -> Result<CeilingPlan, String> {
        let hjb = hjb.into();
        if params.band > 0.0 {
            CeilingPolicy::gain_box(&hjb, params)?;
            let coarse = FmmCritic::solve_clear_of_corners(ws, goal, hjb, params.coarse, params.corner_margin)?;
            Ok(CeilingPlan::Banded { coarse: Arc::new(coarse), whole: OnceLock::new(), ws: ws.clone(), goal, hjb, params: *params })
        } else {
            CeilingPolicy::build(ws, goal, hjb, params).map(CeilingPlan::Whole)
        }
    }

    /// The policy on the whole fine grid: the job's own with `band` = 0,
    /// else solved on first use and kept (for every start the coarse grid
    /// cannot join to the goal, and for fields over the workspace).
    pub fn whole(&self) -> Result<&CeilingPolicy, String> {
        match self {
            CeilingPlan::Whole(p) => Ok(p),
            CeilingPlan::Banded { whole, ws, goal, hjb, params, .. } => whole.get_or_init(|| CeilingPolicy::build(ws, *goal, *hjb, params)).as_ref().map_err(Clone::clone),
        }
    }

    /// The policy from `start`: the fine critic in the band around the
    /// coarse descent from it, or the whole grid's ([`CeilingPlan::whole`])
    /// where that descent fails (a start the coarse grid cannot join to
    /// the goal).
    pub fn policy_at(&self, start: Point) -> Result<StartPolicy<'_>, String> {
        let CeilingPlan::Banded { coarse, ws, goal, hjb, params, .. } = self else {
            return self.whole().map(StartPolicy::Shared);
        };
        let Ok(path) = coarse.field.descend(ws, start) else {
            return self.whole().map(StartPolicy::Shared);
        };
        let h = params.resolution;
        let band = eikonal::band_around(ws, h, &path, params.band)?;
        let field = eikonal::solve_in_band(ws, *goal, &hjb.functional(*goal), h, params.corner_margin, Some(&band))?;
        let critic = FmmCritic::in_band(field, band, Arc::clone(coarse), *hjb);
        CeilingPolicy::with_critic(ws, critic, *hjb, params).map(|p| StartPolicy::Own(Box::new(p)))
    }
}

/// A whole-workspace ceiling policy flies the same from every start.
impl crate::field::fielded::ForStart for CeilingPolicy {
    type Policy<'a> = &'a CeilingPolicy;
    fn for_start(&self, _: Point) -> Result<&CeilingPolicy, String> {
        Ok(self)
    }
    fn whole(&self) -> Result<&CeilingPolicy, String> {
        Ok(self)
    }
    fn value(&self, p: Vector2<f64>) -> f64 {
        self.critic.value(p).unwrap_or(f64::NAN)
    }
}

impl crate::field::fielded::ForStart for CeilingPlan {
    type Policy<'a> = StartPolicy<'a>;
    fn for_start(&self, start: Point) -> Result<StartPolicy<'_>, String> {
        self.policy_at(start)
    }
    fn whole(&self) -> Result<StartPolicy<'_>, String> {
        self.whole().map(StartPolicy::Shared)
    }
    /// The fast-marching T of the whole-workspace critic.
    fn value(&self, p: Vector2<f64>) -> f64 {
        self.whole().ok().and_then(|c| c.critic.value(p)).unwrap_or(f64::NAN)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cost::{Functional, Quadratic};
    use hapf_proto::job::CostParams;
    use hapf_proto::geometry as g;

    use hapf_proto::fixtures::square;

    #[test]
    fn critic_gradient_matches_the_analytic_free_space_gradient() {
        // No cap: T = √(βρ)|p - p0|², ∇T = 2√(βρ)(p - p0). β = 2, ρ = 0.5.
        let ws = square("");
        let cost = CostParams { beta: 2.0, rho: 0.5, u_max: f64::INFINITY };
        let goal = [1.0, 1.0];
        let critic = FmmCritic::solve(&ws, goal, &cost, 0.02).unwrap();
        let mut worst: f64 = 0.0;
        for p in [[-4.0, 0.0], [0.0, 4.0], [1.0, -4.0], [4.0, -4.0], [1.3, 1.1], [-2.7, 3.3], [1.05, 0.98]] {
            let p = Vector2::new(p[0], p[1]);
            let want = (p - Vector2::new(goal[0], goal[1])) * 2.0;
            let got = critic.gradient(p).unwrap();
            let err = (got - want).norm() / want.norm();
            worst = worst.max(err);
            assert!(err < 1e-2, "{p}: {got} vs {want}");
        }
        // At a seed-disk point the gradient is the analytic one exactly.
        let p = Vector2::new(1.01, 1.0);
        assert!((critic.gradient(p).unwrap() - Vector2::new(0.02, 0.0)).norm() < 1e-15);
        println!("worst relative gradient error in free space at 0.02 m: {worst:.2e}");
    }

    #[test]
    fn critic_gradient_matches_the_capped_free_space_gradient() {
        // ū = 1: |∇T| = c(r) = βr²/ū + ρū beyond r_cap = 1, along p - p0.
        let ws = square("");
        let cost = CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 };
        let q = Quadratic::new(&cost, [1.0, 1.0]);
        let critic = FmmCritic::solve(&ws, [1.0, 1.0], &cost, 0.02).unwrap();
        for p in [[-4.0, 0.0], [3.0, 3.5], [1.0, -4.0], [1.5, 1.2]] {
            let d = g::sub(p, [1.0, 1.0]);
            let r = g::norm(d);
            let want = Vector2::new(d[0], d[1]) * (q.rate_at_radius(r) / r);
            let got = critic.gradient(Vector2::new(p[0], p[1])).unwrap();
            assert!((got - want).norm() < 1e-2 * want.norm(), "{p:?}: {got} vs {want}");
        }
    }

    /// The disk of radius 5 as a 256-gon (the synthetic map's domain).
    fn disk_ws() -> Workspace {
        hapf_proto::fixtures::disk(256)
    }

    #[test]
    fn ceiling_in_a_free_disk_flies_the_straight_optimum() {
        // Goal at the centre of the synthetic disk map with no obstacle: the
        // harmonic field is radial, u* is radial, so the rollout is the
        // straight line and J_path = √(βρ) r² (no cap) or the capped closed
        // form ∫_0^1 2r dr + ∫_1^3 (r² + 1) dr = 1 + 26/3 + 2 (ū = 1).
        use crate::field::controller::synthetic::DiskMap;
        use crate::field::rollout::{rollout, PolicyFlow};
        use hapf_proto::job::RolloutParams;
        let ws = disk_ws();
        let map = DiskMap { radius: 5.0, obstacles: vec![] };
        let params = CeilingParams { resolution: 0.02, ..CeilingParams::DEFAULT };
        for (u_max, want) in [(100.0, 9.0), (1.0, 1.0 + 26.0 / 3.0 + 2.0)] {
            let cost = CostParams { beta: 1.0, rho: 1.0, u_max };
            let ctl = Controller::new(&map, [0.0, 0.0], &cost, 1.0).unwrap();
            let pol = CeilingPolicy::build(&ws, [0.0, 0.0], &cost, &params).unwrap();
            let out = rollout(&PolicyFlow { ctl: &ctl, policy: &pol }, &ws, [3.0, 0.0], [0.0, 0.0], &cost, &RolloutParams::DEFAULT);
            assert!(out.reached, "{}", out.reason);
            // The rollout stops 1e-2 from the goal, which costs ε² less.
            assert!((out.cost - want).abs() < 5e-3 * want, "ū = {u_max}: J_path {} vs {want}", out.cost);
            assert!(out.max_speed <= u_max * (1.0 + 1e-9));
        }
    }

    #[test]
    fn wall_correction_removes_the_inward_component_within_the_band_only() {
        // A disk of radius 1 at (-2, 0.5); b = 2h = 0.04. Along the ray to
        // the left of the disk, the outward normal is (-1, 0).
        let ws = square("[[obstacle]]\ndisk = { center = [-2.0, 0.5], radius = 1.0 }\n");
        let params = CeilingParams { resolution: 0.02, ..CeilingParams::DEFAULT };
        let pol = CeilingPolicy::build(&ws, [1.0, 1.0], &UNIT_COST_FOR_TESTS, &params).unwrap();
        let b = pol.wall_band;
        assert_eq!(b, 0.04);
        let into = Vector2::new(0.6, 0.8); // 0.6 of it into the wall (+x)
        for c in [1e-4, 0.01, 0.02, 0.039, 0.041, 0.2] {
            let p = Vector2::new(-3.0 - c, 0.5);
            let u = pol.off_walls(p, into);
            let s = (1.0 - c / b).max(0.0);
            let want = Vector2::new(0.6 * (1.0 - s), 0.8);
            assert!((u - want).norm() < 1e-6, "clearance {c}: {u} vs {want}");
            // A velocity away from the wall is never changed.
            assert_eq!(pol.off_walls(p, -into), -into);
        }
    }

    const UNIT_COST_FOR_TESTS: CostParams = CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 };

    #[test]
    fn a_banded_plan_steers_as_the_whole_grid_near_the_path_and_by_the_coarse_critic_outside() {
        let ws = square("[[obstacle]]\ndisk = { center = [-2.0, 0.5], radius = 1.0 }\n");
        let (goal, start) = ([1.0, 1.0], [-4.0, 0.0]);
        let banded = CeilingParams { resolution: 0.02, coarse: 0.08, band: 0.2, ..CeilingParams::DEFAULT };
        let plan = CeilingPlan::prepare(&ws, goal, &UNIT_COST_FOR_TESTS, &banded).unwrap();
        let whole = CeilingPlan::prepare(&ws, goal, &UNIT_COST_FOR_TESTS, &CeilingParams { band: 0.0, ..banded }).unwrap();
        let (own, all) = (plan.policy_at(start).unwrap(), whole.policy_at(start).unwrap());
        let (own, all) = (own.policy(), all.policy());
        assert!(own.critic.field.nx * own.critic.field.ny < all.critic.field.nx * all.critic.field.ny / 2, "the band's grid is a part of the whole");
        // Along the whole critic's own descent, 0.05 m and more from the
        // disk and the goal, u* is the same to 2% (1.1% at most, beside the
        // disk, where the band's T differs by 1e-4: eikonal's band test).
        let path = all.critic.field.descend(&ws, start).unwrap();
        let mut checked = 0;
        for p in path.iter().filter(|p| ws.clearance(**p) > 0.05 && g::dist(**p, goal) > 0.05) {
            let p = Vector2::new(p[0], p[1]);
            let (a, b) = (own.desired(p).unwrap(), all.desired(p).unwrap());
            assert!((a - b).norm() <= 2e-2 * b.norm(), "{p}: {a} against {b}");
            checked += 1;
        }
        assert!(checked > 100, "{checked} points checked");
        // Far outside the band the coarse critic serves: u* still points
        // roughly downhill to the goal.
        let far = Vector2::new(4.0, 4.0);
        let u = own.desired(far).expect("the coarse critic serves outside the band");
        assert!(u.dot(&(Vector2::new(goal[0], goal[1]) - far)) > 0.9 * u.norm() * (Vector2::new(goal[0], goal[1]) - far).norm());
    }

    #[test]
    fn a_start_the_coarse_grid_cannot_join_to_the_goal_gets_the_whole_fine_grid() {
        // Two floating walls across the square, 0.06 m apart and 0.03 m
        // from the sides: the gaps are open at 0.02 m and shut at 0.08 m
        // (no coarse node lies in them), so the coarse descent from above
        // the walls fails and the start's critic is the whole grid's.
        let ws = square("[[obstacle]]\npolygon = [[-4.97, 2.0], [-0.03, 2.0], [-0.03, 2.2], [-4.97, 2.2]]\n[[obstacle]]\npolygon = [[0.03, 2.0], [4.97, 2.0], [4.97, 2.2], [0.03, 2.2]]\n");
        let params = CeilingParams { resolution: 0.02, coarse: 0.08, band: 0.2, ..CeilingParams::DEFAULT };
        let plan = CeilingPlan::prepare(&ws, [1.0, 1.0], &UNIT_COST_FOR_TESTS, &params).unwrap();
        let CeilingPlan::Banded { coarse, .. } = &plan else { panic!("a banded plan") };
        assert!(coarse.value(Vector2::new(0.0, 4.0)).is_none(), "the coarse grid shuts the gap");
        let own = plan.policy_at([0.0, 4.0]).unwrap();
        let field = &own.policy().critic.field;
        assert_eq!((field.nx, field.ny), (501, 501), "the whole fine grid");
        assert!(own.policy().critic.value(Vector2::new(0.0, 4.0)).is_some_and(f64::is_finite));
    }

    #[test]
    fn gradient_is_never_taken_across_an_obstacle() {
        // Beside a disk, every node gradient is finite, and none is built
        // from a blocked (+∞) neighbour: it stays near |∇T| = c.
        let ws = square("[[obstacle]]\ndisk = { center = [-2.0, 0.5], radius = 1.0 }\n");
        let cost = CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 };
        let q = Quadratic::new(&cost, [1.0, 1.0]);
        let critic = FmmCritic::solve(&ws, [1.0, 1.0], &cost, 0.02).unwrap();
        for k in 0..360 {
            let t = k as f64 * std::f64::consts::TAU / 360.0;
            let p = Vector2::new(-2.0 + 1.03 * t.cos(), 0.5 + 1.03 * t.sin());
            let gr = critic.gradient(p).unwrap();
            let c = q.rate([p.x, p.y]);
            assert!(gr.iter().all(|v| v.is_finite()) && gr.norm() < 1.6 * c, "{p}: |∇T| = {} vs c = {c}", gr.norm());
        }
    }
}
