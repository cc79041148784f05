//! The online adaptive law along one trajectory (thesis chapter 4, with
//! the corrections of DESIGN.md section 7).
//!
//! The state is (p, ŵ). At each point, k(ŵ) is the greedy policy of
//! V̂ = ŵᵀφ (thesis eq. 3.30 — not eq. 4.1, whose 16γ is a typo), and the
//! weights follow a normalised gradient descent on the HJB error:
//!
//! - e(ŵ) = ŵᵀ B k(ŵ) + Q + W(k(ŵ)), B = ∇φ(p) P(p)        (eq. 4.2)
//! - ŵ̇ = -a σ e / (σᵀσ + 1)²                              (eq. 4.3)
//! - σ = ∂e/∂ŵ = B k(ŵ): k(ŵ) minimises the Hamiltonian ŵᵀBk + W(k) over
//!   k, so by the envelope theorem the k-dependence drops out of the
//!   derivative; the thesis's long σ₂ is this plus a term that vanishes.
//!
//! The joint state is integrated by the same Dormand–Prince 5(4) as every
//! rollout ([`crate::field::rollout::rollout`] with the [`OnlineFlow`]).

use crate::thesis::basis::RbfBasis;
use crate::field::controller::{Controller, Frame};
use crate::field::rollout::Flow;
use crate::outcome::{Outcome, Solution};
use crate::shared::Shared;
use crate::map::harmonic_map::HarmonicMap;
use crate::problem::Problem;
use hapf_proto::job::{HapfParams, LawParams, OnlineInit};
use nalgebra::{DVector, Vector2};
use std::sync::Arc;

/// The law prepared for a job: the map, γ, the basis and ŵ(0) (zeros on
/// the online basis of width factor c, or the offline weights on the
/// offline basis), and the learning rate.
pub struct Law {
    map: Arc<HarmonicMap>,
    gamma: f64,
    basis: RbfBasis,
    init: DVector<f64>,
    learning_rate: f64,
    /// The offline training's wall time when ŵ(0) is its weights, else NaN.
    pub train_s: f64,
}

impl Law {
    /// Checks the controller (its error is every row's), then takes ŵ(0):
    /// from the job's shared offline training of `hapf` when the law starts
    /// from it.
    pub fn prepare(problem: &Problem, shared: &Shared, hapf: &HapfParams, law: &LawParams) -> Result<Law, String> {
        let map = shared.map(problem)?;
        shared.controller(&map, problem, hapf.gamma, false)?;
        let (basis, init, train_s) = match law.init {
            OnlineInit::Zero => {
                let b = RbfBasis::new(problem.workspace.bbox(), hapf.grid, hapf.overlap, law.width_factor)?;
                let l = b.len();
                (b, DVector::zeros(l), f64::NAN)
            }
            OnlineInit::Offline => {
                let t = shared.offline(problem, hapf)?;
                (t.trained.basis.clone(), t.trained.weights.clone(), t.train_s)
            }
        };
        Ok(Law { map, gamma: hapf.gamma, basis, init, learning_rate: law.learning_rate, train_s })
    }

    /// One rollout of the joint state (p, ŵ) from start `at`.
    pub fn fly(&self, problem: &Problem, shared: &Shared, at: usize) -> Outcome {
        let ctl = match shared.controller(&self.map, problem, self.gamma, false) {
            Ok(c) => c,
            Err(e) => return Outcome::failed(e),
        };
        let flow = OnlineFlow { ctl: &ctl, basis: &self.basis, learning_rate: self.learning_rate, init: self.init.clone() };
        let r = crate::field::rollout::rollout(&flow, problem.workspace, problem.starts[at], problem.goal, &problem.cost(), &shared.rollout);
        Outcome::of(Solution::Flown(r))
    }
}

/// The online law: closed loop ṗ = P(p) k(ŵ), ŵ̇ from the adaptive law.
pub struct OnlineFlow<'a> {
    pub ctl: &'a Controller<'a>,
    pub basis: &'a RbfBasis,
    /// a > 0, the learning rate.
    pub learning_rate: f64,
    /// ŵ(0): zeros, or the offline weights (then `basis` must be the
    /// offline basis, so that the weights mean the same V).
    pub init: DVector<f64>,
}

/// The HJB error and its pieces at one (p, ŵ).
pub struct HjbError {
    pub k: DVector<f64>,
    /// σ = B k(ŵ), length L.
    pub sigma: DVector<f64>,
    /// e(ŵ).
    pub e: f64,
    /// u = P k(ŵ).
    pub u: Vector2<f64>,
    /// Q + W(k(ŵ)).
    pub running: f64,
}

impl OnlineFlow<'_> {
    /// e(ŵ), σ = B k(ŵ), and the control at a frame.
    pub fn hjb_error(&self, frame: &Frame, w: &DVector<f64>) -> HjbError {
        let k = self.ctl.improve(frame, self.basis.gradient(w, frame.p));
        let u = &frame.pm * &k;
        // B k = ∇φ (P k): the two columns of ∇φ weighted by u.
        let (gx, gy) = self.basis.grad(frame.p);
        let sigma = gx * u.x + gy * u.y;
        let running = self.ctl.running_cost(frame, &k);
        let e = w.dot(&sigma) + running;
        HjbError { k, sigma, e, u, running }
    }
}

impl Flow for OnlineFlow<'_> {
    fn extra_init(&self) -> Vec<f64> {
        self.init.as_slice().to_vec()
    }

    fn eval(&self, p: Vector2<f64>, extra: &[f64], extra_dot: &mut [f64]) -> Option<(Vector2<f64>, f64)> {
        let frame = self.ctl.frame(p)?;
        let w = DVector::from_column_slice(extra);
        let h = self.hjb_error(&frame, &w);
        let norm = h.sigma.norm_squared() + 1.0;
        let gain = -self.learning_rate * h.e / (norm * norm);
        for (d, s) in extra_dot.iter_mut().zip(h.sigma.iter()) {
            *d = gain * s;
        }
        Some((h.u, h.running))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::controller::synthetic::DiskMap;
    use crate::field::rollout::rollout;
    use hapf_proto::geometry::Point;
    use hapf_proto::job::{CostParams, RolloutParams};
    use hapf_proto::workspace::Workspace;

    const COST: CostParams = CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 };

    fn map() -> DiskMap {
        DiskMap { radius: 5.0, obstacles: vec![Vector2::new(-0.6, 0.2), Vector2::new(0.4, -0.5)] }
    }

    fn weights(l: usize, scale: f64) -> DVector<f64> {
        DVector::from_fn(l, |i, _| ((i * 7919 % 23) as f64 / 23.0 - 0.4) * scale)
    }

    #[test]
    fn sigma_is_the_gradient_of_the_hjb_error() {
        // Envelope theorem: d e/dŵ = B k(ŵ), although k depends on ŵ.
        let m = map();
        let ctl = Controller::new(&m, [1.0, 1.0], &COST, 0.7).unwrap();
        let basis = RbfBasis::new([-5.0, -5.0, 5.0, 5.0], 7, 0.5, 2.0).unwrap();
        let flow = OnlineFlow { ctl: &ctl, basis: &basis, learning_rate: 10.0, init: DVector::zeros(basis.len()) };
        for (p, scale) in [(Vector2::new(-3.0, 2.0), 1.0), (Vector2::new(2.5, -1.0), 20.0), (Vector2::new(0.3, 3.5), 0.05)] {
            let frame = ctl.frame(p).unwrap();
            let w = weights(basis.len(), scale);
            let h = flow.hjb_error(&frame, &w);
            let step = 1e-6;
            let mut worst = 0.0f64;
            for l in 0..basis.len() {
                let (mut wp, mut wm) = (w.clone(), w.clone());
                wp[l] += step;
                wm[l] -= step;
                let fd = (flow.hjb_error(&frame, &wp).e - flow.hjb_error(&frame, &wm).e) / (2.0 * step);
                worst = worst.max((fd - h.sigma[l]).abs() / (h.sigma.amax().max(1e-3)));
            }
            assert!(worst < 1e-6, "p={p}: relative FD mismatch {worst}");
        }
    }

    #[test]
    fn zero_weights_start_as_the_harmonic_controller() {
        let m = map();
        let ctl = Controller::new(&m, [1.0, 1.0], &COST, 1.0).unwrap();
        let basis = RbfBasis::new([-5.0, -5.0, 5.0, 5.0], 7, 0.5, 2.0).unwrap();
        let flow = OnlineFlow { ctl: &ctl, basis: &basis, learning_rate: 10.0, init: DVector::zeros(basis.len()) };
        let frame = ctl.frame(Vector2::new(-2.0, 3.0)).unwrap();
        let h = flow.hjb_error(&frame, &DVector::zeros(basis.len()));
        assert!(h.k.iter().all(|k| *k == frame.alpha));
        // e = Q at ŵ = 0 (W(α) = 0), so the weights move: ŵ̇ = -a σ Q/(σᵀσ+1)².
        assert!((h.e - ctl.state_cost(frame.p)).abs() < 1e-12);
        let mut wdot = vec![0.0; basis.len()];
        flow.eval(frame.p, &vec![0.0; basis.len()], &mut wdot).unwrap();
        let n = h.sigma.norm_squared() + 1.0;
        for (d, s) in wdot.iter().zip(h.sigma.iter()) {
            assert!((d + 10.0 * s * h.e / (n * n)).abs() < 1e-15);
        }
    }

    #[test]
    fn online_rollout_reaches_the_goal_on_the_synthetic_disk() {
        let m = DiskMap { radius: 5.0, obstacles: vec![] };
        let ctl = Controller::new(&m, [1.0, 1.0], &COST, 1.0).unwrap();
        let basis = RbfBasis::new([-5.0, -5.0, 5.0, 5.0], 7, 0.5, 2.0).unwrap();
        let flow = OnlineFlow { ctl: &ctl, basis: &basis, learning_rate: 10.0, init: DVector::zeros(basis.len()) };
        let poly: Vec<Point> = (0..256)
            .map(|i| {
                let t = i as f64 * std::f64::consts::TAU / 256.0;
                [5.0 * t.cos(), 5.0 * t.sin()]
            })
            .collect();
        let ws = Workspace::new("disk".into(), poly, vec![], "disk").unwrap();
        let rp = RolloutParams::DEFAULT;
        let out = rollout(&flow, &ws, [-3.0, -2.0], [1.0, 1.0], &COST, &rp);
        assert!(out.reached, "{}", out.reason);
        assert!(out.min_clearance > 0.0);
        assert_eq!(out.extra_final.len(), basis.len());
        assert!(out.extra_final.iter().any(|w| *w != 0.0), "the weights must have adapted");
    }
}
