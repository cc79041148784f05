//! The sweep file (DESIGN.md section 10): a workspace, a goal, starts,
//! methods, seeds, and lists of values for each axis. Every combination of
//! the axes is one configuration.
//!
//! [`Sweep::load`] parses with `deny_unknown_fields`, reads the workspace
//! (relative to the sweep file), and validates every value, so the
//! coordinator can expand it without further checks. Each error names the
//! file, the field and the problem.

use crate::error::{from_toml, InputError};
use crate::geometry::Point;
use crate::job::{
    CostParams, HapfParams, MapParams, Method, OnlineInit, OnlineParams, OptimalParams, RolloutParams, RrtParams,
    Sampling,
};
use crate::workspace::Workspace;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    name: String,
    workspace: String,
    goal: Point,
    starts: Vec<Point>,
    methods: Vec<String>,
    seeds: Vec<u64>,
    cost: RawCost,
    #[serde(default)]
    hapf: RawHapf,
    #[serde(default)]
    online: RawOnline,
    #[serde(default)]
    rollout: RawRollout,
    #[serde(default)]
    rrt_star: RawRrt,
    #[serde(default)]
    optimal: RawOptimal,
    #[serde(default)]
    map: RawMap,
    #[serde(default)]
    service: RawService,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCost {
    beta: Vec<f64>,
    rho: Vec<f64>,
    u_max: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawHapf {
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

impl Default for RawHapf {
    fn default() -> Self {
        let d = HapfParams::DEFAULT;
        RawHapf {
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

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawOnline {
    learning_rate: Vec<f64>,
    width_factor: f64,
    init: String,
}

impl Default for RawOnline {
    fn default() -> Self {
        let d = OnlineParams::DEFAULT;
        RawOnline { learning_rate: vec![d.learning_rate], width_factor: d.width_factor, init: "zero".into() }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawRollout {
    goal_tolerance: f64,
    time_limit: f64,
    stall_speed: f64,
    stall_time: f64,
    rtol: f64,
    atol: f64,
}

impl Default for RawRollout {
    fn default() -> Self {
        let d = RolloutParams::DEFAULT;
        RawRollout {
            goal_tolerance: d.goal_tolerance,
            time_limit: d.time_limit,
            stall_speed: d.stall_speed,
            stall_time: d.stall_time,
            rtol: d.rtol,
            atol: d.atol,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawRrt {
    iterations: i64,
    time_budget_s: Option<f64>,
    range_factor: f64,
    goal_bias: f64,
    rewire_factor: f64,
}

impl Default for RawRrt {
    fn default() -> Self {
        let d = RrtParams::DEFAULT;
        RawRrt {
            iterations: d.iterations as i64,
            time_budget_s: d.time_budget_s,
            range_factor: d.range_factor,
            goal_bias: d.goal_bias,
            rewire_factor: d.rewire_factor,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawOptimal {
    resolution: f64,
    extrapolate: bool,
}

impl Default for RawOptimal {
    fn default() -> Self {
        RawOptimal { resolution: OptimalParams::DEFAULT.resolution, extrapolate: OptimalParams::DEFAULT.extrapolate }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawMap {
    boundary_panels: i64,
}

impl Default for RawMap {
    fn default() -> Self {
        RawMap { boundary_panels: MapParams::DEFAULT.boundary_panels as i64 }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawService {
    job_timeout_s: f64,
    retries: i64,
}

impl Default for RawService {
    fn default() -> Self {
        RawService { job_timeout_s: 3600.0, retries: 2 }
    }
}

/// Fault-handling settings of the sweep service.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServiceParams {
    /// A job running longer than this has its worker killed and is retried.
    pub job_timeout_s: f64,
    /// Retries after a timeout or a worker death before a `timeout` row.
    pub retries: u32,
}

/// A validated sweep: the fixed parts and one list per axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    pub name: String,
    pub file: PathBuf,
    /// The workspace file, resolved against the sweep file's folder.
    pub workspace_file: PathBuf,
    pub workspace: Workspace,
    pub goal: Point,
    pub starts: Vec<Point>,
    pub methods: Vec<Method>,
    pub seeds: Vec<u64>,
    pub beta: Vec<f64>,
    pub rho: Vec<f64>,
    pub u_max: Vec<f64>,
    pub grid: Vec<usize>,
    pub overlap: Vec<f64>,
    pub gamma: Vec<f64>,
    pub samples: Vec<usize>,
    pub learning_rate: Vec<f64>,
    /// The HAPF settings that are not axes; grid/overlap/gamma/samples here
    /// are placeholders that expansion overwrites.
    pub hapf: HapfParams,
    pub online: OnlineParams,
    pub rollout: RolloutParams,
    pub rrt: RrtParams,
    pub optimal: OptimalParams,
    pub map: MapParams,
    pub service: ServiceParams,
}

struct Checker<'a> {
    file: &'a str,
}

impl Checker<'_> {
    fn err(&self, field: &str, problem: impl Into<String>) -> InputError {
        InputError::new(self.file, field, problem)
    }

    fn nonempty<T>(&self, field: &str, v: &[T]) -> Result<(), InputError> {
        if v.is_empty() {
            return Err(self.err(field, "must list at least one value"));
        }
        Ok(())
    }

    fn positive(&self, field: &str, x: f64) -> Result<f64, InputError> {
        if !x.is_finite() || x <= 0.0 {
            return Err(self.err(field, format!("must be a positive finite number, got {x}")));
        }
        Ok(x)
    }

    fn positives(&self, field: &str, v: &[f64]) -> Result<Vec<f64>, InputError> {
        self.nonempty(field, v)?;
        v.iter().map(|x| self.positive(field, *x)).collect()
    }

    fn count(&self, field: &str, x: i64) -> Result<usize, InputError> {
        if x <= 0 {
            return Err(self.err(field, format!("must be a positive whole number, got {x}")));
        }
        Ok(x as usize)
    }

    fn counts(&self, field: &str, v: &[i64]) -> Result<Vec<usize>, InputError> {
        self.nonempty(field, v)?;
        v.iter().map(|x| self.count(field, *x)).collect()
    }

    fn point(&self, field: &str, p: Point, ws: &Workspace) -> Result<Point, InputError> {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err(self.err(field, format!("must be finite, got {p:?}")));
        }
        let c = ws.clearance(p);
        if c <= 0.0 {
            return Err(self.err(field, format!("{p:?} is not in the free space of workspace `{}` (inside an obstacle or outside the boundary)", ws.name)));
        }
        Ok(p)
    }
}

/// Reads a sweep file's text. Exposed for tests and for the corpus.
fn read(path: &Path) -> Result<String, InputError> {
    let file = path.display().to_string();
    if path.is_dir() {
        return Err(InputError::new(&file, "", "is a folder, not a sweep file"));
    }
    std::fs::read_to_string(path).map_err(|e| InputError::new(&file, "", format!("cannot read: {e}")))
}

impl Sweep {
    /// Reads, parses and validates a sweep file and its workspace.
    pub fn load(path: &Path) -> Result<Sweep, InputError> {
        let text = read(path)?;
        Sweep::parse(&text, path)
    }

    /// Parses and validates sweep text as if it were the file at `path`
    /// (the workspace path is resolved against its folder).
    pub fn parse(text: &str, path: &Path) -> Result<Sweep, InputError> {
        let file = path.display().to_string();
        let c = Checker { file: &file };
        let raw: RawSweep = toml::from_str(text).map_err(|e| from_toml(&file, &e))?;
        if raw.name.trim().is_empty() || raw.name.contains(['/', '\\']) {
            return Err(c.err("name", "must be a non-empty name without slashes"));
        }
        let ws_path = path.parent().unwrap_or(Path::new(".")).join(&raw.workspace);
        let workspace = Workspace::load(&ws_path).map_err(|e| {
            if e.field.is_empty() && !ws_path.exists() {
                c.err("workspace", format!("workspace file {} does not exist", ws_path.display()))
            } else {
                e
            }
        })?;
        let goal = c.point("goal", raw.goal, &workspace)?;
        c.nonempty("starts", &raw.starts)?;
        let starts = raw
            .starts
            .iter()
            .enumerate()
            .map(|(i, p)| c.point(&format!("starts[{i}]"), *p, &workspace))
            .collect::<Result<Vec<_>, _>>()?;
        c.nonempty("methods", &raw.methods)?;
        let mut methods = Vec::new();
        for (i, m) in raw.methods.iter().enumerate() {
            let m = Method::parse(m).ok_or_else(|| {
                c.err(
                    &format!("methods[{i}]"),
                    format!("unknown method `{m}`; known: harmonic, offline, online, rrt_star, optimal"),
                )
            })?;
            if methods.contains(&m) {
                return Err(c.err(&format!("methods[{i}]"), format!("`{}` is listed twice", m.name())));
            }
            methods.push(m);
        }
        c.nonempty("seeds", &raw.seeds)?;
        let beta = c.positives("[cost].beta", &raw.cost.beta)?;
        let rho = c.positives("[cost].rho", &raw.cost.rho)?;
        let u_max = c.positives("[cost].u_max", &raw.cost.u_max)?;
        let h = &raw.hapf;
        let grid = c.counts("[hapf].grid", &h.grid)?;
        c.nonempty("[hapf].overlap", &h.overlap)?;
        for l in &h.overlap {
            if !(l.is_finite() && *l > 0.0 && *l < 1.0) {
                return Err(c.err("[hapf].overlap", format!("must be in (0, 1), got {l}")));
            }
        }
        let gamma = c.positives("[hapf].gamma", &h.gamma)?;
        let samples = c.counts("[hapf].samples", &h.samples)?;
        let gmax = grid.iter().max().copied().unwrap_or(0);
        if methods.iter().any(|m| matches!(m, Method::Offline)) {
            if let Some(n) = samples.iter().find(|n| **n < gmax * gmax) {
                return Err(c.err(
                    "[hapf].samples",
                    format!("{n} samples are fewer than the {} basis functions of grid {gmax}; least squares would be underdetermined", gmax * gmax),
                ));
            }
        }
        let sampling = match h.sampling.as_str() {
            "uniform" => Sampling::Uniform,
            "sunflower" => Sampling::Sunflower,
            s => return Err(c.err("[hapf].sampling", format!("unknown sampling `{s}`; known: uniform, sunflower"))),
        };
        let margin = h.margin;
        if !margin.is_finite() || margin < 0.0 {
            return Err(c.err("[hapf].margin", format!("must be a finite number >= 0, got {margin}")));
        }
        let hapf = HapfParams {
            grid: grid[0],
            overlap: h.overlap[0],
            gamma: gamma[0],
            samples: samples[0],
            width_factor: c.positive("[hapf].width_factor", h.width_factor)?,
            sampling,
            margin,
            max_iterations: c.count("[hapf].max_iterations", h.max_iterations)?,
            tolerance: c.positive("[hapf].tolerance", h.tolerance)?,
            ridge: {
                if !h.ridge.is_finite() || h.ridge < 0.0 {
                    return Err(c.err("[hapf].ridge", format!("must be a finite number >= 0, got {}", h.ridge)));
                }
                h.ridge
            },
        };
        let learning_rate = c.positives("[online].learning_rate", &raw.online.learning_rate)?;
        let init = match raw.online.init.as_str() {
            "zero" => OnlineInit::Zero,
            "offline" => OnlineInit::Offline,
            s => return Err(c.err("[online].init", format!("unknown init `{s}`; known: zero, offline"))),
        };
        let online = OnlineParams {
            learning_rate: learning_rate[0],
            width_factor: c.positive("[online].width_factor", raw.online.width_factor)?,
            init,
        };
        let r = &raw.rollout;
        let rollout = RolloutParams {
            goal_tolerance: c.positive("[rollout].goal_tolerance", r.goal_tolerance)?,
            time_limit: c.positive("[rollout].time_limit", r.time_limit)?,
            stall_speed: c.positive("[rollout].stall_speed", r.stall_speed)?,
            stall_time: c.positive("[rollout].stall_time", r.stall_time)?,
            rtol: c.positive("[rollout].rtol", r.rtol)?,
            atol: c.positive("[rollout].atol", r.atol)?,
        };
        let q = &raw.rrt_star;
        let goal_bias = q.goal_bias;
        if !(goal_bias.is_finite() && (0.0..1.0).contains(&goal_bias)) {
            return Err(c.err("[rrt_star].goal_bias", format!("must be in [0, 1), got {goal_bias}")));
        }
        let rrt = RrtParams {
            iterations: c.count("[rrt_star].iterations", q.iterations)?,
            time_budget_s: match q.time_budget_s {
                Some(t) => Some(c.positive("[rrt_star].time_budget_s", t)?),
                None => None,
            },
            range_factor: c.positive("[rrt_star].range_factor", q.range_factor)?,
            goal_bias,
            rewire_factor: c.positive("[rrt_star].rewire_factor", q.rewire_factor)?,
        };
        let optimal = OptimalParams {
            resolution: c.positive("[optimal].resolution", raw.optimal.resolution)?,
            extrapolate: raw.optimal.extrapolate,
        };
        let bb = workspace.bbox();
        let extent = (bb[2] - bb[0]).max(bb[3] - bb[1]);
        if methods.contains(&Method::Optimal) && extent / optimal.resolution > 20000.0 {
            return Err(c.err("[optimal].resolution", format!("{} gives more than 20000 cells a side on a workspace {extent} wide", optimal.resolution)));
        }
        let map = MapParams { boundary_panels: c.count("[map].boundary_panels", raw.map.boundary_panels)? };
        if map.boundary_panels < 16 {
            return Err(c.err("[map].boundary_panels", format!("must be at least 16, got {}", map.boundary_panels)));
        }
        let service = ServiceParams {
            job_timeout_s: c.positive("[service].job_timeout_s", raw.service.job_timeout_s)?,
            retries: u32::try_from(raw.service.retries)
                .map_err(|_| c.err("[service].retries", format!("must be a whole number >= 0, got {}", raw.service.retries)))?,
        };
        Ok(Sweep {
            name: raw.name,
            file: path.to_path_buf(),
            workspace_file: ws_path,
            workspace,
            goal,
            starts,
            methods,
            seeds: raw.seeds,
            beta,
            rho,
            u_max,
            grid,
            overlap: h.overlap.clone(),
            gamma,
            samples,
            learning_rate,
            hapf,
            online,
            rollout,
            rrt,
            optimal,
            map,
            service,
        })
    }

    /// The cost-parameter combinations, in axis order.
    pub fn cost_params(&self) -> Vec<CostParams> {
        let mut out = Vec::new();
        for &beta in &self.beta {
            for &rho in &self.rho {
                for &u_max in &self.u_max {
                    out.push(CostParams { beta, rho, u_max });
                }
            }
        }
        out
    }
}
