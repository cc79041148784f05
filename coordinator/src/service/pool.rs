//! The worker processes: where the executable is, how one is started, and
//! how its end is observed (exit status, or a kill by the coordinator).
//!
//! Each worker is started with its address-space cap in
//! $HAPF_WORKER_ADDRESS_SPACE (`worker/main.rs` sets RLIMIT_AS from it). A
//! worker whose allocation fails exits with status
//! [`OUT_OF_MEMORY_EXIT`] (its allocator does that instead of Rust's
//! abort, because a SIGABRT could be anything), which is reported as
//! [`Failure::OutOfMemory`]: the scheduler turns it into an "out of memory"
//! row with the job's estimate and the limit.

use super::scheduler::Failure;
use hapf_ipc::args::WorkerArgs;
use hapf_proto::resources::{OUT_OF_MEMORY_EXIT, WORKER_ADDRESS_SPACE_ENV};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::Instant;

/// Environment variable that overrides the worker executable.
pub const WORKER_ENV: &str = "HAPF_WORKER";

/// The worker executable: $HAPF_WORKER, else `worker` next to this executable.
pub fn worker_exe() -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os(WORKER_ENV) {
        let p = PathBuf::from(p);
        return if p.is_file() { Ok(p) } else { Err(format!("{WORKER_ENV}={} is not a file", p.display())) };
    }
    let me = std::env::current_exe().map_err(|e| format!("cannot find the coordinator executable: {e}"))?;
    let p = me.with_file_name(format!("worker{}", std::env::consts::EXE_SUFFIX));
    if p.is_file() {
        Ok(p)
    } else {
        Err(format!("the worker executable {} does not exist (build it, or set {WORKER_ENV})", p.display()))
    }
}

/// One worker process and what the coordinator knows about it.
pub struct Slot {
    pub id: u32,
    pub child: Child,
    pub pid: u32,
    /// Its iceoryx2 node id, from its hello.
    pub node_id: Option<String>,
    /// The job index it works on, and since when.
    pub job: Option<(usize, Instant)>,
    /// Its last message (a heartbeat while busy, or any request).
    pub last_seen: Instant,
    pub started: Instant,
    /// It was answered `Shutdown`, so its exit is expected.
    pub told_to_stop: bool,
    /// Its exit (or kill) has been observed and handled.
    pub gone: bool,
}

impl Slot {
    /// Kills the process (SIGKILL) and reaps it.
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// Whether the process has ended; reaps it and says how it ended.
    pub fn exited(&mut self) -> Option<Failure> {
        match self.child.try_wait() {
            Ok(Some(status)) => Some(ending(status)),
            Ok(None) => None,
            Err(e) => Some(Failure::Died(format!("cannot be waited for: {e}"))),
        }
    }
}

/// How a worker ended, as a failure of its job (if it had one).
fn ending(status: std::process::ExitStatus) -> Failure {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(OUT_OF_MEMORY_EXIT), _) => Failure::OutOfMemory,
        (Some(c), _) => Failure::Died(format!("exit status {c}")),
        (None, Some(s)) => Failure::Died(format!("killed by signal {s}")),
        _ => Failure::Died("ended".into()),
    }
}

/// How to start workers of one sweep.
pub struct Launcher {
    pub exe: PathBuf,
    pub prefix: String,
    pub service: String,
    pub threads: usize,
    /// How often a busy worker sends a heartbeat.
    pub heartbeat: std::time::Duration,
    /// RLIMIT_AS of each worker [bytes] ([`hapf_proto::resources::worker_address_space`]).
    pub address_space: u64,
}

impl Launcher {
    /// Starts worker `id`; its stderr is the coordinator's.
    pub fn spawn(&self, id: u32) -> Result<Slot, String> {
        let args = WorkerArgs {
            prefix: self.prefix.clone(),
            service: self.service.clone(),
            worker_id: id,
            threads: self.threads,
            coordinator_pid: Some(std::process::id()),
            garbage: 0,
            ping: 0,
            heartbeat: self.heartbeat,
        };
        let child = Command::new(&self.exe)
            .args(args.to_args())
            .env(WORKER_ADDRESS_SPACE_ENV, self.address_space.to_string())
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| format!("cannot start worker {}: {e}", self.exe.display()))?;
        let pid = child.id();
        let now = Instant::now();
        Ok(Slot { id, child, pid, node_id: None, job: None, last_seen: now, started: now, told_to_stop: false, gone: false })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::process::ExitStatusExt;

    #[test]
    fn an_allocation_failure_is_told_apart_from_other_endings() {
        // Raw wait statuses: a signal number alone, or an exit code << 8.
        assert_eq!(ending(std::process::ExitStatus::from_raw(OUT_OF_MEMORY_EXIT << 8)), Failure::OutOfMemory);
        assert_eq!(ending(std::process::ExitStatus::from_raw(6)), Failure::Died("killed by signal 6".into()));
        assert_eq!(ending(std::process::ExitStatus::from_raw(9)), Failure::Died("killed by signal 9".into()));
        assert_eq!(ending(std::process::ExitStatus::from_raw(101 << 8)), Failure::Died("exit status 101".into()));
    }
}
