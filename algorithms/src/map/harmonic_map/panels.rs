//! Panels: every boundary of W cut into straight segments, each carrying a
//! constant density, and the closed-form single-layer kernel of one panel
//! (DESIGN.md section 2, "Panels" and "Basis").
//!
//! Panel data is stored as a struct of arrays so that the direct sum over
//! panels streams through memory.

use std::ops::Range;

/// A closed polygonal boundary in the normalised frame, before it is cut.
pub(super) struct Loop {
    pub vertices: Vec<[f64; 2]>,
    /// Each edge gets `max(1, round(len / target))` panels (the outer
    /// boundary, so that its count matches the request) when false, or
    /// `max(1, ceil(len / target))` (obstacles: no panel longer than the
    /// outer ones) when true.
    pub ceil: bool,
    /// Whether the panels next to vertex i are graded towards it (see
    /// [`GRADING_LEVELS`]).
    pub graded: Vec<bool>,
    /// Under the feature rule, the panel ends of edge i as parameters
    /// 0 = t_0 < ... < t_n = 1 (before grading); None for the uniform rule.
    pub breaks: Option<Vec<Vec<f64>>>,
}

/// At a graded vertex, the panel next to it is split geometrically into
/// panels of 1/2, 1/4, ..., 1/2^GRADING_LEVELS of its length. At a corner
/// where W's interior angle exceeds π the density is singular (like
/// r^(π/α - 1)); uniform panels there leave errors of 1e-2 in q within a
/// panel length of the corner, graded ones do not.
pub(super) const GRADING_LEVELS: i32 = 6;

/// Edge parameters t in [0, 1] of the panel ends: `pieces` equal panels,
/// with the first and last ones split geometrically towards graded ends.
fn edge_breaks(pieces: usize, grade_start: bool, grade_end: bool) -> Vec<f64> {
    let first = 1.0 / pieces as f64;
    let t: Vec<f64> = (0..=pieces).map(|i| i as f64 * first).collect();
    graded_breaks(t, grade_start.then_some(first), grade_end.then_some(first))
}

/// Adds the geometric grading to breaks `t`: the first panel (of length
/// `start`, if graded) split at start/2, start/4, ..., the last one (of
/// length `end`) likewise towards 1.
fn graded_breaks(mut t: Vec<f64>, start: Option<f64>, end: Option<f64>) -> Vec<f64> {
    for level in 1..=GRADING_LEVELS {
        let h = 0.5f64.powi(level);
        if let Some(first) = start {
            t.push(first * h);
        }
        if let Some(last) = end {
            t.push(1.0 - last * h);
        }
    }
    t.sort_by(f64::total_cmp);
    t.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    t
}

/// All panels of the map, outer boundary first, then obstacle by obstacle.
#[derive(Debug, Clone, Default)]
pub(super) struct Panels {
    /// Start point A_j.
    pub ax: Vec<f64>,
    pub ay: Vec<f64>,
    /// d_j = B_j - A_j.
    pub dx: Vec<f64>,
    pub dy: Vec<f64>,
    /// L_j = |d_j|.
    pub len: Vec<f64>,
    /// 1 / L_j².
    pub inv_len2: Vec<f64>,
    /// Panel ranges: `loops[0]` is the outer boundary, `loops[k + 1]` obstacle k.
    pub loops: Vec<Range<usize>>,
}

impl Panels {
    /// Cuts each loop's edges into equal panels of length about `target`.
    pub fn cut(loops: &[Loop], target: f64) -> Panels {
        let mut p = Panels::default();
        for lp in loops {
            let start = p.len.len();
            let n = lp.vertices.len();
            for i in 0..n {
                let a = lp.vertices[i];
                let b = lp.vertices[(i + 1) % n];
                let edge = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
                let (gs, ge) = (lp.graded[i], lp.graded[(i + 1) % n]);
                let breaks = match &lp.breaks {
                    Some(b) => {
                        let t = &b[i];
                        let (first, last) = (t[1], 1.0 - t[t.len() - 2]);
                        graded_breaks(t.clone(), gs.then_some(first), ge.then_some(last))
                    }
                    None => {
                        let ratio = edge / target;
                        let pieces = if lp.ceil { ratio.ceil() } else { ratio.round() }.max(1.0) as usize;
                        edge_breaks(pieces, gs, ge)
                    }
                };
                let at = |t: f64| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
                for w in breaks.windows(2) {
                    p.push(at(w[0]), at(w[1]));
                }
            }
            p.loops.push(start..p.len.len());
        }
        p
    }

    fn push(&mut self, a: [f64; 2], b: [f64; 2]) {
        let d = [b[0] - a[0], b[1] - a[1]];
        let l2 = d[0] * d[0] + d[1] * d[1];
        self.ax.push(a[0]);
        self.ay.push(a[1]);
        self.dx.push(d[0]);
        self.dy.push(d[1]);
        self.len.push(l2.sqrt());
        self.inv_len2.push(1.0 / l2);
    }

    pub fn count(&self) -> usize {
        self.len.len()
    }

    /// Midpoint c_j = A_j + d_j / 2, the collocation point of panel j.
    pub fn midpoint(&self, j: usize) -> [f64; 2] {
        [self.ax[j] + 0.5 * self.dx[j], self.ay[j] + 0.5 * self.dy[j]]
    }

    /// End point B_j.
    pub fn end(&self, j: usize) -> [f64; 2] {
        [self.ax[j] + self.dx[j], self.ay[j] + self.dy[j]]
    }

    /// w_j(p) and ∇w_j(p), see [`kernel`].
    #[inline(always)]
    pub fn kernel_at(&self, j: usize, px: f64, py: f64) -> Kernel {
        kernel(self.ax[j], self.ay[j], self.dx[j], self.dy[j], self.len[j], self.inv_len2[j], px, py)
    }
}

/// One panel's potential `w = ∫_panel log|p - s|² ds` and its gradient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Kernel {
    pub w: f64,
    pub gx: f64,
    pub gy: f64,
}

/// The closed-form single-layer kernel of one straight panel (DESIGN.md
/// section 2, "Basis" and "Jacobian"). With d = B - A, r = p - A,
/// a = d·r/|d|², b = (d_x r_y - d_y r_x)/|d|² and
/// T = atan(a/b) + atan((1-a)/b):
///
/// - `w = |d| [ (1-a) log|r-d|² + a log|r|² + 2 b T - 2 ]`, with 0·log 0 = 0
///   (so the panel's own end points are finite) and b T → 0 as b → 0;
/// - in the panel frame (ξ along d from the midpoint, η normal, half-length
///   h): `∂w/∂ξ = log(|r|²/|r-d|²)` and `∂w/∂η = 2 T`, since
///   (ξ+h)/η = a/b and (ξ-h)/η = -(1-a)/b. The two atans stay separate: one
///   combined atan jumps by π near the panel.
///
/// So the potential and the gradient share two logs and two atans.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn kernel(ax: f64, ay: f64, dx: f64, dy: f64, len: f64, inv_len2: f64, px: f64, py: f64) -> Kernel {
    let rx = px - ax;
    let ry = py - ay;
    let a = (dx * rx + dy * ry) * inv_len2;
    let b = (dx * ry - dy * rx) * inv_len2;
    let r2 = rx * rx + ry * ry;
    let ex = rx - dx;
    let ey = ry - dy;
    let e2 = ex * ex + ey * ey;
    let ln_r2 = r2.ln();
    let ln_e2 = e2.ln();
    // On the panel's line (b = 0) the η-derivative is 0 off the panel and
    // jumps by ±2π across it; 0 is the mean of the two sides.
    let t = if b == 0.0 { 0.0 } else { (a / b).atan() + ((1.0 - a) / b).atan() };
    let near_a = if r2 == 0.0 { 0.0 } else { a * ln_r2 };
    let near_b = if e2 == 0.0 { 0.0 } else { (1.0 - a) * ln_e2 };
    let w = len * (near_b + near_a + 2.0 * b * t - 2.0);
    let dxi = ln_r2 - ln_e2;
    let deta = 2.0 * t;
    let inv_len = len * inv_len2;
    // Back to world axes: ξ-axis = d/L, η-axis = (-d_y, d_x)/L.
    Kernel { w, gx: (dx * dxi - dy * deta) * inv_len, gy: (dy * dxi + dx * deta) * inv_len }
}

/// The self term w_j(c_j) = 2 L (ln(L/2) - 1) at a panel's own midpoint
/// (DESIGN.md section 2).
pub(super) fn self_term(len: f64) -> f64 {
    2.0 * len * ((0.5 * len).ln() - 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ log|p - s|² ds by composite Gauss–Legendre on many sub-intervals:
    /// an independent value for the closed form.
    fn quadrature(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
        let nodes = [-0.906_179_845_938_664, -0.538_469_310_105_683, 0.0, 0.538_469_310_105_683, 0.906_179_845_938_664];
        let weights = [
            0.236_926_885_056_189,
            0.478_628_670_499_366,
            0.568_888_888_888_889,
            0.478_628_670_499_366,
            0.236_926_885_056_189,
        ];
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let m = 2000;
        let mut s = 0.0;
        for i in 0..m {
            for (x, wt) in nodes.iter().zip(weights) {
                let u = (i as f64 + 0.5 + 0.5 * x) / m as f64;
                let q = [a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])];
                s += wt * 0.5 / m as f64 * ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).ln();
            }
        }
        s * len
    }

    fn eval(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> Kernel {
        let d = [b[0] - a[0], b[1] - a[1]];
        let l2 = d[0] * d[0] + d[1] * d[1];
        kernel(a[0], a[1], d[0], d[1], l2.sqrt(), 1.0 / l2, p[0], p[1])
    }

    #[test]
    fn closed_form_matches_quadrature_off_the_panel() {
        let (a, b) = ([0.3, -0.2], [1.1, 0.4]);
        for p in [[0.0, 1.0], [2.0, -1.0], [0.7, 0.15], [0.7, 0.05], [-0.5, -0.5], [1.5, 0.7]] {
            let k = eval(a, b, p);
            let q = quadrature(a, b, p);
            assert!((k.w - q).abs() < 1e-9, "p={p:?}: closed {} quadrature {q}", k.w);
        }
    }

    #[test]
    fn gradient_matches_finite_differences_on_both_sides_of_the_panel() {
        let (a, b) = ([0.3, -0.2], [1.1, 0.4]);
        let h = 1e-6;
        // Points close to the panel on either side, near its ends and beyond.
        for p in [[0.7, 0.11], [0.7, 0.09], [0.3, -0.19], [1.2, 0.48], [1.5, 0.7], [-0.1, -0.5]] {
            let k = eval(a, b, p);
            let fx = (eval(a, b, [p[0] + h, p[1]]).w - eval(a, b, [p[0] - h, p[1]]).w) / (2.0 * h);
            let fy = (eval(a, b, [p[0], p[1] + h]).w - eval(a, b, [p[0], p[1] - h]).w) / (2.0 * h);
            assert!((k.gx - fx).abs() < 1e-6 && (k.gy - fy).abs() < 1e-6, "p={p:?}: {k:?} vs ({fx}, {fy})");
        }
    }

    #[test]
    fn endpoints_and_the_panel_line_give_finite_limits() {
        let (a, b) = ([0.0, 0.0], [2.0, 0.0]);
        // Closed forms on the line: w(A) = L(log L² - 2), w(mid) = 2L(ln(L/2) - 1).
        assert!((eval(a, b, a).w - 2.0 * (4f64.ln() - 2.0)).abs() < 1e-14);
        assert!((eval(a, b, b).w - 2.0 * (4f64.ln() - 2.0)).abs() < 1e-14);
        assert!((eval(a, b, [1.0, 0.0]).w - self_term(2.0)).abs() < 1e-14);
        // Beyond the end, on the line: the η-derivative vanishes.
        let k = eval(a, b, [3.0, 0.0]);
        assert!(k.w.is_finite() && k.gy == 0.0);
        assert!((k.w - quadrature(a, b, [3.0, 0.0])).abs() < 1e-9);
    }

    #[test]
    fn grading_halves_panels_towards_a_graded_end() {
        let t = edge_breaks(4, true, false);
        assert_eq!(t.len(), 5 + GRADING_LEVELS as usize);
        assert_eq!(t[1], 0.25 * 0.5f64.powi(GRADING_LEVELS));
        assert_eq!(*t.last().unwrap(), 1.0);
        // A one-panel edge graded at both ends shares its midpoint.
        let t = edge_breaks(1, true, true);
        assert_eq!(t.len(), 2 * GRADING_LEVELS as usize + 1);
        assert!(t.windows(2).all(|w| w[1] > w[0]));
    }

    #[test]
    fn potential_is_symmetric_in_the_panel_direction() {
        let (a, b) = ([0.3, -0.2], [1.1, 0.4]);
        for p in [[0.0, 1.0], [0.7, 0.11], [1.3, 0.4]] {
            let k1 = eval(a, b, p);
            let k2 = eval(b, a, p);
            assert!((k1.w - k2.w).abs() < 1e-13 && (k1.gx - k2.gx).abs() < 1e-12 && (k1.gy - k2.gy).abs() < 1e-12);
        }
    }
}
