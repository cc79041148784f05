//! experiments/slurm/sweep.sbatch without a Slurm (issue 13): its
//! directives, and the script itself run by bash with the environment that
//! Slurm would give it. experiments/slurm/selftest.sh checks the same
//! template on a real single-node Slurm; these tests need none.
//!
//! Also the thread count of a task: workers and threads come from the
//! task's allocation ($SLURM_CPUS_PER_TASK, the CPU affinity), not from
//! the node's cores.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;

const COORDINATOR: &str = env!("CARGO_BIN_EXE_coordinator");

fn template() -> PathBuf {
    common::experiments("slurm/sweep.sbatch")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hapf-slurm-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    d
}

/// The folder of the binaries under test.
fn bin_dir() -> PathBuf {
    Path::new(COORDINATOR).parent().unwrap().to_path_buf()
}

/// bash running the template as array task `task` (or the merge, for None),
/// from `cwd`, as Slurm would: no Slurm job id, so no `scontrol` look-up.
fn task(cwd: &Path, sweep: &Path, out: &Path, task: Option<u32>, bin: Option<&Path>) -> Output {
    let mut c = Command::new("bash");
    c.arg(template()).current_dir(cwd).env("SWEEP", sweep).env("OUT", out).env("SHARDS", "2");
    c.env("SLURM_SUBMIT_DIR", cwd).env("SLURM_CPUS_PER_TASK", "1").env_remove("SLURM_JOB_ID").env_remove("HAPF_BIN");
    c.env_remove("HAPF_TEST_JOB_DELAY_MS").env_remove("HAPF_WORKER_THREADS");
    match task {
        Some(i) => c.env("SLURM_ARRAY_TASK_ID", i.to_string()).env_remove("MERGE"),
        None => c.env("MERGE", "1").env_remove("SLURM_ARRAY_TASK_ID"),
    };
    if let Some(b) = bin {
        c.env("HAPF_BIN", b);
    }
    c.output().unwrap()
}

fn assert_ok(out: &Output, what: &str) {
    assert!(out.status.success(), "{what} failed ({:?}):\n{}", out.status, String::from_utf8_lossy(&out.stderr));
}

#[test]
fn the_template_fixes_no_cpu_count_appends_its_logs_and_names_the_merge_log() {
    let text = fs::read_to_string(template()).unwrap();
    let directives: Vec<&str> = text.lines().filter(|l| l.starts_with("#SBATCH")).collect();
    assert!(!directives.iter().any(|l| l.contains("--cpus-per-task")), "a fixed CPU count pends forever on smaller nodes");
    assert!(directives.contains(&"#SBATCH --open-mode=append"), "a requeued task must not truncate its log");
    assert!(directives.contains(&"#SBATCH --requeue"));
    // The header's commands: the array asks for $CPUS, the merge names its own log.
    let header: String = text.lines().take_while(|l| !l.starts_with("#SBATCH")).collect::<Vec<_>>().join("\n");
    assert!(header.contains("--array=0-$((SHARDS-1)) --cpus-per-task=$CPUS"), "the array command sets the CPUs");
    let merge = &header[header.find("MERGE=1").expect("a merge command")..];
    let output = merge.split_whitespace().find(|w| w.starts_with("--output=")).expect("the merge names its log");
    assert!(!output.contains("%a"), "%a of a job that is not an array is 4294967294: {output}");
    assert!(header.contains("HAPF_BIN"), "HAPF_BIN is documented");
}

#[test]
fn the_template_runs_from_any_folder_resumes_any_shard_folder_and_merges_twice() {
    let dir = scratch("template");
    let sweep = common::write_small_sweep(&dir.join("in"));
    let elsewhere = dir.join("elsewhere");
    fs::create_dir_all(&elsewhere).unwrap();
    let out = dir.join("results").join("small");

    // No binaries where it looks: a clear error naming HAPF_BIN, not exit 127.
    let lost = task(&elsewhere, &sweep, &out, Some(0), None);
    assert_eq!(lost.status.code(), Some(2), "{}", String::from_utf8_lossy(&lost.stderr));
    assert!(String::from_utf8_lossy(&lost.stderr).contains("HAPF_BIN"));

    // Task 0 was killed while it started its folder: shard.txt and
    // workspace.toml exist, sweep.toml does not. The script resumes it.
    let shard0 = PathBuf::from(format!("{}.shards/0", out.display()));
    fs::create_dir_all(&shard0).unwrap();
    fs::write(shard0.join("shard.txt"), "0/2\n").unwrap();
    fs::copy(dir.join("in/ws.toml"), shard0.join("workspace.toml")).unwrap();
    let bin = bin_dir();
    assert_ok(&task(&elsewhere, &sweep, &out, Some(0), Some(&bin)), "task 0 after a kill at its start");
    // Task 1 was killed after mkdir, before any file.
    fs::create_dir_all(format!("{}.shards/1", out.display())).unwrap();
    assert_ok(&task(&elsewhere, &sweep, &out, Some(1), Some(&bin)), "task 1 after a kill at mkdir");

    let plan = dir.join("plan");
    assert_ok(&Command::new(COORDINATOR).args(["plan", sweep.to_str().unwrap(), "--out", plan.to_str().unwrap()]).output().unwrap(), "plan");
    let want = common::rows_without_timing(&plan.join("runs.csv"));
    assert_ok(&task(&elsewhere, &sweep, &out, None, Some(&bin)), "merge");
    assert_eq!(common::rows_without_timing(&out.join("runs.csv")), want, "merge against plan");
    // A merge killed partway leaves its staging folder; the next merge (a
    // requeue, or the same job run again into the finished folder) succeeds.
    let staging = dir.join("results").join(".small.merging");
    fs::create_dir_all(staging.join("plots")).unwrap();
    fs::write(staging.join("runs.csv"), "torn").unwrap();
    assert_ok(&task(&elsewhere, &sweep, &out, None, Some(&bin)), "merge run again");
    assert_eq!(common::rows_without_timing(&out.join("runs.csv")), want, "the second merge");
    assert!(!staging.exists(), "the staging folder is gone");
    // A folder that is not an earlier merge of this sweep is refused, untouched, without a word of --resume.
    let foreign = dir.join("foreign");
    fs::create_dir_all(&foreign).unwrap();
    fs::write(foreign.join("notes.txt"), "mine").unwrap();
    let shards: Vec<String> = (0..2).map(|i| format!("{}.shards/{i}", out.display())).collect();
    let r = Command::new(COORDINATOR).args(["merge", &shards[0], &shards[1], "--out", foreign.to_str().unwrap()]).output().unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(err.contains("not an earlier merge") && !err.contains("--resume"), "{err}");
    assert_eq!(fs::read_dir(&foreign).unwrap().count(), 1, "the foreign folder was changed");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn merge_says_that_a_missing_shard_folder_does_not_exist() {
    let dir = scratch("merge-errors");
    let missing = dir.join("nowhere");
    let r = Command::new(COORDINATOR).args(["merge", missing.to_str().unwrap(), "--out", dir.join("m").to_str().unwrap()]).output().unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(err.contains("does not exist") && !err.contains("shard.txt"), "{err}");
    assert!(!dir.join("m").exists());
    let _ = fs::remove_dir_all(&dir);
}

/// The "N workers x T threads" of a run's first line.
fn workers_and_threads(c: &mut Command) -> String {
    let out = c.output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "{err}");
    let line = err.lines().find(|l| l.contains(" threads -> ")).unwrap_or_else(|| panic!("no start line in:\n{err}"));
    let at = line.find(" workers x ").unwrap();
    let n = line[..at].rsplit(' ').next().unwrap();
    let t = line[at + " workers x ".len()..].split(' ').next().unwrap();
    format!("{n} workers x {t} threads")
}

#[test]
fn a_task_of_one_cpu_gets_one_worker_of_one_thread() {
    let dir = scratch("threads");
    let sweep = common::write_small_sweep(&dir.join("in"));
    let run = |name: &str, extra: &[&str]| {
        let mut c = Command::new(COORDINATOR);
        c.args(["run", sweep.to_str().unwrap(), "--out", dir.join(name).to_str().unwrap()]).args(extra);
        c.env_remove("HAPF_WORKER_THREADS").env_remove("SLURM_CPUS_PER_TASK").env_remove("HAPF_TEST_JOB_DELAY_MS");
        c
    };
    // --cpus-per-task=1 and --workers 1 on a node of several cores (issue: `1 workers x 2 threads`).
    assert_eq!(workers_and_threads(run("one", &["--workers", "1"]).env("SLURM_CPUS_PER_TASK", "1")), "1 workers x 1 threads");
    // The default worker count is the allocation too.
    assert_eq!(workers_and_threads(run("default", &[]).env("SLURM_CPUS_PER_TASK", "1")), "1 workers x 1 threads");
    // An affinity mask of one CPU, without Slurm.
    if Command::new("taskset").arg("--version").output().is_ok_and(|o| o.status.success()) {
        let mut c = Command::new("taskset");
        c.args(["-c", "0", COORDINATOR, "run", sweep.to_str().unwrap(), "--out", dir.join("affinity").to_str().unwrap()]);
        c.env_remove("HAPF_WORKER_THREADS").env_remove("SLURM_CPUS_PER_TASK").env_remove("HAPF_TEST_JOB_DELAY_MS");
        assert_eq!(workers_and_threads(&mut c), "1 workers x 1 threads");
    } else {
        eprintln!("taskset is not installed: the affinity case is skipped");
    }
    let _ = fs::remove_dir_all(&dir);
}
