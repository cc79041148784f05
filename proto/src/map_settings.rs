//! The harmonic map's settings and the field's speed factor τ: the
//! `[map]` section of a sweep file (DESIGN.md sections 2 and 16), as a job
//! carries it. A module of its own below `job` and `resources`, which both
//! read it (the resource estimate counts panels the way the rule cuts them).

use crate::workspace::{Obstacle, Workspace};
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
    /// How disk obstacles enter the map: exact circles with Fourier
    /// series, or circumscribed polygons of panels.
    pub disks: DiskRule,
}

/// `[map].disks` (DESIGN.md section 16, "The map at scale").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DiskRule {
    /// Each disk is its exact circle, carrying the series
    /// Re Σ_{n=1..p} α_n (r / (z - c))^n of each component of q, its order
    /// p from the gap to its nearest neighbour (worker module
    /// `harmonic_map/disk_series.rs`).
    Series,
    /// Each disk is the circumscribed polygon of panels that `panels` cuts.
    Panels,
}

impl DiskRule {
    /// The sweep file's word for it (`[map] disks`).
    pub fn name(self) -> &'static str {
        match self {
            DiskRule::Series => "series",
            DiskRule::Panels => "panels",
        }
    }

    /// The rule a `[map] disks` word names.
    pub fn parse(word: &str) -> Option<DiskRule> {
        [DiskRule::Series, DiskRule::Panels].into_iter().find(|t| t.name() == word)
    }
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
    /// The map `plan`, `run`, `probe` and Python's `HarmonicMap` build when
    /// `[map]` says nothing (issue 28): panels sized by the local feature
    /// size, at most L = perimeter / 800 (0.05 m on the thesis square) and
    /// fraction 0.5 of the distance to the nearest other boundary; disks as
    /// exact circles with Fourier series; the solver by size (dense LU up
    /// to [`MapParams::DENSE_LIMIT`] panel unknowns, GMRES beyond); and the
    /// scaled τ (the thesis's τ stalls the field on crowded maps).
    /// experiments/thesis.toml pins the thesis's map instead: uniform
    /// panels, disks as panels, dense LU, `tau = "thesis"`.
    pub const DEFAULT: MapParams = MapParams {
        boundary_panels: 800,
        panels: PanelRule::Feature,
        feature_fraction: 0.5,
        solver: MapSolver::Auto,
        tau: Tau::Scaled,
        disks: DiskRule::Series,
    };

    /// `solver = "auto"` solves by dense LU up to this many unknowns N + M
    /// (panels and obstacles), by GMRES beyond. At 3000 the dense build is
    /// about 1.5 s and 144 MB (2 copies of the matrix), and GMRES is slower
    /// below that on this 2-core machine (DESIGN.md section 16).
    pub const DENSE_LIMIT: usize = 3000;

    /// Most panels a map may have (the iterative solve needs about 5 kB
    /// each): the worker refuses more.
    pub const MAX_PANELS: usize = 1_000_000;

    /// Uniform panels on every boundary, disks included (their
    /// circumscribed polygons), `boundary_panels` on the outer boundary:
    /// the map before feature-sized panels and disk series (the solver
    /// and τ stay the default's).
    pub const fn uniform(boundary_panels: usize) -> MapParams {
        MapParams { boundary_panels, panels: PanelRule::Uniform, disks: DiskRule::Panels, ..MapParams::DEFAULT }
    }
}

/// ε of the disk series' order rule: the coefficients' decay target.
pub const SERIES_ORDER_TOLERANCE: f64 = 1e-11;
/// Fewest terms a disk's series gets.
pub const MIN_SERIES_ORDER: usize = 8;
/// Most terms a disk's series gets (2049 collocation points).
pub const MAX_SERIES_ORDER: usize = 1024;

/// The order p of obstacle k's series under `disks = "series"` (None when
/// it is not a disk): p = ⌈ln ε / ln ρ⌉ for ε = [`SERIES_ORDER_TOLERANCE`],
/// within [[`MIN_SERIES_ORDER`], [`MAX_SERIES_ORDER`]], ρ the largest ratio
/// x / r_k over every other boundary of the limit point x inside the disk:
/// for a disk of radius r_j at centre distance d,
/// x = (B - √(B² - 4r_k²))/2 with B = (d² + r_k² - r_j²)/d; for a wall
/// (polygon or outer boundary) at gap g, x = h - √(h² - r_k²), h = r_k + g
/// (worker module `harmonic_map/disk_series.rs` says why).
pub fn disk_series_order(ws: &Workspace, k: usize) -> Option<usize> {
    let Obstacle::Disk { center: c, radius: r } = ws.obstacles[k] else {
        return None;
    };
    let wall = |gap: f64| {
        let h = r + gap.max(0.0);
        r * r / (h + (h * h - r * r).max(0.0).sqrt())
    };
    let mut rho = wall(crate::geometry::distance_to_polygon_boundary(c, &ws.boundary) - r) / r;
    for (j, o) in ws.obstacles.iter().enumerate() {
        if j == k {
            continue;
        }
        let x = match o {
            Obstacle::Polygon { .. } => wall(o.signed_distance(c) - r),
            Obstacle::Disk { center, radius: rj } => {
                let d = crate::geometry::dist(c, *center);
                let b = (d * d + r * r - rj * rj) / d;
                // The small root of x² - Bx + r² = 0 without cancellation:
                // the roots' product is r².
                2.0 * r * r / (b + (b * b - 4.0 * r * r).max(0.0).sqrt())
            }
        };
        rho = rho.max(x / r);
    }
    Some(if !(rho > 0.0) {
        MIN_SERIES_ORDER
    } else if rho >= 1.0 {
        MAX_SERIES_ORDER
    } else {
        ((SERIES_ORDER_TOLERANCE.ln() / rho.ln()).ceil() as usize).clamp(MIN_SERIES_ORDER, MAX_SERIES_ORDER)
    })
}
