//! The planning algorithms of hapf, as a library with no IPC, no rows and
//! no files: everything arrives as a [`problem::Problem`] and the job's
//! settings, and every method answers with an outcome per start. Folders
//! name the ideas:
//! - [`map`]: the harmonic map q: W -> punctured disk and the plane map v
//!   (DESIGN.md sections 2-3);
//! - [`field`]: the harmonic potential field every field method flies: the
//!   controller u = P(p) k, its speed factor τ, rollouts and supervision
//!   (sections 4, 7, 15-16; thesis chapter 3);
//! - [`thesis`]: the thesis's learning: the RBF value basis, its samples,
//!   offline policy iteration and the online adaptive law (sections 5-6;
//!   thesis sections 3.2-3.3 and chapter 4);
//! - [`box_projection`]: the methods beyond the thesis: the safe
//!   box-projection actor and the critics it follows (fast marching,
//!   energy policy iteration, the sample graph; sections 13 and 15);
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
pub mod field;
pub mod thesis;
pub mod box_projection;
pub mod cost;
pub mod baselines;
pub mod problem;
pub mod outcome;
pub mod shared;
pub mod kept;
pub mod methods;
