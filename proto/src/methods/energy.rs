//! `energy`, beyond the thesis (DESIGN.md section 13, thesis chapter 6):
//! policy iteration on the common functional plus a small log barrier
//! b·W(k), with a structured critic and the box-projection actor, trained
//! on the `[hapf]` grid, overlap and samples (its γ is not used: the
//! barrier weight takes its place).

use super::ceiling::{circulations, CIRCULATION, K_CAP, K_FLOOR};
use super::hapf::{HapfParams, HAPF_COLUMNS};
use super::{Column, ColumnKind, Group, Method, MethodInfo, MethodSpec, Role, SectionContext, Sections};
use crate::error::InputError;
use crate::resources::phases::{self, JobSizes, Phase};
use serde::{Deserialize, Serialize};

/// Method `energy`'s own settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EnergyParams {
    /// b: weight of the barrier W(k) in the running cost β|p-p0|² + ρ|u|² + b·W(k) (sweep axis).
    pub barrier: f64,
    /// ε: every gain k_i ≥ ε·α(p).
    pub k_floor: f64,
    /// K: every gain k_i ≤ K·α(p).
    pub k_cap: f64,
    /// δ of the box projection's Tikhonov term (as in `CeilingParams::tikhonov`).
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
    /// W ≥ 0 of the circulation box |w_j| ≤ W·α(p) (DESIGN.md section 15;
    /// sweep axis); 0, the default, is the thesis class.
    pub circulation: f64,
}

impl EnergyParams {
    /// Measured defaults on seeded random starts of the thesis square (see
    /// the algorithms' `box_projection::energy`): b = 0.001, ε = 0.2, K = 30, δ = 0.01,
    /// 8 iterations, ridge 1e-8, η = 0.7, a = 0.5 m, pin weight 30, 6
    /// selection starts.
    pub const DEFAULT: EnergyParams = EnergyParams {
        barrier: 1e-3,
        k_floor: 0.2,
        k_cap: 30.0,
        tikhonov: 1e-2,
        iterations: 8,
        ridge: 1e-8,
        blend: 0.7,
        window: 0.5,
        pin_weight: 30.0,
        selection_starts: 6,
        circulation: 0.0,
    };
}

/// What an `energy` job carries: the `[hapf]` configuration it trains on
/// and its own settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    pub hapf: HapfParams,
    pub energy: EnergyParams,
}

/// `[energy]`: the barrier-weight axis, and the rest.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    pub barrier: Vec<f64>,
    pub circulation: Vec<f64>,
    pub base: EnergyParams,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Raw {
    barrier: Vec<f64>,
    k_floor: f64,
    k_cap: f64,
    tikhonov: f64,
    iterations: i64,
    ridge: f64,
    blend: f64,
    window: f64,
    pin_weight: f64,
    selection_starts: i64,
    circulation: Vec<f64>,
}

impl Default for Raw {
    fn default() -> Self {
        let d = EnergyParams::DEFAULT;
        Raw {
            barrier: vec![d.barrier],
            k_floor: d.k_floor,
            k_cap: d.k_cap,
            tikhonov: d.tikhonov,
            iterations: d.iterations as i64,
            ridge: d.ridge,
            blend: d.blend,
            window: d.window,
            pin_weight: d.pin_weight,
            selection_starts: d.selection_starts as i64,
            circulation: vec![d.circulation],
        }
    }
}

/// G, λ, N (not γ), then ε, K, W and b.
const COLUMNS: [Column; 7] = [HAPF_COLUMNS[0], HAPF_COLUMNS[1], HAPF_COLUMNS[3], K_FLOOR, K_CAP, CIRCULATION, Column { name: "barrier", kind: ColumnKind::Own, count: false }];

pub struct Spec;

impl MethodSpec for Spec {
    type Settings = Settings;
    type Section = Section;
    type Raw = Raw;
    const INFO: MethodInfo = MethodInfo {
        name: "energy",
        display: "energy",
        summary: "beyond the thesis: policy iteration on the common functional plus a log barrier on k (thesis chapter 6)",
        color: (227, 119, 194),
        dash: Some((6, 2)),
        baseline: false,
        optimum: false,
        reference: false,
        anytime: false,
        seeded: true,
        start_indexed: false,
        group: Group::Alone,
        role: Some(Role::Learned),
    };
    const SECTION: Option<&'static str> = Some("energy");
    const COLUMNS: &'static [Column] = &COLUMNS;

    fn validate(e: &Raw, ctx: &SectionContext) -> Result<Section, InputError> {
        let c = &ctx.check;
        let barrier = c.positives("[energy].barrier", &e.barrier)?;
        let (k_floor, k_cap) = (c.positive("[energy].k_floor", e.k_floor)?, c.positive("[energy].k_cap", e.k_cap)?);
        if k_floor >= k_cap {
            return Err(c.err("[energy].k_cap", format!("must exceed [energy].k_floor {k_floor}, got {k_cap}")));
        }
        if !(e.blend.is_finite() && e.blend > 0.0 && e.blend <= 1.0) {
            return Err(c.err("[energy].blend", format!("must be in (0, 1], got {}", e.blend)));
        }
        ctx.hapf.check_samples_cover_the_basis(ctx, Method::Energy)?;
        let base = EnergyParams {
            barrier: barrier[0],
            k_floor,
            k_cap,
            tikhonov: c.positive("[energy].tikhonov", e.tikhonov)?,
            iterations: c.count("[energy].iterations", e.iterations)?,
            ridge: c.nonnegative("[energy].ridge", e.ridge)?,
            blend: e.blend,
            window: c.positive("[energy].window", e.window)?,
            pin_weight: c.positive("[energy].pin_weight", e.pin_weight)?,
            selection_starts: c.count("[energy].selection_starts", e.selection_starts)?,
            circulation: 0.0,
        };
        let circulation = circulations(ctx, "[energy].circulation", &e.circulation)?;
        Ok(Section { barrier, base: EnergyParams { circulation: circulation[0], ..base }, circulation })
    }

    fn values(s: &Settings) -> Vec<f64> {
        let h = &s.hapf;
        vec![h.grid as f64, h.overlap, h.samples as f64, s.energy.k_floor, s.energy.k_cap, s.energy.circulation, s.energy.barrier]
    }

    /// G x λ x N x b, per seed (the samples are drawn); γ is no axis of it.
    fn plans(s: &Sections, _: &[Method]) -> Vec<(String, Settings)> {
        let mut out = Vec::new();
        let mut seen = Vec::new();
        for h in s.hapf.configurations() {
            let hapf = HapfParams { gamma: s.hapf.base.gamma, ..h };
            if seen.contains(&hapf) {
                continue;
            }
            seen.push(hapf);
            for &barrier in &s.energy.barrier {
                for &circulation in &s.energy.circulation {
                    let mut label = format!("energy_g{}_l{}_n{}_bar{}", h.grid, super::num(h.overlap), h.samples, super::num(barrier));
                    if s.energy.circulation.len() > 1 {
                        label.push_str(&format!("_w{}", super::num(circulation)));
                    }
                    out.push((label, Settings { hapf, energy: EnergyParams { barrier, circulation, ..s.energy.base } }));
                }
            }
        }
        out
    }

    /// Like offline's least squares (the same matrices on the same grid and
    /// samples) for its own iteration count, plus six selection rollouts.
    fn phases(job: &JobSizes, s: &Settings) -> Vec<Phase> {
        let t = phases::training(job, &s.hapf);
        let seconds = t.seconds * s.energy.iterations as f64 / s.hapf.max_iterations.max(1) as f64 + 6.0 * 4e-3;
        vec![phases::map_build(job), Phase { seconds, ..t }, phases::rollouts(job, s.hapf.grid, 0.0, "starts")]
    }
}
