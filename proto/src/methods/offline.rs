//! `offline`: offline policy iteration on an RBF value function (thesis
//! Algorithm 2, DESIGN.md sections 5-6), trained on the `[hapf]` section.
//! It shares its jobs with `online` (the thesis group), so that `online`
//! can start from its weights without training twice.

use super::hapf::{hapf_values, HapfParams, Section as HapfSection, HAPF_COLUMNS};
use super::online::thesis_configurations;
use super::{Column, Group, Role, Method, MethodInfo, MethodSpec, SectionContext, Sections};
use crate::error::InputError;
use crate::resources::phases::{self, JobSizes, Phase};

pub struct Spec;

impl MethodSpec for Spec {
    type Settings = HapfParams;
    type Section = ();
    type Raw = ();
    const INFO: MethodInfo = MethodInfo {
        name: "offline",
        display: "offline",
        summary: "offline policy iteration on an RBF value function (thesis Algorithm 2)",
        color: (255, 127, 14),
        dash: Some((9, 5)),
        baseline: false,
        optimum: false,
        reference: false,
        anytime: false,
        seeded: true,
        start_indexed: false,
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
