//! The common cost functional (DESIGN.md section 8).
//!
//! Every method is scored by `J = ∫ (β |p - p0|² + ρ |u|²) dt` with `|u| ≤ ū`.
//! For a geometric path the best speed profile is known in closed form, so a
//! path's cost is a line integral `J_path = ∫ c(p) ds` of the per-length cost
//!
//! `c(p) = min_{0<v≤ū} (β r²/v + ρ v)`, r = |p - p0|:
//! - `c = 2 sqrt(βρ) r`       while `sqrt(β/ρ) r ≤ ū` (the free optimum v = r sqrt(β/ρ) is allowed),
//! - `c = β r²/ū + ρ ū`       otherwise (the speed sits on the cap).
//!
//! The two branches meet with equal value and slope at `r_cap = ū sqrt(ρ/β)`.
//!
//! RRT* edges, the fast-marching speed and the scoring of every produced
//! path all go through the [`Functional`] trait, so that no planner
//! hard-codes a cost (STYLE.md, "an OptimizationObjective says what better
//! means"). [`Quadratic`] is the functional of DESIGN.md section 8;
//! [`PathLength`] (c ≡ 1) is path length, and [`Scored`] is the one a sweep
//! chose (`[cost] objective`, DESIGN.md section 16), the one every planner
//! of its jobs is handed.

use hapf_proto::geometry::{self as g, Point};
use hapf_proto::job::{CostParams, Objective};

/// What "cheaper" means for a path: a per-length cost rate and its exact
/// integral along a straight segment.
///
/// Planners take a `&dyn Functional` (or a generic `F: Functional`) rather
/// than [`CostParams`], so the same RRT* and fast-marching code can be
/// checked against closed forms of simpler functionals (path length).
/// Implementations must make `segment` the exact integral of `rate` along
/// the segment, symmetric in its end points and additive under splitting.
pub trait Functional: Sync {
    /// The per-length cost c(p) ≥ 0 (the eikonal right-hand side |∇T| = c).
    fn rate(&self, p: Point) -> f64;
    /// `∫_a^b c(p) ds` along the straight segment from a to b.
    fn segment(&self, a: Point, b: Point) -> f64;
    /// A lower bound on [`Functional::segment`]`(a, b)`, cheaper to evaluate,
    /// given `len = |b - a|`. RRT* compares it against the costs in its
    /// tree to skip exact edge costs that cannot change its choices. The
    /// default, 0, is always valid.
    fn segment_lower_bound(&self, _a: Point, _b: Point, _len: f64) -> f64 {
        0.0
    }
    /// `Σ segment` over consecutive points of a polyline (0 for fewer than two).
    fn path(&self, pts: &[Point]) -> f64 {
        pts.windows(2).map(|w| self.segment(w[0], w[1])).sum()
    }
}

/// The functional of DESIGN.md section 8 for one goal p0:
/// `J_path = ∫ c(p) ds`, c as in the module doc.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quadratic {
    pub beta: f64,
    pub rho: f64,
    pub u_max: f64,
    pub goal: Point,
    /// 2 sqrt(βρ): the slope of c in r on the uncapped branch.
    two_sqrt_br: f64,
    /// r_cap = ū sqrt(ρ/β); +∞ when there is no cap (ū = ∞) or β = 0.
    r_cap: f64,
}

impl Quadratic {
    pub fn new(params: &CostParams, goal: Point) -> Quadratic {
        let CostParams { beta, rho, u_max } = *params;
        let r_cap = if beta > 0.0 { u_max * (rho / beta).sqrt() } else { f64::INFINITY };
        Quadratic { beta, rho, u_max, goal, two_sqrt_br: 2.0 * (beta * rho).sqrt(), r_cap }
    }

    /// The radius where the optimal speed reaches the cap, `r = ū sqrt(ρ/β)`.
    pub fn cap_radius(&self) -> f64 {
        self.r_cap
    }

    /// c as a function of r = |p - p0| (module doc, DESIGN.md section 8).
    pub fn rate_at_radius(&self, r: f64) -> f64 {
        if r <= self.r_cap {
            self.two_sqrt_br * r
        } else {
            self.beta * r * r / self.u_max + self.rho * self.u_max
        }
    }

    /// The speed v(r) that attains c: `min(r sqrt(β/ρ), ū)`.
    pub fn optimal_speed(&self, r: f64) -> f64 {
        if self.rho > 0.0 {
            (r * (self.beta / self.rho).sqrt()).min(self.u_max)
        } else {
            self.u_max
        }
    }

    /// `∫ c ds` over the part `t ∈ [lo, hi]` of a line whose closest point
    /// to p0 is at t = 0, at offset h from p0 (so r² = t² + h²). Splits the
    /// interval at `|t| = sqrt(r_cap² - h²)`, where c changes branch.
    fn line_integral(&self, lo: f64, hi: f64, h: f64) -> f64 {
        let tc = if h < self.r_cap { (self.r_cap * self.r_cap - h * h).sqrt() } else { 0.0 };
        let uncapped = if h < self.r_cap { Some((lo.max(-tc), hi.min(tc))) } else { None };
        let mut total = 0.0;
        match uncapped {
            Some((a, b)) if b > a => {
                total += self.two_sqrt_br * integral_of_r(a, b, h);
                total += self.capped_integral(lo, hi.min(a), h);
                total += self.capped_integral(lo.max(b), hi, h);
            }
            _ => total += self.capped_integral(lo, hi, h),
        }
        total
    }

    /// `∫ (β r²/ū + ρ ū) dt` over `[lo, hi]` (0 when empty), r² = t² + h².
    fn capped_integral(&self, lo: f64, hi: f64, h: f64) -> f64 {
        if hi <= lo {
            return 0.0;
        }
        let len = hi - lo;
        let int_r2 = len * (lo * lo + lo * hi + hi * hi) / 3.0 + h * h * len;
        self.beta * int_r2 / self.u_max + self.rho * self.u_max * len
    }
}

/// `∫_lo^hi sqrt(t² + h²) dt`, the integral of r along a line at offset h.
///
/// Closed form `F(t) = ½ (t sqrt(t²+h²) + h² asinh(t/h))`, with its own
/// branch `F = ½ t|t|` for h = 0 (the segment points at p0). For an interval
/// short against its distance from p0 the difference F(hi) - F(lo) would
/// cancel, so there a 4-point Gauss–Legendre rule is used instead: the
/// integrand is analytic within r_mid of the midpoint, so the rule's error is
/// below ((hi-lo)/(2 r_mid))^8 ≈ 4e-19 relative.
pub fn integral_of_r(lo: f64, hi: f64, h: f64) -> f64 {
    let len = hi - lo;
    if len <= 0.0 {
        return 0.0;
    }
    let mid = 0.5 * (lo + hi);
    let r_mid = mid.hypot(h);
    if len < 1e-2 * r_mid {
        return gauss_legendre_4(|t| t.hypot(h), lo, hi);
    }
    if h * h == 0.0 {
        return 0.5 * (hi * hi.abs() - lo * lo.abs());
    }
    let f = |t: f64| 0.5 * (t * t.hypot(h) + h * h * (t / h).asinh());
    f(hi) - f(lo)
}

/// 4-point Gauss–Legendre quadrature of f over [a, b].
fn gauss_legendre_4(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    const X: [f64; 2] = [0.339_981_043_584_856_3, 0.861_136_311_594_052_6];
    const W: [f64; 2] = [0.652_145_154_862_546_1, 0.347_854_845_137_453_9];
    let (m, r) = (0.5 * (a + b), 0.5 * (b - a));
    let mut s = 0.0;
    for k in 0..2 {
        s += W[k] * (f(m - r * X[k]) + f(m + r * X[k]));
    }
    s * r
}

impl Functional for Quadratic {
    fn rate(&self, p: Point) -> f64 {
        self.rate_at_radius(g::dist(p, self.goal))
    }

    /// Exact `∫ c ds` on the segment: with e the unit direction, t measured
    /// along the line from the foot of the perpendicular from p0, and h the
    /// offset, r² = t² + h², and the integral is [`Quadratic::line_integral`]
    /// over `[(a - p0)·e, (a - p0)·e + |b - a|]`.
    fn segment(&self, a: Point, b: Point) -> f64 {
        let d = g::sub(b, a);
        let len = g::norm(d);
        if len == 0.0 {
            return 0.0;
        }
        let e = [d[0] / len, d[1] / len];
        let ap = g::sub(a, self.goal);
        let t1 = g::dot(ap, e);
        let h = g::cross(e, ap).abs();
        self.line_integral(t1, t1 + len, h)
    }

    /// `len · c(|m - p0|)`, m the segment's midpoint (Jensen): c is convex
    /// and non-decreasing in r (linear, then quadratic with the same value
    /// and slope at r_cap), and r is convex along the line, so c is convex
    /// along the segment and its mean is at least its value at the mean
    /// point. The gap is second order, about (len/r)²/24 relative.
    ///
    /// Lowered by 1e-12 relative and by 1e-13 (r + len) in length, so that
    /// rounding never lifts it above the closed form of
    /// [`Functional::segment`], which forms `t1 + len` with t1 about r and
    /// so loses about an ulp of r in length on short segments.
    fn segment_lower_bound(&self, a: Point, b: Point, len: f64) -> f64 {
        let (mx, my) = (0.5 * (a[0] + b[0]) - self.goal[0], 0.5 * (a[1] + b[1]) - self.goal[1]);
        let r = (mx * mx + my * my).sqrt();
        (self.rate_at_radius(r) * (len * (1.0 - 1e-12) - 1e-13 * (r + len))).max(0.0)
    }
}

/// Path length: c ≡ 1 (`[cost] objective = ["length"]`; and closed-form
/// tests of the planners: a shortest path around a disk is tangent lines
/// plus an arc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PathLength;

impl Functional for PathLength {
    fn rate(&self, _p: Point) -> f64 {
        1.0
    }
    fn segment(&self, a: Point, b: Point) -> f64 {
        g::dist(a, b)
    }
    fn segment_lower_bound(&self, _a: Point, _b: Point, len: f64) -> f64 {
        len * (1.0 - 1e-12)
    }
}

/// The sweep's objective as a functional (DESIGN.md section 16): what RRT*
/// and PRM* optimise edge by edge, what fast marching solves, and what the
/// harness scores every path by. Under `Length` a path's cost is its length
/// in metres whatever ū, since ū scales only the time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scored {
    Quadratic(Quadratic),
    Length(PathLength),
}

impl Scored {
    /// The functional of `objective` for the goal p0 (β, ρ, ū enter only
    /// the quadratic one).
    pub fn new(objective: Objective, params: &CostParams, goal: Point) -> Scored {
        match objective {
            Objective::Quadratic => Scored::Quadratic(Quadratic::new(params, goal)),
            Objective::Length => Scored::Length(PathLength),
        }
    }

    /// Which objective this is.
    pub fn kind(&self) -> Objective {
        match self {
            Scored::Quadratic(_) => Objective::Quadratic,
            Scored::Length(_) => Objective::Length,
        }
    }

    /// c at distance r from the goal: both functionals are radial.
    pub fn rate_at_radius(&self, r: f64) -> f64 {
        match self {
            Scored::Quadratic(q) => q.rate_at_radius(r),
            Scored::Length(_) => 1.0,
        }
    }

    fn inner(&self) -> &dyn Functional {
        match self {
            Scored::Quadratic(q) => q,
            Scored::Length(l) => l,
        }
    }
}

impl Functional for Scored {
    fn rate(&self, p: Point) -> f64 {
        self.inner().rate(p)
    }
    fn segment(&self, a: Point, b: Point) -> f64 {
        self.inner().segment(a, b)
    }
    fn segment_lower_bound(&self, a: Point, b: Point, len: f64) -> f64 {
        self.inner().segment_lower_bound(a, b, len)
    }
}

/// J_path = ∫ c ds of a polyline, exact per segment (DESIGN.md section 8).
/// This is the `cost` column of runs.csv for every method.
pub fn path_cost(params: &CostParams, goal: Point, pts: &[Point]) -> f64 {
    Quadratic::new(params, goal).path(pts)
}

#[cfg(test)]
mod tests {
    use super::*;

    const UNIT: CostParams = CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 };
    const NO_CAP: CostParams = CostParams { beta: 1.0, rho: 1.0, u_max: f64::INFINITY };

    /// Adaptive Simpson quadrature of c along ab, independent of the closed forms.
    fn quadrature(q: &Quadratic, a: Point, b: Point) -> f64 {
        let len = g::dist(a, b);
        let f = |t: f64| {
            q.rate([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]) * len
        };
        #[allow(clippy::too_many_arguments)]
        fn simpson(f: &dyn Fn(f64) -> f64, a: f64, b: f64, fa: f64, fm: f64, fb: f64, whole: f64, tol: f64, depth: u32) -> f64 {
            let m = 0.5 * (a + b);
            let (lm, rm) = (0.5 * (a + m), 0.5 * (m + b));
            let (flm, frm) = (f(lm), f(rm));
            let left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
            let right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
            if depth == 0 || (left + right - whole).abs() <= 15.0 * tol {
                return left + right + (left + right - whole) / 15.0;
            }
            simpson(f, a, m, fa, flm, fm, left, tol / 2.0, depth - 1) + simpson(f, m, b, fm, frm, fb, right, tol / 2.0, depth - 1)
        }
        // 64 fixed pieces first, so that no piece converges falsely.
        (0..64)
            .map(|k| {
                let (a, b) = (k as f64 / 64.0, (k + 1) as f64 / 64.0);
                let (fa, fm, fb) = (f(a), f(0.5 * (a + b)), f(b));
                let whole = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
                simpson(&f, a, b, fa, fm, fb, whole, 1e-15, 30)
            })
            .sum()
    }

    #[test]
    fn free_space_straight_line_costs_sqrt_beta_rho_r_squared() {
        for (beta, rho) in [(1.0, 1.0), (2.0, 0.5), (3.0, 7.0)] {
            let p = CostParams { beta, rho, u_max: f64::INFINITY };
            let goal = [1.0, 1.0];
            for start in [[-4.0, 0.0], [4.0, -4.0], [1.0, 1.5]] {
                let r = g::dist(start, goal);
                let j = path_cost(&p, goal, &[start, goal]);
                let want = (beta * rho).sqrt() * r * r;
                assert!((j - want).abs() <= 1e-12 * want, "{j} vs {want}");
            }
        }
    }

    #[test]
    fn capped_straight_line_of_length_five_costs_139_over_3() {
        // reference/thesis_scenario.md: ∫_0^1 2r dr + ∫_1^5 (r² + 1) dr = 1 + 136/3.
        let j = path_cost(&UNIT, [1.0, 1.0], &[[1.0, -4.0], [1.0, 1.0]]);
        assert!((j - 139.0 / 3.0).abs() < 1e-12, "{j}");
        // Either direction, and along a line that points at p0 from the side.
        let j = path_cost(&UNIT, [0.0, 0.0], &[[0.0, 0.0], [3.0, 4.0]]);
        assert!((j - 139.0 / 3.0).abs() < 1e-12, "{j}");
    }

    #[test]
    fn segments_off_the_goal_match_adaptive_quadrature() {
        let goal = [1.0, 1.0];
        let segs = [
            ([-4.0, 0.0], [3.0, 2.5]),
            ([-4.0, -4.0], [4.0, 4.5]),
            ([0.2, 1.3], [1.9, 0.8]),
            ([4.0, -4.0], [4.0, 4.0]),
            ([1.5, 1.0], [1.5, 1.2]),
            ([-3.0, 1.0], [5.0, 1.0 + 1e-12]),
            ([2.0, 2.0], [2.0 + 1e-4, 2.0 + 3e-5]),
        ];
        for params in [UNIT, NO_CAP, CostParams { beta: 2.0, rho: 0.3, u_max: 0.7 }] {
            let q = Quadratic::new(&params, goal);
            for (a, b) in segs {
                let exact = q.segment(a, b);
                let num = quadrature(&q, a, b);
                assert!((exact - num).abs() <= 1e-10 * num.max(1e-12), "{params:?} {a:?}-{b:?}: {exact} vs {num}");
                assert!((exact - q.segment(b, a)).abs() <= 1e-12 * exact, "not symmetric");
            }
        }
    }

    #[test]
    fn segment_lower_bound_never_exceeds_the_closed_form() {
        // Segments near and far from p0, across the cap radius (1 here),
        // through p0, short and long; and the path-length functional.
        let f = Quadratic::new(&UNIT, [1.0, 1.0]);
        let mut worst_gap = 0.0f64;
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for i in 0..20_000 {
            let a = [1.0 + 8.0 * (next() - 0.5), 1.0 + 8.0 * (next() - 0.5)];
            let scale = [1e-7, 1e-3, 0.1, 1.0, 5.0][i % 5];
            let b = [a[0] + scale * (next() - 0.5), a[1] + scale * (next() - 0.5)];
            let len = g::dist(a, b);
            let (lb, exact) = (f.segment_lower_bound(a, b, len), f.segment(a, b));
            assert!(lb <= exact, "{a:?} {b:?}: bound {lb} above {exact}");
            if exact > 0.0 {
                worst_gap = worst_gap.max(1.0 - lb / exact);
            }
            assert!(PathLength.segment_lower_bound(a, b, len) <= PathLength.segment(a, b));
        }
        // A segment through p0 (r from 0), where Jensen is least tight.
        let (a, b) = ([0.0, 1.0], [2.0, 1.0]);
        assert!(f.segment_lower_bound(a, b, 2.0) <= f.segment(a, b));
        // It is a useful bound, not just a valid one: within 0.1% for short
        // segments far from p0.
        let (a, b) = ([4.0, 1.0], [4.0, 1.2]);
        assert!(f.segment_lower_bound(a, b, 0.2) > 0.999 * f.segment(a, b));
        assert!(worst_gap < 1.0);
    }

    #[test]
    fn segment_cost_is_additive_under_splitting() {
        let q = Quadratic::new(&UNIT, [1.0, 1.0]);
        let (a, b) = ([-4.0, 0.3], [4.5, 2.0]);
        let whole = q.segment(a, b);
        for t in [1e-6, 0.1, 0.37, 0.5, 0.9, 1.0 - 1e-7] {
            let m = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            let parts = q.segment(a, m) + q.segment(m, b);
            assert!((parts - whole).abs() <= 1e-12 * whole, "t = {t}: {parts} vs {whole}");
        }
    }

    #[test]
    fn rate_branches_meet_with_equal_value_and_slope_at_the_cap() {
        let q = Quadratic::new(&CostParams { beta: 2.0, rho: 0.5, u_max: 1.5 }, [0.0, 0.0]);
        let rc = q.cap_radius();
        let (lo, hi) = (q.rate_at_radius(rc - 1e-7), q.rate_at_radius(rc + 1e-7));
        assert!((lo - hi).abs() < 1e-6);
        let slope = |r: f64| (q.rate_at_radius(r + 1e-6) - q.rate_at_radius(r - 1e-6)) / 2e-6;
        assert!((slope(rc - 1e-3) - slope(rc + 1e-3)).abs() < 1e-2);
        // c is the minimum over speeds: the optimal speed attains it.
        for r in [0.1, rc, 3.0 * rc] {
            let v = q.optimal_speed(r);
            let at_v = q.beta * r * r / v + q.rho * v;
            assert!((at_v - q.rate_at_radius(r)).abs() < 1e-12 * at_v);
            for dv in [-1e-3, 1e-3] {
                let w = (v + dv).min(q.u_max);
                assert!(q.beta * r * r / w + q.rho * w >= at_v - 1e-12);
            }
        }
    }
}
