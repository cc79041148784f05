//! What each method runs: one module per method, each implementing
//! [`Plan`] for its settings type (from `hapf_proto::methods`). The list of
//! modules is the proto crate's one list ([`hapf_proto::with_methods`]):
//! the module declarations and the dispatch below are generated from it,
//! so a method without a module here (or whose module does not implement
//! [`Plan`]) does not compile, and no arm falls through to a default.
//!
//! The design choice: a method's module is a thin adapter from its settings
//! to the numerics, which live by idea in `hapf/` (the controller, the
//! critics, rollouts) and `baselines/` (RRT*, PRM*, fast marching), so that
//! methods share code through those and never through each other.

use hapf_proto::job::{Job, JobResult, Planner};

/// One method's planner in the worker.
pub trait Plan {
    /// Its rows (one per start of `job`, `failed` with a reason where the
    /// method fails numerically) and side data: paths, training records,
    /// anytime curves.
    fn plan(&self, job: &Job) -> JobResult;
}

macro_rules! dispatch {
    ($($variant:ident => $module:ident),* $(,)?) => {
        $(pub mod $module;)*

        /// Runs one planner of a job, through its method's module.
        pub fn plan(job: &Job, planner: &Planner) -> JobResult {
            match planner {
                $(Planner::$variant(s) => Plan::plan(s, job),)*
            }
        }
    };
}

hapf_proto::with_methods!(dispatch);
