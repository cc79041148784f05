//! Signals and long calls: how a call into hapf stays interruptible with
//! Ctrl-C without the GIL, and how the sweep service borrows the process's
//! signal handlers without keeping them.
//!
//! Two mechanisms, because the work differs:
//! - [`blocking`]: a computation (a plan, a training, the map at many
//!   points) runs on a thread of its own; the caller waits without the GIL
//!   and calls `PyErr_CheckSignals` every [`POLL`], so Ctrl-C raises
//!   `KeyboardInterrupt` within about 50 ms. The computation cannot be
//!   cancelled from outside (hapf's methods have no cancellation points);
//!   it finishes on its thread and its result is dropped. A panic on that
//!   thread becomes a `RuntimeError`, never a panic across the boundary.
//! - [`with_service_signals`]: the sweep service stops on SIGINT and
//!   SIGTERM through iceoryx2's signal flag (its event loop's `Node::wait`
//!   returns "interrupted", it kills its workers and returns; the journal
//!   keeps every finished job). iceoryx2 installs its catching handler for
//!   twelve signals the first time its flag is read and never removes it,
//!   which in a Python process would swallow Ctrl-C (and Ctrl-Z, SIGPROF)
//!   for good. So around each service run this module saves the process's
//!   handlers, installs [`on_stop`] for SIGINT and SIGTERM (it records the
//!   signal and forwards it to iceoryx2's handler), and restores every
//!   saved handler afterwards; the caller then re-raises what arrived.

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicI32, AtomicUsize, Ordering};
use std::sync::mpsc::{sync_channel, RecvTimeoutError};
use std::sync::{Mutex, OnceLock};
use std::time::Duration;

/// How often a waiting call checks for signals.
pub const POLL: Duration = Duration::from_millis(50);

/// The message of a panic payload.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}

/// Runs `work` on its own thread without the GIL; see the module doc.
pub fn blocking<T, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    T: Send + 'static,
    F: FnOnce() -> T + Send + 'static,
{
    let (tx, rx) = sync_channel(1);
    std::thread::Builder::new()
        .name("hapf-call".into())
        .spawn(move || {
            let r = catch_unwind(AssertUnwindSafe(work)).map_err(|p| panic_message(p.as_ref()));
            let _ = tx.send(r);
        })
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start a thread for the call: {e}")))?;
    let mut rx = rx;
    loop {
        let (got, back) = py.detach(move || (rx.recv_timeout(POLL), rx));
        rx = back;
        match got {
            Ok(Ok(v)) => return Ok(v),
            Ok(Err(m)) => return Err(PyRuntimeError::new_err(format!("hapf panicked (a bug, please report it): {m}"))),
            Err(RecvTimeoutError::Timeout) => py.check_signals()?,
            Err(RecvTimeoutError::Disconnected) => return Err(PyRuntimeError::new_err("the call's thread ended without a result")),
        }
    }
}

/// The signals iceoryx2's `SignalHandler` catches (its non-fatal fetchable
/// ones, iceoryx2-bb-posix 0.10 `signal.rs`): all are saved and restored.
const CAUGHT: [libc::c_int; 12] = [
    libc::SIGCONT,
    libc::SIGABRT,
    libc::SIGINT,
    libc::SIGQUIT,
    libc::SIGTERM,
    libc::SIGTSTP,
    libc::SIGTTIN,
    libc::SIGTTOU,
    libc::SIGUSR1,
    libc::SIGPROF,
    libc::SIGURG,
    libc::SIGVTALRM,
];

/// The signals that stop a service run.
const STOPPING: [libc::c_int; 2] = [libc::SIGINT, libc::SIGTERM];

/// iceoryx2's handler (an `extern "C" fn(c_int)`), once it is installed.
static ICEORYX_HANDLER: AtomicUsize = AtomicUsize::new(0);
/// The stopping signal that arrived during the run, 0 if none.
static STOPPED_BY: AtomicI32 = AtomicI32::new(0);
/// One service run at a time owns the process's handlers.
static OWNER: Mutex<()> = Mutex::new(());

/// Records the signal and hands it to iceoryx2's flag. Async-signal-safe:
/// two atomics and a call of iceoryx2's handler (an atomic store).
extern "C" fn on_stop(sig: libc::c_int) {
    STOPPED_BY.store(sig, Ordering::SeqCst);
    let h = ICEORYX_HANDLER.load(Ordering::SeqCst);
    if h != 0 {
        // SAFETY: h was read from sigaction as iceoryx2's sa_handler, an
        // `extern "C" fn(c_int)` that lives as long as the process.
        let f: extern "C" fn(libc::c_int) = unsafe { std::mem::transmute::<usize, extern "C" fn(libc::c_int)>(h) };
        f(sig);
    }
}

fn current(sig: libc::c_int) -> libc::sigaction {
    // SAFETY: a zeroed sigaction is a valid out-parameter; a null new action only reads.
    unsafe {
        let mut old: libc::sigaction = std::mem::zeroed();
        libc::sigaction(sig, std::ptr::null(), &mut old);
        old
    }
}

fn install(sig: libc::c_int, act: &libc::sigaction) {
    // SAFETY: act is a complete sigaction read from the kernel or built below.
    unsafe {
        libc::sigaction(sig, act, std::ptr::null_mut());
    }
}

/// Runs `f` (the service) with SIGINT and SIGTERM stopping it; returns its
/// result and the stopping signal that arrived, if any. The process's
/// handlers are as before when this returns.
pub fn with_service_signals<T>(f: impl FnOnce() -> T) -> (T, Option<libc::c_int>) {
    let _owner = OWNER.lock().unwrap_or_else(|e| e.into_inner());
    let saved: Vec<(libc::c_int, libc::sigaction)> = CAUGHT.iter().map(|&s| (s, current(s))).collect();
    static INSTALLED: OnceLock<()> = OnceLock::new();
    INSTALLED.get_or_init(|| {
        // The first read of the flag installs iceoryx2's handlers.
        let _ = iceoryx2_bb_posix::signal::SignalHandler::termination_requested();
        ICEORYX_HANDLER.store(current(libc::SIGINT).sa_sigaction, Ordering::SeqCst);
    });
    // Clear a stale flag, then catch only what stops the run.
    let _ = iceoryx2_bb_posix::signal::SignalHandler::last_signal();
    STOPPED_BY.store(0, Ordering::SeqCst);
    for (s, act) in &saved {
        if !STOPPING.contains(s) {
            install(*s, act);
        }
    }
    // SAFETY: zeroed is a valid sigaction; the mask is emptied below.
    let mut act: libc::sigaction = unsafe { std::mem::zeroed() };
    act.sa_sigaction = on_stop as *const () as usize;
    act.sa_flags = libc::SA_RESTART;
    // SAFETY: sigemptyset initialises the mask it is given.
    unsafe { libc::sigemptyset(&mut act.sa_mask) };
    for s in STOPPING {
        install(s, &act);
    }
    let out = f();
    for (s, act) in &saved {
        install(*s, act);
    }
    let sig = STOPPED_BY.swap(0, Ordering::SeqCst);
    (out, (sig != 0).then_some(sig))
}
