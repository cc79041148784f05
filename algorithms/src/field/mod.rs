//! The harmonic potential field (DESIGN.md sections 4, 7, 15 and 16; thesis
//! chapter 3): what `harmonic` flies as it is, and what every other field
//! method flies with its own gains.
//! - [`controller`]: u = P(p) k with its circulation columns, safe for
//!   k > 0 (thesis eqs. 3.1-3.4; DESIGN.md section 4);
//! - [`tau`]: the speed factor τ(p) = Π tanh |f − V_i|² (thesis eq. 3.3),
//!   and its scale-aware form (section 16);
//! - [`rollout`]: closed-loop rollouts with their budgets (section 7);
//! - [`supervision`]: what stops a learned actor's stalled rollout;
//! - [`fielded`]: a field method's policy as it prepared it once a job,
//!   flown from each start (and Python's `Policy`).

pub mod controller;
pub mod tau;
pub mod rollout;
pub mod supervision;
pub mod fielded;
