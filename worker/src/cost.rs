//! The common cost functional (DESIGN.md section 8).
