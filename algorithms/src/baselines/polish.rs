//! Shortcut-and-Newton polish of a feasible polyline under the common
//! functional (DESIGN.md sections 8 and 9, method `optimal`).
//!
//! A path descended from a fast-marching field carries the grid's
//! first-order error: its cost sits near T_h rather than near the
//! continuum optimum J*, which would leave the yardstick behind a good
//! RRT*. [`refine_path`] turns any feasible polyline into a locally optimal
//! one nearby under `J_path = ∫ c ds`: greedy shortcuts, then damped Newton
//! moves of each vertex on its two segments' exact cost, refined level by
//! level. Every intermediate polyline keeps clearance ≥ [`REFINE_MARGIN`],
//! so the result's cost is an upper bound on J*.

use crate::cost::Functional;
use hapf_proto::geometry::{self as g, Point};
use hapf_proto::workspace::Workspace;

/// Moves p along the clearance gradient until its clearance is at least
/// `margin` (a few Newton steps on the signed distance).
pub fn push_out(ws: &Workspace, mut p: Point, margin: f64) -> Point {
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
/// segment longer than 2·`spacing` is halved, until none is. Halving only the
/// long ones keeps the vertex count near length/spacing: halving all of them
/// let a few long segments (vertices drift along straight stretches) drive
/// the thesis paths to 1025 vertices, where Gauss–Seidel converges too slowly
/// to pay off (its costs were up to 5e-4 higher than the adaptive levels'). The
/// result is feasible, so its cost is an upper bound on J*, converging to it
/// from above. The cheaper of the input and the result is returned.
pub fn refine_path(ws: &Workspace, f: &dyn Functional, path: &[Point], spacing: f64) -> Vec<Point> {
    if path.len() < 3 {
        return path.to_vec();
    }
    // The exact free test first: `segment_clearance` of a segment that is not
    // free samples the clearance every millimetre only to return a value ≤ 0,
    // which is below the margin anyway.
    let feasible = |a: Point, b: Point| ws.segment_is_free(a, b) && ws.segment_clearance(a, b) >= REFINE_MARGIN;
    let mut poly = shortcut(path, &feasible);
    loop {
        relax(ws, f, &mut poly, &feasible, 100);
        let longest = poly.windows(2).map(|w| g::dist(w[0], w[1])).fold(0.0, f64::max);
        if longest <= 2.0 * spacing || poly.len() > 4096 {
            break;
        }
        poly = subdivide(&poly, 2.0 * spacing);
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

/// Inserts the midpoint of every segment longer than `longer_than` (a free
/// segment's halves are free).
fn subdivide(poly: &[Point], longer_than: f64) -> Vec<Point> {
    let mut out = Vec::with_capacity(2 * poly.len());
    for w in poly.windows(2) {
        out.push(w[0]);
        if g::dist(w[0], w[1]) > longer_than {
            out.push([0.5 * (w[0][0] + w[1][0]), 0.5 * (w[0][1] + w[1][1])]);
        }
    }
    out.extend(poly.last());
    out
}

/// Gauss–Seidel sweeps of damped Newton steps on each interior vertex (see
/// [`refine_path`]). A step that would bring a segment too close to an
/// obstacle is first pushed back out along the clearance gradient, so that
/// vertices can slide along an obstacle instead of sticking to it. Stops when
/// a sweep lowers the cost by less than 1e-9 relative (the next level, and
/// the 1e-3 at which the yardstick is read, need no more).
///
/// A vertex is revisited only when it or a neighbour moved since its last
/// visit: its step is a deterministic function of (prev, v, next), so a vertex
/// that could not move stays unable to until a neighbour moves. The skip is
/// exact (same polyline as visiting every vertex) and cut the thesis job's
/// line-search tries from 177k to 31k.
fn relax(ws: &Workspace, f: &dyn Functional, poly: &mut [Point], feasible: &dyn Fn(Point, Point) -> bool, max_sweeps: usize) {
    let mut total = f.path(poly);
    let mut stale = vec![true; poly.len()];
    for _ in 0..max_sweeps {
        for i in 1..poly.len() - 1 {
            if !std::mem::take(&mut stale[i]) {
                continue;
            }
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
                    stale[i - 1..=i + 1].fill(true);
                    break;
                }
                t *= 0.5;
            }
        }
        let now = f.path(poly);
        if total - now < 1e-9 * total {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baselines::eikonal::solve;
    use crate::cost::PathLength;

    use hapf_proto::fixtures::square;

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
    fn polished_thesis_paths_keep_the_margin_and_cost_no_more_than_the_descent() {
        use crate::cost::Quadratic;
        use hapf_proto::fixtures::{thesis_workspace, THESIS_GOAL, THESIS_STARTS, UNIT_COST};
        let ws = thesis_workspace();
        let q = Quadratic::new(&UNIT_COST, THESIS_GOAL);
        let field = solve(&ws, THESIS_GOAL, &q, 0.02).unwrap();
        for s in THESIS_STARTS {
            let raw = field.descend(&ws, s).unwrap();
            let path = refine_path(&ws, &q, &raw, REFINE_SPACING);
            assert_eq!((path[0], *path.last().unwrap()), (s, THESIS_GOAL), "{s:?}: end points kept");
            let clearance = ws.path_clearance(&path);
            assert!(clearance >= REFINE_MARGIN, "{s:?}: polished path clearance {clearance:e} below the margin");
            let (polished, descended) = (q.path(&path), q.path(&raw));
            assert!(polished <= descended, "{s:?}: polished {polished} costs more than the descent {descended}");
            // The capped straight line from (1, -4) is optimal (no obstacle in the way): 139/3.
            if s == [1.0, -4.0] {
                assert!((polished - 139.0 / 3.0).abs() < 1e-9 * polished, "{polished}");
            }
        }
    }
}
