//! The hapf method as a library, plus the worker's job loop.
//!
//! Everything a job needs arrives in a [`hapf_proto::job::Job`]: this crate
//! never reads a user's file. Modules follow the thesis and DESIGN.md:
//! the harmonic map and the plane map (sections 2-3), the controller (4),
//! basis and samples (5), training (6), rollouts and the online law (7),
//! the common cost (8), and the baselines (9).

pub mod disk_plane;
pub mod harmonic_map;

pub mod basis;
pub mod controller;
pub mod ode;
pub mod online;
pub mod rollout;
pub mod samples;
pub mod training;
pub mod hapf_job;

pub mod cost;
pub mod eikonal;
pub mod rrt_star;
pub mod baselines;

pub mod job_loop;
pub mod run_job;
