//! `ceiling`, beyond the thesis (DESIGN.md section 13): the safe class
//! u = P(p)k, k in the box ε·α ≤ k_i ≤ K·α, projected onto the exact
//! critic's u* = -∇T/(2ρ), T the fast-marching value: the best the class can
//! do (its ceiling). Deterministic: one job per (ε, K), no seed.

use super::{Column, ColumnKind, Group, Method, MethodInfo, MethodSpec, Role, SectionContext, Sections};
use crate::error::InputError;
use crate::resources::phases::{self, JobSizes, Phase};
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
    /// W ≥ 0: every vortex weight |w_j| ≤ W·α(p) (DESIGN.md section 15;
    /// sweep axis); 0 is the thesis class u = P k exactly.
    pub circulation: f64,
    /// m ≥ 0 [m]: the critic's fast marching treats a disk of radius m
    /// around every polygon vertex as blocked, so that u* rounds corners
    /// at m or more (the algorithms' `box_projection::ceiling`); 0 is the plain solve.
    pub corner_margin: f64,
    /// r ≥ 0 [m]: the critic is solved, for each start, on the nodes within
    /// r of the start's path down a coarse solve at `coarse` (a narrow
    /// band, the algorithms' `box_projection::ceiling`); 0 solves the whole grid once
    /// per job.
    pub band: f64,
    /// Grid spacing of the coarse solve that finds each start's band [m].
    pub coarse: f64,
}

impl CeilingParams {
    /// ε = 0.05, K = 3·10⁷, 0.01 m, W = 3·10⁷, δ = 1e-6, corner margin
    /// 0.01 m (measured on seeded random starts of other workspaces than
    /// the targets', see the algorithms' `box_projection::ceiling`: with the corner
    /// margin, K = W = 30000 was at least as good as 1000 and 10000 on all
    /// four of thin_walls, forest, cluttered and the U-room, 20 starts each
    /// of two draws, every start reached; near the outer boundary's corners,
    /// where the class's speed vanishes, 3·10⁷ took median gaps of 3.3-32%
    /// (7 of 57 starts unreached) down to 0.003-0.04%, and was no worse
    /// anywhere else).
    ///
    /// Band r = 0.2 m around a 0.04 m coarse path: on the same tuning
    /// draws, every gap but one equal to the whole grid's within 0.03
    /// points, at a tenth of the preparation.
    pub const DEFAULT: CeilingParams =
        CeilingParams { k_floor: 0.05, k_cap: 3.0e7, resolution: 0.01, tikhonov: 1e-6, circulation: 3.0e7, corner_margin: 0.01, band: 0.2, coarse: 0.04 };
}

/// `[ceiling]`: the k_floor (ε) and k_cap (K) axes, and the rest.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    pub k_floor: Vec<f64>,
    pub k_cap: Vec<f64>,
    pub circulation: Vec<f64>,
    pub base: CeilingParams,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Raw {
    k_floor: Vec<f64>,
    k_cap: Vec<f64>,
    circulation: Vec<f64>,
    resolution: f64,
    tikhonov: f64,
    corner_margin: f64,
    band: f64,
    coarse: f64,
}

impl Default for Raw {
    fn default() -> Self {
        let d = CeilingParams::DEFAULT;
        Raw {
            k_floor: vec![d.k_floor],
            k_cap: vec![d.k_cap],
            circulation: vec![d.circulation],
            resolution: d.resolution,
            tikhonov: d.tikhonov,
            corner_margin: d.corner_margin,
            band: d.band,
            coarse: d.coarse,
        }
    }
}

/// The gain-box columns ε and K, shared with `energy`.
pub const K_FLOOR: Column = Column { name: "k_floor", kind: ColumnKind::Own, count: false };
pub const K_CAP: Column = Column { name: "k_cap", kind: ColumnKind::Own, count: false };
/// The circulation bound W, shared with `energy`.
pub const CIRCULATION: Column = Column { name: "circulation", kind: ColumnKind::Own, count: false };

/// W: finite and ≥ 0, each value of the list.
pub fn circulations(ctx: &SectionContext, field: &str, v: &[f64]) -> Result<Vec<f64>, InputError> {
    ctx.check.nonempty(field, v)?;
    v.iter().map(|w| ctx.check.nonnegative(field, *w)).collect()
}

/// The ε and K axes of section `[name]`: positive, and every K above every
/// ε (the box ε·α <= k <= K·α must not be empty). Shared with `roadmap`.
pub fn gain_box_axes(ctx: &SectionContext, name: &str, k_floor: &[f64], k_cap: &[f64]) -> Result<(Vec<f64>, Vec<f64>), InputError> {
    let c = &ctx.check;
    let k_floor = c.positives(&format!("[{name}].k_floor"), k_floor)?;
    let k_cap = c.positives(&format!("[{name}].k_cap"), k_cap)?;
    if let Some((f, k)) = k_floor.iter().flat_map(|f| k_cap.iter().map(move |k| (*f, *k))).find(|(f, k)| f >= k) {
        return Err(c.err(&format!("[{name}].k_cap"), format!("every k_cap must exceed every k_floor (the box ε·α <= k <= K·α), got k_floor {f} and k_cap {k}")));
    }
    Ok((k_floor, k_cap))
}

pub struct Spec;

impl MethodSpec for Spec {
    type Settings = CeilingParams;
    type Section = Section;
    type Raw = Raw;
    const INFO: MethodInfo = MethodInfo {
        name: "ceiling",
        display: "ceiling",
        summary: "beyond the thesis: u = P(p)k with k in a box above 0 projected onto -∇T/(2ρ), T the fast-marching value (the class ceiling)",
        color: (140, 86, 75),
        dash: Some((2, 2)),
        baseline: false,
        optimum: false,
        reference: false,
        anytime: false,
        seeded: false,
        start_indexed: false,
        group: Group::Alone,
        role: Some(Role::Ceiling),
    };
    const SECTION: Option<&'static str> = Some("ceiling");
    const COLUMNS: &'static [Column] = &[K_FLOOR, K_CAP, CIRCULATION];

    fn validate(cs: &Raw, ctx: &SectionContext) -> Result<Section, InputError> {
        let c = &ctx.check;
        let (k_floor, k_cap) = gain_box_axes(ctx, "ceiling", &cs.k_floor, &cs.k_cap)?;
        let base = CeilingParams {
            k_floor: k_floor[0],
            k_cap: k_cap[0],
            resolution: c.positive("[ceiling].resolution", cs.resolution)?,
            tikhonov: c.positive("[ceiling].tikhonov", cs.tikhonov)?,
            circulation: 0.0,
            corner_margin: c.nonnegative("[ceiling].corner_margin", cs.corner_margin)?,
            band: c.nonnegative("[ceiling].band", cs.band)?,
            coarse: c.positive("[ceiling].coarse", cs.coarse)?,
        };
        let circulation = circulations(ctx, "[ceiling].circulation", &cs.circulation)?;
        let base = CeilingParams { circulation: circulation[0], ..base };
        super::check_grid(ctx, Method::Ceiling, "[ceiling].resolution", base.resolution)?;
        super::check_grid(ctx, Method::Ceiling, "[ceiling].coarse", base.coarse)?;
        Ok(Section { k_floor, k_cap, circulation, base })
    }

    fn values(s: &CeilingParams) -> Vec<f64> {
        vec![s.k_floor, s.k_cap, s.circulation]
    }

    /// ε x K x W: one job each, no seed (fast marching and the projection
    /// are deterministic). The label names W only when it is swept, so
    /// that a sweep of one W keeps its labels.
    fn plans(s: &Sections, _: &[Method]) -> Vec<(String, CeilingParams)> {
        let c = &s.ceiling;
        let mut out = Vec::new();
        for &k_floor in &c.k_floor {
            for &k_cap in &c.k_cap {
                for &circulation in &c.circulation {
                    let mut label = format!("ceiling_kf{}_kc{}", super::num(k_floor), super::num(k_cap));
                    if c.circulation.len() > 1 {
                        label.push_str(&format!("_w{}", super::num(circulation)));
                    }
                    out.push((label, CeilingParams { k_floor, k_cap, circulation, ..c.base }));
                }
            }
        }
        out
    }

    /// The critic is a fast-marching field kept for the rollouts: the
    /// whole fine grid (band = 0), or the coarse grid and one band per
    /// start in flight, each no larger than the whole fine grid; estimated
    /// as three fine grids' solver memory (conservative with a band), no
    /// 2h grid. Time: the whole fine solve (conservative: with the
    /// default band the coarse solve and the bands took a tenth of it on
    /// the thesis square) and a rollout a start.
    fn phases(job: &JobSizes, c: &CeilingParams) -> Vec<Phase> {
        let mut fmm = phases::fast_marching(job, c.resolution, false);
        fmm.field = "[ceiling].resolution";
        fmm.bytes *= 3.0;
        let seconds = 1.3 * fmm.seconds + 6e-3 * job.starts as f64;
        vec![phases::map_build(job), Phase { bytes: fmm.bytes + phases::map_retained(job), seconds, ..fmm }]
    }
}
