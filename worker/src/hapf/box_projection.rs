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
//! with M+1 = 4 it takes a few steps, about a microsecond each.

use nalgebra::{DMatrix, DVector, Matrix2xX, Vector2};

/// The box ε·α ≤ k_i ≤ K·α and the Tikhonov weight δ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainBox {
    /// ε > 0.
    pub floor: f64,
    /// K > ε.
    pub cap: f64,
    /// δ > 0.
    pub tikhonov: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Bound {
    Free,
    Lower,
    Upper,
}

impl GainBox {
    /// Checks 0 < ε < K and δ > 0 (all finite).
    pub fn new(floor: f64, cap: f64, tikhonov: f64) -> Result<GainBox, String> {
        if !(floor > 0.0 && cap > floor && cap.is_finite()) {
            return Err(format!("the gain box needs 0 < k_floor < k_cap < inf, got k_floor = {floor}, k_cap = {cap}"));
        }
        if !(tikhonov > 0.0 && tikhonov.is_finite()) {
            return Err(format!("the box projection's Tikhonov weight must be positive and finite, got {tikhonov}"));
        }
        Ok(GainBox { floor, cap, tikhonov })
    }

    /// k = argmin over ε·α ≤ k_i ≤ K·α of |P k - u*|² + δ‖P‖_F²|k - α·1|²
    /// (module doc). With P = 0 every k fits equally, and the minimiser of
    /// the limit is the box point nearest α·1. Non-finite input gives that
    /// point too, so the result is always inside the box.
    pub fn project(&self, pm: &Matrix2xX<f64>, alpha: f64, target: Vector2<f64>) -> DVector<f64> {
        let n = pm.ncols();
        let (lo, hi) = (self.floor * alpha, self.cap * alpha);
        let centre = alpha.clamp(lo, hi);
        let mut k = DVector::from_element(n, centre);
        let lambda = self.tikhonov * pm.norm_squared();
        if !(lambda > 0.0 && lambda.is_finite() && target.iter().all(|v| v.is_finite()) && alpha > 0.0 && alpha.is_finite()) {
            return k;
        }
        // f/2 = ½ kᵀ H k - bᵀ k + const, H = PᵀP + λI, b = Pᵀu* + λα·1.
        let h = pm.tr_mul(pm) + DMatrix::identity(n, n) * lambda;
        let b = pm.tr_mul(&target).add_scalar(lambda * alpha);
        let mut bound = vec![Bound::Free; n];
        if centre == lo {
            bound.fill(Bound::Lower);
        } else if centre == hi {
            bound.fill(Bound::Upper);
        }
        // The multiplier tolerance: rounding of H k - b.
        let tol = 1e-13 * (h.amax() * hi + b.amax());
        for _ in 0..(10 * n + 10) {
            let free: Vec<usize> = (0..n).filter(|&i| bound[i] == Bound::Free).collect();
            // The minimiser over the free variables with the others fixed.
            let mut step_ok = true;
            if !free.is_empty() {
                let hf = DMatrix::from_fn(free.len(), free.len(), |a, c| h[(free[a], free[c])]);
                let rhs = DVector::from_fn(free.len(), |a, _| {
                    let i = free[a];
                    b[i] - (0..n).filter(|j| bound[*j] != Bound::Free).map(|j| h[(i, j)] * k[j]).sum::<f64>()
                });
                let Some(chol) = hf.cholesky() else { return k };
                let target_f = chol.solve(&rhs);
                // The largest t ≤ 1 keeping k + t (k* - k) in the box.
                let (mut t, mut blocking) = (1.0, None);
                for (a, &i) in free.iter().enumerate() {
                    let d = target_f[a] - k[i];
                    let limit = if d < 0.0 { (lo - k[i]) / d } else if d > 0.0 { (hi - k[i]) / d } else { f64::INFINITY };
                    if limit < t {
                        t = limit.max(0.0);
                        blocking = Some((i, if d < 0.0 { Bound::Lower } else { Bound::Upper }));
                    }
                }
                for (a, &i) in free.iter().enumerate() {
                    k[i] = (k[i] + t * (target_f[a] - k[i])).clamp(lo, hi);
                }
                if let Some((i, side)) = blocking {
                    k[i] = if side == Bound::Lower { lo } else { hi };
                    bound[i] = side;
                    step_ok = false;
                }
            }
            if !step_ok {
                continue;
            }
            // KKT: the gradient H k - b is ≥ 0 at a lower bound, ≤ 0 at an upper one.
            let grad = &h * &k - &b;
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

    /// [`GainBox::project`], then k scaled down so that |P k| ≤ ū (DESIGN.md
    /// section 13) and raised back to the floor where scaling crossed it.
    /// The target is usually clipped to ū already, but the nearest box
    /// point to a target can be faster than the target itself (when the
    /// floor is active), so the speed bound is enforced on P k.
    pub fn project_capped(&self, pm: &Matrix2xX<f64>, alpha: f64, target: Vector2<f64>, u_max: f64) -> DVector<f64> {
        let mut k = self.project(pm, alpha, target);
        let speed = (pm * &k).norm();
        if speed > u_max {
            let lo = self.floor * alpha;
            k.apply(|v| *v = (*v * (u_max / speed)).max(lo));
        }
        k
    }
}

/// The desired velocity of a critic V: u* = -∇V/(2ρ), the minimiser of the
/// Hamiltonian ∇V·u + ρ|u|² of the common functional (DESIGN.md sections
/// 8, 13), clipped to |u*| ≤ ū (the minimiser over the disk |u| ≤ ū is the
/// radial clip, since the Hamiltonian is isotropic in u about -∇V/(2ρ)).
pub fn desired_velocity(grad_v: Vector2<f64>, rho: f64, u_max: f64) -> Vector2<f64> {
    let u = -grad_v / (2.0 * rho);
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

    fn objective(pm: &Matrix2xX<f64>, alpha: f64, target: Vector2<f64>, delta: f64, k: &DVector<f64>) -> f64 {
        (pm * k - target).norm_squared() + delta * pm.norm_squared() * (k.add_scalar(-alpha)).norm_squared()
    }

    /// Largest violation of the KKT conditions of the box QP, relative to
    /// the gradient's scale: interior components have zero gradient, lower
    /// ones a non-negative, upper ones a non-positive gradient.
    fn kkt_violation(pm: &Matrix2xX<f64>, alpha: f64, target: Vector2<f64>, bx: &GainBox, k: &DVector<f64>) -> f64 {
        let lambda = bx.tikhonov * pm.norm_squared();
        let grad = pm.tr_mul(&(pm * k - target)) + k.add_scalar(-alpha) * lambda;
        let scale = pm.norm() * (pm.norm() * bx.cap * alpha + target.norm()) + 1e-300;
        let (lo, hi) = (bx.floor * alpha, bx.cap * alpha);
        let mut worst: f64 = 0.0;
        for i in 0..k.len() {
            let v = if k[i] <= lo * (1.0 + 1e-14) {
                (-grad[i]).max(0.0)
            } else if k[i] >= hi * (1.0 - 1e-14) {
                grad[i].max(0.0)
            } else {
                grad[i].abs()
            };
            worst = worst.max(v / scale);
        }
        worst
    }

    fn random_case(rng: &mut ChaCha8Rng, n: usize) -> (Matrix2xX<f64>, f64, Vector2<f64>) {
        let scale = 10f64.powf(rng.random_range(-3.0..1.0));
        let pm = Matrix2xX::from_fn(n, |_, _| rng.random_range(-1.0..1.0) * scale);
        let alpha = rng.random_range(0.05..0.5);
        let target = Vector2::new(rng.random_range(-1.5..1.5), rng.random_range(-1.5..1.5));
        (pm, alpha, target)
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
