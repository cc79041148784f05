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
//! - the worker's harness ([`harness::prepare`], [`harness::solve_row`]),
//!   for [`PolicyState`]: a policy is trained by its method's own `prepare`
//!   and flown by its own `solve`, and its row is made where every row is;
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
use hapf_report::output::read_runs;
use hapf_coordinator::service::{self, RunOptions, RunSummary, WorkerCommand};
use hapf_proto::job::{Job, JobResult, Method, Planner, RunRow};
use hapf_proto::row::header;
use hapf_proto::sweep::Sweep;
use hapf_proto::workspace::Workspace;
use hapf_proto::{Error, InputError};
use hapf_algorithms::field::fielded::Field;
use hapf_algorithms::shared::Shared;
use hapf_worker::harness;
use hapf_algorithms::map::harmonic_map::{HarmonicMap, DEFAULT_BOUNDARY_PANELS};
use hapf_algorithms::methods::Ready;
use hapf_algorithms::problem::Problem;
use hapf_worker::run_job::run_job_guarded;
use nalgebra::Vector2;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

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
/// `hapf_algorithms::baselines::rrt_rng`; python/tests/test_plan.py checks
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

/// The methods with a fixed policy: those the registry gives a role in the
/// report's decomposition of the gap (the untrained field, a learned critic,
/// the ceiling), in registry order. Their prepared state is a [`Field`].
pub fn policy_methods() -> Vec<Method> {
    Method::ALL.into_iter().filter(|m| m.info().role.is_some()).collect()
}

/// A policy trained once from a sweep's job and reused: the job's shared
/// settings and map, and what the method's `prepare` made.
pub struct PolicyState {
    pub choice: Choice,
    shared: Shared,
    ready: Ready,
    /// Training's wall time, as the rows' train_s (NaN for `harmonic`,
    /// which trains nothing).
    pub train_s: f64,
}

/// Trains the policy of `c` as the worker's harness prepares it (the same
/// `prepare`, the same map and controller), then builds its whole-workspace
/// policy, which fields and values read. Fails with the method's reason.
pub fn train_policy(c: &Choice) -> Result<PolicyState, String> {
    let problem = Problem::of_job(&c.job);
    let shared = Shared::of_job(&c.job);
    let (ready, train_s) = harness::prepare(&c.planner, &problem, &shared)?;
    let field = ready.prepared.field().ok_or_else(|| format!("{} has no fixed policy to train (it is not one of {})", c.planner.method().name(), policy_names()))?;
    field.with_whole(&mut |_| {})?;
    Ok(PolicyState { choice: c.clone(), shared, ready, train_s })
}

/// "harmonic, offline, ceiling, energy": [`policy_methods`] for messages.
pub fn policy_names() -> String {
    policy_methods().iter().map(|m| m.name()).collect::<Vec<_>>().join(", ")
}

impl PolicyState {
    /// Its prepared policy as a field ([`train_policy`] checked it is one).
    fn prepared_field(&self) -> Result<&dyn Field, String> {
        self.ready.prepared.field().ok_or_else(|| format!("{} has no fixed policy", self.choice.planner.method().name()))
    }

    /// The number of gains M + 1 (one per obstacle, plus the goal's).
    pub fn gains_len(&self) -> usize {
        self.prepared_field().map_or(0, |f| f.gains_len())
    }

    /// Whether the policy's class has the vortex columns R beside P (its
    /// velocity is then u = P k + R w, with M + 1 weights w).
    pub fn circulation(&self) -> bool {
        self.prepared_field().is_ok_and(|f| f.circulation())
    }

    /// The gains and u = P(p) k(p) (+ R(p) w(p) with circulation) at every
    /// point, in parallel: `gains` gets M + 1 values a point (k) and, with
    /// circulation, M + 1 more (w), `velocity` 2; NaN where p is not in the
    /// free space or the map is not valid there (as the worker's value field).
    pub fn field(&self, pts: &[[f64; 2]], gains: &mut [f64], velocity: &mut [f64]) -> Result<(), String> {
        let field = self.prepared_field()?;
        let m = field.gains_len() * if field.circulation() { 2 } else { 1 };
        let ws = &self.choice.job.workspace;
        let ctl = field.controller(&Problem::of_job(&self.choice.job), &self.shared)?;
        field.with_whole(&mut |policy| {
            gains.par_chunks_mut(m).zip(velocity.par_chunks_mut(2)).zip(pts.par_iter()).with_min_len(64).for_each(|((k, u), p)| {
                let frame = if ws.is_free(*p) { ctl.frame(Vector2::new(p[0], p[1])) } else { None };
                match frame {
                    Some(fr) => {
                        let kk = policy.gains(&ctl, &fr);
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
    /// where T is not finite, and everywhere for a method without a critic
    /// everywhere (`harmonic`; `roadmap`, whose V is known at its samples only).
    pub fn value(&self, pts: &[[f64; 2]], out: &mut [f64]) {
        let ws = &self.choice.job.workspace;
        let field = self.prepared_field().ok();
        out.par_iter_mut().zip(pts.par_iter()).with_min_len(256).for_each(|(o, p)| {
            *o = field.filter(|_| ws.is_free(*p)).map_or(f64::NAN, |f| f.value(Vector2::new(p[0], p[1])));
        });
    }

    /// One closed-loop rollout from `start`, through the harness: the row
    /// `plan` gives for this start, timings aside.
    pub fn rollout(&self, start: [f64; 2]) -> Planned {
        let job = one_start_job(&self.choice, start);
        let (row, points, _) = harness::solve_row(&job, &Problem::of_job(&job), &self.shared, &self.choice.planner, &self.ready, 0, self.train_s);
        Planned { row, points }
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
    hapf_report::summary::SUMMARY_COLUMNS.to_vec()
}

/// The columns that hold wall times.
pub fn timing_columns() -> Vec<&'static str> {
    hapf_report::output::TIMING_COLUMNS.to_vec()
}
