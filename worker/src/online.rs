//! The online adaptive law (DESIGN.md section 7).
