//! The sweep service end to end, with the real binaries (issue 5):
//! `run` against `plan`, kill -9 of workers and of the coordinator,
//! resume, concurrent sweeps, shards and merge, garbage on the wire,
//! timeouts and a job that crashes its worker every time.
//!
//! Test hooks of the worker (documented in `hapf_worker::service::job_loop`):
//! `HAPF_TEST_JOB_DELAY_MS` makes every job slow enough to be killed
//! mid-flight, `HAPF_TEST_CRASH_JOB=<id>` makes a worker abort on that job,
//! and `worker --garbage N` sends N malformed requests.
//!
//! Comparisons drop the timing columns (train_s, plan_s), which differ
//! between any two runs.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

const COORDINATOR: &str = env!("CARGO_BIN_EXE_coordinator");
const WORKER: &str = env!("CARGO_BIN_EXE_worker");

const WORKSPACE: &str = r#"name = "service-square"
[boundary]
polygon = [[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]]
[[obstacle]]
disk = { center = [-2.0, 0.5], radius = 1.0 }
[[obstacle]]
disk = { center = [0.5, 2.5], radius = 0.8 }
[[obstacle]]
disk = { center = [2.5, -1.5], radius = 1.0 }
"#;

/// 2·5 harmonic jobs (per β and seed) + 2·5 rrt_star jobs = 20 jobs of 2
/// listed starts and 2 random ones (so kill -9, resume, shards and merge
/// cover start sets too), cheap enough (small map, grid and tree) that the
/// test is about the service, not the methods.
fn sweep_text(seeds: &str, service: &str) -> String {
    format!(
        r#"name = "service-test"
workspace = "workspace.toml"
goal = [1.0, 1.0]
starts = [[-4.0, 0.0], [4.0, -4.0]]
methods = ["harmonic", "rrt_star"]
random_starts = {{ count = 2, seed = 5 }}
seeds = {seeds}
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
{service}
"#
    )
}

const SEEDS: &str = "[0, 1, 2, 3, 4]";
const JOBS: usize = 20;
/// Starts per job: 2 listed, 2 drawn.
const STARTS: usize = 4;

/// A fresh scratch folder holding the sweep and its workspace.
fn fixture(name: &str, service: &str) -> (PathBuf, PathBuf) {
    fixture_with(name, SEEDS, service)
}

fn fixture_with(name: &str, seeds: &str, service: &str) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("hapf-service-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    fs::write(dir.join("workspace.toml"), WORKSPACE).unwrap();
    let sweep = dir.join("sweep.toml");
    fs::write(&sweep, sweep_text(seeds, service)).unwrap();
    (dir, sweep)
}

fn coordinator(args: &[&str]) -> Command {
    let mut c = Command::new(COORDINATOR);
    c.args(args).env("HAPF_WORKER", WORKER).env_remove("HAPF_TEST_JOB_DELAY_MS").env_remove("HAPF_TEST_CRASH_JOB");
    c
}

fn run_ok(c: &mut Command) -> Output {
    let out = c.output().expect("coordinator starts");
    assert!(
        out.status.success(),
        "coordinator failed ({:?}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// runs.csv without the timing columns, as records.
fn rows_without_timing(dir: &Path) -> Vec<Vec<String>> {
    let mut rdr = csv::Reader::from_path(dir.join("runs.csv")).expect("runs.csv exists");
    let header = rdr.headers().unwrap().clone();
    let keep: Vec<usize> = header.iter().enumerate().filter(|(_, h)| *h != "train_s" && *h != "plan_s").map(|(i, _)| i).collect();
    let mut out = vec![keep.iter().map(|&i| header[i].to_string()).collect()];
    for rec in rdr.records() {
        let rec = rec.expect("a whole record");
        out.push(keep.iter().map(|&i| rec[i].to_string()).collect());
    }
    out
}

/// summary.csv without its timing medians, as lines.
fn summary_without_timing(dir: &Path) -> Vec<Vec<String>> {
    let mut rdr = csv::Reader::from_path(dir.join("summary.csv")).expect("summary.csv exists");
    let header = rdr.headers().unwrap().clone();
    let keep: Vec<usize> = header.iter().enumerate().filter(|(_, h)| !h.ends_with("_s_median")).map(|(i, _)| i).collect();
    rdr.records().map(|r| { let r = r.unwrap(); keep.iter().map(|&i| r[i].to_string()).collect() }).collect()
}

fn column(rows: &[Vec<String>], name: &str) -> Vec<String> {
    let i = rows[0].iter().position(|h| h == name).unwrap();
    rows[1..].iter().map(|r| r[i].clone()).collect()
}

/// The undisturbed reference: `plan` on the default sweep.
fn reference() -> &'static Vec<Vec<String>> {
    static REF: OnceLock<Vec<Vec<String>>> = OnceLock::new();
    REF.get_or_init(|| {
        let (dir, sweep) = fixture("reference", "");
        let out = dir.join("plan");
        run_ok(&mut coordinator(&["plan", p(&sweep), "--out", p(&out)]));
        let rows = rows_without_timing(&out);
        assert_eq!(rows.len() - 1, JOBS * STARTS, "one row per (job, start)");
        let jobs: BTreeSet<String> = column(&rows, "job").into_iter().collect();
        assert_eq!(jobs.len(), JOBS);
        rows
    })
}

fn assert_same_as_reference(dir: &Path, what: &str) {
    let got = rows_without_timing(dir);
    let want = reference();
    assert_eq!(got.len(), want.len(), "{what}: row count");
    for (k, (g, w)) in got.iter().zip(want.iter()).enumerate() {
        assert_eq!(g, w, "{what}: row {k} differs from plan's");
    }
}

/// Process ids of the live `worker` children of `parent`.
fn worker_children(parent: u32) -> Vec<u32> {
    let mut out = Vec::new();
    for e in fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else { continue };
        let Ok(stat) = fs::read_to_string(format!("/proc/{pid}/stat")) else { continue };
        // pid (comm) state ppid ...
        let Some(close) = stat.rfind(')') else { continue };
        let comm = &stat[stat.find('(').unwrap_or(0) + 1..close];
        let rest: Vec<&str> = stat[close + 1..].split_whitespace().collect();
        if comm == "worker" && rest.get(1).and_then(|s| s.parse::<u32>().ok()) == Some(parent) && rest[0] != "Z" {
            out.push(pid);
        }
    }
    out
}

/// Whether a process is still running (a zombie is not).
fn running(pid: u32) -> bool {
    match fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => stat.rfind(')').map(|c| stat[c + 1..].split_whitespace().next() != Some("Z")).unwrap_or(false),
        Err(_) => false,
    }
}

/// The value of `flag` on a process's command line.
fn worker_arg(pid: u32, flag: &str) -> String {
    let cmdline = fs::read(format!("/proc/{pid}/cmdline")).unwrap();
    let args: Vec<String> = cmdline.split(|b| *b == 0).map(|s| String::from_utf8_lossy(s).to_string()).collect();
    args[args.iter().position(|a| a == flag).unwrap() + 1].clone()
}

/// iceoryx2 files (in /dev/shm and this user's iceoryx2 folder) whose names start with `prefix`.
fn files_with_prefix(prefix: &str) -> Vec<PathBuf> {
    fn walk(dir: &Path, prefix: &str, out: &mut Vec<PathBuf>) {
        for e in fs::read_dir(dir).into_iter().flatten().flatten() {
            if e.path().is_dir() {
                walk(&e.path(), prefix, out);
            } else if e.file_name().to_string_lossy().starts_with(prefix) {
                out.push(e.path());
            }
        }
    }
    let mut out = Vec::new();
    walk(Path::new("/dev/shm"), prefix, &mut out);
    walk(&hapf_ipc::transport::ipc_dir(), prefix, &mut out);
    out
}

fn kill9(pid: u32) {
    let _ = Command::new("kill").args(["-9", &pid.to_string()]).status();
}

fn spawn_run(sweep: &Path, out: &Path, extra: &[&str], delay_ms: u64) -> Child {
    let mut args = vec!["run", p(sweep), "--out", p(out), "--workers", "2"];
    args.extend_from_slice(extra);
    let mut c = coordinator(&args);
    c.env("HAPF_TEST_JOB_DELAY_MS", delay_ms.to_string()).stdout(Stdio::null()).stderr(Stdio::piped());
    c.spawn().expect("coordinator starts")
}

fn wait_ok(child: Child) -> String {
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "coordinator failed ({:?}):\n{err}", out.status);
    err
}

/// Rows journalled so far (lines of runs.csv after the header).
fn journalled(out: &Path) -> usize {
    fs::read_to_string(out.join("runs.csv")).map_or(0, |t| t.lines().count().saturating_sub(1))
}

/// Waits until `cond` holds (up to 60 s).
fn wait_for(mut cond: impl FnMut() -> bool, what: &str) {
    let t = Instant::now();
    while !cond() {
        assert!(t.elapsed() < Duration::from_secs(60), "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn summary_count(stderr: &str, what: &str) -> u64 {
    let line = stderr.lines().rev().find(|l| l.starts_with("hapf run:") && l.contains(what)).unwrap_or_else(|| panic!("no summary in:\n{stderr}"));
    let before = &line[..line.find(what).unwrap()];
    before.trim_end().rsplit([' ', ',', ';', '(']).next().unwrap().parse().unwrap()
}

/// Checks that DIR holds a tree file exactly for the RRT* rows the tree
/// figure draws (the lowest seed of each configuration and start; every
/// start here, there are fewer than 8), each drawn as
/// plots/rrt_tree_<config>_<start>.svg, and an anytime curve for every
/// RRT* row. The rows come from DIR's runs.csv, so the rule is checked by
/// brute force, not by the code that applies it.
fn assert_trees_only_where_drawn(dir: &Path, what: &str) {
    let rows = rows_without_timing(dir);
    let (job, config, method, seed, start) =
        (column(&rows, "job"), column(&rows, "config"), column(&rows, "method"), column(&rows, "seed"), column(&rows, "start_index"));
    let rrt: Vec<usize> = (0..job.len()).filter(|&k| method[k] == "rrt_star").collect();
    assert!(!rrt.is_empty(), "{what}: no rrt_star rows");
    let lowest = |k: usize| {
        rrt.iter().filter(|&&o| config[o] == config[k] && start[o] == start[k]).map(|&o| seed[o].parse::<u64>().unwrap()).min().unwrap()
    };
    let want: BTreeSet<String> =
        rrt.iter().filter(|&&k| seed[k].parse::<u64>().unwrap() == lowest(k)).map(|&k| format!("{}_{}.csv", job[k], start[k])).collect();
    let listed = |sub: &str| -> BTreeSet<String> {
        fs::read_dir(dir.join(sub)).map(|d| d.map(|e| e.unwrap().file_name().to_string_lossy().to_string()).collect()).unwrap_or_default()
    };
    assert_eq!(listed("trees"), want, "{what}: tree files");
    assert!(want.len() < rrt.len(), "{what}: the sweep has rows whose tree is not kept");
    let anytime = listed("anytime");
    assert!(rrt.iter().all(|&k| anytime.contains(&format!("{}_{}.csv", job[k], start[k]))), "{what}: an anytime curve for every rrt_star row");
    let plots = listed("plots");
    for &k in rrt.iter().filter(|&&k| seed[k].parse::<u64>().unwrap() == lowest(k)) {
        let svg = format!("rrt_tree_{}_{}.svg", config[k], start[k]);
        assert!(plots.contains(&svg), "{what}: {svg} was not drawn");
        let text = fs::read_to_string(dir.join("plots").join(&svg)).unwrap();
        assert!(text.contains("class=\"tree\"") && !text.contains("tree (0 edges)"), "{what}: {svg} has no tree");
    }
}

#[test]
fn plan_keeps_the_trees_the_figure_draws_and_no_other() {
    let (dir, sweep) = fixture("trees-plan", "");
    let out = dir.join("plan");
    run_ok(&mut coordinator(&["plan", p(&sweep), "--out", p(&out)]));
    assert_trees_only_where_drawn(&out, "plan");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn run_with_two_workers_matches_plan() {
    let (dir, sweep) = fixture("matches-plan", "");
    let out = dir.join("run");
    run_ok(&mut coordinator(&["run", p(&sweep), "--out", p(&out), "--workers", "2"]));
    assert_same_as_reference(&out, "run --workers 2");
    assert_trees_only_where_drawn(&out, "run --workers 2");
    assert!(out.join("sweep.toml").is_file() && out.join("workspace.toml").is_file());
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn killing_workers_mid_job_loses_and_duplicates_nothing() {
    let (dir, sweep) = fixture("kill-workers", "[service]\nretries = 50\n");
    let out = dir.join("run");
    let child = spawn_run(&sweep, &out, &[], 250);
    let coord = child.id();
    let mut killed = Vec::new();
    // Kill a worker 6 times, at different moments of its job (the delay is 250 ms).
    for k in 0..6u64 {
        wait_for(|| worker_children(coord).len() == 2 || journalled(&out) >= JOBS * STARTS, "two workers");
        let ws = worker_children(coord);
        let Some(&victim) = ws.get((k % 2) as usize).or(ws.first()) else { break };
        std::thread::sleep(Duration::from_millis(40 + 37 * k));
        kill9(victim);
        killed.push(victim);
    }
    let err = wait_ok(child);
    assert!(killed.len() >= 5, "killed only {} workers", killed.len());
    assert!(summary_count(&err, "worker deaths") >= 5, "deaths not counted:\n{err}");
    assert_same_as_reference(&out, "run with killed workers");
    assert!(column(&rows_without_timing(&out), "status").iter().all(|s| s == "ok"), "every row ok");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn killing_the_coordinator_then_resuming_gives_the_same_file() {
    let (dir, sweep) = fixture("kill-coordinator", "");
    let out = dir.join("run");
    let mut child = spawn_run(&sweep, &out, &[], 200);
    let coord = child.id();
    wait_for(|| journalled(&out) >= 3 * STARTS, "three journalled jobs");
    let workers = worker_children(coord);
    assert!(!workers.is_empty(), "the coordinator has workers");
    let prefix = worker_arg(workers[0], "--prefix");
    kill9(coord);
    let _ = child.wait();
    wait_for(|| workers.iter().all(|&w| !running(w)), "the orphaned workers to exit");
    assert!(journalled(&out) < JOBS * STARTS, "the sweep was interrupted");

    // Without --resume the folder is refused and left as it is.
    let before = fs::read(out.join("runs.csv")).unwrap();
    let refused = coordinator(&["run", p(&sweep), "--out", p(&out), "--workers", "2"]).output().unwrap();
    assert_eq!(refused.status.code(), Some(2), "{}", String::from_utf8_lossy(&refused.stderr));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--resume"));
    assert_eq!(fs::read(out.join("runs.csv")).unwrap(), before);

    let err = wait_ok(spawn_run(&sweep, &out, &["--resume"], 0));
    assert!(summary_count(&err, "resumed") >= 3, "resume ran everything again:\n{err}");
    assert_same_as_reference(&out, "run, kill -9, run --resume");
    assert_trees_only_where_drawn(&out, "run, kill -9, run --resume");
    let stale = files_with_prefix(&prefix);
    assert!(stale.is_empty(), "the crashed sweep's iceoryx2 files were not cleaned up: {stale:?}");
    let _ = fs::remove_dir_all(&dir);
}

/// iceoryx2 files of a sweep (and the folders holding them in the IPC
/// folder) that someone other than their owner may read or write.
fn shared_with_others(prefix: &str) -> Vec<(PathBuf, u32)> {
    use std::os::unix::fs::PermissionsExt;
    let root = hapf_ipc::transport::ipc_dir();
    let mut paths = std::collections::BTreeSet::new();
    for f in files_with_prefix(prefix) {
        // The file, and under the IPC folder every folder up to it (itself included).
        let depth = f.strip_prefix(&root).map_or(0, |rel| rel.components().count());
        paths.extend(f.ancestors().take(depth + 1).map(Path::to_path_buf));
    }
    let mode = |p: &Path| fs::metadata(p).map_or(0, |m| m.permissions().mode() & 0o777);
    paths.into_iter().map(|p| (p.clone(), mode(&p))).filter(|(_, m)| m & 0o077 != 0).collect()
}

#[test]
fn every_iceoryx2_file_of_a_sweep_is_private_to_its_user() {
    let (dir, sweep) = fixture("private", "");
    let out = dir.join("run");
    let child = spawn_run(&sweep, &out, &[], 200);
    let coord = child.id();
    wait_for(|| !worker_children(coord).is_empty() && journalled(&out) >= STARTS, "a worker and a journalled job");
    let prefix = worker_arg(worker_children(coord)[0], "--prefix");
    let files = files_with_prefix(&prefix);
    assert!(files.iter().any(|f| f.to_string_lossy().ends_with("global_mgmt")), "the global management segment is among {files:?}");
    let shared = shared_with_others(&prefix);
    assert!(shared.is_empty(), "group or world may use (path, mode): {shared:?}");
    wait_ok(child);
    assert!(files_with_prefix(&prefix).is_empty(), "the sweep's files are removed at its end");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn two_concurrent_sweeps_do_not_interfere() {
    let (dir, sweep) = fixture("concurrent", "");
    let (a, b) = (dir.join("a"), dir.join("b"));
    let ca = spawn_run(&sweep, &a, &[], 60);
    let cb = spawn_run(&sweep, &b, &[], 60);
    wait_ok(ca);
    wait_ok(cb);
    assert_same_as_reference(&a, "concurrent sweep a");
    assert_same_as_reference(&b, "concurrent sweep b");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn two_shards_merged_equal_the_unsharded_run() {
    let (dir, sweep) = fixture("shards", "");
    let (s0, s1, merged) = (dir.join("s0"), dir.join("s1"), dir.join("merged"));
    run_ok(&mut coordinator(&["run", p(&sweep), "--out", p(&s0), "--workers", "2", "--shard", "0/2"]));
    run_ok(&mut coordinator(&["run", p(&sweep), "--out", p(&s1), "--workers", "2", "--shard", "1/2"]));
    let (n0, n1) = (journalled(&s0), journalled(&s1));
    assert!(n0 > 0 && n1 > 0 && n0 + n1 == JOBS * STARTS, "shards split {n0} + {n1}");

    // Incomplete and overlapping sets are refused, with nothing written.
    for bad in [vec![p(&s0)], vec![p(&s0), p(&s0)]] {
        let mut args = vec!["merge"];
        args.extend(bad.iter().copied());
        let bad_out = dir.join("bad");
        args.extend(["--out", p(&bad_out)]);
        let r = coordinator(&args).output().unwrap();
        assert_eq!(r.status.code(), Some(2), "{:?}: {}", bad, String::from_utf8_lossy(&r.stderr));
        assert!(!bad_out.join("runs.csv").exists());
    }
    run_ok(&mut coordinator(&["merge", p(&s0), p(&s1), "--out", p(&merged)]));
    assert_same_as_reference(&merged, "merge of 0/2 and 1/2");
    // The shards keep their parts of the trees the merged report draws, and no other.
    assert_trees_only_where_drawn(&merged, "merge of 0/2 and 1/2");
    // The merged report's statistics are those of the unsharded run.
    let whole = dir.join("whole");
    run_ok(&mut coordinator(&["run", p(&sweep), "--out", p(&whole), "--workers", "2"]));
    assert_eq!(summary_without_timing(&merged), summary_without_timing(&whole), "summary.csv of the merge");
    let plots = |d: &Path| {
        let mut v: Vec<_> = fs::read_dir(d.join("plots")).unwrap().map(|e| e.unwrap().file_name()).collect();
        v.sort();
        v
    };
    assert_eq!(plots(&merged), plots(&whole), "the same plots");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn bad_shard_specs_are_input_errors() {
    let (dir, sweep) = fixture("bad-shard", "");
    for spec in ["3/2", "0/0", "x"] {
        let out = dir.join(format!("o{}", spec.replace('/', "_")));
        let r = coordinator(&["run", p(&sweep), "--out", p(&out), "--shard", spec]).output().unwrap();
        assert_eq!(r.status.code(), Some(2), "--shard {spec}: {}", String::from_utf8_lossy(&r.stderr));
        assert!(!out.join("runs.csv").exists());
    }
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn garbage_on_the_service_does_not_crash_the_coordinator() {
    let (dir, sweep) = fixture("garbage", "");
    let out = dir.join("run");
    let child = spawn_run(&sweep, &out, &[], 150);
    let coord = child.id();
    wait_for(|| !worker_children(coord).is_empty(), "a worker");
    let w = worker_children(coord)[0];
    let arg = |flag: &str| worker_arg(w, flag);
    let sent = 60;
    let g = Command::new(WORKER)
        .args(["--prefix", &arg("--prefix"), "--service", &arg("--service"), "--worker-id", "999999", "--garbage", &sent.to_string()])
        .output()
        .unwrap();
    assert!(g.status.success(), "garbage sender: {}", String::from_utf8_lossy(&g.stderr));
    let answered: usize = String::from_utf8_lossy(&g.stdout).trim().parse().unwrap();
    assert!(answered > 0, "the coordinator answered none of the garbage");
    let err = wait_ok(child);
    assert!(summary_count(&err, "bad messages") >= answered as u64, "bad messages not counted:\n{err}");
    assert_same_as_reference(&out, "run under garbage");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn a_job_past_its_time_limit_becomes_timeout_rows() {
    // One seed: 2 harmonic + 2 rrt_star jobs.
    let (dir, sweep) = fixture_with("timeout", "[0]", "[service]\njob_timeout_s = 0.3\nretries = 1\n");
    let out = dir.join("run");
    let err = wait_ok(spawn_run(&sweep, &out, &[], 5000));
    let rows = rows_without_timing(&out);
    assert_eq!(rows.len() - 1, 4 * STARTS);
    assert!(column(&rows, "status").iter().all(|s| s == "timeout"), "{:?}", column(&rows, "status"));
    assert!(column(&rows, "reason").iter().all(|r| r.contains("0.3 s") && r.contains("2 attempts")));
    assert_eq!(summary_count(&err, "retries"), 4, "one retry per job:\n{err}");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn a_job_that_crashes_its_worker_every_time_becomes_failed_rows() {
    let (dir, sweep) = fixture("crash-loop", "[service]\nretries = 2\n");
    let out = dir.join("run");
    let victim = column(reference(), "job")[0].clone();
    let mut c = coordinator(&["run", p(&sweep), "--out", p(&out), "--workers", "2"]);
    c.env("HAPF_TEST_CRASH_JOB", &victim);
    let err = String::from_utf8_lossy(&run_ok(&mut c).stderr).to_string();
    let rows = rows_without_timing(&out);
    let (jobs, status, reason) = (column(&rows, "job"), column(&rows, "status"), column(&rows, "reason"));
    let want = column(reference(), "status");
    for k in 0..jobs.len() {
        if jobs[k] == victim {
            assert_eq!(status[k], "failed");
            assert!(reason[k].contains("worker died") && reason[k].contains("3 attempts"), "{}", reason[k]);
        } else {
            assert_eq!(status[k], want[k], "the rest of the sweep is unaffected");
        }
    }
    assert_eq!(summary_count(&err, "worker deaths"), 3, "{err}");
    let _ = fs::remove_dir_all(&dir);
}


fn signal(pid: u32, sig: &str) {
    let _ = Command::new("kill").args([sig, &pid.to_string()]).status();
}

/// A busy worker keeps sending heartbeats, so a job longer than
/// `heartbeat_timeout_s` is not mistaken for a hung one; a worker stopped
/// with SIGSTOP sends none, and is killed and replaced within about that
/// time (far below the job time limit), its job run again, nothing lost.
#[test]
fn a_stopped_worker_is_found_by_its_missing_heartbeats_and_replaced() {
    // One seed: 2 harmonic + 2 rrt_star jobs, each held 3 s by the delay
    // hook, three times the 1 s heartbeat timeout.
    let (dir, sweep) = fixture_with("heartbeat", "[0]", "[service]\nheartbeat_timeout_s = 1.0\njob_timeout_s = 600\nretries = 5\n");
    let out = dir.join("run");
    let child = spawn_run(&sweep, &out, &[], 3000);
    let coord = child.id();
    wait_for(|| worker_children(coord).len() == 2, "two workers");
    std::thread::sleep(Duration::from_millis(300));
    let victim = worker_children(coord)[0];
    signal(victim, "-STOP");
    let stopped = Instant::now();
    wait_for(|| !running(victim) || !worker_children(coord).contains(&victim), "the stopped worker to be killed");
    let noticed = stopped.elapsed();
    let err = wait_ok(child);
    assert!(noticed < Duration::from_secs(30), "took {noticed:?}: the job time limit, not the heartbeat, ended it");
    assert!(err.contains("without a heartbeat"), "no note of the silent worker:\n{err}");
    assert_eq!(summary_count(&err, "worker deaths"), 1, "only the stopped worker counts, busy ones kept beating:\n{err}");
    let rows = rows_without_timing(&out);
    assert_eq!(rows.len() - 1, 4 * STARTS);
    assert!(column(&rows, "status").iter().all(|s| s == "ok"), "{:?}", column(&rows, "reason"));
    let _ = fs::remove_dir_all(&dir);
}
