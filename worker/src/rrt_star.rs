//! RRT* baseline (DESIGN.md section 9).
