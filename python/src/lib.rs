//! `hapf._hapf`, the extension module behind the Python package `hapf`
//! (DESIGN.md section 15, issue 21): the workspace, the harmonic map, every
//! planner through `coordinator plan`'s own jobs, trained policies, and the
//! sweep service, with numpy arrays in and out.
//!
//! What it must not do: plan by running the binaries (it calls the crates),
//! panic across the boundary (panics become `RuntimeError`), or hold the
//! GIL during a long call (see [`signals`]). Bad input raises `ValueError`
//! with the message the command line prints after `error: `; I/O raises
//! `OSError`. Only [`engine`] uses hapf's internal APIs.

mod engine;
mod signals;

use engine::{Choice, Planned, PolicyState};
use hapf_proto::sweep::Sweep as RSweep;
use hapf_proto::workspace::{Obstacle, Workspace as RWorkspace};
use hapf_proto::InputError;
use hapf_algorithms::map::harmonic_map::HarmonicMap as RMap;
use numpy::{AllowTypeChange, PyArray1, PyArrayLike2, PyArrayMethods};
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;
use std::sync::Arc;

/// Bad input: `ValueError` with the command line's message.
fn value_error(e: InputError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A file that cannot be read is `OSError`; anything else about its
/// content is `ValueError`.
fn input_or_io(e: InputError) -> PyErr {
    if e.problem.starts_with("cannot read") || e.problem.starts_with("cannot write") {
        PyOSError::new_err(e.to_string())
    } else {
        value_error(e)
    }
}

/// Points of shape (N, 2) as a vector, any numeric dtype or nested list.
fn points_arg(points: PyArrayLike2<'_, f64, AllowTypeChange>, name: &str) -> PyResult<Vec<[f64; 2]>> {
    let a = points.as_array();
    if a.ncols() != 2 {
        return Err(PyValueError::new_err(format!("{name}: expected an array of shape (N, 2), got shape ({}, {})", a.nrows(), a.ncols())));
    }
    Ok(a.rows().into_iter().map(|r| [r[0], r[1]]).collect())
}

/// One point (x, y), checked finite and in the free space of `ws`.
fn start_arg(start: Vec<f64>, ws: &RWorkspace) -> PyResult<[f64; 2]> {
    if start.len() != 2 {
        return Err(PyValueError::new_err(format!("start: expected a point (x, y), got {} numbers", start.len())));
    }
    engine::check_start(ws, [start[0], start[1]]).map_err(value_error)
}

/// A goal (x, y) given to `plan` or `Policy.train`: two numbers (whether
/// it is one of the sweep's goals is [`engine::goal_for`]'s check).
fn goal_arg(goal: Option<Vec<f64>>) -> PyResult<Option<[f64; 2]>> {
    match goal {
        None => Ok(None),
        Some(g) if g.len() == 2 => Ok(Some([g[0], g[1]])),
        Some(g) => Err(PyValueError::new_err(format!("goal: expected a point (x, y), got {} numbers", g.len()))),
    }
}

/// A numpy array of `shape` that owns `data`.
fn array<'py>(py: Python<'py>, data: Vec<f64>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    let a = PyArray1::from_vec(py, data);
    Ok(match shape {
        [_] => a.into_any(),
        [n, m] => a.reshape([*n, *m])?.into_any(),
        [n, m, k] => a.reshape([*n, *m, *k])?.into_any(),
        _ => return Err(PyRuntimeError::new_err("unsupported array rank")),
    })
}

fn points_array<'py>(py: Python<'py>, pts: &[[f64; 2]]) -> PyResult<Bound<'py, PyAny>> {
    array(py, pts.iter().flatten().copied().collect(), &[pts.len(), 2])
}

fn load_sweep(py: Python<'_>, path: PathBuf) -> PyResult<RSweep> {
    signals::blocking(py, move || RSweep::load(&path))?.map_err(input_or_io)
}

/// A workspace: an outer boundary polygon and disk or polygon obstacles,
/// validated as the command line validates a workspace file.
#[pyclass(module = "hapf", frozen, name = "Workspace")]
struct Workspace {
    inner: Arc<RWorkspace>,
}

#[pymethods]
impl Workspace {
    /// Reads and validates a workspace TOML file (`[boundary] polygon` and
    /// `[[obstacle]]` tables). Raises ValueError naming the file, the field
    /// and the problem, or OSError when the file cannot be read.
    #[staticmethod]
    fn from_toml(path: PathBuf) -> PyResult<Workspace> {
        let ws = RWorkspace::load(&path).map_err(input_or_io)?;
        Ok(Workspace { inner: Arc::new(ws) })
    }

    /// The workspace's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// The outer boundary, counter-clockwise, shape (K, 2).
    #[getter]
    fn boundary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        points_array(py, &self.inner.boundary)
    }

    /// The obstacles in file order: dicts `{"kind": "disk", "center": (x, y),
    /// "radius": r}` or `{"kind": "polygon", "vertices": array (K, 2)}`.
    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for o in &self.inner.obstacles {
            let d = PyDict::new(py);
            match o {
                Obstacle::Disk { center, radius } => {
                    d.set_item("kind", "disk")?;
                    d.set_item("center", (center[0], center[1]))?;
                    d.set_item("radius", *radius)?;
                }
                Obstacle::Polygon { vertices } => {
                    d.set_item("kind", "polygon")?;
                    d.set_item("vertices", points_array(py, vertices)?)?;
                }
            }
            list.append(d)?;
        }
        Ok(list)
    }

    /// The bounding box of the boundary, (xmin, ymin, xmax, ymax).
    #[getter]
    fn bbox(&self) -> (f64, f64, f64, f64) {
        let b = self.inner.bbox();
        (b[0], b[1], b[2], b[3])
    }

    /// Signed clearance at points of shape (N, 2): the distance to the
    /// nearest obstacle or the boundary, negative outside the free space.
    /// Returns shape (N,).
    fn clearance<'py>(&self, py: Python<'py>, points: PyArrayLike2<'py, f64, AllowTypeChange>) -> PyResult<Bound<'py, PyAny>> {
        let pts = points_arg(points, "points")?;
        let ws = Arc::clone(&self.inner);
        let out = signals::blocking(py, move || {
            use rayon::prelude::*;
            pts.par_iter().with_min_len(256).map(|p| ws.clearance(*p)).collect::<Vec<f64>>()
        })?;
        let n = out.len();
        array(py, out, &[n])
    }

    fn __repr__(&self) -> String {
        format!("Workspace({:?}, {} obstacles)", self.inner.name, self.inner.obstacles.len())
    }
}

/// A sweep file, loaded and validated as `coordinator run` loads it
/// (random starts drawn, the workspace read relative to the file).
#[pyclass(module = "hapf", frozen, name = "Sweep")]
struct Sweep {
    inner: Arc<RSweep>,
}

#[pymethods]
impl Sweep {
    /// Loads a sweep file. Raises ValueError with the command line's
    /// message for bad input, OSError when it cannot be read.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Sweep> {
        Ok(Sweep { inner: Arc::new(load_sweep(py, path)?) })
    }

    /// The sweep's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// The sweep file's path.
    #[getter]
    fn file(&self) -> PathBuf {
        self.inner.file.clone()
    }

    /// Its workspace.
    #[getter]
    fn workspace(&self) -> Workspace {
        Workspace { inner: Arc::new(self.inner.workspace.clone()) }
    }

    /// The goal p0, (x, y): the sweep's `goal`, or with `queries` the
    /// first query's (see `goals`).
    #[getter]
    fn goal(&self) -> (f64, f64) {
        let g = self.inner.queries.first().map_or([f64::NAN; 2], |q| q.goal);
        (g[0], g[1])
    }

    /// The distinct goals, in order of first appearance, shape (G, 2): one
    /// for a sweep of `goal` and `starts`, one a goal for `queries`.
    #[getter]
    fn goals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        points_array(py, &self.inner.goals().iter().map(|g| g.goal).collect::<Vec<_>>())
    }

    /// The starts, shape (N, 2): row i is the start of runs.csv's
    /// `start_index` i (listed, then drawn by `[random_starts]`; or the
    /// queries' starts).
    #[getter]
    fn starts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        points_array(py, &self.inner.queries.iter().map(|q| q.start).collect::<Vec<_>>())
    }

    /// The queries, shape (N, 4): row i is (start x, start y, goal x,
    /// goal y) of `start_index` i.
    #[getter]
    fn queries<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let flat = self.inner.queries.iter().flat_map(|q| [q.start[0], q.start[1], q.goal[0], q.goal[1]]).collect();
        array(py, flat, &[self.inner.queries.len(), 4])
    }

    /// The methods the sweep runs, by name.
    #[getter]
    fn methods(&self) -> Vec<&'static str> {
        self.inner.methods.iter().map(|m| m.name()).collect()
    }

    /// The seeds.
    #[getter]
    fn seeds(&self) -> Vec<u64> {
        self.inner.seeds.clone()
    }

    /// The configuration names of `method` (runs.csv's `config` column), the
    /// first values of every axis first. A method the sweep does not list
    /// gets its section's settings or the defaults.
    fn configs(&self, method: &str) -> PyResult<Vec<String>> {
        Ok(engine::configs(&self.inner, engine::method(method).map_err(value_error)?))
    }

    fn __repr__(&self) -> String {
        format!("Sweep({:?}, {} starts, {} goals, methods {:?})", self.inner.name, self.inner.queries.len(), self.inner.goals().len(), self.methods())
    }
}

/// HarmonicMap(workspace, boundary_panels=None): the harmonic map
/// q: W -> punctured unit disk of a workspace (panel method, DESIGN.md
/// sections 2-3), the map `coordinator probe` evaluates. It is built at
/// construction at `[map]`'s defaults (`MapParams::DEFAULT`: panels sized
/// by the local feature size, at most perimeter / `boundary_panels` long,
/// default 800; disks as exact circles; the solver by size), as probe,
/// `plan` and `run` build it, without the GIL.
#[pyclass(module = "hapf", frozen, name = "HarmonicMap")]
struct HarmonicMap {
    inner: Arc<RMap>,
}

#[pymethods]
impl HarmonicMap {
    /// Builds the map of `workspace` at `[map]`'s defaults, with panels at
    /// most perimeter / `boundary_panels` long (default 800, as
    /// `coordinator probe`).
    #[new]
    #[pyo3(signature = (workspace, boundary_panels = None))]
    fn new(py: Python<'_>, workspace: &Workspace, boundary_panels: Option<usize>) -> PyResult<HarmonicMap> {
        if boundary_panels == Some(0) {
            return Err(PyValueError::new_err("boundary_panels: must be at least 1"));
        }
        let ws = Arc::clone(&workspace.inner);
        let map = signals::blocking(py, move || engine::build_map(&ws, boundary_panels))?.map_err(PyRuntimeError::new_err)?;
        Ok(HarmonicMap { inner: Arc::new(map) })
    }

    /// q and its Jacobian at points of shape (N, 2): returns (q, J), q of
    /// shape (N, 2) and J of shape (N, 2, 2) with J[i, a, b] = ∂q_a/∂p_b.
    /// Points outside the open free space get NaN. Equal to `coordinator
    /// probe` bit for bit; evaluated in parallel without the GIL.
    fn map<'py>(&self, py: Python<'py>, points: PyArrayLike2<'py, f64, AllowTypeChange>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let pts = points_arg(points, "points")?;
        let n = pts.len();
        let map = Arc::clone(&self.inner);
        let (q, j) = signals::blocking(py, move || {
            let (mut q, mut j) = (vec![0.0; 2 * n], vec![0.0; 4 * n]);
            engine::map_points(&map, &pts, &mut q, &mut j);
            (q, j)
        })?;
        Ok((array(py, q, &[n, 2])?, array(py, j, &[n, 2, 2])?))
    }

    /// The punctures Q_k = q(obstacle k), one row per obstacle, shape (M, 2).
    #[getter]
    fn punctures<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let p: Vec<[f64; 2]> = self.inner.punctures().iter().map(|q| [q.x, q.y]).collect();
        points_array(py, &p)
    }

    /// The workspace the map was built for.
    #[getter]
    fn workspace(&self) -> Workspace {
        Workspace { inner: Arc::new(self.inner.workspace().clone()) }
    }

    /// Panels on the boundary and the obstacles.
    #[getter]
    fn panel_count(&self) -> usize {
        self.inner.panel_count()
    }

    fn __repr__(&self) -> String {
        format!("HarmonicMap({:?}, {} panels)", self.inner.workspace().name, self.inner.panel_count())
    }
}

/// What `plan` and `Policy.rollout` return: one row of runs.csv and its path.
#[pyclass(module = "hapf", frozen, name = "PlanResult")]
struct PlanResult {
    inner: Planned,
}

#[pymethods]
impl PlanResult {
    /// J_path of the produced path under the common functional (DESIGN.md
    /// section 8): the column every method is ranked by.
    #[getter]
    fn cost(&self) -> f64 {
        self.inner.row.cost
    }
    /// The method's own cost (HAPF: ∫ (Q + γW) dt; `optimal`: T(start)); NaN where none.
    #[getter]
    fn cost_native(&self) -> f64 {
        self.inner.row.cost_native
    }
    /// `optimal`'s estimate of the error of its J*: |T_h − T_2h| for fast
    /// marching with extrapolation, 0 when exact (under length); NaN otherwise.
    #[getter]
    fn grid_error(&self) -> f64 {
        self.inner.row.grid_error
    }
    /// J with the controller's own u(t) (HAPF methods), else NaN.
    #[getter]
    fn cost_flown(&self) -> f64 {
        self.inner.row.cost_flown
    }
    /// Whether the path reached the goal.
    #[getter]
    fn reached(&self) -> bool {
        self.inner.row.reached
    }
    /// "ok", "failed" or "timeout".
    #[getter]
    fn status(&self) -> &'static str {
        self.inner.status()
    }
    /// Why the row failed or did not reach the goal (and where); empty otherwise.
    #[getter]
    fn reason(&self) -> String {
        self.inner.row.reason.clone()
    }
    /// The exact minimum clearance along the path [m].
    #[getter]
    fn min_clearance(&self) -> f64 {
        self.inner.row.min_clearance
    }
    /// The path's length [m].
    #[getter]
    fn path_length(&self) -> f64 {
        self.inner.row.path_length
    }
    /// Wall time of planning this start [s].
    #[getter]
    fn plan_s(&self) -> f64 {
        self.inner.row.plan_s
    }
    /// Wall time of the method's preparation (training, the fast-marching
    /// critic) [s]; NaN for methods without one.
    #[getter]
    fn train_s(&self) -> f64 {
        self.inner.row.train_s
    }
    /// The path, shape (N, 2); empty (0, 2) when the method produced none.
    #[getter]
    fn path<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let p: Vec<[f64; 2]> = self.inner.points.iter().map(|p| [p[1], p[2]]).collect();
        points_array(py, &p)
    }
    /// Simulated times along the path, shape (N,), for rollouts (the HAPF
    /// methods); None for the baselines' polylines.
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        if !self.inner.has_times() {
            return Ok(None);
        }
        let t: Vec<f64> = self.inner.points.iter().map(|p| p[0]).collect();
        let n = t.len();
        Ok(Some(array(py, t, &[n])?))
    }
    /// The method's name.
    #[getter]
    fn method(&self) -> &'static str {
        self.inner.row.method.name()
    }
    /// The configuration's name (runs.csv `config`).
    #[getter]
    fn config(&self) -> String {
        self.inner.row.config.clone()
    }
    /// The seed of the row.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.row.seed
    }
    /// The start's index in the sweep's starts (0 for a start it does not list).
    #[getter]
    fn start_index(&self) -> usize {
        self.inner.row.start_index
    }
    /// The whole row as runs.csv writes it: column name -> cell text
    /// (numbers in Rust's shortest round-trip form, NaN as "").
    #[getter]
    fn row<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in self.inner.record() {
            d.set_item(k, v)?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let r = &self.inner.row;
        format!(
            "PlanResult({} from ({}, {}): {}, reached={}, cost={}, {} path points)",
            r.method.name(),
            r.start_x,
            r.start_y,
            r.status.name(),
            r.reached,
            r.cost,
            self.inner.points.len()
        )
    }
}

/// The job of `method`, `seed`, `config` and the goal (given, else that of
/// the first query from `start`, else the first), and the sweep.
fn choose(py: Python<'_>, sweep: PathBuf, method: &str, seed: u64, config: Option<String>, goal: Option<Vec<f64>>, start: Option<Vec<f64>>) -> PyResult<(Choice, Arc<RSweep>)> {
    let m = engine::method(method).map_err(value_error)?;
    let sweep = Arc::new(load_sweep(py, sweep)?);
    let start = start.filter(|s| s.len() == 2).map(|s| [s[0], s[1]]);
    let goal = engine::goal_for(&sweep, goal_arg(goal)?, start).map_err(value_error)?;
    let c = engine::choose(&sweep, m, seed, config.as_deref(), goal).map_err(value_error)?;
    Ok((c, sweep))
}

/// Plans one start with one method, exactly as `coordinator plan` does for
/// the sweep's job of that configuration and seed: the returned row equals
/// the line of runs.csv (timings aside). `config` names a configuration
/// (see `Sweep.configs`); default the first. Methods without a seed
/// (`optimal`, `ceiling`) use the sweep's first seed. `goal` is one of the
/// sweep's goals (`Sweep.goals`); default: the goal of the sweep's first
/// query from `start`, else its first goal. Runs without the GIL; Ctrl-C
/// raises KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (sweep, method, start, seed = 0, config = None, goal = None))]
fn plan(py: Python<'_>, sweep: PathBuf, method: &str, start: Vec<f64>, seed: u64, config: Option<String>, goal: Option<Vec<f64>>) -> PyResult<PlanResult> {
    let (choice, sweep) = choose(py, sweep, method, seed, config, goal, Some(start.clone()))?;
    let start = start_arg(start, &sweep.workspace)?;
    let planned = signals::blocking(py, move || engine::plan_one(&choice, start))?;
    Ok(PlanResult { inner: planned })
}

/// A trained policy k(p) of the safe controller u = P(p) k (DESIGN.md
/// section 4; + R(p) w with circulation, section 15): one of
/// `POLICY_METHODS`, the registry's methods with a role (`harmonic`,
/// k = α·1; `offline`, thesis Algorithm 2; `ceiling`, the fast-marching
/// critic; `energy`; `roadmap`, Bellman backups on samples). Trained once
/// from a sweep, then evaluated and rolled out without retraining.
#[pyclass(module = "hapf", frozen, name = "Policy")]
struct Policy {
    inner: Arc<PolicyState>,
}

impl Policy {
    /// (gains a point: k then, with circulation, w; u; N; M + 1).
    fn field(&self, py: Python<'_>, points: PyArrayLike2<'_, f64, AllowTypeChange>) -> PyResult<(Vec<f64>, Vec<f64>, usize, usize)> {
        let pts = points_arg(points, "points")?;
        let (n, m) = (pts.len(), self.inner.gains_len());
        let width = if self.inner.circulation() { 2 * m } else { m };
        let st = Arc::clone(&self.inner);
        let (k, u) = signals::blocking(py, move || {
            let (mut k, mut u) = (vec![0.0; width * n], vec![0.0; 2 * n]);
            st.field(&pts, &mut k, &mut u).map(|()| (k, u))
        })?
        .map_err(PyRuntimeError::new_err)?;
        Ok((k, u, n, m))
    }

    /// Columns `from..from + m` of every point's gain vector of `width` entries.
    fn columns(all: &[f64], width: usize, from: usize, m: usize) -> Vec<f64> {
        all.chunks(width).flat_map(|c| c[from..from + m].iter().copied()).collect()
    }
}

#[pymethods]
impl Policy {
    /// Trains `method`'s policy for the sweep's job of `config` (default:
    /// the first) and `seed`, as the worker does (the same samples, basis and
    /// training; `ceiling` solves its fast-marching critic), towards `goal`
    /// (one of `Sweep.goals`; default the first). Raises ValueError for bad
    /// input or a method without a fixed policy, and RuntimeError when
    /// training fails numerically.
    #[staticmethod]
    #[pyo3(signature = (sweep, method, seed = 0, config = None, goal = None))]
    fn train(py: Python<'_>, sweep: PathBuf, method: &str, seed: u64, config: Option<String>, goal: Option<Vec<f64>>) -> PyResult<Policy> {
        let m = engine::method(method).map_err(value_error)?;
        if !engine::policy_methods().contains(&m) {
            return Err(PyValueError::new_err(format!("method: {method} has no fixed policy to train; the policies are {}", engine::policy_names())));
        }
        let (choice, _) = choose(py, sweep, method, seed, config, goal, None)?;
        let st = signals::blocking(py, move || engine::train_policy(&choice))?.map_err(PyRuntimeError::new_err)?;
        Ok(Policy { inner: Arc::new(st) })
    }

    /// The velocity u = P(p) k(p) (+ R(p) w(p) with circulation) at points
    /// of shape (N, 2); returns (N, 2), NaN outside the free space or where
    /// the map is not valid.
    fn velocity<'py>(&self, py: Python<'py>, points: PyArrayLike2<'py, f64, AllowTypeChange>) -> PyResult<Bound<'py, PyAny>> {
        let (_, u, n, _) = self.field(py, points)?;
        array(py, u, &[n, 2])
    }

    /// The gains k(p) at points of shape (N, 2); returns (N, M + 1): k_0 of
    /// the goal, then one per obstacle. NaN where the velocity is.
    fn gains<'py>(&self, py: Python<'py>, points: PyArrayLike2<'py, f64, AllowTypeChange>) -> PyResult<Bound<'py, PyAny>> {
        let (all, _, n, m) = self.field(py, points)?;
        let width = if self.inner.circulation() { 2 * m } else { m };
        array(py, Policy::columns(&all, width, 0, m), &[n, m])
    }

    /// The vortex weights w(p) of the circulation class (DESIGN.md section
    /// 15) at points of shape (N, 2); returns (N, M + 1), one per point
    /// V_0..V_M, or None when the policy has no circulation (`circulation`
    /// 0, and `harmonic`, `offline`). NaN where the velocity is.
    fn weights<'py>(&self, py: Python<'py>, points: PyArrayLike2<'py, f64, AllowTypeChange>) -> PyResult<Option<Bound<'py, PyAny>>> {
        if !self.inner.circulation() {
            return Ok(None);
        }
        let (all, _, n, m) = self.field(py, points)?;
        Ok(Some(array(py, Policy::columns(&all, 2 * m, m, m), &[n, m])?))
    }

    /// Whether the policy's class has circulation: u = P k + R w.
    #[getter]
    fn circulation(&self) -> bool {
        self.inner.circulation()
    }

    /// The critic's value relative to the goal at points of shape (N, 2),
    /// shape (N,): wᵀφ(p) − wᵀφ(p0) (`offline`), T(p) (`ceiling`), V(p)
    /// (`energy`); NaN outside the free space, and for `harmonic` and
    /// `roadmap` (whose V is known at its samples only).
    fn value<'py>(&self, py: Python<'py>, points: PyArrayLike2<'py, f64, AllowTypeChange>) -> PyResult<Bound<'py, PyAny>> {
        let pts = points_arg(points, "points")?;
        let n = pts.len();
        let st = Arc::clone(&self.inner);
        let v = signals::blocking(py, move || {
            let mut v = vec![0.0; n];
            st.value(&pts, &mut v);
            v
        })?;
        array(py, v, &[n])
    }

    /// One closed-loop rollout from `start`, (x, y): the PlanResult that
    /// `plan` returns for this method, configuration, seed and start
    /// (timings aside; train_s is this policy's training).
    fn rollout(&self, py: Python<'_>, start: Vec<f64>) -> PyResult<PlanResult> {
        let start = start_arg(start, &self.inner.choice.job.workspace)?;
        let st = Arc::clone(&self.inner);
        let planned = signals::blocking(py, move || st.rollout(start))?;
        Ok(PlanResult { inner: planned })
    }

    /// The method's name.
    #[getter]
    fn method(&self) -> &'static str {
        self.inner.choice.planner.method().name()
    }
    /// The configuration's name.
    #[getter]
    fn config(&self) -> String {
        self.inner.choice.job.config.clone()
    }
    /// The seed of the job it was trained in.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.choice.job.seed
    }
    /// Training's wall time [s] (NaN for `harmonic`).
    #[getter]
    fn train_s(&self) -> f64 {
        self.inner.train_s
    }
    /// The goal p0, (x, y).
    #[getter]
    fn goal(&self) -> (f64, f64) {
        (self.inner.choice.job.goal[0], self.inner.choice.job.goal[1])
    }
    /// The workspace.
    #[getter]
    fn workspace(&self) -> Workspace {
        Workspace { inner: Arc::new(self.inner.choice.job.workspace.clone()) }
    }

    fn __repr__(&self) -> String {
        format!("Policy({}, config={:?}, seed={})", self.method(), self.config(), self.seed())
    }
}

/// Runs a sweep with the service (`coordinator run`): worker processes
/// started as `worker` (program and leading arguments; None: $HAPF_WORKER or
/// the `worker` executable next to the interpreter), progress on stderr.
/// Returns the run's summary as a dict. Ctrl-C or SIGTERM stops the sweep
/// (finished jobs stay in the journal; resume=True continues) and is
/// re-raised. Use `hapf.run`, which passes `python -m hapf.worker`.
#[pyfunction]
#[pyo3(signature = (sweep, out, workers = None, resume = false, worker = None))]
fn _run<'py>(py: Python<'py>, sweep: PathBuf, out: PathBuf, workers: Option<usize>, resume: bool, worker: Option<Vec<String>>) -> PyResult<Bound<'py, PyDict>> {
    let worker = match worker {
        Some(v) if v.is_empty() => return Err(PyValueError::new_err("worker: the command is empty")),
        Some(mut v) => {
            let program = PathBuf::from(v.remove(0));
            Some((program, v))
        }
        None => None,
    };
    let (result, sig) = py.detach(move || {
        signals::with_service_signals(move || {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| engine::run_sweep(&sweep, &out, workers, resume, worker)))
                .map_err(|p| signals::panic_message(p.as_ref()))
        })
    });
    let result = result.map_err(|m| PyRuntimeError::new_err(format!("hapf panicked (a bug, please report it): {m}")))?;
    let summary = match result {
        Ok(s) => s,
        Err(hapf_proto::Error::Input(e)) => return Err(value_error(e)),
        Err(hapf_proto::Error::Runtime(m)) => {
            if let Some(s) = sig {
                if s == libc::SIGTERM {
                    // The handlers are Python's again: let SIGTERM do what it would have.
                    // SAFETY: raise(3) with a valid signal number.
                    unsafe { libc::raise(s) };
                    py.check_signals()?;
                }
                return Err(PyKeyboardInterrupt::new_err(m));
            }
            return Err(PyOSError::new_err(m));
        }
    };
    let d = PyDict::new(py);
    d.set_item("jobs", summary.jobs)?;
    d.set_item("resumed", summary.resumed)?;
    d.set_item("rows_ok", summary.rows_ok)?;
    d.set_item("rows_failed", summary.rows_failed)?;
    d.set_item("rows_timeout", summary.rows_timeout)?;
    d.set_item("retries", summary.retries)?;
    d.set_item("worker_deaths", summary.worker_deaths)?;
    d.set_item("timeouts", summary.timeouts)?;
    d.set_item("workers", summary.workers)?;
    d.set_item("elapsed_s", summary.elapsed.as_secs_f64())?;
    d.set_item("out", summary.out)?;
    Ok(d)
}

/// The worker process's main loop (what the `worker` executable runs),
/// in this process: `python -m hapf.worker` calls it with its arguments.
/// Returns the exit status. Holds no GIL while it serves.
#[pyfunction]
fn worker_main(py: Python<'_>, args: Vec<String>) -> i32 {
    py.detach(move || std::panic::catch_unwind(move || engine::worker_main(args)).unwrap_or(101))
}

/// Checks runs.csv in `dir` as the report reads it; returns its row count.
/// Raises ValueError naming the file and line of a bad row, OSError when
/// it cannot be read.
#[pyfunction]
fn _check_results(py: Python<'_>, dir: PathBuf) -> PyResult<usize> {
    signals::blocking(py, move || engine::check_results(&dir))?.map_err(input_or_io)
}

/// Seconds the Rust map takes on `points` without the binding (the same
/// parallel loop as `HarmonicMap.map`, no numpy conversion, on this
/// thread): the baseline of python/bench/overhead.py.
#[pyfunction]
fn _bench_map_rust(py: Python<'_>, map: &HarmonicMap, points: PyArrayLike2<'_, f64, AllowTypeChange>) -> PyResult<f64> {
    let pts = points_arg(points, "points")?;
    let m = Arc::clone(&map.inner);
    Ok(py.detach(move || {
        let t = std::time::Instant::now();
        let (mut q, mut j) = (vec![0.0; 2 * pts.len()], vec![0.0; 4 * pts.len()]);
        engine::map_points(&m, &pts, &mut q, &mut j);
        std::hint::black_box((&q, &j));
        t.elapsed().as_secs_f64()
    }))
}

/// The extension module: see the package `hapf`.
#[pymodule]
fn _hapf(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Workspace>()?;
    m.add_class::<Sweep>()?;
    m.add_class::<HarmonicMap>()?;
    m.add_class::<PlanResult>()?;
    m.add_class::<Policy>()?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(_run, m)?)?;
    m.add_function(wrap_pyfunction!(worker_main, m)?)?;
    m.add_function(wrap_pyfunction!(_check_results, m)?)?;
    m.add_function(wrap_pyfunction!(_bench_map_rust, m)?)?;
    m.add("METHODS", engine::method_names())?;
    m.add("POLICY_METHODS", engine::policy_methods().iter().map(|m| m.name()).collect::<Vec<_>>())?;
    m.add("RUN_COLUMNS", engine::run_columns())?;
    m.add("COUNT_COLUMNS", engine::count_columns())?;
    m.add("SUMMARY_COLUMNS", engine::summary_columns())?;
    m.add("TIMING_COLUMNS", engine::timing_columns())?;
    Ok(())
}
