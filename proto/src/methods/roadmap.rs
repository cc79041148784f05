//! `roadmap`, beyond the thesis (issue 20, DESIGN.md section 15): a critic
//! learned from samples by Bellman backups on the samples themselves (a
//! k-nearest-neighbour graph on N samples and the goal, edges checked by
//! the workspace's validity checker and costed by the common functional,
//! a Dijkstra from the goal), ∇V from a local fit over nearby samples, and
//! `ceiling`'s safe box-and-circulation projection as the actor. No grid
//! solve: a policy over the whole workspace, learned from samples, as
//! `energy`'s. The algorithms' `box_projection::roadmap` holds the algorithm and the
//! measurements behind the defaults.

use super::ceiling::{circulations, gain_box_axes, CIRCULATION, K_CAP, K_FLOOR};
use super::{Column, ColumnKind, Group, Method, MethodInfo, MethodSpec, Role, SectionContext, Sections};
use crate::error::InputError;
use crate::resources::phases::{self, JobSizes, Phase};
use serde::{Deserialize, Serialize};

/// Method `roadmap`'s settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RoadmapParams {
    /// N: training samples, the graph's states besides the goal (sweep axis).
    pub samples: usize,
    /// k: each sample is joined to its k nearest (sweep axis).
    pub neighbours: usize,
    /// Samples keep this clearance from every boundary [m] (as `[hapf] margin`).
    pub margin: f64,
    /// Samples in the local fit of ∇V.
    pub fit: usize,
    /// Radius about the goal inside which ∇V is the free-space value's [m].
    pub exact_radius: f64,
    /// ε: every gain k_i ≥ ε·α(p) (sweep axis).
    pub k_floor: f64,
    /// K: every gain k_i ≤ K·α(p) (sweep axis).
    pub k_cap: f64,
    /// δ of the box projection's Tikhonov term (as `CeilingParams::tikhonov`).
    pub tikhonov: f64,
    /// W ≥ 0: every vortex weight |w_j| ≤ W·α(p) (DESIGN.md section 15;
    /// sweep axis); 0 is the thesis class u = P k.
    pub circulation: f64,
}

impl RoadmapParams {
    /// Measured on seeded random starts of the thesis square, the U-room
    /// and the cluttered room, never on the targets' starts (the worker's
    /// `box_projection::roadmap` module doc has the figures).
    pub const DEFAULT: RoadmapParams = RoadmapParams {
        samples: 2000,
        neighbours: 16,
        margin: 0.1,
        fit: 16,
        exact_radius: 0.2,
        k_floor: 0.05,
        k_cap: 100.0,
        tikhonov: 1e-4,
        circulation: 0.0,
    };
}

/// `[roadmap]`: the samples, neighbours, gain-box and circulation axes,
/// and the rest.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    pub samples: Vec<usize>,
    pub neighbours: Vec<usize>,
    pub k_floor: Vec<f64>,
    pub k_cap: Vec<f64>,
    pub circulation: Vec<f64>,
    pub base: RoadmapParams,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Raw {
    samples: Vec<i64>,
    neighbours: Vec<i64>,
    k_floor: Vec<f64>,
    k_cap: Vec<f64>,
    circulation: Vec<f64>,
    margin: f64,
    fit: i64,
    exact_radius: f64,
    tikhonov: f64,
}

impl Default for Raw {
    fn default() -> Self {
        let d = RoadmapParams::DEFAULT;
        Raw {
            samples: vec![d.samples as i64],
            neighbours: vec![d.neighbours as i64],
            k_floor: vec![d.k_floor],
            k_cap: vec![d.k_cap],
            circulation: vec![d.circulation],
            margin: d.margin,
            fit: d.fit as i64,
            exact_radius: d.exact_radius,
            tikhonov: d.tikhonov,
        }
    }
}

/// At most this many samples or neighbours: the graph's edges must be
/// countable; the memory check then refuses what a host cannot hold.
const MAX_SAMPLES: usize = 50_000_000;

/// N is `roadmap_samples`, not `samples`: that column is the `[hapf]`
/// configuration's, and a roadmap row belongs to no HAPF configuration.
const COLUMNS: [Column; 5] = [
    Column { name: "roadmap_samples", kind: ColumnKind::Own, count: true },
    Column { name: "neighbours", kind: ColumnKind::Own, count: true },
    K_FLOOR,
    K_CAP,
    CIRCULATION,
];

pub struct Spec;

impl MethodSpec for Spec {
    type Settings = RoadmapParams;
    type Section = Section;
    type Raw = Raw;
    const INFO: MethodInfo = MethodInfo {
        name: "roadmap",
        display: "roadmap",
        summary: "beyond the thesis: a critic by Bellman backups on the training samples (k-NN graph, Dijkstra from the goal), ceiling's safe projection",
        color: (23, 190, 207),
        dash: Some((8, 3)),
        baseline: false,
        optimum: false,
        reference: false,
        anytime: false,
        seeded: true,
        start_indexed: false,
        group: Group::Alone,
        role: Some(Role::Learned),
    };
    const SECTION: Option<&'static str> = Some("roadmap");
    const COLUMNS: &'static [Column] = &COLUMNS;

    fn validate(r: &Raw, ctx: &SectionContext) -> Result<Section, InputError> {
        let c = &ctx.check;
        let samples = c.counts("[roadmap].samples", &r.samples)?;
        let neighbours = c.counts("[roadmap].neighbours", &r.neighbours)?;
        for (field, v) in [("[roadmap].samples", &samples), ("[roadmap].neighbours", &neighbours)] {
            if let Some(n) = v.iter().find(|n| **n == 0 || **n > MAX_SAMPLES) {
                return Err(c.err(field, format!("must be between 1 and {MAX_SAMPLES}, got {n}")));
            }
        }
        let (k_floor, k_cap) = gain_box_axes(ctx, "roadmap", &r.k_floor, &r.k_cap)?;
        let fit = c.count("[roadmap].fit", r.fit)?;
        if fit < 3 {
            return Err(c.err("[roadmap].fit", format!("the local linear fit of ∇V needs at least 3 samples, got {fit}")));
        }
        let circulation = circulations(ctx, "[roadmap].circulation", &r.circulation)?;
        let base = RoadmapParams {
            samples: samples[0],
            neighbours: neighbours[0],
            margin: c.nonnegative("[roadmap].margin", r.margin)?,
            fit,
            exact_radius: c.nonnegative("[roadmap].exact_radius", r.exact_radius)?,
            k_floor: k_floor[0],
            k_cap: k_cap[0],
            tikhonov: c.positive("[roadmap].tikhonov", r.tikhonov)?,
            circulation: circulation[0],
        };
        Ok(Section { samples, neighbours, k_floor, k_cap, circulation, base })
    }

    fn values(s: &RoadmapParams) -> Vec<f64> {
        vec![s.samples as f64, s.neighbours as f64, s.k_floor, s.k_cap, s.circulation]
    }

    /// N x k x ε x K x W, per seed (the samples are drawn). The label names
    /// an axis only when it is swept, so that one configuration is plain
    /// `roadmap`.
    fn plans(s: &Sections, _: &[Method]) -> Vec<(String, RoadmapParams)> {
        let r = &s.roadmap;
        let mut out = Vec::new();
        for &samples in &r.samples {
            for &neighbours in &r.neighbours {
                for &k_floor in &r.k_floor {
                    for &k_cap in &r.k_cap {
                        for &circulation in &r.circulation {
                            let mut label = String::from("roadmap");
                            let mut part = |swept: bool, name: &str, v: f64| {
                                if swept {
                                    label.push_str(&format!("_{name}{}", super::num(v)));
                                }
                            };
                            part(r.samples.len() > 1, "n", samples as f64);
                            part(r.neighbours.len() > 1, "k", neighbours as f64);
                            part(r.k_floor.len() > 1, "kf", k_floor);
                            part(r.k_cap.len() > 1, "kc", k_cap);
                            part(r.circulation.len() > 1, "w", circulation);
                            out.push((label, RoadmapParams { samples, neighbours, k_floor, k_cap, circulation, ..r.base }));
                        }
                    }
                }
            }
        }
        out
    }

    /// The map, then the graph (`algorithms/src/baselines/roadmap_graph.rs`,
    /// as PRM*'s: 88 bytes a point and 33 an edge candidate, k each way),
    /// then the rollouts: a gradient is one k-nearest query, `fit` segment
    /// checks and a 3 x 3 solve, about 40 µs a step at fit 16.
    fn phases(job: &JobSizes, s: &RoadmapParams) -> Vec<Phase> {
        let n = s.samples as f64 + 1.0;
        let k = s.neighbours as f64;
        let critic = n * (88.0 + 2.0 * k * 33.0);
        let graph = Phase {
            what: format!("a roadmap critic on {} samples, {} neighbours", s.samples, s.neighbours),
            field: "[roadmap].samples",
            bytes: critic + phases::map_retained(job),
            seconds: n * k * 7e-6,
        };
        // The rollouts keep the critic; the larger part names the field.
        let mut roll = phases::rollouts(job, 0, 0.0, "starts");
        if critic > roll.bytes {
            roll.field = "[roadmap].samples";
        }
        roll.bytes += critic;
        roll.seconds += job.starts as f64 * s.fit as f64 * 2e-3;
        vec![phases::map_build(job), graph, roll]
    }
}
