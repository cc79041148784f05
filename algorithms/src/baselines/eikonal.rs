//! Fast-marching optimal reference (DESIGN.md section 9, method `optimal`).
//!
//! The value function of `J_path = ∫ c ds` solves the eikonal equation
//! `|∇T| = c(p)`, `T(p0) = 0`, with obstacles and the outside of the outer
//! boundary as barriers. [`solve`] marches it on a uniform grid (Sethian's
//! fast marching, second-order upwind differences where two known upwind
//! nodes allow it, first order otherwise), for any [`Functional`]: the
//! quadratic functional of DESIGN.md section 8, or path length in tests.
//!
//! Near p0 the speed 1/c is infinite, so a small disk of radius
//! [`SEED_CELLS`]·h around the source is seeded with the exact straight-line
//! value `T = ∫_{p0}^{p} c ds` (for the quadratic functional `sqrt(βρ) r²`,
//! valid because the seed radius is far below the cap radius ū sqrt(ρ/β), and
//! because the straight line is optimal in an obstacle-free disk).
//!
//! The grid is the bounding box of the outer boundary; a node is free when
//! its clearance is positive. Obstacles are staircased, so values approach
//! the continuum from above at first order in h; [`optimal_paths`] can solve
//! at h and 2h and extrapolate, `T_0 ≈ 2 T_h - T_2h`.
//!
//! The path from a start descends T ([`Field::descend`]) and is then polished
//! into a locally optimal feasible polyline ([`polish::refine_path`]): the raw
//! descent carries the grid's first-order error (its cost sits near T_h),
//! which would otherwise leave the yardstick behind a good RRT*.

use super::polish::{self, push_out, REFINE_SPACING};
use crate::cost::Functional;
use hapf_proto::geometry::{self as g, Point};
use hapf_proto::workspace::Workspace;
use rayon::prelude::*;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Radius of the exactly seeded disk around the source, in grid spacings.
pub const SEED_CELLS: f64 = 3.0;

/// A solved arrival-time field on a uniform grid.
#[derive(Debug, Clone)]
pub struct Field {
    /// Lower-left node.
    pub origin: Point,
    /// Grid spacing h.
    pub h: f64,
    pub nx: usize,
    pub ny: usize,
    /// T at each node, row-major (y outer); +∞ at blocked or unreachable nodes.
    pub t: Vec<f64>,
    pub source: Point,
    /// The seeded disk's radius.
    pub seed_radius: f64,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum State {
    /// Not yet final: unvisited, or queued with a tentative value.
    Far,
    Known,
    Blocked,
}

/// A heap entry: (T, node) packed into one integer ordered as
/// `f64::total_cmp` on T, then by node index, so that the max-heap of
/// `Reverse` entries pops the smallest T first and breaks ties by the lower
/// index. One integer comparison instead of a float total order and a
/// tie-break (the heap's pops were 40% of a solve with those). A hand-written
/// 4-ary heap of the same entries measured slower than std's binary heap,
/// whose pop sifts to the bottom first.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Entry(Reverse<u128>);

impl Entry {
    const SIGN: u64 = 1 << 63;

    fn new(v: f64, k: usize) -> Entry {
        // total_cmp's key: flip every bit of a negative, only the sign of a positive.
        let b = v.to_bits();
        let key = if b & Self::SIGN != 0 { !b } else { b | Self::SIGN };
        Entry(Reverse(((key as u128) << 64) | k as u128))
    }

    fn value(self) -> f64 {
        let key = (self.0 .0 >> 64) as u64;
        f64::from_bits(if key & Self::SIGN != 0 { key ^ Self::SIGN } else { !key })
    }

    fn node(self) -> usize {
        self.0 .0 as u64 as usize
    }
}

/// Solves `|∇T| = f.rate(p)`, `T(source) = 0` by fast marching with spacing h.
///
/// Sethian's method: nodes become Known in increasing T (ties by node index),
/// each Far neighbour of a new Known node is re-solved from its Known
/// neighbours ([`Grid::update`]) and queued when its value falls; a min-heap
/// with lazy deletion orders them. The node order and every update's
/// arithmetic are those of the straightforward solver (the pin test keeps T
/// to 1e-12); what makes it fast is around them: the free-space mask is
/// decided per 8×8 block where the clearance allows ([`free_nodes`]), the
/// grid carries a two-node Blocked border so the stencil needs no bounds
/// checks, heap entries compare as one integer ([`Entry`]), and updates
/// allocate nothing.
///
/// Returns an error string when the spacing is not positive, the grid would
/// be too large, or the source is not in the free space.
pub fn solve(ws: &Workspace, source: Point, f: &dyn Functional, h: f64) -> Result<Field, String> {
    solve_clear_of_corners(ws, source, f, h, 0.0)
}

/// [`solve`] with every node within `corner_margin` of a polygon vertex (of
/// an obstacle or of the outer boundary) blocked, except near the source:
/// a disk of that radius around each vertex is one more obstacle. Its
/// geodesics round every corner at a radius of at least `corner_margin`
/// (`ceiling`'s critic, DESIGN.md section 15: the panel map is not valid
/// within a few millimetres of a polygon's corner, so a field that follows
/// a geodesic through the vertex stalls there). With `corner_margin` = 0
/// this is [`solve`], node for node.
///
/// The cost of the detour is second order in the margin's share of the
/// path: a path turning by θ at a vertex is longer by
/// m·(2 tan(θ/2) - θ) ≤ 0.43 m at θ = 90°, for a margin m.
pub fn solve_clear_of_corners(ws: &Workspace, source: Point, f: &dyn Functional, h: f64, corner_margin: f64) -> Result<Field, String> {
    solve_in_band(ws, source, f, h, corner_margin, None)
}

/// A rectangle of `nx × ny` nodes of the grid of spacing h over the
/// workspace's bounding box, from node (i0, j0): the whole grid, or a
/// band's sub-grid. Node positions are the whole grid's, computed the same
/// way for either, so that a node on a wall is blocked in both.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lattice {
    /// The whole grid's lower-left node (the bounding box's corner).
    pub origin: Point,
    pub h: f64,
    pub i0: usize,
    pub j0: usize,
    pub nx: usize,
    pub ny: usize,
}

impl Lattice {
    /// The whole grid of spacing h, or an error when h is not positive or
    /// the grid would be too large.
    pub fn whole(ws: &Workspace, h: f64) -> Result<Lattice, String> {
        let [x0, y0, x1, y1] = ws.bbox();
        if !(h.is_finite() && h > 0.0) {
            return Err(format!("grid spacing must be positive, got {h}"));
        }
        let nx = ((x1 - x0) / h).ceil() as usize + 1;
        let ny = ((y1 - y0) / h).ceil() as usize + 1;
        if nx.saturating_mul(ny) > 50_000_000 {
            return Err(format!("grid of {nx} x {ny} nodes is too large"));
        }
        Ok(Lattice { origin: [x0, y0], h, i0: 0, j0: 0, nx, ny })
    }

    /// Node (i, j) of the rectangle.
    pub fn node(&self, i: usize, j: usize) -> Point {
        [self.origin[0] + (self.i0 + i) as f64 * self.h, self.origin[1] + (self.j0 + j) as f64 * self.h]
    }

    /// The rectangle's node nearest p, if p is within half a spacing of it.
    pub fn nearest(&self, p: Point) -> Option<[usize; 2]> {
        let at = |x: f64, o: f64, first: usize, n: usize| {
            let i = ((x - o) / self.h).round() - first as f64;
            (i >= 0.0 && i < n as f64).then_some(i as usize)
        };
        Some([at(p[0], self.origin[0], self.i0, self.nx)?, at(p[1], self.origin[1], self.j0, self.ny)?])
    }

    /// The rectangle's node at or below and left of p, clamped to it.
    fn index_below(&self, p: Point) -> [usize; 2] {
        let at = |x: f64, o: f64, first: usize, n: usize| (((x - o) / self.h).floor() - first as f64).clamp(0.0, (n - 1) as f64) as usize;
        [at(p[0], self.origin[0], self.i0, self.nx), at(p[1], self.origin[1], self.j0, self.ny)]
    }
}

/// A narrow band of the grid of spacing h: the nodes within a radius of a
/// polyline ([`band_around`]), on the rectangle ([`Lattice`]) that holds
/// them with a rim of two nodes outside the band.
#[derive(Debug, Clone)]
pub struct Band {
    pub lattice: Lattice,
    /// Row-major (y outer) over the rectangle: whether a node is in the band.
    pub mask: Vec<bool>,
}

impl Band {
    /// Whether the node nearest p is in the band.
    pub fn contains(&self, p: Point) -> bool {
        self.lattice.nearest(p).is_some_and(|[i, j]| self.mask[j * self.lattice.nx + i])
    }
}

/// The band of the nodes within `radius` of the polyline `path` (one point
/// is a disk).
pub fn band_around(ws: &Workspace, h: f64, path: &[Point], radius: f64) -> Result<Band, String> {
    let whole = Lattice::whole(ws, h)?;
    if path.is_empty() || !(radius >= 0.0) {
        return Err(format!("a band needs a path and a radius ≥ 0, got {} points and {radius}", path.len()));
    }
    let fold = |f: fn(f64, f64) -> f64, c: usize| path.iter().map(|p| p[c]).fold(path[0][c], f);
    let [i0, j0] = whole.index_below([fold(f64::min, 0) - radius, fold(f64::min, 1) - radius]);
    let [i1, j1] = whole.index_below([fold(f64::max, 0) + radius, fold(f64::max, 1) + radius]);
    let (i0, j0) = (i0.saturating_sub(2), j0.saturating_sub(2));
    let (i1, j1) = ((i1 + 3).min(whole.nx - 1), (j1 + 3).min(whole.ny - 1));
    let lat = Lattice { i0, j0, nx: i1 + 1 - i0, ny: j1 + 1 - j0, ..whole };
    let mut mask = vec![false; lat.nx * lat.ny];
    let segments = path.windows(2).map(|w| (w[0], w[1])).chain(std::iter::once((path[0], path[0])));
    for (a, b) in segments {
        let [ia, ja] = lat.index_below([a[0].min(b[0]) - radius, a[1].min(b[1]) - radius]);
        let [ib, jb] = lat.index_below([a[0].max(b[0]) + radius, a[1].max(b[1]) + radius]);
        for j in ja..=(jb + 1).min(lat.ny - 1) {
            for i in ia..=(ib + 1).min(lat.nx - 1) {
                let k = j * lat.nx + i;
                if !mask[k] && g::point_segment_distance(lat.node(i, j), a, b) <= radius {
                    mask[k] = true;
                }
            }
        }
    }
    Ok(Band { lattice: lat, mask })
}

/// [`solve_clear_of_corners`] on the nodes of `band` alone, when given
/// (its rectangle, every node outside the band blocked): a narrow band
/// ([`band_around`]) holding the optimal paths of interest. Near the path
/// T is the whole grid's to within 1e-3 relative (tested; the second-order
/// stencil's choice of upwind nodes is all that differs); towards the
/// band's edge it is the value of paths confined to the band.
pub fn solve_in_band(ws: &Workspace, source: Point, f: &dyn Functional, h: f64, corner_margin: f64, band: Option<&Band>) -> Result<Field, String> {
    let lat = match band {
        Some(b) if b.lattice.h == h && b.mask.len() == b.lattice.nx * b.lattice.ny => b.lattice,
        Some(_) => return Err(format!("the band is not a band of the grid of spacing {h}")),
        None => Lattice::whole(ws, h)?,
    };
    if !ws.is_free(source) {
        return Err(format!("source {source:?} is not in the free space"));
    }
    let mut free = free_nodes(ws, &lat);
    if let Some(band) = band {
        free.iter_mut().zip(&band.mask).for_each(|(f, &b)| *f &= b);
    }
    if corner_margin > 0.0 {
        block_corners(ws, source, &lat, corner_margin, &mut free);
    }
    let (nx, ny) = (lat.nx, lat.ny);
    let [x0, y0] = lat.node(0, 0);
    let node = |i: usize, j: usize| lat.node(i, j);
    let grid = Grid::new(nx, ny, h);
    let mut state = vec![State::Blocked; grid.len()];
    let mut rate = vec![0.0; grid.len()];
    state.par_chunks_mut(grid.w).zip(rate.par_chunks_mut(grid.w)).enumerate().skip(PAD).take(ny).for_each(|(pj, (st, rt))| {
        let j = pj - PAD;
        for i in 0..nx {
            if free[j * nx + i] {
                st[i + PAD] = State::Far;
                rt[i + PAD] = f.rate(node(i, j));
            }
        }
    });
    let mut t = vec![f64::INFINITY; grid.len()];
    let mut heap = BinaryHeap::with_capacity(4 * (nx + ny));

    // Seed: the exact straight-line value on nodes near the source that see it.
    let seed_radius = SEED_CELLS * h;
    let (ci, cj) = (((source[0] - x0) / h).round() as isize, ((source[1] - y0) / h).round() as isize);
    let reach = SEED_CELLS.ceil() as isize + 1;
    let mut seeded = Vec::new();
    for j in (cj - reach).max(0)..=(cj + reach).min(ny as isize - 1) {
        for i in (ci - reach).max(0)..=(ci + reach).min(nx as isize - 1) {
            let (i, j) = (i as usize, j as usize);
            let k = grid.at(i, j);
            let p = node(i, j);
            if state[k] == State::Far && g::dist(p, source) <= seed_radius && ws.segment_is_free(source, p) {
                t[k] = f.segment(source, p);
                state[k] = State::Known;
                seeded.push(k);
            }
        }
    }
    if seeded.is_empty() {
        return Err(format!("no free grid node within {seed_radius} of the source {source:?}"));
    }
    for &k in &seeded {
        for nb in grid.neighbours(k) {
            grid.relax(nb, &mut t, &state, &rate, &mut heap);
        }
    }
    while let Some(e) = heap.pop() {
        let (v, k) = (e.value(), e.node());
        if state[k] == State::Known || v > t[k] {
            continue; // lazy deletion: a stale entry
        }
        state[k] = State::Known;
        for nb in grid.neighbours(k) {
            grid.relax(nb, &mut t, &state, &rate, &mut heap);
        }
    }
    let t = (0..ny).flat_map(|j| t[grid.at(0, j)..grid.at(0, j) + nx].iter().copied()).collect();
    Ok(Field { origin: [x0, y0], h, nx, ny, t, source, seed_radius })
}

/// Whether each grid node (row-major, y outer) is free: exactly
/// `ws.is_free(node)`, decided for a whole 8×8 block at once where possible.
///
/// The clearance is a signed distance (to the nearest obstacle or the outer
/// boundary), hence 1-Lipschitz: a block whose centre has |clearance| above the
/// centre-to-corner distance, plus a slack far above rounding, lies wholly on
/// the centre's side. Only blocks straddling a wall (about 6% of the thesis
/// square at 0.01 m) are tested node by node; away from walls a node's
/// clearance is far from 0, so its sign is what `is_free` computes.
fn free_nodes(ws: &Workspace, lat: &Lattice) -> Vec<bool> {
    const B: usize = 8;
    let (h, nx) = (lat.h, lat.nx);
    let [x0, y0, x1, y1] = ws.bbox();
    let slack = 1e-9 * (1.0 + x0.abs().max(y0.abs()).max(x1.abs()).max(y1.abs()));
    let mut free = vec![false; nx * lat.ny];
    free.par_chunks_mut(nx * B).enumerate().for_each(|(bj, rows)| {
        let (j0, nj) = (bj * B, rows.len() / nx);
        for i0 in (0..nx).step_by(B) {
            let ni = (nx - i0).min(B);
            let (di, dj) = ((ni - 1) as f64 * h / 2.0, (nj - 1) as f64 * h / 2.0);
            let corner = lat.node(i0, j0);
            let centre = [corner[0] + di, corner[1] + dj];
            let c = ws.clearance(centre);
            let whole = (c.abs() > di.hypot(dj) + slack).then_some(c > 0.0);
            for j in 0..nj {
                for i in i0..i0 + ni {
                    rows[j * nx + i] = whole.unwrap_or_else(|| ws.is_free(lat.node(i, j0 + j)));
                }
            }
        }
    });
    free
}

/// Blocks the nodes closer than `margin` to any polygon vertex, of the
/// obstacles and of the outer boundary, unless they are within `margin` of
/// the source (so that a goal beside a corner keeps its seed).
fn block_corners(ws: &Workspace, source: Point, lat: &Lattice, margin: f64, free: &mut [bool]) {
    use hapf_proto::workspace::Obstacle;
    let polygons = ws.obstacles.iter().filter_map(|o| match o {
        Obstacle::Polygon { vertices } => Some(vertices.as_slice()),
        Obstacle::Disk { .. } => None,
    });
    for &v in std::iter::once(ws.boundary.as_slice()).chain(polygons).flatten() {
        let ([i0, j0], [i1, j1]) = (lat.index_below([v[0] - margin, v[1] - margin]), lat.index_below([v[0] + margin, v[1] + margin]));
        for j in j0..=(j1 + 1).min(lat.ny - 1) {
            for i in i0..=(i1 + 1).min(lat.nx - 1) {
                let p = lat.node(i, j);
                if g::dist(p, v) < margin && g::dist(p, source) >= margin {
                    free[j * lat.nx + i] = false;
                }
            }
        }
    }
}

/// Width of the Blocked border around the marching grid: the second-order
/// stencil reaches two nodes out.
const PAD: usize = 2;

/// The marching grid: `nx × ny` nodes inside a [`PAD`]-wide Blocked border,
/// row-major with rows of `w = nx + 2 PAD` (the border order keeps the
/// index order of the nodes, so ties in T break as on the bare grid).
struct Grid {
    w: usize,
    rows: usize,
    h: f64,
}

impl Grid {
    fn new(nx: usize, ny: usize, h: f64) -> Grid {
        Grid { w: nx + 2 * PAD, rows: ny + 2 * PAD, h }
    }

    fn len(&self) -> usize {
        self.w * self.rows
    }

    /// The index of node (i, j) of the bare grid.
    fn at(&self, i: usize, j: usize) -> usize {
        (j + PAD) * self.w + i + PAD
    }

    /// The four axis neighbours of an inner node (the border makes them exist).
    fn neighbours(&self, k: usize) -> [usize; 4] {
        [k - 1, k + 1, k - self.w, k + self.w]
    }

    /// Recomputes T at node k from its known neighbours and queues it if it fell.
    fn relax(&self, k: usize, t: &mut [f64], state: &[State], rate: &[f64], heap: &mut BinaryHeap<Entry>) {
        if state[k] != State::Far {
            return;
        }
        let v = self.update(k, t, state, rate[k]);
        if v < t[k] {
            t[k] = v;
            heap.push(Entry::new(v, k));
        }
    }

    /// The upwind term along one axis: `(α, b, T1, second)` with the difference
    /// `α (T - b)²/h²` standing for `(∂T)²`, from the smaller known neighbour
    /// T1 on either side. Second order, `(3T - 4T1 + T2)/(2h)`, i.e. α = 9/4
    /// and b = (4T1 - T2)/3 (`second` = 1), when the node beyond T1 is known
    /// with T2 ≤ T1; first order, α = 1 and b = T1, otherwise. None when
    /// neither side is known. `step` is the index stride of the axis.
    fn axis_term(k: usize, t: &[f64], state: &[State], step: usize) -> Option<[f64; 4]> {
        let known = |idx: usize| state[idx] == State::Known;
        let lo = known(k - step).then(|| t[k - step]);
        let hi = known(k + step).then(|| t[k + step]);
        let (t1, beyond) = match (lo, hi) {
            (Some(a), Some(b)) if b < a => (b, k + 2 * step),
            (Some(a), _) => (a, k - 2 * step),
            (None, Some(b)) => (b, k + 2 * step),
            (None, None) => return None,
        };
        match known(beyond).then(|| t[beyond]) {
            Some(t2) if t2 <= t1 => Some([2.25, (4.0 * t1 - t2) / 3.0, t1, 1.0]),
            _ => Some([1.0, t1, t1, 0.0]),
        }
    }

    /// Solves the upwind quadratic `Σ α_a (T - b_a)² = (c h)²` at node k,
    /// falling back from second to first order and then to one axis when the
    /// quadratic has no root above the upwind values.
    fn update(&self, k: usize, t: &[f64], state: &[State], c: f64) -> f64 {
        let terms = [Self::axis_term(k, t, state, 1), Self::axis_term(k, t, state, self.w)];
        let terms = terms.iter().flatten();
        let ch = c * self.h;
        let any_second = terms.clone().any(|&[_, _, _, second]| second > 0.0);
        // The first-order pass repeats the second-order one when no axis has a second-order term.
        for order in [true, false].into_iter().take(if any_second { 2 } else { 1 }) {
            let used = terms.clone().map(|&[a, b, t1, second]| if order && second > 0.0 { (a, b, t1) } else { (1.0, t1, t1) });
            if let Some(v) = solve_quadratic(used, ch) {
                return v;
            }
        }
        terms.map(|&[_, _, t1, _]| t1 + ch).fold(f64::INFINITY, f64::min)
    }
}

/// The largest root of `Σ α (T - b)² = ch²`, if it lies above every upwind
/// value T1 (so the update is causal). None without terms.
fn solve_quadratic(terms: impl Iterator<Item = (f64, f64, f64)> + Clone, ch: f64) -> Option<f64> {
    let (mut n, mut a, mut b, mut cc) = (0, 0.0, 0.0, -ch * ch);
    for (alpha, beta, _) in terms.clone() {
        n += 1;
        a += alpha;
        b += alpha * beta;
        cc += alpha * beta * beta;
    }
    if n == 0 {
        return None;
    }
    let disc = b * b - a * cc;
    if disc < 0.0 {
        return None;
    }
    let v = (b + disc.sqrt()) / a;
    terms.into_iter().all(|(_, _, t1)| v >= t1).then_some(v)
}

impl Field {
    pub fn index(&self, i: usize, j: usize) -> usize {
        j * self.nx + i
    }

    /// The cell containing p and p's position in it, clamped to the grid.
    fn cell(&self, p: Point) -> (usize, usize, f64, f64) {
        let fx = ((p[0] - self.origin[0]) / self.h).clamp(0.0, (self.nx - 1) as f64);
        let fy = ((p[1] - self.origin[1]) / self.h).clamp(0.0, (self.ny - 1) as f64);
        let i = (fx.floor() as usize).min(self.nx - 2);
        let j = (fy.floor() as usize).min(self.ny - 2);
        (i, j, fx - i as f64, fy - j as f64)
    }

    /// Bilinear interpolation of a per-node quantity over the finite corners
    /// of p's cell, renormalised when some corners are blocked. None when no
    /// corner with positive weight is finite.
    pub fn interpolate<const N: usize>(&self, p: Point, value: impl Fn(usize, usize) -> Option<[f64; N]>) -> Option<[f64; N]> {
        let (i, j, fx, fy) = self.cell(p);
        let corners = [(i, j, (1.0 - fx) * (1.0 - fy)), (i + 1, j, fx * (1.0 - fy)), (i, j + 1, (1.0 - fx) * fy), (i + 1, j + 1, fx * fy)];
        let (mut acc, mut wsum) = ([0.0; N], 0.0);
        for (ci, cj, w) in corners {
            if let Some(v) = value(ci, cj).filter(|v| v.iter().all(|x| x.is_finite())) {
                for n in 0..N {
                    acc[n] += w * v[n];
                }
                wsum += w;
            }
        }
        (wsum > 1e-12).then(|| acc.map(|a| a / wsum))
    }

    /// T(p) by bilinear interpolation (renormalised next to blocked nodes).
    pub fn value_at(&self, p: Point) -> Option<f64> {
        self.interpolate(p, |i, j| Some([self.t[self.index(i, j)]])).map(|v| v[0])
    }

    /// ∇T at a node by the solver's own upwind differences: along each axis
    /// towards the smaller finite neighbour, second order `(3T - 4T1 + T2)/(2h)`
    /// when the node beyond is finite and no larger, first order otherwise.
    /// Upwinding picks one side at a shock (where two families of optimal
    /// paths meet), so a descent that starts on one leaves it instead of
    /// running into the obstacle along the averaged direction.
    fn gradient_at_node(&self, i: usize, j: usize) -> Option<[f64; 2]> {
        let tk = self.t[self.index(i, j)];
        if !tk.is_finite() {
            return None;
        }
        let at = |i: isize, j: isize| -> f64 {
            if i < 0 || j < 0 || i as usize >= self.nx || j as usize >= self.ny {
                f64::INFINITY
            } else {
                self.t[self.index(i as usize, j as usize)]
            }
        };
        let (i, j) = (i as isize, j as isize);
        let axis = |di: isize, dj: isize| -> f64 {
            let (lo, hi) = (at(i - di, j - dj), at(i + di, j + dj));
            let (t1, t2, sign) = if hi < lo { (hi, at(i + 2 * di, j + 2 * dj), 1.0) } else { (lo, at(i - 2 * di, j - 2 * dj), -1.0) };
            if !(t1.is_finite() && t1 < tk) {
                return 0.0;
            }
            let d = if t2.is_finite() && t2 <= t1 { (3.0 * tk - 4.0 * t1 + t2) / (2.0 * self.h) } else { (tk - t1) / self.h };
            -sign * d
        };
        Some([axis(1, 0), axis(0, 1)])
    }

    /// The unit descent direction -∇T/|∇T| at p.
    fn descent_direction(&self, p: Point) -> Option<Point> {
        let gr = self.interpolate(p, |i, j| self.gradient_at_node(i, j))?;
        let n = g::norm(gr);
        (n > 0.0).then(|| [-gr[0] / n, -gr[1] / n])
    }

    /// The path from `from` to the source by descending T: midpoint-rule
    /// steps of h/2 along -∇T, each pushed back to clearance ≥ h/10 if it
    /// strayed closer to an obstacle, ending with a straight segment to the
    /// source once inside the seeded disk. Errors name where it stalled.
    pub fn descend(&self, ws: &Workspace, from: Point) -> Result<Vec<Point>, String> {
        let step = 0.5 * self.h;
        let margin = 0.1 * self.h;
        let max_steps = 40 * (self.nx + self.ny);
        let mut path = vec![from];
        let mut p = from;
        for _ in 0..max_steps {
            if g::dist(p, self.source) <= self.seed_radius.max(step) && ws.segment_is_free(p, self.source) {
                path.push(self.source);
                return Ok(path);
            }
            let stalled = || format!("descent of T stalled at ({:.4}, {:.4})", p[0], p[1]);
            let d1 = self.descent_direction(p).ok_or_else(stalled)?;
            let mid = [p[0] + 0.5 * step * d1[0], p[1] + 0.5 * step * d1[1]];
            let d2 = self.descent_direction(mid).unwrap_or(d1);
            p = push_out(ws, [p[0] + step * d2[0], p[1] + step * d2[1]], margin);
            path.push(p);
        }
        Err(format!("descent of T did not reach the goal in {max_steps} steps; last at ({:.4}, {:.4})", p[0], p[1]))
    }
}

/// The optimal reference from one start.
#[derive(Debug, Clone)]
pub struct OptimalPath {
    /// T(start) on the fine grid (spacing h).
    pub value: f64,
    /// T(start) on the coarse grid (2h), when extrapolating.
    pub value_coarse: Option<f64>,
    /// `2 T_h - T_2h` when extrapolating (first order), else T_h.
    pub extrapolated: f64,
    /// The path from the start to p0 descending the fine T, then polished
    /// by [`polish::refine_path`].
    pub path: Vec<Point>,
}

/// The eikonal solution of `optimal`: T on the fine grid (spacing h) and,
/// when extrapolating, on the coarse one (2h). One solve serves every start.
pub struct Solved {
    pub fine: Field,
    pub coarse: Option<Field>,
}

impl Solved {
    /// Solves the eikonal equation from `goal` once (twice, at h and 2h in
    /// parallel, with `extrapolate`).
    pub fn new(ws: &Workspace, goal: Point, f: &dyn Functional, h: f64, extrapolate: bool) -> Result<Solved, String> {
        let (fine, coarse) = if extrapolate {
            let (a, b) = rayon::join(|| solve(ws, goal, f, h), || solve(ws, goal, f, 2.0 * h));
            (a?, Some(b?))
        } else {
            (solve(ws, goal, f, h)?, None)
        };
        Ok(Solved { fine, coarse })
    }

    /// T(start) and the descended, polished path from `s`; a start the
    /// grid cannot serve gets its reason.
    pub fn path_from(&self, ws: &Workspace, f: &dyn Functional, s: Point) -> Result<OptimalPath, String> {
        let unreachable = || format!("start ({}, {}) is blocked or unreachable on the grid", s[0], s[1]);
        let value = self.fine.value_at(s).ok_or_else(unreachable)?;
        let value_coarse = match &self.coarse {
            Some(c) => Some(c.value_at(s).ok_or_else(unreachable)?),
            None => None,
        };
        let extrapolated = value_coarse.map_or(value, |vc| 2.0 * value - vc);
        let path = polish::refine_path(ws, f, &self.fine.descend(ws, s)?, REFINE_SPACING);
        Ok(OptimalPath { value, value_coarse, extrapolated, path })
    }
}

/// [`Solved::new`], then [`Solved::path_from`] each start in parallel: one
/// entry per start.
pub fn optimal_paths(
    ws: &Workspace,
    goal: Point,
    f: &dyn Functional,
    h: f64,
    extrapolate: bool,
    starts: &[Point],
) -> Result<Vec<Result<OptimalPath, String>>, String> {
    let solved = Solved::new(ws, goal, f, h, extrapolate)?;
    Ok(starts.par_iter().map(|&s| solved.path_from(ws, f, s)).collect())
}

impl Field {
    /// The node count, for the `iterations` column.
    pub fn nodes(&self) -> usize {
        self.nx * self.ny
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cost::{PathLength, Quadratic};
    use hapf_proto::job::CostParams;

    use hapf_proto::fixtures::square;

    #[test]
    fn free_space_value_matches_sqrt_beta_rho_r_squared() {
        let ws = square("");
        let q = Quadratic::new(&CostParams { beta: 1.0, rho: 1.0, u_max: f64::INFINITY }, [1.0, 1.0]);
        let field = solve(&ws, [1.0, 1.0], &q, 0.02).unwrap();
        for s in [[-4.0, 0.0], [4.0, -4.0], [0.0, 4.0]] {
            let want = g::dist(s, [1.0, 1.0]).powi(2);
            let got = field.value_at(s).unwrap();
            assert!((got - want).abs() < 2e-3 * want, "{s:?}: {got} vs {want}");
        }
    }

    #[test]
    fn capped_straight_line_value_matches_139_over_3() {
        let ws = square("");
        let q = Quadratic::new(&CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 }, [1.0, 1.0]);
        let field = solve(&ws, [1.0, 1.0], &q, 0.02).unwrap();
        let got = field.value_at([1.0, -4.0]).unwrap();
        assert!((got - 139.0 / 3.0).abs() < 1e-3 * 139.0 / 3.0, "{got}");
        let path = field.descend(&ws, [1.0, -4.0]).unwrap();
        let j = q.path(&path);
        assert!((j - 139.0 / 3.0).abs() < 1e-3 * 139.0 / 3.0, "descended path costs {j}");
    }

    #[test]
    fn second_order_update_is_exact_for_a_plane_wave_along_an_axis() {
        // T = x with two known upwind nodes: (3T - 4T1 + T2)/(2h) = 1 exactly.
        let grid = Grid::new(3, 1, 0.5);
        let (mut t, mut state) = (vec![f64::INFINITY; grid.len()], vec![State::Blocked; grid.len()]);
        for (i, (ti, si)) in [(0.0, State::Known), (0.5, State::Known), (f64::INFINITY, State::Far)].into_iter().enumerate() {
            (t[grid.at(i, 0)], state[grid.at(i, 0)]) = (ti, si);
        }
        assert!((grid.update(grid.at(2, 0), &t, &state, 1.0) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn value_and_descended_path_round_one_disk_match_tangent_plus_arc() {
        // Length functional: around a unit disk at the origin from (-3, 0) to (3, 0),
        // the shortest path is two tangents of sqrt(9 - 1) and an arc of π - 2 acos(1/3).
        let ws = square("[[obstacle]]\ndisk = { center = [0.0, 0.0], radius = 1.0 }\n");
        let want = 2.0 * 8f64.sqrt() + (std::f64::consts::PI - 2.0 * (1.0f64 / 3.0).acos());
        let field = solve(&ws, [3.0, 0.0], &PathLength, 0.01).unwrap();
        let got = field.value_at([-3.0, 0.0]).unwrap();
        assert!((got - want).abs() < 3e-3 * want, "T = {got} vs {want}");
        let path = field.descend(&ws, [-3.0, 0.0]).unwrap();
        let len = PathLength.path(&path);
        assert!(len >= want - 1e-9, "a free path cannot beat the optimum: {len} < {want}");
        assert!(len < want * 1.003, "descended length {len} vs {want}");
        assert!(path.windows(2).all(|w| ws.segment_is_free(w[0], w[1])));
    }

    #[test]
    fn corner_margin_rounds_a_vertex_as_the_closed_form_and_zero_margin_is_solve() {
        // Length functional, the square [-1, 1]² as a polygon, from (-2, 1)
        // to the source (1, -2): the optimum turns at the vertex c = (-1, -1),
        // at distance d = √5 from both. With a disk of radius m around c,
        // it is two tangents √(d² - m²) and the arc m·(θ - 2 acos(m/d)), θ
        // the angle between c→start and c→source on the side away from the
        // square (2π - acos(-0.8)).
        let ws = square("[[obstacle]]\npolygon = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]\n");
        let (start, source) = ([-2.0, 1.0], [1.0, -2.0]);
        let d = 5f64.sqrt();
        let theta = std::f64::consts::TAU - (-0.8f64).acos();
        for m in [0.0, 0.2] {
            let want = 2.0 * (d * d - m * m).sqrt() + m * (theta - 2.0 * (m / d).acos());
            let field = solve_clear_of_corners(&ws, source, &PathLength, 0.01, m).unwrap();
            let got = field.value_at(start).unwrap();
            // The staircased disk of radius m adds its first-order error
            // (+0.3% at m = 0.2, 0.01 m); the detour itself is 0.147, six
            // times the tolerance, so a missing margin fails.
            assert!((got - want).abs() < 5e-3 * want, "margin {m}: T = {got} vs {want}");
        }
        let plain = solve(&ws, source, &PathLength, 0.02).unwrap();
        let none = solve_clear_of_corners(&ws, source, &PathLength, 0.02, 0.0).unwrap();
        assert!(plain.t.iter().zip(&none.t).all(|(a, b)| a.to_bits() == b.to_bits()));
        // Every node within the margin of a vertex is blocked, and only those
        // became blocked.
        let m = 0.2;
        let f = solve_clear_of_corners(&ws, source, &PathLength, 0.02, m).unwrap();
        for j in 0..f.ny {
            for i in 0..f.nx {
                let p = [f.origin[0] + i as f64 * f.h, f.origin[1] + j as f64 * f.h];
                let near = ws.boundary.iter().chain([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]].iter()).any(|v| g::dist(p, *v) < m);
                let k = f.index(i, j);
                if near {
                    assert!(f.t[k].is_infinite(), "{p:?} is within {m} of a vertex");
                } else if plain.t[k].is_finite() {
                    assert!(f.t[k].is_finite(), "{p:?} was free and is not near a vertex");
                }
            }
        }
    }

    #[test]
    fn thesis_square_values_at_2cm_stay_pinned_to_the_reference_solver() {
        // T at nodes (i, j) of the thesis square at h = 0.02 (goal (1, 1), β = ρ = ū = 1),
        // as the straightforward solver of commit 302a1ad computed them; a faster solver
        // must march the same nodes in the same order with the same arithmetic. Nodes:
        // the four thesis starts, behind each disk, two far corners, one beside the seed.
        let ws = hapf_proto::fixtures::thesis_workspace();
        let q = Quadratic::new(&hapf_proto::fixtures::UNIT_COST, [1.0, 1.0]);
        let field = solve(&ws, [1.0, 1.0], &q, 0.02).unwrap();
        assert_eq!((field.nx, field.ny), (501, 501));
        let pins = [
            ((50, 250), 55.22777892579806),
            ((250, 450), 16.297235595489237),
            ((300, 50), 46.33439600000093),
            ((450, 50), 78.14942193258716),
            ((75, 275), 41.53314939807606),
            ((1, 499), 130.407820810211),
            ((499, 1), 134.9433231058815),
            ((310, 255), 0.8503370967003908),
            ((170, 60), 59.352424461337165),
        ];
        for ((i, j), want) in pins {
            let got = field.t[j * field.nx + i];
            assert!((got - want).abs() <= 1e-12 * want, "T({i}, {j}) = {got:?}, pinned {want:?}");
        }
        let finite: Vec<f64> = field.t.iter().copied().filter(|v| v.is_finite()).collect();
        assert_eq!(finite.len(), 228592, "reached node count");
        let sum: f64 = finite.iter().sum();
        assert!((sum - 8772965.16182809).abs() <= 1e-12 * sum, "sum of T = {sum:?}");
    }

    #[test]
    fn heap_entries_order_as_total_cmp_then_index_and_round_trip() {
        let values = [0.0, -0.0, 1e-300, 0.5, 0.5, 2.0, 1e300, f64::INFINITY, -1.0];
        for (i, &a) in values.iter().enumerate() {
            let e = Entry::new(a, 7 * i + 3);
            assert_eq!((e.value().to_bits(), e.node()), (a.to_bits(), 7 * i + 3));
            for (j, &b) in values.iter().enumerate() {
                // Entries compare reversed: the greater entry is the one popped first.
                let want = b.total_cmp(&a).then((7 * j + 3).cmp(&(7 * i + 3)));
                assert_eq!(Entry::new(a, 7 * i + 3).cmp(&Entry::new(b, 7 * j + 3)), want, "{a} #{i} vs {b} #{j}");
            }
        }
    }

    #[test]
    fn block_free_mask_equals_is_free_at_every_node() {
        // Brute force: disks, a triangle, a non-convex boundary, spacings that put nodes
        // on walls (0.05 hits x = 0.5 exactly) and ones that do not, partial edge blocks.
        let ws = Workspace::from_toml(
            "name = \"t\"\n[boundary]\npolygon = [[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [0.5, 5.0], [0.5, 1.0], [-5.0, 1.0]]\n\
             [[obstacle]]\ndisk = { center = [-2.0, -1.5], radius = 1.0 }\n\
             [[obstacle]]\npolygon = [[2.0, 2.0], [4.0, 2.0], [3.0, 3.5]]\n",
            "inline.toml",
        )
        .unwrap();
        for h in [0.05, 0.0371, 0.1] {
            let lat = Lattice::whole(&ws, h).unwrap();
            let ([x0, y0], nx, ny) = (lat.origin, lat.nx, lat.ny);
            let free = free_nodes(&ws, &lat);
            let mut on_walls = 0;
            for j in 0..ny {
                for i in 0..nx {
                    let p = [x0 + i as f64 * h, y0 + j as f64 * h];
                    assert_eq!(free[j * nx + i], ws.is_free(p), "h = {h}, node ({i}, {j}) at {p:?}");
                    on_walls += usize::from(ws.clearance(p).abs() < 1e-12);
                }
            }
            assert!(h != 0.05 || on_walls > 0, "the 5 cm grid should put nodes on walls");
        }
    }

    #[test]
    fn a_band_solve_is_the_whole_solve_along_its_path() {
        // A disk and a wall with corners between start and goal: the band
        // of 0.2 m around the descent of a coarse solve holds the fine
        // geodesic, so T at every band node within 0.1 m of the path is the
        // whole grid's to 1e-3 (measured: 2.4e-4 at most, round the wall's
        // corner; the second-order stencil's choice of upwind nodes changes
        // where the band cuts the corner's fan of characteristics). A
        // misplaced node (a band off the grid by rounding) is 1e-2 off.
        let ws = square("[[obstacle]]\ndisk = { center = [-1.0, 0.5], radius = 1.0 }\n[[obstacle]]\npolygon = [[1.5, -2.0], [1.8, -2.0], [1.8, 2.0], [1.5, 2.0]]\n");
        let q = Quadratic::new(&CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 }, [3.0, 0.5]);
        let (h, goal, start) = (0.02, [3.0, 0.5], [-4.0, 1.0]);
        let whole = solve_clear_of_corners(&ws, goal, &q, h, 0.02).unwrap();
        let path = solve_clear_of_corners(&ws, goal, &q, 0.08, 0.02).unwrap().descend(&ws, start).unwrap();
        let band = band_around(&ws, h, &path, 0.2).unwrap();
        let field = solve_in_band(&ws, goal, &q, h, 0.02, Some(&band)).unwrap();
        let lat = band.lattice;
        assert!(lat.nx < whole.nx && lat.ny < whole.ny, "the band's rectangle is a part of the grid");
        let (mut near, mut inside) = (0, 0);
        for j in 0..lat.ny {
            for i in 0..lat.nx {
                let (t, p) = (field.t[j * lat.nx + i], lat.node(i, j));
                let w = whole.t[whole.index(i + lat.i0, j + lat.j0)];
                assert_eq!(field.origin, lat.node(0, 0));
                assert_eq!(t.is_finite(), band.mask[j * lat.nx + i] && w.is_finite(), "node {p:?}");
                assert!(band.contains(p) == band.mask[j * lat.nx + i]);
                if !t.is_finite() {
                    continue;
                }
                inside += 1;
                let off = path.windows(2).map(|s| g::point_segment_distance(p, s[0], s[1])).fold(f64::INFINITY, f64::min);
                if off < 0.1 {
                    near += 1;
                    assert!((t - w).abs() <= 1e-3 * w, "node {p:?}, {off:.3} m off the path: {t} against {w}");
                }
            }
        }
        assert!(near > 1000 && inside > near, "{near} nodes near the path, {inside} in the band");
        assert!(!band.contains([-4.0, -4.0]) && !band.contains([100.0, 0.0]));
        // A band of another grid is an error, not a panic.
        assert!(solve_in_band(&ws, goal, &q, 0.03, 0.02, Some(&band)).is_err());
    }

    #[test]
    fn blocked_source_is_an_error_not_a_panic() {
        let ws = square("[[obstacle]]\ndisk = { center = [0.0, 0.0], radius = 1.0 }\n");
        assert!(solve(&ws, [0.0, 0.0], &PathLength, 0.05).is_err());
        assert!(solve(&ws, [3.0, 0.0], &PathLength, 0.0).is_err());
    }
}
