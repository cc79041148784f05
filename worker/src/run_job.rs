//! Runs one job: every method from every start.
