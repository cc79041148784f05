//! `optimal`: fast marching on the eikonal equation of the common
//! functional (DESIGN.md section 9), the yardstick of every gap. It has no
//! seed: one job per cost configuration.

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
}

impl OptimalParams {
    /// 0.01 m, extrapolated from 0.01 and 0.02 m.
    pub const DEFAULT: OptimalParams = OptimalParams { resolution: 0.01, extrapolate: true };
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Raw {
    resolution: f64,
    extrapolate: bool,
}

impl Default for Raw {
    fn default() -> Self {
        Raw { resolution: OptimalParams::DEFAULT.resolution, extrapolate: OptimalParams::DEFAULT.extrapolate }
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
        let o = OptimalParams { resolution: ctx.check.positive("[optimal].resolution", raw.resolution)?, extrapolate: raw.extrapolate };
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
        vec![phases::fast_marching(job, o.resolution, o.extrapolate)]
    }
}
