//! `optimal`: the yardstick of every gap (DESIGN.md sections 9 and 16).
//! Under J, fast marching on the eikonal equation of the common
//! functional; under path length, by default, the exact shortest path on
//! the visibility graph, with fast marching as an opt-in cross-check
//! (`solver = "fast_marching"`). It has no seed: one job per cost
//! configuration.

use super::{Column, Group, Method, MethodInfo, MethodSpec, SectionContext, Sections};
use crate::error::InputError;
use crate::resources::phases::{self, JobSizes, Phase};
use serde::{Deserialize, Serialize};

/// Fast-marching settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OptimalParams {
    /// Grid spacing [m].
    pub resolution: f64,
    /// Also solve at twice the spacing and extrapolate T to spacing 0.
    pub extrapolate: bool,
    /// Which solver runs (`[optimal] solver`).
    pub solver: OptimalSolver,
}

/// `[optimal] solver`: `"auto"` (the default: the exact visibility-graph
/// shortest path under `objective = ["length"]`, fast marching under J,
/// for which no exact solver exists) or `"fast_marching"` under either
/// (under length, the cross-check of the exact value and its grid error).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum OptimalSolver {
    #[default]
    Auto,
    FastMarching,
}

impl OptimalParams {
    /// 0.01 m, extrapolated from 0.01 and 0.02 m.
    pub const DEFAULT: OptimalParams = OptimalParams { resolution: 0.01, extrapolate: true, solver: OptimalSolver::Auto };

    /// Whether the exact solver runs: under length, unless fast marching
    /// is asked for.
    pub fn exact(&self, objective: crate::objective::Objective) -> bool {
        objective == crate::objective::Objective::Length && self.solver == OptimalSolver::Auto
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Raw {
    resolution: f64,
    extrapolate: bool,
    solver: String,
}

impl Default for Raw {
    fn default() -> Self {
        Raw { resolution: OptimalParams::DEFAULT.resolution, extrapolate: OptimalParams::DEFAULT.extrapolate, solver: "auto".into() }
    }
}

pub struct Spec;

impl MethodSpec for Spec {
    type Settings = OptimalParams;
    type Section = OptimalParams;
    type Raw = Raw;
    const INFO: MethodInfo = MethodInfo {
        name: "optimal",
        display: "optimal",
        summary: "fast marching on the eikonal equation of the same functional: the yardstick of every gap",
        color: (148, 103, 189),
        dash: None,
        baseline: true,
        optimum: true,
        reference: false,
        anytime: false,
        seeded: false,
        start_indexed: false,
        group: Group::Alone,
        role: None,
    };
    const SECTION: Option<&'static str> = Some("optimal");
    const COLUMNS: &'static [Column] = &[];

    fn validate(raw: &Raw, ctx: &SectionContext) -> Result<OptimalParams, InputError> {
        let solver = match raw.solver.as_str() {
            "auto" => OptimalSolver::Auto,
            "fast_marching" => OptimalSolver::FastMarching,
            other => return Err(ctx.check.err("[optimal].solver", format!("unknown solver `{other}`; known: \"auto\", \"fast_marching\""))),
        };
        let o = OptimalParams { resolution: ctx.check.positive("[optimal].resolution", raw.resolution)?, extrapolate: raw.extrapolate, solver };
        super::check_grid(ctx, Method::Optimal, "[optimal].resolution", o.resolution)?;
        Ok(o)
    }

    fn values(_: &OptimalParams) -> Vec<f64> {
        vec![]
    }

    fn plans(s: &Sections, _: &[Method]) -> Vec<(String, OptimalParams)> {
        vec![(String::new(), s.optimal)]
    }

    fn phases(job: &JobSizes, o: &OptimalParams) -> Vec<Phase> {
        if o.exact(job.objective) {
            return vec![phases::visibility_graph(job)];
        }
        vec![phases::fast_marching(job, o.resolution, o.extrapolate)]
    }
}
