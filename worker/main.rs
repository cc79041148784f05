//! The `worker` binary: started by `coordinator run`, one per worker slot.
//! See `hapf_worker::service::job_loop` (and `worker --help`).
//!
//! Resource limits (issue 14):
//! - before anything else it caps its own address space (RLIMIT_AS) at
//!   $HAPF_WORKER_ADDRESS_SPACE bytes when the coordinator sets it
//!   ([`hapf_proto::resources::worker_address_space`]: the sweep's
//!   `[service].max_job_memory` plus what an idle worker reserves), so a
//!   job whose memory estimate was wrong fails its own allocation instead
//!   of pushing the host into swap or the OOM killer;
//! - its global allocator is the system one, except that an allocation
//!   that fails ends the process with exit status
//!   [`OUT_OF_MEMORY_EXIT`] and a one-line message, instead of Rust's
//!   SIGABRT: the coordinator then reports "out of memory: job estimate X,
//!   limit Y" rather than a death by a signal that any abort could send.
//!   (Nothing in the worker allocates fallibly, with `try_reserve`, so no
//!   recoverable failure is turned into an exit.)

use hapf_proto::resources::{OUT_OF_MEMORY_EXIT, WORKER_ADDRESS_SPACE_ENV};
use std::alloc::{GlobalAlloc, Layout, System};

/// The system allocator, exiting with [`OUT_OF_MEMORY_EXIT`] when it fails.
struct ExitOnOom;

/// Writes the message and exits, without allocating (the heap is full).
fn out_of_memory(size: usize) -> ! {
    let mut buf = [0u8; 160];
    let head = b"worker: out of memory: an allocation of ";
    let tail = b" bytes failed under the address-space cap\n";
    let mut n = 0;
    for &b in head {
        buf[n] = b;
        n += 1;
    }
    let mut digits = [0u8; 20];
    let (mut k, mut v) = (0, size);
    loop {
        digits[k] = b'0' + (v % 10) as u8;
        k += 1;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    for i in (0..k).rev() {
        buf[n] = digits[i];
        n += 1;
    }
    for &b in tail {
        buf[n] = b;
        n += 1;
    }
    // SAFETY: write(2) and _exit(2) on a stack buffer; both async-signal-safe.
    unsafe {
        libc::write(2, buf.as_ptr().cast(), n);
        libc::_exit(OUT_OF_MEMORY_EXIT)
    }
}

// SAFETY: every method forwards to `System` with the same arguments; a null
// result (failure) never returns.
unsafe impl GlobalAlloc for ExitOnOom {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if p.is_null() {
            out_of_memory(layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        if p.is_null() {
            out_of_memory(layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if p.is_null() {
            out_of_memory(new_size);
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: ExitOnOom = ExitOnOom;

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
