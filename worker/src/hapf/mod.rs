//! The harmonic potential field method (DESIGN.md sections 4-7, thesis
//! chapters 3-4): the parametrised controller u = P(p) k, the RBF value
//! basis and its samples, offline policy iteration, the online adaptive
//! law, and closed-loop rollouts; [`fielded`] is a policy method prepared on the
//! shared map, flown from each start.

pub mod controller;
pub mod tau;
pub mod basis;
pub mod samples;
pub mod training;
pub mod online;
pub mod rollout;
pub mod fielded;
pub mod box_projection;
pub mod supervision;
pub mod ceiling;
pub mod energy;
pub mod roadmap;
