//! `queries = [[sx, sy, gx, gy], ...]` end to end, through the real
//! binaries: jobs grouped by goal give every query the row it would get in a
//! sweep of its goal alone at the same index (RRT*'s stream and the side
//! files are keyed by the query's index, not its place in a job), `run`
//! with two workers gives `plan`'s rows, each row's gap uses its own
//! query's J*, and the OMPL export has one experiment per query with that
//! query's goal.

mod common;

use hapf_report::output::{read_runs, read_trajectory, trajectory_path};
use hapf_report::summary::summarize;
use hapf_proto::job::{Method, RunRow};
use std::collections::BTreeMap;
use std::fs;
use std::path::Path;
use std::process::Command;

const COORDINATOR: &str = env!("CARGO_BIN_EXE_coordinator");

const SETTINGS: &str = r#"methods = ["harmonic", "rrt_star", "prm_star", "optimal"]
seeds = [0, 1]
[cost]
beta = [1.0]
rho = [1.0]
u_max = [1.0]
[map]
boundary_panels = 200
[rrt_star]
iterations = 1500
[prm_star]
milestones = [1500]
[optimal]
resolution = 0.05
"#;

/// Three queries, two goals: goal (1, 1) holds queries 0 and 2.
const QUERIES: &str = "queries = [[-4.0, 0.0, 1.0, 1.0], [4.0, -4.0, -3.0, 3.0], [0.0, 4.0, 1.0, 1.0]]\n";

fn coordinator(args: &[&str]) {
    let out = Command::new(COORDINATOR).args(args).output().unwrap();
    assert!(out.status.success(), "coordinator {args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

type Rows = BTreeMap<(String, Method, usize, u64), (RunRow, Vec<String>)>;

/// The rows of `dir`/runs.csv by (config, method, start_index, seed), job
/// ids and timings cleared, with their cells (NaN is an empty cell).
fn rows(dir: &Path) -> Rows {
    read_runs(&dir.join("runs.csv"), false)
        .unwrap()
        .into_iter()
        .map(|mut r| {
            (r.job, r.train_s, r.plan_s) = (String::new(), 0.0, 0.0);
            let cells = r.record();
            ((r.config.clone(), r.method, r.start_index, r.seed), (r, cells))
        })
        .collect()
}

#[test]
fn queries_are_grouped_by_goal_without_changing_any_row() {
    let dir = common::fresh_dir("queries", "thesis_square.toml");
    let s = |p: &str| dir.join(p).display().to_string();
    fs::write(dir.join("q.toml"), format!("name = \"q\"\nworkspace = \"ws.toml\"\n{QUERIES}{SETTINGS}")).unwrap();
    // The same starts towards (1, 1) alone: query 1's start sits between.
    fs::write(dir.join("one.toml"), format!("name = \"one\"\nworkspace = \"ws.toml\"\ngoal = [1.0, 1.0]\nstarts = [[-4.0, 0.0], [4.0, -4.0], [0.0, 4.0]]\n{SETTINGS}"))
        .unwrap();
    coordinator(&["plan", &s("q.toml"), "--out", &s("q_plan")]);
    coordinator(&["plan", &s("one.toml"), "--out", &s("one_plan")]);
    coordinator(&["run", &s("q.toml"), "--out", &s("q_run"), "--workers", "2"]);

    let q = rows(&dir.join("q_plan"));
    let one = rows(&dir.join("one_plan"));
    assert_eq!(q.len(), 3 * (2 + 2 + 2 + 1), "3 queries x (harmonic, rrt_star, prm_star per seed; optimal once)");
    let queries = [([-4.0, 0.0], [1.0, 1.0]), ([4.0, -4.0], [-3.0, 3.0]), ([0.0, 4.0], [1.0, 1.0])];
    for ((_, m, i, seed), (r, cells)) in &q {
        let (start, goal) = queries[*i];
        assert_eq!(([r.start_x, r.start_y], [r.goal_x, r.goal_y]), (start, goal), "{} row {i}: its own query's start and goal", m.name());
        assert!(r.status == hapf_proto::job::Status::Ok, "{} {i} {seed}: {}", m.name(), r.reason);
        if goal == [1.0, 1.0] {
            let alone = &one[&(r.config.clone(), *m, *i, *seed)].1;
            assert_eq!(alone, cells, "{} query {i} seed {seed}: the row of its goal's sweep", m.name());
        }
    }
    // Every RRT* row reached with its own stream: query 1 differs by seed.
    assert_ne!(q[&("b1_r1_u1".into(), Method::RrtStar, 1, 0)].0.cost, q[&("b1_r1_u1".into(), Method::RrtStar, 1, 1)].0.cost);
    let cells = |m: &Rows| m.values().map(|(_, c)| c.clone()).collect::<Vec<_>>();
    assert_eq!(cells(&q), cells(&rows(&dir.join("q_run"))), "run --workers 2 gives plan's rows");

    // Side files are named by the query's index, and hold its path.
    let all: Vec<RunRow> = read_runs(&dir.join("q_plan/runs.csv"), false).unwrap();
    for r in &all {
        let path = trajectory_path(&dir.join("q_plan"), &r.job, r.method, r.start_index);
        let t = read_trajectory(&path, r.method, r.start_index).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!([t.points[0][1], t.points[0][2]], [r.start_x, r.start_y], "{}", path.display());
    }

    // Each gap is against its own query's J*.
    for line in summarize(&all).iter().filter(|l| l.method == Method::RrtStar) {
        let opt = all.iter().find(|r| r.method == Method::Optimal && r.start_index == line.start_index).unwrap();
        assert_eq!(line.optimal_cost.to_bits(), opt.cost_native.to_bits(), "query {}", line.start_index);
        assert!((line.optimality_gap - (line.cost_median / opt.cost_native - 1.0)).abs() < 1e-12);
        assert_eq!([line.goal_x, line.goal_y], queries[line.start_index].1);
    }
    assert!(fs::read_to_string(dir.join("q_plan/report.md")).unwrap().contains("rrt_star"));

    // The export: one experiment per query, with that query's goal.
    coordinator(&["export", &s("q_plan"), "--ompl-log", &s("q_plan/ompl"), "--ompl-db", &s("q_plan/arena.db")]);
    let db = rusqlite::Connection::open(dir.join("q_plan/arena.db")).unwrap();
    let mut stmt = db.prepare("SELECT start_index, start_x, start_y, goal_x, goal_y FROM experiments ORDER BY start_index").unwrap();
    let got: Vec<(i64, f64, f64, f64, f64)> = stmt.query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?, r.get(4)?))).unwrap().map(Result::unwrap).collect();
    let want: Vec<_> = queries.iter().enumerate().map(|(i, (s, g))| (i as i64, s[0], s[1], g[0], g[1])).collect();
    assert_eq!(got, want);
    assert_eq!(fs::read_dir(dir.join("q_plan/ompl")).unwrap().count(), 3);
    let _ = fs::remove_dir_all(&dir);
}
