//! Nearest neighbours of a growing point set in the plane, on a uniform
//! bucket grid (the nearest-neighbour structure of RRT*, DESIGN.md section 9).
//!
//! RRT* asks, for each new node, for the nearest tree node (to steer from)
//! and for its `k = ⌈k_rrt ln(n + 1)⌉` nearest nodes, about 360 at
//! n = 20,000 with OMPL's default `k_rrt ≈ 35.9`. It needs them as a set:
//! choose-parent and rewiring order them by cost, not by distance.
//!
//! The grid covers the bounding box with square cells of side `s`, each a
//! bucket of the points inside it (points outside the box fall into the
//! nearest edge cell). The k-nearest query gathers every point within a
//! radius ρ of the query, from the cells that reach the disk, widening ρ
//! until it holds at least k; the k nearest are then exactly the k smallest
//! of them, selected in O(candidates), not sorted. ρ starts from the
//! previous query's k-th distance, which changes slowly along a run. The
//! nearest query scans square rings of cells around the query's cell until
//! no unseen point can be nearer. The cell side is kept at about
//! [`OCCUPANCY`] points a cell: the grid is rebuilt with a finer side each
//! time the set quadruples, O(n) amortised.
//!
//! Why not a k-d tree (kiddo): its k-nearest query keeps a binary heap of
//! the k best and returns them sorted; at k ≈ 360 that heap work was about
//! half of RRT*'s run time (ARCHITECTURE.md, Decisions, has the figures).

use hapf_proto::geometry::Point;

/// Points a cell holds on average right after a rebuild (4x that before the
/// next one).
pub const OCCUPANCY: usize = 8;

/// One answer of a query: a point's id and its squared distance to the query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbour {
    pub id: u32,
    pub d2: f64,
}

#[derive(Clone, Copy)]
struct Entry {
    p: Point,
    id: u32,
}

/// A growing set of points with ids 0, 1, 2, ... in insertion order.
pub struct BucketGrid {
    origin: Point,
    extent: [f64; 2],
    side: f64,
    dims: [usize; 2],
    cells: Vec<Vec<Entry>>,
    points: Vec<Point>,
    rebuild_at: usize,
}

impl BucketGrid {
    /// An empty set over the box `[x0, y0, x1, y1]` (points outside it are
    /// allowed, only slower to find).
    pub fn new(bbox: [f64; 4]) -> BucketGrid {
        let [x0, y0, x1, y1] = bbox;
        let extent = [(x1 - x0).max(f64::MIN_POSITIVE), (y1 - y0).max(f64::MIN_POSITIVE)];
        let mut grid = BucketGrid { origin: [x0, y0], extent, side: 0.0, dims: [1, 1], cells: Vec::new(), points: Vec::new(), rebuild_at: 0 };
        grid.rebuild();
        grid
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Adds a point and returns its id (the number of points before it).
    pub fn push(&mut self, p: Point) -> u32 {
        let id = self.points.len() as u32;
        self.points.push(p);
        if self.points.len() > self.rebuild_at {
            self.rebuild();
        } else {
            let c = self.cell_index(self.cell_of(p));
            self.cells[c].push(Entry { p, id });
        }
        id
    }

    /// Re-buckets every point with a cell side for [`OCCUPANCY`] points a
    /// cell at 4x the current count (at least 64 points).
    fn rebuild(&mut self) {
        let n = self.points.len();
        let cells_wanted = ((4 * n).max(64) / OCCUPANCY).max(1) as f64;
        let side = (self.extent[0] * self.extent[1] / cells_wanted).sqrt();
        let dims = [((self.extent[0] / side).ceil() as usize).clamp(1, 1 << 12), ((self.extent[1] / side).ceil() as usize).clamp(1, 1 << 12)];
        self.side = side;
        self.dims = dims;
        self.cells = vec![Vec::new(); dims[0] * dims[1]];
        for (id, &p) in self.points.iter().enumerate() {
            let c = {
                let cell = cell_of(self.origin, self.side, self.dims, p);
                cell[1] * self.dims[0] + cell[0]
            };
            self.cells[c].push(Entry { p, id: id as u32 });
        }
        self.rebuild_at = (4 * n).max(64);
    }

    fn cell_of(&self, p: Point) -> [usize; 2] {
        cell_of(self.origin, self.side, self.dims, p)
    }

    fn cell_index(&self, c: [usize; 2]) -> usize {
        c[1] * self.dims[0] + c[0]
    }

    /// The squared distance below which no unseen point can lie after the
    /// rings up to `r` around cell `c` have been scanned (+∞ once the
    /// square covers the grid).
    fn unseen_bound2(&self, q: Point, c: [usize; 2], r: usize) -> f64 {
        let mut b = f64::INFINITY;
        for axis in 0..2 {
            if c[axis] > r {
                let lo = self.origin[axis] + (c[axis] - r) as f64 * self.side;
                b = b.min(q[axis] - lo);
            }
            if c[axis] + r + 1 < self.dims[axis] {
                let hi = self.origin[axis] + (c[axis] + r + 1) as f64 * self.side;
                b = b.min(hi - q[axis]);
            }
        }
        if b.is_infinite() {
            b
        } else {
            let b = b.max(0.0);
            b * b
        }
    }

    /// Calls `visit` for every point in the cells at Chebyshev distance
    /// exactly `r` from cell `c` (those inside the grid).
    fn scan_ring(&self, c: [usize; 2], r: usize, mut visit: impl FnMut(&Entry)) {
        let [nx, ny] = self.dims;
        let row = |j: usize, visit: &mut dyn FnMut(&Entry)| {
            for i in c[0].saturating_sub(r)..=(c[0] + r).min(nx - 1) {
                self.cells[j * nx + i].iter().for_each(&mut *visit);
            }
        };
        if r == 0 {
            self.cells[self.cell_index(c)].iter().for_each(&mut visit);
            return;
        }
        // The bottom and top rows of the ring, then its left and right columns.
        if c[1] >= r {
            row(c[1] - r, &mut visit);
        }
        if c[1] + r < ny {
            row(c[1] + r, &mut visit);
        }
        let (jlo, jhi) = ((c[1] + 1).saturating_sub(r), (c[1] + r - 1).min(ny - 1));
        for i in [c[0].checked_sub(r), Some(c[0] + r).filter(|&i| i < nx)].into_iter().flatten() {
            for j in jlo..=jhi {
                self.cells[j * nx + i].iter().for_each(&mut visit);
            }
        }
    }

    /// The nearest point to `q` (the lowest id among equals), or None when
    /// the set is empty.
    pub fn nearest(&self, q: Point) -> Option<Neighbour> {
        if self.points.is_empty() {
            return None;
        }
        let c = self.cell_of(q);
        let mut best = Neighbour { id: u32::MAX, d2: f64::INFINITY };
        for r in 0.. {
            self.scan_ring(c, r, |e| {
                let d2 = dist2(e.p, q);
                if d2 < best.d2 || (d2 == best.d2 && e.id < best.id) {
                    best = Neighbour { id: e.id, d2 };
                }
            });
            // Once the bound is infinite every cell has been scanned.
            if best.d2 <= self.unseen_bound2(q, c, r) {
                break;
            }
        }
        Some(best)
    }

    /// The `k` nearest points to `q` (all of them when there are fewer), in
    /// no particular order, into `out` (cleared first).
    ///
    /// `hint` is a guess of the k-th distance, such as the previous query's
    /// (it is set to this one's): the query gathers every point within
    /// 1.1·hint, from the cells that reach that disk, and widens the disk
    /// 1.5x until it holds k. The k smallest of what it holds are then
    /// exactly the k nearest, whatever the hint; the hint only saves work.
    pub fn k_nearest(&self, q: Point, k: usize, hint: &mut f64, out: &mut Vec<Neighbour>) {
        out.clear();
        let k = k.min(self.points.len());
        if k == 0 || !(q[0].is_finite() && q[1].is_finite()) {
            return;
        }
        let mut rho = if hint.is_finite() && *hint > 0.0 {
            1.1 * *hint
        } else {
            (k as f64 * self.extent[0] * self.extent[1] / (std::f64::consts::PI * self.points.len() as f64)).sqrt()
        };
        let [nx, ny] = self.dims;
        loop {
            out.clear();
            let rho2 = rho * rho;
            let (lo, hi) = (self.cell_of([q[0] - rho, q[1] - rho]), self.cell_of([q[0] + rho, q[1] + rho]));
            for j in lo[1]..=hi[1] {
                let gy = self.gap(q, 1, j, ny);
                for i in lo[0]..=hi[0] {
                    let gx = self.gap(q, 0, i, nx);
                    if gx * gx + gy * gy > rho2 {
                        continue;
                    }
                    for e in &self.cells[j * nx + i] {
                        let d2 = dist2(e.p, q);
                        if d2 <= rho2 {
                            out.push(Neighbour { id: e.id, d2 });
                        }
                    }
                }
            }
            if out.len() >= k {
                if out.len() > k {
                    out.select_nth_unstable_by(k - 1, by_distance);
                    out.truncate(k);
                }
                *hint = out.iter().map(|n| n.d2).fold(0.0, f64::max).sqrt();
                return;
            }
            rho *= 1.5;
        }
    }

    /// The distance along `axis` from q to cell `i`'s slab (0 inside it);
    /// the edge cells reach out to infinity, since they hold the points
    /// beyond the box.
    fn gap(&self, q: Point, axis: usize, i: usize, n: usize) -> f64 {
        let lo = if i == 0 { f64::NEG_INFINITY } else { self.origin[axis] + i as f64 * self.side };
        let hi = if i + 1 == n { f64::INFINITY } else { self.origin[axis] + (i + 1) as f64 * self.side };
        (lo - q[axis]).max(q[axis] - hi).max(0.0)
    }
}

/// Orders by squared distance, then id, so that the selected set does not
/// depend on the scan order when distances tie.
fn by_distance(a: &Neighbour, b: &Neighbour) -> std::cmp::Ordering {
    // Squared distances are ≥ 0 (or NaN, sorted last), so their bit
    // patterns order like the numbers: a cheaper compare than total_cmp.
    (a.d2.to_bits(), a.id).cmp(&(b.d2.to_bits(), b.id))
}

fn dist2(a: Point, b: Point) -> f64 {
    let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
    dx * dx + dy * dy
}

/// The cell of p, clamped into the grid.
fn cell_of(origin: Point, side: f64, dims: [usize; 2], p: Point) -> [usize; 2] {
    let f = |axis: usize| {
        let t = ((p[axis] - origin[axis]) / side).floor();
        if t.is_nan() || t < 0.0 {
            0
        } else {
            (t as usize).min(dims[axis] - 1)
        }
    };
    [f(0), f(1)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn brute(points: &[Point], q: Point, k: usize) -> Vec<Neighbour> {
        let mut all: Vec<Neighbour> = points.iter().enumerate().map(|(i, &p)| Neighbour { id: i as u32, d2: dist2(p, q) }).collect();
        all.sort_by(by_distance);
        all.truncate(k);
        all
    }

    fn sorted(mut v: Vec<Neighbour>) -> Vec<Neighbour> {
        v.sort_by(by_distance);
        v
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// The k nearest (and the nearest) equal a brute-force scan, for
        /// points inside and outside the box, queries anywhere, any k, and
        /// at every size the grid passes through (rebuilds included).
        #[test]
        fn k_nearest_equals_brute_force(
            pts in prop::collection::vec((-6.0f64..6.0, -6.0f64..6.0), 1..700),
            queries in prop::collection::vec((-7.0f64..7.0, -7.0f64..7.0), 1..6),
            k in 1usize..400,
        ) {
            let mut grid = BucketGrid::new([-5.0, -5.0, 5.0, 5.0]);
            let points: Vec<Point> = pts.iter().map(|&(x, y)| [x, y]).collect();
            let (mut out, mut hint) = (Vec::new(), f64::NAN);
            for (n, &p) in points.iter().enumerate() {
                prop_assert_eq!(grid.push(p), n as u32);
                if n % 97 == 0 || n + 1 == points.len() {
                    for &(qx, qy) in &queries {
                        let q = [qx, qy];
                        let want = brute(&points[..=n], q, k);
                        grid.k_nearest(q, k, &mut hint, &mut out);
                        prop_assert_eq!(sorted(out.clone()), want.clone());
                        // Any hint gives the same answer.
                        let mut far = 1e3;
                        grid.k_nearest(q, k, &mut far, &mut out);
                        prop_assert_eq!(sorted(out.clone()), want.clone());
                        prop_assert_eq!(grid.nearest(q), Some(want[0]));
                    }
                }
            }
        }
    }

    #[test]
    fn duplicates_and_a_degenerate_box_are_handled() {
        // A box of zero width, and many copies of one point.
        let mut grid = BucketGrid::new([0.0, 0.0, 0.0, 1.0]);
        for _ in 0..300 {
            grid.push([0.0, 0.5]);
        }
        grid.push([0.0, 0.9]);
        let (mut out, mut hint) = (Vec::new(), 0.0);
        grid.k_nearest([0.0, 1.0], 1, &mut hint, &mut out);
        assert_eq!(out, vec![Neighbour { id: 300, d2: dist2([0.0, 0.9], [0.0, 1.0]) }]);
        grid.k_nearest([0.0, 0.5], 5, &mut hint, &mut out);
        assert_eq!(sorted(out.clone()).iter().map(|n| n.id).collect::<Vec<_>>(), vec![0, 1, 2, 3, 4]);
        assert_eq!(grid.nearest([0.0, 0.5]).map(|n| n.id), Some(0));
        assert!(BucketGrid::new([0.0, 0.0, 1.0, 1.0]).nearest([0.5, 0.5]).is_none());
    }
}
