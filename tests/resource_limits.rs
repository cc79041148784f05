//! Resource limits end to end (issue 14), with the real binaries:
//! - a `plan` killed with SIGKILL mid-sweep keeps its finished jobs in
//!   runs.csv, and `plan --resume` runs only the rest, every row once;
//! - a worker whose allocation fails under its address-space cap (here a
//!   hard RLIMIT_AS far below the job, set by a wrapper, so that the
//!   estimate "was wrong") fails that one job with an "out of memory" row
//!   naming the estimate and the limit, and the other jobs complete;
//! - the panel count the estimate uses is the one the map builds;
//! - the estimate of an iterative map build is above its measured peak
//!   RSS, within a factor of 4.
//!
//! The refusals themselves (exit 2, nothing written) are cases of the
//! bad-input corpus (tests/bad_inputs/*memory*).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;

fn fresh_dir(name: &str) -> PathBuf {
    common::fresh_dir(&format!("limits-{name}"), "thesis_square.toml")
}

/// Data rows of DIR/runs.csv (complete lines only).
fn rows(dir: &Path) -> Vec<csv::StringRecord> {
    let Ok(mut r) = csv::ReaderBuilder::new().flexible(true).from_path(dir.join("runs.csv")) else { return vec![] };
    r.records().filter_map(Result::ok).filter(|r| r.get(r.len() - 1) == Some("end")).collect()
}

const SEEDS: usize = 8;

#[test]
fn a_killed_plan_keeps_its_finished_jobs_and_resumes() {
    let dir = fresh_dir("kill");
    // Eight RRT* jobs of about half a second each: the kill lands after the first.
    let sweep = format!(
        "name = \"kill\"\nworkspace = \"ws.toml\"\ngoal = [1.0, 1.0]\nstarts = [[-4.0, 0.0]]\nmethods = [\"rrt_star\"]\n\
         seeds = {:?}\n[cost]\nbeta = [1.0]\nrho = [1.0]\nu_max = [1.0]\n[rrt_star]\niterations = 40000\n",
        (0..SEEDS).collect::<Vec<_>>()
    );
    std::fs::write(dir.join("sweep.toml"), sweep).unwrap();
    let out = dir.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_coordinator"))
        .args(["plan", "sweep.toml", "--out", "out"])
        .current_dir(&dir)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while rows(&out).is_empty() && t0.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let kept = rows(&out).len();
    assert!(kept >= 1, "a finished job is in runs.csv before the plan ends");
    assert!(kept < SEEDS, "the kill came after all {SEEDS} jobs; the test needs slower jobs");
    assert!(!out.join("report.md").exists());

    let resumed = Command::new(env!("CARGO_BIN_EXE_coordinator"))
        .args(["plan", "sweep.toml", "--out", "out", "--resume"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&resumed.stderr);
    assert!(resumed.status.success(), "{stderr}");
    let done_before: usize = stderr
        .split("already done)")
        .next()
        .and_then(|s| s.rsplit('(').next())
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or_else(|| panic!("no `(N already done)` in: {stderr}"));
    assert!(done_before >= kept, "resume kept the {kept} journalled jobs: {stderr}");
    let all = rows(&out);
    assert_eq!(all.len(), SEEDS, "every job once");
    let mut jobs: Vec<_> = all.iter().map(|r| r[0].to_string()).collect();
    jobs.sort();
    jobs.dedup();
    assert_eq!(jobs.len(), SEEDS);
    assert!(out.join("report.md").exists());
    // Without --resume the folder is refused, as for `run`.
    let again = Command::new(env!("CARGO_BIN_EXE_coordinator")).args(["plan", "sweep.toml", "--out", "out"]).current_dir(&dir).output().unwrap();
    assert_eq!(again.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_worker_out_of_memory_fails_its_job_with_the_estimate_and_the_rest_completes() {
    let dir = fresh_dir("oom");
    // The optimal job at 2 mm: about 31 M nodes, an estimate of 0.6 GB,
    // under the 4 GB limit; the wrapper's cap of 400 MB (soft and hard) makes it fail.
    // The RRT* job is small and must complete.
    let sweep = "name = \"oom\"\nworkspace = \"ws.toml\"\ngoal = [1.0, 1.0]\nstarts = [[-4.0, 0.0]]\nmethods = [\"rrt_star\", \"optimal\"]\n\
                 seeds = [0]\n[cost]\nbeta = [1.0]\nrho = [1.0]\nu_max = [1.0]\n[rrt_star]\niterations = 500\n[optimal]\nresolution = 0.002\n\
                 [service]\nmax_job_memory = \"4 GB\"\nretries = 2\n";
    std::fs::write(dir.join("sweep.toml"), sweep).unwrap();
    let wrapper = dir.join("capped-worker.sh");
    std::fs::write(&wrapper, format!("#!/bin/sh\nulimit -v 400000\nexec {} \"$@\"\n", env!("CARGO_BIN_EXE_worker"))).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&wrapper, std::fs::Permissions::from_mode(0o755)).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_coordinator"))
        .args(["run", "sweep.toml", "--out", "out", "--workers", "1"])
        .current_dir(&dir)
        .env("HAPF_WORKER", &wrapper)
        .env("HAPF_WORKER_THREADS", "1")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let all = rows(&dir.join("out"));
    assert_eq!(all.len(), 2, "{stderr}");
    let header = hapf_report::output::run_header();
    let col = |name: &str| header.iter().position(|c| c == name).unwrap();
    let (status, reason) = (col("status"), col("reason"));
    let by_method = |m: &str| all.iter().find(|r| &r[col("method")] == m).unwrap_or_else(|| panic!("no {m} row"));
    let optimal = by_method("optimal");
    assert_eq!(&optimal[status], "failed");
    let reason = &optimal[reason];
    assert!(reason.starts_with("out of memory: job estimate ") && reason.contains("limit 4.00 GB"), "{reason}");
    assert!(reason.contains("not retried"), "{reason}");
    assert_eq!(&by_method("rrt_star")[status], "ok");
    assert!(stderr.contains("0 retries"), "a job out of memory is not retried: {stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_estimated_panel_count_is_the_one_the_map_builds() {
    use hapf_proto::job::MapParams;
    use hapf_algorithms::map::harmonic_map::HarmonicMap;
    for (ws, n) in [(hapf_proto::fixtures::thesis_workspace(), 800), (common::nonconvex_ws(), 400), (common::nonconvex_ws(), 64)] {
        let map = HarmonicMap::build(&ws, &MapParams::uniform(n)).unwrap();
        let est = hapf_proto::resources::panel_count(&ws, &MapParams::uniform(n));
        // Equal, except that a concave polygon vertex may be counted as graded.
        assert!(est >= map.panel_count() && est <= map.panel_count() + 12 * 8, "{}: estimated {est}, built {}", ws.name, map.panel_count());
        // The feature rule's estimate is an upper bound, and not a loose one.
        let params = MapParams { boundary_panels: n, panels: hapf_proto::job::PanelRule::Feature, ..MapParams::DEFAULT };
        let map = HarmonicMap::build(&ws, &params).unwrap();
        let est = hapf_proto::resources::panel_count(&ws, &params);
        assert!(est >= map.panel_count() && est <= 3 * map.panel_count(), "{} feature: estimated {est}, built {}", ws.name, map.panel_count());
        // Under the default disk series the estimate counts the map's
        // series unknowns exactly, and its panels (the disks have none):
        // exactly under uniform panels, from above under the default
        // feature panels, as without series.
        let default = MapParams { boundary_panels: n, ..MapParams::DEFAULT };
        let map = HarmonicMap::build(&ws, &default).unwrap();
        let (unknowns, disks) = hapf_proto::resources::phases::series_unknowns(&ws, &default);
        let orders = map.series_orders();
        assert_eq!((unknowns, disks), (orders.iter().map(|p| 2 * p + 1).sum(), orders.len()), "{}", ws.name);
        let est = hapf_proto::resources::panel_count(&ws, &default);
        assert!(est >= map.panel_count() && est <= 3 * map.panel_count(), "{} series: estimated {est}, built {}", ws.name, map.panel_count());
        let uniform = MapParams { panels: hapf_proto::job::PanelRule::Uniform, ..default };
        let map = HarmonicMap::build(&ws, &uniform).unwrap();
        let est = hapf_proto::resources::panel_count(&ws, &uniform);
        assert!(est >= map.panel_count() && est <= map.panel_count() + 12 * 8, "{} uniform series: estimated {est}, built {}", ws.name, map.panel_count());
    }
}

/// Child mode of the test below: build one map and print VmHWM.
const RSS_CHILD: &str = "HAPF_TEST_MAP_RSS_CHILD";

fn crowded_job() -> hapf_proto::job::Job {
    let mut job = hapf_proto::fixtures::thesis_job(vec![hapf_proto::job::Method::Harmonic]);
    job.workspace = hapf_proto::fixtures::random_disk_field(4, 12.0, 50, 0.093).unwrap();
    job.map = hapf_proto::job::MapParams::DEFAULT;
    job.starts = vec![[0.05, 0.05]];
    job
}

#[test]
fn an_iterative_map_build_stays_within_its_memory_estimate() {
    let job = crowded_job();
    if std::env::var_os(RSS_CHILD).is_some() {
        let map = hapf_algorithms::map::harmonic_map::HarmonicMap::build(&job.workspace, &job.map).unwrap();
        let status = std::fs::read_to_string("/proc/self/status").unwrap();
        let kb: f64 = status.lines().find(|l| l.starts_with("VmHWM:")).unwrap().split_whitespace().nth(1).unwrap().parse().unwrap();
        println!("RSS_BYTES={} PANELS={} ITERATIVE={}", kb * 1024.0, map.panel_count(), map.solver_iterations().is_some());
        return;
    }
    // A fresh process, so that the peak is this map's alone.
    let out = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "an_iterative_map_build_stays_within_its_memory_estimate", "--nocapture", "--test-threads", "1"])
        .env(RSS_CHILD, "1")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().find(|l| l.contains("RSS_BYTES=")).unwrap_or_else(|| panic!("child output: {text}"));
    let field = |k: &str| line.split_whitespace().find_map(|w| w.strip_prefix(k)).unwrap().to_string();
    let rss: f64 = field("RSS_BYTES=").parse().unwrap();
    assert_eq!(field("ITERATIVE="), "true", "the field must be large enough for GMRES: {line}");
    let est = hapf_proto::resources::estimate(&job);
    let what = est.peak.as_ref().map(|p| p.what.clone()).unwrap_or_default();
    assert!(what.contains("GMRES"), "{what}");
    let est = est.bytes as f64;
    assert!(est >= rss && est <= 4.0 * rss, "estimate {est:.3e} B vs measured peak {rss:.3e} B ({line})");
}
