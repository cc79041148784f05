//! The one module of the bindings that uses hapf's internal APIs; lib.rs
//! sees plain data (points, rows as runs.csv cells, errors). When the
//! method registry, the worker's per-method code or runs.csv change, this
//! file is what adapts. The entry points, and why each:
//! - [`Sweep::load`], [`Sections::job_plans`] and
//!   [`hapf_coordinator::expand::expand`]: the jobs `coordinator plan`
//!   builds, so that [`plan_one`] runs one of them from one start;
//! - [`run_job_guarded`]: one job, the entry point `plan` and the worker
//!   share (a panic becomes failed rows there);
//! - [`HarmonicMap::build`] and `eval`: what `coordinator probe` evaluates;
//! - the policies of `hapf_worker::hapf` (the harmonic controller, offline
//!   training, `ceiling`, `energy`) and [`rollout`], for [`PolicyState`];
//! - [`service::run`] with a [`WorkerCommand`], and the worker's job loop;
//! - [`header`] and [`RunRow::record`]: a row exactly as runs.csv has it.
//!
//! Which methods there are, which have a policy and which have a seed comes
//! from the registry ([`Method::ALL`], [`MethodInfo`]), never from a list
//! written here.
//!
//! [`Sections::job_plans`]: hapf_proto::methods::Sections::job_plans
//! [`MethodInfo`]: hapf_proto::methods::MethodInfo

use hapf_coordinator::expand::{cost_config, expand};
use hapf_coordinator::output::read_runs;
use hapf_coordinator::service::{self, RunOptions, RunSummary, WorkerCommand};
use hapf_proto::job::{HapfParams, Job, JobResult, Method, Planner, RunRow};
use hapf_proto::row::header;
use hapf_proto::sweep::Sweep;
use hapf_proto::workspace::Workspace;
use hapf_proto::{Error, InputError};
use hapf_worker::hapf::ceiling::CeilingPlan;
use hapf_worker::hapf::controller::{Controller, Harmonic, Policy};
use hapf_worker::hapf::energy::{train_energy_on_map, EnergyPolicy, EnergySetup};
use hapf_worker::hapf::rollout::{rollout, PolicyFlow};
use hapf_worker::hapf::roadmap::RoadmapPolicy;
use hapf_worker::hapf::runner::train_offline;
use hapf_worker::hapf::training;
use hapf_worker::map::harmonic_map::{HarmonicMap, DEFAULT_BOUNDARY_PANELS};
use hapf_worker::run_job::run_job_guarded;
use nalgebra::Vector2;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// A method by name; the message is the sweep file's for an unknown method.
pub fn method(name: &str) -> Result<Method, InputError> {
    Method::parse(name).ok_or_else(|| InputError::new("method", "", format!("unknown method `{name}`; known: {}", Method::known_names())))
}

/// The names of every method, in registry order.
pub fn method_names() -> Vec<&'static str> {
    Method::ALL.iter().map(|m| m.name()).collect()
}

/// The sweep with `method` in its list (so that a method the file does not
/// list can still be planned with its section's settings or the defaults).
fn with_method(sweep: &Sweep, method: Method) -> Sweep {
    let mut s = sweep.clone();
    if !s.methods.contains(&method) {
        s.methods.push(method);
    }
    s
}

/// The configurations of `method` in `sweep`, in the order of the axes
/// (the first value of every axis first): the `config` column of its rows.
pub fn configs(sweep: &Sweep, method: Method) -> Vec<String> {
    let s = with_method(sweep, method);
    let plans = s.settings.job_plans(&s.methods);
    let mut out = Vec::new();
    for cost in s.cost_params() {
        for plan in plans.iter().filter(|p| p.planners.iter().any(|q| q.method() == method)) {
            out.push(if plan.label.is_empty() { cost_config(&cost) } else { format!("{}_{}", plan.label, cost_config(&cost)) });
        }
    }
    out
}

/// One job of the sweep's expansion and the planner asked for in it.
#[derive(Debug, Clone)]
pub struct Choice {
    /// The job as `coordinator plan` runs it: every start of the sweep.
    pub job: Job,
    pub planner: Planner,
}

/// The goal a call plans towards: `goal` if given (it must be one of the
/// sweep's goals: each is its own set of jobs), else the goal of the first
/// query from `start` (bit for bit), else the first query's goal. A sweep
/// of one goal (`goal` with `starts`) has only that one.
pub fn goal_for(sweep: &Sweep, goal: Option<[f64; 2]>, start: Option<[f64; 2]>) -> Result<[f64; 2], InputError> {
    let bits = |p: [f64; 2]| p.map(f64::to_bits);
    match goal {
        Some(g) if sweep.queries.iter().any(|q| bits(q.goal) == bits(g)) => Ok(g),
        Some(g) => Err(InputError::new(
            "goal",
            "",
            format!("({}, {}) is not a goal of {}; its {} goals are its queries' (Sweep.goals)", g[0], g[1], sweep.file.display(), sweep.goals().len()),
        )),
        None => {
            let from = start.and_then(|s| sweep.queries.iter().find(|q| bits(q.start) == bits(s)));
            Ok(from.or(sweep.queries.first()).map_or([f64::NAN; 2], |q| q.goal))
        }
    }
}

/// The job `coordinator plan` builds for `method` in configuration
/// `config` (default: the first, [`configs`]), `seed` and `goal` (one of
/// the sweep's, [`goal_for`]). A method without a seed (`optimal`,
/// `ceiling`) has one job, carrying the sweep's first seed, whatever
/// `seed` says; a seeded method may take a seed the sweep does not list
/// (its job is the one the expansion would build for it).
pub fn choose(sweep: &Sweep, method: Method, seed: u64, config: Option<&str>, goal: [f64; 2]) -> Result<Choice, InputError> {
    let names = configs(sweep, method);
    let config = match config {
        None => names.first().cloned().ok_or_else(|| InputError::new(sweep.file.display().to_string(), "", format!("no configuration runs {}", method.name())))?,
        Some(c) if names.iter().any(|n| n == c) => c.to_string(),
        Some(c) => {
            return Err(InputError::new(
                "config",
                "",
                format!("`{c}` is not a configuration of {} in {}; there are: {}", method.name(), sweep.file.display(), names.join(", ")),
            ))
        }
    };
    let file = sweep.file.display().to_string();
    // A sweep with a job over [service].max_job_memory is refused whole,
    // as `coordinator plan` refuses it (the same message).
    let jobs = expand(sweep).map_err(|e| InputError::new(&file, "", e))?;
    hapf_proto::resources::check_sweep(&sweep.file, sweep.service.max_job_memory, &jobs)?;
    let mut s = with_method(sweep, method);
    let seed = if method.info().seeded { seed } else { s.seeds[0] };
    if !s.seeds.contains(&seed) {
        s.seeds.push(seed);
    }
    let jobs = expand(&s).map_err(|e| InputError::new(&file, "", e))?;
    let job = jobs
        .into_iter()
        .find(|j| j.config == config && j.seed == seed && j.goal.map(f64::to_bits) == goal.map(f64::to_bits) && j.method_tags().contains(&method))
        .ok_or_else(|| InputError::new(&file, "", format!("no job runs {} in `{config}` with seed {seed} to the goal ({}, {})", method.name(), goal[0], goal[1])))?;
    // An unlisted method or seed adds a job the file's check did not see.
    hapf_proto::resources::check_sweep(&sweep.file, sweep.service.max_job_memory, std::slice::from_ref(&job))?;
    let planner = job.methods.iter().copied().find(|p| p.method() == method);
    let planner = planner.ok_or_else(|| InputError::new(&file, "", format!("job {} has no {} planner", job.id, method.name())))?;
    Ok(Choice { job, planner })
}

/// A start given from outside: finite and in the free space (the sweep
/// file's rule and message for `starts`).
pub fn check_start(ws: &Workspace, p: [f64; 2]) -> Result<[f64; 2], InputError> {
    if !(p[0].is_finite() && p[1].is_finite()) {
        return Err(InputError::new("start", "", format!("must be finite, got {p:?}")));
    }
    if ws.clearance(p) <= 0.0 {
        return Err(InputError::new(
            "start",
            "",
            format!("{p:?} is not in the free space of workspace `{}` (inside an obstacle or outside the boundary)", ws.name),
        ));
    }
    Ok(p)
}

/// A row and its path: what `plan` and `Policy.rollout` return.
#[derive(Debug, Clone)]
pub struct Planned {
    pub row: RunRow,
    /// (t, x, y) along the path; t is NaN for the baselines' polylines.
    pub points: Vec<[f64; 3]>,
}

impl Planned {
    /// The row as runs.csv writes it: (column, cell) in column order.
    pub fn record(&self) -> Vec<(String, String)> {
        header().into_iter().zip(self.row.record()).filter(|(c, _)| !c.starts_with('_')).collect()
    }

    pub fn status(&self) -> &'static str {
        self.row.status.name()
    }

    /// Whether the path carries simulated times: a rollout (every method
    /// but the baselines, whose polylines have none).
    pub fn has_times(&self) -> bool {
        match self.points.first() {
            Some(p) => !p[0].is_nan(),
            None => !self.row.method.info().baseline,
        }
    }
}

/// The sweep's index of `start` in the job (its query's, bit for bit):
/// the row's `start_index`; 0 for a start the job does not hold.
fn start_index(job: &Job, start: [f64; 2]) -> usize {
    let at = job.starts.iter().position(|s| s[0].to_bits() == start[0].to_bits() && s[1].to_bits() == start[1].to_bits());
    at.map_or(0, |at| job.start_index(at))
}

/// The job of `c` from `start` alone, keeping the start's index in the
/// sweep: no row depends on the job's other starts (the rollouts, the
/// training, the PRM* roadmap and the fast-marching solve do not read
/// them, and RRT* draws from the stream of the start's index,
/// `hapf_worker::baselines::rrt_rng`; python/tests/test_plan.py checks
/// every method), so this is the row `coordinator plan` writes.
fn one_start_job(c: &Choice, start: [f64; 2]) -> Job {
    let mut job = c.job.clone();
    job.methods = vec![c.planner];
    job.start_indices = vec![start_index(&c.job, start)];
    job.starts = vec![start];
    job
}

/// The row of `job`'s result (one start, one method) and its path.
fn pick(job: &Job, res: JobResult) -> Planned {
    let method = job.methods[0].method();
    let points = res.trajectories.into_iter().find(|t| t.method == method).map_or_else(Vec::new, |t| t.points);
    let row = res.rows.into_iter().find(|r| r.method == method);
    // run_job answers every (method, start) of its job; never reached.
    let row = row.unwrap_or_else(|| RunRow::template(job, &job.methods[0], 0).failed("the job returned no row for this start"));
    Planned { row, points }
}

/// Plans `c` from `start` as `coordinator plan` does (the same job, the
/// same code), returning the row it writes, timings aside.
pub fn plan_one(c: &Choice, start: [f64; 2]) -> Planned {
    let job = one_start_job(c, start);
    let res = run_job_guarded(&job);
    pick(&job, res)
}

/// The harmonic map of a workspace at `[map]`'s defaults, with `boundary_panels` (probe's 800 by default).
pub fn build_map(ws: &Workspace, boundary_panels: Option<usize>) -> Result<HarmonicMap, String> {
    let params = hapf_proto::job::MapParams { boundary_panels: boundary_panels.unwrap_or(DEFAULT_BOUNDARY_PANELS), ..hapf_proto::job::MapParams::DEFAULT };
    HarmonicMap::build(ws, &params).map_err(|e| e.to_string())
}

/// q and J_q at every point (row-major J: j11, j12, j21, j22 with
/// j12 = ∂q_x/∂y, probe's order), NaN outside the open free space, in
/// parallel: the values of `coordinator probe`, bit for bit.
pub fn map_points(map: &HarmonicMap, pts: &[[f64; 2]], q: &mut [f64], j: &mut [f64]) {
    let ws = map.workspace();
    q.par_chunks_mut(2).zip(j.par_chunks_mut(4)).zip(pts.par_iter()).with_min_len(256).for_each(|((q, j), p)| {
        if ws.is_free(*p) {
            let (qv, jm) = map.eval(Vector2::new(p[0], p[1]));
            q.copy_from_slice(&[qv.x, qv.y]);
            j.copy_from_slice(&[jm[(0, 0)], jm[(0, 1)], jm[(1, 0)], jm[(1, 1)]]);
        } else {
            q.fill(f64::NAN);
            j.fill(f64::NAN);
        }
    });
}

/// A trained policy k(p) of one method.
enum Trained {
    Harmonic,
    Offline(training::Trained),
    /// The method's preparation: its per-start policy flies a rollout as
    /// the worker's rows do, its whole-grid policy serves fields and values
    /// over the workspace.
    Ceiling(Box<CeilingPlan>),
    Energy(EnergyPolicy),
    /// It borrows its workspace: [`interned`]'s copy, which lives as long
    /// as the process.
    Roadmap(RoadmapPolicy<'static>),
}

/// A copy of `ws` that lives as long as the process, one per distinct
/// workspace (so that a policy that borrows its workspace, `roadmap`'s, can
/// be kept; training many policies on one workspace keeps one copy).
fn interned(ws: &Workspace) -> &'static Workspace {
    static KEPT: Mutex<Vec<&'static Workspace>> = Mutex::new(Vec::new());
    let mut kept = KEPT.lock().unwrap_or_else(|e| e.into_inner());
    match kept.iter().find(|w| **w == ws) {
        Some(w) => w,
        None => {
            let w: &'static Workspace = Box::leak(Box::new(ws.clone()));
            kept.push(w);
            w
        }
    }
}

/// The methods with a fixed policy: those the registry gives a role in the
/// report's decomposition of the gap (the untrained field, a learned critic,
/// the ceiling), in registry order. [`train_policy`] trains each of them
/// (its match names every planner, so a new method must be placed there).
pub fn policy_methods() -> Vec<Method> {
    Method::ALL.into_iter().filter(|m| m.info().role.is_some()).collect()
}

/// A policy trained once from a sweep's job and reused: its map, its
/// controller's γ, and what training produced.
pub struct PolicyState {
    pub choice: Choice,
    map: Arc<HarmonicMap>,
    /// The controller's γ: the configuration's for `offline` (its policy
    /// improvement uses it), the default for the others (as the worker).
    gamma: f64,
    /// Whether the controller's frames carry the vortex columns (the
    /// `circulation` setting of `ceiling`, `energy` and `roadmap`, as the worker).
    circulation: bool,
    trained: Trained,
    /// Training's wall time (NaN for `harmonic`, which trains nothing).
    pub train_s: f64,
    /// The `iterations` column: policy evaluations of the training.
    pub iterations: u64,
}

/// Trains the policy of `c` as the worker does in its job (the same map,
/// controller, samples, basis and training: the worker's own functions).
/// Fails with the method's reason.
pub fn train_policy(c: &Choice) -> Result<PolicyState, String> {
    let job = &c.job;
    let map = HarmonicMap::shared(&job.workspace, &job.map).map_err(|e| e.to_string())?;
    // γ and circulation as `hapf::runner` (offline) and `run_prepared_in`
    // (ceiling, energy, roadmap) set them.
    let (gamma, circulation) = match &c.planner {
        Planner::Offline(h) => (h.gamma, false),
        Planner::Ceiling(p) => (HapfParams::DEFAULT.gamma, p.circulation > 0.0),
        Planner::Energy(s) => (HapfParams::DEFAULT.gamma, s.energy.circulation > 0.0),
        Planner::Roadmap(p) => (HapfParams::DEFAULT.gamma, p.circulation > 0.0),
        _ => (HapfParams::DEFAULT.gamma, false),
    };
    let ctl = Controller::new(&*map, job.goal, &job.cost, gamma)?.with_circulation(circulation).with_tau(job.map.tau);
    let t = Instant::now();
    let (trained, iterations) = match &c.planner {
        Planner::Harmonic(_) => (Trained::Harmonic, 0),
        Planner::Offline(h) => {
            let tr = train_offline(job, h, &map, &ctl)?;
            let n = tr.iterations.len() as u64;
            (Trained::Offline(tr), n)
        }
        Planner::Ceiling(p) => {
            let plan = CeilingPlan::prepare(&job.workspace, job.goal, &job.cost, p)?;
            plan.whole()?;
            (Trained::Ceiling(Box::new(plan)), 0)
        }
        Planner::Energy(s) => {
            let setup = EnergySetup { ws: &job.workspace, cost: &job.cost, rollout: &job.rollout, hapf: &s.hapf, params: &s.energy };
            let tr = train_energy_on_map(&map, &ctl, &setup, job.seed)?;
            (Trained::Energy(tr.policy), tr.iterations.len() as u64)
        }
        // `iterations` as hapf::roadmap::run writes it: the samples.
        Planner::Roadmap(p) => (Trained::Roadmap(RoadmapPolicy::train(interned(&job.workspace), job.goal, &job.cost, job.seed, p)?), p.samples as u64),
        other @ (Planner::Online(_) | Planner::RrtStar(_) | Planner::PrmStar(_) | Planner::Optimal(_)) => {
            return Err(format!("{} has no fixed policy to train (it is not one of {})", other.method().name(), policy_names()))
        }
    };
    let train_s = if matches!(trained, Trained::Harmonic) { f64::NAN } else { t.elapsed().as_secs_f64() };
    drop(ctl);
    Ok(PolicyState { choice: c.clone(), map, gamma, circulation, trained, train_s, iterations })
}

/// "harmonic, offline, ceiling, energy": [`policy_methods`] for messages.
pub fn policy_names() -> String {
    policy_methods().iter().map(|m| m.name()).collect::<Vec<_>>().join(", ")
}

impl PolicyState {
    fn controller(&self) -> Result<Controller<'_>, String> {
        let job = &self.choice.job;
        Ok(Controller::new(&*self.map, job.goal, &job.cost, self.gamma)?.with_circulation(self.circulation).with_tau(job.map.tau))
    }

    /// Calls `f` with the controller and the policy as a trait object.
    fn with_policy<R>(&self, f: impl FnOnce(&Controller, &dyn Policy) -> R) -> Result<R, String> {
        let ctl = self.controller()?;
        Ok(match &self.trained {
            Trained::Harmonic => f(&ctl, &Harmonic),
            Trained::Offline(t) => f(&ctl, &t.policy()),
            Trained::Ceiling(p) => f(&ctl, p.whole()?),
            Trained::Energy(p) => f(&ctl, p),
            Trained::Roadmap(p) => f(&ctl, p),
        })
    }

    /// The number of gains M + 1 (one per obstacle, plus the goal's).
    pub fn gains_len(&self) -> usize {
        self.map.punctures().len() + 1
    }

    /// Whether the policy's class has the vortex columns R beside P (its
    /// velocity is then u = P k + R w, with M + 1 weights w).
    pub fn circulation(&self) -> bool {
        self.circulation
    }

    /// The gains and u = P(p) k(p) (+ R(p) w(p) with circulation) at every
    /// point, in parallel: `gains` gets M + 1 values a point (k) and, with
    /// circulation, M + 1 more (w), `velocity` 2; NaN where p is not in the
    /// free space or the map is not valid there (as the worker's value field).
    pub fn field(&self, pts: &[[f64; 2]], gains: &mut [f64], velocity: &mut [f64]) -> Result<(), String> {
        let m = self.gains_len() * if self.circulation { 2 } else { 1 };
        let ws = &self.choice.job.workspace;
        self.with_policy(|ctl, policy| {
            gains.par_chunks_mut(m).zip(velocity.par_chunks_mut(2)).zip(pts.par_iter()).with_min_len(64).for_each(|((k, u), p)| {
                let frame = if ws.is_free(*p) { ctl.frame(Vector2::new(p[0], p[1])) } else { None };
                match frame {
                    Some(fr) => {
                        let kk = policy.gains(ctl, &fr);
                        let uu = &fr.pm * &kk;
                        k.copy_from_slice(kk.as_slice());
                        u.copy_from_slice(&[uu.x, uu.y]);
                    }
                    None => {
                        k.fill(f64::NAN);
                        u.fill(f64::NAN);
                    }
                }
            })
        })
    }

    /// The critic's value at every point, relative to the goal: wᵀφ(p) −
    /// wᵀφ(p0) for `offline`, the fast-marching T for `ceiling`, the
    /// structured V for `energy` (V(p0) = 0); NaN outside the free space,
    /// where T is not finite, and everywhere for `harmonic` (no critic) and
    /// `roadmap` (whose V is known at its samples only).
    pub fn value(&self, pts: &[[f64; 2]], out: &mut [f64]) {
        let ws = &self.choice.job.workspace;
        let goal = Vector2::new(self.choice.job.goal[0], self.choice.job.goal[1]);
        let v0 = match &self.trained {
            Trained::Offline(t) => t.value(goal),
            _ => 0.0,
        };
        // Built and kept at training, so this is the kept policy.
        let ceiling = match &self.trained {
            Trained::Ceiling(p) => p.whole().ok(),
            _ => None,
        };
        out.par_iter_mut().zip(pts.par_iter()).with_min_len(256).for_each(|(o, p)| {
            let v = Vector2::new(p[0], p[1]);
            *o = if !ws.is_free(*p) {
                f64::NAN
            } else {
                match &self.trained {
                    Trained::Harmonic => f64::NAN,
                    Trained::Offline(t) => t.value(v) - v0,
                    Trained::Ceiling(_) => ceiling.and_then(|c| c.critic.value(v)).unwrap_or(f64::NAN),
                    Trained::Energy(e) => e.critic.value(v),
                    // Its V is known at its samples only (the policy fits ∇V).
                    Trained::Roadmap(_) => f64::NAN,
                }
            };
        });
    }

    /// One closed-loop rollout from `start`, measured like the worker's
    /// rows: the row `plan` gives for this start, timings aside.
    pub fn rollout(&self, start: [f64; 2]) -> Planned {
        let job = one_start_job(&self.choice, start);
        let planner = self.choice.planner;
        let template = RunRow::template(&job, &planner, 0);
        let fly = |ctl: &Controller, policy: &dyn Policy| {
            let t = Instant::now();
            let r = rollout(&PolicyFlow { ctl, policy: &Dyn(policy) }, &job.workspace, start, job.goal, &job.cost, &job.rollout);
            (r, t.elapsed().as_secs_f64())
        };
        let flown = match &self.trained {
            Trained::Ceiling(plan) => self.controller().and_then(|ctl| plan.policy_at(start).map(|p| fly(&ctl, &p))),
            _ => self.with_policy(fly),
        };
        match flown {
            Err(e) => Planned { row: template.failed(e), points: Vec::new() },
            Ok((r, plan_s)) => {
                let mut row = hapf_worker::hapf::runner::fill(template, &r);
                (row.plan_s, row.train_s, row.iterations) = (plan_s, self.train_s, self.iterations);
                Planned { row, points: r.points }
            }
        }
    }
}

/// A `&dyn Policy` as a sized [`Policy`], for [`PolicyFlow`].
struct Dyn<'a>(&'a dyn Policy);

impl Policy for Dyn<'_> {
    fn gains(&self, ctl: &Controller, frame: &hapf_worker::hapf::controller::Frame) -> nalgebra::DVector<f64> {
        self.0.gains(ctl, frame)
    }
    fn supervised_fallback(&self, frame: &hapf_worker::hapf::controller::Frame) -> Option<nalgebra::DVector<f64>> {
        self.0.supervised_fallback(frame)
    }
}

/// Runs the sweep service (`coordinator run`) with workers started as
/// `worker` (None: $HAPF_WORKER or the `worker` executable).
pub fn run_sweep(sweep: &Path, out: &Path, workers: Option<usize>, resume: bool, worker: Option<(PathBuf, Vec<String>)>) -> Result<RunSummary, Error> {
    let mut opts = RunOptions::new(sweep, out);
    opts.workers = workers;
    opts.resume = resume;
    opts.worker = worker.map(|(program, args)| WorkerCommand { program, args });
    service::run(&opts)
}

/// The worker process's main (worker/main.rs without its address-space
/// cap and out-of-memory exit status): returns its exit status.
pub fn worker_main(args: Vec<String>) -> i32 {
    hapf_worker::service::job_loop::main_with_args(args)
}

/// Checks that `dir` holds a readable runs.csv, as `merge` and the report
/// read it: a bad line is an error naming the file and the line.
pub fn check_results(dir: &Path) -> Result<usize, InputError> {
    read_runs(&dir.join("runs.csv"), false).map(|rows| rows.len())
}

/// runs.csv's columns, without the `_end` marker.
pub fn run_columns() -> Vec<String> {
    header().into_iter().filter(|c| !c.starts_with('_')).collect()
}

/// The setting columns of runs.csv whose values are counts
/// (`Column::count`: grid, samples, milestones, ...), in header order.
pub fn count_columns() -> Vec<&'static str> {
    hapf_proto::methods::setting_columns().into_iter().filter(|c| c.count).map(|c| c.name).collect()
}

/// summary.csv's columns.
pub fn summary_columns() -> Vec<&'static str> {
    hapf_coordinator::summary::SUMMARY_COLUMNS.to_vec()
}

/// The columns that hold wall times.
pub fn timing_columns() -> Vec<&'static str> {
    hapf_coordinator::output::TIMING_COLUMNS.to_vec()
}
