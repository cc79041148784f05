//! `offline`: offline policy iteration on an RBF value function (thesis
//! Algorithm 2, DESIGN.md sections 5-6), trained on the `[hapf]` section.
//! It shares its jobs with `online` (the thesis group), so that `online`
//! can start from its weights without training twice.

use super::hapf::{HapfParams, Section as HapfSection};
use super::{Column, ColumnKind, Group, Role, Method, MethodInfo, MethodSpec, SectionContext, Sections};
use crate::error::InputError;
use crate::resources::phases::{self, JobSizes, Phase};

/// The HAPF columns of a configuration: G, λ, γ, N.
pub const HAPF_COLUMNS: [Column; 4] = [
    Column { name: "grid", kind: ColumnKind::Hapf },
    Column { name: "overlap", kind: ColumnKind::Hapf },
    Column { name: "gamma", kind: ColumnKind::Hapf },
    Column { name: "samples", kind: ColumnKind::Hapf },
];

/// The values of [`HAPF_COLUMNS`].
pub fn hapf_values(h: &HapfParams) -> Vec<f64> {
    vec![h.grid as f64, h.overlap, h.gamma, h.samples as f64]
}

/// The thesis group's configurations: every `[hapf]` combination, times
/// the learning rates when `online` is requested (it runs in the same
/// job), with their labels. `offline` and `online` both expand from this,
/// so their plans carry equal labels and share jobs.
pub fn thesis_configurations(s: &Sections, requested: &[Method]) -> Vec<(String, HapfParams, super::online::LawParams)> {
    let rates: Vec<Option<f64>> =
        if requested.contains(&Method::Online) { s.online.learning_rate.iter().map(|a| Some(*a)).collect() } else { vec![None] };
    let mut out = Vec::new();
    for h in s.hapf.configurations() {
        for rate in &rates {
            let law = super::online::LawParams { learning_rate: rate.unwrap_or(s.online.base.learning_rate), ..s.online.base };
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
    type Settings = HapfParams;
    type Section = ();
    type Raw = ();
    const INFO: MethodInfo = MethodInfo {
        name: "offline",
        summary: "offline policy iteration on an RBF value function (thesis Algorithm 2)",
        color: (255, 127, 14),
        dash: Some((9, 5)),
        baseline: false,
        optimum: false,
        reference: false,
        seeded: true,
        group: Group::Thesis,
        role: Some(Role::Learned),
    };
    const SECTION: Option<&'static str> = None;
    const COLUMNS: &'static [Column] = &HAPF_COLUMNS;

    fn validate(_: &(), ctx: &SectionContext) -> Result<(), InputError> {
        HapfSection::check_samples_cover_the_basis(ctx.hapf, ctx, Method::Offline)
    }

    fn values(h: &HapfParams) -> Vec<f64> {
        hapf_values(h)
    }

    fn plans(s: &Sections, requested: &[Method]) -> Vec<(String, HapfParams)> {
        thesis_configurations(s, requested).into_iter().map(|(label, h, _)| (label, h)).collect()
    }

    fn phases(job: &JobSizes, h: &HapfParams) -> Vec<Phase> {
        vec![phases::map_build(job), phases::training(job, h), phases::rollouts(job, h.grid, 0.0, "starts")]
    }
}
