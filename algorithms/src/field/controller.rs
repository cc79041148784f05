//! The parametrised harmonic controller (DESIGN.md section 4, thesis
//! sections 3.1-3.2).
//!
//! u = P(p) k with P(p) = -J_f⁻¹(p) g(p) A (thesis eq. 3.1), where f = v∘q
//! maps the workspace onto the plane punctured at the obstacle images V_i,
//! g(p) = τ(p)·[c_0, c_1, ..., c_M] (eq. 3.3) and A (eq. 3.2) makes the
//! attractive weight the sum of all k_i, so that safety reduces to k_i > 0.
//!
//! With circulation (DESIGN.md section 15, thesis ch. 6's "more general
//! controller structures") the controller adds one vortex column per point
//! V_j, j = 0..M: r_j = R₉₀(f - V_j)/|f - V_j|², R₉₀(x, y) = (-y, x), mapped
//! like the thesis's columns, R(p) = -J_f⁻¹(p) τ(p) [r_0, ..., r_M]
//! ([`vortex_matrix`]). The velocity is u = P k + R w, and a frame then
//! carries the 2 x 2(M+1) matrix [P | R], so that u = pm · [k; w] wherever
//! a velocity is formed. In the plane r_j is ∇ arg(v - V_j): it turns the
//! flow around V_j without any radial part about it, which is why the
//! repulsion k_i ≥ ε·α still dominates near V_i (docs/circulation_safety.md).
//!
//! The plane map is abstracted behind [`PlaneMap`]: the controller, the
//! training and the rollouts see only f(p), J_f⁻¹(p) and the obstacle
//! images, so they can be tested with a map that is known in closed form,
//! and they run unchanged on the panel-method [`HarmonicMap`].

use crate::map::harmonic_map::HarmonicMap;
use crate::thesis::basis::RbfBasis;
pub use crate::field::tau::Tau;
pub use hapf_proto::job::Tau as TauRule;
use hapf_proto::geometry::Point;
use hapf_proto::job::CostParams;
use nalgebra::{DVector, Matrix2, Matrix2xX, Vector2};

/// What the controller needs of the workspace-to-plane map f = v∘q.
///
/// It is pull-style (the controller asks at a point) because the rollouts
/// ask at trial points chosen by the integrator, which may leave the
/// workspace; `None` there makes the integrator shrink its step.
pub trait PlaneMap: Sync {
    /// f(p) and J_f⁻¹(p), or None where the map is not valid at p (outside
    /// the workspace, |q| ≥ 1, or a singular J_q).
    fn f_and_jf_inv(&self, p: Vector2<f64>) -> Option<(Vector2<f64>, Matrix2<f64>)>;
    /// The images V_1..V_M of the obstacles in the plane, in obstacle order.
    fn obstacle_images(&self) -> Vec<Vector2<f64>>;
}

impl PlaneMap for HarmonicMap {
    fn f_and_jf_inv(&self, p: Vector2<f64>) -> Option<(Vector2<f64>, Matrix2<f64>)> {
        crate::map::disk_plane::f_and_jf_inv(self, p)
    }
    /// V_k = v(Q_k) (DESIGN.md section 3).
    fn obstacle_images(&self) -> Vec<Vector2<f64>> {
        self.punctures().iter().map(|q| crate::map::disk_plane::v(*q)).collect()
    }
}

/// The controller of one workspace, goal and cost: the plane images and
/// the weights of the running cost r = Q + W.
pub struct Controller<'m> {
    map: &'m dyn PlaneMap,
    goal: Vector2<f64>,
    /// V_0 = f(p0), then V_1..V_M.
    images: Vec<Vector2<f64>>,
    beta: f64,
    u_max: f64,
    gamma: f64,
    /// Whether frames carry the vortex columns R beside P (section 15).
    circulation: bool,
    /// τ over the images (DESIGN.md section 16; the thesis's by default).
    tau: Tau,
}

/// The controller's quantities at one point p.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub p: Vector2<f64>,
    /// f(p), the point in the plane.
    pub f: Vector2<f64>,
    /// P(p), 2 x (M+1) in the thesis class; [P(p) | R(p)], 2 x 2(M+1),
    /// with circulation. The velocity is always pm · gains.
    pub pm: Matrix2xX<f64>,
    /// α(p) = ū / (sqrt(M+1) sqrt(‖P‖_F² + 1)), thesis eq. 3.11, of P alone
    /// (so the circulation class keeps the thesis's α and its box).
    pub alpha: f64,
    /// M + 1: the first `k_len` columns of pm are P (gains k), the rest R
    /// (weights w).
    pub k_len: usize,
    /// J_f⁻¹(p), as the map gives it (P and R are built from it); the
    /// supervision's guard inverts it to measure plane velocities J_f u.
    pub jf_inv: Matrix2<f64>,
}

impl Frame {
    /// P(p), the thesis columns of pm.
    pub fn p_block(&self) -> nalgebra::MatrixView2xX<'_, f64> {
        self.pm.columns(0, self.k_len)
    }

    /// Whether pm carries the vortex columns R.
    pub fn has_circulation(&self) -> bool {
        self.pm.ncols() > self.k_len
    }
}

impl<'m> Controller<'m> {
    /// Builds the controller; fails when the map is not valid at the goal
    /// or an image is not finite.
    pub fn new(map: &'m dyn PlaneMap, goal: Point, cost: &CostParams, gamma: f64) -> Result<Controller<'m>, String> {
        let g = Vector2::new(goal[0], goal[1]);
        let (v0, _) = map.f_and_jf_inv(g).ok_or_else(|| format!("the plane map is not valid at the goal ({}, {})", goal[0], goal[1]))?;
        let mut images = vec![v0];
        images.extend(map.obstacle_images());
        if images.iter().any(|v| !(v.x.is_finite() && v.y.is_finite())) {
            return Err(format!("an image of the goal or an obstacle in the plane is not finite: {images:?}"));
        }
        if !(gamma > 0.0 && cost.beta > 0.0 && cost.u_max > 0.0) {
            return Err(format!("γ = {gamma}, β = {}, ū = {} must all be positive", cost.beta, cost.u_max));
        }
        let tau = Tau::thesis(images.len());
        Ok(Controller { map, goal: g, images, beta: cost.beta, u_max: cost.u_max, gamma, circulation: false, tau })
    }

    /// The same controller with (`true`) or without the vortex columns R in
    /// its frames (DESIGN.md section 15). Without them it is the thesis
    /// class exactly.
    pub fn with_circulation(mut self, on: bool) -> Controller<'m> {
        self.circulation = on;
        self
    }

    pub fn circulation(&self) -> bool {
        self.circulation
    }

    /// The same controller with τ of `rule` over its images (DESIGN.md
    /// section 16). [`Controller::new`] gives the thesis's τ.
    pub fn with_tau(mut self, rule: TauRule) -> Controller<'m> {
        self.tau = Tau::new(rule, &self.images);
        self
    }

    /// τ of this controller.
    pub fn tau(&self) -> &Tau {
        &self.tau
    }

    /// M + 1, the length of k.
    pub fn gains_len(&self) -> usize {
        self.images.len()
    }

    pub fn goal(&self) -> Vector2<f64> {
        self.goal
    }

    /// V_0..V_M.
    pub fn images(&self) -> &[Vector2<f64>] {
        &self.images
    }

    pub fn gamma(&self) -> f64 {
        self.gamma
    }

    /// P(p) (and R(p) with circulation) and α(p), or None where the map
    /// is not valid.
    pub fn frame(&self, p: Vector2<f64>) -> Option<Frame> {
        let (f, jf_inv) = self.map.f_and_jf_inv(p)?;
        let pm = field_matrix(f, &self.images, &self.tau, &jf_inv);
        if pm.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let alpha = alpha(self.u_max, &pm);
        let k_len = pm.ncols();
        if !self.circulation {
            return Some(Frame { p, f, pm, alpha, k_len, jf_inv });
        }
        let rm = vortex_matrix(f, &self.images, &self.tau, &jf_inv);
        if rm.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let both = Matrix2xX::from_fn(2 * k_len, |r, j| if j < k_len { pm[(r, j)] } else { rm[(r, j - k_len)] });
        Some(Frame { p, f, pm: both, alpha, k_len, jf_inv })
    }

    /// Q(p) = β|p - p0|², thesis eq. 3.6.
    pub fn state_cost(&self, p: Vector2<f64>) -> f64 {
        self.beta * (p - self.goal).norm_squared()
    }

    /// W(k) at the frame's α, thesis eq. 3.8, of the gains k alone (the
    /// vortex weights w of a circulation frame carry no barrier).
    pub fn control_cost(&self, frame: &Frame, k: &DVector<f64>) -> f64 {
        if k.len() > frame.k_len {
            return control_cost(&k.rows(0, frame.k_len).into_owned(), frame.alpha, self.gamma);
        }
        control_cost(k, frame.alpha, self.gamma)
    }

    /// The running cost Q + W(k) of the thesis's value function (eq. 3.5).
    pub fn running_cost(&self, frame: &Frame, k: &DVector<f64>) -> f64 {
        self.state_cost(frame.p) + self.control_cost(frame, k)
    }

    /// The policy improvement k(p) for a value gradient ∇V(p) (thesis eq.
    /// 3.30): Γ = -(1/γ) ∇Vᵀ P, k_i = closed form of [`improved_gain`].
    pub fn improve(&self, frame: &Frame, grad_v: Vector2<f64>) -> DVector<f64> {
        let gamma_row = frame.pm.tr_mul(&grad_v) * (-1.0 / self.gamma);
        gamma_row.map(|g| improved_gain(frame.alpha, g))
    }
}

/// The columns τ c_i of g(p) (thesis eq. 3.3), computed as
/// (τ/d_i²) (±(f - V_i)) with τ/d_i² from [`Tau::over_d2`], which is finite
/// even at f = V_i: at the goal, τ c_0 = 0 exactly (thesis Lemma 1).
pub fn basis_vectors(f: Vector2<f64>, images: &[Vector2<f64>], tau: &Tau) -> Vec<Vector2<f64>> {
    let s = tau.over_d2(f, images);
    // ±1·s is exact, so this is bit for bit (f - V_i)(±others·ratio).
    (0..images.len()).map(|i| (f - images[i]) * (if i == 0 { s[i] } else { -s[i] })).collect()
}

/// R₉₀(x, y) = (-y, x), the quarter turn.
pub fn quarter_turn(v: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

/// The vortex columns τ r_j, r_j = R₉₀(f - V_j)/|f - V_j|² (DESIGN.md
/// section 15), as (τ/d_j²) R₉₀(f - V_j): finite everywhere, 0 at
/// f = V_j. In the plane r_j = ∇ arg(v - V_j), the point vortex about V_j:
/// r_j·(f - V_j) = 0, no radial part about V_j.
pub fn vortex_vectors(f: Vector2<f64>, images: &[Vector2<f64>], tau: &Tau) -> Vec<Vector2<f64>> {
    let s = tau.over_d2(f, images);
    (0..images.len()).map(|j| quarter_turn(f - images[j]) * s[j]).collect()
}

/// R = -J_f⁻¹ τ [r_0, ..., r_M] (2 x (M+1), DESIGN.md section 15): the
/// vortex columns mapped like the thesis's (no A: each weight w_j acts on
/// its own vortex).
pub fn vortex_matrix(f: Vector2<f64>, images: &[Vector2<f64>], tau: &Tau, jf_inv: &Matrix2<f64>) -> Matrix2xX<f64> {
    let r = vortex_vectors(f, images, tau);
    Matrix2xX::from_fn(images.len(), |row, j| -(jf_inv * r[j])[row])
}

/// P = -J_f⁻¹ g A (thesis eq. 3.1). A's first row is all ones and the rest
/// the identity, so column 0 of gA is τc_0 and column j ≥ 1 is τ(c_0 + c_j).
pub fn field_matrix(f: Vector2<f64>, images: &[Vector2<f64>], tau: &Tau, jf_inv: &Matrix2<f64>) -> Matrix2xX<f64> {
    let g = basis_vectors(f, images, tau);
    Matrix2xX::from_fn(images.len(), |r, j| {
        let col = if j == 0 { g[0] } else { g[0] + g[j] };
        -(jf_inv * col)[r]
    })
}

/// α(p) = ū / (sqrt(M+1) sqrt(‖P(p)‖_F² + 1)), thesis eq. 3.11.
pub fn alpha(u_max: f64, pm: &Matrix2xX<f64>) -> f64 {
    u_max / ((pm.ncols() as f64).sqrt() * (pm.norm_squared() + 1.0).sqrt())
}

/// W(k) = γ Σ_i [½((k_i/α)² - 1) - ln(k_i/α)] (thesis eq. 3.8): ≥ 0, and 0
/// exactly at k = α·1. Near k_i = α (|k_i/α - 1| < 1e-3) the bracket is
/// evaluated by its series in e = k_i/α - 1, e² - e³/3 + e⁴/4 - ..., so that
/// cancellation cannot make it negative.
pub fn control_cost(k: &DVector<f64>, alpha: f64, gamma: f64) -> f64 {
    let term = |ki: f64| {
        let r = ki / alpha;
        let e = r - 1.0;
        if e.abs() < 1e-3 {
            // e - ln(1+e) + e²/2 = e² - e³/3 + e⁴/4 - e⁵/5 + ...
            e * e * (1.0 - e / 3.0 + e * e / 4.0 - e * e * e / 5.0)
        } else {
            (0.5 * (r * r - 1.0) - r.ln()).max(0.0)
        }
    };
    gamma * k.iter().map(|&ki| term(ki)).sum::<f64>()
}

/// The minimiser over k_i > 0 of Γ-weighted Hamiltonian terms, i.e. the
/// positive root of k/α² - 1/k = Γ (thesis eq. 3.29-3.30):
/// k = (α²Γ + sqrt((α²Γ)² + 4α²)) / 2.
///
/// For α²Γ < 0 that form cancels (at α²Γ = -1e9 it rounds k to 0), so there
/// the equal form k = 2α² / (sqrt((α²Γ)² + 4α²) - α²Γ) is used, which has no
/// cancellation (DESIGN.md section 4; thesis eq. 4.1's 16γ is a typo).
/// The square root is a `hypot`, so it does not overflow. Always > 0 for
/// finite Γ whose α²/|α²Γ| is representable.
pub fn improved_gain(alpha: f64, gamma_i: f64) -> f64 {
    let b = alpha * alpha * gamma_i;
    let root = b.hypot(2.0 * alpha);
    if b >= 0.0 {
        0.5 * (b + root)
    } else {
        2.0 * alpha * alpha / (root - b)
    }
}

/// How a policy chooses k at a point.
pub trait Policy: Sync {
    /// k(p) at a frame of the controller.
    fn gains(&self, ctl: &Controller, frame: &Frame) -> DVector<f64>;
    /// For a learned actor, the harmonic gains it falls back on at a frame
    /// (its box's point nearest α·1): its rollouts are then supervised
    /// ([`crate::field::supervision`]). None, the default, for the thesis's
    /// own policies, whose rollouts are never altered.
    fn supervised_fallback(&self, _frame: &Frame) -> Option<DVector<f64>> {
        None
    }
}

/// A borrowed policy is the policy.
impl<P: Policy + ?Sized> Policy for &P {
    fn gains(&self, ctl: &Controller, frame: &Frame) -> DVector<f64> {
        (**self).gains(ctl, frame)
    }
    fn supervised_fallback(&self, frame: &Frame) -> Option<DVector<f64>> {
        (**self).supervised_fallback(frame)
    }
}

/// The untrained harmonic controller k = α(p)·[1, ..., 1] (method
/// `harmonic`, DESIGN.md section 6): W ≡ 0 along it. On a circulation
/// frame its vortex weights are 0.
pub struct Harmonic;

impl Policy for Harmonic {
    fn gains(&self, ctl: &Controller, frame: &Frame) -> DVector<f64> {
        let k = DVector::from_element(ctl.gains_len(), frame.alpha);
        if frame.has_circulation() {
            return k.resize_vertically(frame.pm.ncols(), 0.0);
        }
        k
    }
}

/// The greedy policy of a value function V = wᵀφ: k(p) = improve(∇V(p)).
pub struct Greedy<'a> {
    pub basis: &'a RbfBasis,
    pub weights: &'a DVector<f64>,
}

impl Policy for Greedy<'_> {
    fn gains(&self, ctl: &Controller, frame: &Frame) -> DVector<f64> {
        ctl.improve(frame, self.basis.gradient(self.weights, frame.p))
    }
}

/// Plane maps known in closed form, for tests of everything above the
/// harmonic map.
#[cfg(test)]
pub(crate) mod synthetic {
    use super::*;

    /// The disk of radius R with point obstacles: q(p) = p/R, so
    /// f(p) = v(p/R) and J_f⁻¹ = R J_v⁻¹(q). The obstacle "images" are the
    /// given plane points.
    pub struct DiskMap {
        pub radius: f64,
        pub obstacles: Vec<Vector2<f64>>,
    }

    pub fn v(q: Vector2<f64>) -> Vector2<f64> {
        q / (1.0 - q.norm_squared())
    }

    pub fn jv(q: Vector2<f64>) -> Matrix2<f64> {
        let s = 1.0 - q.norm_squared();
        Matrix2::identity() / s + q * q.transpose() * (2.0 / (s * s))
    }

    impl PlaneMap for DiskMap {
        fn f_and_jf_inv(&self, p: Vector2<f64>) -> Option<(Vector2<f64>, Matrix2<f64>)> {
            let q = p / self.radius;
            let n2 = q.norm_squared();
            if n2 >= 1.0 {
                return None;
            }
            let jv_inv = (Matrix2::identity() * (1.0 + n2) - q * q.transpose() * 2.0) * ((1.0 - n2) / (1.0 + n2));
            Some((v(q), jv_inv * self.radius))
        }
        fn obstacle_images(&self) -> Vec<Vector2<f64>> {
            self.obstacles.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::synthetic::*;
    use super::*;

    fn map() -> DiskMap {
        DiskMap { radius: 5.0, obstacles: vec![Vector2::new(-0.8, 0.3), Vector2::new(0.5, -0.9), Vector2::new(1.2, 1.1)] }
    }

    const COST: CostParams = CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 };

    #[test]
    fn synthetic_jf_inv_inverts_the_fd_jacobian() {
        let m = map();
        let p = Vector2::new(1.3, -2.1);
        let (_, jinv) = m.f_and_jf_inv(p).unwrap();
        let h = 1e-6;
        let f = |p: Vector2<f64>| m.f_and_jf_inv(p).unwrap().0;
        let col = |e: Vector2<f64>| (f(p + e * h) - f(p - e * h)) / (2.0 * h);
        let j = Matrix2::from_columns(&[col(Vector2::x()), col(Vector2::y())]);
        assert!((jinv * j - Matrix2::identity()).amax() < 1e-7);
        assert!((j - jv(p / 5.0) / 5.0).amax() < 1e-6);
    }

    #[test]
    fn field_is_the_scaled_preimage_of_the_plane_potential_gradient() {
        // -P k / τ = J_f⁻¹ ∇_v Φ, with Φ(v) = ln|v-V0| Σk - Σ_{i≥1} k_i ln|v-V_i|
        // (thesis eqs. 3.23-3.27), so J_fᵀ J_f (-P k/τ) = ∇_p (Φ∘f), checked
        // by finite differences of Φ∘f.
        let m = map();
        let ctl = Controller::new(&m, [1.0, 1.0], &COST, 1.0).unwrap();
        let k = DVector::from_vec(vec![0.7, 0.2, 1.3, 0.4]);
        let phi = |p: Vector2<f64>| {
            let f = m.f_and_jf_inv(p).unwrap().0;
            let im = ctl.images();
            let mut s = (f - im[0]).norm().ln() * k.sum();
            for i in 1..im.len() {
                s -= k[i] * (f - im[i]).norm().ln();
            }
            s
        };
        for p in [Vector2::new(-3.0, 2.0), Vector2::new(2.5, -1.0), Vector2::new(0.2, 3.9)] {
            let fr = ctl.frame(p).unwrap();
            let tau: f64 = ctl.images().iter().map(|v| (fr.f - v).norm_squared().tanh()).product();
            let h = 1e-6;
            let grad = Vector2::new(
                (phi(p + Vector2::x() * h) - phi(p - Vector2::x() * h)) / (2.0 * h),
                (phi(p + Vector2::y() * h) - phi(p - Vector2::y() * h)) / (2.0 * h),
            );
            let j = jv(p / 5.0) / 5.0;
            let lhs = j.transpose() * j * (-(&fr.pm * &k) / tau);
            assert!((lhs - grad).norm() < 1e-6 * grad.norm().max(1.0), "{lhs} vs {grad}");
        }
    }

    #[test]
    fn vortex_columns_are_the_preimage_of_the_plane_angle_gradient() {
        // -R w/τ = J_f⁻¹ Σ_j w_j ∇_v arg(v - V_j), so J_fᵀ J_f (-R w/τ) =
        // ∇_p Σ_j w_j arg(f(p) - V_j), checked by central differences of the
        // angle (taken as the angle between the two offsets, so no branch cut
        // is crossed) on the synthetic disk map of radius 5.
        let m = map();
        let ctl = Controller::new(&m, [1.0, 1.0], &COST, 1.0).unwrap().with_circulation(true);
        let w = DVector::from_vec(vec![0.9, -0.4, 1.7, -1.1]);
        let n = ctl.gains_len();
        for p in [Vector2::new(-3.0, 2.0), Vector2::new(2.5, -1.0), Vector2::new(0.2, 3.9), Vector2::new(-1.0, -2.2)] {
            let fr = ctl.frame(p).unwrap();
            assert_eq!((fr.pm.ncols(), fr.k_len), (2 * n, n));
            let rm = fr.pm.columns(n, n).into_owned();
            let tau: f64 = ctl.images().iter().map(|v| (fr.f - v).norm_squared().tanh()).product();
            let h = 1e-6;
            let f = |p: Vector2<f64>| m.f_and_jf_inv(p).unwrap().0;
            let dtheta = |e: Vector2<f64>| -> f64 {
                ctl.images()
                    .iter()
                    .zip(w.iter())
                    .map(|(v, wj)| {
                        let (a, b) = (f(p - e * h) - v, f(p + e * h) - v);
                        wj * (a.x * b.y - a.y * b.x).atan2(a.dot(&b)) / (2.0 * h)
                    })
                    .sum()
            };
            let grad = Vector2::new(dtheta(Vector2::x()), dtheta(Vector2::y()));
            let j = jv(p / 5.0) / 5.0;
            let lhs = j.transpose() * j * (-(&rm * &w) / tau);
            assert!((lhs - grad).norm() < 1e-6 * grad.norm().max(1.0), "{p}: {lhs} vs {grad}");
        }
    }

    #[test]
    fn each_vortex_column_is_tangential_about_its_own_point() {
        // J_f R e_j = -τ r_j ⟂ f - V_j: the column has no radial part about
        // V_j in the plane, at points near and far from V_j.
        let m = map();
        let ctl = Controller::new(&m, [1.0, 1.0], &COST, 1.0).unwrap().with_circulation(true);
        let n = ctl.gains_len();
        let mut checked = 0;
        for p in [Vector2::new(-3.0, 2.0), Vector2::new(2.5, -1.0), Vector2::new(0.2, 3.9), Vector2::new(1.05, 0.97)] {
            let fr = ctl.frame(p).unwrap();
            let j = jv(p / 5.0) / 5.0;
            for jj in 0..n {
                let col = j * fr.pm.column(n + jj);
                let off = fr.f - ctl.images()[jj];
                assert!(col.dot(&off).abs() <= 1e-12 * col.norm() * off.norm(), "p = {p}, j = {jj}");
                assert!(col.norm() > 0.0);
                checked += 1;
            }
        }
        assert_eq!(checked, 4 * n);
    }

    #[test]
    fn circulation_frames_extend_the_thesis_frames_without_changing_them() {
        let m = map();
        let plain = Controller::new(&m, [1.0, 1.0], &COST, 1.0).unwrap();
        let circ = Controller::new(&m, [1.0, 1.0], &COST, 1.0).unwrap().with_circulation(true);
        assert!(!plain.circulation() && circ.circulation());
        for p in [Vector2::new(-3.0, 2.0), Vector2::new(0.2, 3.9)] {
            let (a, b) = (plain.frame(p).unwrap(), circ.frame(p).unwrap());
            assert!(!a.has_circulation() && b.has_circulation());
            assert_eq!(a.pm, b.p_block().into_owned());
            assert_eq!((a.alpha.to_bits(), a.k_len), (b.alpha.to_bits(), b.k_len));
            // The harmonic policy adds no circulation; the barrier sees only k.
            let k = Harmonic.gains(&circ, &b);
            assert_eq!(&b.pm * &k, &a.pm * Harmonic.gains(&plain, &a));
            let mut kw = k.clone();
            kw[b.k_len] = -0.3;
            assert_eq!(circ.control_cost(&b, &kw), 0.0);
        }
    }

    /// τ is one positive factor of every column (docs/tau_scaled.md): the
    /// scaled rule's P and R are the thesis rule's times τ_scaled/τ_thesis,
    /// column for column, so the plane field F = ḟ/τ on which the safety
    /// lemma is stated is the same under either rule.
    #[test]
    fn both_taus_give_the_same_field_up_to_one_positive_factor() {
        let m = DiskMap { radius: 5.0, obstacles: vec![Vector2::new(-0.3, 0.2), Vector2::new(-0.25, 0.3), Vector2::new(0.4, -0.1)] };
        let thesis = Controller::new(&m, [1.0, 1.0], &COST, 1.0).unwrap().with_circulation(true);
        let scaled = Controller::new(&m, [1.0, 1.0], &COST, 1.0).unwrap().with_circulation(true).with_tau(TauRule::Scaled);
        assert!(scaled.tau().scales().iter().any(|s| *s < 1.0), "the images are crowded enough to scale");
        for p in [Vector2::new(-3.0, 2.0), Vector2::new(2.5, -1.0), Vector2::new(0.2, 3.9), Vector2::new(-1.4, 1.2), Vector2::new(4.6, 0.3)] {
            let (a, b) = (thesis.frame(p).unwrap(), scaled.frame(p).unwrap());
            let ratio = scaled.tau().at(b.f, scaled.images()) / thesis.tau().at(a.f, thesis.images());
            assert!(ratio > 0.0 && ratio.is_finite());
            for j in 0..a.pm.ncols() {
                let (ca, cb) = (a.pm.column(j) * ratio, b.pm.column(j));
                assert!((ca - cb).norm() <= 1e-12 * cb.norm().max(1e-300), "p = {p}, column {j}: {ca} vs {cb}");
            }
        }
    }

    #[test]
    fn field_vanishes_at_the_goal_and_alpha_peaks_there() {
        let m = map();
        let ctl = Controller::new(&m, [1.0, 1.0], &COST, 1.0).unwrap();
        let fr = ctl.frame(Vector2::new(1.0, 1.0)).unwrap();
        assert_eq!(fr.pm.amax(), 0.0);
        assert!((fr.alpha - 1.0 / 2.0).abs() < 1e-15); // ū/sqrt(M+1), M = 3
        let fr2 = ctl.frame(Vector2::new(1.0, 1.0 + 1e-7)).unwrap();
        assert!(fr2.pm.amax() < 1e-5 && fr2.alpha < 0.5);
    }

    #[test]
    fn harmonic_field_points_downhill_towards_the_goal_in_free_space() {
        let m = DiskMap { radius: 5.0, obstacles: vec![] };
        let ctl = Controller::new(&m, [1.0, -0.5], &COST, 1.0).unwrap();
        for p in [Vector2::new(-3.0, 2.0), Vector2::new(3.5, 0.0), Vector2::new(0.0, -4.0)] {
            let fr = ctl.frame(p).unwrap();
            let u = &fr.pm * Harmonic.gains(&ctl, &fr);
            assert!(u.dot(&(ctl.goal() - p)) > 0.0);
            assert!(u.norm() <= 1.0);
        }
    }

    #[test]
    fn gains_are_positive_even_for_extreme_gamma() {
        for alpha in [1e-6, 0.01, 0.5, 3.0] {
            for g in [1e9, -1e9, 1e-300, -1e-300, 0.0, 1e300, -1e300, 1e150, -1e150, 7.5, -7.5] {
                let k = improved_gain(alpha, g);
                assert!(k > 0.0 && k.is_finite(), "α={alpha} Γ={g}: k={k}");
            }
        }
        // The naive form rounds to 0 here; ours solves the quadratic.
        let (alpha, g): (f64, f64) = (0.5, -4e9);
        let b = alpha * alpha * g;
        let naive = 0.5 * (b + (b * b + 4.0 * alpha * alpha).sqrt());
        assert_eq!(naive, 0.0);
        let k = improved_gain(alpha, g);
        assert!(((k / (alpha * alpha) - 1.0 / k) - g).abs() <= 1e-12 * g.abs());
        assert!((k - alpha * alpha / b.abs()).abs() < 1e-12 * k);
    }

    #[test]
    fn both_branches_agree_where_both_are_accurate() {
        for alpha in [0.1, 0.5, 2.0] {
            for i in -40..=40 {
                let g = i as f64 * 0.25;
                let b = alpha * alpha * g;
                let root = (b * b + 4.0 * alpha * alpha).sqrt();
                let (plus, minus) = (0.5 * (b + root), 2.0 * alpha * alpha / (root - b));
                assert!((plus - minus).abs() <= 1e-13 * plus, "α={alpha} Γ={g}");
                assert!((improved_gain(alpha, g) - plus).abs() <= 1e-13 * plus);
            }
        }
        assert_eq!(improved_gain(0.3, 0.0), 0.3);
    }

    #[test]
    fn improved_gains_minimise_the_hamiltonian() {
        // H(k) = ∇Vᵀ P k + W(k) over k > 0 (thesis eq. 3.28): perturbing any
        // component of the closed-form k, up or down, raises H.
        let m = map();
        for gamma in [0.1, 1.0, 10.0] {
            let ctl = Controller::new(&m, [1.0, 1.0], &COST, gamma).unwrap();
            for (p, gv) in [
                (Vector2::new(-3.0, 2.0), Vector2::new(40.0, -13.0)),
                (Vector2::new(2.5, -1.0), Vector2::new(-2.0, 0.5)),
                (Vector2::new(0.2, 3.9), Vector2::new(300.0, 300.0)),
            ] {
                let fr = ctl.frame(p).unwrap();
                let h = |k: &DVector<f64>| gv.dot(&(&fr.pm * k)) + ctl.control_cost(&fr, k);
                let k = ctl.improve(&fr, gv);
                let h0 = h(&k);
                for i in 0..k.len() {
                    for s in [1e-3, -1e-3, 0.1, -0.1] {
                        let mut kp = k.clone();
                        kp[i] *= 1.0 + s;
                        assert!(h(&kp) > h0, "γ={gamma} p={p} i={i} s={s}");
                    }
                }
            }
        }
    }

    #[test]
    fn control_cost_is_nonnegative_and_zero_at_alpha() {
        let alpha = 0.37;
        assert_eq!(control_cost(&DVector::from_element(4, alpha), alpha, 2.0), 0.0);
        for r in [1e-12, 1e-6, 0.01, 0.5, 0.999, 0.9999999, 1.0000001, 1.0005, 1.002, 2.0, 1e3, 1e8] {
            let k = DVector::from_vec(vec![alpha * r, alpha]);
            let w = control_cost(&k, alpha, 1.0);
            let exact = 0.5 * (r * r - 1.0) - r.ln();
            assert!(w >= 0.0);
            assert!((w - exact).abs() <= 1e-9 * exact.max(1e-300) + 1e-15, "r={r}: {w} vs {exact}");
        }
        // The series branch and the direct branch meet continuously.
        let a = control_cost(&DVector::from_element(1, alpha * (1.0 + 0.999e-3)), alpha, 1.0);
        let b = control_cost(&DVector::from_element(1, alpha * (1.0 + 1.001e-3)), alpha, 1.0);
        assert!(b > a && (b - a) / a < 0.01);
    }

    #[test]
    fn controller_rejects_a_goal_outside_the_map() {
        let m = map();
        assert!(Controller::new(&m, [6.0, 0.0], &COST, 1.0).is_err());
    }
}
