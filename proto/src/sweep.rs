//! The sweep file (DESIGN.md section 10): a workspace, a goal and starts
//! (or `queries`, each a start with its own goal: section 16), methods,
//! seeds, and lists of values for each axis. Every combination of the axes
//! is one configuration.
//!
//! [`Sweep::load`] parses with `deny_unknown_fields`, reads the workspace
//! (relative to the sweep file), and validates every value, so the
//! coordinator can expand it without further checks. Each error names the
//! file, the field and the problem.

use crate::error::{from_toml, Checker, InputError};
use crate::geometry::Point;
use crate::job::{CostParams, DiskRule, MapParams, MapSolver, Objective, PanelRule, RolloutParams, Tau};
use crate::methods::{Method, Sections, SweepContext};
use crate::starts::{random_starts, Query, MAX_RANDOM_STARTS};
use crate::workspace::Workspace;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The fixed part of a sweep file. Not `deny_unknown_fields`: the other
/// top-level keys are the method sections, which the registry takes
/// ([`crate::methods::Sections::from_table`]); a key that is neither is an error there.
#[derive(Deserialize)]
struct RawSweep {
    name: String,
    workspace: String,
    goal: Option<Point>,
    starts: Option<Vec<Point>>,
    random_starts: Option<RawRandomStarts>,
    /// `[sx, sy, gx, gy]` each: instead of `goal`, `starts` and `[random_starts]`.
    queries: Option<Vec<[f64; 4]>>,
    methods: Vec<String>,
    seeds: Vec<u64>,
    cost: RawCost,
    #[serde(default)]
    rollout: RawRollout,
    #[serde(default)]
    map: RawMap,
    #[serde(default)]
    service: RawService,
    #[serde(flatten)]
    sections: toml::Table,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRandomStarts {
    count: i64,
    seed: u64,
    #[serde(default = "default_min_clearance")]
    min_clearance: f64,
}

/// 0.1 m, the training samples' margin: starts a few panel lengths from
/// every boundary, where the harmonic map is accurate (DESIGN.md section 2).
fn default_min_clearance() -> f64 {
    0.1
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCost {
    beta: Vec<f64>,
    rho: Vec<f64>,
    u_max: Vec<f64>,
    /// `["quadratic"]` (the default) or `["length"]`; a bare string reads too.
    #[serde(default)]
    objective: Option<RawObjective>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum RawObjective {
    One(String),
    List(Vec<String>),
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
    /// None: derived from the time limit ([`RolloutParams::default_max_steps`]).
    max_steps: Option<i64>,
    wall_limit_s: f64,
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
            max_steps: None,
            wall_limit_s: d.wall_limit_s,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawMap {
    boundary_panels: i64,
    panels: String,
    feature_fraction: f64,
    solver: String,
    tau: String,
    disks: String,
}

impl Default for RawMap {
    fn default() -> Self {
        let d = MapParams::DEFAULT;
        RawMap {
            boundary_panels: d.boundary_panels as i64,
            panels: panel_rule_name(d.panels).into(),
            feature_fraction: d.feature_fraction,
            solver: map_solver_name(d.solver).into(),
            tau: d.tau.name().into(),
            disks: d.disks.name().into(),
        }
    }
}

/// The TOML spelling of a panel rule.
pub fn panel_rule_name(rule: PanelRule) -> &'static str {
    match rule {
        PanelRule::Feature => "feature",
        PanelRule::Uniform => "uniform",
    }
}

/// The TOML spelling of a map solver.
pub fn map_solver_name(solver: MapSolver) -> &'static str {
    match solver {
        MapSolver::Auto => "auto",
        MapSolver::Dense => "dense",
        MapSolver::Iterative => "iterative",
    }
}

impl RawMap {
    /// `[map]`, every field checked, errors naming it.
    fn params(&self, c: &Checker) -> Result<MapParams, InputError> {
        let boundary_panels = c.count("[map].boundary_panels", self.boundary_panels)?;
        if boundary_panels < 16 {
            return Err(c.err("[map].boundary_panels", format!("must be at least 16, got {boundary_panels}")));
        }
        let panels = match self.panels.as_str() {
            "feature" => PanelRule::Feature,
            "uniform" => PanelRule::Uniform,
            other => return Err(c.err("[map].panels", format!("\"{other}\": must be \"feature\" or \"uniform\""))),
        };
        let feature_fraction = self.feature_fraction;
        if !(feature_fraction > 0.0 && feature_fraction <= 1.0) {
            return Err(c.err("[map].feature_fraction", format!("must be in (0, 1], got {feature_fraction}")));
        }
        let solver = match self.solver.as_str() {
            "auto" => MapSolver::Auto,
            "dense" => MapSolver::Dense,
            "iterative" => MapSolver::Iterative,
            other => {
                return Err(c.err("[map].solver", format!("\"{other}\": must be \"auto\", \"dense\" or \"iterative\"")))
            }
        };
        let tau = Tau::parse(&self.tau)
            .ok_or_else(|| c.err("[map].tau", format!("must be \"scaled\" or \"thesis\", got \"{}\"", self.tau)))?;
        let disks = DiskRule::parse(&self.disks)
            .ok_or_else(|| c.err("[map].disks", format!("must be \"series\" or \"panels\", got \"{}\"", self.disks)))?;
        Ok(MapParams { boundary_panels, panels, feature_fraction, solver, tau, disks })
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawService {
    job_timeout_s: f64,
    retries: i64,
    heartbeat_timeout_s: f64,
    /// Bytes (an integer) or a size string such as "12 GB"; None: half of
    /// physical memory.
    max_job_memory: Option<toml::Value>,
}

impl Default for RawService {
    fn default() -> Self {
        RawService { job_timeout_s: 3600.0, retries: 2, heartbeat_timeout_s: ServiceParams::DEFAULT_HEARTBEAT_TIMEOUT_S, max_job_memory: None }
    }
}

/// Fault-handling and resource settings of the sweep service.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServiceParams {
    /// A job running longer than this has its worker killed and is retried.
    pub job_timeout_s: f64,
    /// Retries after a timeout or a worker death before a `timeout` row.
    pub retries: u32,
    /// A busy worker sends a heartbeat every fifth of this; one silent for
    /// this long (stopped, hung in the kernel, livelocked outside Rust) is
    /// killed and its job retried, long before `job_timeout_s`.
    pub heartbeat_timeout_s: f64,
    /// The most memory one job may take [bytes]: a sweep with a job whose
    /// estimate ([`crate::resources::estimate`]) exceeds it is refused, and
    /// each worker's address space is capped near it. Default: half of
    /// physical memory ([`crate::resources::default_max_job_memory`]).
    pub max_job_memory: u64,
}

impl ServiceParams {
    /// 30 s: heartbeats every 6 s cost nothing, and a hung worker is
    /// replaced within half a minute.
    pub const DEFAULT_HEARTBEAT_TIMEOUT_S: f64 = 30.0;
}

/// `[service].max_job_memory`: an integer number of bytes or a size string.
fn max_job_memory(c: &Checker, v: &Option<toml::Value>) -> Result<u64, InputError> {
    const FIELD: &str = "[service].max_job_memory";
    match v {
        None => Ok(crate::resources::default_max_job_memory()),
        Some(toml::Value::Integer(b)) if *b > 0 => Ok(*b as u64),
        Some(toml::Value::String(s)) => crate::resources::parse_bytes(s).map_err(|e| c.err(FIELD, e)),
        Some(other) => Err(c.err(FIELD, format!("must be a positive number of bytes or a size such as \"12 GB\", got {other}"))),
    }
}

/// A validated sweep: the fixed parts and one list per axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    pub name: String,
    pub file: PathBuf,
    /// The workspace file, resolved against the sweep file's folder.
    pub workspace_file: PathBuf,
    pub workspace: Workspace,
    /// Every start with its goal, in order: the listed `starts`, then the
    /// `[random_starts]` draws, all towards `goal`; or the `queries`. A
    /// row's `start_index` is its query's place here.
    pub queries: Vec<Query>,
    pub methods: Vec<Method>,
    pub seeds: Vec<u64>,
    pub beta: Vec<f64>,
    pub rho: Vec<f64>,
    pub u_max: Vec<f64>,
    /// What every row is scored by and every planner optimises
    /// (`[cost] objective`, DESIGN.md section 16): one per sweep.
    pub objective: Objective,
    /// The method sections (`[hapf]`, `[online]`, `[rrt_star]`, ...): their
    /// axes and settings, validated by the registry.
    pub settings: Sections,
    pub rollout: RolloutParams,
    pub map: MapParams,
    pub service: ServiceParams,
}

/// `[cost] objective`: one known name, as a one-element list (DESIGN.md
/// section 16) or a bare string; absent is `quadratic`. One objective per
/// sweep, so that every row of a report is scored alike: a second one is
/// a second sweep.
fn objective(c: &Checker, raw: Option<&RawObjective>) -> Result<Objective, InputError> {
    const FIELD: &str = "[cost].objective";
    let names: Vec<&str> = match raw {
        None => return Ok(Objective::Quadratic),
        Some(RawObjective::One(s)) => vec![s.as_str()],
        Some(RawObjective::List(v)) => v.iter().map(String::as_str).collect(),
    };
    match names[..] {
        [name] => Objective::parse(name).ok_or_else(|| c.err(FIELD, format!("unknown objective `{name}`; known: {}", Objective::known_names()))),
        [] => Err(c.err(FIELD, format!("is empty; give one of {}", Objective::known_names()))),
        _ => Err(c.err(FIELD, format!("lists {} objectives; a sweep has one (every row of its report is scored by it): run one sweep per objective", names.len()))),
    }
}

/// The sweep's own check beside the shared [`Checker`] ones.
trait PointCheck {
    fn point(&self, field: &str, p: Point, ws: &Workspace) -> Result<Point, InputError>;
}

impl PointCheck for Checker<'_> {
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

/// The queries of a sweep that gives `goal` with `starts` and/or
/// `[random_starts]`: the listed starts, then the drawn ones, all to `goal`.
fn goal_and_starts(c: &Checker, raw: &RawSweep, ws: &Workspace) -> Result<Vec<Query>, InputError> {
    let goal = raw.goal.ok_or_else(|| c.err("goal", "is missing: give `goal` with `starts` (or [random_starts]), or give `queries`"))?;
    let goal = c.point("goal", goal, ws)?;
    let mut starts = raw
        .starts
        .iter()
        .flatten()
        .enumerate()
        .map(|(i, p)| c.point(&format!("starts[{i}]"), *p, ws))
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(r) = &raw.random_starts {
        let count = c.count("[random_starts].count", r.count)?;
        if count > MAX_RANDOM_STARTS {
            return Err(c.err("[random_starts].count", format!("{count} is more than the {MAX_RANDOM_STARTS} starts a sweep may draw")));
        }
        if !r.min_clearance.is_finite() || r.min_clearance < 0.0 {
            return Err(c.err("[random_starts].min_clearance", format!("must be a finite number >= 0, got {}", r.min_clearance)));
        }
        let drawn = random_starts(ws, count, r.seed, r.min_clearance).map_err(|e| c.err("[random_starts].min_clearance", e))?;
        starts.extend(drawn);
    }
    if starts.is_empty() {
        return Err(c.err("starts", "must list at least one value (or give [random_starts])"));
    }
    Ok(starts.into_iter().map(|start| Query { start, goal }).collect())
}

/// The queries of a sweep that lists `queries = [[sx, sy, gx, gy], ...]`:
/// each start and goal a finite point of the free space. `goal`, `starts`
/// and `[random_starts]` may not stand beside it (which goal would they
/// share, and which indices would they take?).
fn given_queries(c: &Checker, list: &[[f64; 4]], raw: &RawSweep, ws: &Workspace) -> Result<Vec<Query>, InputError> {
    let beside = [("goal", raw.goal.is_some()), ("starts", raw.starts.is_some()), ("[random_starts]", raw.random_starts.is_some())];
    if let Some((field, _)) = beside.iter().find(|(_, given)| *given) {
        return Err(c.err(field, "cannot stand beside `queries` (each query carries its own start and goal): give either `queries` or `goal` with `starts`/[random_starts]"));
    }
    c.nonempty("queries", list)?;
    let mut out = Vec::with_capacity(list.len());
    for (i, &[sx, sy, gx, gy]) in list.iter().enumerate() {
        for (what, p) in [("start", [sx, sy]), ("goal", [gx, gy])] {
            if let Some(why) = ws.why_not_free(p) {
                return Err(c.err(&format!("queries[{i}]"), format!("{what} ({}, {}) {why}", p[0], p[1])));
            }
        }
        out.push(Query { start: [sx, sy], goal: [gx, gy] });
    }
    Ok(out)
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
        let queries = match &raw.queries {
            Some(list) => given_queries(&c, list, &raw, &workspace)?,
            None => goal_and_starts(&c, &raw, &workspace)?,
        };
        c.nonempty("methods", &raw.methods)?;
        let mut methods = Vec::new();
        for (i, m) in raw.methods.iter().enumerate() {
            let m = Method::parse(m).ok_or_else(|| {
                c.err(
                    &format!("methods[{i}]"),
                    format!("unknown method `{m}`; known: {}", Method::known_names()),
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
        let objective = objective(&c, raw.cost.objective.as_ref())?;
        let r = &raw.rollout;
        let time_limit = c.positive("[rollout].time_limit", r.time_limit)?;
        let max_steps = match r.max_steps {
            None => RolloutParams::default_max_steps(time_limit).max(1),
            Some(n) => c.count("[rollout].max_steps", n)? as u64,
        };
        let rollout = RolloutParams {
            goal_tolerance: c.positive("[rollout].goal_tolerance", r.goal_tolerance)?,
            time_limit,
            stall_speed: c.positive("[rollout].stall_speed", r.stall_speed)?,
            stall_time: c.positive("[rollout].stall_time", r.stall_time)?,
            rtol: c.positive("[rollout].rtol", r.rtol)?,
            atol: c.positive("[rollout].atol", r.atol)?,
            max_steps,
            wall_limit_s: c.positive("[rollout].wall_limit_s", r.wall_limit_s)?,
        };
        let bb = workspace.bbox();
        let context = SweepContext { check: c, methods: &methods, extent: (bb[2] - bb[0]).max(bb[3] - bb[1]) };
        let settings = Sections::from_table(&file, raw.sections, &context)?;
        let map = raw.map.params(&c)?;
        let service = ServiceParams {
            job_timeout_s: c.positive("[service].job_timeout_s", raw.service.job_timeout_s)?,
            retries: u32::try_from(raw.service.retries)
                .map_err(|_| c.err("[service].retries", format!("must be a whole number >= 0, got {}", raw.service.retries)))?,
            heartbeat_timeout_s: c.positive("[service].heartbeat_timeout_s", raw.service.heartbeat_timeout_s)?,
            max_job_memory: max_job_memory(&c, &raw.service.max_job_memory)?,
        };
        Ok(Sweep {
            name: raw.name,
            file: path.to_path_buf(),
            workspace_file: ws_path,
            workspace,
            queries,
            methods,
            seeds: raw.seeds,
            beta,
            rho,
            u_max,
            objective,
            settings,
            rollout,
            map,
            service,
        })
    }

    /// The queries grouped by goal, in order of first appearance: the unit
    /// of expansion (one set of jobs per goal).
    pub fn goals(&self) -> Vec<crate::starts::GoalGroup> {
        crate::starts::by_goal(&self.queries)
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
