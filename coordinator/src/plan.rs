//! `coordinator plan`: every job of a sweep in this one process, with rayon
//! across jobs and no IPC. It is the reference that `run` must reproduce
//! row for row (timings aside), and the easy path for debugging a method.
//!
//! Like `run`, it refuses a sweep whose jobs would not fit in
//! `[service].max_job_memory` before anything is written
//! ([`hapf_proto::resources::check_sweep`]), and it journals: every finished
//! job's side files and rows are in runs.csv as soon as it completes (the
//! same [`Journal`] `run` uses), so a plan that is killed keeps its finished
//! jobs and `--resume` runs only the rest. A job that panics becomes
//! `failed` rows with the panic's message, and the sweep goes on.

use crate::expand::expand;
use crate::journal::Journal;
use crate::output::{copy_inputs, prepare_out_dir};
use crate::plots::KeptTrees;
use crate::service::check_resumable;
use hapf_proto::job::{Job, Status};
use hapf_proto::InputError;
use rayon::prelude::*;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Why `plan` stopped: bad input (exit 2) or a failure writing results (exit 1).
#[derive(Debug)]
pub enum PlanError {
    Input(InputError),
    Io(String),
}

impl From<InputError> for PlanError {
    fn from(e: InputError) -> Self {
        PlanError::Input(e)
    }
}

/// Bad input stays exit 2, a failed write is exit 1.
impl From<crate::report::ReportError> for PlanError {
    fn from(e: crate::report::ReportError) -> Self {
        match e {
            crate::report::ReportError::Input(i) => PlanError::Input(i),
            io => PlanError::Io(io.to_string()),
        }
    }
}

impl From<crate::journal::OpenError> for PlanError {
    fn from(e: crate::journal::OpenError) -> Self {
        match e {
            crate::journal::OpenError::Input(e) => PlanError::Input(e),
            crate::journal::OpenError::Io(m) => PlanError::Io(m),
        }
    }
}

/// Runs a sweep in-process into `out` (continuing the sweep already there
/// with `resume`). Returns the number of rows in runs.csv.
/// `detail`: configurations to detail in report.md (`--detail`).
pub fn plan(sweep_path: &Path, out: &Path, resume: bool, detail: &[String]) -> Result<usize, PlanError> {
    let (sweep, sweep_text, ws_text) = crate::output::load_with_texts(sweep_path)?;
    let jobs = expand(&sweep).map_err(PlanError::Io)?;
    hapf_proto::resources::check_sweep(&sweep.file, sweep.service.max_job_memory, &jobs)?;
    prepare_out_dir(out, resume)?;
    let io = |e: std::io::Error| PlanError::Io(format!("{}: {e}", out.display()));
    if !(resume && check_resumable(out, &sweep_text, &ws_text, None)?) {
        copy_inputs(out, &sweep_text, &ws_text).map_err(io)?;
    }
    let journal = Journal::open(out, &jobs, KeptTrees::of_jobs(&jobs), resume)?;
    let open: Vec<&Job> = jobs.iter().filter(|j| !journal.is_done(&j.id)).collect();
    // The longest first, as `run` hands them out (rows do not depend on it).
    let todo: Vec<&Job> = hapf_proto::resources::longest_first(&open).into_iter().map(|i| open[i]).collect();
    let t0 = Instant::now();
    let n = jobs.len();
    let done = AtomicUsize::new(n - todo.len());
    eprintln!("hapf plan: {} jobs from {} ({} already done)", n, sweep_path.display(), n - todo.len());
    let journal = Mutex::new(journal);
    todo.par_iter().with_max_len(1).try_for_each(|job| {
        let r = hapf_worker::run_job::run_job_guarded(job);
        // A poisoned lock means another job's journal write panicked; the
        // journal itself is still consistent (each record is one write).
        let mut j = journal.lock().unwrap_or_else(|e| e.into_inner());
        j.record(r).map_err(io)?;
        let k = done.fetch_add(1, Ordering::Relaxed) + 1;
        eprintln!("hapf plan: [{k}/{n}] {} ({}) done after {:.1} s", job.config, job.id, t0.elapsed().as_secs_f64());
        Ok::<(), PlanError>(())
    })?;
    let journal = journal.into_inner().unwrap_or_else(|e| e.into_inner());
    let (rows, _) = journal.finish().map_err(io)?;
    crate::report::write_reports_with(out, detail)?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use hapf_proto::job::Method;
    use hapf_proto::job::JobResult;
    use hapf_worker::run_job::guarded;

    #[test]
    fn a_panicking_job_becomes_failed_rows_with_the_panic_message() {
        let job = hapf_proto::fixtures::unit_square_job("p", "c", vec![Method::RrtStar, Method::Optimal]);
        let r = guarded(&job, || panic!("index out of bounds: {}", 7));
        assert_eq!(r.job, "p");
        assert_eq!(r.rows.len(), crate::expand::expected_rows(&job));
        assert!(r.rows.iter().all(|r| r.status == Status::Failed && r.reason == "the job panicked: index out of bounds: 7"), "{:?}", r.rows);
        let ok = guarded(&job, || JobResult::new("p"));
        assert!(ok.rows.is_empty(), "a job that returns is passed through");
    }
}
