//! Statistics: Wilcoxon signed-rank, bootstrap.
