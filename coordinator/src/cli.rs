//! The command line: `coordinator run | plan | merge | export | probe | import`.
//!
//! Exit status: 0 on success, 2 for bad input (a message naming the file,
//! the field and the problem; clap's usage errors are 2 as well), 1 for a
//! failure while running (an I/O error writing results, say).

use clap::{Parser, Subcommand};
use hapf_proto::InputError;
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(
    name = "coordinator",
    version,
    about = about(),
    long_about = format!(
        "{}.\n\n\
Expands a sweep file into jobs, runs them (in worker processes over iceoryx2 with `run`, or in this process with \
`plan`), and writes runs.csv, summary.csv, report.md and plots/*.svg into the output folder.",
        about()
    ),
    after_long_help = methods_help()
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a sweep with worker processes over iceoryx2 shared memory.
    Run {
        /// The sweep file (TOML).
        sweep: PathBuf,
        /// Output folder [default: results/<sweep name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker processes [default: one per core].
        #[arg(long)]
        workers: Option<usize>,
        /// Continue the sweep already in --out: run only the jobs missing from its runs.csv.
        #[arg(long)]
        resume: bool,
        /// Run only shard I of N (0-based), chosen by the stable job id; merge the shards later.
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        /// Also detail this configuration in report.md (repeatable); the best of each method always is.
        #[arg(long, value_name = "CONFIG")]
        detail: Vec<String>,
    },
    /// Run a sweep in this one process (no IPC): for debugging and for comparing against `run`.
    Plan {
        /// The sweep file (TOML).
        sweep: PathBuf,
        /// Output folder [default: results/<sweep name>-plan].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also detail this configuration in report.md (repeatable); the best of each method always is.
        #[arg(long, value_name = "CONFIG")]
        detail: Vec<String>,
        /// Continue the sweep already in --out: run only the jobs missing from its runs.csv.
        #[arg(long)]
        resume: bool,
    },
    /// Merge the output folders of shards into one folder and one report.
    Merge {
        /// The shard output folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The merged output folder.
        #[arg(long)]
        out: PathBuf,
        /// Also detail this configuration in report.md (repeatable); the best of each method always is.
        #[arg(long, value_name = "CONFIG")]
        detail: Vec<String>,
    },
    /// Write a finished or merged output folder in OMPL's benchmark format, for Planner Arena.
    Export {
        /// The output folder (of run, plan or merge).
        dir: PathBuf,
        /// Folder for OMPL's benchmark logs, one per experiment (cost configuration and start).
        #[arg(long, value_name = "FOLDER")]
        ompl_log: Option<PathBuf>,
        /// The SQLite database OMPL's ompl_benchmark_statistics.py makes from those logs, written directly.
        #[arg(long, value_name = "FILE")]
        ompl_db: Option<PathBuf>,
    },
    /// Read another tool's problem files into DIR/workspace.toml and a runnable DIR/sweep.toml.
    Import {
        #[command(subcommand)]
        format: ImportFormat,
    },
    /// Evaluate the harmonic map at points: reads x,y rows, writes x,y,inside,qx,qy,j11,j12,j21,j22.
    Probe {
        /// The workspace file (TOML).
        workspace: PathBuf,
        /// CSV of points, one `x,y` per line (a header line is allowed).
        #[arg(long)]
        points: PathBuf,
        /// Write the punctures `k,Qx,Qy` here instead of to stderr.
        #[arg(long)]
        punctures: Option<PathBuf>,
    },
}

/// The formats `coordinator import` reads (one module each under import/).
#[derive(Subcommand)]
enum ImportFormat {
    /// OMPL's 2-D circles problem (circle_obstacles.txt and circle_queries.txt of OMPL's tests/resources):
    /// the disks as obstacles, the bounds their bounding box grown by --margin, every query in the sweep.
    #[command(name = "ompl-circles")]
    OmplCircles {
        /// The obstacles file: `units: meter`, a header `x y r`, then one `id x y r` a line.
        obstacles: PathBuf,
        /// The queries file: `i start: x y` then `i goal: x y` for each query.
        queries: PathBuf,
        /// The folder to write (new, or empty): workspace.toml and sweep.toml.
        #[arg(long)]
        out: PathBuf,
        /// Metres the bounds extend beyond the disks' bounding box on every side (> 0: OMPL's disks touch its box).
        #[arg(long, default_value_t = crate::import::ompl_circles::DEFAULT_MARGIN, allow_negative_numbers = true)]
        margin: f64,
    },
    /// A MovingAI grid map (.map) and optionally its scenarios (.scen): one workspace and sweep for each free
    /// region a scenario lies in (DIR/<name>_c<k>/ when there are several), or random starts without --scen.
    #[command(name = "movingai")]
    Movingai {
        /// The map: `type octile`, `height H`, `width W`, `map`, then H rows of W characters (`.GS` free, `@OTW` blocked).
        map: PathBuf,
        /// The scenarios: `version 1`, then `bucket map width height sx sy gx gy optimal_length` a line.
        #[arg(long)]
        scen: Option<PathBuf>,
        /// The folder to write (new, or empty).
        #[arg(long)]
        out: PathBuf,
        /// The cell size in metres (> 0).
        #[arg(long, default_value_t = crate::import::movingai::DEFAULT_RESOLUTION, allow_negative_numbers = true)]
        resolution: f64,
    },
    /// A ROS map_server map (YAML and its PGM or PNG image, trinary, unknown cells blocked): the largest free
    /// region as the workspace, a sweep of random starts to its deepest cell.
    #[command(name = "ros")]
    Ros {
        /// The YAML file: image, resolution, origin [x, y, 0], negate, occupied_thresh, free_thresh (mode: trinary).
        yaml: PathBuf,
        /// The folder to write (new, or empty).
        #[arg(long)]
        out: PathBuf,
    },
}

/// The success message of a grid import: the files written, folder by folder.
fn wrote(folders: &[PathBuf]) -> String {
    let files: Vec<String> = folders.iter().flat_map(|d| [d.join("workspace.toml"), d.join("sweep.toml")]).map(|p| p.display().to_string()).collect();
    if folders.len() > 1 {
        format!("hapf import: the scenarios lie in {} separate free regions of the map, one folder each; wrote {}", folders.len(), files.join(", "))
    } else {
        format!("hapf import: wrote {}", files.join(" and "))
    }
}

/// The one line of `--help`: what hapf compares against (the reference planner).
fn about() -> String {
    format!("hapf: harmonic potential fields tuned towards the HJB optimum, against {}, at sweep scale", hapf_proto::methods::Method::reference().display())
}

/// The `methods = [...]` a sweep file may name, from the method registry.
fn methods_help() -> String {
    let mut s = String::from("Methods (a sweep file's `methods = [...]`):\n");
    for m in hapf_proto::methods::Method::ALL {
        s.push_str(&format!("  {:<10} {}\n", m.name(), m.info().summary));
    }
    s
}

/// The default output folder for a sweep file: results/<sweep name>.
fn default_out(sweep: &Path, suffix: &str) -> Result<PathBuf, InputError> {
    let s = hapf_proto::sweep::Sweep::load(sweep)?;
    Ok(PathBuf::from("results").join(format!("{}{suffix}", s.name)))
}

fn input_error(e: &InputError) -> i32 {
    eprintln!("error: {e}");
    2
}

/// Prints the error and returns its exit status (2 bad input, 1 runtime).
fn failed(e: &hapf_proto::Error) -> i32 {
    eprintln!("error: {e}");
    e.exit_code()
}

/// What the coordinator needs of the worker crate (the algorithms), which
/// it does not depend on: the root binary (`coordinator/main.rs`) passes it
/// in. `run` needs neither: its jobs run in worker processes.
pub struct Backend {
    /// `plan`'s in-process job runner (the one the worker process calls).
    pub run_job: crate::plan::JobRunner,
    /// `probe`'s harmonic map.
    pub build_map: crate::probe::MapBuilder,
}

/// Runs the command line and returns the exit status.
pub fn main(backend: &Backend) -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    match cli.command {
        Command::Plan { sweep, out, resume, detail } => {
            let out = match out.map_or_else(|| default_out(&sweep, "-plan"), Ok) {
                Ok(o) => o,
                Err(e) => return input_error(&e),
            };
            match crate::plan::plan(&sweep, &out, resume, &detail, backend.run_job) {
                Ok(_) => 0,
                Err(e) => failed(&e),
            }
        }
        Command::Run { sweep, out, workers, resume, shard, detail } => {
            let out = match out.map_or_else(|| default_out(&sweep, ""), Ok) {
                Ok(o) => o,
                Err(e) => return input_error(&e),
            };
            if workers == Some(0) {
                return input_error(&InputError::new("command line", "--workers", "must be at least 1"));
            }
            let shard = match shard.map(|s| crate::shard::parse_shard(&s)).transpose() {
                Ok(s) => s,
                Err(p) => return input_error(&InputError::new("command line", "--shard", p)),
            };
            let mut opts = crate::service::RunOptions::new(sweep, out);
            opts.workers = workers;
            opts.resume = resume;
            opts.shard = shard;
            opts.detail = detail;
            match crate::service::run(&opts) {
                Ok(_) => 0,
                Err(e) => failed(&e),
            }
        }
        Command::Merge { dirs, out, detail } => match crate::shard::merge(&dirs, &out, &detail) {
            Ok(_) => 0,
            Err(e) => failed(&e),
        },
        Command::Export { dir, ompl_log, ompl_db } => match hapf_report::export::export(&dir, ompl_log.as_deref(), ompl_db.as_deref()) {
            Ok(_) => 0,
            Err(e) => {
                eprintln!("error: {e}");
                e.exit_code()
            }
        },
        Command::Import { format: ImportFormat::OmplCircles { obstacles, queries, out, margin } } => {
            match crate::import::ompl_circles::import(&obstacles, &queries, &out, margin) {
                Ok(()) => {
                    eprintln!("hapf import: wrote {} and {}", out.join("workspace.toml").display(), out.join("sweep.toml").display());
                    0
                }
                Err(e) => failed(&e),
            }
        }
        Command::Import { format: ImportFormat::Movingai { map, scen, out, resolution } } => {
            match crate::import::movingai::import(&map, scen.as_deref(), &out, resolution) {
                Ok(folders) => {
                    eprintln!("{}", wrote(&folders));
                    0
                }
                Err(e) => failed(&e),
            }
        }
        Command::Import { format: ImportFormat::Ros { yaml, out } } => match crate::import::ros::import(&yaml, &out) {
            Ok(folders) => {
                eprintln!("{}", wrote(&folders));
                0
            }
            Err(e) => failed(&e),
        },
        Command::Probe { workspace, points, punctures } => {
            let stdout = std::io::stdout();
            let stderr = std::io::stderr();
            let mut out = std::io::BufWriter::new(stdout.lock());
            let mut err = stderr.lock();
            let r = crate::probe::probe(&workspace, &points, punctures.as_deref(), backend.build_map, &mut out, &mut err);
            drop(out);
            match r {
                Ok(()) => 0,
                Err(e) => input_error(&e),
            }
        }
    }
}
