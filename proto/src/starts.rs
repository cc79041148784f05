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

/// One planning query: a start and its goal (DESIGN.md section 16). A
/// sweep's queries are numbered by their place in its list (the listed
/// `starts` and `[random_starts]` are queries sharing the sweep's `goal`);
/// a row's `start_index` is that number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Query {
    pub start: Point,
    pub goal: Point,
}

/// The queries of one goal: its starts and their indices in the sweep's
/// list, in list order. The unit expansion makes jobs of, since every
/// planner here plans towards one goal (the field, the critic, the
/// fast-marching solve and the PRM* roadmap are the goal's).
#[derive(Debug, Clone, PartialEq)]
pub struct GoalGroup {
    pub goal: Point,
    pub starts: Vec<Point>,
    pub indices: Vec<usize>,
}

/// The queries grouped by goal (equal bit for bit), the goals in order of
/// first appearance.
pub fn by_goal(queries: &[Query]) -> Vec<GoalGroup> {
    let mut groups: Vec<GoalGroup> = Vec::new();
    for (i, q) in queries.iter().enumerate() {
        let same = |g: &&mut GoalGroup| g.goal.map(f64::to_bits) == q.goal.map(f64::to_bits);
        match groups.iter_mut().find(same) {
            Some(g) => {
                g.starts.push(q.start);
                g.indices.push(i);
            }
            None => groups.push(GoalGroup { goal: q.goal, starts: vec![q.start], indices: vec![i] }),
        }
    }
    groups
}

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
    fn queries_group_by_goal_in_first_appearance_order_keeping_their_indices() {
        let q = |s: f64, g: f64| Query { start: [s, 0.0], goal: [g, 1.0] };
        let groups = by_goal(&[q(0.0, 5.0), q(1.0, 3.0), q(2.0, 5.0), q(3.0, 4.0), q(4.0, 3.0)]);
        let got: Vec<_> = groups.iter().map(|g| (g.goal[0], g.indices.clone(), g.starts.iter().map(|s| s[0]).collect::<Vec<_>>())).collect();
        assert_eq!(got, vec![(5.0, vec![0, 2], vec![0.0, 2.0]), (3.0, vec![1, 4], vec![1.0, 4.0]), (4.0, vec![3], vec![3.0])]);
        assert!(by_goal(&[]).is_empty());
    }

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
