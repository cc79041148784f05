//! The objective a sweep's rows are scored by (DESIGN.md section 16).

use serde::{Deserialize, Serialize};

/// What a sweep's rows are scored by, and what each planner optimises
/// (DESIGN.md section 16, "Objectives"): one objective per sweep.
/// - `Quadratic`: §8's J = ∫ (β|p − p0|² + ρ|u|²) dt with |u| ≤ ū (the
///   default, and the thesis's);
/// - `Length`: the path's Euclidean length in metres, whatever ū (ū only
///   scales the time).
///
/// The thesis's own methods (harmonic, offline, online, energy) keep J as
/// their training cost under either; their rows are scored under this.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Objective {
    #[default]
    Quadratic,
    Length,
}

impl Objective {
    pub const ALL: [Objective; 2] = [Objective::Quadratic, Objective::Length];

    /// The name in a sweep file and in runs.csv's `objective` column.
    pub fn name(self) -> &'static str {
        match self {
            Objective::Quadratic => "quadratic",
            Objective::Length => "length",
        }
    }

    pub fn parse(s: &str) -> Option<Objective> {
        Objective::ALL.into_iter().find(|o| o.name() == s)
    }

    /// `"quadratic", "length"`: the names, for error messages.
    pub fn known_names() -> String {
        Objective::ALL.map(|o| format!("\"{}\"", o.name())).join(", ")
    }

    /// What plot titles and report headings call the cost under it.
    pub fn short(self) -> &'static str {
        match self {
            Objective::Quadratic => "cost J",
            Objective::Length => "cost = path length",
        }
    }

    /// The cost axis of a plot.
    pub fn axis(self) -> &'static str {
        match self {
            Objective::Quadratic => "cost J_path",
            Objective::Length => "cost = path length [m]",
        }
    }

    /// What `cost` means under it, for reports and the OMPL export.
    pub fn describe(self) -> &'static str {
        match self {
            Objective::Quadratic => "J = ∫ (β|p − p0|² + ρ|u|²) dt, |u| ≤ ū (DESIGN.md section 8)",
            Objective::Length => "path length [m]",
        }
    }
}
