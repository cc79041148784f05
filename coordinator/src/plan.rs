//! In-process execution of a sweep.
