//! The harmonic map's settings and the field's speed factor τ: the
//! `[map]` section of a sweep file (DESIGN.md sections 2 and 16), as a job
//! carries it. A module of its own below `job` and `resources`, which both
//! read it (the resource estimate counts panels the way the rule cuts them).

use serde::{Deserialize, Serialize};

/// The harmonic map's discretisation, and the speed factor τ of the field
/// on it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MapParams {
    /// Panels on the outer boundary; obstacles get panels of the same length.
    pub boundary_panels: usize,
    /// How panels are sized: by the local feature size, or uniformly.
    pub panels: PanelRule,
    /// Under [`PanelRule::Feature`], a panel is at most this fraction of its
    /// distance to the nearest other boundary, in (0, 1].
    pub feature_fraction: f64,
    /// Dense LU, GMRES with a treecode product, or by size.
    pub solver: MapSolver,
    /// Which τ multiplies the field's columns (DESIGN.md section 16).
    pub tau: Tau,
}

/// `[map].panels` (DESIGN.md section 16, "The map at scale").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum PanelRule {
    /// Length ≤ min(S / boundary_panels, feature_fraction × distance to the
    /// nearest other boundary), corners graded.
    Feature,
    /// Length S / boundary_panels on every boundary, corners graded.
    Uniform,
}

/// `[map].solver`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum MapSolver {
    /// Dense below the size the worker's map module states, else iterative.
    Auto,
    Dense,
    Iterative,
}

/// The scalar τ(p) ≥ 0 that multiplies every column of the field g(p)
/// (thesis eq. 3.3; DESIGN.md sections 4 and 16). τ is a common positive
/// factor, so it changes the field's speed and not its direction; safety
/// (docs/tau_scaled.md) holds for either choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Tau {
    /// τ = Π_{i=0..M} tanh |f − V_i|², the thesis's (eq. 3.3): an absolute
    /// scale of 1 in the plane, so it underflows when many images lie
    /// closer than 1 to each other.
    Thesis,
    /// τ = (1 + |f|²)^{3/2} Π_i tanh(|f − V_i|² / s_i²) with
    /// s_i = min(1, δ_i / 2), δ_i the distance from V_i to the nearest
    /// other image: each factor is about 1 away from its own image, and the
    /// far-field factor undoes the |f|⁻³ decay of the speed near the outer
    /// boundary.
    Scaled,
}

impl Tau {
    /// The sweep file's word for it (`[map] tau`).
    pub fn name(self) -> &'static str {
        match self {
            Tau::Thesis => "thesis",
            Tau::Scaled => "scaled",
        }
    }

    /// The rule a `[map] tau` word names.
    pub fn parse(word: &str) -> Option<Tau> {
        [Tau::Thesis, Tau::Scaled].into_iter().find(|t| t.name() == word)
    }
}

impl MapParams {
    /// 800 uniform panels on the outer boundary (0.05 m on the thesis
    /// square), dense LU, and the scaled τ (issue 28: the thesis's τ stalls
    /// the field on crowded maps; experiments/thesis.toml pins
    /// `tau = "thesis"`).
    pub const DEFAULT: MapParams = MapParams {
        boundary_panels: 800,
        // Feature panels and GMRES are opt-in for now: under them two
        // workspace tests (probe byte-identity, circulation near a
        // puncture of the cluttered room) did not pass in time.
        panels: PanelRule::Uniform,
        feature_fraction: 0.5,
        solver: MapSolver::Dense,
        tau: Tau::Scaled,
    };

    /// `solver = "auto"` solves by dense LU up to this many unknowns N + M
    /// (panels and obstacles), by GMRES beyond. At 3000 the dense build is
    /// about 1.5 s and 144 MB (2 copies of the matrix), and GMRES is slower
    /// below that on this 2-core machine (DESIGN.md section 16).
    pub const DENSE_LIMIT: usize = 3000;

    /// Most panels a map may have (the iterative solve needs about 5 kB
    /// each): the worker refuses more.
    pub const MAX_PANELS: usize = 1_000_000;

    /// Uniform panels, `boundary_panels` on the outer boundary, solver by
    /// size: the rule before feature-sized panels.
    pub const fn uniform(boundary_panels: usize) -> MapParams {
        MapParams { boundary_panels, panels: PanelRule::Uniform, ..MapParams::DEFAULT }
    }
}
