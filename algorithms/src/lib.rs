//! The planning algorithms of hapf, as a library with no IPC, no rows and
//! no files: everything arrives as a [`problem::Problem`] and the job's
//! settings, and every method answers with an outcome per start. Folders
//! name the ideas:
//! - [`map`]: the harmonic map q: W -> punctured disk and the plane map v
//!   (DESIGN.md sections 2-3);
//! - [`hapf`]: the harmonic potential field: controller, basis, samples,
//!   training, the online law, rollouts, and the critics beyond the thesis
//!   (sections 4-7, 13-16);
//! - [`cost`]: the one functional every method is scored by (section 8);
//! - [`ode`]: Dormand–Prince 5(4);
//! - [`baselines`]: RRT*, PRM* and the fast-marching optimum (section 9);
//! - [`problem`]: what to solve (OMPL's ProblemDefinition): the workspace,
//!   the objective, the goal and the starts;
//! - [`methods`]: the one planning interface (`prepare`, `solve`), one
//!   module per method, the adapter from its settings to the numerics above;
//! - [`outcome`]: what a method's `solve` gives for one start;
//! - [`shared`]: what the methods of one job share (the map, the offline
//!   training).
//!
//! The rows are made by the worker's harness (`hapf_worker::harness`).

pub mod map;
pub mod ode;
pub mod hapf;
pub mod cost;
pub mod baselines;
pub mod problem;
pub mod outcome;
pub mod shared;
pub mod methods;
