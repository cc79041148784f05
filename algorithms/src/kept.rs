//! What a worker process keeps between jobs: the last value built for a
//! key ([`KeepLast`]), so that the next job on the same workspace reuses
//! it. PRM*'s milestones (keyed by workspace, count and seed) and the
//! visibility graph (keyed by workspace) are kept this way; a sweep's jobs
//! are grouped by goal, and both are the same for every goal.

use std::sync::{Arc, Mutex, MutexGuard};

/// One kept (key, value) at most, behind a lock that is not held while a
/// value is built: two jobs that miss at once both build (the same value,
/// built from the same key) and the second's is kept.
pub struct KeepLast<K, V> {
    slot: Mutex<Option<(K, Arc<V>)>>,
}

impl<K: PartialEq + Clone, V> KeepLast<K, V> {
    pub const fn new() -> KeepLast<K, V> {
        KeepLast { slot: Mutex::new(None) }
    }

    fn slot(&self) -> MutexGuard<'_, Option<(K, Arc<V>)>> {
        self.slot.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// The kept value when its key is `key`, else `build()`'s, then kept in
    /// its place (a failed build keeps what was there).
    pub fn get_or_build<E>(&self, key: &K, build: impl FnOnce() -> Result<V, E>) -> Result<Arc<V>, E> {
        if let Some((k, v)) = self.slot().as_ref() {
            if k == key {
                return Ok(Arc::clone(v));
            }
        }
        let v = Arc::new(build()?);
        *self.slot() = Some((key.clone(), Arc::clone(&v)));
        Ok(v)
    }

    /// Drops the kept value.
    pub fn release(&self) {
        *self.slot() = None;
    }

    /// `f` of the kept value, 0 when none (its memory, for the worker's cap).
    pub fn measure(&self, f: impl FnOnce(&V) -> u64) -> u64 {
        self.slot().as_ref().map_or(0, |(_, v)| f(v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_key_reuses_another_rebuilds_and_a_failed_build_keeps_the_old() {
        let keep: KeepLast<u32, String> = KeepLast::new();
        let mut builds = 0;
        let mut get = |k: u32, fail: bool| {
            keep.get_or_build(&k, || {
                builds += 1;
                if fail { Err("no") } else { Ok(format!("v{k}")) }
            })
        };
        let a = get(1, false).unwrap();
        let b = get(1, false).unwrap();
        assert!(Arc::ptr_eq(&a, &b));
        assert_eq!(*get(2, false).unwrap(), "v2");
        assert!(get(3, true).is_err());
        assert_eq!(*get(2, false).unwrap(), "v2", "the failed build left v2 kept");
        drop(get);
        assert_eq!(builds, 3);
        assert_eq!(keep.measure(|v| v.len() as u64), 2);
        keep.release();
        assert_eq!(keep.measure(|v| v.len() as u64), 0);
    }
}
