//! `coordinator import FORMAT ...`: problems written for other planners'
//! tools, as a hapf workspace file and a runnable sweep file (DESIGN.md
//! section 16). One module per format (`import/<format>.rs`, which reads
//! and checks that format's files and returns the two texts); this module
//! writes them.
//!
//! What every importer guarantees: bad input is an [`InputError`] naming
//! the file, the line and the field (exit 2) and nothing is written; the
//! folder written holds `workspace.toml` and `sweep.toml`, and the sweep
//! loads ([`Sweep::load`]) before the folder appears, so `coordinator run
//! DIR/sweep.toml` runs it.

pub mod movingai;
pub mod occupancy;
pub mod ompl_circles;
pub mod ros;

use hapf_report::output::write_atomic;
use hapf_proto::sweep::Sweep;
use hapf_proto::{Error, InputError};
use std::fs;
use std::path::{Path, PathBuf};

/// The two files an importer produces.
#[derive(Debug, Clone, PartialEq)]
pub struct Imported {
    /// workspace.toml's text.
    pub workspace: String,
    /// sweep.toml's text; its `workspace` key is `"workspace.toml"`.
    pub sweep: String,
}

/// The name of the workspace and the sweep an import into `out` gets: the
/// folder's own name (a name without slashes, as the sweep file wants).
pub fn name_of(out: &Path) -> String {
    let name: String = out
        .file_name()
        .map(|n| n.to_string_lossy().chars().map(|c| if c.is_alphanumeric() || c == '_' || c == '-' { c } else { '_' }).collect())
        .unwrap_or_default();
    if name.trim_matches('_').is_empty() {
        "imported".into()
    } else {
        name
    }
}

/// A sibling of `out` named `.<name>.<what>`, for staging.
fn beside(out: &Path, what: &str) -> PathBuf {
    let parent = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    parent.join(format!(".{}.{what}-{}", name_of(out), std::process::id()))
}

/// Writes `files` as OUT/workspace.toml and OUT/sweep.toml. OUT must not
/// exist or be an empty folder (an import never overwrites). Both files
/// are written into a staging folder beside OUT, the sweep is loaded from
/// there (a generated sweep that does not load is a bug, reported as a
/// runtime error), and the folder is renamed to OUT: OUT appears whole or
/// not at all.
pub fn write_folder(out: &Path, files: &Imported) -> Result<(), Error> {
    write_folders(out, &[(String::new(), files.clone())])
}

/// [`write_folder`] for several pairs: each `(sub, files)` is written as
/// OUT/sub/workspace.toml and OUT/sub/sweep.toml (`sub` empty: OUT itself),
/// all staged in one folder, every sweep loaded, and that folder renamed to
/// OUT: all of them appear or none.
pub fn write_folders(out: &Path, parts: &[(String, Imported)]) -> Result<(), Error> {
    let name = out.display().to_string();
    if out.exists() {
        let empty_dir = out.is_dir() && fs::read_dir(out).map(|mut d| d.next().is_none()).unwrap_or(false);
        if !empty_dir {
            return Err(InputError::new(&name, "--out", "already exists and is not an empty folder; an import writes a new folder (nothing was changed)").into());
        }
    }
    let staging = beside(out, "importing");
    let _ = fs::remove_dir_all(&staging);
    let io = |p: &Path, e: std::io::Error| Error::Runtime(format!("cannot write {}: {e}", p.display()));
    let result = (|| {
        for (sub, files) in parts {
            let dir = staging.join(sub);
            fs::create_dir_all(&dir).map_err(|e| io(&dir, e))?;
            write_atomic(&dir.join("workspace.toml"), files.workspace.as_bytes()).map_err(|e| io(&dir, e))?;
            write_atomic(&dir.join("sweep.toml"), files.sweep.as_bytes()).map_err(|e| io(&dir, e))?;
            Sweep::load(&dir.join("sweep.toml")).map_err(|e| Error::Runtime(format!("the imported sweep does not load (a bug in the importer): {e}")))?;
        }
        fs::rename(&staging, out).map_err(|e| io(out, e))
    })();
    if result.is_err() {
        let _ = fs::remove_dir_all(&staging);
    }
    result
}

/// A number as TOML writes a float: always with a decimal point or an
/// exponent (`27.0`, not `27`), shortest round trip.
pub fn toml_float(x: f64) -> String {
    format!("{x:?}")
}

/// The methods the generated sweep runs, by name: one of each kind that
/// stays affordable over a hundred goals (each goal is a set of jobs): the
/// untrained field, the exact-critic ceiling, the learned critic without
/// a grid solve, both sampling baselines and the optimum. The trained
/// thesis methods (`offline`, `online`) and `energy` train seconds per goal;
/// the generated file says how to add them.
pub const METHODS: &[&str] = &["harmonic", "ceiling", "roadmap", "rrt_star", "prm_star", "optimal"];

/// The lines of a file that hold something, with their 1-based numbers,
/// split into fields.
pub fn lines(text: &str) -> impl Iterator<Item = (usize, Vec<&str>)> {
    text.lines().enumerate().map(|(i, l)| (i + 1, l.split_whitespace().collect::<Vec<_>>())).filter(|(_, f)| !f.is_empty())
}

/// The text of the file at `path`; a folder or an unreadable file is an
/// [`InputError`] naming it.
pub fn read(path: &Path) -> Result<String, InputError> {
    let file = path.display().to_string();
    if path.is_dir() {
        return Err(InputError::new(&file, "", "is a folder, not a file"));
    }
    std::fs::read_to_string(path).map_err(|e| InputError::new(&file, "", format!("cannot read: {e}")))
}

/// Field `name` of line `n`: a finite number.
pub fn number(file: &str, n: usize, name: &str, s: &str) -> Result<f64, InputError> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(InputError::new(file, format!("line {n}: {name}"), format!("`{s}` is not a finite number"))),
    }
}

/// Field `name` of line `n`: a whole number >= 0.
pub fn whole(file: &str, n: usize, name: &str, s: &str) -> Result<u64, InputError> {
    s.parse::<u64>().map_err(|_| InputError::new(file, format!("line {n}: {name}"), format!("`{s}` is not a whole number >= 0")))
}

/// The `[optimal] resolution` of the generated sweep: the larger side over
/// 2000, to one significant digit below (0.03 m on OMPL's 66.6 m box): a
/// fast-marching grid of about 2000 x 2000 nodes a goal (80 MB, a few
/// seconds), where the default 0.01 m would be 45 million.
pub fn resolution(b: [f64; 4]) -> f64 {
    let h = (b[2] - b[0]).max(b[3] - b[1]) / 2000.0;
    let e = h.log10().floor() as i32;
    let digit = (h / 10f64.powi(e)).floor().max(1.0);
    // Printed at e's decimals and read back, so that 3 x 10^-2 is 0.03, not 0.030000000000000002.
    format!("{:.prec$}", digit * 10f64.powi(e), prec = (-e).max(0) as usize).parse().unwrap_or(h)
}

/// The end of a generated sweep: the `[cost]` grid (one configuration) and
/// the `[optimal] resolution` of [`resolution`] for the workspace's
/// bounding box `b`.
pub fn sweep_tail(b: [f64; 4]) -> String {
    let nodes = ((b[2] - b[0]) / 0.01 + 1.0) * ((b[3] - b[1]) / 0.01 + 1.0);
    let nodes = if nodes >= 1e6 { format!("{:.0} million", nodes / 1e6) } else { format!("{:.0} thousand", nodes / 1e3) };
    format!(
        "[cost]\nbeta = [1.0]\nrho = [1.0]\nu_max = [1.0]\n\n\
         # About 2000 x 2000 fast-marching nodes a goal (the default 0.01 m would be {nodes} here).\n[optimal]\nresolution = {}\n",
        toml_float(resolution(b))
    )
}
