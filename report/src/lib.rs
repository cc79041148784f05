//! hapf's reading of an output folder: everything derived from runs.csv
//! and its side files, rewritten whole each time (DESIGN.md section 10).
//! It runs no plan and talks to no process; the coordinator calls it after
//! a sweep, a merge or `report`, and Python reads runs.csv through it.
//! - [`output`]: the folder's files, how they are written (atomically) and
//!   read back by header name; [`kept`]: which rows keep a tree;
//! - [`summary`]: summary.csv, one line per (configuration, method);
//! - [`report`]: report.md, with paired statistics against the reference
//!   planner ([`stats`]: the Wilcoxon signed-rank test, our own);
//! - [`plots`]: the SVG figures (plotters);
//! - [`export`]: OMPL's benchmark log and a Planner Arena database;
//! - [`axes`], [`ctx`], [`format`]: the swept axes, the report's shared
//!   context, and number formatting.

pub mod axes;
pub mod ctx;
pub mod export;
pub mod format;
pub mod kept;
pub mod output;
pub mod plots;
pub mod report;
pub mod stats;
pub mod summary;

pub use report::{write_reports, write_reports_with};
