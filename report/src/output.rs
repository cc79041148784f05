//! Files in the output folder, and how they are written.
//!
//! Layout of DIR (DESIGN.md section 10):
//! - `runs.csv`: one row per (job, start, method, seed), columns by name
//!   ([`hapf_proto::row`]: read by header, so earlier versions' files read);
//! - `summary.csv`, `report.md`, `plots/*.svg`: derived, rewritten from the files below;
//! - `trajectories/<job>_<method>_<start>.csv`: `t,x,y`;
//! - `training/<config>_seed<seed>.csv`: one line per policy-iteration step;
//! - `anytime/<job>_<start>.csv`: RRT*'s `iteration,time_s,best_cost`;
//! - `trees/<job>_<start>.csv`: RRT*'s tree edges `x1,y1,x2,y2` (to 1e-6 m),
//!   only for the rows whose tree `plots/rrt_tree_*.svg` draws: the first
//!   seed of each RRT* configuration and start, for its first 8 starts
//!   ([`crate::kept::Kept`]). Every other row has its anytime curve
//!   but no tree (a tree is ~660 KB a start, nearly all of a job's bytes);
//! - `value/<config>_seed<seed>.csv`: the trained `x,y,v,ux,uy` grid;
//! - `map/grid.csv`, `map/punctures.csv`: what `plots/map_<workspace>.svg`
//!   draws of the harmonic map, from one job that built it
//!   ([`write_map_picture`]);
//! - `sweep.toml`, `workspace.toml`: copies of the inputs, so the folder
//!   describes itself (merge and report read them, never the user's files).
//!
//! Invariants: every file is written to a temporary name and renamed into
//! place, so no reader ever sees half a file; a job's side files are written
//! before its rows are journalled, so a row never points at a missing file.
//! Numbers are written in Rust's shortest round-trip form, so a file read
//! back and written again is byte-identical; NaN is an empty cell.

use hapf_proto::job::{Anytime, JobResult, MapPicture, Method, RunRow, TrainingIter, Trajectory, ValueField};
use hapf_proto::InputError;
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

pub use hapf_proto::row::{fmt_f64, header as run_header, parse_f64, Schema};

/// Columns that hold wall-clock measurements; they differ between runs of
/// the same sweep, and determinism checks skip them.
pub const TIMING_COLUMNS: [&str; 2] = ["train_s", "plan_s"];

/// The stable order of runs.csv: it never depends on the order jobs ran in.
pub fn sort_key(r: &RunRow) -> (String, Method, usize, u64, String) {
    (r.config.clone(), r.method, r.start_index, r.seed, r.job.clone())
}

pub fn sort_rows(rows: &mut [RunRow]) {
    rows.sort_by_key(sort_key);
}

/// Writes `bytes` to `path` atomically: a temporary file in the same
/// folder, flushed and synced, then renamed over the target.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_replacing(path, bytes, true)
}

/// A temporary file in the same folder renamed over `path`, synced first
/// when `sync`: readers see the old file or the new one, never a torn one.
fn write_replacing(path: &Path, bytes: &[u8], sync: bool) -> io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    fs::create_dir_all(dir)?;
    let name = path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        if sync {
            f.sync_all()?;
        }
    }
    fs::rename(&tmp, path)
}

/// Makes everything written so far on `dir`'s file system durable: one
/// syncfs(2) instead of an fsync per file (elsewhere than Linux, a sync(2)).
fn sync_file_system(dir: &Path) -> io::Result<()> {
    let f = fs::File::open(dir)?;
    #[cfg(target_os = "linux")]
    {
        use std::os::fd::AsRawFd;
        // SAFETY: the descriptor is open for the duration of the call.
        if unsafe { libc::syncfs(f.as_raw_fd()) } != 0 {
            return Err(io::Error::last_os_error());
        }
    }
    #[cfg(not(target_os = "linux"))]
    {
        drop(f);
        // SAFETY: sync has no preconditions.
        unsafe { libc::sync() };
    }
    Ok(())
}

fn csv_bytes(header: &[&str], records: impl IntoIterator<Item = Vec<String>>) -> io::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header)?;
    for r in records {
        w.write_record(&r)?;
    }
    w.into_inner().map_err(|e| io::Error::other(e.to_string()))
}

/// The whole runs.csv text for these rows, sorted by [`sort_key`].
pub fn runs_csv_bytes(rows: &[RunRow]) -> io::Result<Vec<u8>> {
    let mut rows = rows.to_vec();
    sort_rows(&mut rows);
    let header = run_header();
    csv_bytes(&header.iter().map(|s| s.as_str()).collect::<Vec<_>>(), rows.iter().map(|r| r.record()))
}

/// Writes runs.csv sorted and atomically.
pub fn write_runs_sorted(path: &Path, rows: &[RunRow]) -> io::Result<()> {
    write_atomic(path, &runs_csv_bytes(rows)?)
}

/// Reads runs.csv. With `tolerate_torn_tail`, a last line that was cut
/// short by a crash is dropped instead of being an error (the journal's
/// recovery rule); any other bad line is an error naming the line.
pub fn read_runs(path: &Path, tolerate_torn_tail: bool) -> Result<Vec<RunRow>, InputError> {
    let file = path.display().to_string();
    let text = fs::read(path).map_err(|e| InputError::new(&file, "", format!("cannot read: {e}")))?;
    let mut rdr = csv::ReaderBuilder::new().has_headers(true).flexible(true).from_reader(text.as_slice());
    let header = rdr.headers().map_err(|e| InputError::new(&file, "", format!("bad header: {e}")))?.clone();
    let schema = Schema::of(&header, &file)?;
    let records: Vec<_> = rdr.records().collect();
    let n = records.len();
    let mut rows = Vec::with_capacity(n);
    for (i, rec) in records.into_iter().enumerate() {
        let place = format!("{file} line {}", i + 2);
        let parsed = rec
            .map_err(|e| InputError::new(&place, "", e.to_string()))
            .and_then(|r| schema.parse(&r, &place));
        match parsed {
            Ok(r) => rows.push(r),
            Err(_) if tolerate_torn_tail && i + 1 == n && !text.ends_with(b"\n") => {}
            Err(e) => return Err(e),
        }
    }
    Ok(rows)
}

/// Paths of the side files of a result.
pub fn trajectory_path(dir: &Path, job: &str, method: Method, start: usize) -> PathBuf {
    dir.join("trajectories").join(format!("{job}_{}_{start}.csv", method.name()))
}
pub fn training_path(dir: &Path, config: &str, seed: u64) -> PathBuf {
    dir.join("training").join(format!("{config}_seed{seed}.csv"))
}
pub fn anytime_path(dir: &Path, job: &str, start: usize) -> PathBuf {
    dir.join("anytime").join(format!("{job}_{start}.csv"))
}
pub fn tree_path(dir: &Path, job: &str, start: usize) -> PathBuf {
    dir.join("trees").join(format!("{job}_{start}.csv"))
}
pub fn value_path(dir: &Path, config: &str, seed: u64) -> PathBuf {
    dir.join("value").join(format!("{config}_seed{seed}.csv"))
}

pub const TRAINING_COLUMNS: [&str; 7] =
    ["iteration", "residual", "condition", "mean_v", "min_v", "policy_change", "weight_norm"];

/// Writes a result's side files (everything but its rows), each atomically
/// (renamed into place), and makes them durable with one file-system sync
/// at the end rather than an fsync per file: a job's side files are
/// durable before its rows are journalled, at a fraction of the cost.
/// Every tree is written; the journal keeps only the trees a plot draws
/// ([`write_side_files_keeping`]).
pub fn write_side_files(dir: &Path, res: &JobResult) -> io::Result<()> {
    write_side_files_keeping(dir, res, |_| true)
}

/// [`write_side_files`], writing the RRT* tree of start `s` only when
/// `keep_tree(s)`: a tree is about 660 KB of text a start (20,000 edges),
/// nearly all the bytes of a job, and only the trees that
/// `plots/tree.rs` draws are ever read ([`crate::kept::Kept`]).
pub fn write_side_files_keeping(dir: &Path, res: &JobResult, keep_tree: impl Fn(usize) -> bool) -> io::Result<()> {
    let wrote = write_side_files_unsynced(dir, res, keep_tree)?;
    if wrote {
        sync_file_system(dir)?;
    }
    Ok(())
}

/// The side files of [`write_side_files_keeping`], unsynced; whether any was written.
fn write_side_files_unsynced(dir: &Path, res: &JobResult, keep_tree: impl Fn(usize) -> bool) -> io::Result<bool> {
    let write_atomic = |path: &Path, bytes: &[u8]| write_replacing(path, bytes, false);
    let Some(first) = res.rows.first() else { return Ok(false) };
    let (config, seed) = (first.config.as_str(), first.seed);
    for t in &res.trajectories {
        let recs = t.points.iter().map(|p| p.iter().map(|x| fmt_f64(*x)).collect());
        write_atomic(&trajectory_path(dir, &res.job, t.method, t.start_index), &csv_bytes(&["t", "x", "y"], recs)?)?;
    }
    if !res.training.is_empty() {
        let recs = res.training.iter().map(|it| {
            vec![
                it.iteration.to_string(),
                fmt_f64(it.residual),
                fmt_f64(it.condition),
                fmt_f64(it.mean_v),
                fmt_f64(it.min_v),
                fmt_f64(it.policy_change),
                fmt_f64(it.weight_norm),
            ]
        });
        write_atomic(&training_path(dir, config, seed), &csv_bytes(&TRAINING_COLUMNS, recs)?)?;
    }
    for a in &res.anytime {
        let recs = a.checkpoints.iter().map(|(i, t, c)| vec![i.to_string(), fmt_f64(*t), fmt_f64(*c)]);
        write_atomic(&anytime_path(dir, &res.job, a.start_index), &csv_bytes(&["iteration", "time_s", "best_cost"], recs)?)?;
        if keep_tree(a.start_index) {
            write_atomic(&tree_path(dir, &res.job, a.start_index), &tree_csv_bytes(&a.tree))?;
        }
    }
    if let Some(v) = &res.value {
        let mut recs = Vec::with_capacity(v.nx * v.ny);
        for j in 0..v.ny {
            for i in 0..v.nx {
                let x = v.bbox[0] + (v.bbox[2] - v.bbox[0]) * i as f64 / (v.nx.max(2) - 1) as f64;
                let y = v.bbox[1] + (v.bbox[3] - v.bbox[1]) * j as f64 / (v.ny.max(2) - 1) as f64;
                let k = j * v.nx + i;
                let u = v.velocity.get(k).copied().unwrap_or([f64::NAN; 2]);
                recs.push(vec![fmt_f64(x), fmt_f64(y), fmt_f64(v.value.get(k).copied().unwrap_or(f64::NAN)), fmt_f64(u[0]), fmt_f64(u[1])]);
            }
        }
        write_atomic(&value_path(dir, config, seed), &csv_bytes(&["x", "y", "v", "ux", "uy"], recs)?)?;
    }
    Ok(!(res.trajectories.is_empty() && res.training.is_empty() && res.anytime.is_empty() && res.value.is_none()))
}

/// The header of a tree file.
const TREE_HEADER: &str = "x1,y1,x2,y2\n";

/// A tree file: `x1,y1,x2,y2` per edge, in micrometres (6 decimals). The
/// tree is plot material (the figure rounds to whole pixels, millimetres
/// on the thesis square): micrometres are plenty and halve the bytes. Each
/// coordinate is written as round(x·10⁶) in fixed point with integer
/// arithmetic, about ten times faster than `format!("{x:.6}")` (which
/// rounds the exact binary value; the two can differ in the last digit, by
/// at most 10⁻⁶ m); a coordinate that is not finite, or beyond 10⁹ m,
/// falls back to [`fmt_f64`]. No field needs quoting: the text is the
/// CSV writer's.
fn tree_csv_bytes(tree: &[[[f64; 2]; 2]]) -> Vec<u8> {
    let mut out = Vec::with_capacity(TREE_HEADER.len() + tree.len() * 40);
    out.extend_from_slice(TREE_HEADER.as_bytes());
    for [p, q] in tree {
        for (k, x) in [p[0], p[1], q[0], q[1]].into_iter().enumerate() {
            if k > 0 {
                out.push(b',');
            }
            push_micrometres(&mut out, x);
        }
        out.push(b'\n');
    }
    out
}

/// Appends `x` rounded to 6 decimals, as `-?\d+\.\d{6}`.
fn push_micrometres(out: &mut Vec<u8>, x: f64) {
    let um = (x * 1e6).round();
    if !(um.abs() < 1e15) {
        out.extend_from_slice(fmt_f64(x).as_bytes());
        return;
    }
    let um = um as i64;
    if um < 0 {
        out.push(b'-');
    }
    let (whole, frac) = (um.unsigned_abs() / 1_000_000, um.unsigned_abs() % 1_000_000);
    let mut digits = [0u8; 20];
    let mut n = 0;
    let mut w = whole;
    loop {
        digits[n] = b'0' + (w % 10) as u8;
        n += 1;
        w /= 10;
        if w == 0 {
            break;
        }
    }
    out.extend(digits[..n].iter().rev());
    out.push(b'.');
    let mut f = [b'0'; 6];
    let mut r = frac;
    for d in f.iter_mut().rev() {
        *d = b'0' + (r % 10) as u8;
        r /= 10;
    }
    out.extend_from_slice(&f);
}

/// Reads a CSV file of numbers with a header and `N` columns. One record
/// buffer is reused and each row is an array (no allocation per line), and
/// the error's place (file and line) is formatted only on an error: the
/// report reads tens of thousands of lines.
fn read_numeric_csv<const N: usize>(path: &Path) -> Result<Vec<[f64; N]>, InputError> {
    let file = path.display().to_string();
    let mut rdr = csv::Reader::from_path(path).map_err(|e| InputError::new(&file, "", format!("cannot read: {e}")))?;
    let mut rec = csv::ByteRecord::new();
    let mut out = Vec::new();
    for line in 2.. {
        let place = || format!("{file} line {line}");
        match rdr.read_byte_record(&mut rec) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return Err(InputError::new(place(), "", e.to_string())),
        }
        if rec.len() != N {
            return Err(InputError::new(place(), "", format!("has {} fields, expected {N}", rec.len())));
        }
        let mut row = [0.0; N];
        for (x, field) in row.iter_mut().zip(rec.iter()) {
            let text = std::str::from_utf8(field).map_err(|_| InputError::new(place(), "", "is not UTF-8 text"))?;
            *x = parse_f64(text).map_err(|p| InputError::new(place(), "", p))?;
        }
        out.push(row);
    }
    Ok(out)
}

/// Reads a trajectory file back.
pub fn read_trajectory(path: &Path, method: Method, start_index: usize) -> Result<Trajectory, InputError> {
    let points = read_numeric_csv::<3>(path)?;
    Ok(Trajectory { method, start_index, points })
}

/// Reads a training file back.
pub fn read_training(path: &Path) -> Result<Vec<TrainingIter>, InputError> {
    Ok(read_numeric_csv::<{ TRAINING_COLUMNS.len() }>(path)?
        .into_iter()
        .map(|r| TrainingIter {
            iteration: r[0] as usize,
            residual: r[1],
            condition: r[2],
            mean_v: r[3],
            min_v: r[4],
            policy_change: r[5],
            weight_norm: r[6],
        })
        .collect())
}

/// Reads an anytime curve back. Its `tree` is left empty: a tree is
/// thousands of lines, kept only for the rows a plot draws, and read only
/// there ([`read_tree`]), so that the report, which reads every curve,
/// parses no tree.
pub fn read_anytime(dir: &Path, job: &str, start_index: usize) -> Result<Anytime, InputError> {
    let checkpoints = read_numeric_csv::<3>(&anytime_path(dir, job, start_index))?
        .into_iter()
        .map(|r| (r[0] as u64, r[1], r[2]))
        .collect();
    Ok(Anytime { start_index, checkpoints, tree: Vec::new() })
}

/// Reads an RRT* tree back: its edges (parent, child).
pub fn read_tree(dir: &Path, job: &str, start_index: usize) -> Result<Vec<[[f64; 2]; 2]>, InputError> {
    Ok(read_numeric_csv::<4>(&tree_path(dir, job, start_index))?.into_iter().map(|r| [[r[0], r[1]], [r[2], r[3]]]).collect())
}

/// Reads a value grid back (nx is recovered from the repeating y).
pub fn read_value(path: &Path) -> Result<ValueField, InputError> {
    let rows = read_numeric_csv::<5>(path)?;
    let file = path.display().to_string();
    let y0 = rows.first().map(|r| r[1]).ok_or_else(|| InputError::new(&file, "", "is empty"))?;
    let nx = rows.iter().take_while(|r| r[1] == y0).count();
    let ny = rows.len() / nx.max(1);
    let (mut b, last) = ([rows[0][0], rows[0][1], 0.0, 0.0], &rows[rows.len() - 1]);
    b[2] = last[0];
    b[3] = last[1];
    Ok(ValueField {
        bbox: b,
        nx,
        ny,
        value: rows.iter().map(|r| r[2]).collect(),
        velocity: rows.iter().map(|r| [r[3], r[4]]).collect(),
    })
}

/// The files of the map picture: `map/grid.csv` (`line,vertical,x,y,qx,qy`:
/// the samples of grid line `line` in order, vertical 1 for x = const) and
/// `map/punctures.csv` (`k,qx,qy`, as `coordinator probe` writes them).
pub fn map_paths(dir: &Path) -> [PathBuf; 2] {
    [dir.join("map").join("grid.csv"), dir.join("map").join("punctures.csv")]
}

/// Writes the map picture (each file atomically and synced; one job of a
/// sweep writes it, [`crate::kept::Kept`]).
pub fn write_map_picture(dir: &Path, pic: &MapPicture) -> io::Result<()> {
    let [grid, punctures] = map_paths(dir);
    let lines = pic.lines.iter().enumerate().flat_map(|(k, (vertical, run))| {
        run.iter().map(move |s| {
            let mut rec = vec![k.to_string(), u8::from(*vertical).to_string()];
            rec.extend(s.iter().map(|x| fmt_f64(*x)));
            rec
        })
    });
    write_atomic(&grid, &csv_bytes(&["line", "vertical", "x", "y", "qx", "qy"], lines)?)?;
    let recs = pic.punctures.iter().enumerate().map(|(k, q)| vec![k.to_string(), fmt_f64(q[0]), fmt_f64(q[1])]);
    write_atomic(&punctures, &csv_bytes(&["k", "qx", "qy"], recs)?)
}

/// Reads the map picture back; None when the folder has none (written
/// before hapf kept it, or a sweep of baselines only, which builds no map).
pub fn read_map_picture(dir: &Path) -> Result<Option<MapPicture>, InputError> {
    let [grid, punctures] = map_paths(dir);
    if !grid.exists() {
        return Ok(None);
    }
    let mut lines: Vec<(bool, Vec<[f64; 4]>)> = Vec::new();
    let mut last = None;
    for r in read_numeric_csv::<6>(&grid)? {
        if last != Some(r[0]) {
            lines.push((r[1] != 0.0, Vec::new()));
            last = Some(r[0]);
        }
        if let Some(l) = lines.last_mut() {
            l.1.push([r[2], r[3], r[4], r[5]]);
        }
    }
    let punctures = read_numeric_csv::<3>(&punctures)?.into_iter().map(|r| [r[1], r[2]]).collect();
    Ok(Some(MapPicture { lines, punctures }))
}

/// Loads a sweep and the text of its files, for copying into DIR.
pub fn load_with_texts(path: &Path) -> Result<(hapf_proto::sweep::Sweep, String, String), InputError> {
    let sweep = hapf_proto::sweep::Sweep::load(path)?;
    let sweep_text = std::fs::read_to_string(path)
        .map_err(|e| InputError::new(path.display().to_string(), "", format!("cannot read: {e}")))?;
    let ws_text = std::fs::read_to_string(&sweep.workspace_file)
        .map_err(|e| InputError::new(sweep.workspace_file.display().to_string(), "", format!("cannot read: {e}")))?;
    Ok((sweep, sweep_text, ws_text))
}

/// Checks that DIR may receive results: it is a folder (or can be made
/// one), it is writable, and without `resume` it holds no results. Fails
/// before anything is written, so a refused folder stays untouched.
pub fn prepare_out_dir(dir: &Path, resume: bool) -> Result<(), InputError> {
    let name = dir.display().to_string();
    if dir.exists() {
        if !dir.is_dir() {
            return Err(InputError::new(&name, "--out", "exists and is not a folder"));
        }
        let nonempty = fs::read_dir(dir).map(|mut d| d.next().is_some()).unwrap_or(false);
        if nonempty && !resume {
            return Err(InputError::new(
                &name,
                "--out",
                "already holds files; pass --resume to continue that sweep, or choose an empty folder (nothing was changed)",
            ));
        }
    } else if resume {
        return Err(InputError::new(&name, "--resume", "there is no earlier sweep in this folder to resume"));
    } else {
        fs::create_dir_all(dir).map_err(|e| InputError::new(&name, "--out", format!("cannot create the folder: {e}")))?;
    }
    let probe = dir.join(format!(".hapf-write-test-{}", std::process::id()));
    fs::write(&probe, b"").map_err(|e| InputError::new(&name, "--out", format!("is not writable: {e}")))?;
    let _ = fs::remove_file(&probe);
    Ok(())
}

/// Copies the sweep file and its workspace into DIR (as sweep.toml and
/// workspace.toml), so the folder can be reported on and merged alone.
/// Each appears atomically, and sweep.toml last: `run --resume` takes a
/// folder without sweep.toml for one whose run never started, so a crash
/// between the two files cannot leave a folder that resume refuses.
pub fn copy_inputs(dir: &Path, sweep_text: &str, workspace_text: &str) -> io::Result<()> {
    write_atomic(&dir.join("workspace.toml"), workspace_text.as_bytes())?;
    write_atomic(&dir.join("sweep.toml"), sweep_text.as_bytes())
}

/// The sweep of an output folder, parsed by the sweep parser from the
/// folder's copies DIR/sweep.toml and DIR/workspace.toml (the copy's
/// `workspace` key is relative to the user's folder, so the text is parsed
/// with it pointed at DIR/workspace.toml), with both texts. The one reader
/// of a folder's settings: the report's and the export's.
pub fn read_sweep_copy(dir: &Path) -> Result<(hapf_proto::sweep::Sweep, String, String), InputError> {
    let sweep_path = dir.join("sweep.toml");
    let read = |p: &Path| {
        std::fs::read_to_string(p).map_err(|e| InputError::new(p.display().to_string(), "", format!("cannot read: {e} (is DIR a hapf output folder?)")))
    };
    let (sweep_text, ws_text) = (read(&sweep_path)?, read(&dir.join("workspace.toml"))?);
    let file = sweep_path.display().to_string();
    let mut table: toml::Table = toml::from_str(&sweep_text).map_err(|e| InputError::new(&file, "", e.message().to_string()))?;
    table.insert("workspace".into(), toml::Value::String("workspace.toml".into()));
    let redirected = toml::to_string(&table).map_err(|e| InputError::new(&file, "", e.to_string()))?;
    let sweep = hapf_proto::sweep::Sweep::parse(&redirected, &sweep_path)?;
    Ok((sweep, sweep_text, ws_text))
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn sample_row(method: Method, start: usize, seed: u64) -> RunRow {
        let mut job = hapf_proto::fixtures::unit_square_job("abc", "cfg", vec![method]);
        job.seed = seed;
        let mut r = RunRow::template(&job, &job.methods[0].clone(), start);
        r.cost = 1.0 / 3.0;
        r.reason = "stalled at (1, 2), \"quoted\"".into();
        r
    }

    #[test]
    fn runs_csv_round_trips_byte_for_byte() {
        let rows = vec![sample_row(Method::Optimal, 1, 0), sample_row(Method::Harmonic, 0, 3)];
        let bytes = runs_csv_bytes(&rows).unwrap();
        let dir = std::env::temp_dir().join(format!("hapf-out-test-{}", std::process::id()));
        let p = dir.join("runs.csv");
        write_atomic(&p, &bytes).unwrap();
        let back = read_runs(&p, false).unwrap();
        assert_eq!(runs_csv_bytes(&back).unwrap(), bytes);
        assert_eq!(back[0].method, Method::Harmonic, "sorted by method within a config");
        assert_eq!(back[1].cost, 1.0 / 3.0);
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn tree_files_hold_micrometres_and_read_back_within_half_of_one() {
        // Deterministic values across the workspace and beyond, plus edge cases.
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 20.0 - 10.0
        };
        let mut xs: Vec<f64> = (0..4000).map(|_| next()).collect();
        xs.extend([0.0, -0.0, 1e-7, -1e-7, 4.9999995, -4.9999995, 0.5e-6, 123456.789, -1e8, 5.0]);
        let tree: Vec<[[f64; 2]; 2]> = xs.chunks_exact(4).map(|c| [[c[0], c[1]], [c[2], c[3]]]).collect();
        let bytes = tree_csv_bytes(&tree);
        let text = std::str::from_utf8(&bytes).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("x1,y1,x2,y2"));
        let mut differ = Vec::new();
        for (line, e) in lines.zip(&tree) {
            let want = [e[0][0], e[0][1], e[1][0], e[1][1]];
            for (field, x) in line.split(',').zip(want) {
                let (whole, frac) = field.trim_start_matches('-').split_once('.').unwrap();
                assert!(!whole.is_empty() && whole.bytes().all(|b| b.is_ascii_digit()) && frac.len() == 6, "{field}");
                let y: f64 = field.parse().unwrap();
                assert!((y - x).abs() <= 0.5e-6 * (1.0 + 1e-9) + x.abs() * 1e-15, "{x} written as {field}");
                if field != format!("{x:.6}") {
                    differ.push(x);
                }
            }
        }
        // All 4000 drawn values are written as `{:.6}` writes them; only a
        // negative zero (written unsigned) and a near-tie differ.
        assert_eq!(differ, [-0.0, -1e-7, 0.5e-6], "written otherwise than `{{:.6}}` writes them");
        // A tree file reads back as what was written, and the anytime curve does not read it.
        let dir = std::env::temp_dir().join(format!("hapf-tree-test-{}", std::process::id()));
        write_atomic(&tree_path(&dir, "j", 2), &bytes).unwrap();
        write_atomic(&anytime_path(&dir, "j", 2), b"iteration,time_s,best_cost\n1,0.5,inf\n").unwrap();
        let back = read_tree(&dir, "j", 2).unwrap();
        assert_eq!(back.len(), tree.len());
        assert!(back.iter().flatten().flatten().zip(xs.iter()).all(|(y, x)| (y - x).abs() <= 0.5e-6 * (1.0 + 1e-9) + x.abs() * 1e-15));
        let a = read_anytime(&dir, "j", 2).unwrap();
        assert_eq!((a.checkpoints, a.tree.len()), (vec![(1, 0.5, f64::INFINITY)], 0));
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_bad_number_names_its_file_and_line() {
        let dir = std::env::temp_dir().join(format!("hapf-numeric-test-{}", std::process::id()));
        let p = dir.join("t.csv");
        write_atomic(&p, b"t,x,y\n0,1,2\n0,x,2\n").unwrap();
        let e = read_numeric_csv::<3>(&p).unwrap_err().to_string();
        assert!(e.contains("t.csv line 3") && e.contains("`x` is not a number"), "{e}");
        write_atomic(&p, b"t,x,y\n0,1,2\n0,1,2,3\n").unwrap();
        assert!(read_numeric_csv::<3>(&p).unwrap_err().to_string().contains("line 3"));
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn torn_last_line_is_dropped_only_when_tolerated() {
        let rows = vec![sample_row(Method::Harmonic, 0, 0), sample_row(Method::Harmonic, 1, 0)];
        let mut bytes = runs_csv_bytes(&rows).unwrap();
        bytes.truncate(bytes.len() - 20);
        let dir = std::env::temp_dir().join(format!("hapf-torn-test-{}", std::process::id()));
        let p = dir.join("runs.csv");
        write_atomic(&p, &bytes).unwrap();
        assert_eq!(read_runs(&p, true).unwrap().len(), 1);
        assert!(read_runs(&p, false).is_err());
        let _ = fs::remove_dir_all(&dir);
    }
}