//! The thesis's learning (DESIGN.md sections 5-6; thesis sections 3.2-3.3
//! and chapter 4):
//! the gains k of the harmonic controller tuned towards the HJB optimum.
//! - [`basis`]: the RBF value function V(p) = Σ w_j φ_j(p) (thesis section 3.3.1);
//! - [`samples`]: the states policy evaluation is fitted on;
//! - [`training`]: offline policy iteration (`offline`: successive approximation,
//!   thesis sections 3.2.3 and 3.3),
//!   and the value field written beside its rows;
//! - [`online`]: the online adaptive law (`online`, thesis chapter 4).

pub mod basis;
pub mod samples;
pub mod training;
pub mod online;
