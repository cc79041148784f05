//! The harmonic potential field and every method that steers it (DESIGN.md
//! sections 4-7, 13, 15 and 16; thesis chapters 3-4):
//! - the field: the parametrised controller u = P(p) k with its
//!   circulation columns ([`controller`]), its speed factor τ ([`tau`]),
//!   closed-loop rollouts with their budgets ([`rollout`]), and the
//!   supervision of a learned actor's stalled rollout ([`supervision`]);
//! - the thesis's methods: the RBF value basis and its samples ([`basis`],
//!   [`samples`]), offline policy iteration ([`training`]) and the online
//!   adaptive law ([`online`]); [`fielded`] is a field method's policy as
//!   it prepared it once a job, flown from each start (and Python's
//!   `Policy`);
//! - the methods beyond the thesis: the safe box-projection actor
//!   ([`box_projection`]) and the critics it follows, the fast-marching value
//!   ([`ceiling`]), energy policy iteration ([`energy`]) and Bellman backups
//!   on the sample graph ([`roadmap`]).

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
