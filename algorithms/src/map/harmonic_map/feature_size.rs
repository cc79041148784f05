//! The local feature size of W's boundary and the panel lengths it sets
//! (DESIGN.md section 16, "The map at scale"; `[map] panels = "feature"`).
//!
//! For a boundary point p, lfs(p) is its distance to the nearest OTHER
//! boundary: another obstacle, the outer boundary, or a part of its own
//! polygon that is neither its edge nor an adjacent one. On a disk of
//! radius r it is also at most r (the disk's own medial axis, its centre,
//! as in the classical local feature size): validity next to a disk is set
//! by the panel length there, not by the gaps (on a 140-disk field, points
//! 3 mm from the disks were 92% valid with 50 mm disk panels, 100% with
//! 25 mm, whatever the fraction in the gaps). A panel through p may be at
//! most
//!
//! `h(p) = max(h_min, min(L, fraction · lfs(p)))`,
//!
//! L = S / boundary_panels the uniform length and h_min = L / 64 a guard
//! against touching boundaries (the corner grading goes no finer either).
//! lfs is 1-Lipschitz, so neighbouring panels differ by at most a factor
//! 1 + fraction. Distances beyond L / fraction do not matter (h = L
//! there), so a grid of cells of that size, searched 3 x 3 around p, finds
//! everything that does.

use std::collections::HashMap;

/// Panels are never shorter than L / this.
pub(super) const MIN_PANEL_DIVISOR: f64 = 64.0;

/// A disk's circumscribing polygon has at least this many sides, so that it
/// sticks out by at most r (1/cos(π/64) - 1) = 1.2e-3 r (0.7 mm at
/// r = 0.6 m). Measured on the 140-disk field at L = 0.1 m: with today's
/// max(8, 2πr/L) sides (about 5 mm out at r = 0.25) points 3 mm from the
/// disks lay inside the polygon, and 28% of them were invalid.
pub(super) const MIN_DISK_SIDES: f64 = 64.0;

#[derive(Debug, Clone, Copy)]
enum Item {
    /// An edge a-b of loop `loop_id`, edge `edge` of `edges`.
    Edge { a: [f64; 2], b: [f64; 2], loop_id: usize, edge: usize, edges: usize },
    Disk { c: [f64; 2], r: f64, loop_id: usize },
}

/// Where a query point lies, for the exclusions.
#[derive(Debug, Clone, Copy)]
pub(super) enum On {
    Edge { loop_id: usize, edge: usize },
    Disk { loop_id: usize },
}

/// One boundary of W for the feature size: a polygon (the outer boundary or
/// an obstacle) or a disk, in the normalised frame.
pub(super) enum Shape<'a> {
    Polygon(&'a [[f64; 2]]),
    Disk([f64; 2], f64),
}

pub(super) struct FeatureSize {
    cell: f64,
    cells: HashMap<(i64, i64), Vec<usize>>,
    items: Vec<Item>,
    uniform: f64,
    fraction: f64,
}

impl FeatureSize {
    /// `shapes[k]` is loop k (0 the outer boundary); `uniform` is L.
    pub fn new(shapes: &[Shape], uniform: f64, fraction: f64) -> FeatureSize {
        let mut items = Vec::new();
        for (loop_id, s) in shapes.iter().enumerate() {
            match s {
                Shape::Polygon(v) => {
                    let n = v.len();
                    for i in 0..n {
                        items.push(Item::Edge { a: v[i], b: v[(i + 1) % n], loop_id, edge: i, edges: n });
                    }
                }
                Shape::Disk(c, r) => items.push(Item::Disk { c: *c, r: *r, loop_id }),
            }
        }
        let cell = uniform / fraction;
        let mut cells: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
        for (i, it) in items.iter().enumerate() {
            let [x0, y0, x1, y1] = match *it {
                Item::Edge { a, b, .. } => [a[0].min(b[0]), a[1].min(b[1]), a[0].max(b[0]), a[1].max(b[1])],
                Item::Disk { c, r, .. } => [c[0] - r, c[1] - r, c[0] + r, c[1] + r],
            };
            let (i0, j0) = ((x0 / cell).floor() as i64, (y0 / cell).floor() as i64);
            let (i1, j1) = ((x1 / cell).floor() as i64, (y1 / cell).floor() as i64);
            for ci in i0..=i1 {
                for cj in j0..=j1 {
                    cells.entry((ci, cj)).or_default().push(i);
                }
            }
        }
        FeatureSize { cell, cells, items, uniform, fraction }
    }

    /// min(lfs(p), L / fraction) for p on `on`.
    pub fn capped_lfs(&self, p: [f64; 2], on: On) -> f64 {
        let mut best = self.cell;
        let (ci, cj) = ((p[0] / self.cell).floor() as i64, (p[1] / self.cell).floor() as i64);
        for di in -1..=1 {
            for dj in -1..=1 {
                let Some(list) = self.cells.get(&(ci + di, cj + dj)) else { continue };
                for &i in list {
                    let d = match (self.items[i], on) {
                        (Item::Disk { loop_id, .. }, On::Disk { loop_id: own }) if loop_id == own => continue,
                        (Item::Edge { loop_id, edge, edges, .. }, On::Edge { loop_id: own, edge: e }) if loop_id == own => {
                            let gap = (edge + edges - e) % edges;
                            if gap == 0 || gap == 1 || gap == edges - 1 {
                                continue;
                            }
                            segment_distance(p, self.items[i])
                        }
                        (it, _) => segment_distance(p, it),
                    };
                    best = best.min(d);
                }
            }
        }
        best.max(0.0)
    }

    /// The longest panel allowed at p, h(p) of the module doc.
    pub fn panel_length(&self, p: [f64; 2], on: On) -> f64 {
        (self.fraction * self.capped_lfs(p, on)).min(self.uniform).max(self.uniform / MIN_PANEL_DIVISOR)
    }

    /// Breaks 0 = t_0 < ... < t_n = 1 of an edge a-b (loop `loop_id`, edge
    /// `edge`) into panels no longer than h: steps of h at the current
    /// point, or at the next one if that is shorter, then all scaled by
    /// the same factor ≤ 1 to end exactly at b.
    pub fn edge_breaks(&self, a: [f64; 2], b: [f64; 2], loop_id: usize, edge: usize) -> Vec<f64> {
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        let at = |s: f64| {
            let t = (s / len).min(1.0);
            [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
        };
        let on = On::Edge { loop_id, edge };
        walk(len, |s| self.panel_length(at(s), on))
    }

    /// Tangent angles θ_0 = 0 < ... < θ_n = 2π on a disk (c, r) of loop
    /// `loop_id`, spaced so that the circumscribing polygon's edges (length
    /// about r Δθ) stay within h and within max(h_min, fraction · r), with at
    /// least [`MIN_DISK_SIDES`] of them.
    pub fn disk_angles(&self, c: [f64; 2], r: f64, loop_id: usize) -> Vec<f64> {
        let on = On::Disk { loop_id };
        let tau = 2.0 * std::f64::consts::PI;
        // The edge tangent at θ spans r tan(Δ/2) on either side: steps of
        // Δ = 2 atan(h / 2r) keep it within h.
        let t = walk(tau, |phi| {
            let p = [c[0] + r * phi.cos(), c[1] + r * phi.sin()];
            let curvature = (self.fraction * r).max(self.uniform / MIN_PANEL_DIVISOR);
            let h = self.panel_length(p, on).min(curvature);
            (2.0 * (0.5 * h / r).atan()).min(tau / MIN_DISK_SIDES)
        });
        t.into_iter().map(|u| tau * u).collect()
    }
}

/// Arc parameters in [0, 1] of a walk of length `len` with steps
/// min(h(s), h(s + h(s))), scaled to end at exactly 1.
fn walk(len: f64, h: impl Fn(f64) -> f64) -> Vec<f64> {
    let mut s = vec![0.0];
    let mut at = 0.0;
    while at < len * (1.0 - 1e-12) {
        let first = h(at);
        let step = first.min(h(at + first));
        at += step;
        s.push(at);
    }
    let total = at.max(len);
    let mut t: Vec<f64> = s.into_iter().map(|v| v / total).collect();
    *t.last_mut().expect("at least one step") = 1.0;
    t
}

fn segment_distance(p: [f64; 2], item: Item) -> f64 {
    match item {
        Item::Disk { c, r, .. } => (p[0] - c[0]).hypot(p[1] - c[1]) - r,
        Item::Edge { a, b, .. } => {
            let d = [b[0] - a[0], b[1] - a[1]];
            let l2 = d[0] * d[0] + d[1] * d[1];
            let t = if l2 > 0.0 { (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0) } else { 0.0 };
            (p[0] - a[0] - t * d[0]).hypot(p[1] - a[1] - t * d[1])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panels_shrink_in_a_narrow_gap_and_stay_uniform_far_from_it() {
        // Two disks 0.01 apart in a big square, L = 0.1, fraction 0.5.
        let outer = [[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]];
        let shapes = [Shape::Polygon(&outer), Shape::Disk([-1.005, 0.0], 1.0), Shape::Disk([1.005, 0.0], 1.0)];
        let fs = FeatureSize::new(&shapes, 0.1, 0.5);
        // The gap point of disk 1 and the far side of it.
        assert!((fs.capped_lfs([-0.005, 0.0], On::Disk { loop_id: 1 }) - 0.01).abs() < 1e-12);
        assert!((fs.panel_length([-0.005, 0.0], On::Disk { loop_id: 1 }) - 0.005).abs() < 1e-12);
        assert_eq!(fs.panel_length([-2.005, 0.0], On::Disk { loop_id: 1 }), 0.1);
        let th = fs.disk_angles([-1.005, 0.0], 1.0, 1);
        let steps: Vec<f64> = th.windows(2).map(|w| w[1] - w[0]).collect();
        // Near θ = 0 (towards the other disk) steps are about 0.005 rad.
        assert!(steps[0] <= 0.0051 && steps.iter().all(|s| *s <= 0.1 + 1e-12));
        assert!(steps.windows(2).all(|w| w[1] / w[0] < 1.6 && w[0] / w[1] < 1.6), "graded");
        // A wall edge far from everything is cut into L-panels.
        let t = fs.edge_breaks([-5.0, -5.0], [5.0, -5.0], 0, 0);
        assert_eq!(t.len(), 101);
    }

    #[test]
    fn a_polygon_sees_its_own_far_side_but_not_its_adjacent_edges() {
        // A thin slot: a U-shaped obstacle whose arms are 0.02 apart.
        let u = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.51, 1.0], [0.51, 0.1], [0.49, 0.1], [0.49, 1.0], [0.0, 1.0]];
        let outer = [[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]];
        let shapes = [Shape::Polygon(&outer), Shape::Polygon(&u)];
        let fs = FeatureSize::new(&shapes, 0.1, 1.0);
        // On edge 3-4 (x = 0.51), the opposite arm (edge 5-6) is 0.02 away.
        assert!((fs.capped_lfs([0.51, 0.5], On::Edge { loop_id: 1, edge: 3 }) - 0.02).abs() < 1e-12);
        // On edge 0-1 near its middle, the adjacent edges do not count.
        assert!(fs.capped_lfs([0.7, 0.0], On::Edge { loop_id: 1, edge: 0 }) > 0.09);
    }
}
