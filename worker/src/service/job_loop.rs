//! The worker's job loop over iceoryx2 (DESIGN.md section 12).
//!
//! A worker is a client of the coordinator's request-response service
//! `request_response::<[u8], [u8]>()`; the coordinator is the only server,
//! so every request reaches exactly one peer and each job is handed out
//! once. The loop (messages in [`hapf_proto::wire`]):
//!
//! 1. `Hello{worker_id, node_id, pid}` → `Ack`;
//! 2. `Ready` → `Job` (run it with [`crate::run_job::run_job`]), `Wait`
//!    (ask again later) or `Shutdown` (exit 0);
//! 3. `Result` → `Ack`. A result is resent until it is acknowledged, so a
//!    result is never lost; the coordinator drops duplicates.
//!
//! A worker never outlives its coordinator: on Linux it asks the kernel for
//! SIGKILL when its parent dies (`prctl(PR_SET_PDEATHSIG)`), checks its
//! parent pid while it waits, and gives up when a request stays unanswered
//! past a deadline or the server disappears.
//!
//! Test hooks (documented, used by tests/service.rs only):
//! - `HAPF_TEST_JOB_DELAY_MS=n`: sleep n ms before each job, so that tests
//!   can kill a worker mid-job regardless of how fast the methods are;
//! - `HAPF_TEST_CRASH_JOB=<job id>`: abort the process on that job, to
//!   prove that a job that kills its worker every time is given up;
//! - `--garbage N`: instead of working, send N malformed requests (random,
//!   truncated and version-mismatched bytes) and exit.
//!
//! The iceoryx2 settings it shares with the coordinator (root folder,
//! prefix, port sizes) and its command line are in the `hapf-ipc` crate
//! (`hapf_ipc::transport`, `hapf_ipc::args`).
//!
//! Timing mode: `--ping N` sends N heartbeats to a running coordinator and
//! prints the round-trip latency percentiles of one message (the bench).

use hapf_ipc::args::{parse_args, Parsed, WorkerArgs, HELP};
use hapf_ipc::transport::{domain_config, ipc_dir, make_private, quiet_iceoryx_logs, INITIAL_SLICE_LEN};
use crate::run_job::{guarded, run_job_guarded};
use hapf_proto::job::{Job, JobResult};
use hapf_proto::wire::{self, Message, WireError};
use iceoryx2::port::client::Client;
use iceoryx2::prelude::*;
use std::time::{Duration, Instant};

/// The environment variable of the job-delay test hook.
pub const TEST_DELAY_ENV: &str = "HAPF_TEST_JOB_DELAY_MS";

/// The environment variable of the crash test hook.
pub const TEST_CRASH_ENV: &str = "HAPF_TEST_CRASH_JOB";

/// How long a worker waits for any answer before it assumes its coordinator is gone.
pub const RESPONSE_DEADLINE: Duration = Duration::from_secs(60);

/// Why the loop ended without a `Shutdown`.
#[derive(Debug)]
pub enum LoopError {
    /// iceoryx2 refused something (node, service, port, send).
    Ipc(String),
    /// The coordinator sent bytes we cannot read.
    Wire(WireError),
    /// The coordinator died, left, or stopped answering.
    CoordinatorGone(String),
    /// SIGTERM or SIGINT.
    Terminated,
}

impl std::fmt::Display for LoopError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LoopError::Ipc(e) => write!(f, "iceoryx2: {e}"),
            LoopError::Wire(e) => write!(f, "wire: {e}"),
            LoopError::CoordinatorGone(e) => write!(f, "coordinator gone: {e}"),
            LoopError::Terminated => write!(f, "terminated by a signal"),
        }
    }
}

fn ipc<E: std::fmt::Debug>(what: &'static str) -> impl Fn(E) -> LoopError {
    move |e| LoopError::Ipc(format!("{what}: {e:?}"))
}

/// Asks the kernel to SIGKILL this process when its parent dies, then
/// checks that the parent is still the coordinator (it may have died
/// before the request took effect).
pub fn die_with_parent(coordinator_pid: Option<u32>) -> Result<(), LoopError> {
    #[cfg(target_os = "linux")]
    // SAFETY: prctl with PR_SET_PDEATHSIG takes a signal number and has no memory effects.
    unsafe {
        libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL as libc::c_ulong, 0, 0, 0);
    }
    check_parent(coordinator_pid)
}

fn check_parent(coordinator_pid: Option<u32>) -> Result<(), LoopError> {
    match coordinator_pid {
        Some(p) if std::os::unix::process::parent_id() != p => {
            Err(LoopError::CoordinatorGone(format!("parent is no longer pid {p}")))
        }
        _ => Ok(()),
    }
}

type WireClient = Client<ipc::Service, [u8], (), [u8], ()>;

/// A connected worker: its node and its client port.
pub struct Connection {
    node: Node<ipc::Service>,
    client: WireClient,
    coordinator_pid: Option<u32>,
}

impl Connection {
    /// Creates the node and opens the coordinator's service (retrying for a
    /// few seconds, in case the worker starts first).
    pub fn open(args: &WorkerArgs) -> Result<Connection, LoopError> {
        let cfg = domain_config(&args.prefix).map_err(LoopError::Ipc)?;
        let name = NodeName::new(&format!("hapf-worker-{}", args.worker_id)).map_err(ipc("node name"))?;
        let node = NodeBuilder::new().name(&name).config(&cfg).create::<ipc::Service>().map_err(ipc("node"))?;
        let service_name = ServiceName::new(&args.service).map_err(ipc("service name"))?;
        let start = Instant::now();
        let service = loop {
            match node.service_builder(&service_name).request_response::<[u8], [u8]>().open() {
                Ok(s) => break s,
                Err(e) if start.elapsed() > Duration::from_secs(10) => return Err(ipc("open service")(e)),
                Err(_) => {
                    check_parent(args.coordinator_pid)?;
                    node.wait(Duration::from_millis(20)).map_err(|_| LoopError::Terminated)?;
                }
            }
        };
        let client = service
            .client_builder()
            .initial_max_slice_len(INITIAL_SLICE_LEN)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(ipc("client"))?;
        // iceoryx2 made this node's folder 0750: every file of the sweep is this user's alone.
        make_private(&args.prefix, &ipc_dir()).map_err(|e| LoopError::Ipc(format!("making the node's files private: {e}")))?;
        Ok(Connection { node, client, coordinator_pid: args.coordinator_pid })
    }

    /// This worker's iceoryx2 node id, as sent in its hello.
    pub fn node_id(&self) -> String {
        self.node.id().to_string()
    }

    /// Sends raw bytes and waits for the raw response (None when no server
    /// answered within `deadline`).
    pub fn request_bytes(&self, bytes: &[u8], deadline: Duration) -> Result<Option<Vec<u8>>, LoopError> {
        let start = Instant::now();
        loop {
            let req = self.client.loan_slice_uninit(bytes.len()).map_err(ipc("loan"))?;
            let pending = req.write_from_slice(bytes).send().map_err(ipc("send"))?;
            let mut polls = 0u32;
            loop {
                if let Some(resp) = pending.receive().map_err(ipc("receive"))? {
                    return Ok(Some(resp.payload().to_vec()));
                }
                let connected = pending.number_of_server_connections() > 0 && pending.is_connected();
                if !connected {
                    // The server dropped the request (or was not there yet):
                    // one last look, then send again after a pause.
                    if let Some(resp) = pending.receive().map_err(ipc("receive"))? {
                        return Ok(Some(resp.payload().to_vec()));
                    }
                    break;
                }
                if start.elapsed() > deadline {
                    return Ok(None);
                }
                self.pause(&mut polls)?;
            }
            if start.elapsed() > deadline {
                return Ok(None);
            }
            self.node.wait(Duration::from_millis(20)).map_err(|_| LoopError::Terminated)?;
            check_parent(self.coordinator_pid)?;
        }
    }

    /// Spins briefly (a reply usually comes within microseconds), then
    /// sleeps 1 ms per poll, checking the parent every 100 polls.
    fn pause(&self, polls: &mut u32) -> Result<(), LoopError> {
        *polls += 1;
        if *polls < 2000 {
            std::hint::spin_loop();
            std::thread::yield_now();
            return Ok(());
        }
        if (*polls).is_multiple_of(100) {
            check_parent(self.coordinator_pid)?;
        }
        self.node.wait(Duration::from_millis(1)).map_err(|_| LoopError::Terminated)
    }

    /// Sends a message and decodes the answer.
    pub fn request(&self, msg: &Message) -> Result<Message, LoopError> {
        let bytes = wire::encode(msg).map_err(LoopError::Wire)?;
        match self.request_bytes(&bytes, RESPONSE_DEADLINE)? {
            Some(resp) => wire::decode(&resp).map_err(LoopError::Wire),
            None => Err(LoopError::CoordinatorGone(format!("no answer to `{}` within {RESPONSE_DEADLINE:?}", msg.kind()))),
        }
    }

    fn sleep(&self, d: Duration) -> Result<(), LoopError> {
        self.node.wait(d).map_err(|_| LoopError::Terminated)?;
        check_parent(self.coordinator_pid)
    }
}

/// The test hook's delay before each job.
fn test_delay() -> Option<Duration> {
    std::env::var(TEST_DELAY_ENV).ok()?.parse::<u64>().ok().map(Duration::from_millis)
}

/// Pulls and runs jobs until the coordinator says `Shutdown`.
pub fn serve(args: &WorkerArgs, conn: &Connection) -> Result<(), LoopError> {
    let hello = Message::Hello { worker_id: args.worker_id, node_id: conn.node_id(), pid: std::process::id() };
    expect_ack(conn.request(&hello)?)?;
    let delay = test_delay();
    let crash_on = std::env::var(TEST_CRASH_ENV).ok();
    loop {
        match conn.request(&Message::Ready { worker_id: args.worker_id })? {
            Message::Job(job) => {
                if crash_on.as_deref() == Some(job.id.as_str()) {
                    std::process::abort();
                }
                let result = run_with_heartbeats(args, conn, &job, delay)?;
                deliver(conn, &Message::Result { worker_id: args.worker_id, result: Box::new(result) })?;
            }
            Message::Wait { retry_ms } => conn.sleep(Duration::from_millis(u64::from(retry_ms.clamp(1, 5000))))?,
            Message::Shutdown => return Ok(()),
            Message::Error(e) => return Err(LoopError::CoordinatorGone(format!("coordinator refused us: {e}"))),
            other => return Err(LoopError::CoordinatorGone(format!("unexpected `{}` in answer to ready", other.kind()))),
        }
    }
}

/// Whether what the process keeps between jobs (the harmonic map, PRM*'s
/// milestones, the visibility graph), the job's memory estimate and what the worker reserves
/// anyway fit under this process's RLIMIT_AS (the cap the coordinator set
/// from `[service] max_job_memory`; no cap: they fit).
fn kept_map_fits(job: &Job, threads: usize) -> bool {
    let mut lim = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
    // SAFETY: getrlimit writes one rlimit through a valid pointer.
    if unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut lim) } != 0 || lim.rlim_cur == libc::RLIM_INFINITY {
        return true;
    }
    let need = hapf_algorithms::map::harmonic_map::HarmonicMap::kept_bytes()
        .saturating_add(hapf_algorithms::baselines::prm_star::Milestones::kept_bytes())
        .saturating_add(hapf_algorithms::baselines::visibility::VisibilityGraph::kept_bytes())
        .saturating_add(hapf_proto::resources::estimate(job).bytes)
        .saturating_add(hapf_proto::resources::worker_reserved_address_space(threads));
    need <= lim.rlim_cur as u64
}

/// Runs the job on a thread of its own while this thread, which owns the
/// iceoryx2 ports, sends a heartbeat every `args.heartbeat`: the
/// coordinator tells a busy worker from a stopped or hung one by them
/// (`[service] heartbeat_timeout_s`). A panic inside the job becomes
/// failed rows with its message, not a dead worker.
fn run_with_heartbeats(args: &WorkerArgs, conn: &Connection, job: &Job, delay: Option<Duration>) -> Result<JobResult, LoopError> {
    std::thread::scope(|scope| {
        let work = scope.spawn(|| {
            if let Some(d) = delay {
                std::thread::sleep(d);
            }
            // The baselines plan in the workspace itself: a job of them
            // alone should not carry the kept harmonic map under this
            // worker's address-space cap, unless it fits beside the job's
            // estimate (a sweep of many goals alternates HAPF and baseline
            // jobs, and dropping the map made every HAPF job after a
            // baseline one rebuild it: 8 s on OMPL's 70 circles). `plan`
            // keeps it throughout: its jobs run side by side, and dropping
            // it there made HAPF jobs rebuild the map.
            // PRM*'s kept milestones and the visibility graph (tens of MB,
            // rebuilt in seconds at most) go first, for any job.
            if !kept_map_fits(job, args.threads) {
                hapf_algorithms::baselines::prm_star::Milestones::release_shared();
                hapf_algorithms::baselines::visibility::VisibilityGraph::release_shared();
                if job.methods.iter().all(|p| p.method().info().baseline) && !kept_map_fits(job, args.threads) {
                    hapf_algorithms::map::harmonic_map::HarmonicMap::release_shared();
                }
            }
            run_job_guarded(job)
        });
        let mut last = Instant::now();
        while !work.is_finished() {
            conn.sleep(Duration::from_millis(5).min(args.heartbeat))?;
            if last.elapsed() >= args.heartbeat && !work.is_finished() {
                expect_ack(conn.request(&Message::Heartbeat { worker_id: args.worker_id })?)?;
                last = Instant::now();
            }
        }
        // The job catches its own panics; a join can fail only if that
        // catch itself panicked, which ends in the same failed rows.
        Ok(work.join().unwrap_or_else(|_| guarded(job, || panic!("the job's thread panicked"))))
    })
}

fn expect_ack(m: Message) -> Result<(), LoopError> {
    match m {
        Message::Ack => Ok(()),
        Message::Error(e) => Err(LoopError::CoordinatorGone(format!("coordinator refused us: {e}"))),
        other => Err(LoopError::CoordinatorGone(format!("expected ack, got `{}`", other.kind()))),
    }
}

/// Sends a result until the coordinator acknowledges it.
fn deliver(conn: &Connection, result: &Message) -> Result<(), LoopError> {
    let bytes = wire::encode(result).map_err(LoopError::Wire)?;
    let start = Instant::now();
    while start.elapsed() < RESPONSE_DEADLINE * 2 {
        if let Some(resp) = conn.request_bytes(&bytes, RESPONSE_DEADLINE)? {
            return expect_ack(wire::decode(&resp).map_err(LoopError::Wire)?);
        }
    }
    Err(LoopError::CoordinatorGone("a result was never acknowledged".into()))
}

/// The test hook: malformed requests of every kind the decoder must reject.
pub fn garbage_messages(n: usize, seed: u64) -> Vec<Vec<u8>> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let valid = wire::encode(&Message::Ready { worker_id: u32::MAX }).unwrap_or_default();
    (0..n)
        .map(|i| match i % 4 {
            0 => {
                // Random bytes, never starting with the magic's first byte.
                let mut v: Vec<u8> = (0..rng.random_range(1..200)).map(|_| rng.random::<u8>()).collect();
                if v[0] == wire::MAGIC[0] {
                    v[0] ^= 0x01;
                }
                v
            }
            1 => valid[..rng.random_range(0..valid.len().max(1))].to_vec(),
            2 => {
                let mut v = valid.clone();
                if v.len() > 5 {
                    v[4] ^= 0x7f;
                }
                v
            }
            _ => {
                let mut v = valid[..wire::HEADER_LEN.min(valid.len())].to_vec();
                v.extend((0..rng.random_range(1..64)).map(|_| rng.random::<u8>()));
                v
            }
        })
        .collect()
}

/// Sends the garbage of [`garbage_messages`]; returns how many were answered.
pub fn send_garbage(conn: &Connection, n: usize) -> Result<usize, LoopError> {
    let mut answered = 0;
    for bytes in garbage_messages(n, 7) {
        if bytes.is_empty() {
            continue;
        }
        if conn.request_bytes(&bytes, Duration::from_secs(5))?.is_some() {
            answered += 1;
        }
    }
    Ok(answered)
}

/// Timing mode: round trips of a heartbeat (request plus its ack), as
/// `n=… p50_us=… p90_us=… p99_us=… max_us=…`.
pub fn ping(conn: &Connection, worker_id: u32, n: usize) -> Result<String, LoopError> {
    let mut us = Vec::with_capacity(n);
    for _ in 0..n {
        let t = Instant::now();
        expect_ack(conn.request(&Message::Heartbeat { worker_id })?)?;
        us.push(t.elapsed().as_secs_f64() * 1e6);
    }
    us.sort_by(f64::total_cmp);
    let q = |f: f64| us[((us.len() - 1) as f64 * f).round() as usize];
    Ok(format!("n={n} p50_us={:.1} p90_us={:.1} p99_us={:.1} max_us={:.1}", q(0.5), q(0.9), q(0.99), q(1.0)))
}

/// The worker program: parses arguments, limits its rayon pool, connects,
/// and serves. Returns the exit status (0 after `Shutdown`, 2 on bad
/// arguments, 3 when the coordinator is gone, 1 otherwise).
pub fn main_with_args<I: IntoIterator<Item = String>>(args: I) -> i32 {
    let args = match parse_args(args) {
        Ok(Parsed::Run(a)) => a,
        Ok(Parsed::Help) => {
            print!("{HELP}");
            return 0;
        }
        Err(e) => {
            eprintln!("worker: {e}");
            return 2;
        }
    };
    if let Err(e) = die_with_parent(args.coordinator_pid) {
        eprintln!("worker {}: {e}", args.worker_id);
        return 3;
    }
    quiet_iceoryx_logs();
    // The global pool can only be built once; failing means it already exists.
    let _ = rayon::ThreadPoolBuilder::new().num_threads(args.threads).build_global();
    let outcome = Connection::open(&args).and_then(|conn| {
        if args.ping > 0 {
            println!("{}", ping(&conn, args.worker_id, args.ping)?);
            Ok(())
        } else if args.garbage > 0 {
            let n = send_garbage(&conn, args.garbage)?;
            println!("{n}");
            Ok(())
        } else {
            serve(&args, &conn)
        }
    });
    match outcome {
        Ok(()) => 0,
        Err(LoopError::Terminated) => 0,
        Err(e @ LoopError::CoordinatorGone(_)) => {
            eprintln!("worker {}: {e}; exiting", args.worker_id);
            3
        }
        Err(e) => {
            eprintln!("worker {}: {e}", args.worker_id);
            1
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panicking_job_becomes_failed_rows_with_the_panic_message() {
        use hapf_proto::job::{Method, Status};
        let job = hapf_proto::fixtures::unit_square_job("p", "c", vec![Method::RrtStar, Method::Optimal]);
        let r = guarded(&job, || panic!("index out of bounds: {}", 7));
        assert_eq!(r.job, "p");
        assert_eq!(r.rows.len(), job.methods.len() * job.starts.len());
        assert!(r.rows.iter().all(|r| r.status == Status::Failed && r.reason == "the job panicked: index out of bounds: 7"), "{:?}", r.rows);
        let ok = guarded(&job, || JobResult::new("p"));
        assert!(ok.rows.is_empty(), "a job that returns is passed through");
    }

    /// What the garbage hook guarantees, kind by kind (i % 4): random bytes
    /// without the magic, strict prefixes of a valid message, and a wrong
    /// version never decode; a valid header followed by random bytes may
    /// happen to be a message (a one-byte body can be `Ack`), so for those
    /// the guarantee is only that decoding returns, and that what decodes is
    /// the canonical encoding of a message.
    #[test]
    fn garbage_is_rejected_where_rejection_is_guaranteed() {
        for seed in 0..20 {
            for (i, g) in garbage_messages(200, seed).iter().enumerate() {
                match (i % 4, wire::decode(g)) {
                    (0..=2, Ok(m)) => panic!("kind {} decoded as {m:?}: {g:?}", i % 4),
                    (3, Ok(m)) => assert_eq!(wire::encode(&m).ok().as_ref(), Some(g), "a decoded message re-encodes to its bytes"),
                    _ => {}
                }
            }
        }
    }
}
