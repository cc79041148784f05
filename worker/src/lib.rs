//! The hapf method as a library, plus the worker's job loop.
//!
//! Everything a job needs arrives in a [`hapf_proto::job::Job`]: this crate
//! never reads a user's file. Folders name the ideas:
//! - [`map`]: the harmonic map q: W -> punctured disk and the plane map v
//!   (DESIGN.md sections 2-3);
//! - [`hapf`]: the harmonic potential field method itself: controller,
//!   basis, samples, training, the online law and rollouts (sections 4-7);
//! - [`cost`]: the one functional every method is scored by (section 8);
//! - [`baselines`]: RRT*, PRM* and the fast-marching optimum (section 9);
//! - [`problem`]: what to solve (OMPL's ProblemDefinition): the workspace,
//!   the objective, the goal and the starts;
//! - [`methods`]: the one planning interface (`prepare`, `solve`), one
//!   module per method, the adapter from its settings to the numerics above;
//! - [`harness`]: the one place where rows are made: it times `prepare` and
//!   `solve` and scores every outcome under the objective;
//! - [`run_job`]: one job to one result, the single entry point of `plan`
//!   and of the worker;
//! - [`service`]: the worker process and the iceoryx2 transport that the
//!   coordinator shares.

pub mod map;
pub mod ode;
pub mod hapf;
pub mod cost;
pub mod baselines;
pub mod problem;
pub mod methods;
pub mod harness;
pub mod run_job;
pub mod service;
