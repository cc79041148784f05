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
//! into a locally optimal feasible polyline ([`refine_path`]): the raw descent
//! carries the grid's first-order error (its cost sits near T_h), which would
//! otherwise leave the yardstick behind a good RRT*.

use crate::cost::Functional;
use hapf_proto::geometry::{self as g, Point};
use hapf_proto::workspace::Workspace;
use rayon::prelude::*;
use std::cmp::Ordering;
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

/// A heap entry ordered so that `BinaryHeap` pops the smallest T first.
#[derive(Clone, Copy, PartialEq)]
struct Entry(f64, u32);
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

/// Solves `|∇T| = f.rate(p)`, `T(source) = 0` by fast marching with spacing h.
///
/// Returns an error string when the spacing is not positive, the grid would
/// be too large, or the source is not in the free space.
pub fn solve(ws: &Workspace, source: Point, f: &dyn Functional, h: f64) -> Result<Field, String> {
    let [x0, y0, x1, y1] = ws.bbox();
    if !(h.is_finite() && h > 0.0) {
        return Err(format!("grid spacing must be positive, got {h}"));
    }
    let nx = ((x1 - x0) / h).ceil() as usize + 1;
    let ny = ((y1 - y0) / h).ceil() as usize + 1;
    if nx.saturating_mul(ny) > 50_000_000 {
        return Err(format!("grid of {nx} x {ny} nodes is too large"));
    }
    if !ws.is_free(source) {
        return Err(format!("source {source:?} is not in the free space"));
    }
    let node = |i: usize, j: usize| [x0 + i as f64 * h, y0 + j as f64 * h];
    let mut state: Vec<State> = (0..ny)
        .into_par_iter()
        .flat_map_iter(|j| (0..nx).map(move |i| if ws.is_free(node(i, j)) { State::Far } else { State::Blocked }))
        .collect();
    let rate: Vec<f64> = (0..ny).into_par_iter().flat_map_iter(|j| (0..nx).map(move |i| f.rate(node(i, j)))).collect();
    let mut t = vec![f64::INFINITY; nx * ny];
    let mut heap = BinaryHeap::with_capacity(4 * (nx + ny));

    // Seed: the exact straight-line value on nodes near the source that see it.
    let seed_radius = SEED_CELLS * h;
    let (ci, cj) = (((source[0] - x0) / h).round() as isize, ((source[1] - y0) / h).round() as isize);
    let reach = SEED_CELLS.ceil() as isize + 1;
    let mut seeded = Vec::new();
    for j in (cj - reach).max(0)..=(cj + reach).min(ny as isize - 1) {
        for i in (ci - reach).max(0)..=(ci + reach).min(nx as isize - 1) {
            let (i, j) = (i as usize, j as usize);
            let k = j * nx + i;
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
    let grid = Grid { nx, ny, h };
    for &k in &seeded {
        for nb in grid.neighbours(k) {
            grid.relax(nb, &mut t, &state, &rate, &mut heap);
        }
    }
    while let Some(Entry(v, k)) = heap.pop() {
        let k = k as usize;
        if state[k] == State::Known || v > t[k] {
            continue; // lazy deletion: a stale entry
        }
        state[k] = State::Known;
        for nb in grid.neighbours(k) {
            grid.relax(nb, &mut t, &state, &rate, &mut heap);
        }
    }
    Ok(Field { origin: [x0, y0], h, nx, ny, t, source, seed_radius })
}

struct Grid {
    nx: usize,
    ny: usize,
    h: f64,
}

impl Grid {
    fn neighbours(&self, k: usize) -> impl Iterator<Item = usize> {
        let (i, j, nx, ny) = (k % self.nx, k / self.nx, self.nx, self.ny);
        [
            (i > 0).then(|| k - 1),
            (i + 1 < nx).then(|| k + 1),
            (j > 0).then(|| k - nx),
            (j + 1 < ny).then(|| k + nx),
        ]
        .into_iter()
        .flatten()
    }

    /// Recomputes T at node k from its known neighbours and queues it if it fell.
    fn relax(&self, k: usize, t: &mut [f64], state: &[State], rate: &[f64], heap: &mut BinaryHeap<Entry>) {
        if matches!(state[k], State::Known | State::Blocked) {
            return;
        }
        let v = self.update(k, t, state, rate[k]);
        if v < t[k] {
            t[k] = v;
            heap.push(Entry(v, k as u32));
        }
    }

    /// The upwind term along one axis: `(α, b, T1)` with the difference
    /// `α (T - b)²/h²` standing for `(∂T)²`, from the smaller known neighbour
    /// T1 on either side. Second order, `(3T - 4T1 + T2)/(2h)`, i.e. α = 9/4
    /// and b = (4T1 - T2)/3, when the node beyond T1 is known with T2 ≤ T1;
    /// first order, α = 1 and b = T1, otherwise. None when neither side is known.
    /// `pos` is the node's index along the axis, `len` the axis's node count.
    fn axis_term(&self, k: usize, t: &[f64], state: &[State], step: usize, pos: usize, len: usize) -> Option<[f64; 4]> {
        let (lo_ok, hi_ok, lo2_ok, hi2_ok) = (pos > 0, pos + 1 < len, pos > 1, pos + 2 < len);
        let known = |idx: usize| state[idx] == State::Known;
        let lo = (lo_ok && known(k - step)).then(|| t[k - step]);
        let hi = (hi_ok && known(k + step)).then(|| t[k + step]);
        let (t1, second) = match (lo, hi) {
            (Some(a), Some(b)) if b < a => (b, (hi2_ok && known(k + 2 * step)).then(|| t[k + 2 * step])),
            (Some(a), _) => (a, (lo2_ok && known(k - 2 * step)).then(|| t[k - 2 * step])),
            (None, Some(b)) => (b, (hi2_ok && known(k + 2 * step)).then(|| t[k + 2 * step])),
            (None, None) => return None,
        };
        match second {
            Some(t2) if t2 <= t1 => Some([2.25, (4.0 * t1 - t2) / 3.0, t1, 1.0]),
            _ => Some([1.0, t1, t1, 0.0]),
        }
    }

    /// Solves the upwind quadratic `Σ α_a (T - b_a)² = (c h)²` at node k,
    /// falling back from second to first order and then to one axis when the
    /// quadratic has no root above the upwind values.
    fn update(&self, k: usize, t: &[f64], state: &[State], c: f64) -> f64 {
        let (i, j) = (k % self.nx, k / self.nx);
        let x = self.axis_term(k, t, state, 1, i, self.nx);
        let y = self.axis_term(k, t, state, self.nx, j, self.ny);
        let ch = c * self.h;
        let terms: Vec<[f64; 4]> = [x, y].into_iter().flatten().collect();
        for order in [true, false] {
            let used: Vec<(f64, f64, f64)> =
                terms.iter().map(|&[a, b, t1, second]| if order && second > 0.0 { (a, b, t1) } else { (1.0, t1, t1) }).collect();
            if let Some(v) = solve_quadratic(&used, ch) {
                return v;
            }
        }
        terms.iter().map(|&[_, _, t1, _]| t1 + ch).fold(f64::INFINITY, f64::min)
    }
}

/// The largest root of `Σ α (T - b)² = ch²`, if it lies above every upwind
/// value T1 (so the update is causal).
fn solve_quadratic(terms: &[(f64, f64, f64)], ch: f64) -> Option<f64> {
    if terms.is_empty() {
        return None;
    }
    let (mut a, mut b, mut cc) = (0.0, 0.0, -ch * ch);
    for &(alpha, beta, _) in terms {
        a += alpha;
        b += alpha * beta;
        cc += alpha * beta * beta;
    }
    let disc = b * b - a * cc;
    if disc < 0.0 {
        return None;
    }
    let v = (b + disc.sqrt()) / a;
    terms.iter().all(|&(_, _, t1)| v >= t1).then_some(v)
}

impl Field {
    pub fn index(&self, i: usize, j: usize) -> usize {
        j * self.nx + i
    }

    fn node(&self, i: usize, j: usize) -> Point {
        [self.origin[0] + i as f64 * self.h, self.origin[1] + j as f64 * self.h]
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

/// Moves p along the clearance gradient until its clearance is at least
/// `margin` (a few Newton steps on the signed distance).
fn push_out(ws: &Workspace, mut p: Point, margin: f64) -> Point {
    for _ in 0..8 {
        let c = ws.clearance(p);
        if c >= margin {
            break;
        }
        let e = 1e-7;
        let gx = (ws.clearance([p[0] + e, p[1]]) - ws.clearance([p[0] - e, p[1]])) / (2.0 * e);
        let gy = (ws.clearance([p[0], p[1] + e]) - ws.clearance([p[0], p[1] - e])) / (2.0 * e);
        let n = gx.hypot(gy);
        if n == 0.0 {
            break;
        }
        p = [p[0] + (margin - c) * gx / n, p[1] + (margin - c) * gy / n];
    }
    p
}

/// Target vertex spacing of the refined optimal path [m].
pub const REFINE_SPACING: f64 = 0.05;

/// Clearance kept by [`refine_path`]'s polyline [m].
pub const REFINE_MARGIN: f64 = 1e-6;

/// A locally optimal polyline under `f` near a feasible `path`.
///
/// The descended path inherits the grid's first-order error (its cost sits
/// near T_h, not near the extrapolated T), which would make the yardstick
/// worse than a good RRT*. So it is polished: greedy shortcuts give a coarse
/// free polyline; then, level by level, every interior vertex is moved by
/// damped Newton steps on `J(prev, v) + J(v, next)` (finite-difference
/// derivatives, Gauss–Seidel sweeps) with each step kept only if it lowers
/// the cost and both segments keep clearance ≥ [`REFINE_MARGIN`]; then every
/// segment is halved, until the vertices are about `spacing` apart. The result
/// is feasible, so its cost is an upper bound on J*, converging to it from
/// above. The cheaper of the input and the result is returned.
pub fn refine_path(ws: &Workspace, f: &dyn Functional, path: &[Point], spacing: f64) -> Vec<Point> {
    if path.len() < 3 {
        return path.to_vec();
    }
    let feasible = |a: Point, b: Point| ws.segment_clearance(a, b) >= REFINE_MARGIN;
    let mut poly = shortcut(path, &feasible);
    loop {
        relax(ws, f, &mut poly, &feasible, 100);
        let longest = poly.windows(2).map(|w| g::dist(w[0], w[1])).fold(0.0, f64::max);
        if longest <= 2.0 * spacing || poly.len() > 4096 {
            break;
        }
        poly = subdivide(&poly);
    }
    if f.path(&poly) <= f.path(path) {
        poly
    } else {
        path.to_vec()
    }
}

/// Greedy shortcuts: from each kept vertex, jump to the farthest later
/// vertex reachable by one feasible segment (scanning until the first
/// infeasible one). Falls back to the next vertex, so the result keeps the
/// path's end points.
fn shortcut(path: &[Point], feasible: &dyn Fn(Point, Point) -> bool) -> Vec<Point> {
    let mut out = vec![path[0]];
    let mut i = 0;
    while i + 1 < path.len() {
        let mut j = i + 1;
        while j + 1 < path.len() && feasible(path[i], path[j + 1]) {
            j += 1;
        }
        out.push(path[j]);
        i = j;
    }
    out
}

/// Inserts the midpoint of every segment (a free segment's halves are free).
fn subdivide(poly: &[Point]) -> Vec<Point> {
    let mut out = Vec::with_capacity(2 * poly.len());
    for w in poly.windows(2) {
        out.push(w[0]);
        out.push([0.5 * (w[0][0] + w[1][0]), 0.5 * (w[0][1] + w[1][1])]);
    }
    out.extend(poly.last());
    out
}

/// Gauss–Seidel sweeps of damped Newton steps on each interior vertex (see
/// [`refine_path`]). A step that would bring a segment too close to an
/// obstacle is first pushed back out along the clearance gradient, so that
/// vertices can slide along an obstacle instead of sticking to it. Stops when
/// a sweep lowers the cost by less than 1e-12 relative.
fn relax(ws: &Workspace, f: &dyn Functional, poly: &mut [Point], feasible: &dyn Fn(Point, Point) -> bool, max_sweeps: usize) {
    let mut total = f.path(poly);
    for _ in 0..max_sweeps {
        for i in 1..poly.len() - 1 {
            let (a, v, b) = (poly[i - 1], poly[i], poly[i + 1]);
            let e = |p: Point| f.segment(a, p) + f.segment(p, b);
            let reach = g::dist(a, v).min(g::dist(v, b));
            if reach == 0.0 {
                continue;
            }
            let d = newton_direction(&e, v, 1e-4 * reach);
            let cap = 0.5 * reach / g::norm(d).max(1e-300);
            let (e0, mut t) = (e(v), cap.min(1.0));
            for _ in 0..12 {
                let cand = [v[0] + t * d[0], v[1] + t * d[1]];
                let ok = |p: Point| feasible(a, p) && feasible(p, b);
                let cand = if ok(cand) {
                    Some(cand)
                } else {
                    // Push the vertex out until its segments clear the obstacle.
                    let mut m = REFINE_MARGIN;
                    (0..3).find_map(|_| {
                        let p = push_out(ws, cand, m);
                        m *= 16.0;
                        ok(p).then_some(p)
                    })
                };
                if let Some(c) = cand.filter(|&c| e(c) < e0) {
                    poly[i] = c;
                    break;
                }
                t *= 0.5;
            }
        }
        let now = f.path(poly);
        if total - now < 1e-12 * total {
            break;
        }
        total = now;
    }
}

/// The Newton step `-H⁻¹ ∇e` at v from central differences with step eps;
/// the steepest-descent step `-∇e · eps/|∇e|·100` where H is not positive definite.
fn newton_direction(e: &dyn Fn(Point) -> f64, v: Point, eps: f64) -> Point {
    let at = |dx: f64, dy: f64| e([v[0] + dx, v[1] + dy]);
    let (e0, exp, exm, eyp, eym) = (at(0.0, 0.0), at(eps, 0.0), at(-eps, 0.0), at(0.0, eps), at(0.0, -eps));
    let gx = (exp - exm) / (2.0 * eps);
    let gy = (eyp - eym) / (2.0 * eps);
    let hxx = (exp - 2.0 * e0 + exm) / (eps * eps);
    let hyy = (eyp - 2.0 * e0 + eym) / (eps * eps);
    let hxy = (at(eps, eps) - at(eps, -eps) - at(-eps, eps) + at(-eps, -eps)) / (4.0 * eps * eps);
    let det = hxx * hyy - hxy * hxy;
    if hxx > 0.0 && det > 0.0 {
        [-(hyy * gx - hxy * gy) / det, -(hxx * gy - hxy * gx) / det]
    } else {
        let n = gx.hypot(gy).max(1e-300);
        [-gx / n * 100.0 * eps, -gy / n * 100.0 * eps]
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
    /// by [`refine_path`].
    pub path: Vec<Point>,
}

/// Solves the eikonal equation from `goal` once (twice with `extrapolate`)
/// and, for each start, reports T(start) and the descended path. One entry
/// per start; a start the solver cannot serve gets its reason.
pub fn optimal_paths(
    ws: &Workspace,
    goal: Point,
    f: &dyn Functional,
    h: f64,
    extrapolate: bool,
    starts: &[Point],
) -> Result<Vec<Result<OptimalPath, String>>, String> {
    let (fine, coarse) = if extrapolate {
        let (a, b) = rayon::join(|| solve(ws, goal, f, h), || solve(ws, goal, f, 2.0 * h));
        (a?, Some(b?))
    } else {
        (solve(ws, goal, f, h)?, None)
    };
    let unreachable = |s: Point| format!("start ({}, {}) is blocked or unreachable on the grid", s[0], s[1]);
    Ok(starts
        .par_iter()
        .map(|&s| {
            let value = fine.value_at(s).ok_or_else(|| unreachable(s))?;
            let value_coarse = match &coarse {
                Some(c) => Some(c.value_at(s).ok_or_else(|| unreachable(s))?),
                None => None,
            };
            let extrapolated = value_coarse.map_or(value, |vc| 2.0 * value - vc);
            let path = refine_path(ws, f, &fine.descend(ws, s)?, REFINE_SPACING);
            Ok(OptimalPath { value, value_coarse, extrapolated, path })
        })
        .collect())
}

impl Field {
    /// The node count, for the `iterations` column.
    pub fn nodes(&self) -> usize {
        self.nx * self.ny
    }

    /// Whether node (i, j) is reachable (finite T).
    pub fn is_reached(&self, i: usize, j: usize) -> bool {
        self.t[self.index(i, j)].is_finite()
    }

    /// Position of node (i, j).
    pub fn node_position(&self, i: usize, j: usize) -> Point {
        self.node(i, j)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cost::{PathLength, Quadratic};
    use hapf_proto::job::CostParams;

    fn square(obstacles: &str) -> Workspace {
        let text = format!("name = \"t\"\n[boundary]\npolygon = [[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]]\n{obstacles}");
        Workspace::from_toml(&text, "inline.toml").unwrap()
    }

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
        let grid = Grid { nx: 3, ny: 1, h: 0.5 };
        let t = [0.0, 0.5, f64::INFINITY];
        let state = [State::Known, State::Known, State::Far];
        assert!((grid.update(2, &t, &state, 1.0) - 1.0).abs() < 1e-15);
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
    fn refined_descent_round_one_disk_is_feasible_and_near_tangent_plus_arc() {
        let ws = square("[[obstacle]]\ndisk = { center = [0.0, 0.0], radius = 1.0 }\n");
        let want = 2.0 * 8f64.sqrt() + (std::f64::consts::PI - 2.0 * (1.0f64 / 3.0).acos());
        let field = solve(&ws, [3.0, 0.0], &PathLength, 0.02).unwrap();
        let raw = field.descend(&ws, [-3.0, 0.2]).unwrap();
        let path = refine_path(&ws, &PathLength, &raw, REFINE_SPACING);
        let len = PathLength.path(&path);
        // The optimum from (-3, 0.2) over the top: tangents plus the arc between the tangent points.
        let a: Point = [-3.0, 0.2];
        let ra = g::norm(a);
        let arc = a[1].atan2(a[0]) - (1.0 / ra).acos() - (1.0f64 / 3.0).acos();
        let want_off = (ra * ra - 1.0).sqrt() + 8f64.sqrt() + arc;
        assert!(want_off < want);
        assert!(len >= want_off - 1e-9 && len < want_off * 1.001, "refined {len} vs {want_off} (raw {})", PathLength.path(&raw));
        assert!(path.windows(2).all(|w| ws.segment_clearance(w[0], w[1]) >= REFINE_MARGIN));
        assert_eq!((path[0], *path.last().unwrap()), ([-3.0, 0.2], [3.0, 0.0]));
    }

    #[test]
    fn blocked_source_is_an_error_not_a_panic() {
        let ws = square("[[obstacle]]\ndisk = { center = [0.0, 0.0], radius = 1.0 }\n");
        assert!(solve(&ws, [0.0, 0.0], &PathLength, 0.05).is_err());
        assert!(solve(&ws, [3.0, 0.0], &PathLength, 0.0).is_err());
    }
}
