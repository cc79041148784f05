//! Runs the HAPF methods of a job.
