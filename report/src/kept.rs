//! Which side files the journal keeps, decided once from the whole sweep's
//! jobs, by the rules the figures draw by: so a shard keeps exactly its
//! part of what the merged report draws, and `plan`, `run` and `merge`
//! give the same folder.
//!
//! - RRT* trees ([`drawn`]): of each configuration and start, the row of
//!   the lowest seed (then the lowest job id), for the first
//!   [`MANY_STARTS`] starts; `plots/tree.rs` draws those rows' trees.
//! - The map picture (`map/`, drawn by `plots/map.rs`): of the job with the
//!   lowest id among those that build the map
//!   ([`MapPicture::comes_with`]); the map is the same for every job of a
//!   sweep (one workspace, one `[map]`), and each such job sends it.
//!
//! It is a leaf of the coordinator: the journal and the plots both use it,
//! and it uses neither.

use crate::axes::MANY_STARTS;
use hapf_proto::job::{Job, MapPicture};
use std::collections::{BTreeMap, HashSet};

/// An RRT* row as the tree rule sees it.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct TreeKey {
    pub config: String,
    pub start: usize,
    pub seed: u64,
    pub job: String,
}

/// The RRT* rows whose tree is drawn, in (configuration, start) order: of
/// each configuration and start the row with the lowest seed (then the
/// lowest job id: runs.csv order, the row `Ctx::first_row` picks), for the
/// first [`MANY_STARTS`] starts of each configuration (random starts give
/// hundreds, and a figure each would bury the report). `items` are the
/// RRT* rows, as `key` sees them.
pub fn drawn<T>(items: impl IntoIterator<Item = T>, key: impl Fn(&T) -> TreeKey) -> Vec<T> {
    let mut best: BTreeMap<(String, usize), ((u64, String), T)> = BTreeMap::new();
    for item in items {
        let k = key(&item);
        let rank = (k.seed, k.job);
        match best.entry((k.config, k.start)) {
            std::collections::btree_map::Entry::Vacant(e) => {
                e.insert((rank, item));
            }
            std::collections::btree_map::Entry::Occupied(mut e) if rank < e.get().0 => {
                e.insert((rank, item));
            }
            std::collections::btree_map::Entry::Occupied(_) => {}
        }
    }
    let mut per_config: BTreeMap<String, usize> = BTreeMap::new();
    best.into_iter()
        .filter(|((config, _), _)| {
            let k = per_config.entry(config.clone()).or_default();
            *k += 1;
            *k <= MANY_STARTS
        })
        .map(|(_, (_, item))| item)
        .collect()
}

/// What the journal keeps of the side data that only figures read: the
/// (job, start) pairs whose RRT* tree is written, and the job whose map
/// picture is. Built from the whole sweep's jobs, not a shard's.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Kept {
    trees: HashSet<(String, usize)>,
    map_job: Option<String>,
}

impl Kept {
    pub fn of_jobs(jobs: &[Job]) -> Kept {
        let rrt = jobs.iter().filter(|j| j.method_tags().iter().any(|m| m.info().anytime));
        let items = rrt.flat_map(|j| j.start_indices.iter().map(move |&s| (j, s)));
        let key = |(j, s): &(&Job, usize)| TreeKey { config: j.config.clone(), start: *s, seed: j.seed, job: j.id.clone() };
        let trees = drawn(items, key).into_iter().map(|(j, s)| (j.id.clone(), s)).collect();
        let map_job = jobs.iter().filter(|j| MapPicture::comes_with(j)).map(|j| j.id.clone()).min();
        Kept { trees, map_job }
    }

    /// Whether the tree of `job` from start `start` is kept.
    pub fn keeps_tree(&self, job: &str, start: usize) -> bool {
        self.trees.contains(&(job.to_string(), start))
    }

    /// Whether `job`'s map picture is the one written.
    pub fn keeps_map(&self, job: &str) -> bool {
        self.map_job.as_deref() == Some(job)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hapf_proto::job::Method;

    #[test]
    fn one_map_job_of_the_whole_sweep_is_kept_and_every_shard_agrees() {
        let mut jobs: Vec<Job> = ["0c", "0a", "0b"]
            .iter()
            .map(|id| hapf_proto::fixtures::unit_square_job(id, "c", vec![Method::Harmonic, Method::RrtStar]))
            .collect();
        jobs.push(hapf_proto::fixtures::unit_square_job("00", "c", vec![Method::RrtStar, Method::Optimal]));
        let kept = Kept::of_jobs(&jobs);
        // The lowest id among the jobs that build a map; "00" builds none.
        assert!(kept.keeps_map("0a"));
        assert_eq!(jobs.iter().filter(|j| kept.keeps_map(&j.id)).count(), 1);
        // A shard is filtered after the decision: the kept job is kept there too.
        let shard: Vec<Job> = jobs.iter().filter(|j| j.id != "0b").cloned().collect();
        assert_eq!(Kept::of_jobs(&jobs).keeps_map("0a"), Kept::of_jobs(&shard).keeps_map("0a"));
        let baselines_only = Kept::of_jobs(&jobs[3..]);
        assert!(!baselines_only.keeps_map("00"), "a sweep of baselines builds no map");
    }
}
