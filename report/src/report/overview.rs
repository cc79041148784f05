//! The sweep summary that opens report.md when a sweep has more than one
//! configuration: which configuration is best for each method, by how much,
//! and which axes matter; then the paired tests against RRT* of every
//! configuration with Holm-corrected p-values. The detailed sections follow
//! only for the configurations [`detail_configs`] picks.
//!
//! - Gap of a start: median cost over seeds / T(start) - 1 (summary.csv's
//!   `optimality_gap`; ARCHITECTURE.md, "The optimality gap"). A
//!   configuration's score is the median gap over its starts, a start that
//!   no seed reached counting as ∞ (ties: the higher reach rate first); its
//!   worst gap is the largest.
//! - Main effect of an axis on the gap: at each value of the axis, the
//!   median of the (finite) start gaps of every configuration with that
//!   value (so taken across the other axes), per method.
//! - A method whose costs are the same in every configuration (it uses
//!   none of their settings) gets one line and one test, not one per
//!   configuration, so it neither fills the tables nor inflates the family.
//! - Holm's correction ([`crate::stats::holm`]) over the family of every
//!   (configuration, method) test made in the report, so that "significant"
//!   survives the number of configurations tried.

use super::paired::paired;
use super::{pct, sig4, Ctx};
use crate::axes::{axis_value, swept_axes};
use crate::format::axis_label;
use crate::stats::{holm, median};
use hapf_proto::job::Method;
use std::fmt::Write as _;

/// One configuration of one method, scored by its start gaps.
#[derive(Debug, Clone)]
pub(crate) struct Scored<'a> {
    pub config: &'a str,
    /// Median over starts of the start gaps (finite ones).
    pub median_gap: f64,
    /// Largest start gap; ∞ when a start has no succeeding seed.
    pub worst_gap: f64,
    /// Succeeding rows / rows, over all starts and seeds.
    pub reach: f64,
    pub median_train_s: f64,
}

/// The methods ranked: those under test, in registry order.
fn ranked_methods(ctx: &Ctx) -> Vec<Method> {
    Method::ALL.into_iter().filter(|m| !m.info().baseline && !ctx.own_configs(*m).is_empty()).collect()
}

/// Each configuration of `method`, best (lowest median gap) first; ties and
/// NaN by name.
pub(crate) fn ranking<'a>(ctx: &Ctx<'a>, method: Method) -> Vec<Scored<'a>> {
    let mut v: Vec<Scored> = ctx
        .own_configs(method)
        .into_iter()
        .map(|config| {
            let lines: Vec<_> = ctx.summary.iter().filter(|s| s.config == config && s.method == method).collect();
            // A start no seed reached has an unbounded gap.
            let gaps: Vec<f64> = lines
                .iter()
                .map(|s| if s.n_success == 0 { f64::INFINITY } else { s.optimality_gap })
                .filter(|g| !g.is_nan())
                .collect();
            let worst = gaps.iter().copied().fold(f64::NAN, f64::max);
            let (ok, n) = lines.iter().fold((0, 0), |(a, b), s| (a + s.n_success, b + s.n));
            let train: Vec<f64> = ctx.rows_in(config, method).iter().map(|r| r.train_s).filter(|x| x.is_finite()).collect();
            Scored {
                config,
                median_gap: median_unbounded(&gaps),
                worst_gap: worst,
                reach: if n == 0 { f64::NAN } else { ok as f64 / n as f64 },
                median_train_s: median(&train),
            }
        })
        .collect();
    let key = |s: &Scored| if s.median_gap.is_nan() { f64::INFINITY } else { s.median_gap };
    v.sort_by(|a, b| key(a).total_cmp(&key(b)).then(b.reach.total_cmp(&a.reach)).then(a.config.cmp(b.config)));
    v
}

/// The median of values that may be +∞ (unreached starts): ∞ when the
/// upper middle value is, else the type-7 median (which ∞ - ∞ would spoil).
fn median_unbounded(v: &[f64]) -> f64 {
    crate::stats::quantile_unbounded(v, 0.5)
}

/// Whether every configuration of `method` gave the same median costs at
/// every start (a method that uses none of the configurations' settings,
/// such as harmonic while it still runs once per HAPF configuration):
/// then one line stands for all.
fn invariant(ctx: &Ctx, method: Method) -> bool {
    let configs = ctx.own_configs(method);
    let costs = |c: &str| -> Vec<(usize, u64)> {
        ctx.summary.iter().filter(|s| s.config == c && s.method == method).map(|s| (s.start_index, s.cost_median.to_bits())).collect()
    };
    configs.len() > 1 && configs.iter().all(|c| costs(c) == costs(configs[0]))
}

/// The configurations the detailed sections cover: the best of each method
/// and those named with `--detail`, in the table order; and the names
/// given that are not configurations of this sweep.
pub(crate) fn detail_configs(ctx: &Ctx, requested: &[String]) -> (Vec<String>, Vec<String>) {
    let all = ctx.table_configs();
    if all.len() <= 1 {
        return (all, Vec::new());
    }
    let best: Vec<String> = ranked_methods(ctx)
        .into_iter()
        .filter(|m| !invariant(ctx, *m))
        .filter_map(|m| best_of(&ranking(ctx, m)).map(|s| s.config.to_string()))
        .collect();
    let unknown = requested.iter().filter(|r| !all.contains(r)).cloned().collect();
    let chosen: Vec<String> = all.iter().filter(|c| best.contains(c) || requested.contains(c)).cloned().collect();
    // Without a gap (no `optimal`, or nothing reached) there is no best: detail everything.
    (if chosen.is_empty() { all } else { chosen }, unknown)
}

/// The best configuration of a ranking: the first with a finite median gap.
fn best_of<'r, 'a>(r: &'r [Scored<'a>]) -> Option<&'r Scored<'a>> {
    r.iter().find(|s| s.median_gap.is_finite())
}

/// When the best configuration misses the goal in some run: the best one
/// that reaches it in every run, if any. "Which setting works" needs both:
/// the median gap is over starts, so a configuration that never reaches one
/// start of four can still have the lowest.
fn best_reaching<'r, 'a>(r: &'r [Scored<'a>]) -> Option<&'r Scored<'a>> {
    let best = best_of(r)?;
    if best.reach >= 1.0 {
        return None;
    }
    r.iter().find(|s| s.median_gap.is_finite() && s.reach >= 1.0)
}

/// Whether the best configuration's lead over the runner-up is more than
/// start-to-start noise: the start gaps of both, paired by start (both
/// reached), the number of starts where the best is lower, and the
/// two-sided Wilcoxon signed-rank p on the paired differences (unadjusted:
/// one comparison per method).
fn against_runner_up(ctx: &Ctx, m: Method, best: &str, next: &str) -> String {
    let starts: Vec<usize> = ctx.summary.iter().filter(|s| s.config == best && s.method == m).map(|s| s.start_index).collect();
    let d: Vec<f64> = starts
        .iter()
        .filter_map(|&k| Some((ctx.line(best, k, m)?, ctx.line(next, k, m)?)))
        .filter(|(a, b)| a.n_success > 0 && b.n_success > 0 && a.optimality_gap.is_finite() && b.optimality_gap.is_finite())
        .map(|(a, b)| a.optimality_gap - b.optimality_gap)
        .collect();
    let Some(w) = crate::stats::wilcoxon_signed_rank(&d).filter(|w| w.n > 0) else { return "the same gap at every start both reached".into() };
    let lower = d.iter().filter(|x| **x < 0.0).count();
    let mut t = format!(
        "the best's gap is lower at {lower} of {} starts both reached (paired Wilcoxon p = {})",
        d.len(),
        sig4(w.p_value)
    );
    if w.p_value >= 0.05 {
        t.push_str(if w.n < 6 { "; with fewer than 6 starts no p below 0.05 is possible" } else { "; the lead may be noise" });
    }
    t
}

fn ranking_tables(out: &mut String, ctx: &Ctx) {
    out.push_str(
        "### Configurations ranked by optimality gap\n\nGap of a start = median cost over seeds / J* - 1 \
         (see \"Optimality gap\"); the ranking is by the median gap over starts, a start no seed reached counting as \
         ∞. Worst gap: the largest over starts (∞: some start never reached the goal). Reach rate: rows that reached the goal, over all starts \
         and seeds. Train time: median `train_s` over seeds.\n\n",
    );
    for m in ranked_methods(ctx) {
        let r = ranking(ctx, m);
        if invariant(ctx, m) {
            let s = &r[0];
            let _ = writeln!(
                out,
                "#### {}\n\nThe same costs in all {} configurations (it uses none of their settings): median gap {}, worst gap {}, \
                 reach rate {}.\n",
                m.name(),
                r.len(),
                pct(s.median_gap),
                pct(s.worst_gap),
                pct(s.reach)
            );
            continue;
        }
        let _ = writeln!(
            out,
            "#### {}\n\n| rank | configuration | median gap | worst gap | reach rate | median train time [s] |\n|---:|:---|---:|---:|---:|---:|",
            m.name()
        );
        for (k, s) in r.iter().enumerate() {
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} | {} |",
                k + 1,
                s.config,
                pct(s.median_gap),
                pct(s.worst_gap),
                pct(s.reach),
                sig4(s.median_train_s)
            );
        }
        out.push('\n');
    }
}

fn best_line(out: &mut String, ctx: &Ctx) {
    let best: Vec<String> = ranked_methods(ctx)
        .into_iter()
        .filter_map(|m| {
            let r = ranking(ctx, m);
            let b = best_of(&r)?;
            let worst_cfg = r.iter().rev().find(|s| s.median_gap.is_finite()).filter(|w| w.config != b.config);
            if invariant(ctx, m) {
                return Some(format!("**{}**: the same in every configuration (median gap {}, reach rate {})", m.name(), pct(b.median_gap), pct(b.reach)));
            }
            let mut t = format!("**{}**: {} (median gap {}, reach rate {})", m.name(), b.config, pct(b.median_gap), pct(b.reach));
            let next = r.iter().filter(|s| s.median_gap.is_finite()).nth(1);
            if let Some(w) = worst_cfg.filter(|w| next.is_none_or(|n| n.config != w.config)) {
                let _ = write!(t, "; worst of its {}: {} ({})", r.len(), w.config, pct(w.median_gap));
            }
            if let Some(next) = next {
                let _ = write!(t, "; runner-up {} ({}): ", next.config, pct(next.median_gap));
                t.push_str(&against_runner_up(ctx, m, b.config, next.config));
            }
            if b.reach < 1.0 {
                match best_reaching(&r) {
                    Some(a) => {
                        let rank = r.iter().position(|s| s.config == a.config).map_or(0, |k| k + 1);
                        let _ = write!(
                            t,
                            ". It misses the goal in {} of its runs; the best configuration that reaches it in every run is {} (rank {rank}, median gap {})",
                            pct(1.0 - b.reach),
                            a.config,
                            pct(a.median_gap)
                        );
                    }
                    None => {
                        let _ = write!(t, ". It misses the goal in {} of its runs, and no configuration reaches it in every run", pct(1.0 - b.reach));
                    }
                }
            }
            Some(t)
        })
        .collect();
    if best.is_empty() {
        no_finite_gap(out, ctx);
        return;
    }
    out.push_str("### Best configuration per method\n\n");
    for b in best {
        let _ = writeln!(out, "- {b}.");
    }
    out.push('\n');
}

/// Why no method under test has a best configuration, from what was
/// checked: how many problems (cost configuration and start) have J* from
/// the optimum's rows, and how many rows of each method succeeded (ok,
/// reached, finite cost). A configuration's median gap is over its starts,
/// an unreached start counting as ∞: it is ∞ once half its starts were
/// never reached, and NaN where J* is missing.
fn no_finite_gap(out: &mut String, ctx: &Ctx) {
    let problems: std::collections::BTreeSet<_> = ctx.rows.iter().map(crate::axes::problem_key).collect();
    let with_j_star = crate::summary::optimal_costs(ctx.rows).len();
    let reach = |m: Method| {
        let mine: Vec<_> = ctx.rows.iter().filter(|r| r.method == m).collect();
        (!mine.is_empty()).then(|| format!("{} {} of {}", m.name(), mine.iter().filter(|r| crate::summary::succeeded(r)).count(), mine.len()))
    };
    let (under_test, baselines): (Vec<Method>, Vec<Method>) = Method::ALL.into_iter().partition(|m| !m.info().baseline);
    let list = |ms: &[Method]| {
        let v: Vec<String> = ms.iter().filter_map(|m| reach(*m)).collect();
        if v.is_empty() { "none ran".to_string() } else { v.join(", ") }
    };
    let _ = writeln!(
        out,
        "No method under test has a configuration with a finite median optimality gap. What was checked: `{}` gave J* for \
         {with_j_star} of {} problems (cost configuration and start); rows that reached the goal (ok, finite cost), per method \
         under test: {}; per baseline: {}. A configuration's median gap is over its starts, an unreached start counting as ∞ \
         (so ∞ once half its starts were never reached), and undefined where J* is missing. \"Why runs ended without the goal\" \
         below says how the other rows ended.\n",
        Method::optimum().name(),
        problems.len(),
        list(&under_test),
        list(&baselines)
    );
}

/// The main effect of each swept axis: per value and method, the median
/// start gap and the reach rate of the configurations with that value; then
/// the axes ordered by how much they move each method's median gap.
fn main_effects(out: &mut String, ctx: &Ctx) {
    let axes = swept_axes(ctx.rows);
    if axes.is_empty() {
        return;
    }
    out.push_str(
        "### Main effect of each swept axis on the gap\n\nAt each value of the axis, per method: the median gap of the reached \
         starts of every configuration with that value (across the other axes) and, in brackets, their reach rate (rows \
         that reached the goal): the median skips unreached starts, so read both. Spread: largest minus smallest, in \
         percentage points.\n\n",
    );
    // Per method: (axis, spread of the median gap in pp).
    let mut spreads: Vec<(Method, Vec<(&str, f64)>)> = Vec::new();
    for a in &axes {
        let methods: Vec<Method> = ranked_methods(ctx)
            .into_iter()
            .filter(|m| !invariant(ctx, *m))
            .filter(|m| ctx.own_configs(*m).iter().any(|c| ctx.config_row(c, *m).is_some_and(|r| axis_value(a.name, r).is_finite())))
            .collect();
        if methods.is_empty() {
            continue;
        }
        let mut head = format!("#### {}\n\n| {} |", a.name, a.name);
        for m in &methods {
            let _ = write!(head, " {} |", m.name());
        }
        let _ = writeln!(out, "{head}\n|---:|{}", "---:|".repeat(methods.len()));
        let mut per_method: Vec<(Vec<f64>, Vec<f64>)> = vec![(Vec::new(), Vec::new()); methods.len()];
        for v in &a.values {
            let mut line = format!("| {} |", axis_label(*v));
            for (k, m) in methods.iter().enumerate() {
                let lines: Vec<_> = ctx
                    .summary
                    .iter()
                    .filter(|s| s.method == *m)
                    .filter(|s| ctx.config_row(&s.config, *m).is_some_and(|r| axis_value(a.name, r) == *v))
                    .collect();
                let gaps: Vec<f64> = lines.iter().map(|s| s.optimality_gap).filter(|g| g.is_finite()).collect();
                let (ok, n) = lines.iter().fold((0, 0), |(a, b), s| (a + s.n_success, b + s.n));
                let reach = if n == 0 { f64::NAN } else { ok as f64 / n as f64 };
                let med = median(&gaps);
                if med.is_finite() {
                    per_method[k].0.push(med);
                }
                if reach.is_finite() {
                    per_method[k].1.push(reach);
                }
                let _ = write!(line, " {} ({}) |", pct(med), pct(reach));
            }
            let _ = writeln!(out, "{line}");
        }
        let spread = |v: &[f64]| {
            let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| (l.min(*x), h.max(*x)));
            if v.len() > 1 { 100.0 * (hi - lo) } else { f64::NAN }
        };
        let pp = |x: f64| if x.is_finite() { format!("{} pp", sig4(x)) } else { "—".into() };
        let mut line = String::from("| spread |");
        for (k, (gaps, reach)) in per_method.iter().enumerate() {
            let _ = write!(line, " {} ({}) |", pp(spread(gaps)), pp(spread(reach)));
            match spreads.iter_mut().find(|s| s.0 == methods[k]) {
                Some(s) => s.1.push((a.name, spread(gaps))),
                None => spreads.push((methods[k], vec![(a.name, spread(gaps))])),
            }
        }
        let _ = writeln!(out, "{line}\n");
    }
    // Which axis matters most, per method.
    let parts: Vec<String> = spreads
        .into_iter()
        .filter(|s| s.1.len() > 1)
        .map(|(m, mut v)| {
            v.retain(|x| x.1.is_finite());
            v.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(b.0)));
            let axes: Vec<String> = v.iter().map(|(a, x)| format!("{a} {} pp", sig4(*x))).collect();
            format!("**{}**: {}", m.name(), axes.join(", "))
        })
        .collect();
    if !parts.is_empty() {
        let _ = writeln!(out, "Axes by how much they move the median gap: {}.\n", parts.join("; "));
    }
}

/// Every (configuration, method) paired test against RRT*, with Holm's
/// correction over all of them. A partner method (one set of rows per cost
/// configuration) is tested once, in its own configuration.
fn paired_tests(out: &mut String, ctx: &Ctx) {
    if !ctx.rows.iter().any(|r| r.method == Method::reference()) {
        return;
    }
    let mut tests = Vec::new();
    for m in ranked_methods(ctx) {
        let configs = ctx.own_configs(m);
        let once = invariant(ctx, m);
        for config in configs.iter().take(if once { 1 } else { configs.len() }) {
            tests.push((if once { "(every configuration)" } else { config }, paired(ctx, config, m)));
        }
    }
    let p: Vec<f64> = tests.iter().map(|(_, s)| s.wilcoxon.filter(|w| w.n > 0).map_or(f64::NAN, |w| w.p_value)).collect();
    let adj = holm(&p);
    let family = p.iter().filter(|x| x.is_finite()).count();
    let rrt = Method::reference().display();
    let _ = writeln!(
        out,
        "### Paired tests against {rrt}, every configuration\n\nWilcoxon signed-rank on d = cost - cost({rrt}), pairs \
         matched by start, seed and cost parameters (as in the detailed section). Holm p: Holm's step-down \
         correction over the family of all {family} tests in this table; read significance from it.\n\n\
         | configuration | method | pairs | median cost ratio vs {rrt} | win rate | p | Holm p |\n|:---|:---|---:|---:|---:|---:|---:|"
    );
    for (k, (config, s)) in tests.iter().enumerate() {
        let _ = writeln!(
            out,
            "| {config} | {} | {} | {} | {} | {} | {} |",
            s.method.name(),
            s.n,
            sig4(s.median_ratio),
            pct(s.win_rate),
            sig4(p[k]),
            sig4(adj[k])
        );
    }
    out.push('\n');
}

/// The sweep summary section (only for more than one configuration).
pub(crate) fn section(out: &mut String, ctx: &Ctx, detail: &[String], unknown: &[String]) {
    let _ = writeln!(
        out,
        "## Sweep summary\n\n{} configurations. This section ranks them; the detailed sections below cover only {} \
         (the best configuration of each method, and any named with `--detail CONFIG`). summary.csv has every \
         configuration's numbers at full precision.\n",
        ctx.table_configs().len(),
        if detail.is_empty() { "none".to_string() } else { detail.join(", ") }
    );
    for u in unknown {
        let _ = writeln!(out, "`--detail {u}`: no such configuration in this sweep.\n");
    }
    best_line(out, ctx);
    ranking_tables(out, ctx);
    main_effects(out, ctx);
    paired_tests(out, ctx);
}
