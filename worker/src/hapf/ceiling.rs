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
//! small Tikhonov term of [`GainBox`]), ε = `k_floor`, K = `k_cap`. This is
//! the class ceiling: the best a k-field of this structure reaches given a
//! perfect critic. With `circulation` W > 0 (the default) the class is the
//! wider one of DESIGN.md section 15, u = P k + R w with |w_j| ≤ W·α, and
//! the actor projects over (k, w) ([`GainBox::project_frame_capped`]); the
//! controller's frames then carry [P | R] ([`crate::hapf::fielded::Fielded::prepare`]).
//!
//! Circulation W, first round (no corner margin; the default was then
//! K = W = 1000), measured on 20 seeded random starts (seed 11, min
//! clearance 0.2) of four workspaces that are not the targets'
//! (worker/examples/circulation_gaps.rs; J* = 2T_0.01 - T_0.02):
//!
//! | setting (K, W, δ) | thin_walls | forest | cluttered | nonconvex |
//! |---|---|---|---|---|
//! | 1000, 0, 1e-4 (thesis class) | med 6.05%, worst 12.5% | 1.03%, 21.3% | 1.34%, 18.6% | 2.54%, 45.8% |
//! | **1000, 1000, 1e-4** | **0.46%, 2.04%** | **0.10%, 5.89%** | **0.10%, 1.24%** | **0.04%, 1.02%** |
//! | 1000, 1000, 1e-6 | 0.30%, 0.77% | 0.04%, 5.89% | 0.08%, 1.03% | 0.04%, 0.28% |
//! | 1000, 5000, 1e-6 | 0.20%, 0.73% | 0.01%, 4.18% | 0.04%, 2 unreached | 0.04%, 0.26% |
//! | 1000, 1000, 1e-8 | 0.38%, 3 unreached | 0.04%, 5.89% | 0.08%, 1.06% | 0.03%, 1 unreached |
//! | 3000, 3000, 1e-8 | unreached ≥ 1 | | 2 unreached | 1 unreached |
//! | 10000, 10000, 1e-8 | 0.18%, 5 unreached | 0.01%, 1.09% | 0.04%, 7 unreached | 0.03%, 1 unreached |
//!
//! δ = 1e-6 is better than δ = 1e-4 everywhere and reached every start
//! (with large gains the Tikhonov pull δ‖M‖²|x - c|² is no longer a
//! relative O(δ): it holds the field back near obstacles), so
//! `CeilingParams::DEFAULT.tikhonov` = 1e-6 is the measured choice with
//! circulation; the constants live in hapf_proto::methods::ceiling.
//!
//! **Corner margin** (`corner_margin` m, default 0.01 m). Every unreached
//! start above stopped where the panel map is invalid, within 1-5 mm of a
//! polygon corner that the bolder field hugs, because the critic's
//! geodesics run through the vertices. The critic's fast marching now
//! blocks a disk of radius m around every polygon vertex
//! ([`eikonal::solve_clear_of_corners`]), so u* rounds corners at m or
//! more; the detour costs at most 0.43·m a right-angle corner. That lifted
//! the gain box's limit. Same program, same starts (seed 11; seed 12 as a
//! second draw), δ = 1e-6, median / worst gap:
//!
//! | K = W, m | thin_walls | forest | cluttered | nonconvex |
//! |---|---|---|---|---|
//! | 1000, 0 (before) | 0.30%, 0.77% | 0.04%, 5.89% | 0.08%, 1.03% | 0.04%, 0.28% |
//! | 3000, 0 | 0.17%, 0.72% | 0.01%, 3.43% | 2 unreached | 0.04%, 0.23% |
//! | 3000, 0.01 | 0.26%, 0.79% | 0.01%, 3.44% | 0.06%, 0.79% | 0.04%, 0.47% |
//! | 3000, 0.02 | 0.48%, 1.69% | 0.01%, 3.44% | 0.08%, 1.22% | 0.04%, 0.51% |
//! | 10000, 0.005 | 0.13%, 0.78% | 0.01%, 1.09% | 2 unreached | 0.04%, 0.25% |
//! | 10000, 0.01 | 0.23%, 0.79% | 0.01%, 1.17% | 0.04%, 0.68% | 0.04%, 0.51% |
//! | **30000, 0.01** | **0.23%, 0.79%** | **0.01%, 0.43%** | **0.04%, 0.67%** | **0.04%, 0.51%** |
//! | seed 12: 1000, 0.01 | 0.34%, 0.93% | 0.01%, 7.66% | 0.32%, 1.50% | 0.02%, 0.36% |
//! | seed 12: 10000, 0.01 | 0.27%, 0.61% | 0.01%, 0.68% | 0.16%, 0.89% | 0.02%, 0.36% |
//! | seed 12: **30000, 0.01** | **0.27%, 0.61%** | **0.01%, 0.45%** | **0.15%, 0.89%** | **0.02%, 0.36%** |
//!
//! Every start was reached in the rows without "unreached". The margin
//! must be at least the 1-5 mm where the map fails (0.005 m left two
//! cluttered starts there); beyond that it only adds detour (0.02 m).
//! K = W = 30000 was at least as good as 10000 on every workspace of both
//! draws, and a rollout took as long (2.42 s against 2.36 s for the 20
//! forest starts). At W = 0 (K = 1000) the margin changed no median by more
//! than 0.12 points. With the corner margin 0 and W = 0 the critic is the
//! plain fast-marching solve, node for node (tested). Coarser critics
//! failed: at 0.02 m (margin 0.02 m) two thin_walls and two cluttered
//! starts stopped unreached, at 0.015 m six thin_walls starts.
//!
//! Measured at the second round's defaults (K = W = 30000, m = 0.01 m, δ = 1e-6; not
//! tuned there), gap against `optimal`'s polished path, seed 0:
//! - thesis starts: +0.42 / +0.80 / +0.00 / +0.39% against 2T_h - T_2h
//!   (+0.43 / +0.81 / 0.00 / +0.39% against `optimal`'s rows in the
//!   thesis sweep's report), all reached, clearance
//!   ≥ 0.010 m (before: +0.43 / +1.05 / +0.00 / +0.39%); at W = 0 with the
//!   same box +0.38 / +0.79 / +0.00 / +0.45%: on the thesis square the class
//!   is not the limit, the critic is (flying u* itself, outside any class,
//!   gives +0.33 / +0.71 / 0.00 / +0.25% at 0.01 m and +0.16 / +0.42 /
//!   0.00 / +0.15% at 0.005 m);
//! - `experiments/nonconvex_random.toml` (its 0.02 m critic): median +0.09%,
//!   worst +0.70% (W = 0: +2.19%, +48.0%), 40 of 40 reached, clearance
//!   ≥ 0.015 m;
//! - `experiments/thin_walls_random.toml`: median +0.21%, worst +1.26%
//!   (W = 0: +2.64%, +17.7%); `experiments/forest_random.toml`: median
//!   +0.04%, worst +1.25% (W = 0: +0.31%, +35.7%); 40 of 40 reached on
//!   each, clearance ≥ 0.0044 m and ≥ 0.012 m (with the wall correction).
//!
//! **Wall correction** ([`CeilingPolicy::off_walls`]): within clearance
//! b = 2h of a wall, u*'s component into the wall is removed in part (fully
//! at the wall). The staircased grid's gradient points into an obstacle
//! within a cell or two of it, where the exact one never does; flying u*
//! alone then leaves the free space by about 1 mm at the sides of two
//! forest disks, and the class, pushed into a stiff balance of attraction
//! and repulsion there, stopped 4 of 1,000 seeded forest starts ("the
//! integrator could not step"). With the correction all 1,000 were reached,
//! and the tuning table above moved by at most 0.1 points (seed 11:
//! thin_walls 0.25%, 0.88%; forest 0.01%, 0.43%; cluttered 0.04%, 0.77%;
//! nonconvex 0.04%, 0.52%; least clearance 0.0015 → 0.0045 m).
//!
//! **The gain box near the outer boundary** (third round). The outer
//! boundary maps to infinity in the plane, so the class's speed vanishes
//! there, and with K = W = 30000 a start near a corner of the outer
//! boundary could not be pulled off the walls: it slid along them (one of
//! 1,000 U-room starts, 0.06 m from (10, 8), into the re-entrant corner
//! (7, 3)). Probe: 57 seeded starts within 0.15 m of both walls of every
//! convex corner of the outer boundary, 3 per corner
//! (`circulation_gaps ... corners:3:21`), median / worst gap; and the
//! tuning draws of the table above (seeds 11 and 12; a third, seed 13, at
//! clearance ≥ 0.03 m):
//!
//! | K = W | thin_walls | forest | cluttered | nonconvex | tuning draws |
//! |---|---|---|---|---|---|
//! | 3·10⁴ | 3.34%, 73.0% | 9.97%, 73.0% | 5.94%, 1 unreached | 31.7%, 6 unreached | as above; seed 13 worst 1.09 / 1.39 / 0.73 / 0.81% |
//! | 3·10⁵ | 0.41%, 63.7% | 1.46%, 71.9% | 1.93%, 70.8% | 0.81%, 1 unreached | no worse; seed 13 forest worst 0.64% |
//! | 3·10⁶ | 0.03%, 7.68% | 0.06%, 30.1% | 0.11%, 16.0% | 0.17%, 5.77% | the same |
//! | **3·10⁷** | **0.03%, 0.35%** | **0.003%, 0.18%** | **0.04%, 0.15%** | **0.007%, 0.48%** | **the same** |
//! | 3·10⁸ | 0.03%, 0.35% | 0.003%, 0.18% | 0.04%, 0.15% | 0.006%, 0.48% | the same |
//!
//! Every probe start was reached from 3·10⁶ on, least clearance 0.003 m; a
//! rollout took no longer. Default K = W = 3·10⁷, the smallest that
//! saturates. Read afterwards on the targets (seed 0): the thesis starts,
//! nonconvex_random and thin_walls_random as before, forest_random worst
//! 1.25 → 0.34%, and 1,000 of 1,000 reached on each of the thesis square,
//! the forest and the U-room.
//!
//! Tried and not kept: Richardson extrapolation of the gradient
//! (2∇T_h - ∇T_2h): +0.39 / +0.98% on the two thesis starts that go round
//! an obstacle at 0.01 m, worse at 0.02 m (+0.75 / +1.70%); the staircase
//! error is not smooth in h. Shrinking the obstacles by h/2-1.5h in the
//! critic (to undo the staircase's inflation): six of 20 thin_walls starts
//! unreached, at the corners again.
//!
//! **Narrow band** (fourth round; [`CeilingPlan`]). The whole-grid solve
//! at 0.01 m was 0.25-0.41 s of preparation. The job now solves the whole
//! grid at `coarse` (0.04 m) once, its train_s; each start then solves
//! `resolution` only on the nodes within `band` r = 0.2 m of its descent
//! down the coarse T ([`eikonal::band_around`], [`eikonal::solve_in_band`],
//! 10-20 ms in the start's plan_s), and the coarse gradient serves where a
//! rollout leaves the band. A start whose coarse descent fails gets the
//! whole fine grid. On the tuning protocol above (seeds 11, 12, 13 and the
//! corner probe on the four rooms; seed 7 on the thesis square), median /
//! worst gap, whole grid → band:
//!
//! | draw | thin_walls | forest | cluttered | nonconvex |
//! |---|---|---|---|---|
//! | seed 11 | 0.25, 0.88 → same | 0.01, 0.32 → same | 0.04, 0.77 → same | 0.04, 0.52 → same |
//! | seed 12 | 0.28, 0.61 → same | 0.01, 0.44 → same | 0.15, 0.89 → same | 0.02, 0.36 → 0.02, 0.33 |
//! | seed 13 | 0.27, 0.76 → same | 0.05, 0.64 → 0.05, **1.00** | 0.08, 0.73 → 0.08, 0.74 | 0.01, 0.56 → same |
//! | corners | 0.03, 0.35 → same | 0.00, 0.18 → same | 0.04, 0.15 → same | 0.01, 0.48 → 0.01, 0.49 |
//!
//! (thesis square, seed 7: 0.005, 0.54 → same.) The one change is a
//! forest start behind a disk where two routes nearly tie and the coarse
//! grid picks the other. r = 0.15 m moved the corner probe (forest worst
//! 0.20), r = 0.3 m changed nothing, a 0.03 m coarse grid moved the
//! U-room's seed-12 worst to 0.46. Coarser fine grids lost starts instead:
//! 0.02 m (corner margin 0.01) lost a thin-walls start, and with a 0.02 m
//! margin had worst gaps of 1.5-1.75% on thin walls and the cluttered
//! room; shrinking the critic's obstacles by h at 0.02 m helped the
//! disks of the thesis square (worst 0.85 → 0.54%) and lost 6-14 of 20
//! thin-walls starts per draw (the shrunk corners cut the real ones).
//!
//! The critic ([`FmmCritic`]), chosen by measurement:
//! - T from [`eikonal::solve`] at `resolution` (default 0.01 m): once per
//!   job with `band` = 0, else in each start's band (above).
//! - A node gradient field: central differences (T(i+1) - T(i-1))/(2h) along
//!   each axis where both neighbours are finite, the one-sided difference
//!   towards the finite neighbour where only one is, and 0 along an axis
//!   with none. Never across a blocked node (T = +∞ there). Central
//!   differences are second order and vary smoothly from node to node,
//!   which the Dormand–Prince integrator needs (its error control rejects
//!   steps across jumps of the field). The solver's own upwind differences
//!   (which switch side at shocks) were not measured here. Free-space error
//!   of the interpolated gradient at 0.02 m: below 1% (tests).
//!
//! Defaults, measured on 30 seeded random starts (seed 7) of each of the
//! thesis square, the nonconvex U-room and the cluttered room (goal
//! (1.5, 1.5) in the rooms), never on the thesis starts:
//! - K = `k_cap`: 100 → medians 0.23% (thesis square), 3.8% (nonconvex), 5.1% (cluttered);
//!   1000 → 0.14%, 2.0%, 2.0%, every start reached; 10000 → 5 of 30
//!   cluttered starts fail: paths graze an obstacle corner within 1 mm,
//!   where the harmonic map is no longer valid. Default 1000 then (the
//!   thesis class, W = 0, no corner margin); 30000 with circulation and
//!   the corner margin, then 3·10⁷ for starts near the outer boundary
//!   (above).
//! - ε = `k_floor` ∈ {0.02, 0.05, 0.1, 0.2} at K = 1000 changed medians by
//!   < 0.1 point; 0.05 kept (the reference saw ε = 1e-3 fail once).
//! - δ = `tikhonov` 1e-4 and 1e-8 gave the same gaps; 1e-4 kept, as the
//!   smoother field (Lipschitz constant ∝ 1/δ).
//! - The remaining large gaps (up to 50% from the top of the U-room's right
//!   arm) are the class's: there u* lies outside the cone {P k : k > 0}
//!   (angle deficits of 40-140° measured along the path) and the projection
//!   can only creep; the critic is exact.
//! - ∇T(p) by bilinear interpolation of the node gradients over the finite
//!   corners of p's cell (renormalised next to obstacles), the same
//!   interpolation as T itself ([`Field::interpolate`]).
//! - Inside the exactly seeded disk around the goal (radius 3h, far inside
//!   the cap radius ū√(ρ/β)), the analytic free-space gradient
//!   ∇T = 2√(βρ)(p - p0): the grid gradient there is dominated by the seed's
//!   discretisation, and near p0 T is tiny against grid error.
//! - Where no corner of p's cell is finite (p within a cell of a staircased
//!   obstacle), the gains fall back to the box point nearest α·1: the
//!   harmonic controller, which is safe.

use crate::baselines::eikonal::{self, Field};
use crate::cost::Quadratic;
use crate::hapf::box_projection::{desired_velocity, GainBox};
use crate::hapf::controller::{Controller, Frame, Policy};
use hapf_proto::job::CeilingParams;
use hapf_proto::geometry::Point;
use hapf_proto::job::CostParams;
use hapf_proto::workspace::Workspace;
use nalgebra::{DVector, Vector2};
use std::sync::{Arc, OnceLock};

/// The fast-marching critic T and its smooth gradient (module doc).
#[derive(Debug, Clone)]
pub struct FmmCritic {
    pub field: Field,
    goal: Vector2<f64>,
    /// 2√(βρ), the slope of the analytic gradient in the seed disk.
    two_sqrt_br: f64,
    /// When `field` is solved in a band: the band, and the coarse critic
    /// that serves the points outside it.
    outside: Option<Box<(eikonal::Band, Arc<FmmCritic>)>>,
}

impl FmmCritic {
    /// Solves T at spacing h.
    pub fn solve(ws: &Workspace, goal: Point, cost: &CostParams, h: f64) -> Result<FmmCritic, String> {
        FmmCritic::solve_clear_of_corners(ws, goal, cost, h, 0.0)
    }

    /// [`FmmCritic::solve`] with every polygon vertex's disk of radius
    /// `corner_margin` blocked ([`eikonal::solve_clear_of_corners`]).
    pub fn solve_clear_of_corners(ws: &Workspace, goal: Point, cost: &CostParams, h: f64, corner_margin: f64) -> Result<FmmCritic, String> {
        let q = Quadratic::new(cost, goal);
        let field = eikonal::solve_clear_of_corners(ws, goal, &q, h, corner_margin)?;
        Ok(FmmCritic::from_field(field, cost))
    }

    /// The critic of a solved field. Its node gradients are taken on
    /// demand ([`FmmCritic::node_gradient`]): a rollout reads a few hundred
    /// cells, so a table over every node (a million at 0.01 m on the thesis
    /// square, 16 MB) was preparation time spent on nodes never read.
    pub fn from_field(field: Field, cost: &CostParams) -> FmmCritic {
        let goal = Vector2::new(field.source[0], field.source[1]);
        FmmCritic { field, goal, two_sqrt_br: 2.0 * (cost.beta * cost.rho).sqrt(), outside: None }
    }

    /// The critic of a field solved in `band`, with `coarse` outside it.
    pub fn in_band(field: Field, band: eikonal::Band, coarse: Arc<FmmCritic>, cost: &CostParams) -> FmmCritic {
        FmmCritic { outside: Some(Box::new((band, coarse))), ..FmmCritic::from_field(field, cost) }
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
            return Some(d * self.two_sqrt_br);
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
    rho: f64,
    u_max: f64,
    /// The workspace, for the wall correction of [`CeilingPolicy::desired`].
    ws: Workspace,
    /// b: within clearance b of a wall, u*'s component into it is removed
    /// (in part, fully at the wall); 2h.
    wall_band: f64,
}

impl CeilingPolicy {
    /// Builds the policy of one job: one fast-marching solve at
    /// `params.resolution` (the method's training time).
    pub fn build(ws: &Workspace, goal: Point, cost: &CostParams, params: &CeilingParams) -> Result<CeilingPolicy, String> {
        let critic = FmmCritic::solve_clear_of_corners(ws, goal, cost, params.resolution, params.corner_margin)?;
        CeilingPolicy::with_critic(ws, critic, cost, params)
    }

    /// The policy of a solved critic.
    pub fn with_critic(ws: &Workspace, critic: FmmCritic, cost: &CostParams, params: &CeilingParams) -> Result<CeilingPolicy, String> {
        let gains = CeilingPolicy::gain_box(cost, params)?;
        let wall_band = 2.0 * critic.field.h;
        Ok(CeilingPolicy { critic, gains, rho: cost.rho, u_max: cost.u_max, ws: ws.clone(), wall_band })
    }

    /// The actor's gain box, or why the settings allow none (ρ must be
    /// positive: u* = -∇T/(2ρ)).
    fn gain_box(cost: &CostParams, params: &CeilingParams) -> Result<GainBox, String> {
        let gains = GainBox::new(params.k_floor, params.k_cap, params.tikhonov)?.with_circulation(params.circulation)?;
        if !(cost.rho > 0.0) {
            return Err(format!("ceiling needs ρ > 0 (u* = -∇T/(2ρ)), got {}", cost.rho));
        }
        Ok(gains)
    }

    /// The desired velocity u*(p), or None where the critic has no gradient.
    pub fn desired(&self, p: Vector2<f64>) -> Option<Vector2<f64>> {
        self.critic.gradient(p).map(|g| self.off_walls(p, desired_velocity(g, self.rho, self.u_max)))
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
            Some(u) => self.gains.project_frame_capped(frame, u, self.u_max),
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
    Banded { coarse: Arc<FmmCritic>, whole: OnceLock<Result<CeilingPolicy, String>>, ws: Workspace, goal: Point, cost: CostParams, params: CeilingParams },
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
    pub fn prepare(ws: &Workspace, goal: Point, cost: &CostParams, params: &CeilingParams) -> Result<CeilingPlan, String> {
        if params.band > 0.0 {
            CeilingPolicy::gain_box(cost, params)?;
            let coarse = FmmCritic::solve_clear_of_corners(ws, goal, cost, params.coarse, params.corner_margin)?;
            Ok(CeilingPlan::Banded { coarse: Arc::new(coarse), whole: OnceLock::new(), ws: ws.clone(), goal, cost: *cost, params: *params })
        } else {
            CeilingPolicy::build(ws, goal, cost, params).map(CeilingPlan::Whole)
        }
    }

    /// The policy on the whole fine grid: the job's own with `band` = 0,
    /// else solved on first use and kept (for every start the coarse grid
    /// cannot join to the goal, and for fields over the workspace).
    pub fn whole(&self) -> Result<&CeilingPolicy, String> {
        match self {
            CeilingPlan::Whole(p) => Ok(p),
            CeilingPlan::Banded { whole, ws, goal, cost, params, .. } => whole.get_or_init(|| CeilingPolicy::build(ws, *goal, cost, params)).as_ref().map_err(Clone::clone),
        }
    }

    /// The policy from `start`: the fine critic in the band around the
    /// coarse descent from it, or the whole grid's ([`CeilingPlan::whole`])
    /// where that descent fails (a start the coarse grid cannot join to
    /// the goal).
    pub fn policy_at(&self, start: Point) -> Result<StartPolicy<'_>, String> {
        let CeilingPlan::Banded { coarse, ws, goal, cost, params, .. } = self else {
            return self.whole().map(StartPolicy::Shared);
        };
        let Ok(path) = coarse.field.descend(ws, start) else {
            return self.whole().map(StartPolicy::Shared);
        };
        let h = params.resolution;
        let band = eikonal::band_around(ws, h, &path, params.band)?;
        let field = eikonal::solve_in_band(ws, *goal, &Quadratic::new(cost, *goal), h, params.corner_margin, Some(&band))?;
        let critic = FmmCritic::in_band(field, band, Arc::clone(coarse), cost);
        CeilingPolicy::with_critic(ws, critic, cost, params).map(|p| StartPolicy::Own(Box::new(p)))
    }
}

/// A whole-workspace ceiling policy flies the same from every start.
impl crate::hapf::fielded::ForStart for CeilingPolicy {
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

impl crate::hapf::fielded::ForStart for CeilingPlan {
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
    use crate::cost::Functional;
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
        use crate::hapf::controller::synthetic::DiskMap;
        use crate::hapf::rollout::{rollout, PolicyFlow};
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
