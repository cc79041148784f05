//! The one planning interface: each method prepares on a problem once and
//! solves it start by start ([`Plan`]), one module per method implementing
//! it for its settings type (from `hapf_proto::methods`). The list of
//! modules is the proto crate's one list ([`hapf_proto::with_methods`]):
//! the module declarations and the dispatch below are generated from it,
//! so a method without a module here (or whose module does not implement
//! [`Plan`]) does not compile, and no arm falls through to a default.
//!
//! The model is OMPL's: the problem ([`crate::problem::Problem`]), its
//! validity checker (the workspace), the objective and the planner are
//! separate types; the harness (`hapf_worker::harness`) times `prepare` and
//! `solve`, scores every outcome under the objective and makes the rows.
//!
//! The design choice: a method's module is a thin adapter from its settings
//! to the numerics, which live by idea in `hapf/` (the controller, the
//! critics, rollouts) and `baselines/` (RRT*, PRM*, fast marching), so that
//! methods share code through those and never through each other.

use crate::field::fielded::Field;
use crate::shared::Shared;
use crate::problem::Problem;
use crate::outcome::Outcome;
use hapf_proto::job::{Planner, TrainingIter};

/// One method's planner in the worker: OMPL's `setup()` and `solve()`.
pub trait Plan {
    /// What [`Plan::prepare`] builds once per job: a trained policy, a
    /// roadmap, a critic; `()` for a single-query planner.
    type Prepared: Send + Sync + 'static;
    /// Whether it flies on the harmonic map (the harness builds the map
    /// before any timing starts).
    const USES_MAP: bool;
    /// Training, roadmap or critic, from the problem and the job's shared
    /// settings (the seed among them). An error fails every row of the
    /// method with it, as the method words it.
    fn prepare(&self, problem: &Problem, shared: &Shared) -> Result<Ready<Self::Prepared>, String>;
    /// The outcome from the start at place `at` of the problem (its sweep
    /// index is `problem.start_index(at)`: RRT* draws one stream per index).
    fn solve(&self, prepared: &Self::Prepared, problem: &Problem, shared: &Shared, at: usize) -> Outcome;
    /// The prepared policy as a field over the workspace (Python's
    /// `Policy`); None for a planner that is no fixed policy.
    fn field(prepared: &Self::Prepared) -> Option<&dyn Field>;
}

/// What `prepare` gives the harness, beside the prepared state: the rows'
/// `iterations` (unless a start has its own), how `train_s` is timed, and
/// the training record for training/.
pub struct Ready<T = PreparedPlanner> {
    pub prepared: T,
    pub iterations: u64,
    pub train_s: TrainTime,
    pub training: Vec<TrainingIter>,
}

/// How a method's rows report `train_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TrainTime {
    /// The wall time of `prepare`.
    Measured,
    /// A preparation shared with another method of the job, timed there
    /// (`online` from the offline weights: the offline training's time).
    Shared(f64),
    /// Nothing is trained: NaN.
    Untrained,
}

impl TrainTime {
    /// The rows' `train_s` [s], given `prepare`'s wall time.
    pub fn seconds(self, measured: f64) -> f64 {
        match self {
            TrainTime::Measured => measured,
            TrainTime::Shared(s) => s,
            TrainTime::Untrained => f64::NAN,
        }
    }
}

impl<T> Ready<T> {
    /// `prepared`, timed, with no iterations and no training record.
    pub fn measured(prepared: T) -> Ready<T> {
        Ready { prepared, iterations: 0, train_s: TrainTime::Measured, training: Vec::new() }
    }

    /// `prepared`, for a method that trains nothing.
    pub fn untrained(prepared: T) -> Ready<T> {
        Ready { prepared, iterations: 0, train_s: TrainTime::Untrained, training: Vec::new() }
    }

    pub fn with_iterations(mut self, iterations: u64) -> Ready<T> {
        self.iterations = iterations;
        self
    }

    /// The same, with the prepared state mapped by `f`.
    pub fn map<U>(self, f: impl FnOnce(T) -> U) -> Ready<U> {
        Ready { prepared: f(self.prepared), iterations: self.iterations, train_s: self.train_s, training: self.training }
    }
}

fn uses_map_of<S: Plan>(_: &S) -> bool {
    S::USES_MAP
}

macro_rules! dispatch {
    ($($variant:ident => $module:ident),* $(,)?) => {
        $(pub mod $module;)*

        /// A planner after `prepare`: its settings and what it prepared.
        pub enum PreparedPlanner {
            $($variant(<hapf_proto::methods::$module::Spec as hapf_proto::methods::MethodSpec>::Settings, <<hapf_proto::methods::$module::Spec as hapf_proto::methods::MethodSpec>::Settings as Plan>::Prepared)),*
        }

        /// Prepares one planner of a job, through its method's module.
        pub fn prepare(planner: &Planner, problem: &Problem, shared: &Shared) -> Result<Ready, String> {
            match planner {
                $(Planner::$variant(s) => Plan::prepare(s, problem, shared).map(|r| r.map(|p| PreparedPlanner::$variant(*s, p))),)*
            }
        }

        /// Whether the planner flies on the harmonic map.
        pub fn uses_map(planner: &Planner) -> bool {
            match planner {
                $(Planner::$variant(s) => uses_map_of(s),)*
            }
        }

        impl PreparedPlanner {
            /// The outcome from the start at place `at`.
            pub fn solve(&self, problem: &Problem, shared: &Shared, at: usize) -> Outcome {
                match self {
                    $(PreparedPlanner::$variant(s, p) => Plan::solve(s, p, problem, shared, at),)*
                }
            }

            /// The prepared policy as a field, if it is one.
            pub fn field(&self) -> Option<&dyn Field> {
                match self {
                    $(PreparedPlanner::$variant(_, p) => field_of::<<hapf_proto::methods::$module::Spec as hapf_proto::methods::MethodSpec>::Settings>(p),)*
                }
            }
        }
    };
}

fn field_of<S: Plan>(p: &S::Prepared) -> Option<&dyn Field> {
    S::field(p)
}

hapf_proto::with_methods!(dispatch);
