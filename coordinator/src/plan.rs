//! `coordinator plan`: every job of a sweep in this one process, with rayon
//! across jobs and no IPC. It is the reference that `run` must reproduce
//! row for row (timings aside), and the easy path for debugging a method.

use crate::expand::expand;
use crate::output::{copy_inputs, prepare_out_dir, write_runs_sorted, write_side_files};
use hapf_proto::sweep::Sweep;
use hapf_proto::InputError;
use rayon::prelude::*;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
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

/// Loads a sweep and the text of its files, for copying into DIR.
pub fn load_with_texts(path: &Path) -> Result<(Sweep, String, String), InputError> {
    let sweep = Sweep::load(path)?;
    let sweep_text = std::fs::read_to_string(path)
        .map_err(|e| InputError::new(path.display().to_string(), "", format!("cannot read: {e}")))?;
    let ws_text = std::fs::read_to_string(&sweep.workspace_file)
        .map_err(|e| InputError::new(sweep.workspace_file.display().to_string(), "", format!("cannot read: {e}")))?;
    Ok((sweep, sweep_text, ws_text))
}

/// Runs a sweep in-process into `out`. Returns the number of rows written.
/// `detail`: configurations to detail in report.md (`--detail`).
pub fn plan(sweep_path: &Path, out: &Path, detail: &[String]) -> Result<usize, PlanError> {
    let (sweep, sweep_text, ws_text) = load_with_texts(sweep_path)?;
    prepare_out_dir(out, false)?;
    let io = |e: std::io::Error| PlanError::Io(format!("{}: {e}", out.display()));
    copy_inputs(out, &sweep_text, &ws_text).map_err(io)?;
    let jobs = expand(&sweep).map_err(PlanError::Io)?;
    let t0 = Instant::now();
    let done = AtomicUsize::new(0);
    let n = jobs.len();
    eprintln!("hapf plan: {} jobs from {}", n, sweep_path.display());
    let results: Vec<_> = jobs
        .par_iter()
        .map(|job| {
            let r = hapf_worker::run_job::run_job(job);
            let k = done.fetch_add(1, Ordering::Relaxed) + 1;
            eprintln!("hapf plan: [{k}/{n}] {} ({}) done after {:.1} s", job.config, job.id, t0.elapsed().as_secs_f64());
            r
        })
        .collect();
    let mut rows = Vec::new();
    for r in &results {
        write_side_files(out, r).map_err(io)?;
        rows.extend(r.rows.iter().cloned());
    }
    write_runs_sorted(&out.join("runs.csv"), &rows).map_err(io)?;
    crate::report::write_reports_with(out, detail)?;
    let failed = rows.iter().filter(|r| r.status != hapf_proto::job::Status::Ok).count();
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
