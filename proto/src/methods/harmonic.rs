//! `harmonic`: the untrained harmonic controller k = α(p)·1 (thesis
//! chapter 4, DESIGN.md section 4), the policy every training starts from.
//! It depends on none of the HAPF axes (W ≡ 0 at k = α·1, whatever γ), so
//! it runs once per cost configuration and seed, and the report shows it
//! beside every HAPF configuration.

use super::{Column, Group, Role, MethodInfo, MethodSpec, Sections, SectionContext};
use crate::error::InputError;
use crate::resources::phases::{self, JobSizes, Phase};
use serde::{Deserialize, Serialize};

/// It has no settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Settings;

pub struct Spec;

impl MethodSpec for Spec {
    type Settings = Settings;
    type Section = ();
    type Raw = ();
    const INFO: MethodInfo = MethodInfo {
        name: "harmonic",
        display: "harmonic",
        summary: "the untrained harmonic controller k = α(p)·1, the policy training starts from",
        color: (31, 119, 180),
        dash: Some((3, 3)),
        baseline: false,
        optimum: false,
        reference: false,
        anytime: false,
        seeded: true,
        start_indexed: false,
        group: Group::Alone,
        role: Some(Role::Untrained),
    };
    const SECTION: Option<&'static str> = None;
    const COLUMNS: &'static [Column] = &[];

    fn validate(_: &(), _: &SectionContext) -> Result<(), InputError> {
        Ok(())
    }

    fn values(_: &Settings) -> Vec<f64> {
        vec![]
    }

    fn plans(_: &Sections, _: &[super::Method]) -> Vec<(String, Settings)> {
        vec![(String::new(), Settings)]
    }

    fn phases(job: &JobSizes, _: &Settings) -> Vec<Phase> {
        vec![phases::map_build(job), phases::rollouts(job, 0, 0.0, "starts")]
    }
}
