//! The runs.csv journal and resume.
//!
//! While `run` works, DIR/runs.csv is an append-only journal:
//! 1. a finished job's side files are written first (each atomically, then
//!    one file-system sync), then
//! 2. all of its rows are appended in one write, flushed and fsynced.
//!
//! Only the RRT* trees that a plot draws, and one job's map picture, are
//! written ([`Kept`], decided from the whole sweep's jobs); every other
//! side file is.
//!
//! Both steps run on a writer thread of the journal, in the order jobs were
//! recorded: [`Journal::record`] only hands the result over, so the
//! coordinator keeps dispatching while a job's files reach the disk (a sync
//! takes milliseconds, and longer when other processes have dirty data on
//! the same file system). A write that fails stops the writer; the error is
//! returned by the next `record` and by [`Journal::finish`], and the job's
//! rows are not appended.
//!
//! So a crash (even kill -9 of the coordinator) loses at most the jobs in
//! flight or waiting for the writer, and a row never points at a missing
//! side file. The last line may
//! be torn by a crash mid-write; `--resume` drops it (read with
//! `tolerate_torn_tail`), also drops the rows of any job that is not
//! complete (a job is done iff every one of its expected rows, one per
//! (method, start), is present), rewrites the journal without them, and
//! runs only the jobs that are not done. At the end the journal is
//! rewritten sorted ([`hapf_report::output::write_runs_sorted`]), so the final
//! file does not depend on the order in which jobs finished, and is
//! byte-identical to `plan`'s apart from the timing columns.

use crate::expand::expected_rows;
use hapf_report::kept::Kept;
use hapf_report::output::{read_runs, write_map_picture, write_runs_sorted, write_side_files_keeping};
use hapf_proto::job::{Job, JobResult, RunRow};
use hapf_proto::Error;
use std::collections::{BTreeSet, HashMap, HashSet};
use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The journal of one output folder.
pub struct Journal {
    path: PathBuf,
    /// Rows of the jobs done at open and of every job recorded since.
    rows: Vec<RunRow>,
    done: HashSet<String>,
    /// Jobs done when the journal was opened.
    done_at_open: usize,
    writer: Option<Writer>,
}

/// The writer thread and what it shares with the journal.
struct Writer {
    send: mpsc::Sender<JobResult>,
    thread: JoinHandle<()>,
    state: Arc<WriterState>,
}

#[derive(Default)]
struct WriterState {
    /// Jobs whose side files and rows are durable.
    durable: AtomicUsize,
    /// Time spent writing and syncing, in nanoseconds.
    busy_ns: AtomicU64,
    /// CPU time of the writer thread, in nanoseconds (the rest of its busy
    /// time is waiting for the disk).
    cpu_ns: AtomicU64,
    /// The first write that failed; the writer stops there.
    error: Mutex<Option<io::Error>>,
}

impl Writer {
    /// Starts the thread that journals results in the order they are sent.
    fn start(dir: PathBuf, mut file: File, kept: Kept) -> io::Result<Writer> {
        let (send, recv) = mpsc::channel::<JobResult>();
        let state = Arc::new(WriterState::default());
        let st = Arc::clone(&state);
        let thread = std::thread::Builder::new().name("hapf-journal".into()).spawn(move || {
            for res in recv {
                let t = Instant::now();
                let map = res.map.as_ref().filter(|_| kept.keeps_map(&res.job));
                let wrote = map
                    .map_or(Ok(()), |m| write_map_picture(&dir, m))
                    .and_then(|()| write_side_files_keeping(&dir, &res, |s| kept.keeps_tree(&res.job, s)))
                    .and_then(|()| records_bytes(&res.rows))
                    .and_then(|bytes| {
                        file.write_all(&bytes)?;
                        file.flush()?;
                        file.sync_data()
                    });
                st.busy_ns.fetch_add(t.elapsed().as_nanos() as u64, Ordering::Relaxed);
                st.cpu_ns.store(thread_cpu_ns(), Ordering::Relaxed);
                match wrote {
                    Ok(()) => {
                        st.durable.fetch_add(1, Ordering::Release);
                    }
                    Err(e) => {
                        *st.error.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                        return;
                    }
                }
            }
        })?;
        Ok(Writer { send, thread, state })
    }

    /// Waits until everything sent is written (or the writer stopped on an error).
    fn drain(self) -> io::Result<()> {
        drop(self.send);
        if self.thread.join().is_err() {
            return Err(io::Error::other("the journal writer panicked"));
        }
        writer_error(&self.state)
    }
}

/// CPU time of the calling thread so far, in nanoseconds (0 if unknown).
fn thread_cpu_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid timespec for the duration of the call.
    if unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) } != 0 {
        return 0;
    }
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// What the journal's writer thread spent: wall time writing and syncing,
/// and of it, CPU time (the rest is waiting for the disk).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WriteTime {
    pub wall: Duration,
    pub cpu: Duration,
}

/// The writer's error, if it stopped on one (it stays: every later call fails too).
fn writer_error(state: &WriterState) -> io::Result<()> {
    match &*state.error.lock().unwrap_or_else(|p| p.into_inner()) {
        Some(e) => Err(io::Error::new(e.kind(), e.to_string())),
        None => Ok(()),
    }
}

/// The rows as CSV records (no header).
fn records_bytes(rows: &[RunRow]) -> io::Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
    for r in rows {
        w.write_record(r.record())?;
    }
    w.into_inner().map_err(|e| io::Error::other(e.to_string()))
}

/// Keeps the rows of jobs that are complete: every (method, start) of a
/// known job present exactly once. Returns the kept rows and the done ids.
fn complete_jobs(rows: Vec<RunRow>, jobs: &[Job]) -> (Vec<RunRow>, HashSet<String>) {
    let want: HashMap<&str, usize> = jobs.iter().map(|j| (j.id.as_str(), expected_rows(j))).collect();
    let mut seen: HashMap<String, BTreeSet<(hapf_proto::job::Method, usize)>> = HashMap::new();
    for r in &rows {
        seen.entry(r.job.clone()).or_default().insert((r.method, r.start_index));
    }
    let done: HashSet<String> = seen
        .iter()
        .filter(|(id, keys)| want.get(id.as_str()) == Some(&keys.len()))
        .map(|(id, _)| id.clone())
        .collect();
    let mut kept_keys = HashSet::new();
    let kept = rows
        .into_iter()
        .filter(|r| done.contains(&r.job) && kept_keys.insert((r.job.clone(), r.method, r.start_index)))
        .collect();
    (kept, done)
}

impl Journal {
    /// Opens DIR/runs.csv for `jobs`. Without `resume` it starts a new
    /// journal (just the header); with `resume` it recovers the existing
    /// one as described in the module doc. `kept`: the RRT* trees and the
    /// map picture to keep (of the whole sweep, when `jobs` are a shard's).
    /// An earlier runs.csv that is not one is bad input; a failed write a
    /// runtime error naming the path.
    pub fn open(dir: &Path, jobs: &[Job], kept: Kept, resume: bool) -> Result<Journal, Error> {
        let path = dir.join("runs.csv");
        let name = path.display().to_string();
        let io_err = |e: io::Error| Error::Runtime(format!("{name}: cannot write the journal: {e}"));
        let (rows, done) = if resume && path.exists() {
            complete_jobs(read_runs(&path, true)?, jobs)
        } else {
            (Vec::new(), HashSet::new())
        };
        // Rewriting (sorted, atomically) both drops a torn tail and starts a fresh journal.
        write_runs_sorted(&path, &rows).map_err(io_err)?;
        let file = OpenOptions::new().append(true).open(&path).map_err(io_err)?;
        let writer = Writer::start(dir.to_path_buf(), file, kept).map_err(io_err)?;
        Ok(Journal { path, rows, done_at_open: done.len(), done, writer: Some(writer) })
    }

    /// Whether job `id` is already in the journal (or handed to its writer).
    pub fn is_done(&self, id: &str) -> bool {
        self.done.contains(id)
    }

    /// Jobs already done when the journal was opened, plus those durable since.
    pub fn done_count(&self) -> usize {
        self.done_at_open + self.writer.as_ref().map_or(0, |w| w.state.durable.load(Ordering::Acquire))
    }

    /// All rows so far, those still being written included.
    pub fn rows(&self) -> &[RunRow] {
        &self.rows
    }

    /// Journals one finished job: hands it to the writer, which writes its
    /// side files (its trees and map picture only where kept), then its
    /// rows, fsynced.
    /// Fails if an earlier write failed (the writer has stopped).
    pub fn record(&mut self, res: JobResult) -> io::Result<()> {
        let Some(w) = &self.writer else { return Err(io::Error::other("the journal is closed")) };
        writer_error(&w.state)?;
        self.rows.extend(res.rows.iter().cloned());
        self.done.insert(res.job.clone());
        if w.send.send(res).is_err() {
            // The writer stopped on an error since the check above.
            return writer_error(&w.state).and(Err(io::Error::other("the journal writer stopped")));
        }
        Ok(())
    }

    /// Waits for the writer, then rewrites the journal sorted: the final
    /// runs.csv. Returns its rows and the time the writer spent writing and
    /// syncing (off the caller's thread).
    pub fn finish(mut self) -> io::Result<(Vec<RunRow>, WriteTime)> {
        let written = self.write_time_after_drain()?;
        write_runs_sorted(&self.path, &self.rows)?;
        Ok((std::mem::take(&mut self.rows), written))
    }

    fn write_time_after_drain(&mut self) -> io::Result<WriteTime> {
        let Some(w) = self.writer.take() else { return Ok(WriteTime::default()) };
        let state = Arc::clone(&w.state);
        w.drain()?;
        let ns = |a: &AtomicU64| Duration::from_nanos(a.load(Ordering::Relaxed));
        Ok(WriteTime { wall: ns(&state.busy_ns), cpu: ns(&state.cpu_ns) })
    }
}

/// A journal dropped without [`Journal::finish`] (the run stopped on an
/// error or a signal) still writes every job handed to it.
impl Drop for Journal {
    fn drop(&mut self) {
        if let Some(w) = self.writer.take() {
            let _ = w.drain();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hapf_proto::job::*;

    fn rows_for(job: &Job) -> JobResult {
        crate::service::scheduler::given_up(job, Status::Ok, "")
    }

    fn job(id: &str) -> Job {
        hapf_proto::fixtures::unit_square_job(id, &format!("c{id}"), vec![Method::RrtStar, Method::Optimal])
    }

    #[test]
    fn resume_keeps_complete_jobs_and_drops_a_torn_tail() {
        let dir = std::env::temp_dir().join(format!("hapf-journal-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let jobs = vec![job("a"), job("b"), job("c")];
        let mut j = Journal::open(&dir, &jobs, Kept::of_jobs(&jobs), false).unwrap();
        j.record(rows_for(&jobs[0])).unwrap();
        j.record(rows_for(&jobs[1])).unwrap();
        drop(j);
        // A crash mid-write of job c: half its rows, the last one torn.
        let path = dir.join("runs.csv");
        let mut text = std::fs::read(&path).unwrap();
        let c = records_bytes(&rows_for(&jobs[2]).rows).unwrap();
        text.extend_from_slice(&c[..c.len() / 2 + 3]);
        std::fs::write(&path, &text).unwrap();

        let j = Journal::open(&dir, &jobs, Kept::of_jobs(&jobs), true).unwrap();
        assert!(j.is_done("a") && j.is_done("b") && !j.is_done("c"));
        assert_eq!(j.rows().len(), 8);
        let back = read_runs(&path, false).expect("the torn tail is gone from the file");
        assert_eq!(back.len(), 8);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn only_the_kept_jobs_map_picture_is_written_and_it_reads_back_equal() {
        let dir = std::env::temp_dir().join(format!("hapf-journal-map-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let jobs: Vec<Job> = ["0b", "0a"].iter().map(|id| hapf_proto::fixtures::unit_square_job(id, "c", vec![Method::Harmonic])).collect();
        let pic = |q: f64| MapPicture { lines: vec![(true, vec![[0.1, 0.2, q, -0.5], [0.1, 0.3, 0.25, 1e-9]]), (false, vec![[0.5, 0.5, 0.0, 0.0], [0.6, 0.5, -0.1, 0.0]])], punctures: vec![[0.3, -0.2]] };
        let mut j = Journal::open(&dir, &jobs, Kept::of_jobs(&jobs), false).unwrap();
        for (job, q) in jobs.iter().zip([0.7, 0.3]) {
            let mut r = rows_for(job);
            r.map = Some(pic(q));
            j.record(r).unwrap();
        }
        j.finish().unwrap();
        // "0a" is the lowest id, so its picture (q = 0.3) is the one on disk.
        assert_eq!(hapf_report::output::read_map_picture(&dir).unwrap(), Some(pic(0.3)));
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(hapf_report::output::read_map_picture(&dir).unwrap(), None, "a folder without the picture has none");
    }

    #[test]
    fn a_job_whose_side_files_fail_has_no_rows_and_the_error_is_returned() {
        let dir = std::env::temp_dir().join(format!("hapf-journal-fail-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let jobs = vec![job("a"), job("b")];
        let mut j = Journal::open(&dir, &jobs, Kept::of_jobs(&jobs), false).unwrap();
        j.record(rows_for(&jobs[0])).unwrap();
        // A file where the anytime folder should be: job b's side files cannot be written.
        std::fs::write(dir.join("anytime"), b"").unwrap();
        let mut b = rows_for(&jobs[1]);
        b.anytime.push(Anytime { start_index: 0, checkpoints: vec![(1, 0.1, 2.0)], tree: vec![] });
        let _ = j.record(b);
        assert!(j.finish().is_err(), "the failed write reaches the caller");
        let back = read_runs(&dir.join("runs.csv"), false).unwrap();
        assert_eq!(back.len(), 4, "job a's rows only");
        assert!(back.iter().all(|r| r.job == "a"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
