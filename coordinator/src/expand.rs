//! Sweep expansion into jobs.
