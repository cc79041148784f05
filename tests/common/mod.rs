//! Helpers shared by the integration tests.
#![allow(dead_code)]

use hapf_proto::workspace::Workspace;
use std::path::{Path, PathBuf};

/// A file shipped under experiments/.
pub fn experiments(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments").join(rel)
}

/// An empty scratch folder `hapf-<name>-<pid>` under the temporary
/// directory holding a copy of experiments/workspaces/`workspace` as
/// ws.toml, for a sweep file that names `workspace = "ws.toml"`.
pub fn fresh_dir(name: &str, workspace: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hapf-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(experiments(&format!("workspaces/{workspace}")), dir.join("ws.toml")).unwrap();
    dir
}

/// The shipped non-convex workspace (a U-shaped room).
pub fn nonconvex_ws() -> Workspace {
    Workspace::load(&experiments("workspaces/nonconvex.toml")).unwrap()
}

/// `count` seeded starts with clearance > 0.05, uniform in the workspace
/// (the library's ChaCha8 sampler, so the set is fixed by the seed).
pub fn random_starts(ws: &Workspace, count: usize, seed: u64) -> Vec<[f64; 2]> {
    hapf_algorithms::thesis::samples::uniform(ws, count, 0.05, seed, &|_| true).unwrap().iter().map(|p| [p.x, p.y]).collect()
}

/// runs.csv at `path` without its timing columns (train_s, plan_s), which
/// differ between any two runs; the header is the first record.
pub fn rows_without_timing(path: &Path) -> Vec<Vec<String>> {
    let mut rdr = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header = rdr.headers().unwrap().clone();
    let keep: Vec<usize> = header.iter().enumerate().filter(|(_, h)| *h != "train_s" && *h != "plan_s").map(|(i, _)| i).collect();
    let mut out = vec![keep.iter().map(|&i| header[i].to_string()).collect()];
    out.extend(rdr.records().map(|r| {
        let r = r.expect("a whole record");
        keep.iter().map(|&i| r[i].to_string()).collect()
    }));
    out
}

/// A small sweep for service-level tests (2 harmonic and 2 rrt_star jobs,
/// about a second each), written with a copy of its workspace into `dir`
/// (so that any user who can read `dir` can run it). Returns its path.
pub fn write_small_sweep(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::copy(experiments("workspaces/thesis_square.toml"), dir.join("ws.toml")).unwrap();
    let sweep = dir.join("sweep.toml");
    let text = r#"name = "small"
workspace = "ws.toml"
goal = [1.0, 1.0]
starts = [[-4.0, 0.0]]
methods = ["harmonic", "rrt_star"]
seeds = [0]
[cost]
beta = [1.0, 2.0]
rho = [1.0]
u_max = [1.0]
[hapf]
grid = [4]
samples = [50]
[map]
boundary_panels = 64
[rrt_star]
iterations = 400
"#;
    std::fs::write(&sweep, text).unwrap();
    sweep
}

/// Copies the tree `from` into `to` (created), leaving out every file
/// named in `skip`, at any depth.
pub fn copy_dir(from: &Path, to: &Path, skip: &[&str]) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target, skip);
        } else if !skip.iter().any(|s| e.file_name() == *s) {
            std::fs::copy(e.path(), target).unwrap();
        }
    }
}
