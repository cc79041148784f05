//! Determinism by seed across execution paths: every method, trained ones
//! included, gives the same runs.csv (timing columns aside) in one process
//! with rayon over the cores (`plan`) and in two single-threaded worker
//! processes (`run --workers 2`), and the same again on a second `plan`.
//! A parallel reduction whose order depended on the thread count would
//! show up here.

use std::path::Path;
use std::process::Command;

mod common;

const SWEEP: &str = r#"
name = "determinism"
workspace = "ws.toml"
goal = [1.0, 1.0]
starts = [[-4.0, 0.0], [0.0, 4.0]]
methods = ["harmonic", "offline", "online", "ceiling", "energy", "roadmap", "rrt_star", "prm_star", "optimal"]
seeds = [3, 4]
[cost]
beta = [1.0]
rho = [1.0]
u_max = [1.0]
[hapf]
grid = [6]
samples = [200]
[rrt_star]
iterations = 1000
[optimal]
resolution = 0.1
[ceiling]
resolution = 0.05
[energy]
iterations = 3
[roadmap]
samples = [300]
[prm_star]
milestones = [500]
# The thesis's τ: under the scaled default, roadmap at 300 samples follows
# its critic to within 3-5 mm of a disk, where the 0.05 m panels are not
# valid, and stops (issue 28); this test needs every row ok.
[map]
tau = "thesis"
"#;

fn coordinator(dir: &Path, args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_coordinator")).args(args).current_dir(dir).output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

/// runs.csv with the timing columns blanked.
fn rows(path: &Path) -> Vec<Vec<String>> {
    let mut rdr = csv::Reader::from_path(path).unwrap();
    let h = rdr.headers().unwrap().clone();
    let timing: Vec<bool> = h.iter().map(|c| c == "train_s" || c == "plan_s").collect();
    rdr.records()
        .map(|r| r.unwrap().iter().zip(&timing).map(|(v, t)| if *t { String::new() } else { v.to_string() }).collect())
        .collect()
}

#[test]
fn every_method_gives_the_same_rows_in_plan_and_in_two_workers() {
    let dir = common::fresh_dir("determinism", "thesis_square.toml");
    std::fs::write(dir.join("sweep.toml"), SWEEP).unwrap();
    coordinator(&dir, &["plan", "sweep.toml", "--out", "plan"]);
    coordinator(&dir, &["plan", "sweep.toml", "--out", "plan2"]);
    coordinator(&dir, &["run", "sweep.toml", "--out", "run", "--workers", "2"]);
    let plan = rows(&dir.join("plan/runs.csv"));
    // 2 seeds x (3 HAPF methods + energy + roadmap + rrt_star + prm_star)
    // x 2 starts, plus the 2 rows each of optimal and ceiling (no seed).
    assert_eq!(plan.len(), 2 * 7 * 2 + 2 + 2);
    let status = csv::Reader::from_path(dir.join("plan/runs.csv")).unwrap().headers().unwrap().iter().position(|c| c == "status").unwrap();
    assert!(plan.iter().all(|r| r[status] == "ok"), "every row ok");
    assert_eq!(rows(&dir.join("plan2/runs.csv")), plan, "plan twice");
    assert_eq!(rows(&dir.join("run/runs.csv")), plan, "run --workers 2 against plan");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue 12: 2 configurations x 40 random starts on the U-shaped room give
/// the same rows under `plan` and `run --workers 2`, every row keeps its
/// start index and drawn coordinates, and the starts are the same for every
/// method and configuration.
#[test]
fn random_starts_give_the_same_rows_in_plan_and_run_on_the_nonconvex_room() {
    let dir = common::fresh_dir("random-starts", "nonconvex.toml");
    let sweep = "name = \"random\"\nworkspace = \"ws.toml\"\ngoal = [1.5, 1.5]\nmethods = [\"harmonic\", \"offline\", \"ceiling\"]\nseeds = [0]\n\
                 [random_starts]\ncount = 40\nseed = 11\n[cost]\nbeta = [1.0]\nrho = [1.0]\nu_max = [1.0]\n\
                 [hapf]\ngrid = [6, 8]\nsamples = [200]\n[map]\nboundary_panels = 400\n[ceiling]\nresolution = 0.05\n";
    std::fs::write(dir.join("sweep.toml"), sweep).unwrap();
    coordinator(&dir, &["plan", "sweep.toml", "--out", "plan"]);
    coordinator(&dir, &["run", "sweep.toml", "--out", "run", "--workers", "2"]);
    let plan = rows(&dir.join("plan/runs.csv"));
    // offline: 2 configurations x 40; harmonic and ceiling: 40 each.
    assert_eq!(plan.len(), 2 * 40 + 40 + 40);
    assert_eq!(rows(&dir.join("run/runs.csv")), plan, "run --workers 2 against plan");
    let mut rdr = csv::Reader::from_path(dir.join("plan/runs.csv")).unwrap();
    let h = rdr.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (i, x, y) = (col("start_index"), col("start_x"), col("start_y"));
    let mut at = std::collections::BTreeMap::new();
    for r in &plan {
        let prev = at.insert(r[i].parse::<usize>().unwrap(), (r[x].clone(), r[y].clone()));
        assert!(prev.is_none_or(|p| p == (r[x].clone(), r[y].clone())), "start {} moved between rows", r[i]);
    }
    assert_eq!(at.keys().copied().collect::<Vec<_>>(), (0..40).collect::<Vec<_>>());
    let _ = std::fs::remove_dir_all(&dir);
}
