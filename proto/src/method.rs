//! The method registry: every planning method hapf compares, in one place.
//!
//! Why one registry: a method is known to the sweep file (its name and its
//! `[section]`), to expansion (which axes multiply its jobs, whether it has
//! a seed, which methods share a job), to the worker (what it runs), and to
//! the report and plots (colour, dash, whether it is a baseline). Each of
//! those lists used to be written out where it was used; now each is derived
//! from [`REGISTRY`] and from [`Planner`], so adding a method means adding a
//! row here, a [`Planner`] variant with its settings, its section in
//! [`MethodSettings`], and its module in the worker (ARCHITECTURE.md,
//! "Adding a method").
//!
//! The model is OMPL's: the problem ([`crate::job::Problem`]), the validity
//! checker ([`crate::workspace::Workspace`]), the objective (the common
//! functional, [`crate::job::CostParams`]) and the planner are separate
//! types, and a planner is one entry behind one interface: a [`Planner`]
//! value is a method together with its settings, so a job can never name a
//! method without them.

use crate::error::{Checker, InputError};
use crate::beyond::{CeilingParams, EnergyParams};
use serde::{Deserialize, Serialize};

/// The planning methods hapf compares: a tag, as it appears in runs.csv.
/// The settings travel in [`Planner`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Method {
    /// The untrained harmonic controller, k = α(p)·1.
    Harmonic,
    /// Offline policy iteration (thesis Algorithm 2).
    Offline,
    /// The online adaptive law along one trajectory (thesis chapter 4).
    Online,
    /// Beyond the thesis: the safe class with the exact critic (fast
    /// marching) and the box-projection actor (DESIGN.md section 13).
    Ceiling,
    /// Beyond the thesis: policy iteration with the physical energy term
    /// and a log barrier (DESIGN.md section 13, thesis chapter 6).
    Energy,
    /// RRT* (Karaman & Frazzoli 2011), OMPL's defaults.
    RrtStar,
    /// Fast marching on the eikonal equation: the optimal reference.
    Optimal,
}

/// Which methods share a job. Methods of one group with equal settings run
/// in one job, so that what they share is computed once (the thesis group
/// shares the harmonic map, the controller and the offline training).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// `offline`, `online`: one job per HAPF configuration and seed, so that
    /// `online` can start from the offline weights without training twice.
    Thesis,
    /// A method alone in its jobs.
    Alone,
}

/// What the rest of the program needs to know of a method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MethodInfo {
    pub method: Method,
    /// The name in sweep files, runs.csv and the report.
    pub name: &'static str,
    /// One line for `--help`, the README and the report.
    pub summary: &'static str,
    /// Plot colour (RGB).
    pub color: (u8, u8, u8),
    /// Plot dash pattern (on, off) in pixels; None is a solid line.
    pub dash: Option<(u32, u32)>,
    /// A reference the report compares against (RRT*, the optimum), not a
    /// method under test.
    pub baseline: bool,
    /// Whether its rows depend on the seed (random samples or draws). A
    /// method without a seed runs once, and its rows carry the first seed.
    pub seeded: bool,
    pub group: Group,
}

/// Every method, in the order of runs.csv, tables and legends.
pub const REGISTRY: [MethodInfo; 7] = [
    MethodInfo {
        method: Method::Harmonic,
        name: "harmonic",
        summary: "the untrained harmonic controller k = α(p)·1, the policy training starts from",
        color: (31, 119, 180),
        dash: Some((3, 3)),
        baseline: false,
        seeded: true,
        group: Group::Alone,
    },
    MethodInfo {
        method: Method::Offline,
        name: "offline",
        summary: "offline policy iteration on an RBF value function (thesis Algorithm 2)",
        color: (255, 127, 14),
        dash: Some((9, 5)),
        baseline: false,
        seeded: true,
        group: Group::Thesis,
    },
    MethodInfo {
        method: Method::Online,
        name: "online",
        summary: "the online adaptive law along one trajectory (thesis chapter 4)",
        color: (44, 160, 44),
        dash: None,
        baseline: false,
        seeded: true,
        group: Group::Thesis,
    },
    MethodInfo {
        method: Method::Ceiling,
        name: "ceiling",
        summary: "beyond the thesis: u = P(p)k with k in a box above 0 projected onto -∇T/(2ρ), T the fast-marching value (the class ceiling)",
        color: (140, 86, 75),
        dash: Some((2, 2)),
        baseline: false,
        seeded: false,
        group: Group::Alone,
    },
    MethodInfo {
        method: Method::Energy,
        name: "energy",
        summary: "beyond the thesis: policy iteration on the common functional plus a log barrier on k (thesis chapter 6)",
        color: (227, 119, 194),
        dash: Some((6, 2)),
        baseline: false,
        seeded: true,
        group: Group::Alone,
    },
    MethodInfo {
        method: Method::RrtStar,
        name: "rrt_star",
        summary: "RRT* with OMPL's defaults, under the same functional",
        color: (214, 39, 40),
        dash: None,
        baseline: true,
        seeded: true,
        group: Group::Alone,
    },
    MethodInfo {
        method: Method::Optimal,
        name: "optimal",
        summary: "fast marching on the eikonal equation of the same functional: the yardstick of every gap",
        color: (148, 103, 189),
        dash: None,
        baseline: true,
        seeded: false,
        group: Group::Alone,
    },
];

impl Method {
    /// Every method, in registry order.
    pub const ALL: [Method; REGISTRY.len()] = {
        let mut out = [Method::Harmonic; REGISTRY.len()];
        let mut i = 0;
        while i < REGISTRY.len() {
            out[i] = REGISTRY[i].method;
            i += 1;
        }
        out
    };

    /// Its registry entry.
    pub fn info(self) -> &'static MethodInfo {
        // ALL is REGISTRY's order, so the position is the index.
        let i = Method::ALL.iter().position(|m| *m == self).unwrap_or(0);
        &REGISTRY[i]
    }

    pub fn name(self) -> &'static str {
        self.info().name
    }

    pub fn parse(s: &str) -> Option<Method> {
        REGISTRY.iter().find(|i| i.name == s).map(|i| i.method)
    }

    /// "harmonic, offline, ...": the known names, for error messages and help.
    pub fn known_names() -> String {
        REGISTRY.iter().map(|i| i.name).collect::<Vec<_>>().join(", ")
    }

    /// The baselines the report compares against, in registry order.
    pub fn baselines() -> impl Iterator<Item = Method> {
        REGISTRY.iter().filter(|i| i.baseline).map(|i| i.method)
    }

    /// Whether the method is the harmonic field of the thesis: the untrained
    /// `harmonic` and the trained `offline` and `online` (they share the
    /// map and the controller, and run in the worker's HAPF runner).
    pub fn is_hapf(self) -> bool {
        matches!(self, Method::Harmonic | Method::Offline | Method::Online)
    }
}

/// A method with its settings: what a job asks a worker to run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Planner {
    /// k = α·1: it depends on none of the HAPF axes, so it runs once per
    /// cost configuration and seed, and the report shows it beside every
    /// HAPF configuration.
    Harmonic,
    Offline(HapfParams),
    /// The online law; the HAPF settings give its basis grid and overlap,
    /// and the offline training when it starts from the offline weights.
    Online(HapfParams, OnlineParams),
    Ceiling(CeilingParams),
    /// Energy training on the `[hapf]` grid, overlap and samples (its γ is
    /// not used: the barrier weight takes its place).
    Energy(HapfParams, EnergyParams),
    RrtStar(RrtParams),
    Optimal(OptimalParams),
}

impl Planner {
    pub fn method(&self) -> Method {
        match self {
            Planner::Harmonic => Method::Harmonic,
            Planner::Offline(_) => Method::Offline,
            Planner::Online(..) => Method::Online,
            Planner::Ceiling(_) => Method::Ceiling,
            Planner::Energy(..) => Method::Energy,
            Planner::RrtStar(_) => Method::RrtStar,
            Planner::Optimal(_) => Method::Optimal,
        }
    }

    /// The HAPF settings, for the methods that have them.
    pub fn hapf(&self) -> Option<&HapfParams> {
        match self {
            Planner::Offline(h) | Planner::Online(h, _) | Planner::Energy(h, _) => Some(h),
            Planner::Harmonic | Planner::Ceiling(_) | Planner::RrtStar(_) | Planner::Optimal(_) => None,
        }
    }

    /// γ, the weight of the thesis's W(k), for the methods that use it.
    pub fn gamma(&self) -> Option<f64> {
        match self {
            Planner::Offline(h) | Planner::Online(h, _) => Some(h.gamma),
            _ => None,
        }
    }

    /// The HAPF settings to change, for the methods that have them.
    pub fn hapf_mut(&mut self) -> Option<&mut HapfParams> {
        match self {
            Planner::Offline(h) | Planner::Online(h, _) | Planner::Energy(h, _) => Some(h),
            Planner::Harmonic | Planner::Ceiling(_) | Planner::RrtStar(_) | Planner::Optimal(_) => None,
        }
    }

    /// (ε, K) of the gain box ε·α ≤ k_i ≤ K·α, for the methods beyond the
    /// thesis that hold k in one (DESIGN.md section 13).
    pub fn gain_box(&self) -> Option<(f64, f64)> {
        match self {
            Planner::Ceiling(c) => Some((c.k_floor, c.k_cap)),
            Planner::Energy(_, e) => Some((e.k_floor, e.k_cap)),
            _ => None,
        }
    }

    /// b, the weight of the barrier W(k) in energy's running cost.
    pub fn barrier(&self) -> Option<f64> {
        match self {
            Planner::Energy(_, e) => Some(e.barrier),
            _ => None,
        }
    }

    /// The online law's settings.
    pub fn online(&self) -> Option<&OnlineParams> {
        match self {
            Planner::Online(_, o) => Some(o),
            _ => None,
        }
    }

    /// The planner of `method` with every setting at its default.
    pub fn default_for(method: Method) -> Planner {
        MethodSettings::DEFAULT.planner(method, &HapfParams::DEFAULT, &OnlineParams::DEFAULT)
    }
}

// The settings of the thesis's methods and the baselines (the two beyond
// the thesis are in crate::beyond). job.rs re-exports them.

/// How the offline training samples are drawn (DESIGN.md section 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Sampling {
    /// Uniform in W by rejection, a margin from every boundary (default).
    Uniform,
    /// The golden-angle set in the disk, mapped back through q⁻¹.
    Sunflower,
}

/// Where the online weights ŵ start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum OnlineInit {
    Zero,
    Offline,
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

/// The online adaptive law's settings (DESIGN.md section 7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OnlineParams {
    /// a in ẇ = -a σ e / (σᵀσ + 1)².
    pub learning_rate: f64,
    /// c in the width formula, 2 online by default.
    pub width_factor: f64,
    pub init: OnlineInit,
}

/// RRT* settings (OMPL defaults, DESIGN.md section 9).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RrtParams {
    pub iterations: usize,
    /// Optional wall-time budget [s]; the iteration budget always applies.
    /// Off by default, because a time budget makes rows machine-dependent.
    pub time_budget_s: Option<f64>,
    /// Steering range as a fraction of the workspace extent (OMPL: 0.2).
    pub range_factor: f64,
    pub goal_bias: f64,
    /// k_rrt = rewire_factor · 2^(d+1) e (1 + 1/d) (OMPL: 1.1).
    pub rewire_factor: f64,
}

/// Fast-marching settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OptimalParams {
    /// Grid spacing [m].
    pub resolution: f64,
    /// Also solve at twice the spacing and extrapolate T to spacing 0.
    pub extrapolate: bool,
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
}

impl OnlineParams {
    /// a = 10, the 2 ln λ width, ŵ starting at zero (DESIGN.md section 7).
    pub const DEFAULT: OnlineParams = OnlineParams { learning_rate: 10.0, width_factor: 2.0, init: OnlineInit::Zero };
}

impl RrtParams {
    /// 20,000 iterations and OMPL's defaults: range 0.2 x extent, goal bias 0.05, rewire factor 1.1.
    pub const DEFAULT: RrtParams =
        RrtParams { iterations: 20000, time_budget_s: None, range_factor: 0.2, goal_bias: 0.05, rewire_factor: 1.1 };
}

impl OptimalParams {
    /// 0.01 m, extrapolated from 0.01 and 0.02 m.
    pub const DEFAULT: OptimalParams = OptimalParams { resolution: 0.01, extrapolate: true };
}

/// The method sections of a sweep file, validated: the axes (lists) and
/// the settings that are not axes.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodSettings {
    /// `[hapf]` axes: G, λ, γ, N.
    pub grid: Vec<usize>,
    pub overlap: Vec<f64>,
    pub gamma: Vec<f64>,
    pub samples: Vec<usize>,
    /// The `[hapf]` settings that are not axes; its grid, overlap, γ and N
    /// are the first values of the axes.
    pub hapf: HapfParams,
    /// `[online]`: the learning-rate axis, and the rest.
    pub learning_rate: Vec<f64>,
    pub online: OnlineParams,
    pub rrt: RrtParams,
    pub optimal: OptimalParams,
    /// `[ceiling]`: the k_floor (ε) and k_cap (K) axes, and the rest.
    pub k_floor: Vec<f64>,
    pub k_cap: Vec<f64>,
    pub ceiling: CeilingParams,
    /// `[energy]`: the barrier-weight axis, and the rest.
    pub barrier: Vec<f64>,
    pub energy: EnergyParams,
}

/// One job's worth of planners before the cost configuration and the seed
/// are chosen: the axis part of the configuration name ("" for none), and
/// whether it runs once per seed.
#[derive(Debug, Clone, PartialEq)]
pub struct JobPlan {
    pub label: String,
    pub seeded: bool,
    pub planners: Vec<Planner>,
}

/// `1` for 1.0, `0.5` for 0.5: short, and lossless (Rust's shortest form).
pub fn num(x: f64) -> String {
    format!("{x}")
}

impl MethodSettings {
    /// Every section at its default (one value per axis).
    pub const DEFAULT: MethodSettings = MethodSettings {
        grid: Vec::new(),
        overlap: Vec::new(),
        gamma: Vec::new(),
        samples: Vec::new(),
        hapf: HapfParams::DEFAULT,
        learning_rate: Vec::new(),
        online: OnlineParams::DEFAULT,
        rrt: RrtParams::DEFAULT,
        optimal: OptimalParams::DEFAULT,
        k_floor: Vec::new(),
        k_cap: Vec::new(),
        ceiling: CeilingParams::DEFAULT,
        barrier: Vec::new(),
        energy: EnergyParams::DEFAULT,
    };

    /// The planner of `method` at these settings, with the HAPF and online
    /// axis values of one configuration.
    fn planner(&self, method: Method, hapf: &HapfParams, online: &OnlineParams) -> Planner {
        match method {
            Method::Harmonic => Planner::Harmonic,
            Method::Offline => Planner::Offline(*hapf),
            Method::Online => Planner::Online(*hapf, *online),
            Method::Ceiling => Planner::Ceiling(self.ceiling),
            Method::Energy => Planner::Energy(*hapf, self.energy),
            Method::RrtStar => Planner::RrtStar(self.rrt),
            Method::Optimal => Planner::Optimal(self.optimal),
        }
    }

    /// The jobs the requested methods need, per cost configuration and seed:
    /// the thesis methods share one job per HAPF configuration (the
    /// learning rate is an axis only when `online` is requested); every
    /// other method gets its own.
    pub fn job_plans(&self, methods: &[Method]) -> Vec<JobPlan> {
        let mut plans = Vec::new();
        let thesis: Vec<Method> = methods.iter().copied().filter(|m| m.info().group == Group::Thesis).collect();
        if !thesis.is_empty() {
            let rates: Vec<Option<f64>> = if thesis.contains(&Method::Online) {
                self.learning_rate.iter().map(|a| Some(*a)).collect()
            } else {
                vec![None]
            };
            for &grid in &self.grid {
                for &overlap in &self.overlap {
                    for &gamma in &self.gamma {
                        for &samples in &self.samples {
                            for rate in &rates {
                                let hapf = HapfParams { grid, overlap, gamma, samples, ..self.hapf };
                                let online = OnlineParams { learning_rate: rate.unwrap_or(self.online.learning_rate), ..self.online };
                                let mut label = format!("g{grid}_l{}_gam{}_n{samples}", num(overlap), num(gamma));
                                if let Some(a) = rate {
                                    label.push_str(&format!("_a{}", num(*a)));
                                }
                                let planners = thesis.iter().map(|m| self.planner(*m, &hapf, &online)).collect();
                                plans.push(JobPlan { label, seeded: true, planners });
                            }
                        }
                    }
                }
            }
        }
        for m in methods.iter().filter(|m| m.info().group == Group::Alone) {
            match m {
                // ε x K: one job each, no seed (fast marching and the
                // projection are deterministic).
                Method::Ceiling => {
                    for &k_floor in &self.k_floor {
                        for &k_cap in &self.k_cap {
                            let p = Planner::Ceiling(CeilingParams { k_floor, k_cap, ..self.ceiling });
                            let label = format!("ceiling_kf{}_kc{}", num(k_floor), num(k_cap));
                            plans.push(JobPlan { label, seeded: false, planners: vec![p] });
                        }
                    }
                }
                // G x λ x N x b, per seed (the samples are drawn).
                Method::Energy => {
                    for &grid in &self.grid {
                        for &overlap in &self.overlap {
                            for &samples in &self.samples {
                                for &barrier in &self.barrier {
                                    let hapf = HapfParams { grid, overlap, samples, ..self.hapf };
                                    let p = Planner::Energy(hapf, EnergyParams { barrier, ..self.energy });
                                    let label = format!("energy_g{grid}_l{}_n{samples}_bar{}", num(overlap), num(barrier));
                                    plans.push(JobPlan { label, seeded: true, planners: vec![p] });
                                }
                            }
                        }
                    }
                }
                _ => {
                    let planner = self.planner(*m, &self.hapf, &self.online);
                    plans.push(JobPlan { label: String::new(), seeded: m.info().seeded, planners: vec![planner] });
                }
            }
        }
        plans
    }
}

/// What section validation needs to know of the rest of the sweep.
pub struct SectionContext<'a> {
    pub check: Checker<'a>,
    pub methods: &'a [Method],
    /// The workspace's larger side [m].
    pub extent: f64,
}

/// The method sections as written in a sweep file: each a table of its own,
/// with `deny_unknown_fields` and every field defaulted.
#[derive(Default)]
pub struct RawSections {
    hapf: RawHapf,
    online: RawOnline,
    rrt_star: RawRrt,
    optimal: RawOptimal,
    ceiling: RawCeiling,
    energy: RawEnergy,
}

/// The names of the method sections.
pub const SECTIONS: [&str; 6] = ["hapf", "online", "rrt_star", "optimal", "ceiling", "energy"];

/// One section's table as its raw struct; an error names the section.
fn section<T: serde::de::DeserializeOwned + Default>(file: &str, name: &str, v: Option<toml::Value>) -> Result<T, InputError> {
    match v {
        None => Ok(T::default()),
        Some(v) => v.try_into().map_err(|e: toml::de::Error| InputError::new(file, format!("[{name}]"), e.message().to_string())),
    }
}

impl RawSections {
    /// Takes the method sections out of a sweep file's remaining top-level
    /// keys; any key left over is not a field of a sweep file.
    pub fn from_table(file: &str, mut rest: toml::Table) -> Result<RawSections, InputError> {
        let raw = RawSections {
            hapf: section(file, "hapf", rest.remove("hapf"))?,
            online: section(file, "online", rest.remove("online"))?,
            rrt_star: section(file, "rrt_star", rest.remove("rrt_star"))?,
            optimal: section(file, "optimal", rest.remove("optimal"))?,
            ceiling: section(file, "ceiling", rest.remove("ceiling"))?,
            energy: section(file, "energy", rest.remove("energy"))?,
        };
        match rest.keys().next() {
            Some(k) => Err(InputError::new(file, k.as_str(), format!("unknown field `{k}` (method sections: {})", SECTIONS.join(", ")))),
            None => Ok(raw),
        }
    }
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
struct RawCeiling {
    k_floor: Vec<f64>,
    k_cap: Vec<f64>,
    resolution: f64,
    tikhonov: f64,
}

impl Default for RawCeiling {
    fn default() -> Self {
        let d = CeilingParams::DEFAULT;
        RawCeiling { k_floor: vec![d.k_floor], k_cap: vec![d.k_cap], resolution: d.resolution, tikhonov: d.tikhonov }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawEnergy {
    barrier: Vec<f64>,
    k_floor: f64,
    k_cap: f64,
    tikhonov: f64,
    iterations: i64,
    ridge: f64,
    blend: f64,
    window: f64,
    pin_weight: f64,
    selection_starts: i64,
}

impl Default for RawEnergy {
    fn default() -> Self {
        let d = EnergyParams::DEFAULT;
        RawEnergy {
            barrier: vec![d.barrier],
            k_floor: d.k_floor,
            k_cap: d.k_cap,
            tikhonov: d.tikhonov,
            iterations: d.iterations as i64,
            ridge: d.ridge,
            blend: d.blend,
            window: d.window,
            pin_weight: d.pin_weight,
            selection_starts: d.selection_starts as i64,
        }
    }
}

impl RawSections {
    /// Validates every method section; each error names the file, the field
    /// and the problem.
    pub fn validate(&self, ctx: &SectionContext) -> Result<MethodSettings, InputError> {
        let c = &ctx.check;
        let h = &self.hapf;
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
        if ctx.methods.contains(&Method::Offline) {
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
        let hapf = HapfParams {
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
        let learning_rate = c.positives("[online].learning_rate", &self.online.learning_rate)?;
        let init = match self.online.init.as_str() {
            "zero" => OnlineInit::Zero,
            "offline" => OnlineInit::Offline,
            s => return Err(c.err("[online].init", format!("unknown init `{s}`; known: zero, offline"))),
        };
        let online = OnlineParams {
            learning_rate: learning_rate[0],
            width_factor: c.positive("[online].width_factor", self.online.width_factor)?,
            init,
        };
        let q = &self.rrt_star;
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
            resolution: c.positive("[optimal].resolution", self.optimal.resolution)?,
            extrapolate: self.optimal.extrapolate,
        };
        if ctx.methods.contains(&Method::Optimal) && ctx.extent / optimal.resolution > 20000.0 {
            return Err(c.err(
                "[optimal].resolution",
                format!("{} gives more than 20000 cells a side on a workspace {} wide", optimal.resolution, ctx.extent),
            ));
        }
        let cs = &self.ceiling;
        let k_floor = c.positives("[ceiling].k_floor", &cs.k_floor)?;
        let k_cap = c.positives("[ceiling].k_cap", &cs.k_cap)?;
        if let Some((f, k)) = k_floor.iter().flat_map(|f| k_cap.iter().map(move |k| (*f, *k))).find(|(f, k)| f >= k) {
            return Err(c.err("[ceiling].k_cap", format!("every k_cap must exceed every k_floor (the box ε·α <= k <= K·α), got k_floor {f} and k_cap {k}")));
        }
        let ceiling = CeilingParams {
            k_floor: k_floor[0],
            k_cap: k_cap[0],
            resolution: c.positive("[ceiling].resolution", cs.resolution)?,
            tikhonov: c.positive("[ceiling].tikhonov", cs.tikhonov)?,
            ..CeilingParams::DEFAULT
        };
        if ctx.methods.contains(&Method::Ceiling) && ctx.extent / ceiling.resolution > 20000.0 {
            return Err(c.err(
                "[ceiling].resolution",
                format!("{} gives more than 20000 cells a side on a workspace {} wide", ceiling.resolution, ctx.extent),
            ));
        }
        let e = &self.energy;
        let barrier = c.positives("[energy].barrier", &e.barrier)?;
        let (ek_floor, ek_cap) = (c.positive("[energy].k_floor", e.k_floor)?, c.positive("[energy].k_cap", e.k_cap)?);
        if ek_floor >= ek_cap {
            return Err(c.err("[energy].k_cap", format!("must exceed [energy].k_floor {ek_floor}, got {ek_cap}")));
        }
        if !(e.blend.is_finite() && e.blend > 0.0 && e.blend <= 1.0) {
            return Err(c.err("[energy].blend", format!("must be in (0, 1], got {}", e.blend)));
        }
        if ctx.methods.contains(&Method::Energy) {
            if let Some(n) = samples.iter().find(|n| **n < gmax * gmax) {
                return Err(c.err(
                    "[hapf].samples",
                    format!("{n} samples are fewer than the {} basis functions of grid {gmax}; least squares would be underdetermined", gmax * gmax),
                ));
            }
        }
        let energy = EnergyParams {
            barrier: barrier[0],
            k_floor: ek_floor,
            k_cap: ek_cap,
            tikhonov: c.positive("[energy].tikhonov", e.tikhonov)?,
            iterations: c.count("[energy].iterations", e.iterations)?,
            ridge: c.nonnegative("[energy].ridge", e.ridge)?,
            blend: e.blend,
            window: c.positive("[energy].window", e.window)?,
            pin_weight: c.positive("[energy].pin_weight", e.pin_weight)?,
            selection_starts: c.count("[energy].selection_starts", e.selection_starts)?,
            ..EnergyParams::DEFAULT
        };
        Ok(MethodSettings {
            grid,
            overlap: h.overlap.clone(),
            gamma,
            samples,
            hapf,
            learning_rate,
            online,
            rrt,
            optimal,
            k_floor,
            k_cap,
            ceiling,
            barrier,
            energy,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registry_names_are_unique_and_parse_back() {
        for m in Method::ALL {
            assert_eq!(Method::parse(m.name()), Some(m));
            assert_eq!(m.info().method, m);
        }
        let mut names: Vec<_> = REGISTRY.iter().map(|i| i.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), REGISTRY.len());
        assert_eq!(Method::parse("astar"), None);
    }

    #[test]
    fn every_method_has_a_default_planner_of_its_own_kind() {
        for m in Method::ALL {
            let p = Planner::default_for(m);
            assert_eq!(p.method(), m);
            // The [hapf] settings travel with the methods that use them:
            // the thesis's training group, and energy (its grid, overlap, samples).
            assert_eq!(p.hapf().is_some(), m.info().group == Group::Thesis || m == Method::Energy, "{}", m.name());
        }
    }

    #[test]
    fn thesis_methods_share_one_job_per_configuration_and_baselines_get_their_own() {
        let s = MethodSettings {
            grid: vec![6, 8],
            overlap: vec![0.3, 0.5],
            gamma: vec![1.0],
            samples: vec![500],
            learning_rate: vec![1.0, 10.0],
            ..MethodSettings::DEFAULT
        };
        let plans = s.job_plans(&[Method::Harmonic, Method::Offline, Method::Online, Method::RrtStar, Method::Optimal]);
        assert_eq!(plans.len(), 2 * 2 * 2 + 3, "offline and online share a job per configuration and learning rate");
        assert!(plans[..8].iter().all(|p| p.planners.len() == 2 && p.seeded));
        assert_eq!(plans[0].label, "g6_l0.3_gam1_n500_a1");
        let alone: Vec<_> = plans[8..].iter().map(|p| (p.planners[0].method(), p.label.as_str(), p.seeded)).collect();
        assert_eq!(alone, [(Method::Harmonic, "", true), (Method::RrtStar, "", true), (Method::Optimal, "", false)], "harmonic once per cost configuration and seed; optimal has no seed");
        let no_online = s.job_plans(&[Method::Offline]);
        assert_eq!((no_online.len(), no_online[0].label.as_str()), (4, "g6_l0.3_gam1_n500"), "the learning rate is no axis without online");
        let online = s.job_plans(&[Method::Online]);
        assert_eq!(online.len(), 2 * 2 * 2);
        assert_eq!(online[1].label, "g6_l0.3_gam1_n500_a10");
        assert_eq!(online[1].planners[0].online().map(|o| o.learning_rate), Some(10.0));
    }
}
