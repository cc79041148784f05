//! The projection actor (DESIGN.md section 13): the gains k in the box
//! ε·α(p) ≤ k_i ≤ K·α(p) whose velocity P(p) k is nearest a desired
//! velocity u*(p).
//!
//! P is 2 x (M+1) with M+1 ≥ 2 (4 on the thesis square), so
//! |P k - u*|² alone has a whole affine set of minimisers, and a rollout
//! needs k to be a single, continuous function of p. So the objective is
//!
//!   f(k) = |P k - u*|² + λ |k - α·1|²,   λ = δ ‖P‖_F²,
//!
//! minimised over the box. λ > 0 makes f strictly convex, so the minimiser
//! is unique, and it is Lipschitz-continuous in (P, u*, α) (a strictly
//! convex QP with continuous data): the controller stays a continuous
//! field. Among the (near-)minimisers of the plain least squares the term
//! picks the one nearest the harmonic gains α·1, the policy the thesis
//! starts from. Scaling δ by ‖P‖_F² makes the choice invariant to the size
//! of P (which vanishes like |p - p0| at the goal): the Tikhonov term
//! always weighs δ relative to the data term, so it changes the velocity by
//! a relative O(δ) where the box is not active. `ceiling` uses δ = 1e-4
//! (1e-4 and 1e-8 gave the same gaps, and the larger δ the smoother
//! field); `energy` uses δ = 0.01, measured better with its learned critic.
//!
//! The solver is the primal active-set method for a strictly convex QP with
//! bounds (Nocedal & Wright, Numerical Optimization, Alg. 16.3), started at
//! the box point nearest α·1: fix the bound variables, solve the reduced
//! (M+1 - |fixed|)-square system by Cholesky, step to the first blocking
//! bound or, when the step is feasible, free the bound variable whose KKT
//! multiplier has the wrong sign. It terminates in finitely many steps at
//! the exact minimiser (KKT verified in the tests against brute force);
//! with M+1 = 4 it takes a few steps, about a microsecond each. Each step
//! solves a reduced system either by dense Cholesky ([`Solver::Dense`],
//! O(n³) per step) or, since H = MᵀM + λI is the identity plus rank 2, by
//! Woodbury in O(n) ([`Solver::LowRank`], used by `energy`: with M = 16
//! obstacles the dense steps were over half of its rollouts' time);
//! or by Newton steps on the QP's two-variable dual ([`Solver::Dual`],
//! O(n) a step). A new box is dense up to [`SMALL_UNKNOWNS`] = 8 unknowns
//! (the thesis square, whose rows are pinned) and dual above.
//!
//! **Circulation** (DESIGN.md section 15). With the vortex columns R beside
//! P ([`crate::field::controller::vortex_matrix`]), the unknowns are (k, w),
//! 2(M+1) of them, and the objective is
//!
//!   |P k + R w - u*|² + δ‖[P R]‖_F² (|k - α·1|² + |w|²)
//!
//! over ε·α ≤ k_i ≤ K·α, -W·α ≤ w_j ≤ W·α ([`GainBox::project_split`]).
//! It is the same strictly convex box QP, solved by the same active-set
//! method, with the Tikhonov centre (α·1, 0): among near-minimisers, the
//! one nearest the harmonic gains with the least circulation, so (k, w) is
//! unique and continuous in p. With W = 0 the w block is skipped and w = 0,
//! so the thesis class is reproduced bit for bit (pinned by a test).
//!
//! The methods that fly this actor, beyond the thesis (sections 13 and 15), differ
//! only in the critic u* comes from: [`ceiling`] (fast marching on the
//! objective's HJB), [`energy`] (policy iteration on the energy critic)
//! and [`roadmap`] (Bellman backups on a sample graph).

pub mod ceiling;
pub mod energy;
pub mod roadmap;

use crate::cost::Scored;
use crate::field::controller::Frame;
use hapf_proto::geometry::Point;
use hapf_proto::job::{CostParams, Objective};
use nalgebra::{DMatrix, DVector, Matrix2xX, Vector2};

/// The box ε·α ≤ k_i ≤ K·α, the circulation box -W·α ≤ w_j ≤ W·α and the
/// Tikhonov weight δ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainBox {
    /// ε > 0.
    pub floor: f64,
    /// K > ε.
    pub cap: f64,
    /// δ > 0.
    pub tikhonov: f64,
    /// W ≥ 0: the vortex weights' bound (DESIGN.md section 15). 0 is the
    /// thesis class: the w block is skipped and w = 0.
    pub circulation: f64,
    /// How problems of up to [`SMALL_UNKNOWNS`] unknowns are solved
    /// ([`GainBox::new`]: `Dense`).
    pub solver: Solver,
    /// How larger ones are ([`GainBox::new`]: `Dual`).
    pub large: Solver,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Bound {
    Free,
    Lower,
    Upper,
}

/// How the active-set method solves its reduced systems (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Solver {
    /// Cholesky of the reduced (M+1 - |fixed|)-square block of H: O(n³)
    /// per active-set step. The thesis-class projection is pinned bit for
    /// bit on it (`ceiling`, `roadmap`).
    Dense,
    /// H = MᵀM + λI is the identity plus rank 2, so the reduced system
    /// (M_FᵀM_F + λI) x = r is solved in O(|F|) by Woodbury:
    ///
    ///   x = (r - M_Fᵀ S⁻¹ M_F r)/λ,   S = λI₂ + M_F M_Fᵀ (2 x 2, SPD),
    ///
    /// and the gradient H k - b = Mᵀ(M k) + λk - b in O(n). The same
    /// iterates as `Dense` in exact arithmetic; the bits differ by
    /// rounding. Used by `energy`, whose rollouts with M = 16 obstacles
    /// spent most of their time in the dense Cholesky steps.
    LowRank,
    /// The dual Newton method (module doc): the dual of the box QP is a
    /// concave, piecewise-quadratic function of two variables, so a
    /// safeguarded Newton iteration on it costs O(n) a step and ends in a
    /// handful of steps, where the active set frees or fixes one bound a
    /// step (O(n²) a projection at least). The same minimiser; the bits
    /// differ by rounding.
    Dual,
}

/// Up to this many unknowns a [`GainBox`] uses its `solver`; above, its
/// `large` one ([`GainBox::new`]: dense up to 8, dual above). On the thesis
/// square (M + 1 = 4, 8 with circulation) that is the small solver, so its
/// pinned rows stay bit for bit; on a room of 40 disks (82 unknowns with
/// circulation) the dense active-set steps were 60% of a `ceiling`
/// rollout, and on OMPL's 70 circles the Woodbury active set was a third
/// of `energy`'s training (issue 28).
pub const SMALL_UNKNOWNS: usize = 8;

/// One strictly convex box QP: minimise |M x - u*|² + λ|x - c|² over
/// lo ≤ x ≤ hi, started at `start` (inside the box), λ = δ‖M‖_F².
struct BoxQp<'a> {
    m: &'a Matrix2xX<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// c, the Tikhonov centre.
    centre: Vec<f64>,
    start: Vec<f64>,
}

/// The linear algebra of one [`BoxQp`] under a [`Solver`]: the gradient
/// H k - b and the minimiser over the free variables with the others fixed.
enum Hessian<'a> {
    Dense { h: DMatrix<f64> },
    LowRank { m: &'a Matrix2xX<f64>, lambda: f64 },
}

impl Hessian<'_> {
    /// max |H_ij| (for the multiplier tolerance).
    fn amax(&self) -> f64 {
        match self {
            Hessian::Dense { h } => h.amax(),
            Hessian::LowRank { m, lambda } => {
                // |H_ij| = |m_i·m_j + λδ_ij| ≤ max(|m_i|² + λ, max_{i≠j} |m_i·m_j|) ≤ max |m_i|² + λ;
                // the diagonal attains the first bound, so that is max |H_ij| exactly.
                m.column_iter().map(|c| c.norm_squared()).fold(0.0, f64::max) + lambda
            }
        }
    }

    /// H k - b.
    fn gradient(&self, k: &DVector<f64>, b: &DVector<f64>) -> DVector<f64> {
        match self {
            Hessian::Dense { h } => h * k - b,
            Hessian::LowRank { m, lambda } => {
                let u = *m * k;
                DVector::from_fn(k.len(), |i, _| m.column(i).dot(&u) + lambda * k[i] - b[i])
            }
        }
    }

    /// The minimiser over the free variables `free` of ½xᵀHx - bᵀx with the
    /// others fixed at k: H_FF x = b_F - H_{F,fixed} k_fixed. None when the
    /// reduced system is not positive definite (numerically).
    fn solve_free(&self, free: &[usize], bound: &[Bound], k: &DVector<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
        let n = k.len();
        match self {
            Hessian::Dense { h } => {
                let hf = DMatrix::from_fn(free.len(), free.len(), |a, c| h[(free[a], free[c])]);
                let rhs = DVector::from_fn(free.len(), |a, _| {
                    let i = free[a];
                    b[i] - (0..n).filter(|j| bound[*j] != Bound::Free).map(|j| h[(i, j)] * k[j]).sum::<f64>()
                });
                Some(hf.cholesky()?.solve(&rhs))
            }
            Hessian::LowRank { m, lambda } => {
                // u_fixed = Σ_{j fixed} m_j k_j; r_i = b_i - m_i·u_fixed (H_ij = m_i·m_j off the diagonal).
                let mut u_fixed = Vector2::zeros();
                for j in (0..n).filter(|j| bound[*j] != Bound::Free) {
                    u_fixed += m.column(j) * k[j];
                }
                let r = DVector::from_fn(free.len(), |a, _| b[free[a]] - m.column(free[a]).dot(&u_fixed));
                // S = λI₂ + M_F M_Fᵀ and M_F r.
                let (mut s, mut mr) = (nalgebra::Matrix2::identity() * *lambda, Vector2::zeros());
                for (a, &i) in free.iter().enumerate() {
                    let c = m.column(i);
                    s += c * c.transpose();
                    mr += c * r[a];
                }
                let z = s.cholesky()?.solve(&mr);
                let x = DVector::from_fn(free.len(), |a, _| (r[a] - m.column(free[a]).dot(&z)) / lambda);
                x.iter().all(|v| v.is_finite()).then_some(x)
            }
        }
    }
}

impl BoxQp<'_> {
    /// The primal active-set method (module doc). Returns `start` when the
    /// data are degenerate (λ = 0 or not finite, u* not finite).
    fn solve(&self, solver: Solver, tikhonov: f64, alpha: f64, target: Vector2<f64>) -> DVector<f64> {
        let (m, lo, hi) = (self.m, &self.lo, &self.hi);
        let n = m.ncols();
        let mut k = DVector::from_column_slice(&self.start);
        let lambda = tikhonov * m.norm_squared();
        if !(lambda > 0.0 && lambda.is_finite() && target.iter().all(|v| v.is_finite()) && alpha > 0.0 && alpha.is_finite()) {
            return k;
        }
        // f/2 = ½ kᵀ H k - bᵀ k + const, H = MᵀM + λI, b = Mᵀu* + λc.
        let h = match solver {
            Solver::Dense => Hessian::Dense { h: m.tr_mul(m) + DMatrix::identity(n, n) * lambda },
            Solver::LowRank => Hessian::LowRank { m, lambda },
            Solver::Dual => return self.solve_dual(lambda, target),
        };
        let mut b = m.tr_mul(&target);
        for (bi, ci) in b.iter_mut().zip(&self.centre) {
            *bi += lambda * ci;
        }
        let mut bound: Vec<Bound> = (0..n)
            .map(|i| if k[i] == lo[i] { Bound::Lower } else if k[i] == hi[i] { Bound::Upper } else { Bound::Free })
            .collect();
        // The multiplier tolerance: rounding of H k - b.
        let reach = lo.iter().chain(hi).fold(0.0f64, |a, v| a.max(v.abs()));
        let tol = 1e-13 * (h.amax() * reach + b.amax());
        for _ in 0..(10 * n + 10) {
            let free: Vec<usize> = (0..n).filter(|&i| bound[i] == Bound::Free).collect();
            // The minimiser over the free variables with the others fixed.
            let mut step_ok = true;
            if !free.is_empty() {
                let Some(target_f) = h.solve_free(&free, &bound, &k, &b) else { return k };
                // The largest t ≤ 1 keeping k + t (k* - k) in the box.
                let (mut t, mut blocking) = (1.0, None);
                for (a, &i) in free.iter().enumerate() {
                    let d = target_f[a] - k[i];
                    let limit = if d < 0.0 { (lo[i] - k[i]) / d } else if d > 0.0 { (hi[i] - k[i]) / d } else { f64::INFINITY };
                    if limit < t {
                        t = limit.max(0.0);
                        blocking = Some((i, if d < 0.0 { Bound::Lower } else { Bound::Upper }));
                    }
                }
                for (a, &i) in free.iter().enumerate() {
                    k[i] = (k[i] + t * (target_f[a] - k[i])).clamp(lo[i], hi[i]);
                }
                if let Some((i, side)) = blocking {
                    k[i] = if side == Bound::Lower { lo[i] } else { hi[i] };
                    bound[i] = side;
                    step_ok = false;
                }
            }
            if !step_ok {
                continue;
            }
            // KKT: the gradient H k - b is ≥ 0 at a lower bound, ≤ 0 at an upper one.
            let grad = h.gradient(&k, &b);
            let worst = (0..n)
                .filter_map(|i| match bound[i] {
                    Bound::Lower if grad[i] < -tol => Some((i, -grad[i])),
                    Bound::Upper if grad[i] > tol => Some((i, grad[i])),
                    _ => None,
                })
                .max_by(|a, c| a.1.total_cmp(&c.1));
            match worst {
                Some((i, _)) => bound[i] = Bound::Free,
                None => return k,
            }
        }
        k
    }
}

impl BoxQp<'_> {
    /// The box QP by its dual ([`Solver::Dual`]). With v = M x and a
    /// multiplier y ∈ R² for v = M x, the Lagrangian separates:
    ///
    ///   x(y) = clamp(c - Mᵀy/(2λ), lo, hi),
    ///   g(y) = -|y|²/4 - yᵀu* + λ|x(y) - c|² + yᵀM x(y),
    ///
    /// g is concave and C¹ with ∇g(y) = M x(y) - u* - y/2, and piecewise
    /// quadratic, with generalised Hessian -(I/2 + M_F M_Fᵀ/(2λ)) over the
    /// variables F strictly inside their bounds. Newton steps on ∇g = 0 with
    /// a backtracking line search on g (so every step ascends) end when the
    /// step no longer moves y; the strictly convex QP has no duality gap, so
    /// x(y*) is its unique minimiser. O(n) a step.
    fn solve_dual(&self, lambda: f64, target: Vector2<f64>) -> DVector<f64> {
        let m = self.m;
        let n = m.ncols();
        let x_of = |y: &Vector2<f64>| -> DVector<f64> {
            DVector::from_fn(n, |i, _| (self.centre[i] - m.column(i).dot(y) / (2.0 * lambda)).clamp(self.lo[i], self.hi[i]))
        };
        let dual = |y: &Vector2<f64>, x: &DVector<f64>| -> f64 {
            let dx: f64 = x.iter().zip(&self.centre).map(|(xi, ci)| (xi - ci) * (xi - ci)).sum();
            -0.25 * y.norm_squared() - y.dot(&target) + lambda * dx + y.dot(&(m * x))
        };
        let mut y = Vector2::zeros();
        let mut x = x_of(&y);
        let mut g = dual(&y, &x);
        for _ in 0..200 {
            let grad = m * &x - target - 0.5 * y;
            // -H = I/2 + M_F M_Fᵀ/(2λ), over the strictly free variables.
            let mut neg_h = nalgebra::Matrix2::identity() * 0.5;
            for i in 0..n {
                if x[i] > self.lo[i] && x[i] < self.hi[i] {
                    let c = m.column(i);
                    neg_h += c * c.transpose() / (2.0 * lambda);
                }
            }
            let Some(chol) = neg_h.cholesky() else { break };
            let d = chol.solve(&grad);
            let mut t = 1.0;
            let mut moved = false;
            for _ in 0..60 {
                let y_try = y + d * t;
                let x_try = x_of(&y_try);
                let g_try = dual(&y_try, &x_try);
                if g_try >= g {
                    // A step below rounding of y ends it: ∇g = 0 to working precision.
                    moved = (y_try - y).norm() > 1e-15 * (y.norm() + target.norm());
                    (y, x, g) = (y_try, x_try, g_try);
                    break;
                }
                t *= 0.5;
            }
            if !moved {
                break;
            }
        }
        x
    }
}

impl GainBox {
    /// Checks 0 < ε < K and δ > 0 (all finite); no circulation (W = 0).
    pub fn new(floor: f64, cap: f64, tikhonov: f64) -> Result<GainBox, String> {
        if !(floor > 0.0 && cap > floor && cap.is_finite()) {
            return Err(format!("the gain box needs 0 < k_floor < k_cap < inf, got k_floor = {floor}, k_cap = {cap}"));
        }
        if !(tikhonov > 0.0 && tikhonov.is_finite()) {
            return Err(format!("the box projection's Tikhonov weight must be positive and finite, got {tikhonov}"));
        }
        Ok(GainBox { floor, cap, tikhonov, circulation: 0.0, solver: Solver::Dense, large: Solver::Dual })
    }

    /// The same box with the vortex bound W (0 ≤ W < ∞).
    pub fn with_circulation(self, circulation: f64) -> Result<GainBox, String> {
        if !(circulation >= 0.0 && circulation.is_finite()) {
            return Err(format!("circulation must be finite and >= 0, got {circulation}"));
        }
        Ok(GainBox { circulation, ..self })
    }

    /// The same box solved by `solver` at every size (the minimiser is the
    /// same up to rounding; [`Solver`]).
    pub fn with_solver(self, solver: Solver) -> GainBox {
        GainBox { solver, large: solver, ..self }
    }

    /// The same box with `solver` for problems of up to [`SMALL_UNKNOWNS`]
    /// unknowns, the large ones unchanged.
    pub fn with_small_solver(self, solver: Solver) -> GainBox {
        GainBox { solver, ..self }
    }

    /// The solver that runs for `n` unknowns.
    fn solver_for(&self, n: usize) -> Solver {
        if n <= SMALL_UNKNOWNS {
            self.solver
        } else {
            self.large
        }
    }

    /// The box point nearest the harmonic gains: k = α·1 clamped to the box,
    /// w = 0, for a matrix of `n` columns whose first `k_len` are P.
    pub fn centre(&self, k_len: usize, n: usize, alpha: f64) -> DVector<f64> {
        let c = alpha.clamp(self.floor * alpha, self.cap * alpha);
        DVector::from_fn(n, |i, _| if i < k_len { c } else { 0.0 })
    }

    /// k = argmin over ε·α ≤ k_i ≤ K·α of |P k - u*|² + δ‖P‖_F²|k - α·1|²
    /// (module doc): the thesis class, every column of `pm` a gain. With
    /// P = 0 every k fits equally, and the minimiser of the limit is the box
    /// point nearest α·1. Non-finite input gives that point too, so the
    /// result is always inside the box.
    pub fn project(&self, pm: &Matrix2xX<f64>, alpha: f64, target: Vector2<f64>) -> DVector<f64> {
        let n = pm.ncols();
        let (lo, hi) = (self.floor * alpha, self.cap * alpha);
        let start = vec![alpha.clamp(lo, hi); n];
        BoxQp { m: pm, lo: vec![lo; n], hi: vec![hi; n], centre: vec![alpha; n], start }.solve(self.solver_for(n), self.tikhonov, alpha, target)
    }

    /// The projection over (k, w) (DESIGN.md section 15) for a matrix
    /// [P | R] whose first `k_len` columns are P:
    ///
    ///   argmin |P k + R w - u*|² + δ‖[P R]‖_F² (|k - α·1|² + |w|²)
    ///   over ε·α ≤ k_i ≤ K·α, -W·α ≤ w_j ≤ W·α.
    ///
    /// The tie-break pulls k towards the harmonic gains and w towards no
    /// circulation, so the minimiser is unique and continuous in p, as in
    /// the thesis class. With W = 0 (or no R columns) the w block is skipped:
    /// k is [`GainBox::project`] of P bit for bit, and w = 0.
    pub fn project_split(&self, pm: &Matrix2xX<f64>, k_len: usize, alpha: f64, target: Vector2<f64>) -> DVector<f64> {
        let n = pm.ncols();
        if k_len >= n {
            return self.project(pm, alpha, target);
        }
        if self.circulation == 0.0 {
            return self.project(&pm.columns(0, k_len).into_owned(), alpha, target).resize_vertically(n, 0.0);
        }
        let (lo, hi, wb) = (self.floor * alpha, self.cap * alpha, self.circulation * alpha);
        let side = |kv: f64, wv: f64| (0..n).map(|i| if i < k_len { kv } else { wv }).collect::<Vec<f64>>();
        let qp = BoxQp { m: pm, lo: side(lo, -wb), hi: side(hi, wb), centre: side(alpha, 0.0), start: side(alpha.clamp(lo, hi), 0.0) };
        qp.solve(self.solver_for(n), self.tikhonov, alpha, target)
    }

    /// [`GainBox::project_split`] at a controller frame (its pm, k_len, α).
    pub fn project_frame(&self, frame: &Frame, target: Vector2<f64>) -> DVector<f64> {
        self.project_split(&frame.pm, frame.k_len, frame.alpha, target)
    }

    /// [`GainBox::project`], then k scaled down so that |P k| ≤ ū (DESIGN.md
    /// section 13) and raised back to the floor where scaling crossed it.
    /// The target is usually clipped to ū already, but the nearest box
    /// point to a target can be faster than the target itself (when the
    /// floor is active), so the speed bound is enforced on P k.
    pub fn project_capped(&self, pm: &Matrix2xX<f64>, alpha: f64, target: Vector2<f64>, u_max: f64) -> DVector<f64> {
        self.cap_speed(pm, pm.ncols(), alpha, self.project(pm, alpha, target), u_max)
    }

    /// [`GainBox::project_frame`] with the speed bound of
    /// [`GainBox::project_capped`]: (k, w) scaled down together so that
    /// |P k + R w| ≤ ū, then k raised back to the floor (w's box is
    /// symmetric, so scaling keeps w in it).
    pub fn project_frame_capped(&self, frame: &Frame, target: Vector2<f64>, u_max: f64) -> DVector<f64> {
        self.cap_speed(&frame.pm, frame.k_len, frame.alpha, self.project_frame(frame, target), u_max)
    }

    fn cap_speed(&self, pm: &Matrix2xX<f64>, k_len: usize, alpha: f64, mut k: DVector<f64>, u_max: f64) -> DVector<f64> {
        let speed = (pm * &k).norm();
        if speed > u_max {
            let lo = self.floor * alpha;
            for (i, v) in k.iter_mut().enumerate() {
                *v *= u_max / speed;
                if i < k_len {
                    *v = v.max(lo);
                }
            }
        }
        k
    }
}

/// The desired velocity of a critic V: u* = -∇V/(2ρ), the minimiser of the
/// Hamiltonian ∇V·u + ρ|u|² of the common functional (DESIGN.md sections
/// 8, 13), clipped to |u*| ≤ ū (the minimiser over the disk |u| ≤ ū is the
/// radial clip, since the Hamiltonian is isotropic in u about -∇V/(2ρ)).
pub fn desired_velocity(grad_v: Vector2<f64>, rho: f64, u_max: f64) -> Vector2<f64> {
    clipped(-grad_v / (2.0 * rho), u_max)
}

/// The HJB equation a box-projection critic solves, and its policy
/// improvement, for the sweep's objective (DESIGN.md sections 13 and 16):
/// - quadratic: |∇T| = c(p), §8's per-length cost, and
///   u* = −∇T/(2ρ) clipped to ū ([`desired_velocity`]);
/// - length: the minimum-time problem |∇T| = 1/ū, whose time-optimal
///   flow is the shortest path flown at ū: u* = −ū ∇T/|∇T|. T is solved
///   as the distance (|∇T| = 1), which has the same direction field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hjb {
    pub objective: Objective,
    pub cost: CostParams,
}

impl From<&CostParams> for Hjb {
    /// §8's J: the thesis's objective.
    fn from(cost: &CostParams) -> Hjb {
        Hjb { objective: Objective::Quadratic, cost: *cost }
    }
}

impl Hjb {
    pub fn new(objective: Objective, cost: &CostParams) -> Hjb {
        Hjb { objective, cost: *cost }
    }

    /// The functional whose value T the critic approximates: c(p) of §8,
    /// or c ≡ 1.
    pub fn functional(&self, goal: Point) -> Scored {
        Scored::new(self.objective, &self.cost, goal)
    }

    /// ∇T near the goal, where T is the free-space value: 2√(βρ)(p − p0)
    /// on the quadratic's uncapped branch, (p − p0)/|p − p0| for length.
    pub fn seed_gradient(&self, d: Vector2<f64>) -> Vector2<f64> {
        match self.objective {
            Objective::Quadratic => d * (2.0 * (self.cost.beta * self.cost.rho).sqrt()),
            Objective::Length => d / d.norm().max(f64::MIN_POSITIVE),
        }
    }

    /// u*(p) from ∇T(p) (the type doc).
    pub fn desired(&self, grad: Vector2<f64>) -> Vector2<f64> {
        match self.objective {
            Objective::Quadratic => desired_velocity(grad, self.cost.rho, self.cost.u_max),
            Objective::Length => {
                let n = grad.norm();
                if n > 0.0 { -grad * (self.cost.u_max / n) } else { Vector2::zeros() }
            }
        }
    }

    /// Why these settings allow no policy: the quadratic improvement
    /// divides by ρ.
    pub fn check(&self, method: &str) -> Result<(), String> {
        if self.objective == Objective::Quadratic && !(self.cost.rho > 0.0) {
            return Err(format!("{method} needs ρ > 0 (u* = -∇V/(2ρ)), got {}", self.cost.rho));
        }
        Ok(())
    }
}

/// u clipped to |u| ≤ ū.
fn clipped(u: Vector2<f64>, u_max: f64) -> Vector2<f64> {
    let n = u.norm();
    if n > u_max {
        u * (u_max / n)
    } else {
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The box of (k, w) for a matrix of n columns whose first k_len are P:
    /// (lower bounds, upper bounds, Tikhonov centre).
    fn bounds(bx: &GainBox, k_len: usize, n: usize, alpha: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let w = if n > k_len { bx.circulation * alpha } else { 0.0 };
        let pick = |a: f64, b: f64| (0..n).map(|i| if i < k_len { a } else { b }).collect::<Vec<f64>>();
        (pick(bx.floor * alpha, -w), pick(bx.cap * alpha, w), pick(alpha, 0.0))
    }

    /// |M x - u*|² + δ‖M‖_F²|x - c|² (the module doc's objective, and
    /// section 15's over (k, w)).
    fn objective_split(pm: &Matrix2xX<f64>, k_len: usize, alpha: f64, target: Vector2<f64>, delta: f64, x: &DVector<f64>) -> f64 {
        let c = DVector::from_fn(pm.ncols(), |i, _| if i < k_len { alpha } else { 0.0 });
        (pm * x - target).norm_squared() + delta * pm.norm_squared() * (x - c).norm_squared()
    }

    fn objective(pm: &Matrix2xX<f64>, alpha: f64, target: Vector2<f64>, delta: f64, k: &DVector<f64>) -> f64 {
        objective_split(pm, pm.ncols(), alpha, target, delta, k)
    }

    /// Largest violation of the KKT conditions of the box QP, relative to
    /// the gradient's scale: interior components have zero gradient, lower
    /// ones a non-negative, upper ones a non-positive gradient.
    fn kkt_split(pm: &Matrix2xX<f64>, k_len: usize, alpha: f64, target: Vector2<f64>, bx: &GainBox, x: &DVector<f64>) -> f64 {
        let (lo, hi, c) = bounds(bx, k_len, pm.ncols(), alpha);
        let lambda = bx.tikhonov * pm.norm_squared();
        let grad = pm.tr_mul(&(pm * x - target)) + (x - DVector::from_vec(c)) * lambda;
        let reach = bx.cap.max(if pm.ncols() > k_len { bx.circulation } else { 0.0 }) * alpha;
        let scale = pm.norm() * (pm.norm() * reach + target.norm()) + 1e-300;
        let near = |v: f64, b: f64| (v - b).abs() <= 1e-14 * b.abs().max(reach);
        let mut worst: f64 = 0.0;
        for i in 0..x.len() {
            assert!(x[i] >= lo[i] && x[i] <= hi[i], "component {i} = {} outside [{}, {}]", x[i], lo[i], hi[i]);
            let v = if near(x[i], lo[i]) {
                (-grad[i]).max(0.0)
            } else if near(x[i], hi[i]) {
                grad[i].max(0.0)
            } else {
                grad[i].abs()
            };
            worst = worst.max(v / scale);
        }
        worst
    }

    fn kkt_violation(pm: &Matrix2xX<f64>, alpha: f64, target: Vector2<f64>, bx: &GainBox, k: &DVector<f64>) -> f64 {
        kkt_split(pm, pm.ncols(), alpha, target, bx, k)
    }

    fn random_case(rng: &mut ChaCha8Rng, n: usize) -> (Matrix2xX<f64>, f64, Vector2<f64>) {
        let scale = 10f64.powf(rng.random_range(-3.0..1.0));
        let pm = Matrix2xX::from_fn(n, |_, _| rng.random_range(-1.0..1.0) * scale);
        let alpha = rng.random_range(0.05..0.5);
        let target = Vector2::new(rng.random_range(-1.5..1.5), rng.random_range(-1.5..1.5));
        (pm, alpha, target)
    }

    /// FNV-1a over the bits of every gain of `project` and `project_capped`
    /// on 3,000 seeded random problems (n = 1..6, boxes of three sizes).
    fn thesis_projection_fingerprint(project: impl Fn(&GainBox, &Matrix2xX<f64>, f64, Vector2<f64>, Option<f64>) -> DVector<f64>) -> u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(41);
        let boxes = [GainBox::new(0.05, 1000.0, 1e-4).unwrap(), GainBox::new(0.2, 20.0, 1e-2).unwrap(), GainBox::new(0.05, 5.0, 1e-8).unwrap()];
        let mut hash: u64 = 0xcbf29ce484222325;
        for case in 0..3000 {
            let n = 1 + case % 6;
            let (pm, alpha, target) = random_case(&mut rng, n);
            let bx = &boxes[case % 3];
            let cap = (case % 2 == 1).then_some(0.7);
            for v in project(bx, &pm, alpha, target * 2.0, cap).iter() {
                for byte in v.to_bits().to_le_bytes() {
                    hash = (hash ^ byte as u64).wrapping_mul(0x100000001b3);
                }
            }
        }
        hash
    }

    /// W = 0 reproduces the thesis class: the same gains, bit for bit, as
    /// the projection before circulation existed.
    #[test]
    fn thesis_class_projection_is_pinned_bit_for_bit() {
        let got = thesis_projection_fingerprint(|bx, pm, alpha, t, cap| match cap {
            Some(u) => bx.project_capped(pm, alpha, t, u),
            None => bx.project(pm, alpha, t),
        });
        // The fingerprint of the thesis-class projection as of commit 800a0d1
        // (before the (k, w) projection), computed by that code.
        assert_eq!(got, 0xa4f9e251bf8b693b, "fingerprint {got:#x}");
    }

    #[test]
    fn projection_satisfies_kkt_and_stays_in_the_box_on_random_problems() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let bx = GainBox::new(0.05, 20.0, 1e-4).unwrap();
        for n in 1..=6 {
            for _ in 0..2000 {
                let (pm, alpha, target) = random_case(&mut rng, n);
                let k = bx.project(&pm, alpha, target);
                assert!(k.iter().all(|&v| v >= bx.floor * alpha && v <= bx.cap * alpha), "{k} outside the box");
                let v = kkt_violation(&pm, alpha, target, &bx, &k);
                assert!(v < 1e-10, "n = {n}: KKT violated by {v:e}: P = {pm}, α = {alpha}, u* = {target}, k = {k}");
            }
        }
    }

    #[test]
    fn projection_is_no_worse_than_brute_force_over_a_grid_and_random_points() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let bx = GainBox::new(0.2, 5.0, 1e-3).unwrap();
        for n in [1usize, 2, 3] {
            for _ in 0..40 {
                let (pm, alpha, target) = random_case(&mut rng, n);
                let k = bx.project(&pm, alpha, target);
                let best = objective(&pm, alpha, target, bx.tikhonov, &k);
                let (lo, hi) = (bx.floor * alpha, bx.cap * alpha);
                // A 41-point grid per axis (n ≤ 3: at most 68,921 points), plus the corners.
                let m = 41usize;
                let total = m.pow(n as u32);
                let mut kg = DVector::zeros(n);
                for idx in 0..total {
                    let mut r = idx;
                    for i in 0..n {
                        kg[i] = lo + (hi - lo) * (r % m) as f64 / (m - 1) as f64;
                        r /= m;
                    }
                    let f = objective(&pm, alpha, target, bx.tikhonov, &kg);
                    assert!(best <= f + 1e-12 * f.max(1.0), "grid point {kg} beats {k}: {f} < {best}");
                }
                for _ in 0..500 {
                    let kr = DVector::from_fn(n, |_, _| rng.random_range(lo..hi));
                    let f = objective(&pm, alpha, target, bx.tikhonov, &kr);
                    assert!(best <= f + 1e-12 * f.max(1.0));
                }
            }
        }
        // n = 4 (the thesis square): random feasible points only.
        for _ in 0..200 {
            let (pm, alpha, target) = random_case(&mut rng, 4);
            let k = bx.project(&pm, alpha, target);
            let best = objective(&pm, alpha, target, bx.tikhonov, &k);
            for _ in 0..2000 {
                let kr = DVector::from_fn(4, |_, _| rng.random_range(bx.floor * alpha..bx.cap * alpha));
                let f = objective(&pm, alpha, target, bx.tikhonov, &kr);
                assert!(best <= f + 1e-12 * f.max(1.0));
            }
        }
    }

    /// The Woodbury solver reaches the same minimiser as the dense one (to
    /// rounding) and satisfies KKT, in the thesis class and with
    /// circulation, up to M+1 = 17 (the forest).
    #[test]
    fn low_rank_solver_matches_the_dense_one_and_satisfies_kkt() {
        let mut rng = ChaCha8Rng::seed_from_u64(31);
        let mut differs = 0;
        for (i, dense) in [GainBox::new(0.2, 20.0, 1e-2).unwrap(), GainBox::new(0.05, 1000.0, 1e-4).unwrap()].into_iter().enumerate() {
            for w in [0.0, 20.0] {
                let dense = dense.with_circulation(w).unwrap().with_solver(Solver::Dense);
                let fast = dense.with_solver(Solver::LowRank);
                assert_ne!(dense, fast);
                for k_len in [1usize, 2, 4, 9, 17] {
                    for _ in 0..300 {
                        let n = if w > 0.0 { 2 * k_len } else { k_len };
                        let (pm, alpha, target) = random_case(&mut rng, n);
                        let target = target * 3.0;
                        let (xd, xf) = (dense.project_split(&pm, k_len, alpha, target), fast.project_split(&pm, k_len, alpha, target));
                        let v = kkt_split(&pm, k_len, alpha, target, &fast, &xf);
                        assert!(v < 1e-10, "box {i} W = {w} M+1 = {k_len}: KKT violated by {v:e}");
                        let (fd, ff) = (objective_split(&pm, k_len, alpha, target, dense.tikhonov, &xd), objective_split(&pm, k_len, alpha, target, dense.tikhonov, &xf));
                        assert!((ff - fd).abs() <= 1e-10 * fd.max(1e-300), "objective {ff} against dense {fd}");
                        assert!((&xf - &xd).amax() <= 1e-8 * alpha * dense.cap, "{xf} against dense {xd}");
                        differs += (xf != xd) as usize;
                    }
                }
            }
        }
        // A different computation: the bits differ somewhere (else this test
        // would not be exercising the Woodbury path).
        assert!(differs > 0);
    }

    /// The dual Newton solver reaches the dense active set's minimiser (to
    /// rounding) and satisfies KKT from 1 unknown up to OMPL's 70 circles
    /// with circulation (142), with boxes as wide as ceiling's K = W = 3·10⁷.
    #[test]
    fn dual_solver_matches_the_dense_one_and_satisfies_kkt() {
        let mut rng = ChaCha8Rng::seed_from_u64(32);
        let boxes = [GainBox::new(0.2, 30.0, 1e-2).unwrap(), GainBox::new(0.05, 100.0, 1e-4).unwrap(), GainBox::new(0.05, 3e7, 1e-6).unwrap()];
        for (i, b) in boxes.into_iter().enumerate() {
            for w in [0.0, if i == 2 { 3e7 } else { 20.0 }] {
                let dense = b.with_circulation(w).unwrap().with_solver(Solver::Dense);
                let dual = dense.with_solver(Solver::Dual);
                for k_len in [1usize, 3, 4, 17, 41, 71] {
                    for _ in 0..(if k_len > 17 { 20 } else { 200 }) {
                        let n = if w > 0.0 { 2 * k_len } else { k_len };
                        let (pm, alpha, target) = random_case(&mut rng, n);
                        let target = target * 3.0;
                        let (xd, xq) = (dense.project_split(&pm, k_len, alpha, target), dual.project_split(&pm, k_len, alpha, target));
                        let v = kkt_split(&pm, k_len, alpha, target, &dual, &xq);
                        assert!(v < 1e-10, "box {i} W = {w} M+1 = {k_len}: KKT violated by {v:e}");
                        let (fd, fq) = (objective_split(&pm, k_len, alpha, target, dense.tikhonov, &xd), objective_split(&pm, k_len, alpha, target, dense.tikhonov, &xq));
                        assert!(fq <= fd * (1.0 + 1e-10) + 1e-300, "box {i} M+1 = {k_len}: objective {fq} against dense {fd}");
                        let reach = alpha * dense.cap.max(w);
                        assert!((&xq - &xd).amax() <= 1e-7 * reach, "box {i} M+1 = {k_len}: differs by {:e}", (&xq - &xd).amax());
                    }
                }
            }
        }
    }

    /// A new box is dense up to SMALL_UNKNOWNS (the thesis square) and dual
    /// above; `with_small_solver` changes only the small side.
    #[test]
    fn the_default_box_is_dense_when_small_and_dual_when_large() {
        let b = GainBox::new(0.05, 100.0, 1e-4).unwrap();
        assert_eq!((b.solver_for(SMALL_UNKNOWNS), b.solver_for(SMALL_UNKNOWNS + 1)), (Solver::Dense, Solver::Dual));
        let e = b.with_small_solver(Solver::LowRank);
        assert_eq!((e.solver_for(4), e.solver_for(142)), (Solver::LowRank, Solver::Dual));
    }

    #[test]
    fn circulation_projection_satisfies_kkt_on_random_problems() {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        for w in [0.5, 20.0, 1000.0] {
            let bx = GainBox::new(0.05, 20.0, 1e-4).unwrap().with_circulation(w).unwrap();
            for k_len in 1..=5 {
                for _ in 0..600 {
                    let (pm, alpha, target) = random_case(&mut rng, 2 * k_len);
                    let x = bx.project_split(&pm, k_len, alpha, target * 3.0);
                    let v = kkt_split(&pm, k_len, alpha, target * 3.0, &bx, &x);
                    assert!(v < 1e-10, "W = {w}, M+1 = {k_len}: KKT violated by {v:e}: P|R = {pm}, α = {alpha}, x = {x}");
                }
            }
        }
    }

    #[test]
    fn circulation_projection_is_no_worse_than_brute_force() {
        // (k_len, n) = (1, 2), (2, 3), (1, 3): every point of a 41-point grid
        // per axis over the (k, w) box, plus random points; then M+1 = 4
        // (n = 8) against random points of the box.
        let mut rng = ChaCha8Rng::seed_from_u64(22);
        let bx = GainBox::new(0.2, 5.0, 1e-3).unwrap().with_circulation(3.0).unwrap();
        for (k_len, n) in [(1usize, 2usize), (2, 3), (1, 3)] {
            for _ in 0..30 {
                let (pm, alpha, target) = random_case(&mut rng, n);
                let x = bx.project_split(&pm, k_len, alpha, target);
                let best = objective_split(&pm, k_len, alpha, target, bx.tikhonov, &x);
                let (lo, hi, _) = bounds(&bx, k_len, n, alpha);
                let m = 41usize;
                let mut xg = DVector::zeros(n);
                for idx in 0..m.pow(n as u32) {
                    let mut r = idx;
                    for i in 0..n {
                        xg[i] = lo[i] + (hi[i] - lo[i]) * (r % m) as f64 / (m - 1) as f64;
                        r /= m;
                    }
                    let f = objective_split(&pm, k_len, alpha, target, bx.tikhonov, &xg);
                    assert!(best <= f + 1e-12 * f.max(1.0), "grid point {xg} beats {x}: {f} < {best}");
                }
                for _ in 0..500 {
                    let xr = DVector::from_fn(n, |i, _| rng.random_range(lo[i]..hi[i]));
                    assert!(best <= objective_split(&pm, k_len, alpha, target, bx.tikhonov, &xr) + 1e-12);
                }
            }
        }
        for _ in 0..200 {
            let (pm, alpha, target) = random_case(&mut rng, 8);
            let x = bx.project_split(&pm, 4, alpha, target);
            let best = objective_split(&pm, 4, alpha, target, bx.tikhonov, &x);
            let (lo, hi, _) = bounds(&bx, 4, 8, alpha);
            for _ in 0..2000 {
                let xr = DVector::from_fn(8, |i, _| rng.random_range(lo[i]..hi[i]));
                let f = objective_split(&pm, 4, alpha, target, bx.tikhonov, &xr);
                assert!(best <= f + 1e-12 * f.max(1.0));
            }
        }
    }

    #[test]
    fn zero_circulation_skips_the_vortex_block_bit_for_bit() {
        // W = 0 on a [P | R] matrix: k is the thesis projection of P exactly
        // and w = 0, capped or not.
        let mut rng = ChaCha8Rng::seed_from_u64(23);
        let bx = GainBox::new(0.05, 1000.0, 1e-4).unwrap();
        assert_eq!(bx.with_circulation(0.0).unwrap(), bx);
        for _ in 0..2000 {
            let (pm, alpha, target) = random_case(&mut rng, 8);
            let p = pm.columns(0, 4).into_owned();
            let x = bx.project_split(&pm, 4, alpha, target * 2.0);
            let k = bx.project(&p, alpha, target * 2.0);
            assert_eq!(x.rows(0, 4).iter().map(|v| v.to_bits()).collect::<Vec<_>>(), k.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
            assert!(x.rows(4, 4).iter().all(|&v| v == 0.0));
        }
    }

    #[test]
    fn circulation_reaches_targets_outside_the_thesis_cone() {
        // P's columns all point into the half-plane x > 0, so the thesis
        // class cannot fly u* = (-1, 0); a vortex column (0, 1) and (1, 0)
        // span it with w inside the box.
        let pm = Matrix2xX::from_column_slice(&[1.0, 0.0, 1.0, 0.5, 0.0, 1.0, -1.0, 0.0]);
        let (alpha, target) = (0.3, Vector2::new(-1.0, 0.2));
        let thesis = GainBox::new(0.05, 1000.0, 1e-8).unwrap();
        let circ = thesis.with_circulation(1000.0).unwrap();
        let x0 = thesis.project_split(&pm, 2, alpha, target);
        let x1 = circ.project_split(&pm, 2, alpha, target);
        assert!((&pm * &x0 - target).norm() > 0.9);
        assert!((&pm * &x1 - target).norm() < 1e-5, "{}", &pm * &x1);
    }

    #[test]
    fn reachable_target_is_met_exactly_up_to_the_tikhonov_bias() {
        // u* = P k_true with k_true inside the box: the velocity error is O(δ).
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        let bx = GainBox::new(0.05, 20.0, 1e-8).unwrap();
        for _ in 0..200 {
            let (pm, alpha, _) = random_case(&mut rng, 4);
            let k_true = DVector::from_fn(4, |_, _| alpha * rng.random_range(0.5..3.0));
            let target = &pm * &k_true;
            let k = bx.project(&pm, alpha, target);
            assert!((&pm * &k - target).norm() < 1e-6 * target.norm().max(1e-12) + 1e-14);
        }
    }

    #[test]
    fn projection_is_continuous_in_the_data() {
        // A strictly convex QP's minimiser moves by O(|data change|): walk the
        // target around a circle in 10,000 steps and bound every jump.
        let bx = GainBox::new(0.05, 20.0, 1e-4).unwrap();
        let pm = Matrix2xX::from_column_slice(&[0.3, 0.1, -0.2, 0.4, 0.1, -0.5, 0.6, 0.2]);
        let alpha = 0.3;
        let mut prev: Option<DVector<f64>> = None;
        let steps = 10_000;
        for s in 0..=steps {
            let t = std::f64::consts::TAU * s as f64 / steps as f64;
            let k = bx.project(&pm, alpha, Vector2::new(t.cos(), t.sin()));
            if let Some(p) = &prev {
                let jump = (&k - p).amax();
                // Lipschitz bound: |Δk| ≤ |Pᵀ Δu*| / λ_min(H) = |P| |Δu*| / λ.
                let bound = pm.norm() * (std::f64::consts::TAU / steps as f64) / (bx.tikhonov * pm.norm_squared());
                assert!(jump <= bound, "jump {jump} > {bound} at step {s}");
            }
            prev = Some(k);
        }
    }

    #[test]
    fn degenerate_inputs_give_the_box_point_nearest_alpha() {
        let bx = GainBox::new(0.05, 20.0, 1e-4).unwrap();
        let zero = Matrix2xX::zeros(4);
        assert_eq!(bx.project(&zero, 0.5, Vector2::new(1.0, 0.0)), DVector::from_element(4, 0.5));
        let pm = Matrix2xX::from_element(3, 0.1);
        assert_eq!(bx.project(&pm, 0.5, Vector2::new(f64::NAN, 0.0)), DVector::from_element(3, 0.5));
        let above = GainBox::new(2.0, 3.0, 1e-4).unwrap();
        let k = above.project(&pm, 0.5, Vector2::new(-5.0, 5.0));
        assert!(k.iter().all(|&v| (1.0..=1.5).contains(&v)));
        assert!(GainBox::new(0.0, 1.0, 1e-4).is_err() && GainBox::new(0.5, 0.4, 1e-4).is_err() && GainBox::new(0.1, 1.0, 0.0).is_err());
    }

    #[test]
    fn capped_projection_keeps_the_speed_bound_and_the_box() {
        let mut rng = ChaCha8Rng::seed_from_u64(14);
        let bx = GainBox::new(0.05, 20.0, 1e-4).unwrap();
        for _ in 0..2000 {
            let (pm, alpha, target) = random_case(&mut rng, 4);
            let k = bx.project_capped(&pm, alpha, target * 3.0, 1.0);
            assert!(k.iter().all(|&v| v >= bx.floor * alpha && v <= bx.cap * alpha));
            // The floor's own speed |P εα·1| is the only excess allowed.
            let floor_speed = (&pm * DVector::from_element(4, bx.floor * alpha)).norm();
            assert!((&pm * &k).norm() <= 1.0 + floor_speed + 1e-12);
        }
    }

    #[test]
    fn capped_circulation_projection_keeps_the_speed_bound_and_both_boxes() {
        let mut rng = ChaCha8Rng::seed_from_u64(24);
        let bx = GainBox::new(0.05, 20.0, 1e-4).unwrap().with_circulation(20.0).unwrap();
        let m = crate::field::controller::synthetic::DiskMap { radius: 5.0, obstacles: vec![Vector2::new(-0.8, 0.3), Vector2::new(0.5, -0.9)] };
        let cost = hapf_proto::job::CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 };
        let ctl = crate::field::controller::Controller::new(&m, [1.0, 1.0], &cost, 1.0).unwrap().with_circulation(true);
        for _ in 0..2000 {
            let p = Vector2::new(rng.random_range(-3.5..3.5), rng.random_range(-3.5..3.5));
            let fr = ctl.frame(p).unwrap();
            let target = Vector2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
            let x = bx.project_frame_capped(&fr, target, 1.0);
            let (lo, hi, _) = bounds(&bx, fr.k_len, fr.pm.ncols(), fr.alpha);
            assert!(x.iter().enumerate().all(|(i, &v)| v >= lo[i] && v <= hi[i]));
            // Raising k back to the floor adds at most εα Σ_i |P e_i|.
            let floor: f64 = fr.p_block().column_iter().map(|c| c.norm() * bx.floor * fr.alpha).sum();
            assert!((&fr.pm * &x).norm() <= 1.0 + floor + 1e-12);
        }
        let fr = ctl.frame(Vector2::new(2.0, -1.0)).unwrap();
        let c = bx.centre(fr.k_len, fr.pm.ncols(), fr.alpha);
        assert_eq!(c.rows(0, fr.k_len), DVector::from_element(fr.k_len, fr.alpha));
        assert!(c.rows(fr.k_len, fr.k_len).iter().all(|&v| v == 0.0));
        assert!(bx.with_circulation(-1.0).is_err() && bx.with_circulation(f64::INFINITY).is_err());
    }

    #[test]
    fn desired_velocity_is_the_clipped_hamiltonian_minimiser() {
        let u = desired_velocity(Vector2::new(2.0, 0.0), 0.5, 10.0);
        assert_eq!(u, Vector2::new(-2.0, 0.0));
        let u = desired_velocity(Vector2::new(0.0, 8.0), 1.0, 1.0);
        assert!((u - Vector2::new(0.0, -1.0)).norm() < 1e-15);
        // Brute force over the disk |u| ≤ ū of ∇V·u + ρ|u|².
        let (g, rho, umax) = (Vector2::new(3.0, -1.0), 1.0, 1.0);
        let best = desired_velocity(g, rho, umax);
        let h = |u: Vector2<f64>| g.dot(&u) + rho * u.norm_squared();
        for i in 0..400 {
            let t = i as f64 * std::f64::consts::TAU / 400.0;
            for r in [0.2, 0.7, 1.0] {
                assert!(h(best) <= h(Vector2::new(t.cos(), t.sin()) * r) + 1e-12);
            }
        }
    }
}
