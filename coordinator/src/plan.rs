//! `coordinator plan`: every job of a sweep in this one process, with rayon
//! across jobs and no IPC. It is the reference that `run` must reproduce
//! row for row (timings aside), and the easy path for debugging a method.
//!
//! Like `run`, it refuses a sweep whose jobs would not fit in
//! `[service].max_job_memory` before anything is written
//! ([`hapf_proto::resources::check_sweep`]), and it journals: every finished
//! job's side files and rows are in runs.csv as soon as it completes (the
//! same [`crate::journal::Journal`] `run` uses, opened and finished by the
//! same steps, [`SweepDir`]), so a plan that is killed keeps its finished
//! jobs and `--resume` runs only the rest. A job that panics becomes
//! `failed` rows with the panic's message ([`JobRunner`]), and the sweep
//! goes on.

use crate::sweep_dir::SweepDir;
use hapf_proto::job::{Job, JobResult, Status};
use hapf_proto::Error;
use rayon::prelude::*;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Runs one job to its result, a panic turned into failed rows: the
/// worker crate's `run_job_guarded`, passed in by the root binary
/// (`coordinator/main.rs`), since the coordinator crate does not depend on
/// the worker crate (issue 18). The worker process calls the same function.
pub type JobRunner = fn(&Job) -> JobResult;

/// Runs a sweep in-process into `out` with `run_job` (continuing the sweep
/// already there with `resume`). Returns the number of rows in runs.csv.
/// `detail`: configurations to detail in report.md (`--detail`).
pub fn plan(sweep_path: &Path, out: &Path, resume: bool, detail: &[String], run_job: JobRunner) -> Result<usize, Error> {
    let mut dir = SweepDir::open(sweep_path, out, resume, None)?;
    let open = dir.todo();
    // The longest first, as `run` hands them out (rows do not depend on it).
    let todo: Vec<&Job> = hapf_proto::resources::longest_first(&open).into_iter().map(|i| &open[i]).collect();
    let t0 = Instant::now();
    let n = dir.jobs.len();
    let done = AtomicUsize::new(n - todo.len());
    eprintln!("hapf plan: {} jobs from {} ({} already done)", n, sweep_path.display(), n - todo.len());
    let journal = Mutex::new(&mut dir.journal);
    todo.par_iter().with_max_len(1).try_for_each(|job| {
        let r = run_job(job);
        // A poisoned lock means another job's journal write panicked; the
        // journal itself is still consistent (each record is one write).
        let mut j = journal.lock().unwrap_or_else(|e| e.into_inner());
        j.record(r).map_err(Error::runtime(out.display()))?;
        let k = done.fetch_add(1, Ordering::Relaxed) + 1;
        eprintln!("hapf plan: [{k}/{n}] {} ({}) done after {:.1} s", job.config, job.id, t0.elapsed().as_secs_f64());
        Ok::<(), Error>(())
    })?;
    drop(journal);
    let rows = dir.finish(detail)?.rows;
    let failed = rows.iter().filter(|r| r.status != Status::Ok).count();
    eprintln!(
        "hapf plan: {} jobs, {} rows ({} not ok) in {:.1} s -> {}",
        n,
        rows.len(),
        failed,
        t0.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(rows.len())
}
