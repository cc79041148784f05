//! The parametrised harmonic controller (DESIGN.md section 4).
