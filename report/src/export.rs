//! `coordinator export DIR --ompl-log LOGS [--ompl-db FILE]`: a finished
//! (or merged) output folder in OMPL's benchmark format, so that hapf's
//! methods load into Planner Arena beside OMPL's planners (issue 22,
//! DESIGN.md section 15).
//!
//! The mapping, built once here as a [`Benchmark`] and then written two ways:
//! - one *experiment* per cost configuration (β, ρ, ū) and start, named
//!   `<sweep>_start<i>_(<x>,<y>)`; its experiment properties are the
//!   workspace, start, goal, β, ρ, ū and J* (the fast-marching optimum
//!   T(start) of the `optimal` row, [`crate::summary::optimal_costs`]).
//!   Cost configurations of one start share the name and differ in β, ρ, ū:
//!   OMPL's parametrised experiments, which Planner Arena offers as
//!   "problem parameters";
//! - one *planner* per method and configuration (`hapf_<method>_<label>`,
//!   [`planner_of`]), its settings as common properties, one *run* per seed;
//! - run properties [`RUN_PROPERTIES`], and RRT*'s anytime curve as the
//!   progress block ([`PROGRESS_PROPERTIES`]).
//!
//! [`ompl_log`] writes the text OMPL's `ompl_benchmark_statistics.py`
//! reads; [`arena_db`] writes the SQLite database that script makes from
//! that text, directly. Both take the same tokens from the [`Benchmark`],
//! so the two databases hold the same values. OMPL's grammar and reader take
//! one experiment per log file, so the log is a folder of files, one per
//! experiment, numbered in the order [`arena_db`] numbers them.

pub mod arena_db;
pub mod ompl_log;

use crate::axes::problem_key;
use crate::output::{anytime_path, read_anytime, read_runs};
use hapf_proto::row::fmt_f64;
use crate::summary::{optimal_costs, succeeded};
use hapf_proto::job::{CostParams, Method, RunRow, Status};
use hapf_proto::InputError;
use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

/// The library name and version of the log's first line (`hapf version
/// 0.1.0`); OMPL's reader stores them as `experiments.version` "hapf 0.1.0".
pub const LIBRARY: &str = "hapf";
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The run properties, sorted by name as OMPL's `Benchmark::saveResultsToStream`
/// sorts them (so the `runs` table's columns come in OMPL's order):
/// `best cost` is the common functional J (`cost`, DESIGN.md section 8, the
/// ranking column), `gap` is cost / J* − 1 for a run that succeeded, `time`
/// is `plan_s`, `train time` is `train_s`, `solved` is `reached`,
/// `solution clearance` is `min_clearance`.
pub const RUN_PROPERTIES: [&str; 8] = [
    "best cost REAL",
    "gap REAL",
    "solution clearance REAL",
    "solution length REAL",
    "solved BOOLEAN",
    "status ENUM",
    "time REAL",
    "train time REAL",
];

/// The progress properties of RRT*'s anytime curve (`anytime/<job>_<start>.csv`),
/// sorted by name as OMPL 2.0's log sorts them: the best J so far, the
/// iteration, and the time since the planner started [s].
pub const PROGRESS_PROPERTIES: [&str; 3] = ["best cost REAL", "iterations INTEGER", "time REAL"];

/// OMPL's own status enum line (`ompl::base::PlannerStatus`, TYPE_COUNT = 10
/// values, exactly as OMPL 2.0 writes it). hapf's statuses map onto it
/// ([`status_value`]) rather than declaring an enum of their own: the
/// script inserts an enum only when its name is new, so a database made
/// from OMPL's logs and hapf's together keeps one consistent `status`.
pub const STATUS_ENUM: &str =
    "status|Unknown status|Invalid start|Invalid goal|Unrecognized goal type|Timeout|Approximate solution|Exact solution|Crash|Unknown status|Unknown status";

/// One experiment of the log (one file), as text tokens: every value is the
/// exact token the log holds, so that [`arena_db`] stores what OMPL's reader
/// would store from that log.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    /// One token (OMPL's reader takes the line's last word).
    pub name: String,
    /// The log file's name, `<n>_<sweep>_start<i>_<cost>.log`, numbered so
    /// that a shell's sorted glob reads the files in this order.
    pub file_name: String,
    /// `(name TYPE, value)`, sorted by name (OMPL's map order).
    pub properties: Vec<(String, String)>,
    pub host: String,
    pub date: String,
    /// The multi-line setup block: the folder's sweep.toml and workspace.toml.
    pub setup: String,
    pub seed: String,
    pub time_limit: String,
    pub memory_limit: String,
    pub runs_per_planner: usize,
    pub total_time: String,
    pub planners: Vec<Planner>,
}

/// One planner of an experiment: a method in one configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Planner {
    /// One line, `hapf_<method>[_<label>]`.
    pub name: String,
    /// `(key, value)` sorted by key.
    pub common: Vec<(String, String)>,
    /// One token per [`RUN_PROPERTIES`] entry per run; `""` is a missing value.
    pub runs: Vec<Vec<String>>,
    /// Per run, its samples, one token per [`PROGRESS_PROPERTIES`] entry;
    /// `None` for a planner without progress.
    pub progress: Option<Vec<Vec<[String; 3]>>>,
}

/// The whole export.
#[derive(Debug, Clone, PartialEq)]
pub struct Benchmark {
    pub experiments: Vec<Experiment>,
}

impl Benchmark {
    /// The `experiments.version` OMPL's reader stores: `"<library> <version>"`.
    pub fn version() -> String {
        format!("{LIBRARY} {VERSION}")
    }
}

/// Why an export failed: bad input (exit 2) or an error writing (exit 1).
#[derive(Debug)]
pub enum ExportError {
    Input(InputError),
    Io(String),
}

impl ExportError {
    pub fn exit_code(&self) -> i32 {
        match self {
            ExportError::Input(_) => 2,
            ExportError::Io(_) => 1,
        }
    }
}

impl fmt::Display for ExportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ExportError::Input(e) => write!(f, "{e}"),
            ExportError::Io(m) => write!(f, "{m}"),
        }
    }
}

impl From<InputError> for ExportError {
    fn from(e: InputError) -> Self {
        ExportError::Input(e)
    }
}

/// `coordinator export`: reads DIR, then writes the log folder and/or the
/// database. Every input is checked (and the benchmark built) before
/// anything is written.
pub fn export(dir: &Path, log_dir: Option<&Path>, db: Option<&Path>) -> Result<Benchmark, ExportError> {
    if log_dir.is_none() && db.is_none() {
        return Err(InputError::new("command line", "--ompl-log", "give --ompl-log, --ompl-db or both: there is nothing to write").into());
    }
    let bench = build(dir)?;
    if let Some(l) = log_dir {
        ompl_log::check_target(l)?;
    }
    if let Some(d) = db {
        arena_db::check_target(d)?;
    }
    if let Some(l) = log_dir {
        ompl_log::write(&bench, l).map_err(|e| ExportError::Io(format!("{}: cannot write the log: {e}", l.display())))?;
    }
    if let Some(d) = db {
        arena_db::write(&bench, d).map_err(|e| ExportError::Io(format!("{}: cannot write the database: {e}", d.display())))?;
    }
    Ok(bench)
}

/// A value as a log token: finite numbers in Rust's shortest round-trip
/// form; NaN (a missing value) as the empty field, +∞ as `inf` (both of
/// which OMPL's reader stores as NULL); −∞, which OMPL's reader would store
/// as the text "-inf", as `nan` (also NULL).
pub fn token(x: f64) -> String {
    if x.is_finite() || x.is_nan() {
        fmt_f64(x)
    } else if x > 0.0 {
        "inf".into()
    } else {
        "nan".into()
    }
}

/// hapf's status as OMPL's [`STATUS_ENUM`] value: an ok row that reached the
/// goal is an exact solution (6); one that stopped short with a path (a
/// stalled rollout) an approximate solution (5), and one with no path (RRT*
/// that never connected) a timeout (4, OMPL's "failed to find a
/// solution"); a job that ran out of time a timeout (4); a numerical
/// failure a crash (7).
pub fn status_value(r: &RunRow) -> u8 {
    match r.status {
        Status::Ok if r.reached => 6,
        Status::Ok if r.path_length.is_finite() && r.path_length > 0.0 => 5,
        Status::Ok | Status::Timeout => 4,
        Status::Failed => 7,
    }
}

/// The planner a row belongs to: its name and its common properties. The
/// one function that reads a configuration's *settings* (the runs.csv
/// schema's configuration name and method-specific axis columns), so that
/// a change of schema is mended here alone.
///
/// The name is `hapf_<method>` plus the configuration's label without its
/// cost part (`b1_r1_u1`, which the experiment's β, ρ, ū already say) and
/// without a repeat of the method's name: `hapf_offline_g15_l0.5_gam1_n2000_a10`,
/// `hapf_ceiling_kf0.05_kc1000`, `hapf_rrt_star`. The same planner then
/// has the same name in every experiment, as Planner Arena groups them.
/// Common properties: `config`, `method`, and every setting column the row
/// carries (its method's columns, `RunRow::settings`), sorted by key as
/// OMPL writes them.
pub fn planner_of(r: &RunRow) -> (String, Vec<(String, String)>) {
    let method = r.method.name();
    let cost = hapf_proto::job::cost_config(&CostParams { beta: r.beta, rho: r.rho, u_max: r.u_max });
    let label = r.config.strip_suffix(cost.as_str()).map_or(r.config.as_str(), |s| s.trim_end_matches('_'));
    let label = label.strip_prefix(method).map_or(label, |s| s.trim_start_matches('_'));
    let name = if label.is_empty() { format!("{LIBRARY}_{method}") } else { format!("{LIBRARY}_{method}_{label}") };
    let mut common = vec![("config".to_string(), r.config.clone()), ("method".to_string(), method.to_string())];
    for (column, v) in &r.settings {
        if v.is_finite() {
            common.push((column.clone(), fmt_f64(*v)));
        }
    }
    common.sort();
    (one_line(&name), common.into_iter().map(|(k, v)| (one_line(&k), one_line(&v))).collect())
}

/// Whether a method's rows carry an anytime curve (the progress block):
/// `MethodInfo::anytime`.
fn has_progress(m: Method) -> bool {
    m.info().anytime
}

/// What the folder's input copies say: the sweep's name, its setup text,
/// the service's limits, and when the sweep started. Read from
/// DIR/sweep.toml and DIR/workspace.toml (the copies `run`, `plan` and
/// `merge` write): the copy's `workspace` key is relative to the user's
/// folder, so the text is parsed with it pointed at DIR/workspace.toml
/// (`output::load_with_texts` would look beside DIR for the user's file).
struct SweepCopy {
    name: String,
    setup: String,
    time_limit_s: f64,
    memory_limit_mb: f64,
    /// sweep.toml's modification time: when the inputs were copied, at the
    /// sweep's start (or the merge's).
    started: Option<std::time::SystemTime>,
}

fn sweep_copy(dir: &Path) -> Result<SweepCopy, InputError> {
    let (sweep, sweep_text, ws_text) = crate::output::read_sweep_copy(dir)?;
    let setup = setup_block(&format!("# sweep.toml\n{}\n# workspace.toml\n{}", sweep_text.trim_end(), ws_text.trim_end()));
    Ok(SweepCopy {
        name: sweep.name,
        setup,
        time_limit_s: sweep.service.job_timeout_s,
        memory_limit_mb: sweep.service.max_job_memory as f64 / (1024.0 * 1024.0),
        started: std::fs::metadata(dir.join("sweep.toml")).and_then(|m| m.modified()).ok(),
    })
}

/// Reads DIR and forms the benchmark: rows grouped by (β, ρ, ū, start) into
/// experiments, by [`planner_of`] into planners (registry order, then
/// name), by seed into runs.
pub fn build(dir: &Path) -> Result<Benchmark, InputError> {
    let runs_path = dir.join("runs.csv");
    let rows = read_runs(&runs_path, false)?;
    if rows.is_empty() {
        return Err(InputError::new(runs_path.display().to_string(), "", "has no rows: there is nothing to export"));
    }
    let copy = sweep_copy(dir)?;
    let j_star = optimal_costs(&rows);
    let mut by_experiment: BTreeMap<(u64, u64, u64, usize), Vec<&RunRow>> = BTreeMap::new();
    for r in &rows {
        by_experiment.entry(problem_key(r)).or_default().push(r);
    }
    let width = by_experiment.len().to_string().len();
    let host = host_name();
    let date = copy.started.map_or_else(|| "unknown".to_string(), utc_date);
    let sweep_name: String = copy.name.split_whitespace().collect::<Vec<_>>().join("_");
    let mut experiments = Vec::with_capacity(by_experiment.len());
    for (n, (key, rows)) in by_experiment.into_iter().enumerate() {
        let first = rows[0];
        let j = j_star.get(&key).map_or(f64::NAN, |j| j.value);
        let planners = planners(dir, &rows, j)?;
        let cost = hapf_proto::job::cost_config(&CostParams { beta: first.beta, rho: first.rho, u_max: first.u_max });
        // OMPL's format fixes the log's first line (the library's version),
        // so the experiment name (the second) says when `cost` is a
        // length, beside the `objective` property.
        let under = if first.objective == hapf_proto::job::Objective::Length { "_length" } else { "" };
        let name = format!("{sweep_name}{under}_start{}_({},{})", first.start_index, fmt_f64(first.start_x), fmt_f64(first.start_y));
        let mut properties = vec![
            ("beta REAL", token(first.beta)),
            ("goal_x REAL", token(first.goal_x)),
            ("goal_y REAL", token(first.goal_y)),
            // What `cost` is: `quadratic` (J) or `length` (OMPL's
            // PathLengthOptimizationObjective).
            ("objective TEXT", first.objective.name().to_string()),
            ("rho REAL", token(first.rho)),
            ("start_index INTEGER", first.start_index.to_string()),
            ("start_x REAL", token(first.start_x)),
            ("start_y REAL", token(first.start_y)),
            ("u_max REAL", token(first.u_max)),
            ("workspace TEXT", one_line(&first.workspace).replace(" = ", "=")),
        ];
        // A missing J* is left out: OMPL's reader stores an experiment
        // property's text as it is, and `nan` would be a string in a REAL column.
        if j.is_finite() {
            properties.push(("j_star REAL", token(j)));
        }
        properties.sort();
        let seed = rows.iter().map(|r| r.seed).min().unwrap_or(0);
        let total: f64 = rows.iter().flat_map(|r| [r.plan_s, r.train_s]).filter(|x| x.is_finite()).sum();
        experiments.push(Experiment {
            file_name: format!("{:0width$}_{sweep_name}_start{}_{cost}.log", n + 1, first.start_index),
            name,
            properties: properties.into_iter().map(|(k, v)| (k.to_string(), v)).collect(),
            host: host.clone(),
            date: date.clone(),
            setup: copy.setup.clone(),
            seed: seed.to_string(),
            time_limit: token(copy.time_limit_s),
            memory_limit: token(copy.memory_limit_mb),
            runs_per_planner: planners.iter().map(|p| p.runs.len()).max().unwrap_or(0),
            total_time: token(total),
            planners,
        });
    }
    Ok(Benchmark { experiments })
}

/// The planners of one experiment, with their runs and progress.
fn planners(dir: &Path, rows: &[&RunRow], j_star: f64) -> Result<Vec<Planner>, InputError> {
    let mut by_planner: BTreeMap<(Method, String), (Vec<(String, String)>, Vec<&RunRow>)> = BTreeMap::new();
    for r in rows {
        let (name, common) = planner_of(r);
        by_planner.entry((r.method, name)).or_insert_with(|| (common, Vec::new())).1.push(r);
    }
    let mut out = Vec::with_capacity(by_planner.len());
    for ((method, name), (common, mut runs)) in by_planner {
        runs.sort_by(|a, b| (a.seed, &a.job).cmp(&(b.seed, &b.job)));
        let progress = if has_progress(method) {
            Some(runs.iter().map(|r| progress_of(dir, r)).collect::<Result<Vec<_>, _>>()?)
        } else {
            None
        };
        out.push(Planner { name, common, runs: runs.iter().map(|r| run_tokens(r, j_star)).collect(), progress });
    }
    Ok(out)
}

/// A run's tokens, in [`RUN_PROPERTIES`] order.
fn run_tokens(r: &RunRow, j_star: f64) -> Vec<String> {
    let gap = if succeeded(r) { r.cost / j_star - 1.0 } else { f64::NAN };
    vec![
        token(r.cost),
        token(gap),
        token(r.min_clearance),
        token(r.path_length),
        if r.reached { "1" } else { "0" }.to_string(),
        status_value(r).to_string(),
        token(r.plan_s),
        token(r.train_s),
    ]
}

/// A run's progress samples, in [`PROGRESS_PROPERTIES`] order, from its
/// anytime file (none for a row without one, such as a failed row). A
/// sample whose time token repeats the previous one (times never decrease)
/// is dropped: the progress table's key is (run, time), and OMPL's reader
/// keeps the first.
fn progress_of(dir: &Path, r: &RunRow) -> Result<Vec<[String; 3]>, InputError> {
    if !anytime_path(dir, &r.job, r.start_index).is_file() {
        return Ok(Vec::new());
    }
    let a = read_anytime(dir, &r.job, r.start_index)?;
    let mut out: Vec<[String; 3]> = Vec::with_capacity(a.checkpoints.len());
    for (iteration, time, cost) in a.checkpoints {
        let t = token(time);
        if out.last().is_some_and(|s| s[2] == t) {
            continue;
        }
        out.push([token(cost), iteration.to_string(), t]);
    }
    Ok(out)
}

/// A multi-line block's content: every line ends in a newline (a carriage
/// return is one, as Python's reader takes it), and a line that would start
/// with the block's end marker `|>>>` gets a leading space (OMPL's reader
/// ends the block at the first such line).
fn setup_block(text: &str) -> String {
    let text = text.replace("\r\n", "\n").replace('\r', "\n");
    let mut out = String::with_capacity(text.len() + 1);
    for line in text.split_terminator('\n') {
        if line.starts_with("|>>>") {
            out.push(' ');
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// Text on one line, trimmed: newlines and other control characters become
/// spaces (a log line is one line).
pub fn one_line(s: &str) -> String {
    s.chars().map(|c| if c.is_control() { ' ' } else { c }).collect::<String>().trim().to_string()
}

/// This host's name, one token (`UNKNOWN` as OMPL writes when it has none).
/// runs.csv does not record where jobs ran: this is the host that exported.
fn host_name() -> String {
    let mut buf = [0u8; 256];
    // SAFETY: the buffer is valid for its length; gethostname writes at most that.
    let ok = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len()) } == 0;
    let name = if ok { String::from_utf8_lossy(&buf[..buf.iter().position(|&b| b == 0).unwrap_or(buf.len())]).to_string() } else { String::new() };
    let name: String = name.split_whitespace().collect();
    if name.is_empty() { "UNKNOWN".into() } else { name }
}

/// `YYYY-MM-DD HH:MM:SS` in UTC, OMPL's `Starting at` layout.
fn utc_date(t: std::time::SystemTime) -> String {
    let secs = t.duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let (y, m, d) = civil_from_days(days);
    format!("{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02}", rem / 3600, rem % 3600 / 60, rem % 60)
}

/// The proleptic Gregorian date of a day count since 1970-01-01 (Howard
/// Hinnant's `civil_from_days`).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(method: Method, config: &str) -> RunRow {
        let job = hapf_proto::fixtures::unit_square_job("j", config, vec![method]);
        RunRow::template(&job, &job.methods[0].clone(), 0)
    }

    #[test]
    fn dates_match_known_calendar_days() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(civil_from_days(20_804), (2026, 12, 17));
        let t = std::time::UNIX_EPOCH + std::time::Duration::from_secs(1_797_498_504);
        assert_eq!(utc_date(t), "2026-12-17 09:08:24");
    }

    #[test]
    fn planner_names_drop_the_cost_part_and_a_repeated_method_name() {
        let mut r = row(Method::Ceiling, "ceiling_kf0.05_kc1000_b1_r1_u1");
        (r.beta, r.rho, r.u_max) = (1.0, 1.0, 1.0);
        assert_eq!(planner_of(&r).0, "hapf_ceiling_kf0.05_kc1000");
        let mut r = row(Method::RrtStar, "b2_r1_u0.5");
        (r.beta, r.rho, r.u_max) = (2.0, 1.0, 0.5);
        let (name, common) = planner_of(&r);
        assert_eq!(name, "hapf_rrt_star");
        assert!(common.windows(2).all(|w| w[0].0 < w[1].0), "sorted by key: {common:?}");
        assert!(common.contains(&("config".into(), "b2_r1_u0.5".into())) && !common.iter().any(|(k, _)| k == "beta"));
    }

    #[test]
    fn missing_values_are_tokens_ompls_reader_stores_as_null() {
        assert_eq!([token(f64::NAN), token(f64::INFINITY), token(f64::NEG_INFINITY), token(0.25)], ["", "inf", "nan", "0.25"]);
    }

    #[test]
    fn statuses_map_onto_ompls_planner_status() {
        let mut r = row(Method::Offline, "c");
        (r.status, r.reached) = (Status::Ok, true);
        assert_eq!(status_value(&r), 6);
        (r.reached, r.path_length) = (false, 3.0);
        assert_eq!(status_value(&r), 5);
        r.path_length = f64::NAN;
        assert_eq!(status_value(&r), 4);
        r.status = Status::Failed;
        assert_eq!(status_value(&r), 7);
        let names: Vec<&str> = STATUS_ENUM.split('|').collect();
        assert_eq!((names[0], names[5], names[6], names[7], names[8]), ("status", "Timeout", "Approximate solution", "Exact solution", "Crash"));
    }
}
