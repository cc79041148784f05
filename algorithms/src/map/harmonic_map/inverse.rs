//! q⁻¹ for sampling in disk space (DESIGN.md section 2, "Inverse"): damped
//! Newton on q(p) = target from the nearest point of a coarse lookup grid,
//! with a step limit and backtracking that keeps every iterate inside W.

use super::HarmonicMap;
use nalgebra::Vector2;

/// Lookup grid points per axis over the bounding box.
const LOOKUP_SIDE: usize = 48;
/// Newton iterations before giving up.
const MAX_ITERATIONS: usize = 60;
/// Halvings of one step before giving up.
const MAX_HALVINGS: usize = 40;
/// Converged when |q(p) - target| is below this.
const TOLERANCE: f64 = 1e-12;
/// Accepted as converged, when no step improves any more, below this.
const ACCEPT: f64 = 1e-10;

/// Pairs (p, q(p)) on a grid over W, at least two panel lengths from every
/// boundary: the starting points of Newton.
pub(super) fn lookup_table(map: &HarmonicMap) -> Vec<(Vector2<f64>, Vector2<f64>)> {
    let [x0, y0, x1, y1] = map.ws.bbox();
    let margin = 2.0 * map.panel_length();
    let mut out = Vec::new();
    for iy in 0..LOOKUP_SIDE {
        for ix in 0..LOOKUP_SIDE {
            let p = Vector2::new(
                x0 + (x1 - x0) * (ix as f64 + 0.5) / LOOKUP_SIDE as f64,
                y0 + (y1 - y0) * (iy as f64 + 0.5) / LOOKUP_SIDE as f64,
            );
            if map.ws.clearance([p.x, p.y]) >= margin {
                out.push((p, map.q(p)));
            }
        }
    }
    out
}

/// Solves q(p) = target. Returns None when |target| ≥ 1, when J_q is
/// singular or folded (det ≤ 0) on the way, or when no step that stays in
/// W reduces the residual before convergence.
pub(super) fn inverse(map: &HarmonicMap, target: Vector2<f64>) -> Option<Vector2<f64>> {
    if !(target.norm() < 1.0) {
        return None;
    }
    let table = map.lookup.get_or_init(|| lookup_table(map));
    let (mut p, _) =
        table.iter().min_by(|a, b| (a.1 - target).norm_squared().total_cmp(&(b.1 - target).norm_squared()))?;
    let max_step = 0.25 * bbox_half_diagonal(map);
    let (mut q, mut jac) = map.eval(p);
    let mut res = (target - q).norm();
    for _ in 0..MAX_ITERATIONS {
        if res <= TOLERANCE {
            return Some(p);
        }
        if !(jac.determinant() > 0.0) {
            return None;
        }
        let mut step = jac.try_inverse()? * (target - q);
        if !step.iter().all(|s| s.is_finite()) {
            return None;
        }
        if step.norm() > max_step {
            step *= max_step / step.norm();
        }
        match backtrack(map, p, step, target, res) {
            Some((p_new, q_new, j_new, r_new)) => {
                (p, q, jac, res) = (p_new, q_new, j_new, r_new);
            }
            None => return (res <= ACCEPT).then_some(p),
        }
    }
    (res <= ACCEPT).then_some(p)
}

type Iterate = (Vector2<f64>, Vector2<f64>, nalgebra::Matrix2<f64>, f64);

/// The first of p + step, p + step/2, ... that is inside W and reduces the
/// residual.
fn backtrack(
    map: &HarmonicMap,
    p: Vector2<f64>,
    step: Vector2<f64>,
    target: Vector2<f64>,
    res: f64,
) -> Option<Iterate> {
    let mut lambda = 1.0;
    for _ in 0..MAX_HALVINGS {
        let cand = p + step * lambda;
        if map.ws.clearance([cand.x, cand.y]) > 0.0 {
            let (q, j) = map.eval(cand);
            let r = (target - q).norm();
            if r < res {
                return Some((cand, q, j, r));
            }
        }
        lambda *= 0.5;
    }
    None
}

fn bbox_half_diagonal(map: &HarmonicMap) -> f64 {
    let [x0, y0, x1, y1] = map.ws.bbox();
    0.5 * (x1 - x0).hypot(y1 - y0)
}
