//! The runs.csv journal and resume.
//!
//! While `run` works, DIR/runs.csv is an append-only journal:
//! 1. a finished job's side files are written first (each atomically), then
//! 2. all of its rows are appended in one write, flushed and fsynced.
//!
//! Only the RRT* trees that a plot draws are written ([`KeptTrees`], decided
//! from the whole sweep's jobs); every other side file is.
//!
//! So a crash (even kill -9 of the coordinator) loses at most the jobs in
//! flight, and a row never points at a missing side file. The last line may
//! be torn by a crash mid-write; `--resume` drops it (read with
//! `tolerate_torn_tail`), also drops the rows of any job that is not
//! complete (a job is done iff every one of its expected rows, one per
//! (method, start), is present), rewrites the journal without them, and
//! runs only the jobs that are not done. At the end the journal is
//! rewritten sorted ([`crate::output::write_runs_sorted`]), so the final
//! file does not depend on the order in which jobs finished, and is
//! byte-identical to `plan`'s apart from the timing columns.

use crate::expand::expected_rows;
use crate::output::{read_runs, run_record, write_runs_sorted, write_side_files_keeping};
use crate::plots::KeptTrees;
use hapf_proto::job::{Job, JobResult, RunRow};
use hapf_proto::InputError;
use std::collections::{BTreeSet, HashMap, HashSet};
use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// The journal of one output folder.
pub struct Journal {
    dir: PathBuf,
    path: PathBuf,
    file: File,
    rows: Vec<RunRow>,
    done: HashSet<String>,
    trees: KeptTrees,
}

/// The rows as CSV records (no header).
fn records_bytes(rows: &[RunRow]) -> io::Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
    for r in rows {
        w.write_record(run_record(r))?;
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

/// Why a journal could not be opened: an earlier runs.csv that is not one
/// (bad input, exit 2), or a failure to write (exit 1, with the path).
#[derive(Debug)]
pub enum OpenError {
    Input(InputError),
    Io(String),
}

impl From<InputError> for OpenError {
    fn from(e: InputError) -> Self {
        OpenError::Input(e)
    }
}

impl Journal {
    /// Opens DIR/runs.csv for `jobs`. Without `resume` it starts a new
    /// journal (just the header); with `resume` it recovers the existing
    /// one as described in the module doc. `trees`: the RRT* trees to keep
    /// (of the whole sweep, when `jobs` are a shard's).
    pub fn open(dir: &Path, jobs: &[Job], trees: KeptTrees, resume: bool) -> Result<Journal, OpenError> {
        let path = dir.join("runs.csv");
        let name = path.display().to_string();
        let io_err = |e: io::Error| OpenError::Io(format!("{name}: cannot write the journal: {e}"));
        let (rows, done) = if resume && path.exists() {
            complete_jobs(read_runs(&path, true)?, jobs)
        } else {
            (Vec::new(), HashSet::new())
        };
        // Rewriting (sorted, atomically) both drops a torn tail and starts a fresh journal.
        write_runs_sorted(&path, &rows).map_err(io_err)?;
        let file = OpenOptions::new().append(true).open(&path).map_err(io_err)?;
        Ok(Journal { dir: dir.to_path_buf(), path, file, rows, done, trees })
    }

    /// Whether job `id` is already in the journal.
    pub fn is_done(&self, id: &str) -> bool {
        self.done.contains(id)
    }

    /// Jobs already done when the journal was opened, plus those recorded since.
    pub fn done_count(&self) -> usize {
        self.done.len()
    }

    /// All rows so far.
    pub fn rows(&self) -> &[RunRow] {
        &self.rows
    }

    /// Journals one finished job: side files (its trees only where kept),
    /// then its rows, fsynced.
    pub fn record(&mut self, res: &JobResult) -> io::Result<()> {
        write_side_files_keeping(&self.dir, res, |s| self.trees.keeps(&res.job, s))?;
        let bytes = records_bytes(&res.rows)?;
        self.file.write_all(&bytes)?;
        self.file.flush()?;
        self.file.sync_data()?;
        self.rows.extend(res.rows.iter().cloned());
        self.done.insert(res.job.clone());
        Ok(())
    }

    /// Rewrites the journal sorted: the final runs.csv.
    pub fn finish(self) -> io::Result<Vec<RunRow>> {
        drop(self.file);
        write_runs_sorted(&self.path, &self.rows)?;
        Ok(self.rows)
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
        let mut j = Journal::open(&dir, &jobs, KeptTrees::of_jobs(&jobs), false).unwrap();
        j.record(&rows_for(&jobs[0])).unwrap();
        j.record(&rows_for(&jobs[1])).unwrap();
        drop(j);
        // A crash mid-write of job c: half its rows, the last one torn.
        let path = dir.join("runs.csv");
        let mut text = std::fs::read(&path).unwrap();
        let c = records_bytes(&rows_for(&jobs[2]).rows).unwrap();
        text.extend_from_slice(&c[..c.len() / 2 + 3]);
        std::fs::write(&path, &text).unwrap();

        let j = Journal::open(&dir, &jobs, KeptTrees::of_jobs(&jobs), true).unwrap();
        assert!(j.is_done("a") && j.is_done("b") && !j.is_done("c"));
        assert_eq!(j.rows().len(), 8);
        let back = read_runs(&path, false).expect("the torn tail is gone from the file");
        assert_eq!(back.len(), 8);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
