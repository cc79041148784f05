//! Settings of the two methods beyond the thesis, `ceiling` and `energy`
//! (DESIGN.md section 13): the sweep sections `[ceiling] k_floor, k_cap`
//! and `[energy] barrier` (sweep axes), plus the non-axis numerical
//! settings each method needs. Every default is a measured choice; the
//! measurement is named beside it (and in the worker modules
//! `hapf::ceiling` and `hapf::energy`).
//!
//! Field names are stable: the sweep parser and the job's content hash
//! rely on them.

use serde::{Deserialize, Serialize};

/// Method `ceiling`: the box-projection actor on the fast-marching critic.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CeilingParams {
    /// ε: every gain k_i ≥ ε·α(p) (the safety floor of the box; sweep axis).
    pub k_floor: f64,
    /// K: every gain k_i ≤ K·α(p) (the ceiling of the box; sweep axis).
    pub k_cap: f64,
    /// Grid spacing of the fast-marching critic T [m].
    pub resolution: f64,
    /// δ of the Tikhonov term δ‖P‖_F²|k - α·1|² that makes the box
    /// projection's minimiser unique and continuous in p.
    pub tikhonov: f64,
    /// W ≥ 0: every vortex weight |w_j| ≤ W·α(p) (DESIGN.md section 15);
    /// 0 is the thesis class u = P k exactly.
    pub circulation: f64,
}

impl CeilingParams {
    /// ε = 0.05, K = 1000, 0.01 m, δ = 1e-4 (measured on seeded random
    /// starts of the thesis, nonconvex and cluttered workspaces: see
    /// `hapf::ceiling`).
    pub const DEFAULT: CeilingParams = CeilingParams { k_floor: 0.05, k_cap: 1000.0, resolution: 0.01, tikhonov: 1e-4, circulation: 1000.0 };
}

/// Method `energy`: policy iteration on the common functional plus a small
/// log barrier b·W(k), with a structured critic.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EnergyParams {
    /// b: weight of the barrier W(k) in the running cost β|p-p0|² + ρ|u|² + b·W(k) (sweep axis).
    pub barrier: f64,
    /// ε: every gain k_i ≥ ε·α(p).
    pub k_floor: f64,
    /// K: every gain k_i ≤ K·α(p).
    pub k_cap: f64,
    /// δ of the box projection's Tikhonov term (as in [`CeilingParams::tikhonov`]).
    pub tikhonov: f64,
    /// Policy iterations (evaluations of the critic).
    pub iterations: usize,
    /// Ridge factor of the critic's least squares: the ridge is ridge·‖X‖_F².
    pub ridge: f64,
    /// η in w ← (1-η) w_old + η w_new: the damping of the critic's update.
    pub blend: f64,
    /// Radius a of the goal window s(p) = 1 - exp(-(|p-p0|/a)²) of the
    /// RBF correction [m].
    pub window: f64,
    /// Weight of the rows pinning wᵀφ(p0) = 0 and ∇(wᵀφ)(p0) = 0, relative
    /// to the root-mean-square of the HJB rows.
    pub pin_weight: f64,
    /// Training starts (drawn from the samples) on which each iteration's
    /// policy is rolled out; the cheapest policy so far is kept. 0 keeps
    /// the last one.
    pub selection_starts: usize,
    /// W ≥ 0 of the circulation box |w_j| ≤ W·α(p) (DESIGN.md section 15);
    /// 0, the default, is the thesis class.
    pub circulation: f64,
}

impl EnergyParams {
    /// Measured defaults on seeded random starts of the thesis square (see
    /// `hapf::energy`): b = 0.001, ε = 0.2, K = 20, δ = 0.01, 8 iterations,
    /// ridge 1e-8, η = 0.5, a = 0.5 m, pin weight 100, 6 selection starts.
    pub const DEFAULT: EnergyParams = EnergyParams {
        barrier: 1e-3,
        k_floor: 0.2,
        k_cap: 20.0,
        tikhonov: 1e-2,
        iterations: 8,
        ridge: 1e-8,
        blend: 0.5,
        window: 0.5,
        pin_weight: 100.0,
        selection_starts: 6,
        circulation: 0.0,
    };
}
