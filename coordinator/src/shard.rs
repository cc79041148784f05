//! Shards and merge: how a sweep outgrows one machine.
//!
//! `run --shard I/N` runs only the jobs whose stable id falls in shard I:
//! `u64(id, hex) mod N == I` ([`in_shard`]). Ids are content hashes, so a
//! job lands in the same shard on every machine. The shard folder records
//! its spec in `DIR/shard.txt`: the line `I/N` when the run starts, and
//! `I/N complete` once its runs.csv is final.
//!
//! `merge DIR... --out OUT` refuses (exit 2, OUT untouched):
//! - a folder without shard.txt, or whose shard is not complete;
//! - shards of different sizes N, the same shard twice, or an incomplete
//!   set (every I in 0..N must be present: a partial merge would silently
//!   report on part of a sweep);
//! - shards of different sweeps (sweep.toml or workspace.toml differ);
//! - the same job id in two shards.
//!
//! It copies sweep.toml, workspace.toml and every side file, writes
//! runs.csv sorted, and writes the reports, so OUT looks like the folder
//! of one unsharded run (plus the hidden marker [`MERGE_MARKER`]).
//!
//! A merge never leaves a half-written OUT: it writes into a staging
//! folder beside OUT (`.<name>.merging`) and renames it to OUT at the end.
//! A merge that was killed leaves only the staging folder, which the next
//! merge removes, so a requeued merge job succeeds. OUT may already exist
//! when it is empty or an earlier merge of the same sweep (it has the
//! marker and the same sweep.toml and workspace.toml): that folder is then
//! replaced, so running a merge again gives the same folder. Anything
//! else in OUT is refused, untouched. One merge at a time per OUT.

use hapf_report::output::{copy_inputs, prepare_out_dir, read_runs, write_atomic, write_runs_sorted};
use hapf_proto::job::RunRow;
use hapf_proto::{Error, InputError};
use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// The shard file of a folder.
pub const SHARD_FILE: &str = "shard.txt";

/// The hidden file that marks a folder as the output of `merge`; it lists
/// the shard folders, one a line.
pub const MERGE_MARKER: &str = ".hapf-merge";

/// Parses `I/N` with 0 <= I < N.
pub fn parse_shard(s: &str) -> Result<(u32, u32), String> {
    let (i, n) = s.trim().split_once('/').ok_or_else(|| format!("`{s}` is not a shard spec I/N (e.g. 0/4)"))?;
    let num = |x: &str| x.trim().parse::<u32>().map_err(|_| format!("`{s}`: `{x}` is not a whole number"));
    let (i, n) = (num(i)?, num(n)?);
    if n == 0 {
        return Err(format!("`{s}`: N must be at least 1"));
    }
    if i >= n {
        return Err(format!("`{s}`: I must be below N (shards are numbered 0 to {})", n - 1));
    }
    Ok((i, n))
}

/// Whether job `job_id` (16 hex digits) belongs to shard `i` of `n`.
/// An id that is not hex is hashed instead, so every job has one shard.
pub fn in_shard(job_id: &str, i: u32, n: u32) -> bool {
    let h = u64::from_str_radix(job_id, 16).unwrap_or_else(|_| hapf_proto::job::fnv1a64(job_id.as_bytes()));
    n > 0 && h % u64::from(n) == u64::from(i)
}

/// What a folder's shard.txt says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShardFile {
    pub spec: (u32, u32),
    pub complete: bool,
}

/// Writes DIR/shard.txt for a sharded run (nothing for an unsharded one).
pub fn write_shard_file(dir: &Path, shard: Option<(u32, u32)>, complete: bool) -> io::Result<()> {
    let Some((i, n)) = shard else { return Ok(()) };
    let text = if complete { format!("{i}/{n} complete\n") } else { format!("{i}/{n}\n") };
    write_atomic(&dir.join(SHARD_FILE), text.as_bytes())
}

/// Starts a run's folder: shard.txt (for a sharded run), then the input
/// copies ([`copy_inputs`], sweep.toml last), each atomically. The order
/// matters to `run --resume`: a folder without sweep.toml is one whose run
/// never started, and one with sweep.toml is checked against its shard.txt;
/// so whenever sweep.toml exists, shard.txt already does, and a task killed
/// at any point of this function is resumed rather than refused.
pub fn start_folder(dir: &Path, shard: Option<(u32, u32)>, sweep_text: &str, workspace_text: &str) -> io::Result<()> {
    write_shard_file(dir, shard, false)?;
    copy_inputs(dir, sweep_text, workspace_text)
}

/// Reads DIR/shard.txt; None when the folder is not a shard.
pub fn read_shard_file(dir: &Path) -> Result<Option<ShardFile>, InputError> {
    let path = dir.join(SHARD_FILE);
    let Ok(text) = fs::read_to_string(&path) else { return Ok(None) };
    let name = path.display().to_string();
    let mut words = text.split_whitespace();
    let spec = parse_shard(words.next().unwrap_or("")).map_err(|e| InputError::new(&name, "", e))?;
    Ok(Some(ShardFile { spec, complete: words.next() == Some("complete") }))
}

/// What a merge did.
#[derive(Debug, Clone, PartialEq)]
pub struct MergeSummary {
    pub shards: usize,
    pub jobs: usize,
    pub rows: usize,
    pub out: PathBuf,
}

/// Files of a shard folder that merge rewrites rather than copies.
fn is_derived(rel: &Path) -> bool {
    let first = rel.components().next().map(|c| c.as_os_str().to_string_lossy().to_string()).unwrap_or_default();
    matches!(first.as_str(), "runs.csv" | "summary.csv" | "report.md" | "plots" | SHARD_FILE) || first.starts_with('.')
}

fn files_under(root: &Path, dir: &Path, out: &mut Vec<PathBuf>) -> io::Result<()> {
    for e in fs::read_dir(dir)? {
        let e = e?;
        let p = e.path();
        if e.file_type()?.is_dir() {
            files_under(root, &p, out)?;
        } else if let Ok(rel) = p.strip_prefix(root) {
            out.push(rel.to_path_buf());
        }
    }
    Ok(())
}

/// Checks that `dirs` are the complete, disjoint shards of one sweep, and
/// returns their rows.
fn checked_shards(dirs: &[PathBuf]) -> Result<Vec<RunRow>, InputError> {
    let first = dirs.first().ok_or_else(|| InputError::new("merge", "", "needs at least one shard folder"))?;
    for d in dirs {
        if !d.is_dir() {
            let what = if d.exists() { "is not a folder" } else { "does not exist" };
            return Err(InputError::new(d.display().to_string(), "", format!("{what}: a merge takes the output folders of `run --shard I/N`")));
        }
    }
    let text = |d: &Path, f: &str| {
        fs::read_to_string(d.join(f))
            .map_err(|e| InputError::new(d.join(f).display().to_string(), "", format!("cannot read ({e}); is this a hapf output folder?")))
    };
    let (sweep0, ws0) = (text(first, "sweep.toml")?, text(first, "workspace.toml")?);
    let mut seen: BTreeMap<u32, &Path> = BTreeMap::new();
    let mut n0 = None;
    let mut owner: BTreeMap<String, &Path> = BTreeMap::new();
    let mut rows = Vec::new();
    for d in dirs {
        let name = d.display().to_string();
        let shard = read_shard_file(d)?
            .ok_or_else(|| InputError::new(&name, SHARD_FILE, "is missing: this folder is not the output of `run --shard I/N`"))?;
        let (i, n) = shard.spec;
        if !shard.complete {
            return Err(InputError::new(&name, SHARD_FILE, format!("shard {i}/{n} did not finish; complete it with `run --resume --shard {i}/{n}` first")));
        }
        if *n0.get_or_insert(n) != n {
            return Err(InputError::new(&name, SHARD_FILE, format!("is a shard of {n}, the others of {}", n0.unwrap_or(n))));
        }
        if let Some(other) = seen.insert(i, d) {
            return Err(InputError::new(&name, SHARD_FILE, format!("shard {i}/{n} is also {}", other.display())));
        }
        if text(d, "sweep.toml")? != sweep0 || text(d, "workspace.toml")? != ws0 {
            return Err(InputError::new(&name, "sweep.toml", format!("differs from {}: these shards are of different sweeps", first.display())));
        }
        let shard_rows = read_runs(&d.join("runs.csv"), false)?;
        let ids: BTreeSet<String> = shard_rows.iter().map(|r| r.job.clone()).collect();
        for id in ids {
            if let Some(other) = owner.insert(id.clone(), d) {
                return Err(InputError::new(&name, "runs.csv", format!("job {id} is also in {}: overlapping shards", other.display())));
            }
        }
        rows.extend(shard_rows);
    }
    let n = n0.unwrap_or(1);
    let missing: Vec<String> = (0..n).filter(|i| !seen.contains_key(i)).map(|i| format!("{i}/{n}")).collect();
    if !missing.is_empty() {
        return Err(InputError::new("merge", "", format!("shards {} are missing; a merge needs all {n}", missing.join(", "))));
    }
    Ok(rows)
}

/// A folder beside `out` named `.<out's name>.<what>`.
fn beside(out: &Path, what: &str) -> PathBuf {
    let name = out.file_name().map_or_else(|| "merge".to_string(), |n| n.to_string_lossy().to_string());
    out.with_file_name(format!(".{name}.{what}"))
}

/// Checks that `out` may receive this merge: absent, empty, or an earlier
/// merge of the same sweep (see the module doc). Returns whether it exists
/// with files (and must be replaced).
fn check_merge_target(out: &Path, first_shard: &Path) -> Result<bool, InputError> {
    let name = out.display().to_string();
    if !out.exists() {
        return Ok(false);
    }
    if !out.is_dir() {
        return Err(InputError::new(&name, "--out", "exists and is not a folder (nothing was changed)"));
    }
    if fs::read_dir(out).map(|mut d| d.next().is_none()).unwrap_or(false) {
        return Ok(false);
    }
    let same = |f: &str| fs::read(out.join(f)).ok().is_some_and(|a| fs::read(first_shard.join(f)).ok().is_some_and(|b| a == b));
    if out.join(MERGE_MARKER).is_file() && same("sweep.toml") && same("workspace.toml") {
        return Ok(true);
    }
    Err(InputError::new(
        &name,
        "--out",
        "already holds files that are not an earlier merge of this sweep; choose an empty or new folder, or remove it (nothing was changed)",
    ))
}

/// Removes a folder left by an earlier, interrupted merge (absent is fine).
fn remove_leftover(dir: &Path) -> io::Result<()> {
    match fs::remove_dir_all(dir) {
        Err(e) if e.kind() != io::ErrorKind::NotFound => Err(e),
        _ => Ok(()),
    }
}

/// Merges shard folders into `out` (see the module doc).
pub fn merge(dirs: &[PathBuf], out: &Path, detail: &[String]) -> Result<MergeSummary, Error> {
    let rows = checked_shards(dirs)?;
    let replace = check_merge_target(out, &dirs[0])?;
    let io = |p: &Path, error: io::Error| Error::write(p, error);
    let (staging, old) = (beside(out, "merging"), beside(out, "replaced"));
    for d in [&staging, &old] {
        remove_leftover(d).map_err(|e| io(d, e))?;
    }
    prepare_out_dir(&staging, false)?;
    for (k, d) in dirs.iter().enumerate() {
        let mut files = Vec::new();
        files_under(d, d, &mut files).map_err(|e| io(d, e))?;
        for rel in files.iter().filter(|r| !is_derived(r)) {
            let is_input = rel == Path::new("sweep.toml") || rel == Path::new("workspace.toml");
            if is_input && k > 0 {
                continue;
            }
            let bytes = fs::read(d.join(rel)).map_err(|e| io(&d.join(rel), e))?;
            write_atomic(&staging.join(rel), &bytes).map_err(|e| io(&staging.join(rel), e))?;
        }
    }
    write_runs_sorted(&staging.join("runs.csv"), &rows).map_err(|e| io(&staging.join("runs.csv"), e))?;
    hapf_report::report::write_reports_with(&staging, detail)?;
    let listing: String = dirs.iter().map(|d| format!("{}\n", d.display())).collect();
    write_atomic(&staging.join(MERGE_MARKER), listing.as_bytes()).map_err(|e| io(&staging, e))?;
    // The earlier merge is moved aside, not removed, until the new one is in place.
    if replace {
        fs::rename(out, &old).map_err(|e| io(out, e))?;
    }
    fs::rename(&staging, out).map_err(|e| io(out, e))?;
    if replace {
        remove_leftover(&old).map_err(|e| io(&old, e))?;
    }
    let jobs = rows.iter().map(|r| r.job.as_str()).collect::<BTreeSet<_>>().len();
    eprintln!("hapf merge: {} shards, {jobs} jobs, {} rows -> {}", dirs.len(), rows.len(), out.display());
    Ok(MergeSummary { shards: dirs.len(), jobs, rows: rows.len(), out: out.to_path_buf() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_specs_parse_and_reject() {
        assert_eq!(parse_shard("0/2"), Ok((0, 2)));
        assert_eq!(parse_shard(" 3/4 "), Ok((3, 4)));
        for bad in ["3/2", "2/2", "0/0", "1", "a/b", "-1/2", "1/2/3", ""] {
            assert!(parse_shard(bad).is_err(), "{bad} accepted");
        }
    }

    #[test]
    fn every_id_is_in_exactly_one_shard() {
        for k in 0..200u64 {
            let id = format!("{:016x}", hapf_proto::job::fnv1a64(&k.to_le_bytes()));
            for n in 1..6 {
                assert_eq!((0..n).filter(|&i| in_shard(&id, i, n)).count(), 1);
            }
        }
        assert_eq!((0..3).filter(|&i| in_shard("not-hex", i, 3)).count(), 1);
    }

    #[test]
    fn shard_file_round_trips() {
        let dir = std::env::temp_dir().join(format!("hapf-shard-test-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        write_shard_file(&dir, Some((1, 3)), false).unwrap();
        assert_eq!(read_shard_file(&dir).unwrap(), Some(ShardFile { spec: (1, 3), complete: false }));
        write_shard_file(&dir, Some((1, 3)), true).unwrap();
        assert_eq!(read_shard_file(&dir).unwrap(), Some(ShardFile { spec: (1, 3), complete: true }));
        let _ = fs::remove_dir_all(&dir);
    }
}
