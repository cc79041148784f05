//! summary.csv.
