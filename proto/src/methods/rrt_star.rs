//! `rrt_star`: RRT* (Karaman & Frazzoli, IJRR 2011) with OMPL's defaults,
//! under the common functional (DESIGN.md section 9): the baseline the
//! report pairs every method against.

use super::{Column, Group, Method, MethodInfo, MethodSpec, SectionContext, Sections};
use crate::error::InputError;
use crate::resources::phases::{self, JobSizes, Phase};
use serde::{Deserialize, Serialize};

/// RRT* settings (OMPL defaults, DESIGN.md section 9).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RrtParams {
    pub iterations: usize,
    /// Optional wall-time budget [s]; the iteration budget always applies.
    /// Off by default, because a time budget makes rows machine-dependent.
    pub time_budget_s: Option<f64>,
    /// Steering range as a fraction of the workspace extent (OMPL: 0.2).
    pub range_factor: f64,
    pub goal_bias: f64,
    /// k_rrt = rewire_factor · 2^(d+1) e (1 + 1/d) (OMPL: 1.1).
    pub rewire_factor: f64,
}

impl RrtParams {
    /// 20,000 iterations and OMPL's defaults: range 0.2 x extent, goal bias 0.05, rewire factor 1.1.
    pub const DEFAULT: RrtParams =
        RrtParams { iterations: 20000, time_budget_s: None, range_factor: 0.2, goal_bias: 0.05, rewire_factor: 1.1 };
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Raw {
    iterations: i64,
    time_budget_s: Option<f64>,
    range_factor: f64,
    goal_bias: f64,
    rewire_factor: f64,
}

impl Default for Raw {
    fn default() -> Self {
        let d = RrtParams::DEFAULT;
        Raw { iterations: d.iterations as i64, time_budget_s: d.time_budget_s, range_factor: d.range_factor, goal_bias: d.goal_bias, rewire_factor: d.rewire_factor }
    }
}

pub struct Spec;

impl MethodSpec for Spec {
    type Settings = RrtParams;
    type Section = RrtParams;
    type Raw = Raw;
    const INFO: MethodInfo = MethodInfo {
        name: "rrt_star",
        display: "RRT*",
        summary: "RRT* with OMPL's defaults, under the same functional",
        color: (214, 39, 40),
        dash: None,
        baseline: true,
        optimum: false,
        reference: true,
        anytime: true,
        seeded: true,
        start_indexed: true,
        group: Group::Alone,
        role: None,
    };
    const SECTION: Option<&'static str> = Some("rrt_star");
    const COLUMNS: &'static [Column] = &[];

    fn validate(q: &Raw, ctx: &SectionContext) -> Result<RrtParams, InputError> {
        let c = &ctx.check;
        let goal_bias = q.goal_bias;
        if !(goal_bias.is_finite() && (0.0..1.0).contains(&goal_bias)) {
            return Err(c.err("[rrt_star].goal_bias", format!("must be in [0, 1), got {goal_bias}")));
        }
        Ok(RrtParams {
            iterations: c.count("[rrt_star].iterations", q.iterations)?,
            time_budget_s: match q.time_budget_s {
                Some(t) => Some(c.positive("[rrt_star].time_budget_s", t)?),
                None => None,
            },
            range_factor: c.positive("[rrt_star].range_factor", q.range_factor)?,
            goal_bias,
            rewire_factor: c.positive("[rrt_star].rewire_factor", q.rewire_factor)?,
        })
    }

    fn values(_: &RrtParams) -> Vec<f64> {
        vec![]
    }

    fn plans(s: &Sections, _: &[Method]) -> Vec<(String, RrtParams)> {
        vec![(String::new(), s.rrt_star)]
    }

    fn phases(job: &JobSizes, r: &RrtParams) -> Vec<Phase> {
        vec![phases::rrt_tree(job, r.iterations)]
    }
}
