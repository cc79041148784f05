//! Versioned wire messages between coordinator and workers (filled in by the sweep service).
