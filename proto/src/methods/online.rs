//! `online`: the online adaptive law along one trajectory (thesis chapter
//! 4, DESIGN.md section 7), on the `[hapf]` basis, with its own `[online]`
//! section. It shares its jobs with `offline` (the thesis group).

use super::hapf::{hapf_values, HapfParams, HAPF_COLUMNS};
use super::{Column, ColumnKind, Group, Method, MethodInfo, MethodSpec, SectionContext, Sections};
use crate::error::InputError;
use crate::resources::phases::{self, JobSizes, Phase};
use serde::{Deserialize, Serialize};

/// Where the online weights ŵ start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum OnlineInit {
    Zero,
    Offline,
}

/// The online adaptive law's settings (DESIGN.md section 7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LawParams {
    /// a in ẇ = -a σ e / (σᵀσ + 1)².
    pub learning_rate: f64,
    /// c in the width formula, 2 online by default.
    pub width_factor: f64,
    pub init: OnlineInit,
}

impl LawParams {
    /// a = 10, the 2 ln λ width, ŵ starting at zero (DESIGN.md section 7).
    pub const DEFAULT: LawParams = LawParams { learning_rate: 10.0, width_factor: 2.0, init: OnlineInit::Zero };
}

/// What an `online` job carries: the HAPF configuration (its basis grid
/// and overlap, and the offline training when it starts from the offline
/// weights) and the law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    pub hapf: HapfParams,
    pub law: LawParams,
}

/// `[online]`: the learning-rate axis, and the rest.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    pub learning_rate: Vec<f64>,
    pub base: LawParams,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Raw {
    learning_rate: Vec<f64>,
    width_factor: f64,
    init: String,
}

impl Default for Raw {
    fn default() -> Self {
        let d = LawParams::DEFAULT;
        Raw { learning_rate: vec![d.learning_rate], width_factor: d.width_factor, init: "zero".into() }
    }
}

const COLUMNS: [Column; 5] = [HAPF_COLUMNS[0], HAPF_COLUMNS[1], HAPF_COLUMNS[2], HAPF_COLUMNS[3], Column { name: "learning_rate", kind: ColumnKind::Hapf, count: false }];

/// The thesis group's configurations: every `[hapf]` combination, times
/// the learning rates when `online` is requested (it runs in the same
/// job), with their labels. `offline` and `online` both expand from this,
/// so their plans carry equal labels and share jobs.
pub fn thesis_configurations(s: &Sections, requested: &[Method]) -> Vec<(String, HapfParams, LawParams)> {
    let rates: Vec<Option<f64>> =
        if requested.contains(&Method::Online) { s.online.learning_rate.iter().map(|a| Some(*a)).collect() } else { vec![None] };
    let mut out = Vec::new();
    for h in s.hapf.configurations() {
        for rate in &rates {
            let law = LawParams { learning_rate: rate.unwrap_or(s.online.base.learning_rate), ..s.online.base };
            let mut label = h.label();
            if let Some(a) = rate {
                label.push_str(&format!("_a{}", super::num(*a)));
            }
            out.push((label, h, law));
        }
    }
    out
}

pub struct Spec;

impl MethodSpec for Spec {
    type Settings = Settings;
    type Section = Section;
    type Raw = Raw;
    const INFO: MethodInfo = MethodInfo {
        name: "online",
        display: "online",
        summary: "the online adaptive law along one trajectory (thesis chapter 4)",
        color: (44, 160, 44),
        dash: None,
        baseline: false,
        optimum: false,
        reference: false,
        anytime: false,
        seeded: true,
        start_indexed: false,
        group: Group::Thesis,
        role: None,
    };
    const SECTION: Option<&'static str> = Some("online");
    const COLUMNS: &'static [Column] = &COLUMNS;

    fn validate(raw: &Raw, ctx: &SectionContext) -> Result<Section, InputError> {
        let c = &ctx.check;
        let learning_rate = c.positives("[online].learning_rate", &raw.learning_rate)?;
        let init = match raw.init.as_str() {
            "zero" => OnlineInit::Zero,
            "offline" => OnlineInit::Offline,
            s => return Err(c.err("[online].init", format!("unknown init `{s}`; known: zero, offline"))),
        };
        let base = LawParams { learning_rate: learning_rate[0], width_factor: c.positive("[online].width_factor", raw.width_factor)?, init };
        Ok(Section { learning_rate, base })
    }

    fn values(s: &Settings) -> Vec<f64> {
        let mut v = hapf_values(&s.hapf);
        v.push(s.law.learning_rate);
        v
    }

    fn plans(s: &Sections, requested: &[Method]) -> Vec<(String, Settings)> {
        thesis_configurations(s, requested).into_iter().map(|(label, hapf, law)| (label, Settings { hapf, law })).collect()
    }

    fn phases(job: &JobSizes, s: &Settings) -> Vec<Phase> {
        let l = (s.hapf.grid as f64).powi(2);
        let mut out = vec![phases::map_build(job), phases::rollouts(job, s.hapf.grid, l, "[hapf].grid")];
        if s.law.init == OnlineInit::Offline {
            out.push(phases::training(job, &s.hapf));
        }
        out
    }
}
