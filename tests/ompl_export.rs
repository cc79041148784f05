//! `coordinator export`: OMPL's benchmark logs and Planner Arena's database
//! from real output folders (`plan`, and `run --shard` then `merge`): the
//! database's runs are runs.csv's rows, failed rows included; the logs
//! follow OMPL's grammar; paths and names with spaces; bad input exits 2.
//! OMPL's own reader is the Python test (tests/python_ompl/).

mod common;

use hapf_report::export::{PROGRESS_PROPERTIES, RUN_PROPERTIES, STATUS_ENUM};
use hapf_report::output::read_runs;
use hapf_proto::job::{Method, RunRow, Status};
use rusqlite::Connection;
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const COORDINATOR: &str = env!("CARGO_BIN_EXE_coordinator");
const WORKER: &str = env!("CARGO_BIN_EXE_worker");

/// Two starts, two cost configurations, two seeds; `grid = 3` gives
/// `failed` offline rows (the RBF spacing needs G ≥ 4), `grid = 6` ok ones.
/// Small map, tree and grid: about a second of work.
fn sweep_text(betas: &str) -> String {
    format!(
        r#"name = "tiny export"
workspace = "ws.toml"
goal = [1.0, 1.0]
starts = [[-4.0, 0.0], [4.0, -4.0]]
methods = ["harmonic", "offline", "rrt_star", "optimal"]
seeds = [0, 1]
[cost]
beta = {betas}
rho = [1.0]
u_max = [1.0]
[hapf]
grid = [3, 6]
samples = [100]
[map]
boundary_panels = 64
[rrt_star]
iterations = 500
[optimal]
resolution = 0.1
"#
    )
}

/// A scratch folder whose path has spaces, holding the sweep and its workspace.
fn fixture(name: &str, betas: &str) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("hapf export {name} {}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    fs::copy(common::experiments("workspaces/thesis_square.toml"), dir.join("ws.toml")).unwrap();
    let sweep = dir.join("sweep file.toml");
    fs::write(&sweep, sweep_text(betas)).unwrap();
    (dir, sweep)
}

fn coordinator(args: &[&str]) -> Output {
    Command::new(COORDINATOR).args(args).env("HAPF_WORKER", WORKER).output().expect("coordinator starts")
}

fn ok(args: &[&str]) -> Output {
    let out = coordinator(args);
    assert!(out.status.success(), "coordinator {args:?} failed ({:?}):\n{}", out.status, String::from_utf8_lossy(&out.stderr));
    out
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// A REAL or NULL column as an Option; runs.csv's NaN and ±∞ are missing.
fn some(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// (start, β, ρ, ū, config, method): where a runs.csv row's run sits in the database.
type Place = (i64, u64, u64, u64, String, String);
/// (best cost, solution length, time, solved, status) of one run.
type Measured = (Option<f64>, Option<f64>, Option<f64>, i64, i64);

/// The database's runs by place, each place's runs in id order (seed order).
fn db_runs(db: &Path) -> BTreeMap<Place, Vec<Measured>> {
    let conn = Connection::open(db).unwrap();
    let mut stmt = conn
        .prepare(
            "SELECT e.start_index, e.beta, e.rho, e.u_max, c.settings, r.best_cost, r.solution_length, r.time, r.solved, r.status
             FROM runs r JOIN experiments e ON e.id = r.experimentid JOIN plannerConfigs c ON c.id = r.plannerid ORDER BY r.id",
        )
        .unwrap();
    let mut out: BTreeMap<Place, Vec<Measured>> = BTreeMap::new();
    let rows = stmt
        .query_map([], |r| {
            let settings: String = r.get(4)?;
            let setting = |key: &str| settings.split("\n;").find_map(|kv| kv.strip_prefix(&format!("{key} = "))).unwrap_or("").to_string();
            let place = (r.get::<_, i64>(0)?, r.get::<_, f64>(1)?.to_bits(), r.get::<_, f64>(2)?.to_bits(), r.get::<_, f64>(3)?.to_bits(), setting("config"), setting("method"));
            Ok((place, (r.get(5)?, r.get(6)?, r.get(7)?, r.get(8)?, r.get(9)?)))
        })
        .unwrap();
    for row in rows {
        let (place, m) = row.unwrap();
        out.entry(place).or_default().push(m);
    }
    out
}

/// runs.csv's rows by the same places, each place's rows by seed.
fn csv_runs(rows: &[RunRow]) -> BTreeMap<Place, Vec<Measured>> {
    let mut by: BTreeMap<Place, Vec<&RunRow>> = BTreeMap::new();
    for r in rows {
        let place = (r.start_index as i64, r.beta.to_bits(), r.rho.to_bits(), r.u_max.to_bits(), r.config.clone(), r.method.name().to_string());
        by.entry(place).or_default().push(r);
    }
    by.into_iter()
        .map(|(k, mut v)| {
            v.sort_by_key(|r| r.seed);
            let m = v.iter().map(|r| (some(r.cost), some(r.path_length), some(r.plan_s), r.reached as i64, hapf_report::export::status_value(r) as i64)).collect();
            (k, m)
        })
        .collect()
}

fn count(conn: &Connection, sql: &str) -> i64 {
    conn.query_row(sql, [], |r| r.get(0)).unwrap()
}

#[test]
fn database_runs_equal_runs_csv_row_for_row_with_failed_rows() {
    let (dir, sweep) = fixture("rows", "[1.0, 2.0]");
    let out = dir.join("out dir");
    ok(&["plan", p(&sweep), "--out", p(&out)]);
    let (logs, db) = (dir.join("ompl logs"), dir.join("arena db/planner arena.db"));
    ok(&["export", p(&out), "--ompl-log", p(&logs), "--ompl-db", p(&db)]);
    let rows = read_runs(&out.join("runs.csv"), false).unwrap();
    let failed = rows.iter().filter(|r| r.status == Status::Failed).count();
    assert!(failed > 0 && failed < rows.len(), "the sweep has failed rows and ok rows ({failed} of {})", rows.len());
    // Every row is one run in its experiment and planner: cost, length, time, solved, status.
    assert_eq!(db_runs(&db), csv_runs(&rows), "the database's runs are runs.csv's rows");
    let conn = Connection::open(&db).unwrap();
    assert_eq!(count(&conn, "SELECT COUNT(*) FROM runs") as usize, rows.len());
    assert_eq!(count(&conn, "SELECT COUNT(*) FROM runs WHERE status = 7 AND best_cost IS NULL AND solved = 0") as usize, failed, "failed rows are crashes with no cost");
    // One experiment per cost configuration and start; the sweep name's space is gone from the name.
    assert_eq!(count(&conn, "SELECT COUNT(*) FROM experiments"), 4);
    let names: Vec<String> = conn.prepare("SELECT name FROM experiments GROUP BY name ORDER BY MIN(id)").unwrap().query_map([], |r| r.get(0)).unwrap().map(Result::unwrap).collect();
    assert_eq!(names, ["tiny_export_start0_(-4,0)", "tiny_export_start1_(4,-4)"]);
    assert_eq!(count(&conn, "SELECT COUNT(*) FROM experiments WHERE j_star > 0 AND workspace = 'thesis-square'"), 4, "J* and the workspace are experiment properties");
    // One planner per method and configuration (harmonic, offline at G = 3 and 6, rrt_star, optimal),
    // named alike in every experiment; its settings name the whole configuration, cost part included,
    // so each cost configuration has its own plannerConfigs row, shared by its starts.
    let planners: Vec<String> = conn.prepare("SELECT name FROM plannerConfigs ORDER BY id").unwrap().query_map([], |r| r.get(0)).unwrap().map(Result::unwrap).collect();
    let one_cost = ["hapf_harmonic", "hapf_offline_g3_l0.5_gam1_n100", "hapf_offline_g6_l0.5_gam1_n100", "hapf_rrt_star", "hapf_optimal"];
    assert_eq!(planners, [one_cost, one_cost].concat());
    assert_eq!(count(&conn, "SELECT COUNT(DISTINCT plannerid) FROM runs GROUP BY experimentid LIMIT 1"), 5);
    // RRT*'s anytime curves are the progress rows, of RRT*'s runs only, every RRT* run with some.
    let rrt_runs = rows.iter().filter(|r| r.method == Method::RrtStar).count() as i64;
    assert_eq!(count(&conn, "SELECT COUNT(DISTINCT runid) FROM progress"), rrt_runs);
    assert_eq!(count(&conn, "SELECT COUNT(*) FROM progress p JOIN runs r ON r.id = p.runid JOIN plannerConfigs c ON c.id = r.plannerid WHERE c.name != 'hapf_rrt_star'"), 0);
    // The gap is cost / J* - 1 on the rows that succeeded.
    let bad_gaps = count(&conn, "SELECT COUNT(*) FROM runs r JOIN experiments e ON e.id = r.experimentid WHERE r.gap IS NOT NULL AND abs(r.gap - (r.best_cost / e.j_star - 1)) > 1e-12");
    assert_eq!(bad_gaps, 0);
    let _ = fs::remove_dir_all(&dir);
}

/// Reads one log by OMPL's grammar (doc/markdown/benchmark.md), as strictly
/// as OMPL's reader needs it: the counts, the markers, the `; ` run lines and
/// the `v,v,v,;` progress samples. Returns (experiment name, planners, runs).
fn read_log(text: &str) -> (String, usize, usize) {
    let mut lines = text.split('\n');
    let mut next = || lines.next().expect("the log goes on");
    let leading = |l: &str, tail: &str| -> usize {
        l.strip_suffix(tail).unwrap_or_else(|| panic!("`{l}` should end in `{tail}`")).parse().unwrap_or_else(|_| panic!("`{l}`: a count"))
    };
    assert!(next().starts_with("hapf version "));
    let name = next().strip_prefix("Experiment ").expect("Experiment line").to_string();
    assert!(!name.contains(char::is_whitespace), "the reader takes the name's last word: `{name}`");
    for _ in 0..leading(next(), " experiment properties") {
        let l = next();
        let (key, value) = l.split_once(" = ").expect("`name TYPE = value`");
        assert!(key.split(' ').count() == 2 && !value.is_empty() && !value.contains(" = "), "property `{l}`");
    }
    assert!(next().starts_with("Running on ") && next().starts_with("Starting at "));
    assert_eq!(next(), "<<<|");
    while next() != "|>>>" {}
    assert!(next().ends_with(" is the random seed") && next().ends_with(" seconds per run") && next().ends_with(" MB per run"));
    assert!(next().ends_with(" runs per planner") && next().ends_with(" seconds spent to collect the data"));
    assert_eq!((next(), next()), ("1 enum type", STATUS_ENUM));
    let planners = leading(next(), " planners");
    let mut runs = 0;
    for _ in 0..planners {
        assert!(next().starts_with("hapf_"));
        for _ in 0..leading(next(), " common properties") {
            assert!(next().contains(" = "));
        }
        assert_eq!(leading(next(), " properties for each run"), RUN_PROPERTIES.len());
        for want in RUN_PROPERTIES {
            assert_eq!(next(), want);
        }
        let n = leading(next(), " runs");
        for _ in 0..n {
            let l = next();
            assert!(l.ends_with("; "), "a run line ends in `; `: `{l}`");
            assert_eq!(l.split("; ").count() - 1, RUN_PROPERTIES.len(), "`{l}`");
        }
        runs += n;
        let mut l = next();
        if l != "." {
            assert_eq!(leading(l, " progress properties for each run"), PROGRESS_PROPERTIES.len());
            for want in PROGRESS_PROPERTIES {
                assert_eq!(next(), want);
            }
            assert_eq!(leading(next(), " runs"), n, "one progress line per run");
            for _ in 0..n {
                let samples = next();
                assert!(samples.is_empty() || samples.ends_with(",;"), "`{samples}`");
                for s in samples.split(';').filter(|s| !s.is_empty()) {
                    assert_eq!(s.split(',').count() - 1, PROGRESS_PROPERTIES.len(), "sample `{s}` is `v1,v2,v3,`");
                }
            }
            l = next();
        }
        assert_eq!(l, ".", "a planner ends in `.`");
    }
    assert_eq!(next(), "", "the file ends after the last planner");
    (name, planners, runs)
}

#[test]
fn logs_follow_ompls_grammar_one_experiment_per_file_in_database_order() {
    let (dir, sweep) = fixture("grammar", "[1.0]");
    let out = dir.join("out");
    ok(&["plan", p(&sweep), "--out", p(&out)]);
    let (logs, db) = (dir.join("logs"), dir.join("b.db"));
    ok(&["export", p(&out), "--ompl-log", p(&logs), "--ompl-db", p(&db)]);
    let mut files: Vec<PathBuf> = fs::read_dir(&logs).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    let read: Vec<(String, usize, usize)> = files.iter().map(|f| read_log(&fs::read_to_string(f).unwrap())).collect();
    let conn = Connection::open(&db).unwrap();
    let in_db: Vec<(String, usize, usize)> = conn
        .prepare("SELECT e.name, COUNT(DISTINCT r.plannerid), COUNT(*) FROM experiments e JOIN runs r ON r.experimentid = e.id GROUP BY e.id ORDER BY e.id")
        .unwrap()
        .query_map([], |r| Ok((r.get(0)?, r.get::<_, i64>(1)? as usize, r.get::<_, i64>(2)? as usize)))
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert_eq!(read, in_db, "the sorted files are the database's experiments, in order");
    // A second export into the same folder replaces the logs, leaving exactly this export's.
    ok(&["export", p(&out), "--ompl-log", p(&logs)]);
    assert_eq!(fs::read_dir(&logs).unwrap().count(), files.len());
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn a_merged_sharded_sweep_exports_the_runs_of_the_whole() {
    let (dir, sweep) = fixture("shards", "[1.0]");
    let (whole, s0, s1, merged) = (dir.join("whole"), dir.join("s 0"), dir.join("s 1"), dir.join("merged"));
    ok(&["plan", p(&sweep), "--out", p(&whole)]);
    ok(&["run", p(&sweep), "--out", p(&s0), "--workers", "1", "--shard", "0/2"]);
    ok(&["run", p(&sweep), "--out", p(&s1), "--workers", "1", "--shard", "1/2"]);
    ok(&["merge", p(&s0), p(&s1), "--out", p(&merged)]);
    let (db_whole, db_merged) = (dir.join("whole.db"), dir.join("merged.db"));
    ok(&["export", p(&whole), "--ompl-db", p(&db_whole)]);
    ok(&["export", p(&merged), "--ompl-db", p(&db_merged)]);
    let rows = read_runs(&merged.join("runs.csv"), false).unwrap();
    assert_eq!(db_runs(&db_merged), csv_runs(&rows), "the merged export's runs are the merged runs.csv");
    // Timing aside (time, train time), the merged export is the unsharded one.
    let untimed = |db: &Path| -> Vec<Vec<String>> {
        let conn = Connection::open(db).unwrap();
        let sql = "SELECT e.name, e.j_star, c.name, c.settings, r.best_cost, r.gap, r.solution_clearance, r.solution_length, r.solved, r.status
                   FROM runs r JOIN experiments e ON e.id = r.experimentid JOIN plannerConfigs c ON c.id = r.plannerid ORDER BY r.id";
        let mut stmt = conn.prepare(sql).unwrap();
        let n = stmt.column_count();
        stmt.query_map([], |r| (0..n).map(|i| r.get::<_, rusqlite::types::Value>(i).map(|v| format!("{v:?}"))).collect()).unwrap().map(Result::unwrap).collect()
    };
    assert_eq!(untimed(&db_merged), untimed(&db_whole));
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn bad_export_input_exits_2_and_writes_nothing() {
    let dir = std::env::temp_dir().join(format!("hapf export bad {}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(dir.join("not results")).unwrap();
    let expect_2 = |args: &[&str], needle: &str| {
        let out = coordinator(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: `{err}` should name `{needle}`");
    };
    let logs = dir.join("logs");
    let empty = dir.join("not results");
    expect_2(&["export", p(&empty), "--ompl-log", p(&logs)], "runs.csv");
    expect_2(&["export", p(&empty)], "--ompl-log");
    // A real folder, but targets that must not be touched.
    let (fix, sweep) = fixture("bad-targets", "[1.0]");
    let out = fix.join("out");
    ok(&["plan", p(&sweep), "--out", p(&out)]);
    fs::write(dir.join("a file"), "keep").unwrap();
    expect_2(&["export", p(&out), "--ompl-log", p(&dir.join("a file"))], "--ompl-log");
    fs::create_dir_all(&logs).unwrap();
    fs::write(logs.join("notes.txt"), "mine").unwrap();
    expect_2(&["export", p(&out), "--ompl-log", p(&logs), "--ompl-db", p(&dir.join("x.db"))], "notes.txt");
    expect_2(&["export", p(&out), "--ompl-db", p(&dir)], "--ompl-db");
    assert_eq!(fs::read_to_string(dir.join("a file")).unwrap(), "keep");
    assert_eq!(fs::read_dir(&logs).unwrap().count(), 1, "the foreign folder is untouched");
    assert!(!dir.join("x.db").exists(), "nothing is written when a target is refused");
    let _ = fs::remove_dir_all(&dir);
    let _ = fs::remove_dir_all(&fix);
}
