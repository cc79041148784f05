//! report.md.
