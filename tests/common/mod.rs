//! Helpers shared by the integration tests.
#![allow(dead_code)]

use hapf_proto::workspace::Workspace;
use std::path::{Path, PathBuf};

/// A file shipped under experiments/.
pub fn experiments(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments").join(rel)
}

/// The shipped non-convex workspace (a U-shaped room).
pub fn nonconvex_ws() -> Workspace {
    Workspace::load(&experiments("workspaces/nonconvex.toml")).unwrap()
}

/// `count` seeded starts with clearance > 0.05, uniform in the workspace
/// (the library's ChaCha8 sampler, so the set is fixed by the seed).
pub fn random_starts(ws: &Workspace, count: usize, seed: u64) -> Vec<[f64; 2]> {
    hapf_worker::hapf::samples::uniform(ws, count, 0.05, seed, &|_| true).unwrap().iter().map(|p| [p.x, p.y]).collect()
}
