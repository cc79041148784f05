//! The `[hapf]` section: the thesis's training configuration (the RBF grid,
//! its overlap, γ and the samples: DESIGN.md sections 5-6), shared by the
//! methods that train on it (`offline`, `online`, `energy`). It is no
//! method of its own; its axes multiply the jobs of those that use it.

use super::{num, Column, ColumnKind, Method, SweepContext};
use crate::error::InputError;
use serde::{Deserialize, Serialize};

/// How the offline training samples are drawn (DESIGN.md section 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Sampling {
    /// Uniform in W by rejection, a margin from every boundary (default).
    Uniform,
    /// The golden-angle set in the disk, mapped back through q⁻¹.
    Sunflower,
}

/// The HAPF axes and training settings for one configuration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HapfParams {
    /// G: the basis is a G x G grid of Gaussians.
    pub grid: usize,
    /// λ ∈ (0,1): overlap of neighbouring Gaussians.
    pub overlap: f64,
    /// γ: weight of the control cost W(k).
    pub gamma: f64,
    /// N: training samples.
    pub samples: usize,
    /// c in μ = sqrt(-Δ²/(c ln λ)); 4 offline by default.
    pub width_factor: f64,
    pub sampling: Sampling,
    /// Distance kept from every boundary by the samples [m].
    pub margin: f64,
    pub max_iterations: usize,
    /// Stop when max relative change of k over the samples is below this.
    pub tolerance: f64,
    /// Ridge factor: the ridge is ridge·‖X‖_F².
    pub ridge: f64,
}

impl HapfParams {
    /// The sweep file's defaults (DESIGN.md sections 5-6).
    pub const DEFAULT: HapfParams = HapfParams {
        grid: 15,
        overlap: 0.5,
        gamma: 1.0,
        samples: 2000,
        width_factor: 4.0,
        sampling: Sampling::Uniform,
        margin: 0.1,
        max_iterations: 15,
        tolerance: 1e-3,
        ridge: 1e-10,
    };

    /// "g15_l0.5_gam1_n2000": the configuration label of these axes.
    pub fn label(&self) -> String {
        format!("g{}_l{}_gam{}_n{}", self.grid, num(self.overlap), num(self.gamma), self.samples)
    }
}

/// The validated `[hapf]` section: the axes G, λ, γ, N as lists, and the
/// settings that are not axes (`base`, whose grid, overlap, γ and N are
/// the first values of the axes).
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    pub grid: Vec<usize>,
    pub overlap: Vec<f64>,
    pub gamma: Vec<f64>,
    pub samples: Vec<usize>,
    pub base: HapfParams,
}

impl Default for Section {
    fn default() -> Self {
        let d = HapfParams::DEFAULT;
        Section { grid: vec![d.grid], overlap: vec![d.overlap], gamma: vec![d.gamma], samples: vec![d.samples], base: d }
    }
}

impl Section {
    /// Every combination of the G, λ, γ and N axes, in axis order.
    pub fn configurations(&self) -> Vec<HapfParams> {
        let mut out = Vec::new();
        for &grid in &self.grid {
            for &overlap in &self.overlap {
                for &gamma in &self.gamma {
                    for &samples in &self.samples {
                        out.push(HapfParams { grid, overlap, gamma, samples, ..self.base });
                    }
                }
            }
        }
        out
    }

    /// Refuses fewer samples than basis functions for `method`, which
    /// trains a least squares on them.
    pub fn check_samples_cover_the_basis(&self, ctx: &super::SectionContext, method: Method) -> Result<(), InputError> {
        if !ctx.methods.contains(&method) {
            return Ok(());
        }
        let gmax = self.grid.iter().max().copied().unwrap_or(0);
        match self.samples.iter().find(|n| **n < gmax * gmax) {
            Some(n) => Err(ctx.check.err(
                "[hapf].samples",
                format!("{n} samples are fewer than the {} basis functions of grid {gmax}; least squares would be underdetermined", gmax * gmax),
            )),
            None => Ok(()),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Raw {
    grid: Vec<i64>,
    overlap: Vec<f64>,
    gamma: Vec<f64>,
    samples: Vec<i64>,
    width_factor: f64,
    sampling: String,
    margin: f64,
    max_iterations: i64,
    tolerance: f64,
    ridge: f64,
}

impl Default for Raw {
    fn default() -> Self {
        let d = HapfParams::DEFAULT;
        Raw {
            grid: vec![d.grid as i64],
            overlap: vec![d.overlap],
            gamma: vec![d.gamma],
            samples: vec![d.samples as i64],
            width_factor: d.width_factor,
            sampling: "uniform".into(),
            margin: d.margin,
            max_iterations: d.max_iterations as i64,
            tolerance: d.tolerance,
            ridge: d.ridge,
        }
    }
}

/// Validates `[hapf]`; each error names the file, the field and the problem.
pub fn validate(h: &Raw, ctx: &SweepContext) -> Result<Section, InputError> {
    let c = &ctx.check;
    let grid = c.counts("[hapf].grid", &h.grid)?;
    c.nonempty("[hapf].overlap", &h.overlap)?;
    for l in &h.overlap {
        if !(l.is_finite() && *l > 0.0 && *l < 1.0) {
            return Err(c.err("[hapf].overlap", format!("must be in (0, 1), got {l}")));
        }
    }
    let gamma = c.positives("[hapf].gamma", &h.gamma)?;
    let samples = c.counts("[hapf].samples", &h.samples)?;
    let sampling = match h.sampling.as_str() {
        "uniform" => Sampling::Uniform,
        "sunflower" => Sampling::Sunflower,
        s => return Err(c.err("[hapf].sampling", format!("unknown sampling `{s}`; known: uniform, sunflower"))),
    };
    let base = HapfParams {
        grid: grid[0],
        overlap: h.overlap[0],
        gamma: gamma[0],
        samples: samples[0],
        width_factor: c.positive("[hapf].width_factor", h.width_factor)?,
        sampling,
        margin: c.nonnegative("[hapf].margin", h.margin)?,
        max_iterations: c.count("[hapf].max_iterations", h.max_iterations)?,
        tolerance: c.positive("[hapf].tolerance", h.tolerance)?,
        ridge: c.nonnegative("[hapf].ridge", h.ridge)?,
    };
    Ok(Section { grid, overlap: h.overlap.clone(), gamma, samples, base })
}

/// The HAPF columns of a configuration: G, λ, γ, N.
pub const HAPF_COLUMNS: [Column; 4] = [
    Column { name: "grid", kind: ColumnKind::Hapf, count: true },
    Column { name: "overlap", kind: ColumnKind::Hapf, count: false },
    Column { name: "gamma", kind: ColumnKind::Hapf, count: false },
    Column { name: "samples", kind: ColumnKind::Hapf, count: true },
];

/// The values of [`HAPF_COLUMNS`].
pub fn hapf_values(h: &HapfParams) -> Vec<f64> {
    vec![h.grid as f64, h.overlap, h.gamma, h.samples as f64]
}
