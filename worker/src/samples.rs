//! Training samples (DESIGN.md section 5).
