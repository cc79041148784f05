//! The `worker` binary: started by `coordinator run`, one per worker slot.
//! See `hapf_worker::service::job_loop` (and `worker --help`).
//!
//! Before anything else it caps its own address space (RLIMIT_AS) at
//! $HAPF_WORKER_ADDRESS_SPACE bytes when the coordinator sets it
//! ([`hapf_proto::resources::worker_address_space`]: the sweep's
//! `[service].max_job_memory` plus what an idle worker reserves), so a job
//! whose memory estimate was wrong fails its own allocation (the worker
//! aborts with SIGABRT, which the coordinator reports as "out of memory")
//! instead of pushing the host into swap or the OOM killer.

use hapf_proto::resources::WORKER_ADDRESS_SPACE_ENV;

/// Lowers the soft RLIMIT_AS to `bytes` (never above the hard limit).
fn cap_address_space(bytes: u64) -> Result<(), String> {
    let mut lim = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
    // SAFETY: getrlimit/setrlimit only read and write the struct passed.
    if unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut lim) } != 0 {
        return Err(format!("getrlimit: {}", std::io::Error::last_os_error()));
    }
    lim.rlim_cur = (bytes as libc::rlim_t).min(lim.rlim_max);
    if unsafe { libc::setrlimit(libc::RLIMIT_AS, &lim) } != 0 {
        return Err(format!("setrlimit: {}", std::io::Error::last_os_error()));
    }
    Ok(())
}

fn main() {
    if let Ok(v) = std::env::var(WORKER_ADDRESS_SPACE_ENV) {
        match v.parse::<u64>() {
            Ok(bytes) => {
                if let Err(e) = cap_address_space(bytes) {
                    eprintln!("worker: cannot cap the address space at {bytes} bytes ({e}); running without the cap");
                }
            }
            Err(_) => eprintln!("worker: {WORKER_ADDRESS_SPACE_ENV}={v} is not a number of bytes; running without the cap"),
        }
    }
    std::process::exit(hapf_worker::service::job_loop::main_with_args(std::env::args().skip(1)));
}
