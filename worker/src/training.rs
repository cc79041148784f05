//! Offline policy iteration (DESIGN.md section 6).
