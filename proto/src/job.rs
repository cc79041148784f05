//! A job (everything a worker needs) and its result (the rows it produced).
//!
//! A job is one configuration and one seed: train once, then run every
//! requested method from every start. It carries the workspace description
//! itself, so a worker never reads a user's file. Its id is a hash of its
//! content ([`Job::content_id`]), so a job keeps its id across runs, orders
//! and machines; the journal, resume and shards rely on that.

use crate::geometry::Point;
use crate::workspace::Workspace;
use serde::{Deserialize, Serialize};

pub use crate::methods::ceiling::CeilingParams;
pub use crate::methods::energy::EnergyParams;
pub use crate::methods::hapf::{HapfParams, Sampling};
pub use crate::methods::online::{LawParams, OnlineInit};
pub use crate::methods::optimal::{OptimalParams, OptimalSolver};
pub use crate::methods::prm_star::PrmParams;
pub use crate::methods::roadmap::RoadmapParams;
pub use crate::methods::rrt_star::RrtParams;
pub use crate::methods::{Method, Planner};
pub use crate::row::{RunRow, Status};
pub use crate::objective::Objective;
pub use crate::map_settings::{DiskRule, MapParams, MapSolver, PanelRule, Tau};

/// The common cost functional J = ∫ (β|p-p0|² + ρ|u|²) dt, |u| ≤ ū (DESIGN.md section 8).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CostParams {
    pub beta: f64,
    pub rho: f64,
    pub u_max: f64,
}

/// The readable name of the cost part of a configuration (`b1_r0.1_u1`):
/// the config column's suffix and the OMPL export's experiment name.
pub fn cost_config(c: &CostParams) -> String {
    use crate::methods::num;
    format!("b{}_r{}_u{}", num(c.beta), num(c.rho), num(c.u_max))
}

/// Integration and stopping of HAPF rollouts (DESIGN.md section 7).
///
/// Two budgets bound the work of every rollout whatever its field does
/// (issue 20): `max_steps` integrator steps (each at most six evaluations
/// of the closed loop, so at most 6·max_steps + 2 in all) and `wall_limit_s`
/// seconds of wall clock. The step budget is the one meant to bind: it is
/// deterministic, so a row it ends is the same on every machine; the wall
/// budget is a backstop (a row it ends depends on the machine and the load).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RolloutParams {
    /// Reached when |p - p0| < this [m].
    pub goal_tolerance: f64,
    /// Simulated time limit [s].
    pub time_limit: f64,
    /// A stall is |u| below this for `stall_time` seconds.
    pub stall_speed: f64,
    pub stall_time: f64,
    pub rtol: f64,
    pub atol: f64,
    /// Step budget: at most this many attempted (accepted or rejected)
    /// integrator steps; then the rollout ends unreached, "step budget ...".
    pub max_steps: u64,
    /// Wall-clock budget of one rollout [s]; then it ends unreached,
    /// "wall budget ...". A backstop: rows it ends are machine-dependent.
    pub wall_limit_s: f64,
}


impl RolloutParams {
    /// The default step budget for a time limit T: T / h_useful with
    /// h_useful = 0.15 s. Why (measured on branch `energy`, issue 20): a
    /// rollout that reaches the goal needs few steps (every thesis-method
    /// rollout of experiments/thesis.toml, nonconvex_random.toml and
    /// sweep27.toml at γ = 0.1 and 10 that reached took at most 290), and
    /// the ones of those files that crept to the time limit took 3,781 to
    /// 4,812; one took more than 20,000 (then hit 500,000 or the limit).
    /// At the default T = 3000 s that is 20,000 steps, 4x the slowest
    /// time-limit run, so thesis rows end as before, and a bound of 120,002
    /// closed-loop evaluations.
    pub const fn default_max_steps(time_limit: f64) -> u64 {
        (time_limit / Self::USEFUL_STEP) as u64
    }

    /// h_useful [s] of [`RolloutParams::default_max_steps`].
    pub const USEFUL_STEP: f64 = 0.15;

    /// Goal tolerance 1e-2 m, 3000 s, stall below 1e-6 m/s for 10 s, rtol
    /// 1e-6, atol 1e-9, 3000 / 0.15 = 20,000 steps, 60 s of wall clock.
    pub const DEFAULT: RolloutParams = RolloutParams {
        goal_tolerance: 1e-2,
        time_limit: 3000.0,
        stall_speed: 1e-6,
        stall_time: 10.0,
        rtol: 1e-6,
        atol: 1e-9,
        max_steps: Self::default_max_steps(3000.0),
        wall_limit_s: 60.0,
    };
}

/// Everything one worker needs to produce the rows of one job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Job {
    /// Content hash, hex; see [`Job::content_id`].
    pub id: String,
    /// A readable name of the configuration, e.g. `g15_l0.5_gam1_n2000_a10_b1_r1_u1`.
    pub config: String,
    pub workspace: Workspace,
    pub goal: Point,
    pub starts: Vec<Point>,
    /// Each start's index in the sweep's queries, one per start, distinct:
    /// a row's `start_index`, the key of its side files and of RRT*'s
    /// random stream, so that no row depends on how the queries were
    /// grouped into jobs (one set of jobs per goal). 0..n for a sweep of
    /// one goal.
    pub start_indices: Vec<usize>,
    /// The methods to run, each with its settings (see [`Planner`]).
    pub methods: Vec<Planner>,
    pub seed: u64,
    pub cost: CostParams,
    /// What the rows are scored by and the planners optimise.
    pub objective: Objective,
    pub map: MapParams,
    pub rollout: RolloutParams,
}

impl Job {
    /// A stable 64-bit FNV-1a hash of the job's content (everything but the
    /// id), as 16 hex digits. bincode's encoding is fixed for a given struct
    /// layout, so equal jobs hash equal on every machine and run.
    ///
    /// The hash is fed straight by the encoder through a writer that cannot
    /// fail; an encoding error is returned, never turned into a shared
    /// default id (which would merge distinct jobs).
    pub fn content_id(&self) -> Result<String, String> {
        let mut j = self.clone();
        j.id.clear();
        let mut h = Fnv1a(FNV_OFFSET);
        bincode::serde::encode_into_writer(&j, &mut h, bincode::config::standard())
            .map_err(|e| format!("job `{}` cannot be encoded for its id: {e}", self.config))?;
        Ok(format!("{:016x}", h.0))
    }

    /// Checks a job that arrived from outside (the wire) as a sweep file is
    /// checked: the workspace passes the same validation as a TOML file
    /// ([`Workspace::new`]) and comes out unchanged, the goal and starts are
    /// finite points of its free space, and some method is asked for.
    pub fn validate(&self) -> Result<(), String> {
        let w = &self.workspace;
        let again = Workspace::new(w.name.clone(), w.boundary.clone(), w.obstacles.clone(), "job")
            .map_err(|e| format!("job {}: invalid workspace: {e}", self.id))?;
        if &again != w {
            return Err(format!("job {}: the workspace is not in its validated form", self.id));
        }
        for (what, p) in std::iter::once(("goal".to_string(), self.goal)).chain(self.starts.iter().enumerate().map(|(i, p)| (format!("starts[{i}]"), *p))) {
            if !(p[0].is_finite() && p[1].is_finite() && w.clearance(p) > 0.0) {
                return Err(format!("job {}: {what} {p:?} is not a finite point of the free space", self.id));
            }
        }
        if self.start_indices.len() != self.starts.len() {
            return Err(format!("job {}: {} start indices for {} starts", self.id, self.start_indices.len(), self.starts.len()));
        }
        let distinct: std::collections::HashSet<_> = self.start_indices.iter().collect();
        if distinct.len() != self.start_indices.len() {
            return Err(format!("job {}: a start index is listed twice", self.id));
        }
        if self.methods.is_empty() {
            return Err(format!("job {}: no method", self.id));
        }
        Ok(())
    }

    /// The sweep's index of the job's start at place `at` (a row's
    /// `start_index`). A validated job has one per start; for one that is
    /// not, `at` itself rather than a panic.
    pub fn start_index(&self, at: usize) -> usize {
        self.start_indices.get(at).copied().unwrap_or(at)
    }

    /// Replaces the starts by `starts`, indexed 0..n (a one-goal problem
    /// built by hand: tests, benches, examples).
    pub fn set_starts(&mut self, starts: Vec<Point>) {
        self.start_indices = (0..starts.len()).collect();
        self.starts = starts;
    }

    /// The place in the job of the start with sweep index `index`.
    pub fn place_of(&self, index: usize) -> Option<usize> {
        self.start_indices.iter().position(|&i| i == index)
    }

    /// The methods of the job, in job order.
    pub fn method_tags(&self) -> Vec<Method> {
        self.methods.iter().map(|p| p.method()).collect()
    }
}

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a, 64 bit, as a bincode writer: it hashes what it is given.
struct Fnv1a(u64);

impl bincode::enc::write::Writer for Fnv1a {
    fn write(&mut self, bytes: &[u8]) -> Result<(), bincode::error::EncodeError> {
        for b in bytes {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
        Ok(())
    }
}

/// FNV-1a, 64 bit: small, stable, and independent of Rust's hasher.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h = Fnv1a(FNV_OFFSET);
    let _ = bincode::enc::write::Writer::write(&mut h, bytes);
    h.0
}

/// One iteration of offline policy iteration, for training/<config>.csv.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingIter {
    pub iteration: usize,
    /// |Xw + y| / |y|.
    pub residual: f64,
    /// Condition number of X (ratio of extreme singular values).
    pub condition: f64,
    /// Mean of V(p_n) - V(p0) over the samples.
    pub mean_v: f64,
    /// Minimum of V(p_n) - V(p0) over the samples.
    pub min_v: f64,
    /// Max over the samples of |k_new - k_old| / |k_old| (componentwise).
    pub policy_change: f64,
    /// ‖w‖₂.
    pub weight_norm: f64,
}

/// A path, for trajectories/*.csv and the plots.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    pub method: Method,
    pub start_index: usize,
    /// (t, x, y); t is simulated time for HAPF, NaN otherwise.
    pub points: Vec<[f64; 3]>,
}

/// RRT*'s anytime curve for one start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Anytime {
    pub start_index: usize,
    /// (iteration, wall seconds, best cost so far; +inf before a solution).
    pub checkpoints: Vec<(u64, f64, f64)>,
    /// Tree edges (parent, child) as points, for the tree plot.
    pub tree: Vec<[Point; 2]>,
}

/// A sampled value function and velocity field, for the value plot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ValueField {
    /// Bounding box [xmin, ymin, xmax, ymax] of the grid.
    pub bbox: [f64; 4],
    pub nx: usize,
    pub ny: usize,
    /// Row-major (y outer), V(p) - V(p0); NaN outside the free space.
    pub value: Vec<f64>,
    /// Velocity u at each grid point; NaN outside.
    pub velocity: Vec<[f64; 2]>,
}

/// What `plots/map.rs` draws of the harmonic map q (DESIGN.md sections 2-3),
/// computed by the worker that built the map, so that the report draws
/// from the output folder alone and never rebuilds a map: grid lines over
/// W, each a run `(x_is_constant, [x, y, q_x, q_y]...)` of samples in the
/// free space, and the punctures Q_k (one per obstacle, file order).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MapPicture {
    pub lines: Vec<(bool, Vec<[f64; 4]>)>,
    pub punctures: Vec<[f64; 2]>,
}

impl MapPicture {
    /// Whether a worker sends the picture with `job`'s result: when the job
    /// builds the map, that is when one of its methods is not a baseline
    /// (the baselines plan in the workspace itself). The map is the same for
    /// every job of a sweep, so the journal keeps one job's picture.
    pub fn comes_with(job: &Job) -> bool {
        job.methods.iter().any(|p| !p.method().info().baseline)
    }
}

/// What a worker sends back for a job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JobResult {
    pub job: String,
    pub rows: Vec<RunRow>,
    pub training: Vec<TrainingIter>,
    pub trajectories: Vec<Trajectory>,
    pub anytime: Vec<Anytime>,
    pub value: Option<ValueField>,
    /// The map's picture, from a job that built the map ([`MapPicture::comes_with`]).
    pub map: Option<MapPicture>,
}

impl JobResult {
    /// An empty result for job `id`.
    pub fn new(id: &str) -> JobResult {
        JobResult { job: id.into(), rows: vec![], training: vec![], trajectories: vec![], anytime: vec![], value: None, map: None }
    }

    /// Whether this result answers `job`: its id, and exactly one row per
    /// (method, start) of the job, each carrying the job's id, configuration,
    /// seed and start; side data only for the job's methods and starts.
    /// A result that does not is refused as a bad message, so that nothing
    /// from the wire names a file or a row the job did not ask for.
    pub fn answers(&self, job: &Job) -> Result<(), String> {
        let bad = |why: String| Err(format!("result for job {}: {why}", job.id));
        if self.job != job.id {
            return bad(format!("it names job `{}`", self.job));
        }
        let methods = job.method_tags();
        let want = methods.len() * job.starts.len();
        if self.rows.len() != want {
            return bad(format!("{} rows, expected {want}", self.rows.len()));
        }
        let mut seen = std::collections::HashSet::new();
        for r in &self.rows {
            let start = job.place_of(r.start_index).and_then(|at| job.starts.get(at));
            if r.job != job.id || r.config != job.config || r.seed != job.seed || r.workspace != job.workspace.name {
                return bad(format!("a row of job `{}`, configuration `{}`, seed {}", r.job, r.config, r.seed));
            }
            if !methods.contains(&r.method) || start.is_none_or(|s| s[0].to_bits() != r.start_x.to_bits() || s[1].to_bits() != r.start_y.to_bits()) {
                return bad(format!("a row for {} from start {} ({}, {}) the job did not ask for", r.method.name(), r.start_index, r.start_x, r.start_y));
            }
            if !seen.insert((r.method, r.start_index)) {
                return bad(format!("two rows for {} from start {}", r.method.name(), r.start_index));
            }
        }
        let side_ok = |m: Method, s: usize| methods.contains(&m) && job.place_of(s).is_some();
        if let Some(t) = self.trajectories.iter().find(|t| !side_ok(t.method, t.start_index)) {
            return bad(format!("a trajectory of {} from start {}", t.method.name(), t.start_index));
        }
        // Anytime curves carry no method: any anytime method of the job may send them.
        let anytime = methods.iter().any(|m| m.info().anytime);
        if let Some(a) = self.anytime.iter().find(|a| !anytime || job.place_of(a.start_index).is_none()) {
            return bad(format!("an anytime curve from start {}", a.start_index));
        }
        if self.map.is_some() && !MapPicture::comes_with(job) {
            return bad("a map picture from a job that builds no map".into());
        }
        Ok(())
    }

    /// One row per (method, start) of `job`, all with `status` and
    /// `reason`: a job given up (retries spent, a panic), so that the sweep
    /// still has its rows.
    pub fn given_up(job: &Job, status: Status, reason: &str) -> JobResult {
        let mut out = JobResult::new(&job.id);
        for p in &job.methods {
            for s in 0..job.starts.len() {
                let mut r = RunRow::template(job, p, s).failed(reason);
                r.status = status;
                out.rows.push(r);
            }
        }
        out
    }

    /// Adds what another method of the same job produced.
    pub fn absorb(&mut self, other: JobResult) {
        self.rows.extend(other.rows);
        self.training.extend(other.training);
        self.trajectories.extend(other.trajectories);
        self.anytime.extend(other.anytime);
        if other.value.is_some() {
            self.value = other.value;
        }
        if other.map.is_some() {
            self.map = other.map;
        }
    }
}

impl RunRow {
    /// A row for `planner` from the job's start at place `at`, with the
    /// job's parameters, the start's sweep index ([`Job::start_index`]) and
    /// the planner's setting columns filled in and every measured field
    /// empty (NaN), status ok. Methods then fill in what they measured.
    pub fn template(job: &Job, planner: &Planner, at: usize) -> RunRow {
        let start = job.starts[at];
        RunRow {
            job: job.id.clone(),
            config: job.config.clone(),
            workspace: job.workspace.name.clone(),
            method: planner.method(),
            seed: job.seed,
            beta: job.cost.beta,
            rho: job.cost.rho,
            u_max: job.cost.u_max,
            objective: job.objective,
            settings: planner.setting_values().into_iter().map(|(k, v)| (k.to_string(), v)).collect(),
            start_index: job.start_index(at),
            start_x: start[0],
            start_y: start[1],
            goal_x: job.goal[0],
            goal_y: job.goal[1],
            status: Status::Ok,
            reason: String::new(),
            reached: false,
            cost: f64::NAN,
            cost_flown: f64::NAN,
            cost_native: f64::NAN,
            grid_error: f64::NAN,
            path_length: f64::NAN,
            min_clearance: f64::NAN,
            final_distance: f64::NAN,
            max_speed: f64::NAN,
            sim_time: f64::NAN,
            iterations: 0,
            train_s: f64::NAN,
            plan_s: f64::NAN,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn answer(job: &Job) -> JobResult {
        let mut r = JobResult::new(&job.id);
        for p in &job.methods {
            for s in 0..job.starts.len() {
                r.rows.push(RunRow::template(job, p, s));
            }
        }
        r
    }

    #[test]
    fn a_result_answers_its_job_and_nothing_else() {
        let job = crate::fixtures::unit_square_job("j1", "c", vec![Method::RrtStar, Method::Optimal]);
        assert_eq!(answer(&job).answers(&job), Ok(()));
        let mut curve = answer(&job);
        curve.anytime.push(Anytime { start_index: 1, checkpoints: vec![], tree: vec![] });
        assert_eq!(curve.answers(&job), Ok(()), "the anytime method's curve");
        let no_anytime = crate::fixtures::unit_square_job("j2", "c", vec![Method::Optimal]);
        let mut stray_curve = answer(&no_anytime);
        stray_curve.anytime.push(Anytime { start_index: 0, checkpoints: vec![], tree: vec![] });
        assert!(stray_curve.answers(&no_anytime).unwrap_err().contains("anytime"), "a curve from a job without an anytime method");
        let mut wrong_config = answer(&job);
        wrong_config.rows[0].config = "../../etc".into();
        let mut wrong_start = answer(&job);
        wrong_start.rows[1].start_x = 0.3;
        let mut twice = answer(&job);
        twice.rows[1] = twice.rows[0].clone();
        let mut foreign_method = answer(&job);
        foreign_method.rows[0].method = Method::Offline;
        let mut stray_path = answer(&job);
        stray_path.trajectories.push(Trajectory { method: Method::RrtStar, start_index: 7, points: vec![] });
        let mut short = answer(&job);
        short.rows.pop();
        // A job of queries 4 and 9 of a sweep: rows and side files carry those.
        let mut queries = job.clone();
        queries.start_indices = vec![4, 9];
        let good = answer(&queries);
        assert_eq!(good.rows.iter().map(|r| r.start_index).collect::<Vec<_>>(), vec![4, 9, 4, 9]);
        assert_eq!(good.answers(&queries), Ok(()));
        let mut by_place = good.clone();
        by_place.rows[0].start_index = 0;
        let mut swapped = good.clone();
        swapped.rows[0].start_index = 9;
        let mut placed_path = good.clone();
        placed_path.trajectories.push(Trajectory { method: Method::RrtStar, start_index: 1, points: vec![] });
        let mut indexed_path = good.clone();
        indexed_path.trajectories.push(Trajectory { method: Method::RrtStar, start_index: 9, points: vec![] });
        assert_eq!(indexed_path.answers(&queries), Ok(()));
        for (bad, what) in [(by_place, "did not ask for"), (swapped, "did not ask for"), (placed_path, "trajectory")] {
            let e = bad.answers(&queries).unwrap_err();
            assert!(e.contains(what), "{e}");
        }
        for (bad, what) in [
            (wrong_config, "configuration"),
            (wrong_start, "did not ask for"),
            (twice, "two rows"),
            (foreign_method, "did not ask for"),
            (stray_path, "trajectory"),
            (short, "rows, expected"),
        ] {
            let e = bad.answers(&job).unwrap_err();
            assert!(e.contains(what), "{e}");
        }
    }
}
