//! Shards and merge.
