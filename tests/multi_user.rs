//! hapf for more than one user on a host (issue 13, item 2): a second,
//! unprivileged user runs a sweep after root has run one, and while root
//! runs another. Before each user had an iceoryx2 root of their own
//! (`hapf_ipc::transport`), root's run left `/tmp/iceoryx2`
//! as `drwxr-x--- root` and every other user's run failed with
//! `iceoryx2 node: InternalError`.
//!
//! Needs root, to create the user `hapf-test` (a system user without a
//! home) if it does not exist and to start processes as it; skips with a
//! message otherwise.

use std::fs;
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

mod common;

const USER: &str = "hapf-test";

fn id_of(flag: &str) -> Option<u32> {
    let out = Command::new("id").args([flag, USER]).output().ok()?;
    String::from_utf8_lossy(&out.stdout).trim().parse().ok().filter(|_| out.status.success())
}

/// The uid and gid of the test user, created when missing.
fn test_user() -> Option<(u32, u32)> {
    if id_of("-u").is_none() {
        let made = Command::new("useradd").args(["--system", "--no-create-home", "--shell", "/usr/sbin/nologin", USER]).status();
        if !made.is_ok_and(|s| s.success()) {
            return None;
        }
    }
    Some((id_of("-u")?, id_of("-g")?))
}

/// A coordinator from `bin`, as `as_user` when given, with the default iceoryx2 folder.
fn coordinator(bin: &Path, args: &[&str], as_user: Option<(u32, u32)>, delay_ms: u64) -> Command {
    let mut c = Command::new(bin.join("coordinator"));
    c.args(args)
        .env("HAPF_WORKER", bin.join("worker"))
        .env("HAPF_TEST_JOB_DELAY_MS", delay_ms.to_string())
        .env_remove("HAPF_IPC_DIR")
        .env_remove("HAPF_TEST_CRASH_JOB")
        .current_dir(bin)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    if let Some((uid, gid)) = as_user {
        c.uid(uid).gid(gid);
    }
    c
}

fn assert_ok(out: Output, who: &str) {
    assert!(out.status.success(), "{who}'s run failed ({:?}):\n{}", out.status, String::from_utf8_lossy(&out.stderr));
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

#[test]
fn a_second_user_runs_sweeps_after_and_beside_root() {
    if hapf_ipc::transport::my_uid() != 0 {
        eprintln!("skipped: only root can create a second user and run as it");
        return;
    }
    let Some(user) = test_user() else {
        eprintln!("skipped: could not create the user {USER} (useradd)");
        return;
    };
    // Everything the user needs, readable by the user: binaries, sweep, workspace.
    let dir = std::env::temp_dir().join(format!("hapf-multi-user-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    let bin = dir.join("bin");
    fs::create_dir_all(&bin).unwrap();
    for exe in [env!("CARGO_BIN_EXE_coordinator"), env!("CARGO_BIN_EXE_worker")] {
        let exe = PathBuf::from(exe);
        fs::copy(&exe, bin.join(exe.file_name().unwrap())).unwrap();
    }
    let sweep = common::write_small_sweep(&dir.join("in"));
    let user_out = dir.join("user");
    fs::create_dir_all(&user_out).unwrap();
    std::os::unix::fs::chown(&user_out, Some(user.0), Some(user.1)).unwrap();
    for d in [&dir, &bin, &dir.join("in"), &user_out] {
        fs::set_permissions(d, fs::Permissions::from_mode(0o755)).unwrap();
    }

    // Root first, to the end: this is what left /tmp/iceoryx2 root's own.
    let root_run = dir.join("root");
    assert_ok(coordinator(&bin, &["run", p(&sweep), "--out", p(&root_run), "--workers", "2"], None, 0).output().unwrap(), "root");
    let want = common::rows_without_timing(&root_run.join("runs.csv"));

    // Then the user, while root runs a second sweep (slowed so that they overlap).
    let root_again = dir.join("root-again");
    let beside = coordinator(&bin, &["run", p(&sweep), "--out", p(&root_again), "--workers", "2"], None, 150).spawn().unwrap();
    let theirs = user_out.join("run");
    assert_ok(coordinator(&bin, &["run", p(&sweep), "--out", p(&theirs), "--workers", "2"], Some(user), 0).output().unwrap(), USER);
    assert_ok(beside.wait_with_output().unwrap(), "root (second sweep)");

    assert_eq!(common::rows_without_timing(&theirs.join("runs.csv")), want, "the user's rows are root's");
    assert_eq!(common::rows_without_timing(&root_again.join("runs.csv")), want, "root's second sweep");
    assert_eq!(fs::metadata(theirs.join("runs.csv")).unwrap().uid(), user.0, "the user's files are the user's");
    let ipc = hapf_ipc::transport::default_ipc_dir(user.0);
    let meta = fs::symlink_metadata(&ipc).unwrap();
    assert!(meta.is_dir() && meta.uid() == user.0 && meta.mode() & 0o777 == 0o700, "{} is not the user's private folder", ipc.display());
    let _ = fs::remove_dir_all(&dir);
}
