//! Method `energy` (DESIGN.md section 13, the thesis's chapter 6 proposal):
//! policy iteration on the common functional with a physical energy term,
//! u = P(p) k, and the running cost
//!
//!   r = β|p - p0|² + ρ|u|² + b·W(k),
//!
//! W the thesis's term (DESIGN.md section 4, [`control_cost`] with γ → b),
//! used only as a log barrier with a small weight b (`[energy] barrier`).
//!
//! The critic is structured so that the basis fits only the obstacles'
//! effect:
//!
//!   V(p) = J_free(p) + s(p)·wᵀφ(p),   s(p) = 1 - exp(-(|p - p0|/a)²),
//!
//! with J_free(p) the capped free-space value of the straight segment from
//! p0 (closed form of [`Quadratic`], DESIGN.md section 8), φ the [hapf] RBF
//! basis and a = `window`. So V(p0) = 0 and ∇V(p0) = 0 exactly, V is the
//! exact value where obstacles do not matter, and near p0 (where T is tiny
//! against any fit error) V ≈ J_free. Two heavy least-squares rows pin
//! wᵀφ(p0) = 0 and ∇(wᵀφ)(p0) = 0, so the window's r²/a² factor does not
//! change V's curvature at the goal.
//!
//! Evaluation (DESIGN.md section 6 with the new r): with u_n = P_n k_n the
//! sampled HJB residual ∇V(p_n)·u_n + r_n = 0 is linear in w:
//!
//!   Σ_l w_l u_n·∇(s φ_l)(p_n) + [u_n·∇J_free(p_n) + r_n] = 0,
//!
//! solved by the same QR + SVD ridge least squares as offline training
//! ([`least_squares`]). The new weights are blended, w ← (1-η) w + η w_new
//! (damping; the reference's undamped iteration stalled), and the improved
//! policy is the box projection ([`GainBox::project_capped`]) of
//! u* = -∇V/(2ρ) clipped to ū: the minimiser of the Hamiltonian's physical
//! part over the box, with |P k| ≤ ū. Every k lies in [ε·α, K·α].
//!
//! Each iteration's policy is rolled out from `selection_starts` training
//! starts taken from the samples (never from a configuration's own starts);
//! the policy with the most goals reached, then the lowest total J_path, is
//! kept. Policy iteration with an approximate critic does not improve
//! monotonically (Lemma 4 needs an exact evaluation), so this keeps the
//! best policy seen rather than the last one.
//!
//! Defaults, measured on 12 seeded random starts (seed 7) of the thesis
//! square, never on the thesis starts (median gap; the one start that no
//! variant reached is 0.08 m from a corner, where harmonic stalls too):
//! - K = `k_cap` 20: 5% median; K = 100: 15% median, training 24-120 s
//!   (stiff fields: rollouts of a poor critic with large gains crawl);
//!   K = 1000 did not finish. The class ceiling wants K large, the learned
//!   critic does not tolerate it.
//! - ridge 1e-10 / 1e-8 / 1e-6: 5.5% / 4.9% / 6.8%.
//! - ε = 0.2 against 0.05: 4.9% against 5.9%.
//! - δ = 0.01 / 1e-4 / 0.04: 4.6% / 4.9% / 6.5%.
//! - k⁽⁰⁾ = α·1 against the greedy policy of J_free: 1 against 3 starts
//!   unreached (the latter stalled on an obstacle's far side, where the
//!   smoothed critic points into the obstacle).
//! - 15 iterations or no damping (η = 1): no better (5.8%, 5.9%).
//! - b = 0.001 against 0.01: 5.4% against 5.7%, and a lighter tail.
//!
//! Known limits: the Bellman residual stays near 0.5-0.66 (the critic is
//! poor in the least-squares sense; V goes negative on some samples); with
//! many obstacles (the cluttered room, M = 9) the critic fails outright:
//! many rollouts creep to the time limit and training's selection rollouts
//! take over a minute.

use crate::cost::{Functional, Quadratic};
use crate::hapf::basis::RbfBasis;
use crate::hapf::box_projection::{desired_velocity, GainBox};
use crate::hapf::controller::{control_cost, Controller, Frame, Policy};
use crate::hapf::rollout::{rollout, PolicyFlow};
use crate::hapf::samples;
use crate::map::harmonic_map::HarmonicMap;
use crate::hapf::training::{least_squares, policy_change};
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

/// The `energy` policy: the box projection of the critic's u* = -∇V/(2ρ).
#[derive(Debug, Clone)]
pub struct EnergyPolicy {
    pub critic: EnergyCritic,
    pub gains: GainBox,
    rho: f64,
    u_max: f64,
}

impl EnergyPolicy {
    /// k at a frame for the critic's gradient there.
    fn gains_for(&self, frame: &Frame, grad_v: Vector2<f64>) -> DVector<f64> {
        self.gains.project_capped(&frame.pm, frame.alpha, desired_velocity(grad_v, self.rho, self.u_max), self.u_max)
    }
}

impl Policy for EnergyPolicy {
    fn gains(&self, _ctl: &Controller, frame: &Frame) -> DVector<f64> {
        self.gains_for(frame, self.critic.gradient(frame.p))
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

/// Draws the samples and builds the basis from `setup.hapf` exactly as
/// offline training does (seeded by `seed`), then [`train_energy`].
pub fn train_energy_on_map(map: &HarmonicMap, ctl: &Controller, setup: &EnergySetup, seed: u64) -> Result<TrainedEnergy, String> {
    let inverse = |q: Vector2<f64>| map.inverse(q);
    let valid = |p: Vector2<f64>| ctl.frame(p).is_some();
    let pts = samples::draw(setup.ws, setup.hapf, seed, &inverse, &valid)?;
    let basis = RbfBasis::new(setup.ws.bbox(), setup.hapf.grid, setup.hapf.overlap, setup.hapf.width_factor)?;
    train_energy(ctl, setup, basis, &pts)
}

/// Trains the `energy` policy on the samples (module doc). Errors name
/// the iteration and the reason (an invalid map at a sample, non-finite
/// regression entries, bad settings).
pub fn train_energy(ctl: &Controller, setup: &EnergySetup, basis: RbfBasis, samples: &[Vector2<f64>]) -> Result<TrainedEnergy, String> {
    let EnergySetup { ws, cost, rollout: rp, params, .. } = *setup;
    let gains = GainBox::new(params.k_floor, params.k_cap, params.tikhonov)?;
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
    let goal = ctl.goal();
    let l = basis.len();
    let mut policy = EnergyPolicy {
        critic: EnergyCritic { basis, weights: DVector::zeros(l), free: Quadratic::new(cost, [goal.x, goal.y]), goal, window: params.window },
        gains,
        rho: cost.rho,
        u_max: cost.u_max,
    };
    let fixed = precompute(ctl, &policy.critic, samples)?;
    let n = samples.len();
    // The pinning rows: wᵀφ(p0) = 0 and ∇(wᵀφ)(p0) = 0.
    let phi0 = policy.critic.basis.phi(goal);
    let (g0x, g0y) = policy.critic.basis.grad(goal);
    let selection: Vec<[f64; 2]> = {
        let m = params.selection_starts.min(n);
        (0..m).map(|i| samples[i * n / m]).map(|p| [p.x, p.y]).collect()
    };
    let score = |pol: &EnergyPolicy| -> (usize, f64) {
        let flow = PolicyFlow { ctl, policy: pol };
        let outs: Vec<(bool, f64)> = selection
            .par_iter()
            .map(|s| {
                let r = rollout(&flow, ws, *s, [goal.x, goal.y], cost, rp);
                (r.reached && r.cost.is_finite(), r.cost)
            })
            .collect();
        (outs.iter().filter(|o| o.0).count(), outs.iter().filter(|o| o.0).map(|o| o.1).sum())
    };
    // k⁽⁰⁾ = α·1 (clamped into the box), as offline training starts
    // (DESIGN.md section 6). Starting from the greedy policy of V = J_free
    // was measured too: it left 2 of 12 random thesis-square starts stalled
    // behind an obstacle, against none from α·1.
    let mut k: Vec<DVector<f64>> =
        fixed.frames.iter().map(|f| gains.project(&nalgebra::Matrix2xX::zeros(f.pm.ncols()), f.alpha, Vector2::zeros())).collect();
    let mut records = Vec::new();
    let mut best: Option<(EnergyPolicy, usize, (usize, f64))> = None;
    for iteration in 0..params.iterations {
        // Evaluation: X_nl = u_n·∇(sφ_l)(p_n), y_n = r_n + u_n·∇J_free(p_n).
        let u: Vec<Vector2<f64>> = fixed.frames.iter().zip(&k).map(|(f, kn)| &f.pm * kn).collect();
        let mut x = DMatrix::zeros(n + 3, l);
        let mut y = DVector::zeros(n + 3);
        for i in 0..n {
            let r = fixed.q[i] + cost.rho * u[i].norm_squared() + control_cost(&k[i], fixed.frames[i].alpha, params.barrier);
            y[i] = r + u[i].dot(&fixed.free_grad[i]);
        }
        for j in 0..l {
            for i in 0..n {
                x[(i, j)] = u[i].x * fixed.gx[(i, j)] + u[i].y * fixed.gy[(i, j)];
            }
        }
        let rms_row = (x.rows(0, n).norm_squared() / n as f64).sqrt();
        for (row, v) in [&phi0, &g0x, &g0y].into_iter().enumerate() {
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
        let w_old = policy.critic.weights.clone();
        policy.critic.weights = if iteration == 0 { solve.w.clone() } else { &w_old * (1.0 - params.blend) + &solve.w * params.blend };
        let w = &policy.critic.weights;
        let v = &fixed.free_value + &fixed.sphi * w;
        // Improvement at the samples: ∇V_n = ∇J_free + ∇(sφ)ᵀ w.
        let (dvx, dvy) = (&fixed.gx * w, &fixed.gy * w);
        let k_new: Vec<DVector<f64>> = fixed
            .frames
            .iter()
            .enumerate()
            .map(|(i, f)| policy.gains_for(f, fixed.free_grad[i] + Vector2::new(dvx[i], dvy[i])))
            .collect();
        let change = policy_change(&k, &k_new);
        records.push(TrainingIter {
            iteration,
            residual: solve.residual / y_norm.max(1e-300),
            condition: solve.condition,
            mean_v: v.mean(),
            min_v: v.min(),
            policy_change: change,
            weight_norm: w.norm(),
        });
        k = k_new;
        if !selection.is_empty() {
            let s = score(&policy);
            let better = match &best {
                None => true,
                Some((_, _, (reached, total))) => s.0 > *reached || (s.0 == *reached && s.1 < *total),
            };
            if better {
                best = Some((policy.clone(), iteration, s));
            }
        }
    }
    let last = params.iterations - 1;
    let (policy, kept_iteration, selection) = best.unwrap_or((policy, last, (0, f64::NAN)));
    Ok(TrainedEnergy { policy, iterations: records, kept_iteration, selection })
}

/// Method `energy` for a job: training on the `[hapf]` grid, overlap and
/// samples (its train_s; every iteration goes to training/), then one
/// rollout per start with the kept policy.
pub fn run(job: &hapf_proto::job::Job, hapf: &HapfParams, params: &EnergyParams) -> hapf_proto::job::JobResult {
    let planner = hapf_proto::job::Planner::Energy(hapf_proto::methods::energy::Settings { hapf: *hapf, energy: *params });
    crate::hapf::runner::run_prepared(job, &planner, |map, ctl| {
        let setup = EnergySetup { ws: &job.workspace, cost: &job.cost, rollout: &job.rollout, hapf, params };
        let t = train_energy_on_map(map, ctl, &setup, job.seed)?;
        Ok(crate::hapf::runner::Prepared { policy: t.policy, iterations: t.iterations.len() as u64, training: t.iterations })
    })
}
