//! The exact length optimum (`baselines::visibility`) on MovingAI maps as
//! `coordinator import movingai` writes them (issue 30): seeded random
//! maps generated here, their scenarios between cell centres, and queries
//! between grid vertices (the "held-out any-angle" convention), against
//! references computed independently in this file:
//! - MovingAI's octile optimum (8-connected Dijkstra, no corner cutting),
//!   an upper bound: its path is free in the imported workspace;
//! - the straight-line distance, a lower bound;
//! - a brute-force any-angle search (Dijkstra over every grid corner and
//!   the two endpoints, with an exact line-of-sight test against the
//!   closed blocked squares), which the exact optimum must equal up to the
//!   EPS growth of the blocked cells (the bound is stated at `growth_bound`).

use hapf_algorithms::baselines::visibility::VisibilityGraph;
use hapf_coordinator::import::movingai::{parse_map, parse_scen};
use hapf_coordinator::import::occupancy::{render_workspace, Grid, EPS};
use hapf_proto::geometry::Point;
use hapf_proto::workspace::Workspace;
use std::collections::BinaryHeap;

#[path = "common/splitmix.rs"]
mod splitmix;
use splitmix::Rng;

/// A `.map` text: w x h cells, random rectangles of 1-3 cells until a
/// quarter is blocked (many pinches, walls and one-cell corridors).
fn random_map(w: usize, h: usize, seed: u64) -> String {
    let mut rng = Rng(seed);
    let mut b = vec![false; w * h];
    while b.iter().filter(|x| **x).count() < w * h / 4 {
        let (bw, bh) = (1 + rng.below(3), 1 + rng.below(3));
        let (x, y) = (rng.below(w - bw + 1), rng.below(h - bh + 1));
        for r in y..y + bh {
            for c in x..x + bw {
                b[r * w + c] = true;
            }
        }
    }
    let mut text = format!("type octile\nheight {h}\nwidth {w}\nmap\n");
    for r in 0..h {
        text.extend((0..w).map(|c| if b[r * w + c] { '@' } else { '.' }));
        text.push('\n');
    }
    text
}

#[derive(PartialEq)]
struct Q(f64, usize);
impl Eq for Q {}
impl PartialOrd for Q {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Q {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

/// Dijkstra from node `s` over `n` nodes with neighbours `nbrs(u)`.
fn dijkstra(n: usize, s: usize, t: usize, nbrs: impl Fn(usize) -> Vec<(usize, f64)>) -> f64 {
    let mut dist = vec![f64::INFINITY; n];
    let mut heap = BinaryHeap::new();
    dist[s] = 0.0;
    heap.push(Q(0.0, s));
    while let Some(Q(d, u)) = heap.pop() {
        if d > dist[u] {
            continue;
        }
        if u == t {
            return d;
        }
        for (v, l) in nbrs(u) {
            if d + l < dist[v] {
                dist[v] = d + l;
                heap.push(Q(d + l, v));
            }
        }
    }
    f64::INFINITY
}

/// MovingAI's octile optimum in cells between cells s and t (column, row):
/// 8 moves, a diagonal only when both orthogonal cells beside it are free.
fn octile(grid: &Grid, s: (usize, usize), t: (usize, usize)) -> f64 {
    let (w, h) = (grid.width as i64, grid.height as i64);
    let free = |c: i64, r: i64| c >= 0 && r >= 0 && c < w && r < h && !grid.is_blocked((c as usize, r as usize));
    dijkstra((w * h) as usize, s.1 * grid.width + s.0, t.1 * grid.width + t.0, |u| {
        let (c, r) = ((u % grid.width) as i64, (u / grid.width) as i64);
        let mut out = Vec::new();
        for (dc, dr) in [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)] {
            let (cc, rr) = (c + dc, r + dr);
            if free(cc, rr) && (dc == 0 || dr == 0 || (free(c + dc, r) && free(c, r + dr))) {
                out.push(((rr * w + cc) as usize, if dc != 0 && dr != 0 { 2f64.sqrt() } else { 1.0 }));
            }
        }
        out
    })
}

/// Whether the blocked set (closed blocked squares, the outside of the map
/// blocked too) leaves the segment ab free, in lattice coordinates (cell
/// (c, r) is [c, c+1] x [H−r−1, H−r]), touching allowed: no point of ab is
/// in the interior of the blocked set, and ab does not pass straight
/// through a pinch (a vertex whose blocked cells are one diagonal pair),
/// which the closed-square model closes. Exact: ab is cut at every grid
/// line it crosses; each piece lies in one closed cell, and its midpoint
/// is in the blocked interior iff it is inside a blocked cell, or on an
/// edge between two blocked cells (a piece along a grid line).
fn line_of_sight(grid: &Grid, a: Point, b: Point) -> bool {
    let (w, h) = (grid.width as i64, grid.height as i64);
    // Blocked, in lattice cell coordinates (i, j), j counted from the bottom.
    let blocked = |i: i64, j: i64| i < 0 || j < 0 || i >= w || j >= h || grid.is_blocked((i as usize, (h - 1 - j) as usize));
    let mut ts = vec![0.0, 1.0];
    for k in 0..2 {
        let (lo, hi) = (a[k].min(b[k]), a[k].max(b[k]));
        if hi > lo {
            for x in (lo.ceil() as i64)..=(hi.floor() as i64) {
                ts.push((x as f64 - a[k]) / (b[k] - a[k]));
            }
        }
    }
    ts.sort_by(f64::total_cmp);
    let at = |t: f64| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
    for win in ts.windows(2) {
        let (t0, t1) = (win[0], win[1]);
        if t1 - t0 > 1e-12 {
            let m = at((t0 + t1) / 2.0);
            let (fx, fy) = (m[0] - m[0].floor(), m[1] - m[1].floor());
            let (i, j) = (m[0].floor() as i64, m[1].floor() as i64);
            let on_x = fx.abs() < 1e-12; // on the vertical line x = i
            let on_y = fy.abs() < 1e-12;
            let inside = match (on_x, on_y) {
                (false, false) => blocked(i, j),
                (true, false) => blocked(i - 1, j) && blocked(i, j),
                (false, true) => blocked(i, j - 1) && blocked(i, j),
                (true, true) => blocked(i - 1, j - 1) && blocked(i, j - 1) && blocked(i - 1, j) && blocked(i, j),
            };
            if inside {
                return false;
            }
        }
        // A pinch passed straight through at t1 (not at an endpoint).
        if t1 > 1e-12 && t1 < 1.0 - 1e-12 {
            let p = at(t1);
            let (vx, vy) = (p[0].round(), p[1].round());
            if (p[0] - vx).abs() < 1e-9 && (p[1] - vy).abs() < 1e-9 {
                let (i, j) = (vx as i64, vy as i64);
                let (sw, se, nw, ne) = (blocked(i - 1, j - 1), blocked(i, j - 1), blocked(i - 1, j), blocked(i, j));
                if (sw && ne && !se && !nw) || (se && nw && !sw && !ne) {
                    return false;
                }
            }
        }
    }
    true
}

/// The brute-force any-angle optimum between s and t (lattice units):
/// Dijkstra over the grid corners and the two points, joined when in line
/// of sight. A shortest path among the closed squares bends only at their
/// corners, so this is the optimum of the closed-square model. A pinch
/// vertex is two nodes, one for each of its free cells: a segment ends at
/// it only from inside that cell's (closed) quadrant, so a path may bend
/// round the pinch's corner on either side but never pass through it.
fn any_angle(grid: &Grid, s: Point, t: Point) -> f64 {
    if s == t {
        return 0.0;
    }
    let (w, h) = (grid.width as i64, grid.height as i64);
    let blocked = |i: i64, j: i64| i < 0 || j < 0 || i >= w || j >= h || grid.is_blocked((i as usize, (h - 1 - j) as usize));
    // (point, quadrant (sx, sy) a segment must leave it into, or none).
    let mut nodes: Vec<(Point, Option<(f64, f64)>)> = vec![(s, None), (t, None)];
    for y in 0..=h {
        for x in 0..=w {
            let p = [x as f64, y as f64];
            let (sw, se, nw, ne) = (blocked(x - 1, y - 1), blocked(x, y - 1), blocked(x - 1, y), blocked(x, y));
            if sw && ne && !se && !nw {
                nodes.push((p, Some((1.0, -1.0))));
                nodes.push((p, Some((-1.0, 1.0))));
            } else if se && nw && !sw && !ne {
                nodes.push((p, Some((-1.0, -1.0))));
                nodes.push((p, Some((1.0, 1.0))));
            } else {
                nodes.push((p, None));
            }
        }
    }
    let leaves = |(p, side): (Point, Option<(f64, f64)>), q: Point| side.is_none_or(|(sx, sy)| (q[0] - p[0]) * sx >= 0.0 && (q[1] - p[1]) * sy >= 0.0);
    let n = nodes.len();
    dijkstra(n, 0, 1, |u| {
        (0..n)
            .filter(|&v| {
                let (a, b) = (nodes[u], nodes[v]);
                a.0 != b.0 && leaves(a, b.0) && leaves(b, a.0) && line_of_sight(grid, a.0, b.0)
            })
            .map(|v| (v, hapf_proto::geometry::dist(nodes[u].0, nodes[v].0)))
            .collect()
    })
}

/// How far the exact optimum on the imported (EPS-grown) workspace may lie
/// above the closed-square optimum `bf`, in metres: the grown set contains
/// the closed squares (and closes the same pinches), so the exact optimum
/// is never shorter; moving each bend of the closed-square path (a grid
/// corner) by the corner's offset, √2·EPS·R, onto the grown corner makes a
/// free path at most 2·√2·EPS·R longer a bend (a vertex moved by δ changes
/// the two segments at it by at most δ each). A shortest path bends at
/// each grid corner at most once, so the bound takes every corner,
/// (w+1)(h+1) of them, plus rounding: loose, but about 1e3 times below the
/// errors a wrong path makes (a cell or more).
fn growth_bound(grid: &Grid) -> f64 {
    ((grid.width + 1) * (grid.height + 1)) as f64 * 2.0 * 2f64.sqrt() * EPS * grid.resolution + 1e-9
}

/// The map's largest free component as the importer writes it, with the
/// grid and the component label.
fn imported(map: &str, r: f64) -> (Grid, Workspace, Vec<Option<u32>>, u32) {
    let grid = parse_map(map, "gen.map", r).unwrap();
    let (label, sizes) = grid.components();
    let k = (0..sizes.len()).max_by_key(|&i| sizes[i]).unwrap() as u32;
    let text = render_workspace(&grid.region(&label, k), "gen", "");
    let ws = Workspace::from_toml(&text, "workspace.toml").unwrap();
    (grid, ws, label, k)
}

/// Scenario lines (cell-centre queries in component k) with their octile optima, and the parsed queries.
fn scenarios(grid: &Grid, label: &[Option<u32>], k: u32, count: usize, seed: u64) -> Vec<((usize, usize), (usize, usize), f64)> {
    let cells: Vec<(usize, usize)> = (0..grid.width * grid.height).filter(|&i| label[i] == Some(k)).map(|i| (i % grid.width, i / grid.width)).collect();
    let mut rng = Rng(seed);
    let mut text = String::from("version 1\n");
    let mut want = Vec::new();
    for _ in 0..count {
        let (s, t) = (cells[rng.below(cells.len())], cells[rng.below(cells.len())]);
        let o = octile(grid, s, t);
        text.push_str(&format!("0\tgen.map\t{}\t{}\t{}\t{}\t{}\t{}\t{o:.8}\n", grid.width, grid.height, s.0, s.1, t.0, t.1));
        want.push((s, t, o));
    }
    // Through the importer's reader: the same cells, in order.
    let parsed = parse_scen(&text, "gen.scen", grid, "gen.map").unwrap();
    assert_eq!(parsed.iter().map(|q| (q.start, q.goal)).collect::<Vec<_>>(), want.iter().map(|w| (w.0, w.1)).collect::<Vec<_>>());
    want
}

#[test]
fn the_exact_optimum_lies_between_the_straight_line_and_the_octile_optimum() {
    let mut strict = 0;
    for seed in 0..6 {
        let r = 0.5;
        let (grid, ws, label, k) = imported(&random_map(40, 30, seed), r);
        let graph = VisibilityGraph::build(&ws).unwrap();
        for (s, t, oct) in scenarios(&grid, &label, k, 40, 100 + seed) {
            let (p, q) = (grid.centre(s), grid.centre(t));
            let exact = graph.shortest(&ws, p, q).unwrap().expect("same component").length;
            let straight = hapf_proto::geometry::dist(p, q);
            // The octile path joins free cells' centres without cutting
            // corners, so it keeps half a cell from the grown blocked set: free.
            assert!(exact <= oct * r + 1e-9, "seed {seed} {s:?} → {t:?}: exact {exact} > octile {}", oct * r);
            assert!(exact >= straight - 1e-12, "seed {seed} {s:?} → {t:?}: exact {exact} < straight {straight}");
            strict += (exact < oct * r - 1e-6) as usize;
        }
    }
    assert!(strict >= 100, "any-angle should beat octile on most of the 240 queries, only {strict}");
}

/// Lattice coordinates of a point in metres (the map's origin at 0).
fn lattice(p: Point, r: f64) -> Point {
    [p[0] / r, p[1] / r]
}

#[test]
fn on_small_maps_the_exact_optimum_is_the_brute_force_any_angle_optimum() {
    let mut bent = 0;
    for seed in 0..8 {
        let r = 1.0;
        let (grid, ws, label, k) = imported(&random_map(12, 10, 50 + seed), r);
        let graph = VisibilityGraph::build(&ws).unwrap();
        let bound = growth_bound(&grid);
        for (s, t, _) in scenarios(&grid, &label, k, 12, 200 + seed) {
            let (p, q) = (grid.centre(s), grid.centre(t));
            let exact = graph.shortest(&ws, p, q).unwrap().expect("same component").length;
            let bf = any_angle(&grid, lattice(p, r), lattice(q, r)) * r;
            assert!(exact >= bf - 1e-9 && exact <= bf + bound, "seed {seed} {s:?} → {t:?}: exact {exact}, brute force {bf} (+{bound})");
            bent += (bf > hapf_proto::geometry::dist(p, q) + 1e-6) as usize;
        }
    }
    assert!(bent >= 30, "only {bent} of the 96 queries bend round a block");
}

/// Held-out any-angle scenarios run between grid *vertices*: vertex (x, y)
/// is the point (x, H − y)·R. A vertex touching a blocked cell lies inside
/// the imported obstacles (grown by EPS), so only vertices with all four
/// cells round them free are queried; there the point is free and the
/// brute force's optimum is the held-out one.
#[test]
fn vertex_queries_match_the_brute_force_any_angle_optimum() {
    let mut checked = 0;
    for seed in 0..6 {
        let r = 0.5;
        let (grid, ws, label, k) = imported(&random_map(14, 12, 80 + seed), r);
        let graph = VisibilityGraph::build(&ws).unwrap();
        let bound = growth_bound(&grid);
        let (w, h) = (grid.width, grid.height);
        // Interior vertices (x, y) whose four cells (x−1..x, y−1..y) are free and in component k.
        let vertices: Vec<(usize, usize)> = (1..h)
            .flat_map(|y| (1..w).map(move |x| (x, y)))
            .filter(|&(x, y)| [(x - 1, y - 1), (x, y - 1), (x - 1, y), (x, y)].iter().all(|&(c, rr)| label[rr * w + c] == Some(k)))
            .collect();
        let mut rng = Rng(300 + seed);
        for _ in 0..10 {
            let (a, b) = (vertices[rng.below(vertices.len())], vertices[rng.below(vertices.len())]);
            let at = |(x, y): (usize, usize)| [x as f64 * r, (h - y) as f64 * r];
            let (p, q) = (at(a), at(b));
            let exact = graph.shortest(&ws, p, q).unwrap().expect("same component").length;
            let bf = any_angle(&grid, lattice(p, r), lattice(q, r)) * r;
            assert!(exact >= bf - 1e-9 && exact <= bf + bound, "seed {seed} vertex {a:?} → {b:?}: exact {exact}, brute force {bf} (+{bound})");
            checked += 1;
        }
    }
    assert_eq!(checked, 60);
}
