//! Fast-marching optimal reference (DESIGN.md section 9).
