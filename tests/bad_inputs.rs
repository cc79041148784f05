//! The bad-input corpus: every case under tests/bad_inputs/ runs through the
//! real `coordinator` binary and must exit with its expected status (2),
//! print a message containing its expected fragment (which names the file
//! or field and the problem), never panic, and leave its folder exactly as
//! it was: nothing written, nothing overwritten.
//!
//! Each case runs under a capped address space ([`ADDRESS_SPACE`], the
//! 8 GB of issue 14) and CPU time ([`CPU_SECONDS`]), so that a case whose
//! refusal regresses (a job too large for the host, an RRT* run without a
//! reachable end) fails here instead of stalling or swapping the machine.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::os::unix::process::CommandExt;
use std::process::Command;

mod common;

/// RLIMIT_AS of every case [bytes].
const ADDRESS_SPACE: u64 = 8_000_000_000;
/// RLIMIT_CPU of every case [s]: far above any refusal (which takes milliseconds).
const CPU_SECONDS: u64 = 60;

/// Caps the address space and the CPU time of the command's process (and
/// of the workers it starts, which inherit the limits).
fn capped(cmd: &mut Command) -> &mut Command {
    let set = |resource, value: u64| {
        let lim = libc::rlimit { rlim_cur: value as libc::rlim_t, rlim_max: value as libc::rlim_t };
        // SAFETY: setrlimit only reads the struct passed.
        if unsafe { libc::setrlimit(resource, &lim) } == 0 { Ok(()) } else { Err(std::io::Error::last_os_error()) }
    };
    // SAFETY: the closure runs in the child between fork and exec and only
    // calls setrlimit, which is async-signal-safe.
    unsafe {
        cmd.pre_exec(move || {
            set(libc::RLIMIT_AS, ADDRESS_SPACE)?;
            set(libc::RLIMIT_CPU, CPU_SECONDS)
        })
    }
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    args: Vec<String>,
    status: i32,
    message: String,
    #[serde(default)]
    preserve: Vec<String>,
}

/// Every file and folder under `dir`, with file contents.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Option<Vec<u8>>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(dir).unwrap().to_path_buf();
            if p.is_dir() {
                out.insert(rel, None);
                stack.push(p);
            } else {
                out.insert(rel, Some(fs::read(&p).unwrap()));
            }
        }
    }
    out
}

#[test]
fn every_bad_input_exits_2_with_a_clear_message_and_writes_nothing() {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_inputs");
    let mut names: Vec<_> = fs::read_dir(&corpus).unwrap().map(|e| e.unwrap().path()).filter(|p| p.is_dir()).collect();
    names.sort();
    assert!(names.len() >= 30, "the corpus should hold at least 30 cases, has {}", names.len());
    let tmp = std::env::temp_dir().join(format!("hapf-bad-inputs-{}", std::process::id()));
    let mut failures = Vec::new();
    for case_dir in &names {
        let name = case_dir.file_name().unwrap().to_string_lossy().to_string();
        let case: Case = toml::from_str(&fs::read_to_string(case_dir.join("case.toml")).unwrap())
            .unwrap_or_else(|e| panic!("{name}/case.toml: {e}"));
        let work = tmp.join(&name);
        common::copy_dir(case_dir, &work, &["case.toml"]);
        let before = snapshot(&work);
        let out = capped(&mut Command::new(env!("CARGO_BIN_EXE_coordinator")))
            .args(&case.args)
            .current_dir(&work)
            .env("RUST_BACKTRACE", "1")
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        let status = out.status.code().unwrap_or(-1);
        let mut problems = Vec::new();
        if status != case.status {
            problems.push(format!("exit status {status}, expected {}", case.status));
        }
        if !stderr.contains(&case.message) {
            problems.push(format!("message lacks `{}`", case.message));
        }
        if stderr.contains("panicked") || stderr.contains("stack backtrace") {
            problems.push("panicked".into());
        }
        if snapshot(&work) != before {
            problems.push("the folder changed: something was written or overwritten".into());
        }
        for p in &case.preserve {
            if !work.join(p).exists() {
                problems.push(format!("{p} is gone"));
            }
        }
        if !problems.is_empty() {
            failures.push(format!("{name}: {}\n  stderr: {}", problems.join("; "), stderr.trim()));
        }
    }
    let _ = fs::remove_dir_all(&tmp);
    assert!(failures.is_empty(), "{} of {} cases failed:\n{}", failures.len(), names.len(), failures.join("\n"));
}
