//! `prm_star`: PRM* (Karaman & Frazzoli, IJRR 2011), a multi-query
//! baseline: milestones drawn uniformly in the free space, each connected
//! to its k = e(1 + 1/d)·log n nearest (d = 2) along segments the
//! workspace's validity checker accepts, edges costed by the common
//! functional (DESIGN.md sections 8, 15). One roadmap per cost
//! configuration and seed answers every start of the job: the fair
//! sampling-based peer of the HAPF policies, which also serve every start
//! after one training. The peer is OMPL's PRMstar.

use super::{Column, ColumnKind, Group, Method, MethodInfo, MethodSpec, SectionContext, Sections};
use crate::error::InputError;
use crate::resources::phases::{JobSizes, Phase};
use serde::{Deserialize, Serialize};

/// PRM* settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PrmParams {
    /// Milestones of the roadmap: its budget (OMPL's PRMstar grows until a
    /// time limit; a milestone budget keeps rows machine-independent).
    pub milestones: usize,
}

impl PrmParams {
    /// 20,000 milestones: RRT*'s default budget, so that both sampling
    /// baselines draw as many points (OMPL's PRMstar reaches (−4, 0) at
    /// 54.87 there, J* = 54.78).
    pub const DEFAULT: PrmParams = PrmParams { milestones: 20_000 };
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Raw {
    milestones: Vec<i64>,
}

impl Default for Raw {
    fn default() -> Self {
        Raw { milestones: vec![PrmParams::DEFAULT.milestones as i64] }
    }
}

/// `[prm_star]`: the milestones axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    pub milestones: Vec<usize>,
}

/// At most this many milestones: the roadmap's edges (k ≈ 2e·ln n each)
/// must fit a worker; the memory check refuses what a host cannot hold.
const MAX_MILESTONES: usize = 50_000_000;

pub struct Spec;

impl MethodSpec for Spec {
    type Settings = PrmParams;
    type Section = Section;
    type Raw = Raw;
    const INFO: MethodInfo = MethodInfo {
        name: "prm_star",
        display: "PRM*",
        summary: "PRM* (multi-query: one roadmap per seed answers every start), under the same functional",
        color: (188, 189, 34),
        dash: Some((4, 2)),
        baseline: true,
        optimum: false,
        reference: false,
        anytime: false,
        seeded: true,
        start_indexed: false,
        group: Group::Alone,
        role: None,
    };
    const SECTION: Option<&'static str> = Some("prm_star");
    const COLUMNS: &'static [Column] = &[Column { name: "milestones", kind: ColumnKind::Own, count: true }];

    fn validate(raw: &Raw, ctx: &SectionContext) -> Result<Section, InputError> {
        let milestones = ctx.check.counts("[prm_star].milestones", &raw.milestones)?;
        if let Some(n) = milestones.iter().find(|n| **n > MAX_MILESTONES) {
            return Err(ctx.check.err("[prm_star].milestones", format!("{n} is more than the {MAX_MILESTONES} milestones a roadmap may have")));
        }
        Ok(Section { milestones })
    }

    fn values(s: &PrmParams) -> Vec<f64> {
        vec![s.milestones as f64]
    }

    fn plans(s: &Sections, _: &[Method]) -> Vec<(String, PrmParams)> {
        let many = s.prm_star.milestones.len() > 1;
        s.prm_star.milestones.iter().map(|&milestones| (if many { format!("prm_m{milestones}") } else { String::new() }, PrmParams { milestones })).collect()
    }

    /// The roadmap (`algorithms/src/baselines/roadmap_graph.rs`): 88 bytes a
    /// point (its position, Dijkstra state, heap entry and the bucket
    /// grid's copy) and 33 an edge candidate, about k(n) = e(1 + 1/2)·ln n
    /// candidates a milestone each way (41 a milestone at 20,000, measured:
    /// 27 MB in all). Time: 2.2 s at 20,000 milestones under load, about
    /// n·k a node's candidate check; a query is tens of microseconds.
    fn phases(job: &JobSizes, s: &PrmParams) -> Vec<Phase> {
        let n = s.milestones as f64 + job.starts as f64 + 1.0;
        let k = std::f64::consts::E * 1.5 * n.max(2.0).ln();
        vec![Phase {
            what: format!("a PRM* roadmap of {} milestones", s.milestones),
            field: "[prm_star].milestones",
            bytes: n * (88.0 + 2.0 * k * 33.0),
            seconds: n * k * 7e-6,
        }]
    }
}
