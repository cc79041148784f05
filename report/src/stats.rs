//! Statistics for the report: the Wilcoxon signed-rank test, a seeded
//! percentile bootstrap of the mean, and the usual location and spread.
//!
//! Design choices (recorded for ARCHITECTURE.md):
//! - **Zeros** follow Wilcoxon's method (scipy's default `zero_method =
//!   "wilcox"`): a pair with difference exactly 0 is dropped before ranking,
//!   and `n` counts the remaining pairs. The number dropped is reported.
//! - **Ties** in |d| get average ranks.
//! - **Exact p** for n ≤ [`EXACT_MAX_N`]: the null distribution of W+ is the
//!   distribution of Σ s_i r_i over all 2^n sign vectors s, computed by
//!   dynamic programming over the actual (average) ranks, doubled so that
//!   they are integers. With no ties this is the classical exact
//!   distribution (scipy `method="exact"`); with ties or dropped zeros it is
//!   the exact conditional (permutation) distribution, which is what
//!   scipy's `method="auto"` computes by enumeration for n ≤ 13.
//! - **Normal approximation** above that: mean n(n+1)/4, variance
//!   n(n+1)(2n+1)/24 - Σ(t³-t)/48 over tie groups of size t, and a
//!   continuity correction of 1/2 towards the mean (scipy `correction=True`).
//! - Two-sided p = min(1, 2 min(P(W+ ≤ w), P(W+ ≥ w))).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use statrs::distribution::{ContinuousCDF, Normal};

/// Largest number of non-zero differences for which the exact (conditional)
/// distribution is used; the state space is n·n(n+1) integers, tiny.
pub const EXACT_MAX_N: usize = 50;

/// How a Wilcoxon p-value was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PMethod {
    /// Exact distribution of W+ over the 2^n sign flips of the actual ranks.
    Exact,
    /// Normal approximation with tie and continuity corrections.
    Normal,
}

/// The result of a two-sided Wilcoxon signed-rank test on paired differences.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wilcoxon {
    /// Non-zero differences that were ranked.
    pub n: usize,
    /// Differences exactly 0, dropped (Wilcoxon's zero method).
    pub zeros: usize,
    /// Sum of the ranks of the positive differences.
    pub w_plus: f64,
    /// Sum of the ranks of the negative differences.
    pub w_minus: f64,
    /// min(W+, W-), the statistic scipy reports for the two-sided test.
    pub statistic: f64,
    pub p_value: f64,
    pub method: PMethod,
}

/// Average ranks (1-based) of `v`, and the sizes of its tie groups.
fn average_ranks(v: &[f64]) -> (Vec<f64>, Vec<usize>) {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut ranks = vec![0.0; v.len()];
    let mut ties = Vec::new();
    let mut i = 0;
    while i < idx.len() {
        let mut j = i + 1;
        while j < idx.len() && v[idx[j]] == v[idx[i]] {
            j += 1;
        }
        // Positions i..j (0-based) share the mean of ranks i+1..=j.
        let r = (i + j + 1) as f64 / 2.0;
        for &k in &idx[i..j] {
            ranks[k] = r;
        }
        ties.push(j - i);
        i = j;
    }
    (ranks, ties)
}

/// The two-sided Wilcoxon signed-rank test of H0 "the differences `d` are
/// symmetric about 0". Returns None when `d` holds a NaN or no differences
/// at all. With every difference 0, p = 1.
pub fn wilcoxon_signed_rank(d: &[f64]) -> Option<Wilcoxon> {
    wilcoxon_with(d, EXACT_MAX_N)
}

/// The same test, forcing the normal approximation (exposed for tests and
/// for callers that want scipy's `method="asymptotic", correction=True`).
pub fn wilcoxon_normal(d: &[f64]) -> Option<Wilcoxon> {
    wilcoxon_with(d, 0)
}

fn wilcoxon_with(d: &[f64], exact_max_n: usize) -> Option<Wilcoxon> {
    if d.is_empty() || d.iter().any(|x| x.is_nan()) {
        return None;
    }
    let nz: Vec<f64> = d.iter().copied().filter(|x| *x != 0.0).collect();
    let zeros = d.len() - nz.len();
    let n = nz.len();
    let abs: Vec<f64> = nz.iter().map(|x| x.abs()).collect();
    let (ranks, ties) = average_ranks(&abs);
    let w_plus: f64 = nz.iter().zip(&ranks).filter(|(x, _)| **x > 0.0).map(|(_, r)| r).sum();
    let w_minus: f64 = nz.iter().zip(&ranks).filter(|(x, _)| **x < 0.0).map(|(_, r)| r).sum();
    let statistic = w_plus.min(w_minus);
    if n == 0 {
        return Some(Wilcoxon { n, zeros, w_plus, w_minus, statistic, p_value: 1.0, method: PMethod::Exact });
    }
    let (p_value, method) = if n <= exact_max_n {
        (exact_p(&ranks, w_plus), PMethod::Exact)
    } else {
        (normal_p(n, &ties, w_plus), PMethod::Normal)
    };
    Some(Wilcoxon { n, zeros, w_plus, w_minus, statistic, p_value, method })
}

/// Exact two-sided p of W+ = `w_plus` under random signs on `ranks`.
/// Ranks are multiples of 1/2, so 2·rank is an integer and the distribution
/// of 2·W+ is a subset-sum count: counts[s] = #{sign vectors with 2W+ = s}.
fn exact_p(ranks: &[f64], w_plus: f64) -> f64 {
    let twice: Vec<usize> = ranks.iter().map(|r| (2.0 * r).round() as usize).collect();
    let total: usize = twice.iter().sum();
    let mut counts = vec![0.0f64; total + 1];
    counts[0] = 1.0;
    let mut reach = 0;
    for &r in &twice {
        for s in (0..=reach).rev() {
            if counts[s] != 0.0 {
                counts[s + r] += counts[s];
            }
        }
        reach += r;
    }
    let all: f64 = counts.iter().sum();
    let w2 = (2.0 * w_plus).round() as usize;
    let lower: f64 = counts[..=w2].iter().sum::<f64>() / all;
    let upper: f64 = counts[w2..].iter().sum::<f64>() / all;
    (2.0 * lower.min(upper)).min(1.0)
}

/// Normal-approximation two-sided p with tie correction and a continuity
/// correction of 1/2 towards the mean.
fn normal_p(n: usize, ties: &[usize], w_plus: f64) -> f64 {
    let nf = n as f64;
    let mean = nf * (nf + 1.0) / 4.0;
    let tie_term: f64 = ties.iter().map(|&t| (t as f64).powi(3) - t as f64).sum();
    let var = nf * (nf + 1.0) * (2.0 * nf + 1.0) / 24.0 - tie_term / 48.0;
    if var <= 0.0 {
        return 1.0;
    }
    let dev = w_plus - mean;
    let z = (dev - 0.5 * dev.signum()) / var.sqrt();
    match Normal::new(0.0, 1.0) {
        Ok(std_normal) => (2.0 * std_normal.sf(z.abs())).min(1.0),
        Err(_) => f64::NAN,
    }
}

/// Holm's step-down correction (Holm 1979) of a family of p-values, in the
/// input's order: with the m finite p-values sorted ascending,
/// p̃_(i) = max_{j ≤ i} min(1, (m - j + 1) p_(j)). It controls the
/// family-wise error rate at α without assuming independence, and is never
/// less powerful than Bonferroni (p̃ ≤ m p). NaN p-values (tests that could
/// not be made) are not in the family and stay NaN.
pub fn holm(p: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..p.len()).filter(|&i| p[i].is_finite()).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]).then(a.cmp(&b)));
    let m = order.len();
    let mut out = vec![f64::NAN; p.len()];
    let mut running = 0.0f64;
    for (j, &i) in order.iter().enumerate() {
        running = running.max(((m - j) as f64 * p[i]).min(1.0));
        out[i] = running;
    }
    out
}

/// The arithmetic mean; NaN for no values.
pub fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.iter().sum::<f64>() / v.len() as f64
}

/// The median (mean of the two middle values for even n); NaN for none.
pub fn median(v: &[f64]) -> f64 {
    quantile(v, 0.5)
}

/// The sample standard deviation, sqrt(Σ(x - x̄)²/(n-1)); NaN for n < 2.
pub fn sd(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return f64::NAN;
    }
    let m = mean(v);
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// The q-quantile by linear interpolation between order statistics
/// (Hyndman & Fan type 7, numpy's default); NaN for no values.
pub fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    quantile_sorted(&s, q)
}

/// The type-7 `q`-quantile of values that may be +∞ (a start no seed
/// reached has an unbounded gap): ∞ when the upper of the two order
/// statistics it interpolates is ∞ and it has weight, else [`quantile`]
/// (whose ∞ - ∞ would give NaN). NaN for no values.
pub fn quantile_unbounded(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let h = (s.len() - 1) as f64 * q.clamp(0.0, 1.0);
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    if s[hi].is_infinite() && (h > lo as f64 || s[lo].is_infinite()) {
        return s[hi];
    }
    quantile_sorted(&s, q)
}

fn quantile_sorted(s: &[f64], q: f64) -> f64 {
    let h = (s.len() - 1) as f64 * q.clamp(0.0, 1.0);
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    s[lo] + (h - lo as f64) * (s[hi] - s[lo])
}

/// Default number of bootstrap resamples.
pub const BOOTSTRAP_RESAMPLES: usize = 2000;

/// Percentile bootstrap (1-`alpha`) confidence interval of the mean:
/// `resamples` resamples of size n with replacement drawn by a ChaCha8Rng
/// seeded with `seed`, and the α/2 and 1-α/2 type-7 quantiles of their
/// means. Returns (NaN, NaN) for no values; a single value gives (x, x).
pub fn bootstrap_mean_ci(v: &[f64], resamples: usize, alpha: f64, seed: u64) -> (f64, f64) {
    bootstrap_ci(v, mean, resamples, alpha, seed)
}

/// Percentile bootstrap (1-`alpha`) confidence interval of any statistic
/// (see [`bootstrap_mean_ci`]). The result depends on the order of `v`;
/// callers that want order independence sort it first.
pub fn bootstrap_ci(v: &[f64], stat: fn(&[f64]) -> f64, resamples: usize, alpha: f64, seed: u64) -> (f64, f64) {
    if v.is_empty() || resamples == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = v.len();
    let mut buf = vec![0.0; n];
    let mut stats: Vec<f64> = (0..resamples)
        .map(|_| {
            for b in buf.iter_mut() {
                *b = v[rng.random_range(0..n)];
            }
            stat(&buf)
        })
        .collect();
    stats.sort_by(f64::total_cmp);
    (quantile_sorted(&stats, alpha / 2.0), quantile_sorted(&stats, 1.0 - alpha / 2.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs().max(1e-300)
    }

    // Reference values: scipy.stats.wilcoxon, scipy 1.17.1, computed for
    // this test (two-sided, zero_method="wilcox").

    #[test]
    fn exact_p_matches_scipy_without_ties() {
        // Hollander & Wolfe (1973) depression data, x - y; scipy: T = 5, p = 0.0390625.
        let x = [1.83, 0.50, 1.62, 2.48, 1.68, 1.88, 1.55, 3.06, 1.30];
        let y = [0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29];
        let d: Vec<f64> = x.iter().zip(&y).map(|(a, b)| a - b).collect();
        let w = wilcoxon_signed_rank(&d).unwrap();
        assert_eq!((w.statistic, w.method, w.n), (5.0, PMethod::Exact, 9));
        assert!(close(w.p_value, 0.0390625, 1e-12), "{}", w.p_value);

        let d1 = [-3.1, 1.2, 4.5, 2.2, -0.7, 5.9, 3.3, 6.1, -1.8, 2.9, 7.4, 0.4];
        let w = wilcoxon_signed_rank(&d1).unwrap();
        assert_eq!(w.statistic, 13.0);
        assert!(close(w.p_value, 0.04248046875, 1e-12), "{}", w.p_value);

        // n = 20: scipy exact T = 50, p = 0.039989471435546875.
        let d5 = [
            0.5, -1.5, 2.5, 3.5, -4.5, 5.5, 6.5, 7.5, -8.5, 9.5, 10.5, 11.5, 12.5, -13.5, 14.5, 15.5, 16.5, 17.5, 18.5,
            -19.5,
        ];
        let w = wilcoxon_signed_rank(&d5).unwrap();
        assert_eq!(w.statistic, 50.0);
        assert!(close(w.p_value, 0.039989471435546875, 1e-12), "{}", w.p_value);
    }

    #[test]
    fn exact_conditional_p_matches_scipy_permutation_with_ties_and_zeros() {
        // scipy method="auto" (exact permutation for n <= 13): T = 5.5, p = 0.05078125.
        let d2 = [2.0, -1.0, 3.0, 0.0, 2.0, 4.0, -2.0, 5.0, 0.0, 3.0, 1.0];
        let w = wilcoxon_signed_rank(&d2).unwrap();
        assert_eq!((w.n, w.zeros, w.statistic, w.method), (9, 2, 5.5, PMethod::Exact));
        assert!(close(w.p_value, 0.05078125, 1e-12), "{}", w.p_value);
    }

    #[test]
    fn normal_p_matches_scipy_asymptotic_with_ties_zeros_and_correction() {
        // scipy method="asymptotic", correction=True.
        let d2 = [2.0, -1.0, 3.0, 0.0, 2.0, 4.0, -2.0, 5.0, 0.0, 3.0, 1.0];
        let w = wilcoxon_normal(&d2).unwrap();
        assert_eq!(w.method, PMethod::Normal);
        assert!(close(w.p_value, 0.04940018799120368, 1e-9), "{}", w.p_value);
        let d3 = [
            1.0, 2.0, 2.0, -3.0, 4.0, 0.0, 5.0, 5.0, -1.0, 6.0, 7.0, 0.0, 2.0, 3.0, -4.0, 8.0, 9.0, 3.0, 1.0, -2.0,
        ];
        let w = wilcoxon_normal(&d3).unwrap();
        assert_eq!(w.statistic, 28.0);
        assert!(close(w.p_value, 0.012836390333700277, 1e-9), "{}", w.p_value);
    }

    #[test]
    fn large_n_uses_normal_and_matches_scipy() {
        // numpy default_rng(7).normal(0.3, 1, 60) rounded to 6 digits;
        // scipy (auto -> asymptotic for n > 50, correction=True): T = 795, p = 0.3790155860994756.
        let d4 = [
            0.30123, 0.598746, 0.025862, -0.590592, -0.154671, -0.691647, 0.360144, 1.640215, -0.192207, -0.320475,
            0.789842, 0.656887, 0.405414, -0.630468, 0.270748, 0.995303, -1.044215, -0.157616, -1.601223, -0.989538,
            -1.541735, 0.064909, -0.967446, 0.571264, 0.456751, 0.113069, -2.21676, -0.238693, 0.251499, 0.413309,
            -1.230136, -0.177753, -0.678519, -0.508837, 1.360899, -0.507535, 0.267478, 1.18439, -0.2836, 0.188298,
            0.410464, 0.363782, -0.925056, 0.37614, 1.658823, -1.247145, 1.159383, 0.419354, -0.34147, 2.300417,
            1.06226, -0.899289, 0.374516, 0.87669, 0.111218, 0.98291, 0.233483, 0.967248, 1.738523, -0.375662,
        ];
        let w = wilcoxon_signed_rank(&d4).unwrap();
        assert_eq!((w.method, w.statistic), (PMethod::Normal, 795.0));
        assert!(close(w.p_value, 0.3790155860994756, 1e-9), "{}", w.p_value);
    }

    #[test]
    fn wilcoxon_is_symmetric_and_handles_degenerate_input() {
        let d = [1.0, -2.0, 3.5, 4.0, 0.25];
        let neg: Vec<f64> = d.iter().map(|x| -x).collect();
        let (a, b) = (wilcoxon_signed_rank(&d).unwrap(), wilcoxon_signed_rank(&neg).unwrap());
        assert_eq!((a.w_plus, a.p_value), (b.w_minus, b.p_value));
        assert_eq!(wilcoxon_signed_rank(&[0.0, 0.0]).unwrap().p_value, 1.0);
        assert!(wilcoxon_signed_rank(&[]).is_none());
        assert!(wilcoxon_signed_rank(&[1.0, f64::NAN]).is_none());
        // All five positive: p = 2/2^5.
        assert_eq!(wilcoxon_signed_rank(&[1.0, 2.0, 3.0, 4.0, 5.0]).unwrap().p_value, 0.0625);
    }

    #[test]
    fn bootstrap_ci_contains_the_mean_and_is_reproducible_by_seed() {
        let v = [3.0, 7.5, 1.25, 9.0, 4.0, 4.5, 12.0, 0.5, 6.0, 5.5];
        let (lo, hi) = bootstrap_mean_ci(&v, BOOTSTRAP_RESAMPLES, 0.05, 42);
        let m = mean(&v);
        assert!(lo < m && m < hi, "{lo} < {m} < {hi}");
        assert!(lo >= 0.5 && hi <= 12.0);
        assert_eq!(bootstrap_mean_ci(&v, BOOTSTRAP_RESAMPLES, 0.05, 42), (lo, hi));
        assert_ne!(bootstrap_mean_ci(&v, BOOTSTRAP_RESAMPLES, 0.05, 43), (lo, hi));
        // The bootstrap sd of the mean is about sd/sqrt(n): the 95% width is near 3.9 of those.
        let width = hi - lo;
        let se = sd(&v) / (v.len() as f64).sqrt();
        assert!(width > 2.5 * se && width < 5.0 * se, "width {width}, se {se}");
        assert_eq!(bootstrap_mean_ci(&[2.0], 100, 0.05, 1), (2.0, 2.0));
        assert!(bootstrap_mean_ci(&[], 100, 0.05, 1).0.is_nan());
    }

    #[test]
    fn median_sd_and_quantile_match_closed_forms() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&[]).is_nan());
        assert!((sd(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]) - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
        assert_eq!(quantile(&[1.0, 2.0, 3.0, 4.0, 5.0], 0.25), 2.0);
        let ranks = average_ranks(&[10.0, 20.0, 20.0, 5.0]);
        assert_eq!(ranks, (vec![2.0, 3.5, 3.5, 1.0], vec![1, 1, 2]));
    }

    #[test]
    fn holm_matches_the_step_down_closed_form_and_skips_nan() {
        // m = 4 finite: sorted 0.01, 0.02, 0.03, 0.5 -> 0.04, 0.06, 0.06 (monotone), 0.5.
        let adj = holm(&[0.03, 0.5, 0.01, f64::NAN, 0.02]);
        let want = [0.06, 0.5, 0.04, f64::NAN, 0.06];
        for (a, w) in adj.iter().zip(want) {
            assert!((a.is_nan() && w.is_nan()) || (a - w).abs() < 1e-15, "{adj:?}");
        }
        // Capped at 1, and never below the raw p.
        let big = holm(&[0.4, 0.6]);
        assert_eq!(big, vec![0.8, 0.8]);
        assert_eq!(holm(&[0.9, 0.6]), vec![1.0, 1.0]);
        assert!(holm(&[]).is_empty());
    }

    #[test]
    fn unbounded_quantiles_are_type_7_on_finite_values_and_infinite_only_where_an_infinity_has_weight() {
        let finite = [4.0, 1.0, 3.0, 2.0];
        for q in [0.0, 0.1, 0.25, 0.5, 0.9, 1.0] {
            assert_eq!(quantile_unbounded(&finite, q), quantile(&finite, q));
        }
        // 1, 2, 3, ∞: h = 3q; the median interpolates 2 and 3, the 75% quantile 3 and ∞.
        let v = [f64::INFINITY, 1.0, 3.0, 2.0];
        assert_eq!(quantile_unbounded(&v, 0.5), 2.5);
        assert_eq!(quantile_unbounded(&v, 2.0 / 3.0), 3.0, "weight 0 on ∞");
        assert_eq!(quantile_unbounded(&v, 0.75), f64::INFINITY);
        assert!(quantile(&v, 0.75).is_infinite() || quantile(&v, 0.75).is_nan());
        assert_eq!(quantile_unbounded(&[f64::INFINITY, f64::INFINITY], 0.5), f64::INFINITY, "not ∞ - ∞ = NaN");
        assert!(quantile_unbounded(&[], 0.5).is_nan());
    }
}
