//! Method `energy` (DESIGN.md section 13, the thesis's chapter 6 proposal):
//! policy iteration on the common functional with a physical energy term,
//! u = P(p) k, and the running cost
//!
//!   r = β|p - p0|² + ρ|u|² + b·W(k),
//!
//! W the thesis's term (DESIGN.md section 4, [`control_cost`] with γ → b),
//! used only as a log barrier with a small weight b (`[energy] barrier`).
//! The critic fits only the obstacles' effect:
//!
//!   V(p) = J_free(p) + s(p)·wᵀφ(p),   s(p) = 1 - exp(-(|p - p0|/a)²),
//!
//! J_free the capped free-space value of the straight segment from p0
//! ([`Quadratic`], DESIGN.md section 8), φ the [hapf] RBF basis, a =
//! `window`; so V(p0) = 0 and ∇V(p0) = 0, and two heavy rows pin
//! wᵀφ(p0) = 0 and ∇(wᵀφ)(p0) = 0. Evaluation (DESIGN.md section 6): the
//! sampled HJB residual Σ_l w_l u_n·∇(s φ_l)(p_n) + [u_n·∇J_free(p_n) + r_n]
//! = 0, by [`least_squares`]; the weights are blended, w ← (1-η) w + η w_new;
//! improvement is the capped box projection of u* = -∇V/(2ρ)
//! ([`GainBox::project_frame_capped`]). Each iteration's policy is rolled
//! out, unsupervised, from `selection_starts` sample starts; the most goals
//! reached, then the lowest total J_path, is kept (Lemma 4 needs an exact
//! evaluation). Deployed rollouts are supervised
//! ([`crate::field::supervision`]); every rollout runs under the step budget.
//!
//! Decisions, each with its deciding figure (the measurement log, rejected
//! variants and their numbers: docs/energy.md):
//! - η = 0.7, K = 30, pin weight 30: on four draws of 40 random starts the
//!   thesis square's far-start medians 2.41 / 4.00% → 1.30 / 2.06%; the
//!   thesis sweep's median 9.80% (10.17% before).
//! - b = 1e-3, ε = 0.2, ridge 1e-8, δ = 0.01: each the best of its
//!   alternatives on 12 random thesis-square starts (4.6-5.4% medians).
//! - [`Solver::LowRank`] (Woodbury, O(M) a step): forest training 2.90 →
//!   1.80 CPU s, the same kept policy.
//! - [`Tuning::DEFAULT`]: 1,000 steps a selection rollout, 48,000 in all
//!   (thin walls training 2.33 → 1.18 CPU s), and the stall guard c = 0.6
//!   ([`EnergyPolicy`]; U-room worst gap at G = 10 103% → 54%).
//! - W = 0: W = 1 and 20 reached 0 of 8 random thesis-square starts (the
//!   vortex columns follow the learned critic into its false minima).

use crate::cost::{Functional, Quadratic};
use crate::thesis::basis::RbfBasis;
use crate::box_projection::{desired_velocity, GainBox, Solver};
use crate::field::controller::{control_cost, Controller, Frame, Policy};
use crate::field::rollout::{rollout_capped, PolicyFlow, Rollout};
use crate::thesis::samples;
use crate::map::harmonic_map::HarmonicMap;
use crate::thesis::training::{least_squares, policy_change, Solve};
use hapf_proto::job::EnergyParams;
use hapf_proto::job::{CostParams, HapfParams, RolloutParams, TrainingIter};
use hapf_proto::workspace::Workspace;
use nalgebra::{DMatrix, DVector, Vector2};
use rayon::prelude::*;

/// The structured critic V = J_free + s·wᵀφ (module doc).
#[derive(Debug, Clone)]
pub struct EnergyCritic {
    pub basis: RbfBasis,
    pub weights: DVector<f64>,
    free: Quadratic,
    goal: Vector2<f64>,
    window: f64,
}

impl EnergyCritic {
    /// s(p) and ∇s(p): s = 1 - e^{-r²/a²}, ∇s = e^{-r²/a²}·2(p - p0)/a².
    fn window(&self, p: Vector2<f64>) -> (f64, Vector2<f64>) {
        let d = p - self.goal;
        let e = (-d.norm_squared() / (self.window * self.window)).exp();
        (1.0 - e, d * (2.0 * e / (self.window * self.window)))
    }

    /// J_free(p) and its gradient c(r)·(p - p0)/r (0 at p0).
    fn free(&self, p: Vector2<f64>) -> (f64, Vector2<f64>) {
        let d = p - self.goal;
        let r = d.norm();
        let value = self.free.segment([self.goal.x, self.goal.y], [p.x, p.y]);
        let grad = if r > 0.0 { d * (self.free.rate_at_radius(r) / r) } else { Vector2::zeros() };
        (value, grad)
    }

    /// V(p) = J_free + s·wᵀφ (so V(p0) = 0).
    pub fn value(&self, p: Vector2<f64>) -> f64 {
        let (s, _) = self.window(p);
        self.free(p).0 + s * self.basis.value(&self.weights, p)
    }

    /// ∇V = ∇J_free + s·∇(wᵀφ) + (wᵀφ)·∇s.
    pub fn gradient(&self, p: Vector2<f64>) -> Vector2<f64> {
        let (s, ds) = self.window(p);
        let (_, gf) = self.free(p);
        gf + self.basis.gradient(&self.weights, p) * s + ds * self.basis.value(&self.weights, p)
    }
}

/// The `energy` policy: the box projection of the critic's u* = -∇V/(2ρ),
/// with the stall guard of [`Tuning::stall_guard`].
#[derive(Debug, Clone)]
pub struct EnergyPolicy {
    pub critic: EnergyCritic,
    pub gains: GainBox,
    rho: f64,
    u_max: f64,
    /// c of the stall guard (0: off).
    guard: f64,
}

impl EnergyPolicy {
    /// k at a frame for the critic's gradient there: the capped box
    /// projection k_e, then, with the guard c > 0, the blend
    ///
    ///   k = (1 - σ) k_e + σ k_h,   σ = max(0, 1 - |P k_e| / (c |P k_h|)),
    ///
    /// k_h = α·1 (clamped into the box; w = 0 with circulation), the
    /// harmonic gains. Where the projected field is at least c times as
    /// fast as the harmonic one, σ = 0 and k = k_e exactly; where it
    /// vanishes (a false equilibrium of the learned field, behind an
    /// obstacle), k = k_h, whose field has no false equilibria. σ is
    /// continuous in p, k stays in the box (a convex combination of box
    /// points) and |P k| ≤ ū (both ends are).
    fn gains_for(&self, frame: &Frame, grad_v: Vector2<f64>) -> DVector<f64> {
        let k = self.gains.project_frame_capped(frame, desired_velocity(grad_v, self.rho, self.u_max), self.u_max);
        if self.guard <= 0.0 {
            return k;
        }
        let kh = self.gains.centre(frame.k_len, frame.pm.ncols(), frame.alpha);
        let (ue, uh) = ((&frame.pm * &k).norm(), (&frame.pm * &kh).norm());
        let sigma = if uh > 0.0 { (1.0 - ue / (self.guard * uh)).max(0.0) } else { 0.0 };
        if sigma == 0.0 {
            return k;
        }
        k * (1.0 - sigma) + kh * sigma
    }
}

impl Policy for EnergyPolicy {
    fn gains(&self, _ctl: &Controller, frame: &Frame) -> DVector<f64> {
        self.gains_for(frame, self.critic.gradient(frame.p))
    }
    fn supervised_fallback(&self, frame: &Frame) -> Option<DVector<f64>> {
        Some(self.gains.centre(frame.k_len, frame.pm.ncols(), frame.alpha))
    }
}

/// A policy with its supervision taken off ([`Policy::supervised_fallback`] None).
struct Unsupervised<'a, P: Policy>(&'a P);

impl<P: Policy> Policy for Unsupervised<'_, P> {
    fn gains(&self, ctl: &Controller, frame: &Frame) -> DVector<f64> {
        self.0.gains(ctl, frame)
    }
}

/// The result of [`train_energy`]: the kept policy and the record.
#[derive(Debug, Clone)]
pub struct TrainedEnergy {
    pub policy: EnergyPolicy,
    /// One record per policy evaluation (iteration 0 evaluates α·1).
    pub iterations: Vec<TrainingIter>,
    /// The iteration whose policy was kept (by rollouts from the
    /// selection starts), or the last one when there are none.
    pub kept_iteration: usize,
    /// Goals reached and total J_path of the kept policy on the selection starts.
    pub selection: (usize, f64),
}

/// What training needs besides the controller, the basis and the samples.
/// `hapf` gives the basis (grid, overlap, width factor) and the samples
/// (technique, N, margin) in [`train_energy_on_map`]; its γ, ridge and
/// iteration settings belong to `offline` and are not used.
#[derive(Debug, Clone, Copy)]
pub struct EnergySetup<'a> {
    pub ws: &'a Workspace,
    pub cost: &'a CostParams,
    pub rollout: &'a RolloutParams,
    pub hapf: &'a HapfParams,
    pub params: &'a EnergyParams,
}

/// Per-sample quantities that stay fixed across iterations.
struct Fixed {
    frames: Vec<Frame>,
    /// ∂(sφ)/∂x and ∂(sφ)/∂y at the samples, N x L each.
    gx: DMatrix<f64>,
    gy: DMatrix<f64>,
    /// s·φ at the samples, N x L: V(p_n) = J_free(p_n) + (sΦ w)_n.
    sphi: DMatrix<f64>,
    /// ∇J_free and J_free at the samples.
    free_grad: Vec<Vector2<f64>>,
    free_value: DVector<f64>,
    /// β|p_n - p0|².
    q: DVector<f64>,
}

fn precompute(ctl: &Controller, critic: &EnergyCritic, samples: &[Vector2<f64>]) -> Result<Fixed, String> {
    let frames: Vec<Frame> = samples
        .par_iter()
        .map(|p| ctl.frame(*p).ok_or_else(|| format!("the plane map is not valid at sample ({:.6}, {:.6})", p.x, p.y)))
        .collect::<Result<_, _>>()?;
    let (n, l) = (samples.len(), critic.basis.len());
    let (mut gx, mut gy, mut sphi) = (DMatrix::zeros(n, l), DMatrix::zeros(n, l), DMatrix::zeros(n, l));
    let (mut rx, mut ry) = (vec![0.0; l], vec![0.0; l]);
    let mut free_grad = Vec::with_capacity(n);
    let mut free_value = DVector::zeros(n);
    for (i, p) in samples.iter().enumerate() {
        let (s, ds) = critic.window(*p);
        critic.basis.grad_into(*p, &mut rx, &mut ry);
        let phi = critic.basis.phi(*p);
        for j in 0..l {
            gx[(i, j)] = s * rx[j] + phi[j] * ds.x;
            gy[(i, j)] = s * ry[j] + phi[j] * ds.y;
            sphi[(i, j)] = s * phi[j];
        }
        let (fv, fg) = critic.free(*p);
        free_value[i] = fv;
        free_grad.push(fg);
    }
    let q = DVector::from_iterator(n, samples.iter().map(|p| ctl.state_cost(*p)));
    Ok(Fixed { frames, gx, gy, sphi, free_grad, free_value, q })
}

/// How training places its samples and bounds its work: the choices of
/// issue 20, each measured (docs/energy.md). Not sweep settings: fixed
/// numerical choices, as the basis construction is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tuning {
    /// Share of the N samples drawn in the band of width `band` [m] along
    /// the free space's boundary ([`samples::near_boundary`]); the rest as
    /// `[hapf] sampling` says.
    pub boundary_share: f64,
    pub band: f64,
    /// After each iteration, up to this many points of its selection
    /// rollouts' paths (where the current policy goes) join the samples,
    /// replacing the previous iteration's (0: none).
    pub on_policy: usize,
    /// A selection rollout is abandoned once its cost passes this multiple
    /// of the best cost reached from its start so far.
    pub abandon_factor: f64,
    /// Stop after this many iterations in a row without a better policy
    /// (0: never).
    pub patience: usize,
    /// Stop iterating once the selection rollouts have spent this many
    /// integrator steps in all: a deterministic cap on training's time.
    pub selection_steps: u64,
    /// Each selection rollout runs under min(`[rollout] max_steps`, this)
    /// steps: a start that the policy cannot reach within it counts as
    /// unreached for the selection (the job's own rows keep the job's
    /// budget).
    pub selection_rollout_steps: u64,
    /// c of the policy's stall guard ([`EnergyPolicy`]'s gains: blend
    /// towards the harmonic gains where the field is slower than c times
    /// the harmonic one); 0: off.
    pub stall_guard: f64,
}

impl Tuning {
    /// The measured choice (docs/energy.md): uniform samples only, no
    /// on-policy samples, no abandonment and no patience (each made the
    /// kept policy worse on seeded random starts), a cap of 48,000
    /// selection steps (8 iterations x 6 starts x 1,000 steps, over 3x the
    /// most a reaching rollout took), which binds only when most selection
    /// rollouts crawl, and 1,000 steps per selection rollout (reaching
    /// selection rollouts took at most 664 on 12 seed-7 starts of four
    /// workspaces; a thin-walls one crept along a wall for 4,200 steps to
    /// the time limit, 80% of that training's selection work), and the
    /// stall guard c = 0.6 (on seed-7 starts: U-room G = 10 worst gap
    /// 103% -> 54%, G = 15 123% -> 115%, medians 6.4% -> 5.7% / 6.2%; the
    /// thesis square unchanged; thin walls median 19.5% -> 21.2%).
    pub const DEFAULT: Tuning =
        Tuning { boundary_share: 0.0, band: 0.5, on_policy: 0, abandon_factor: f64::INFINITY, patience: 0, selection_steps: 48_000, selection_rollout_steps: 1_000, stall_guard: 0.6 };
}

/// Draws the samples (`setup.hapf`'s technique, N and margin, seeded by
/// `seed`, with the boundary share of `tuning`) and builds the basis from
/// `setup.hapf` as offline training does, then [`train_energy`].
pub fn train_energy_on_map(map: &HarmonicMap, ctl: &Controller, setup: &EnergySetup, seed: u64) -> Result<TrainedEnergy, String> {
    train_energy_tuned(map, ctl, setup, seed, &Tuning::DEFAULT)
}

/// [`train_energy_on_map`] with the given [`Tuning`].
pub fn train_energy_tuned(map: &HarmonicMap, ctl: &Controller, setup: &EnergySetup, seed: u64, tuning: &Tuning) -> Result<TrainedEnergy, String> {
    let inverse = |q: Vector2<f64>| map.inverse(q);
    let valid = |p: Vector2<f64>| ctl.frame(p).is_some();
    let n = setup.hapf.samples;
    let n_band = ((n as f64) * tuning.boundary_share.clamp(0.0, 1.0)).round() as usize;
    let mut pts = samples::draw(setup.ws, &HapfParams { samples: n - n_band, ..*setup.hapf }, seed, &inverse, &valid)?;
    if n_band > 0 {
        pts.extend(samples::near_boundary(setup.ws, n_band, setup.hapf.margin, tuning.band, seed, &valid)?);
    }
    let basis = RbfBasis::new(setup.ws.bbox(), setup.hapf.grid, setup.hapf.overlap, setup.hapf.width_factor)?;
    train_energy_with(ctl, setup, basis, &pts, tuning)
}

/// Trains the `energy` policy on the samples (module doc). Errors name
/// the iteration and the reason (an invalid map at a sample, non-finite
/// regression entries, bad settings).
pub fn train_energy(ctl: &Controller, setup: &EnergySetup, basis: RbfBasis, samples: &[Vector2<f64>]) -> Result<TrainedEnergy, String> {
    train_energy_with(ctl, setup, basis, samples, &Tuning::DEFAULT)
}

/// Points of the selection paths for the next evaluation: every path
/// point with clearance above `margin` where the map is valid, thinned to
/// at most `max` by an even stride (deterministic: the paths are).
fn on_policy_points(ctl: &Controller, ws: &Workspace, paths: &[Vec<[f64; 3]>], margin: f64, max: usize) -> Vec<Vector2<f64>> {
    let all: Vec<Vector2<f64>> = paths
        .iter()
        .flatten()
        .map(|q| Vector2::new(q[1], q[2]))
        .filter(|p| ws.clearance([p.x, p.y]) > margin && ctl.frame(*p).is_some())
        .collect();
    let stride = all.len().div_ceil(max.max(1)).max(1);
    all.into_iter().step_by(stride).take(max).collect()
}

/// [`train_energy`] with the given [`Tuning`]: policy iteration on the
/// common functional with the barrier (module doc; DESIGN.md sections 6
/// and 13). From k⁽⁰⁾ = α·1, each iteration evaluates the current gains
/// (`evaluate`), blends the critic's weights (`blend_weights`), improves
/// the gains at the samples (`improve`), records the iteration (`record`)
/// and scores the new policy on the selection starts (`Selection`); the
/// best policy seen is kept.
pub fn train_energy_with(ctl: &Controller, setup: &EnergySetup, basis: RbfBasis, samples: &[Vector2<f64>], tuning: &Tuning) -> Result<TrainedEnergy, String> {
    let EnergySetup { ws, cost, rollout: rp, params, .. } = *setup;
    let gains = energy_gain_box(params)?;
    check_settings(params, cost)?;
    let mut policy = untrained_policy(ctl.goal(), cost, params, basis, gains, tuning);
    let mut pts: Vec<Vector2<f64>> = samples.to_vec();
    let mut fixed = precompute(ctl, &policy.critic, &pts)?;
    let n0 = samples.len();
    let pins = Pins::at(&policy.critic.basis, ctl.goal());
    let mut selection = Selection::from_samples(samples, params.selection_starts, rp, tuning);
    let mut k = initial_gains(&policy.gains, &fixed.frames);
    let mut records = Vec::new();
    let mut best: Option<(EnergyPolicy, usize, (usize, f64))> = None;
    let mut since_best = 0usize;
    for iteration in 0..params.iterations {
        let (solve, y_norm) = evaluate(&fixed, &k, &pins, cost, params, iteration)?;
        blend_weights(&mut policy.critic.weights, &solve.w, params.blend, iteration);
        let k_new = improve(&policy, &fixed);
        records.push(record(iteration, &solve, y_norm, &fixed, &policy.critic.weights, policy_change(&k, &k_new)));
        k = k_new;
        if !selection.is_empty() {
            let score = selection.score(ctl, ws, cost, &policy);
            if score.beats(&best) {
                best = Some((policy.clone(), iteration, (score.reached, score.total)));
                since_best = 0;
            } else {
                since_best += 1;
            }
            if (tuning.patience > 0 && since_best >= tuning.patience) || selection.steps >= tuning.selection_steps {
                break;
            }
            if tuning.on_policy > 0 && iteration + 1 < params.iterations {
                let extra = on_policy_points(ctl, ws, &score.paths, setup.hapf.margin, tuning.on_policy);
                fixed = with_on_policy_samples(ctl, &policy, &mut pts, n0, extra, &mut k)?;
            }
        }
    }
    let last = records.len() - 1;
    let (policy, kept_iteration, selection) = best.unwrap_or((policy, last, (0, f64::NAN)));
    Ok(TrainedEnergy { policy, iterations: records, kept_iteration, selection })
}

/// The actor's box ε·α ≤ k_i ≤ K·α (and |w_j| ≤ W·α with circulation) with
/// the Tikhonov term δ of `[energy]`, on the Woodbury solver
/// ([`Solver::LowRank`]: O(M) per active-set step, not O(M³); module doc).
fn energy_gain_box(params: &EnergyParams) -> Result<GainBox, String> {
    Ok(GainBox::new(params.k_floor, params.k_cap, params.tikhonov)?.with_circulation(params.circulation)?.with_small_solver(Solver::LowRank))
}

/// The settings training needs and a sweep file's validation does not
/// guarantee for a job built in code: at least one iteration, b ≥ 0, the
/// blend η in (0, 1], a positive window a, a pin weight ≥ 0, and ρ > 0
/// (u* = -∇V/(2ρ)). The error names the setting.
fn check_settings(params: &EnergyParams, cost: &CostParams) -> Result<(), String> {
    if params.iterations == 0 {
        return Err("[energy] iterations must be at least 1".into());
    }
    if !(params.barrier >= 0.0 && params.barrier.is_finite()) {
        return Err(format!("[energy] barrier must be a finite b >= 0, got {}", params.barrier));
    }
    if !(params.blend > 0.0 && params.blend <= 1.0) {
        return Err(format!("[energy] blend must be in (0, 1], got {}", params.blend));
    }
    if !(params.window > 0.0 && params.window.is_finite() && params.pin_weight >= 0.0 && params.pin_weight.is_finite()) {
        return Err(format!("[energy] window ({}) must be positive and pin_weight ({}) finite and >= 0", params.window, params.pin_weight));
    }
    if !(cost.rho > 0.0) {
        return Err(format!("energy needs ρ > 0 (u* = -∇V/(2ρ)), got {}", cost.rho));
    }
    Ok(())
}

/// The policy before training: the critic V = J_free + s·wᵀφ with w = 0
/// (so V = J_free, the free-space value), on the given basis and box.
fn untrained_policy(goal: Vector2<f64>, cost: &CostParams, params: &EnergyParams, basis: RbfBasis, gains: GainBox, tuning: &Tuning) -> EnergyPolicy {
    let l = basis.len();
    EnergyPolicy {
        critic: EnergyCritic { basis, weights: DVector::zeros(l), free: Quadratic::new(cost, [goal.x, goal.y]), goal, window: params.window },
        gains,
        rho: cost.rho,
        u_max: cost.u_max,
        guard: tuning.stall_guard,
    }
}

/// k⁽⁰⁾ = α·1 (clamped into the box; w = 0 with circulation) at every
/// sample, as offline training starts (DESIGN.md section 6). Starting from
/// the greedy policy of V = J_free was measured too: it left 2 of 12
/// random thesis-square starts stalled behind an obstacle, against none
/// from α·1.
fn initial_gains(gains: &GainBox, frames: &[Frame]) -> Vec<DVector<f64>> {
    frames.iter().map(|f| gains.centre(f.k_len, f.pm.ncols(), f.alpha)).collect()
}

/// The pinning rows of the evaluation, φ(p0), ∂φ/∂x(p0) and ∂φ/∂y(p0):
/// weighted, they ask wᵀφ(p0) = 0 and ∇(wᵀφ)(p0) = 0 (module doc).
struct Pins {
    rows: [DVector<f64>; 3],
}

impl Pins {
    fn at(basis: &RbfBasis, goal: Vector2<f64>) -> Pins {
        let phi0 = basis.phi(goal);
        let (g0x, g0y) = basis.grad(goal);
        Pins { rows: [phi0, g0x, g0y] }
    }
}

/// Policy evaluation (DESIGN.md section 6 with the energy running cost):
/// the sampled HJB residual ∇V(p_n)·u_n + r_n = 0 as least squares in w,
///
///   X_nl = u_n·∇(sφ_l)(p_n),   y_n = r_n + u_n·∇J_free(p_n),
///   r_n = β|p_n - p0|² + ρ|u_n|² + b·W(k_n),   u_n = P_n k_n,
///
/// with the barrier W on the gains k only (never the vortex weights w),
/// plus three rows [`Pins`] scaled to `pin_weight` times the RMS row norm
/// of X, solved by [`least_squares`] with `[energy] ridge`. Returns the
/// solve and |y| over the samples (the residual's scale).
fn evaluate(fixed: &Fixed, k: &[DVector<f64>], pins: &Pins, cost: &CostParams, params: &EnergyParams, iteration: usize) -> Result<(Solve, f64), String> {
    let n = fixed.frames.len();
    let l = fixed.gx.ncols();
    let u: Vec<Vector2<f64>> = fixed.frames.iter().zip(k).map(|(f, kn)| &f.pm * kn).collect();
    let mut x = DMatrix::zeros(n + 3, l);
    let mut y = DVector::zeros(n + 3);
    for i in 0..n {
        let f = &fixed.frames[i];
        let r = fixed.q[i] + cost.rho * u[i].norm_squared() + control_cost(&k[i].rows(0, f.k_len).into_owned(), f.alpha, params.barrier);
        y[i] = r + u[i].dot(&fixed.free_grad[i]);
    }
    for j in 0..l {
        for i in 0..n {
            x[(i, j)] = u[i].x * fixed.gx[(i, j)] + u[i].y * fixed.gy[(i, j)];
        }
    }
    let rms_row = (x.rows(0, n).norm_squared() / n as f64).sqrt();
    for (row, v) in pins.rows.iter().enumerate() {
        let w = params.pin_weight * rms_row / v.norm().max(1e-300);
        for j in 0..l {
            x[(n + row, j)] = w * v[j];
        }
    }
    if x.iter().any(|v| !v.is_finite()) || y.iter().any(|v| !v.is_finite()) {
        return Err(format!("energy iteration {iteration}: the regression has non-finite entries"));
    }
    let y_norm = y.rows(0, n).norm();
    let solve = least_squares(x, &y, params.ridge).map_err(|e| format!("energy iteration {iteration}: {e}"))?;
    Ok((solve, y_norm))
}

/// The damped weight update w ← (1 - η) w + η w_new, η = `[energy] blend`
/// (the reference's undamped iteration stalled); iteration 0 takes w_new.
fn blend_weights(w: &mut DVector<f64>, w_new: &DVector<f64>, blend: f64, iteration: usize) {
    *w = if iteration == 0 { w_new.clone() } else { &*w * (1.0 - blend) + w_new * blend };
}

/// Policy improvement at the samples: k_n = the policy's gains for
/// ∇V(p_n) = ∇J_free(p_n) + ∇(sφ)(p_n)ᵀ w, that is the capped box
/// projection of u* = -∇V/(2ρ) and the stall guard
/// ([`EnergyPolicy::gains_for`]).
fn improve(policy: &EnergyPolicy, fixed: &Fixed) -> Vec<DVector<f64>> {
    let w = &policy.critic.weights;
    let (dvx, dvy) = (&fixed.gx * w, &fixed.gy * w);
    fixed.frames.iter().enumerate().map(|(i, f)| policy.gains_for(f, fixed.free_grad[i] + Vector2::new(dvx[i], dvy[i]))).collect()
}

/// The training record of one iteration: the relative residual
/// |Xw + y|/|y|, X's condition, the mean and least of
/// V(p_n) = J_free(p_n) + (sΦ w)_n over the samples, the policy change and
/// ‖w‖ (training/<config>.csv).
fn record(iteration: usize, solve: &Solve, y_norm: f64, fixed: &Fixed, w: &DVector<f64>, policy_change: f64) -> TrainingIter {
    let v = &fixed.free_value + &fixed.sphi * w;
    TrainingIter {
        iteration,
        residual: solve.residual / y_norm.max(1e-300),
        condition: solve.condition,
        mean_v: v.mean(),
        min_v: v.min(),
        policy_change,
        weight_norm: w.norm(),
    }
}

/// The selection: rollouts from `selection_starts` starts taken evenly
/// from the samples (never a configuration's own starts), under
/// min(`[rollout] max_steps`, [`Tuning::selection_rollout_steps`]) steps
/// each; the policy with the most goals reached, then the lowest total
/// J_path, is kept (Lemma 4 needs an exact evaluation, so the last policy
/// need not be the best).
struct Selection {
    starts: Vec<[f64; 2]>,
    rollout: RolloutParams,
    abandon_factor: f64,
    /// The best J_path reached from each start so far (its cost cap is
    /// `abandon_factor` times it).
    best_from: Vec<f64>,
    /// Integrator steps spent by all selection rollouts so far.
    steps: u64,
}

/// One policy's selection rollouts: goals reached, their total J_path,
/// and the flown paths (for on-policy samples).
struct SelectionScore {
    reached: usize,
    total: f64,
    paths: Vec<Vec<[f64; 3]>>,
}

impl SelectionScore {
    /// More goals reached, or as many at a lower total J_path, than the
    /// best kept so far (or nothing kept yet).
    fn beats(&self, best: &Option<(EnergyPolicy, usize, (usize, f64))>) -> bool {
        match best {
            None => true,
            Some((_, _, (r, t))) => self.reached > *r || (self.reached == *r && self.total < *t),
        }
    }
}

impl Selection {
    /// Starts samples[i·N/m] for i < m = min(`selection_starts`, N).
    fn from_samples(samples: &[Vector2<f64>], selection_starts: usize, rp: &RolloutParams, tuning: &Tuning) -> Selection {
        let n0 = samples.len();
        let m = selection_starts.min(n0);
        let starts: Vec<[f64; 2]> = (0..m).map(|i| samples[i * n0 / m]).map(|p| [p.x, p.y]).collect();
        let rollout = RolloutParams { max_steps: rp.max_steps.min(tuning.selection_rollout_steps), ..*rp };
        let best_from = vec![f64::INFINITY; starts.len()];
        Selection { starts, rollout, abandon_factor: tuning.abandon_factor, best_from, steps: 0 }
    }

    fn is_empty(&self) -> bool {
        self.starts.is_empty()
    }

    /// Rolls `policy` out from every start, adds the steps spent and
    /// lowers each start's best cost. Selection judges a policy by its own
    /// closed loop: unsupervised, so that a policy that stalls loses to
    /// one that arrives (and the selection's step budget is not spent on
    /// supervised recoveries).
    fn score(&mut self, ctl: &Controller, ws: &Workspace, cost: &CostParams, policy: &EnergyPolicy) -> SelectionScore {
        let goal = ctl.goal();
        let flow = PolicyFlow { ctl, policy: &Unsupervised(policy) };
        let outs: Vec<Rollout> = self
            .starts
            .par_iter()
            .zip(&self.best_from)
            .map(|(s, b)| rollout_capped(&flow, ws, *s, [goal.x, goal.y], cost, &self.rollout, self.abandon_factor * b))
            .collect();
        let ok = |r: &Rollout| r.reached && r.cost.is_finite();
        self.steps += outs.iter().map(|r| r.steps).sum::<u64>();
        for (b, r) in self.best_from.iter_mut().zip(&outs) {
            *b = b.min(if ok(r) { r.cost } else { f64::INFINITY });
        }
        SelectionScore {
            reached: outs.iter().filter(|r| ok(r)).count(),
            total: outs.iter().filter(|r| ok(r)).map(|r| r.cost).sum(),
            paths: outs.iter().map(|r| r.points.clone()).collect(),
        }
    }
}

/// The next evaluation also sees where this policy goes: the samples
/// become the first `n0` drawn ones plus `extra` (the previous
/// iteration's on-policy points are dropped), the fixed quantities are
/// recomputed, and `k` keeps its first `n0` gains and takes the policy's
/// gains at the new points. Returns the new [`Fixed`].
fn with_on_policy_samples(ctl: &Controller, policy: &EnergyPolicy, pts: &mut Vec<Vector2<f64>>, n0: usize, extra: Vec<Vector2<f64>>, k: &mut Vec<DVector<f64>>) -> Result<Fixed, String> {
    pts.truncate(n0);
    pts.extend(extra);
    let fixed = precompute(ctl, &policy.critic, pts)?;
    k.truncate(n0);
    let tail: Vec<DVector<f64>> = fixed.frames[n0..].iter().map(|f| policy.gains_for(f, policy.critic.gradient(f.p))).collect();
    k.extend(tail);
    Ok(fixed)
}

/// `energy` prepared (the rows' train_s): its training on the shared map
/// with `tuning`, on a controller of the default γ (γ enters only
/// `cost_native`), with the vortex columns when `circulation` > 0.
pub fn prepare(problem: &crate::problem::Problem, shared: &crate::shared::Shared, hapf: &HapfParams, params: &EnergyParams, tuning: &Tuning) -> Result<crate::methods::Ready<crate::field::fielded::Fielded<EnergyPolicy>>, String> {
    let mut training = Vec::new();
    let cost = problem.cost();
    let fielded = crate::field::fielded::Fielded::prepare(problem, shared, HapfParams::DEFAULT.gamma, params.circulation > 0.0, |map, ctl| {
        let setup = EnergySetup { ws: problem.workspace, cost: &cost, rollout: &shared.rollout, hapf, params };
        let t = train_energy_tuned(map, ctl, &setup, shared.seed, tuning).map_err(crate::field::fielded::failed_to_prepare(hapf_proto::job::Method::Energy))?;
        training = t.iterations;
        Ok(t.policy)
    })?;
    let iterations = training.len() as u64;
    Ok(crate::methods::Ready { training, ..crate::methods::Ready::measured(fielded).with_iterations(iterations) })
}

/// `energy` flies the same policy from every start; its critic is the
/// structured V (V(p0) = 0).
impl crate::field::fielded::ForStart for EnergyPolicy {
    type Policy<'a> = &'a EnergyPolicy;
    fn for_start(&self, _: hapf_proto::geometry::Point) -> Result<&EnergyPolicy, String> {
        Ok(self)
    }
    fn whole(&self) -> Result<&EnergyPolicy, String> {
        Ok(self)
    }
    fn value(&self, p: Vector2<f64>) -> f64 {
        self.critic.value(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stall guard leaves k = k_e bit for bit where the learned field
    /// is at least c times as fast as the harmonic one, else blends
    /// towards α·1 by σ = 1 - |P k_e|/(c |P k_h|); k stays in the box and
    /// under ū, and where the learned field vanishes (u* = 0) the guarded
    /// one moves at most of the harmonic speed.
    #[test]
    fn the_stall_guard_blends_towards_the_harmonic_gains_only_where_the_field_is_slow() {
        use rand::{Rng, SeedableRng};
        let m = crate::field::controller::synthetic::DiskMap { radius: 5.0, obstacles: vec![Vector2::new(-0.8, 0.3), Vector2::new(0.5, -0.9)] };
        let cost = CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 };
        let ctl = Controller::new(&m, [1.0, 1.0], &cost, 1.0).unwrap();
        let basis = RbfBasis::new([-5.0, -5.0, 5.0, 5.0], 6, 0.5, 4.0).unwrap();
        let critic = EnergyCritic { weights: DVector::zeros(basis.len()), basis, free: Quadratic::new(&cost, [1.0, 1.0]), goal: Vector2::new(1.0, 1.0), window: 0.5 };
        let gains = GainBox::new(0.2, 20.0, 1e-2).unwrap().with_solver(Solver::LowRank);
        let off = EnergyPolicy { critic, gains, rho: 1.0, u_max: 1.0, guard: 0.0 };
        let on = EnergyPolicy { guard: 0.6, ..off.clone() };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (mut blended, mut kept) = (0, 0);
        for _ in 0..3000 {
            let p = Vector2::new(rng.random_range(-3.5..3.5), rng.random_range(-3.5..3.5));
            let Some(fr) = ctl.frame(p) else { continue };
            let g = Vector2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)) * 10f64.powf(rng.random_range(-4.0..1.0));
            let (ke, kg) = (off.gains_for(&fr, g), on.gains_for(&fr, g));
            assert_eq!(ke, gains.project_frame_capped(&fr, desired_velocity(g, 1.0, 1.0), 1.0));
            let kh = DVector::from_element(fr.k_len, fr.alpha);
            let (ue, uh, ug) = ((&fr.pm * &ke).norm(), (&fr.pm * &kh).norm(), (&fr.pm * &kg).norm());
            assert!(kg.iter().all(|&v| v >= 0.2 * fr.alpha * (1.0 - 1e-12) && v <= 20.0 * fr.alpha * (1.0 + 1e-12)), "{kg} outside the box");
            assert!(ug <= 1.0 + 1e-12);
            if ue >= 0.6 * uh {
                assert_eq!(kg, ke);
                kept += 1;
            } else {
                let sigma = 1.0 - ue / (0.6 * uh);
                assert!((&kg - (&ke * (1.0 - sigma) + &kh * sigma)).amax() <= 1e-12 * fr.alpha);
                blended += 1;
            }
            // u* = 0: the learned field nearly vanishes; the guarded one keeps most of the harmonic speed.
            let k0 = on.gains_for(&fr, Vector2::zeros());
            let (u0e, u0) = ((&fr.pm * off.gains_for(&fr, Vector2::zeros())).norm(), (&fr.pm * &k0).norm());
            if u0e < 0.1 * uh {
                assert!(u0 >= 0.8 * uh, "guarded speed {u0} against harmonic {uh}");
            }
        }
        assert!(blended > 100 && kept > 100, "blended {blended}, kept {kept}");
    }

}
