//! Offline policy iteration (thesis Algorithm 2, with the corrections of
//! DESIGN.md section 6).
//!
//! - Start from k⁽⁰⁾(p) = α(p)·1, which has W ≡ 0 and is admissible (the
//!   thesis's k ≡ 1 is not, unless ū = sqrt(M+1)).
//! - Evaluate: with B_n = ∇φ(p_n) P(p_n), rows x_n = B_n k⁽ʲ⁾(p_n) and
//!   y_n = Q(p_n) + W(k⁽ʲ⁾(p_n)), solve min_w |Xw + y| (the sampled HJB
//!   equation wᵀ B k + Q + W = 0, thesis eqs. 3.44-3.46) by QR of X and an
//!   SVD of its R factor, never by the normal equations.
//! - The Gaussians nearly sum to a constant inside W, so V's constant is
//!   barely determined and w has a near-null direction: a ridge
//!   r = ridge·‖X‖_F² (Tikhonov filter s/(s² + r) on the singular values)
//!   keeps ‖w‖ bounded; with ridge = 0 an SVD cut-off at
//!   max(N, L)·ε·s_max is used instead.
//! - Improve: k⁽ʲ⁺¹⁾(p_n) by the closed form of thesis eq. 3.30.
//! - Stop when max_n,i |k⁽ʲ⁺¹⁾ - k⁽ʲ⁾|/k⁽ʲ⁾ < tolerance, or after
//!   max_iterations evaluations.
//!
//! B_n does not change across iterations, only k does, so ∇φ(p_n) (as the
//! two N x L matrices ∂φ/∂x, ∂φ/∂y), P(p_n), α(p_n) and Q(p_n) are computed
//! once; an iteration is one N x L QR, one L x L SVD and a few products.

use crate::thesis::basis::RbfBasis;
use crate::field::controller::{control_cost, Controller, Frame, Greedy, Policy};
use crate::thesis::samples;
use crate::map::harmonic_map::HarmonicMap;
use hapf_proto::job::{HapfParams, TrainingIter, ValueField};
use hapf_proto::workspace::Workspace;
use nalgebra::{DMatrix, DVector, Vector2};
use rayon::prelude::*;

/// A trained value function V = wᵀφ and its greedy policy.
#[derive(Debug, Clone)]
pub struct Trained {
    pub basis: RbfBasis,
    pub weights: DVector<f64>,
    /// One record per policy evaluation (iteration 0 evaluates α·1); the
    /// report reads convergence from the last policy change (training/).
    pub iterations: Vec<TrainingIter>,
}

impl Trained {
    /// The final policy k(p) = improve(∇V(p)), evaluable at any p.
    pub fn policy(&self) -> Greedy<'_> {
        Greedy { basis: &self.basis, weights: &self.weights }
    }

    /// V(p) = wᵀφ(p).
    pub fn value(&self, p: Vector2<f64>) -> f64 {
        self.basis.value(&self.weights, p)
    }
}

/// The per-sample quantities that stay fixed across iterations.
struct Fixed {
    frames: Vec<Frame>,
    /// Q(p_n).
    q: DVector<f64>,
    /// ∂φ/∂x and ∂φ/∂y at the samples, N x L each.
    gx: DMatrix<f64>,
    gy: DMatrix<f64>,
    /// φ at the samples minus φ(p0), N x L: V(p_n) - V(p0) = (Φ - φ(p0)ᵀ) w.
    phi_rel: DMatrix<f64>,
}

fn precompute(ctl: &Controller, basis: &RbfBasis, samples: &[Vector2<f64>]) -> Result<Fixed, String> {
    let frames: Vec<Frame> = samples
        .par_iter()
        .map(|p| ctl.frame(*p).ok_or_else(|| format!("the plane map is not valid at sample ({:.6}, {:.6})", p.x, p.y)))
        .collect::<Result<_, _>>()?;
    let (n, l) = (samples.len(), basis.len());
    let mut gx = DMatrix::zeros(n, l);
    let mut gy = DMatrix::zeros(n, l);
    let mut phi_rel = DMatrix::zeros(n, l);
    let phi0 = basis.phi(ctl.goal());
    let (mut rx, mut ry) = (vec![0.0; l], vec![0.0; l]);
    for (i, p) in samples.iter().enumerate() {
        basis.grad_into(*p, &mut rx, &mut ry);
        let phi = basis.phi(*p);
        for j in 0..l {
            gx[(i, j)] = rx[j];
            gy[(i, j)] = ry[j];
            phi_rel[(i, j)] = phi[j] - phi0[j];
        }
    }
    let q = DVector::from_iterator(n, samples.iter().map(|p| ctl.state_cost(*p)));
    Ok(Fixed { frames, q, gx, gy, phi_rel })
}

/// The solution of one regularised least-squares problem min |Xw + y|.
pub(crate) struct Solve {
    pub(crate) w: DVector<f64>,
    pub(crate) condition: f64,
    /// |Xw + y|, from the factors: |R w + (Qᵀy)₁..L|² + |(Qᵀy)_L+1..N|².
    pub(crate) residual: f64,
}

/// X = Q R (X is N x L, N ≥ L): returns the L x L upper triangle R and Qᵀy.
///
/// By faer's blocked Householder QR, sequential (`Par::Seq`, as the map's
/// LU: jobs run inside rayon tasks and workers with a thread budget).
/// nalgebra's unblocked QR was about half of a thesis training job's time
/// (ARCHITECTURE.md, Decisions). Householder signs may differ from
/// nalgebra's (rows of R and entries of Qᵀy flip together), which leaves
/// every least-squares solution unchanged.
fn householder_qr(mut x: DMatrix<f64>, y: &DVector<f64>) -> (DMatrix<f64>, DVector<f64>) {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::householder::{apply_block_householder_sequence_transpose_on_the_left_in_place_scratch as apply_scratch, apply_block_householder_sequence_transpose_on_the_left_in_place_with_conj as apply_qt};
    use faer::linalg::qr::no_pivoting::factor::{qr_in_place, qr_in_place_scratch, recommended_block_size};
    use faer::{Conj, Mat, MatMut, MatRef, Par};
    let (n, l) = x.shape();
    let block = recommended_block_size::<f64>(n, l);
    let mut coeff = Mat::<f64>::zeros(block, l.min(n));
    let mut mem = MemBuffer::new(qr_in_place_scratch::<f64>(n, l, block, Par::Seq, Default::default()).or(apply_scratch::<f64>(n, block, 1)));
    qr_in_place(MatMut::from_column_major_slice_mut(x.as_mut_slice(), n, l), coeff.as_mut(), Par::Seq, MemStack::new(&mut mem), Default::default());
    let mut qty = y.clone();
    apply_qt(
        MatRef::from_column_major_slice(x.as_slice(), n, l),
        coeff.as_ref(),
        Conj::No,
        MatMut::from_column_major_slice_mut(qty.as_mut_slice(), n, 1),
        Par::Seq,
        MemStack::new(&mut mem),
    );
    let r = DMatrix::from_fn(l, l, |i, j| if i <= j { x[(i, j)] } else { 0.0 });
    (r, qty)
}

/// (U, the singular values, V) of R = U S Vᵀ.
type Svd = (DMatrix<f64>, DVector<f64>, DMatrix<f64>);

/// R = U S Vᵀ (R square): returns (U, the singular values, V), by faer's
/// SVD, sequential, for the same reasons as [`householder_qr`] (nalgebra's
/// was a quarter of a training job after the QR moved to faer).
fn svd(r: &DMatrix<f64>) -> Result<Svd, String> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::svd::{svd as faer_svd, svd_scratch, ComputeSvdVectors};
    use faer::diag::Diag;
    use faer::{Mat, MatRef, Par};
    let l = r.nrows();
    let (mut u, mut v, mut sv) = (Mat::<f64>::zeros(l, l), Mat::<f64>::zeros(l, l), Diag::<f64>::zeros(l));
    let mut mem = MemBuffer::new(svd_scratch::<f64>(l, l, ComputeSvdVectors::Full, ComputeSvdVectors::Full, Par::Seq, Default::default()));
    faer_svd(MatRef::from_column_major_slice(r.as_slice(), l, l), sv.as_mut(), Some(u.as_mut()), Some(v.as_mut()), Par::Seq, MemStack::new(&mut mem), Default::default())
        .map_err(|e| format!("SVD of the least-squares R factor failed ({e:?})"))?;
    let to_na = |m: &Mat<f64>| DMatrix::from_fn(l, l, |i, j| m[(i, j)]);
    Ok((to_na(&u), DVector::from_fn(l, |i, _| sv[i]), to_na(&v)))
}

/// w = -V diag(s/(s² + r)) Uᵀ Qᵀ y, from X = Q R and R = U S Vᵀ.
pub(crate) fn least_squares(x: DMatrix<f64>, y: &DVector<f64>, ridge: f64) -> Result<Solve, String> {
    let (n, l) = x.shape();
    if n < l {
        return Err(format!("{n} samples are fewer than the {l} basis functions"));
    }
    let r2 = ridge * x.norm_squared();
    let (r, qty) = householder_qr(x, y);
    let (u, s, v) = svd(&r)?;
    let s_max = s.max();
    let s_min = s.min();
    if !(s_max.is_finite() && s_max > 0.0) {
        return Err(format!("the regression matrix is zero or not finite (largest singular value {s_max})"));
    }
    let cutoff = (n.max(l) as f64) * f64::EPSILON * s_max;
    let filter = |si: f64| if r2 > 0.0 { si / (si * si + r2) } else if si > cutoff { 1.0 / si } else { 0.0 };
    let uty = u.tr_mul(&qty.rows(0, l));
    let scaled = DVector::from_fn(l, |i, _| filter(s[i]) * uty[i]);
    let w = -(&v * &scaled);
    if w.iter().any(|v| !v.is_finite()) {
        return Err("least-squares weights are not finite".into());
    }
    let head = &r * &w + qty.rows(0, l);
    let residual = (head.norm_squared() + qty.rows(l, n - l).norm_squared()).sqrt();
    Ok(Solve { w, condition: s_max / s_min, residual })
}

/// max_n,i |k_new - k_old| / k_old.
pub(crate) fn policy_change(old: &[DVector<f64>], new: &[DVector<f64>]) -> f64 {
    old.iter().zip(new).flat_map(|(a, b)| a.iter().zip(b.iter()).map(|(x, y)| (y - x).abs() / x.abs())).fold(0.0, f64::max)
}

/// Runs policy iteration on the samples and returns the trained value
/// function; a numerical failure (non-finite values, a zero regression
/// matrix, an invalid map at a sample) is an `Err` with the reason.
pub fn train(ctl: &Controller, basis: RbfBasis, samples: &[Vector2<f64>], params: &HapfParams) -> Result<Trained, String> {
    if params.max_iterations == 0 {
        return Err("max_iterations must be at least 1".into());
    }
    let fixed = precompute(ctl, &basis, samples)?;
    let (n, l) = (samples.len(), basis.len());
    let mut k: Vec<DVector<f64>> = fixed.frames.iter().map(|f| DVector::from_element(ctl.gains_len(), f.alpha)).collect();
    let mut records = Vec::new();
    let mut weights = DVector::zeros(l);
    for iteration in 0..params.max_iterations {
        // Policy evaluation: X = diag(u_x) ∂φ/∂x + diag(u_y) ∂φ/∂y, u_n = P_n k_n.
        let u: Vec<Vector2<f64>> = fixed.frames.iter().zip(&k).map(|(f, kn)| &f.pm * kn).collect();
        let y = DVector::from_fn(n, |i, _| fixed.q[i] + control_cost(&k[i], fixed.frames[i].alpha, ctl.gamma()));
        let mut x = fixed.gx.clone();
        for j in 0..l {
            for i in 0..n {
                x[(i, j)] = u[i].x * fixed.gx[(i, j)] + u[i].y * fixed.gy[(i, j)];
            }
        }
        if x.iter().any(|v| !v.is_finite()) || y.iter().any(|v| !v.is_finite()) {
            return Err(format!("iteration {iteration}: the regression has non-finite entries"));
        }
        let y_norm = y.norm();
        let solve = least_squares(x, &y, params.ridge).map_err(|e| format!("iteration {iteration}: {e}"))?;
        let residual = solve.residual / y_norm;
        let v_rel = &fixed.phi_rel * &solve.w;
        // Policy improvement at the samples: ∇V_n = (∂φ/∂x w, ∂φ/∂y w)_n.
        let (dvx, dvy) = (&fixed.gx * &solve.w, &fixed.gy * &solve.w);
        let k_new: Vec<DVector<f64>> =
            fixed.frames.iter().enumerate().map(|(i, f)| ctl.improve(f, Vector2::new(dvx[i], dvy[i]))).collect();
        if k_new.iter().any(|kn| kn.iter().any(|v| !(v.is_finite() && *v > 0.0))) {
            return Err(format!("iteration {iteration}: the improved policy is not finite and positive"));
        }
        let change = policy_change(&k, &k_new);
        records.push(TrainingIter {
            iteration,
            residual,
            condition: solve.condition,
            mean_v: v_rel.mean(),
            min_v: v_rel.min(),
            policy_change: change,
            weight_norm: solve.w.norm(),
        });
        weights = solve.w;
        k = k_new;
        if change < params.tolerance {
            break;
        }
    }
    Ok(Trained { basis, weights, iterations: records })
}

/// Grid points per axis of the value field.
const VALUE_GRID: usize = 40;

/// Samples, basis and policy iteration (DESIGN.md sections 5-6).
pub fn train_offline(ws: &Workspace, seed: u64, hapf: &HapfParams, map: &HarmonicMap, ctl: &Controller) -> Result<Trained, String> {
    let inverse = |q: Vector2<f64>| map.inverse(q);
    let valid = |p: Vector2<f64>| ctl.frame(p).is_some();
    let pts = samples::draw(ws, hapf, seed, &inverse, &valid)?;
    let basis = RbfBasis::new(ws.bbox(), hapf.grid, hapf.overlap, hapf.width_factor)?;
    train(ctl, basis, &pts, hapf)
}

/// V(p) - V(p0) and u = P k on a VALUE_GRID² grid over the bounding box
/// (nodes on the box edges), NaN outside the free space or the map.
pub fn value_field(ws: &Workspace, ctl: &Controller, t: &Trained) -> ValueField {
    let bbox = ws.bbox();
    let (nx, ny) = (VALUE_GRID, VALUE_GRID);
    let v0 = t.value(ctl.goal());
    let policy = t.policy();
    let cells: Vec<(f64, [f64; 2])> = (0..nx * ny)
        .into_par_iter()
        .map(|i| {
            let (ix, iy) = (i % nx, i / nx);
            let p = Vector2::new(
                bbox[0] + (bbox[2] - bbox[0]) * ix as f64 / (nx - 1) as f64,
                bbox[1] + (bbox[3] - bbox[1]) * iy as f64 / (ny - 1) as f64,
            );
            let frame = if ws.is_free([p.x, p.y]) { ctl.frame(p) } else { None };
            match frame {
                Some(fr) => {
                    let u = &fr.pm * policy.gains(ctl, &fr);
                    (t.value(p) - v0, [u.x, u.y])
                }
                None => (f64::NAN, [f64::NAN, f64::NAN]),
            }
        })
        .collect();
    let (value, velocity) = cells.into_iter().unzip();
    ValueField { bbox, nx, ny, value, velocity }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::controller::synthetic::DiskMap;
    use crate::field::controller::Policy;
    use hapf_proto::job::CostParams;

    fn params(n: usize) -> HapfParams {
        HapfParams { grid: 9, samples: n, ..HapfParams::DEFAULT }
    }

    fn disk_samples(n: usize) -> Vec<Vector2<f64>> {
        // A deterministic sunflower in the disk of radius 4.5.
        (0..n).map(|i| crate::thesis::samples::sunflower_point(i, n, 0.0) * 4.5).collect()
    }

    #[test]
    fn least_squares_matches_a_known_solution_and_reports_condition() {
        let x = DMatrix::from_fn(50, 3, |i, j| ((i * (j + 2)) as f64 * 0.37).sin() + if i == j { 2.0 } else { 0.0 });
        let w_true = DVector::from_vec(vec![1.5, -2.0, 0.25]);
        let y = -(&x * &w_true);
        let s = least_squares(x.clone(), &y, 0.0).unwrap();
        assert!((&s.w - &w_true).amax() < 1e-12);
        assert!(s.residual < 1e-12);
        // The residual from the factors equals |Xw + y| directly.
        let y2 = &y + DVector::from_fn(50, |i, _| (i as f64).cos());
        let s2 = least_squares(x.clone(), &y2, 1e-6).unwrap();
        assert!((s2.residual - (&x * &s2.w + &y2).norm()).abs() < 1e-10 * y2.norm());
        let sv = x.singular_values();
        assert!((s.condition - sv.max() / sv.min()).abs() < 1e-9 * s.condition);
        // A ridge shrinks the solution slightly, towards zero.
        let r = least_squares(x, &y, 1e-3).unwrap();
        assert!(r.w.norm() < w_true.norm() && (&r.w - &w_true).amax() < 1e-2);
    }

    #[test]
    fn least_squares_handles_a_null_direction() {
        // Two equal columns: the minimum-norm solution splits the weight.
        let x = DMatrix::from_fn(20, 2, |i, _| (i as f64 + 1.0).ln());
        let y = -x.column(0).into_owned() * 2.0;
        for ridge in [0.0, 1e-10] {
            let s = least_squares(x.clone(), &y, ridge).unwrap();
            assert!((s.w[0] - 1.0).abs() < 1e-6 && (s.w[1] - 1.0).abs() < 1e-6, "{}", s.w);
        }
    }

    #[test]
    fn training_on_a_synthetic_map_lowers_the_bellman_residual_and_keeps_k_positive() {
        let m = DiskMap { radius: 5.0, obstacles: vec![Vector2::new(-0.6, 0.2)] };
        let cost = CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 };
        let ctl = Controller::new(&m, [1.0, 1.0], &cost, 1.0).unwrap();
        let basis = RbfBasis::new([-5.0, -5.0, 5.0, 5.0], 9, 0.5, 4.0).unwrap();
        let samples = disk_samples(400);
        let t = train(&ctl, basis, &samples, &params(400)).unwrap();
        let it = &t.iterations;
        assert!(!it.is_empty());
        assert!(it.iter().all(|r| r.residual.is_finite() && r.condition >= 1.0));
        assert!(it.last().unwrap().residual < it[0].residual, "{it:?}");
        // Iteration 0 evaluates α·1: the change is measured from it.
        assert!(it[0].policy_change > 0.0);
        let pol = t.policy();
        for p in &samples {
            let fr = ctl.frame(*p).unwrap();
            assert!(pol.gains(&ctl, &fr).iter().all(|k| *k > 0.0));
        }
        // V - V(p0) is mostly positive: the goal is near the minimum.
        assert!(it.last().unwrap().mean_v > 0.0);
    }

    #[test]
    fn training_is_deterministic() {
        let m = DiskMap { radius: 5.0, obstacles: vec![] };
        let cost = CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 };
        let ctl = Controller::new(&m, [0.5, -1.0], &cost, 1.0).unwrap();
        let run = || {
            let basis = RbfBasis::new([-5.0, -5.0, 5.0, 5.0], 7, 0.5, 4.0).unwrap();
            train(&ctl, basis, &disk_samples(200), &params(200)).unwrap()
        };
        let (a, b) = (run(), run());
        assert_eq!(a.weights, b.weights);
        assert_eq!(a.iterations, b.iterations);
    }

    #[test]
    fn too_few_samples_is_an_error_not_a_panic() {
        let m = DiskMap { radius: 5.0, obstacles: vec![] };
        let cost = CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 };
        let ctl = Controller::new(&m, [0.5, -1.0], &cost, 1.0).unwrap();
        let basis = RbfBasis::new([-5.0, -5.0, 5.0, 5.0], 9, 0.5, 4.0).unwrap();
        assert!(train(&ctl, basis.clone(), &disk_samples(30), &params(30)).is_err());
        let outside = vec![Vector2::new(9.0, 0.0); 100];
        assert!(train(&ctl, basis, &outside, &params(100)).unwrap_err().contains("not valid"));
    }
}
