//! OMPL's benchmark log (OMPL's doc/markdown/benchmark.md, "The benchmark
//! logfile format", and `Benchmark::saveResultsToStream`), one file per
//! experiment:
//!
//! ```text
//! hapf version 0.1.0
//! Experiment <name>
//! <n> experiment properties
//! <name> <TYPE> = <value>            (n lines)
//! Running on <host>
//! Starting at <date>
//! <<<|
//! <setup: the folder's sweep.toml and workspace.toml>
//! |>>>
//! <seed> is the random seed
//! <s> seconds per run
//! <mb> MB per run
//! <k> runs per planner
//! <s> seconds spent to collect the data
//! 1 enum type
//! status|Unknown status|...
//! <p> planners
//! then per planner:
//! <name>
//! <c> common properties
//! <key> = <value>                    (c lines)
//! <r> properties for each run
//! <name> <TYPE>                      (r lines)
//! <m> runs
//! v1; v2; ...; vr;␠                  (m lines: every value, the last too, ends in "; ")
//! [<q> progress properties for each run
//! <name> <TYPE>                      (q lines)
//! <m> runs
//! a1,b1,c1,;a2,b2,c2,;               (m lines: each sample "v1,v2,v3," then ";")]
//! .
//! ```
//!
//! A missing value is an empty field ([`super::token`]). OMPL's reader takes
//! one experiment per file, so `--ompl-log` names a folder.

use super::{Benchmark, Experiment, LIBRARY, PROGRESS_PROPERTIES, RUN_PROPERTIES, STATUS_ENUM, VERSION};
use crate::output::write_atomic;
use hapf_proto::InputError;
use std::fmt::Write as _;
use std::fs;
use std::io;
use std::path::Path;

/// The first line of every log hapf writes; a folder's earlier logs are
/// recognised by it (and replaced).
fn version_line() -> String {
    format!("{LIBRARY} version {VERSION}")
}

/// The text of one experiment's log.
pub fn render(e: &Experiment) -> String {
    let mut s = String::with_capacity(4096 + e.setup.len() + e.planners.iter().map(|p| p.runs.len() * 120).sum::<usize>());
    // Writing to a String cannot fail.
    let _ = write!(s, "{}\nExperiment {}\n{} experiment properties\n", version_line(), e.name, e.properties.len());
    for (k, v) in &e.properties {
        let _ = writeln!(s, "{k} = {v}");
    }
    let _ = write!(s, "Running on {}\nStarting at {}\n<<<|\n{}|>>>\n", e.host, e.date, e.setup);
    let _ = write!(
        s,
        "{} is the random seed\n{} seconds per run\n{} MB per run\n{} runs per planner\n{} seconds spent to collect the data\n",
        e.seed, e.time_limit, e.memory_limit, e.runs_per_planner, e.total_time
    );
    let _ = write!(s, "1 enum type\n{STATUS_ENUM}\n{} planners\n", e.planners.len());
    for p in &e.planners {
        let _ = write!(s, "{}\n{} common properties\n", p.name, p.common.len());
        for (k, v) in &p.common {
            let _ = writeln!(s, "{k} = {v}");
        }
        let _ = writeln!(s, "{} properties for each run", RUN_PROPERTIES.len());
        for name in RUN_PROPERTIES {
            let _ = writeln!(s, "{name}");
        }
        let _ = writeln!(s, "{} runs", p.runs.len());
        for run in &p.runs {
            for v in run {
                let _ = write!(s, "{v}; ");
            }
            s.push('\n');
        }
        if let Some(progress) = &p.progress {
            let _ = writeln!(s, "{} progress properties for each run", PROGRESS_PROPERTIES.len());
            for name in PROGRESS_PROPERTIES {
                let _ = writeln!(s, "{name}");
            }
            let _ = writeln!(s, "{} runs", progress.len());
            for samples in progress {
                for sample in samples {
                    for v in sample {
                        let _ = write!(s, "{v},");
                    }
                    s.push(';');
                }
                s.push('\n');
            }
        }
        s.push_str(".\n");
    }
    s
}

/// Whether `path` is a log an earlier export wrote (its first line).
fn is_own_log(path: &Path) -> bool {
    use io::BufRead;
    let Ok(f) = fs::File::open(path) else { return false };
    let mut first = String::new();
    path.extension().is_some_and(|x| x == "log")
        && io::BufReader::new(f).read_line(&mut first).is_ok()
        && first.starts_with(&format!("{LIBRARY} version "))
}

/// Checks that `dir` may receive the logs: absent, or a folder holding
/// nothing but logs of an earlier export (which [`write`] replaces, so that
/// `DIR/*.log` is always exactly this export).
pub fn check_target(dir: &Path) -> Result<(), InputError> {
    let name = dir.display().to_string();
    if !dir.exists() {
        return Ok(());
    }
    if !dir.is_dir() {
        return Err(InputError::new(&name, "--ompl-log", "exists and is not a folder (OMPL's format holds one experiment per file, so the log is a folder of files)"));
    }
    let entries = fs::read_dir(dir).map_err(|e| InputError::new(&name, "--ompl-log", format!("cannot read the folder: {e}")))?;
    for entry in entries.flatten() {
        let p = entry.path();
        if !(p.is_file() && is_own_log(&p)) {
            return Err(InputError::new(
                &name,
                "--ompl-log",
                format!("holds {}, which is not a log of an earlier export; choose a new or empty folder (nothing was changed)", p.display()),
            ));
        }
    }
    Ok(())
}

/// Writes one log per experiment into `dir` (created if absent), each
/// atomically, after removing the logs of an earlier export.
pub fn write(bench: &Benchmark, dir: &Path) -> io::Result<()> {
    fs::create_dir_all(dir)?;
    for entry in fs::read_dir(dir)?.flatten() {
        if is_own_log(&entry.path()) {
            fs::remove_file(entry.path())?;
        }
    }
    for e in &bench.experiments {
        write_atomic(&dir.join(&e.file_name), render(e).as_bytes())?;
    }
    Ok(())
}
