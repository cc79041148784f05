//! Runs the baseline methods of a job.
