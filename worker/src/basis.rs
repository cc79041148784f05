//! Gaussian RBF basis (DESIGN.md section 5).
