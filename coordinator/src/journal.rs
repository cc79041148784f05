//! The runs.csv journal and resume.
