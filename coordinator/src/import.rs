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

pub mod ompl_circles;

use crate::output::write_atomic;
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
        fs::create_dir_all(&staging).map_err(|e| io(&staging, e))?;
        write_atomic(&staging.join("workspace.toml"), files.workspace.as_bytes()).map_err(|e| io(&staging, e))?;
        write_atomic(&staging.join("sweep.toml"), files.sweep.as_bytes()).map_err(|e| io(&staging, e))?;
        Sweep::load(&staging.join("sweep.toml")).map_err(|e| Error::Runtime(format!("the imported sweep does not load (a bug in the importer): {e}")))?;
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
