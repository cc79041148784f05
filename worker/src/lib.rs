//! The hapf method as a library, plus the worker's job loop.
//!
//! Everything a job needs arrives in a [`hapf_proto::job::Job`]: this crate
//! never reads a user's file. Folders name the ideas:
//! - [`map`]: the harmonic map q: W -> punctured disk and the plane map v
//!   (DESIGN.md sections 2-3);
//! - [`hapf`]: the harmonic potential field method itself: controller,
//!   basis, samples, training, the online law and rollouts (sections 4-7);
//! - [`cost`]: the one functional every method is scored by (section 8);
//! - [`baselines`]: RRT* and the fast-marching optimum (section 9);
//! - [`methods`]: one module per method, the adapter from its settings to
//!   the numerics above;
//! - [`run_job`]: one job to one result, the single entry point of `plan`
//!   and of the worker;
//! - [`service`]: the worker process and the iceoryx2 transport that the
//!   coordinator shares.

pub mod map;
pub mod ode;
pub mod hapf;
pub mod cost;
pub mod baselines;
pub mod methods;
pub mod run_job;
pub mod service;
