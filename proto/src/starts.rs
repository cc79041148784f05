//! Start sets: the starts a sweep runs every method from (DESIGN.md section
//! 14). Beside the listed `starts`, a sweep may ask for `[random_starts]
//! count, seed, min_clearance`: seeded uniform draws in the free space, kept
//! `min_clearance` from every boundary. The draws depend only on the
//! workspace and these three numbers, so every method and configuration of
//! the sweep, every worker and every shard sees the same starts.

use crate::geometry::Point;
use crate::workspace::Workspace;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The most random starts a sweep may ask for (each start is a row per
/// method, configuration and seed).
pub const MAX_RANDOM_STARTS: usize = 100_000;

/// Draws per start before giving up: a free space thinner than 1/1000 of
/// its bounding box is not one to sample by rejection.
const DRAWS_PER_START: usize = 1000;

/// `count` points uniform in the part of the free space whose clearance is
/// at least `min_clearance` (rejection from the bounding box, ChaCha8 seeded
/// by `seed`). Err says how many were found when the region is too thin.
pub fn random_starts(ws: &Workspace, count: usize, seed: u64, min_clearance: f64) -> Result<Vec<Point>, String> {
    let [x0, y0, x1, y1] = ws.bbox();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(count);
    for _ in 0..count.saturating_mul(DRAWS_PER_START) {
        if out.len() == count {
            break;
        }
        let p = [rng.random_range(x0..x1), rng.random_range(y0..y1)];
        if ws.clearance(p) >= min_clearance && ws.clearance(p) > 0.0 {
            out.push(p);
        }
    }
    if out.len() < count {
        return Err(format!(
            "found only {} of {count} points with clearance >= {min_clearance} in {} draws: the free space of `{}` is too thin for that clearance",
            out.len(),
            count * DRAWS_PER_START,
            ws.name
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_starts_are_seeded_free_and_clear() {
        let ws = crate::fixtures::thesis_workspace();
        let a = random_starts(&ws, 200, 7, 0.1).unwrap();
        assert_eq!(a, random_starts(&ws, 200, 7, 0.1).unwrap(), "same seed, same starts");
        assert_ne!(a, random_starts(&ws, 200, 8, 0.1).unwrap());
        assert!(a.iter().all(|p| ws.clearance(*p) >= 0.1));
        // A prefix property: more starts keep the first ones.
        assert_eq!(&random_starts(&ws, 300, 7, 0.1).unwrap()[..200], &a[..]);
        // Spread over the square: every quadrant gets its share.
        for q in 0..4 {
            let n = a.iter().filter(|p| (p[0] > 0.0) as usize + 2 * ((p[1] > 0.0) as usize) == q).count();
            assert!(n > 30, "quadrant {q}: {n} of 200");
        }
        assert!(random_starts(&ws, 5, 0, 6.0).unwrap_err().contains("too thin"));
    }
}
