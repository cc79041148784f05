//! Rollouts of the closed loop (DESIGN.md section 7).
