//! A sweep being run into its output folder: the start and finish steps
//! that `plan` and `run` share, in one place, so the two cannot drift.
//!
//! Start ([`SweepDir::open`]), in this order, so that a refused sweep
//! changes nothing on disk (bad input, exit 2):
//! 1. load the sweep file and its workspace (and their texts, to copy);
//! 2. expand it into jobs; decide what the journal keeps ([`Kept`]) from
//!    the whole sweep's jobs; keep the shard's jobs;
//! 3. refuse jobs that would not fit in `[service].max_job_memory`;
//! 4. check the output folder (empty, or `--resume` of the same sweep and
//!    shard); then start it (shard.txt, the input copies) and open the
//!    journal, which with `--resume` recovers the jobs already done.
//!
//! Finish ([`SweepDir::finish`]): wait for the journal, rewrite runs.csv
//! sorted, mark the shard complete, and write summary.csv, report.md and
//! the plots from the folder alone.

use crate::expand::expand;
use crate::journal::{Journal, WriteTime};
use hapf_report::kept::Kept;
use hapf_report::output::{load_with_texts, prepare_out_dir};
use crate::shard::{in_shard, read_shard_file, start_folder, write_shard_file};
use hapf_proto::job::{Job, RunRow};
use hapf_proto::sweep::Sweep;
use hapf_proto::{Error, InputError};
use std::path::{Path, PathBuf};

/// An output folder with its sweep, its jobs and its open journal.
pub struct SweepDir {
    pub sweep: Sweep,
    /// This run's jobs (the shard's, when sharded), in expansion order.
    pub jobs: Vec<Job>,
    pub journal: Journal,
    pub out: PathBuf,
    pub shard: Option<(u32, u32)>,
}

/// What [`SweepDir::finish`] leaves: the final rows of runs.csv, and the
/// time the journal's writer spent.
pub struct Finished {
    pub rows: Vec<RunRow>,
    pub written: WriteTime,
}

impl SweepDir {
    /// The start steps (module doc) for `sweep_path` into `out`, continuing
    /// the sweep there with `resume`, for shard `(i, n)` or all jobs.
    pub fn open(sweep_path: &Path, out: &Path, resume: bool, shard: Option<(u32, u32)>) -> Result<SweepDir, Error> {
        let (sweep, sweep_text, ws_text) = load_with_texts(sweep_path)?;
        let sweep_jobs = expand(&sweep).map_err(Error::Runtime)?;
        // Trees and the map are chosen among the whole sweep's jobs, so that
        // the shards of a merge keep exactly what the merged report draws.
        let kept = Kept::of_jobs(&sweep_jobs);
        let jobs: Vec<Job> = sweep_jobs.into_iter().filter(|j| shard.is_none_or(|(i, n)| in_shard(&j.id, i, n))).collect();
        hapf_proto::resources::check_sweep(&sweep.file, sweep.service.max_job_memory, &jobs)?;
        prepare_out_dir(out, resume)?;
        if !(resume && check_resumable(out, &sweep_text, &ws_text, shard)?) {
            start_folder(out, shard, &sweep_text, &ws_text).map_err(Error::runtime(out.display()))?;
        }
        let journal = Journal::open(out, &jobs, kept, resume)?;
        Ok(SweepDir { sweep, jobs, journal, out: out.to_path_buf(), shard })
    }

    /// The jobs not in the journal yet, in expansion order.
    pub fn todo(&self) -> Vec<Job> {
        self.jobs.iter().filter(|j| !self.journal.is_done(&j.id)).cloned().collect()
    }

    /// The finish steps (module doc); `detail`: the configurations to
    /// detail in report.md (`--detail`).
    pub fn finish(self, detail: &[String]) -> Result<Finished, Error> {
        let SweepDir { journal, out, shard, .. } = self;
        let (rows, written) = journal.finish().map_err(Error::runtime(out.join("runs.csv").display()))?;
        write_shard_file(&out, shard, true).map_err(Error::runtime(out.display()))?;
        hapf_report::report::write_reports_with(&out, detail).map_err(Error::runtime("writing the reports"))?;
        Ok(Finished { rows, written })
    }
}

/// With `--resume`, DIR must hold the same sweep (and shard) it was started
/// with. False when DIR holds no sweep yet (its run never started).
fn check_resumable(dir: &Path, sweep_text: &str, ws_text: &str, shard: Option<(u32, u32)>) -> Result<bool, InputError> {
    let name = dir.display().to_string();
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).ok();
    let Some(old_sweep) = read("sweep.toml") else { return Ok(false) };
    if old_sweep != sweep_text || read("workspace.toml").as_deref() != Some(ws_text) {
        return Err(InputError::new(
            &name,
            "--resume",
            "holds a different sweep (its sweep.toml or workspace.toml differ from the files given); resume with the same sweep file, or choose another folder",
        ));
    }
    let old_shard = read_shard_file(dir)?.map(|s| s.spec);
    if old_shard != shard {
        let show = |s: Option<(u32, u32)>| s.map_or("no shard".to_string(), |(i, n)| format!("shard {i}/{n}"));
        return Err(InputError::new(&name, "--shard", format!("this folder ran {}, not {}", show(old_shard), show(shard))));
    }
    Ok(true)
}
