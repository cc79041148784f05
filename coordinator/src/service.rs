//! `coordinator run`: the sweep service over iceoryx2 (issue 5, DESIGN.md
//! sections 10 and 12).
//!
//! How a job flows: the sweep is expanded into jobs ([`crate::expand`]),
//! filtered to the shard ([`crate::shard`]), minus those the journal
//! already holds ([`crate::journal`]). N worker processes ([`pool`]) pull
//! jobs from the coordinator, the only server of the sweep's request-
//! response service ([`domain`]); each result is journalled as it arrives.
//! At the end runs.csv is rewritten sorted and the reports are written.
//!
//! Faults ([`scheduler`] holds the rules):
//! - a worker that dies (kill -9, panic, OOM) is noticed by its exit status
//!   (`try_wait`) or by iceoryx2's dead-node state, whichever comes first;
//!   its job is queued again and a replacement is started; one killed by
//!   SIGABRT (under its RLIMIT_AS, a failed allocation) is not retried but
//!   gives "out of memory: job estimate X, limit Y" rows ([`scheduler`]);
//! - a sweep with a job whose memory estimate exceeds
//!   `[service].max_job_memory` is refused (exit 2) before the folder is
//!   touched ([`hapf_proto::resources`]);
//! - a job running past `[service].job_timeout_s` has its worker killed and
//!   is retried; a job whose attempts fail more than `[service].retries`
//!   times becomes `timeout` (or `failed`) rows with the reason, so a job
//!   that crashes its worker cannot loop forever;
//! - bytes that do not decode are answered with an error, logged and
//!   counted; they never stop the sweep;
//! - a second result for a finished job is dropped: every job's rows are
//!   journalled exactly once;
//! - workers die with the coordinator (see the worker's `service::job_loop`), and
//!   stale files of crashed earlier sweeps are cleaned up at start.

mod domain;
mod pool;
mod progress;
pub mod scheduler;

use crate::journal::Journal;
use crate::sweep_dir::SweepDir;
use domain::{Domain, SERVICE_NAME};
use hapf_proto::job::{JobResult, Status};
use hapf_proto::wire::{self, Message};
use hapf_proto::{Error, InputError};
use pool::{Launcher, Slot};
use progress::Progress;
use scheduler::{Accepted, Failure, Scheduler};
use std::fmt;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// What `coordinator run` was asked to do.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOptions {
    pub sweep_path: PathBuf,
    pub out: PathBuf,
    /// Worker processes; default one per core.
    pub workers: Option<usize>,
    /// Continue the sweep in `out`, running only missing jobs.
    pub resume: bool,
    /// Run only shard I of N (0-based).
    pub shard: Option<(u32, u32)>,
    /// Show a progress bar (TTY) or periodic log lines; false is quiet.
    pub progress: bool,
    /// Configurations to detail in report.md (`--detail`).
    pub detail: Vec<String>,
}

impl RunOptions {
    pub fn new(sweep_path: impl Into<PathBuf>, out: impl Into<PathBuf>) -> RunOptions {
        RunOptions { sweep_path: sweep_path.into(), out: out.into(), workers: None, resume: false, shard: None, progress: true, detail: Vec::new() }
    }
}

/// What a finished run did (also printed as one line on stderr).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunSummary {
    /// Jobs of this sweep (and shard).
    pub jobs: usize,
    /// Jobs found done in the journal by `--resume`.
    pub resumed: usize,
    pub rows_ok: usize,
    pub rows_failed: usize,
    pub rows_timeout: usize,
    /// Attempts queued again after a failure.
    pub retries: u64,
    /// Workers that died unexpectedly (timeouts not included).
    pub worker_deaths: u64,
    /// Workers killed for exceeding the job time limit.
    pub timeouts: u64,
    /// Requests that did not decode, or made no sense.
    pub bad_messages: u64,
    /// Results dropped because their job was already journalled.
    pub duplicates: u64,
    pub workers: usize,
    /// Time the coordinator spent answering requests (decode, hand-off to
    /// the journal, encode, send) and checking workers: its per-job overhead is
    /// this over the jobs run.
    pub busy: Duration,
    /// The part of `busy` spent journalling: handing each result to the
    /// journal's writer thread.
    pub journal: Duration,
    /// Time the journal's writer thread spent writing side files and rows
    /// and syncing them, and its CPU time (off the event loop; work that
    /// `plan` does as well).
    pub journal_writer: crate::journal::WriteTime,
    /// CPU time of the coordinator process (not its workers), all of it
    /// overhead against `plan`: polling, IPC, bookkeeping and the journal.
    pub cpu: Duration,
    pub elapsed: Duration,
    pub out: PathBuf,
}

impl fmt::Display for RunSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "hapf run: {} jobs ({} resumed), rows {} ok / {} failed / {} timeout; {} retries, {} worker deaths, {} timeouts, {} bad messages, {} duplicates; {} workers, coordinator busy {:.1} ms ({:.1} ms journal), journal writer {:.1} ms (cpu {:.1} ms), cpu {:.2} s, {:.1} s -> {}",
            self.jobs,
            self.resumed,
            self.rows_ok,
            self.rows_failed,
            self.rows_timeout,
            self.retries,
            self.worker_deaths,
            self.timeouts,
            self.bad_messages,
            self.duplicates,
            self.workers,
            self.busy.as_secs_f64() * 1e3,
            self.journal.as_secs_f64() * 1e3,
            self.journal_writer.wall.as_secs_f64() * 1e3,
            self.journal_writer.cpu.as_secs_f64() * 1e3,
            self.cpu.as_secs_f64(),
            self.elapsed.as_secs_f64(),
            self.out.display()
        )
    }
}

/// Slurm's CPU allocation of the task, set in the job's environment.
pub const SLURM_CPUS_ENV: &str = "SLURM_CPUS_PER_TASK";

/// The CPUs this process may use: the smaller of Slurm's allocation
/// (`$SLURM_CPUS_PER_TASK`, when it is a positive number) and
/// `std::thread::available_parallelism`, which on Linux counts the CPUs of
/// the process's affinity mask (`sched_getaffinity`) and cgroup quota, not
/// the node's cores. Slurm with `task/none` sets no affinity, so without
/// the variable a task of 1 CPU would count every core of its node.
pub fn available_cpus() -> usize {
    allocated_cpus(std::env::var(SLURM_CPUS_ENV).ok().as_deref(), std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// [`available_cpus`] from its two sources: min(slurm, parallelism), or
/// parallelism when `slurm` is absent or not a positive number; at least 1.
pub fn allocated_cpus(slurm: Option<&str>, parallelism: usize) -> usize {
    let slurm = slurm.and_then(|v| v.trim().parse::<usize>().ok()).filter(|n| *n > 0);
    slurm.map_or(parallelism, |n| n.min(parallelism)).max(1)
}

/// The default worker count: one per CPU of this process's allocation.
pub fn default_workers() -> usize {
    available_cpus()
}

/// Environment variable that sets the rayon threads of each worker.
pub const THREADS_ENV: &str = "HAPF_WORKER_THREADS";

/// Threads per worker: $HAPF_WORKER_THREADS, else the allocated CPUs
/// ([`available_cpus`]) shared out (at least 1), so that N workers do not
/// oversubscribe the allocation.
pub fn worker_threads(workers: usize) -> usize {
    std::env::var(THREADS_ENV)
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
        .filter(|t| *t > 0)
        .unwrap_or_else(|| default_workers() / workers.max(1))
        .max(1)
}

/// Runs a sweep with worker processes; see the module doc.
pub fn run(opts: &RunOptions) -> Result<RunSummary, Error> {
    let t0 = Instant::now();
    if let Some((i, n)) = opts.shard {
        if n == 0 || i >= n {
            return Err(InputError::new("--shard", "", format!("{i}/{n} is not a shard: need 0 <= I < N")).into());
        }
    }
    if opts.workers == Some(0) {
        return Err(InputError::new("--workers", "", "must be at least 1").into());
    }
    let mut dir = SweepDir::open(&opts.sweep_path, &opts.out, opts.resume, opts.shard)?;
    let out = opts.out.clone();
    let todo = dir.todo();
    let jobs = dir.jobs.len();
    let mut summary = RunSummary { jobs, resumed: jobs - todo.len(), out: out.clone(), ..Default::default() };
    if !todo.is_empty() {
        let workers = opts.workers.unwrap_or_else(default_workers).min(todo.len()).max(1);
        summary.workers = workers;
        let threads = worker_threads(workers);
        if opts.progress {
            let shard = opts.shard.map_or(String::new(), |(i, n)| format!(", shard {i}/{n}"));
            eprintln!("hapf run: {jobs} jobs{shard} ({} already done), {workers} workers x {threads} threads -> {}", summary.resumed, out.display());
        }
        let progress = Progress::new(jobs, summary.resumed, opts.progress);
        let mut session = Session::start(todo, dir.sweep.service, workers, threads, &mut dir.journal, progress)?;
        let outcome = session.drive();
        let Session { domain, book: mut b } = session;
        b.stop_all();
        domain.close();
        b.progress.finish();
        summary.retries = b.sched.requeues;
        summary.worker_deaths = b.deaths;
        summary.timeouts = b.timeouts;
        summary.bad_messages = b.bad_messages;
        summary.duplicates = b.duplicates;
        summary.busy = b.busy;
        summary.journal = b.journal_time;
        outcome?;
    }
    let finished = dir.finish(&opts.detail)?;
    summary.journal_writer = finished.written;
    for r in &finished.rows {
        match r.status {
            Status::Ok => summary.rows_ok += 1,
            Status::Failed => summary.rows_failed += 1,
            Status::Timeout => summary.rows_timeout += 1,
        }
    }
    summary.elapsed = t0.elapsed();
    summary.cpu = own_cpu_time().unwrap_or_default();
    if opts.progress {
        eprintln!("{summary}");
    }
    Ok(summary)
}

/// How long a started worker may take to say hello.
const HELLO_DEADLINE: Duration = Duration::from_secs(30);
/// How often exit statuses and time limits are checked.
const CHECK_EVERY: Duration = Duration::from_millis(50);
/// How often iceoryx2's node list is read for dead nodes (the exit status
/// usually tells first; this catches a worker whose node died otherwise).
const LIST_NODES_EVERY: Duration = Duration::from_millis(250);
/// How long workers get to exit after the last job.
const SHUTDOWN_GRACE: Duration = Duration::from_secs(10);
/// After any request, spin this long before sleeping (the next request
/// usually follows within microseconds).
const SPIN_AFTER_ACTIVITY: Duration = Duration::from_millis(2);
/// Then poll every 1 ms for this long, then every [`IDLE_POLL`]: a result
/// waits at most that long to be noticed, and an idle coordinator wakes
/// 200 times a second instead of 1000.
const FAST_POLL_FOR: Duration = Duration::from_millis(100);
const IDLE_POLL: Duration = Duration::from_millis(5);

/// CPU time (user + system) of this process so far, from /proc/self/stat.
fn own_cpu_time() -> Option<Duration> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest: Vec<&str> = stat[stat.rfind(')')? + 1..].split_whitespace().collect();
    // Fields 14 and 15 of stat (utime, stime) are rest[11], rest[12], in
    // clock ticks of sysconf(_SC_CLK_TCK) per second (asked, not assumed).
    let ticks: u64 = rest.get(11)?.parse::<u64>().ok()? + rest.get(12)?.parse::<u64>().ok()?;
    // SAFETY: sysconf has no preconditions; it returns -1 for an unknown name.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    (hz > 0).then(|| Duration::from_secs_f64(ticks as f64 / hz as f64))
}

/// One run of the service: the domain, and the bookkeeping of workers and jobs.
struct Session<'a> {
    domain: Domain,
    book: Book<'a>,
}

/// Everything but the domain, so that a request handler can borrow it
/// mutably while the domain's server is borrowed to answer.
struct Book<'a> {
    launcher: Launcher,
    slots: Vec<Slot>,
    next_id: u32,
    sched: Scheduler,
    journal: &'a mut Journal,
    timeout: Duration,
    want: usize,
    progress: Progress,
    rows_not_ok: usize,
    deaths: u64,
    timeouts: u64,
    /// A busy worker silent for this long is killed ([`Failure::Silent`]).
    silence: Duration,
    early_deaths: u64,
    bad_messages: u64,
    duplicates: u64,
    busy: Duration,
    journal_time: Duration,
}

impl<'a> Session<'a> {
    fn start(
        todo: Vec<hapf_proto::job::Job>,
        service: hapf_proto::sweep::ServiceParams,
        workers: usize,
        threads: usize,
        journal: &'a mut Journal,
        progress: Progress,
    ) -> Result<Session<'a>, Error> {
        hapf_ipc::transport::quiet_iceoryx_logs();
        let exe = pool::worker_exe().map_err(Error::Runtime)?;
        let cleaned = domain::clean_stale_sweeps();
        if cleaned > 0 {
            progress.note(&format!("hapf run: removed the stale iceoryx2 files of {cleaned} dead nodes of earlier sweeps"));
        }
        let domain = Domain::create(workers).map_err(Error::Runtime)?;
        let silence = Duration::from_secs_f64(service.heartbeat_timeout_s);
        let address_space = hapf_proto::resources::worker_address_space(service.max_job_memory, threads);
        let launcher = Launcher { exe, prefix: domain.prefix.clone(), service: SERVICE_NAME.into(), threads, heartbeat: silence / 5, address_space };
        let mut book = Book {
            launcher,
            slots: Vec::new(),
            next_id: 0,
            sched: Scheduler::new(todo, service.retries).with_memory_limit(service.max_job_memory),
            journal,
            timeout: Duration::from_secs_f64(service.job_timeout_s),
            silence,
            want: workers,
            progress,
            rows_not_ok: 0,
            deaths: 0,
            timeouts: 0,
            early_deaths: 0,
            bad_messages: 0,
            duplicates: 0,
            busy: Duration::ZERO,
            journal_time: Duration::ZERO,
        };
        book.top_up()?;
        Ok(Session { domain, book })
    }

    /// The main loop: answer requests, watch workers, until every job is
    /// journalled and every worker has left (or the grace period is over).
    fn drive(&mut self) -> Result<(), Error> {
        let mut last_check = Instant::now();
        let mut last_list = Instant::now();
        let mut last_activity = Instant::now();
        let mut finished_at = None;
        loop {
            let book = &mut self.book;
            let t = Instant::now();
            if self.domain.serve_pending(|bytes| book.handle(bytes))? > 0 {
                last_activity = Instant::now();
                book.busy += last_activity - t;
            }
            if last_check.elapsed() >= CHECK_EVERY {
                last_check = Instant::now();
                let dead = if last_list.elapsed() >= LIST_NODES_EVERY {
                    last_list = last_check;
                    self.domain.dead_nodes()
                } else {
                    Vec::new()
                };
                self.book.check_workers(&dead)?;
                self.book.busy += last_check.elapsed();
                let b = &mut self.book;
                b.progress.update(b.journal.done_count(), b.rows_not_ok, b.deaths);
                if b.sched.is_finished() {
                    let at: Instant = *finished_at.get_or_insert_with(Instant::now);
                    if b.live() == 0 || at.elapsed() > SHUTDOWN_GRACE {
                        return Ok(());
                    }
                }
            }
            let quiet = last_activity.elapsed();
            let poll = if quiet < FAST_POLL_FOR { Duration::from_millis(1) } else { IDLE_POLL };
            if quiet < SPIN_AFTER_ACTIVITY {
                std::thread::yield_now();
            } else if self.domain.node.wait(poll).is_err() {
                return Err(Error::Runtime(
                    "interrupted by a signal; finished jobs are in the journal: continue with --resume".into(),
                ));
            }
        }
    }
}

impl Book<'_> {
    fn live(&self) -> usize {
        self.slots.iter().filter(|s| !s.gone).count()
    }

    fn slot_mut(&mut self, worker: u32) -> Option<&mut Slot> {
        self.slots.iter_mut().find(|s| s.id == worker && !s.gone)
    }

    /// One request in, one response out (encoded).
    fn handle(&mut self, bytes: &[u8]) -> Result<Vec<u8>, Error> {
        let reply = match wire::decode(bytes) {
            Ok(msg) => self.on_message(msg)?,
            Err(e) => self.bad(format!("undecodable request of {} bytes: {e}", bytes.len())),
        };
        wire::encode(&reply).map_err(Error::runtime("encoding a response"))
    }

    fn bad(&mut self, why: String) -> Message {
        self.bad_messages += 1;
        if self.bad_messages <= 5 || self.bad_messages.is_power_of_two() {
            self.progress.note(&format!("hapf run: bad message #{}: {why}", self.bad_messages));
        }
        Message::Error(why)
    }

    fn on_message(&mut self, msg: Message) -> Result<Message, Error> {
        let from = match &msg {
            Message::Hello { worker_id, .. } | Message::Ready { worker_id } | Message::Result { worker_id, .. } | Message::Heartbeat { worker_id } => Some(*worker_id),
            _ => None,
        };
        if let Some(slot) = from.and_then(|w| self.slot_mut(w)) {
            slot.last_seen = Instant::now();
        }
        Ok(match msg {
            Message::Hello { worker_id, node_id, .. } => match self.slot_mut(worker_id) {
                Some(slot) => {
                    slot.node_id = Some(node_id);
                    Message::Ack
                }
                None => self.bad(format!("hello from unknown worker {worker_id}")),
            },
            Message::Ready { worker_id } => self.on_ready(worker_id),
            Message::Result { worker_id, result } => self.on_result(worker_id, *result)?,
            // A heartbeat changes nothing but the sender's last sign of life
            // (above), so one from a process that is not a slot (the
            // latency probe, `worker --ping`) is simply acknowledged.
            Message::Heartbeat { .. } => Message::Ack,
            other => self.bad(format!("unexpected `{}` request", other.kind())),
        })
    }

    fn on_ready(&mut self, worker_id: u32) -> Message {
        let finished = self.sched.is_finished();
        let Some(slot) = self.slots.iter_mut().find(|s| s.id == worker_id && !s.gone) else {
            return if self.slots.iter().any(|s| s.id == worker_id) {
                Message::Shutdown
            } else {
                self.bad(format!("ready from unknown worker {worker_id}"))
            };
        };
        if let Some((i, _)) = slot.job.take() {
            self.sched.release(i);
        }
        if finished {
            slot.told_to_stop = true;
            return Message::Shutdown;
        }
        match self.sched.next_for(worker_id) {
            Some((i, job)) => {
                slot.job = Some((i, Instant::now()));
                Message::Job(Box::new(job.clone()))
            }
            None => Message::Wait { retry_ms: 50 },
        }
    }

    fn on_result(&mut self, worker_id: u32, res: JobResult) -> Result<Message, Error> {
        let i = match self.sched.check(&res) {
            Ok(i) => i,
            Err(why) => {
                let index = self.slots.iter_mut().find(|s| s.id == worker_id && !s.gone).and_then(|s| s.job.take());
                let Some((i, _)) = index else { return Ok(self.bad(why)) };
                self.progress.note(&format!("hapf run: worker {worker_id}: {why}"));
                if let Some(given_up) = self.sched.fail(i, &Failure::BadResult(why)) {
                    self.record(given_up)?;
                }
                return Ok(Message::Ack);
            }
        };
        if let Some(slot) = self.slot_mut(worker_id) {
            if slot.job.is_some_and(|(j, _)| j == i) {
                slot.job = None;
            }
        }
        match self.sched.finish(i) {
            Accepted::New => self.record(res)?,
            Accepted::Duplicate => self.duplicates += 1,
        }
        Ok(Message::Ack)
    }

    fn record(&mut self, res: JobResult) -> Result<(), Error> {
        self.rows_not_ok += res.rows.iter().filter(|r| r.status != Status::Ok).count();
        let t = Instant::now();
        let r = self.journal.record(res).map_err(Error::runtime("writing the journal"));
        self.journal_time += t.elapsed();
        r
    }

    /// Notices dead, hung and silent workers (`dead_nodes`: iceoryx2's dead
    /// node ids), re-queues their jobs, and starts replacements.
    fn check_workers(&mut self, dead_nodes: &[String]) -> Result<(), Error> {
        let (timeout, silence) = (self.timeout, self.silence);
        let mut ended = Vec::new();
        for (k, slot) in self.slots.iter_mut().enumerate().filter(|(_, s)| !s.gone) {
            let cause = if let Some(ending) = slot.exited() {
                Some(ending)
            } else if slot.node_id.as_ref().is_some_and(|n| dead_nodes.contains(n)) {
                slot.kill();
                Some(Failure::Died("iceoryx2 reports its node dead".into()))
            } else if slot.job.is_some_and(|(_, since)| since.elapsed() > timeout) {
                slot.kill();
                Some(Failure::TimedOut(timeout.as_secs_f64()))
            } else if slot.job.is_some() && slot.last_seen.elapsed() > silence {
                slot.kill();
                Some(Failure::Silent(silence.as_secs_f64()))
            } else if slot.node_id.is_none() && slot.started.elapsed() > HELLO_DEADLINE {
                slot.kill();
                Some(Failure::Died(format!("no hello within {HELLO_DEADLINE:?}")))
            } else {
                None
            };
            if let Some(c) = cause {
                slot.gone = true;
                ended.push((k, c));
            }
        }
        for (k, cause) in ended {
            self.on_worker_end(k, cause)?;
        }
        self.top_up()
    }

    fn on_worker_end(&mut self, k: usize, cause: Failure) -> Result<(), Error> {
        let slot = &mut self.slots[k];
        let job = slot.job.take();
        let normal = slot.told_to_stop && job.is_none();
        if normal {
            return Ok(());
        }
        let (id, pid, said_hello) = (slot.id, slot.pid, slot.node_id.is_some());
        match cause {
            Failure::TimedOut(_) => self.timeouts += 1,
            _ => self.deaths += 1,
        }
        if !said_hello {
            self.early_deaths += 1;
        }
        let what = cause.what();
        let about = job.map_or(String::new(), |(i, _)| format!(" during job {}", self.sched.job(i).id));
        self.progress.note(&format!("hapf run: worker {id} (pid {pid}) {what}{about}"));
        if let Some((i, _)) = job {
            if let Some(given_up) = self.sched.fail(i, &cause) {
                self.progress.note(&format!("hapf run: job {} gave up: {}", given_up.job, given_up.rows.first().map_or("", |r| r.reason.as_str())));
                self.record(given_up)?;
            }
        }
        if self.early_deaths > 3 + self.want as u64 {
            return Err(Error::Runtime(format!(
                "{} workers died before connecting (last: {what}); is {} a hapf worker?",
                self.early_deaths,
                self.launcher.exe.display()
            )));
        }
        Ok(())
    }

    /// Starts workers until there are as many as wanted (never more than
    /// the jobs that remain).
    fn top_up(&mut self) -> Result<(), Error> {
        let need = self.want.min(self.sched.remaining());
        while self.live() < need {
            let slot = self.launcher.spawn(self.next_id).map_err(Error::Runtime)?;
            self.next_id += 1;
            self.slots.push(slot);
        }
        Ok(())
    }

    /// Ends every worker still running (normally none: they were told to stop).
    fn stop_all(&mut self) {
        for slot in self.slots.iter_mut().filter(|s| !s.gone) {
            if slot.exited().is_none() {
                slot.kill();
            }
            slot.gone = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::allocated_cpus;

    #[test]
    fn slurms_allocation_caps_the_cpus_and_bad_values_are_ignored() {
        assert_eq!(allocated_cpus(Some("1"), 16), 1, "a 1-CPU task on a 16-core node");
        assert_eq!(allocated_cpus(Some("4"), 2), 2, "affinity smaller than the allocation wins");
        assert_eq!(allocated_cpus(None, 8), 8);
        for bad in ["", "0", "-3", "two", "2(x3)"] {
            assert_eq!(allocated_cpus(Some(bad), 8), 8, "{bad:?}");
        }
        assert_eq!(allocated_cpus(None, 0), 1);
    }
}
