//! Supervision of a learned actor by the harmonic potential: a rollout of
//! `ceiling`, `roadmap` or `energy` that stops making progress is not given
//! up but confined, from then on, below a cap on the harmonic potential,
//! which it must then descend.
//!
//! **The potential.** The columns of g A (DESIGN.md section 4) are τ times
//! plane gradients: c_0 = ∇ ln|v - V_0| and c_0 + c_j =
//! ∇(ln|v - V_0| - ln|v - V_j|). So gains k move f at ḟ = J_f P k =
//! -g A k = -τ Σ_j k_j ∇φ_j, and at k = α·1 (the harmonic controller) at
//! ḟ = -τα(M+1) ∇Φ, with
//!
//!   Φ(v) = ln|v - V_0| - (1/(M+1)) Σ_{i≥1} ln|v - V_i|,   L(p) = Φ(f(p))
//!
//! ([`potential`]). Φ is harmonic off the images, -∞ at the goal's image,
//! +∞ at every obstacle's: no local minimum but the goal, only saddles.
//! The harmonic controller descends L; a learned k(p) need not, and where
//! it does not the closed loop can hold a false equilibrium, a closed orbit
//! or a chattering spot (the "stalled", "circling" and "step budget" rows
//! of issue 28: an `energy` critic pointing into the outer wall, where
//! every field of the class vanishes; a fitted ∇V that flips across an
//! obstacle's shadow).
//!
//! **The guard** ([`guard`]). With v_h = J_f P k_h the harmonic plane
//! velocity (k_h the policy box's point nearest α·1,
//! [`GainBox::centre`](crate::box_projection::GainBox::centre)), the
//! rate condition
//!
//!   dL/dt(k) ≤ κ dL/dt(k_h)   ⇔   v_h · J_f P k ≥ κ |v_h|²
//!
//! is one linear inequality in k, met strictly by k_h for κ < 1. The
//! guard keeps k where it holds and otherwise returns the least blend
//! (1 - σ) k + σ k_h that meets it. The blend is continuous in p, stays in
//! the gain box (a convex combination of box points), keeps |P k| ≤ ū and
//! every k_i > 0: the thesis's safety argument is untouched. The condition
//! is a half-plane in ḟ, so it also holds for the Filippov hull across the
//! jumps of a fitted ∇V.
//!
//! **The cap.** Guarding everywhere costs optimality: every path that
//! climbs L (round an obstacle, on the side the harmonic flow does not
//! take) is cut off. On two fresh 140-disk fields (24 starts each, seeds
//! 6001 and 6002) a guard everywhere at κ = 0.1 reached every start but
//! moved `roadmap`'s median gap from +1.25% / +1.19% to +2.96% / +1.62%
//! and its worst from +4.5% to +66.6%. So the guard acts only after a
//! stall: the rollout ([`crate::field::rollout`]) watches L at its accepted
//! steps, and when L has not fallen by [`PROGRESS`] for [`WINDOW`] seconds
//! it lowers the cap, C ← min(C, L(p)) - [`DROP`], and integrates on. The
//! guard's strength is κ_eff = κ·clamp((L - (C - DROP))/DROP, 0, 1): full at
//! and above C, so {L ≤ C} is entered and never left; nothing below
//! C - DROP, so the learned actor is free there. A rollout that never
//! stalls has C = +∞ and is the unsupervised one bit for bit. Each stall
//! lowers C by at least DROP, and L is bounded below away from the goal, so
//! a supervised rollout stalls finitely often before it arrives or a
//! budget ends it.

use crate::field::controller::{Controller, Frame};
use nalgebra::{DVector, Vector2};

/// κ: under the cap, L falls at least κ times as fast as under k_h.
pub const KAPPA: f64 = 0.1;
/// The cap sits this far below L where the rollout stalled, and the guard
/// ramps in over the same width below the cap.
pub const DROP: f64 = 0.1;
/// A stall: L has not fallen by [`PROGRESS`] for this long [s of simulated time].
pub const WINDOW: f64 = 2.0;
/// The fall of L that counts as progress.
pub const PROGRESS: f64 = 1e-3;
/// ... and a stall goes nowhere: its net displacement over the window is
/// below this share of the arc it flew (a path rounding an obstacle for
/// the whole window still keeps more than half).
pub const NET_SHARE: f64 = 0.25;
/// ... or below this [m] (a crawl: at the goal tolerance, 1 cm, the
/// learned fields still move 1 cm/s or more).
pub const MIN_NET: f64 = 1e-3;

/// L(p) = Φ(f(p)) at a frame (module doc).
pub fn potential(ctl: &Controller, frame: &Frame) -> f64 {
    potential_at(frame.f, ctl.images())
}

/// Φ(v) = ln|v - V_0| - (1/(M+1)) Σ_{i≥1} ln|v - V_i|.
pub fn potential_at(v: Vector2<f64>, images: &[Vector2<f64>]) -> f64 {
    let n = images.len() as f64;
    let obstacles: f64 = images[1..].iter().map(|vi| (v - vi).norm().ln()).sum();
    (v - images[0]).norm().ln() - obstacles / n
}

/// κ_eff at L under the cap C (module doc): 0 for C = +∞.
pub fn strength(l: f64, cap: f64) -> f64 {
    if !cap.is_finite() {
        return 0.0;
    }
    KAPPA * ((l - (cap - DROP)) / DROP).clamp(0.0, 1.0)
}

/// k, or its least blend towards `kh` with v_h · J_f P k ≥ κ |v_h|²
/// (module doc). `kh` is the harmonic gains at the frame.
pub fn guard(frame: &Frame, k: DVector<f64>, kh: &DVector<f64>, kappa: f64) -> DVector<f64> {
    if kappa <= 0.0 {
        return k;
    }
    let Some(jf) = frame.jf_inv.try_inverse() else {
        // J_f⁻¹ singular: no plane velocity to measure; the safe gains.
        return kh.clone();
    };
    let plane = jf * &frame.pm;
    let vh = &plane * kh;
    let dh = vh.norm_squared();
    let dk = vh.dot(&(&plane * &k));
    if dk >= kappa * dh {
        return k;
    }
    if !(dh > dk) {
        // dk is NaN (or dh is): the harmonic gains, which are safe.
        return kh.clone();
    }
    let sigma = ((kappa * dh - dk) / (dh - dk)).clamp(0.0, 1.0);
    k * (1.0 - sigma) + kh * sigma
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::box_projection::{desired_velocity, GainBox};
    use crate::field::controller::synthetic::DiskMap;
    use crate::field::controller::{PlaneMap, Policy};
    use crate::field::rollout::{rollout, PolicyFlow};
    use hapf_proto::job::{CostParams, RolloutParams};

    const COST: CostParams = CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 };

    fn map() -> DiskMap {
        DiskMap { radius: 5.0, obstacles: vec![Vector2::new(-0.8, 0.3), Vector2::new(0.5, -0.9), Vector2::new(1.2, 1.1)] }
    }

    /// dL/dt along u at p, by central differences of L = Φ∘f: independent
    /// of the guard's own formula in plane velocities.
    fn rate(m: &DiskMap, ctl: &Controller, p: Vector2<f64>, u: Vector2<f64>) -> f64 {
        let l = |p: Vector2<f64>| potential_at(m.f_and_jf_inv(p).unwrap().0, ctl.images());
        let h = 1e-6 / u.norm().max(1e-12);
        (l(p + u * h) - l(p - u * h)) / (2.0 * h)
    }

    #[test]
    fn the_harmonic_controller_descends_the_potential_and_the_guard_keeps_kappa_of_its_rate_in_the_box() {
        let m = map();
        let ctl = Controller::new(&m, [1.0, 1.0], &COST, 1.0).unwrap();
        let gains = GainBox::new(0.05, 100.0, 1e-4).unwrap();
        let (mut kept, mut blended) = (0, 0);
        for i in 0..9 {
            for j in 0..9 {
                let p = Vector2::new(-4.0 + i as f64, -4.0 + j as f64);
                if p.norm() > 4.5 || (p - Vector2::new(1.0, 1.0)).norm() < 0.3 {
                    continue;
                }
                let frame = ctl.frame(p).unwrap();
                let kh = gains.centre(frame.k_len, frame.pm.ncols(), frame.alpha);
                let rh = rate(&m, &ctl, p, &frame.pm * &kh);
                assert!(rh < 0.0, "the harmonic field climbs L at {p:?}: {rh}");
                for d in 0..8 {
                    let a = d as f64 * std::f64::consts::FRAC_PI_4;
                    let k = gains.project_frame_capped(&frame, Vector2::new(a.cos(), a.sin()), 1.0);
                    let g = guard(&frame, k.clone(), &kh, KAPPA);
                    let (rk, rg) = (rate(&m, &ctl, p, &frame.pm * &k), rate(&m, &ctl, p, &frame.pm * &g));
                    assert!(rg <= KAPPA * rh + 1e-6 * rh.abs(), "at {p:?}, direction {d}: dL/dt {rg} against κ·{rh}");
                    for &gi in g.iter() {
                        assert!(gi >= 0.05 * frame.alpha * (1.0 - 1e-12) && gi <= 100.0 * frame.alpha * (1.0 + 1e-12), "k = {gi} off the box");
                    }
                    assert!((&frame.pm * &g).norm() <= 1.0 + 1e-9);
                    if rk <= KAPPA * rh - 1e-6 * rh.abs() {
                        assert_eq!(g, k, "a k that meets the rate is kept as it is");
                        kept += 1;
                    } else if rk > KAPPA * rh + 1e-6 * rh.abs() {
                        // The least blend meets the rate with equality.
                        assert!((rg - KAPPA * rh).abs() < 1e-5 * rh.abs(), "at {p:?}: {rg} against {}", KAPPA * rh);
                        blended += 1;
                    }
                }
            }
        }
        assert!(kept > 50 && blended > 50, "kept {kept}, blended {blended}: both cases should be exercised");
    }

    /// The box projection of u* = -(p - trap): a learned field with a false
    /// equilibrium at `trap` where the class can hold one (none when trap
    /// is the goal).
    struct Trap {
        gains: GainBox,
        trap: Vector2<f64>,
        supervised: bool,
    }

    impl Policy for Trap {
        fn gains(&self, _ctl: &Controller, frame: &Frame) -> DVector<f64> {
            self.gains.project_frame_capped(frame, desired_velocity((frame.p - self.trap) * 2.0, 1.0, 1.0), 1.0)
        }
        fn supervised_fallback(&self, frame: &Frame) -> Option<DVector<f64>> {
            self.supervised.then(|| self.gains.centre(frame.k_len, frame.pm.ncols(), frame.alpha))
        }
    }

    #[test]
    fn a_supervised_rollout_leaves_a_false_equilibrium_and_an_unstalled_one_is_untouched() {
        let m = map();
        let ctl = Controller::new(&m, [1.0, 1.0], &COST, 1.0).unwrap();
        let ws = hapf_proto::fixtures::disk(256);
        let gains = GainBox::new(0.05, 100.0, 1e-4).unwrap();
        let rp = RolloutParams::DEFAULT;
        // The trap sits behind obstacle 3's image as seen from the goal's
        // (plane (1.42, 1.30), beyond V_3 = (1.2, 1.1) from V_0 = v(q(p0))),
        // where attraction and repulsion are collinear and positive gains
        // can cancel: the unsupervised rollout stalls there.
        let (start, goal) = ([3.17, 2.83], [1.0, 1.0]);
        let trap = Trap { gains, trap: Vector2::new(2.87, 2.63), supervised: false };
        let free = rollout(&PolicyFlow { ctl: &ctl, policy: &trap }, &ws, start, goal, &COST, &rp);
        assert!(!free.reached && !free.numerical_failure, "the trap should hold an unsupervised rollout: {}", free.reason);
        let held = rollout(&PolicyFlow { ctl: &ctl, policy: &Trap { supervised: true, ..trap } }, &ws, start, goal, &COST, &rp);
        assert!(held.reached, "{}", held.reason);
        assert!(held.min_clearance > 0.0);
        // A learned field without a stall is the same rollout, bit for bit,
        // supervised or not.
        let good = Trap { gains, trap: Vector2::new(goal[0], goal[1]), supervised: false };
        let a = rollout(&PolicyFlow { ctl: &ctl, policy: &good }, &ws, start, goal, &COST, &rp);
        let b = rollout(&PolicyFlow { ctl: &ctl, policy: &Trap { supervised: true, ..good } }, &ws, start, goal, &COST, &rp);
        assert!(a.reached);
        assert_eq!(a, b);
    }
}
