//! The per-start tables of a detailed configuration summarised over starts,
//! for sweeps with many starts (more than [`MANY_STARTS`], as random starts
//! give): a table with a line per start grows with the number of starts
//! (74 KB of report.md for 40 starts on the U-room) and no reader takes in
//! 40 lines, let alone 200. Instead, per method, quantiles over starts of
//! what the per-start table showed (type-7, [`quantile_unbounded`]: a start
//! no seed reached counts as an unbounded gap), how often the method placed
//! first, and the few worst starts by index; summary.csv (one line per
//! configuration, method and start) and runs.csv (one per run) keep every
//! start, and the gap CDF and gap map plots draw them all. A sweep with the
//! thesis's four starts keeps the thesis's layout.

use super::{pct, sig4, Ctx};
use crate::stats::{quantile, quantile_unbounded};
use crate::summary::SummaryRow;
use hapf_proto::job::Method;
use std::fmt::Write as _;

pub(crate) use crate::axes::MANY_STARTS;

/// The quantiles shown over starts: 10%, 25%, median, 75%, 90%.
const QS: [f64; 5] = [0.1, 0.25, 0.5, 0.75, 0.9];

/// How many of the worst starts a method's line names.
pub(crate) const WORST: usize = 3;

/// Whether `config` has many starts, so that its tables are summarised.
pub(crate) fn many_starts(ctx: &Ctx, config: &str) -> bool {
    ctx.table(config).1.len() > MANY_STARTS
}

/// The note under a summarised table: where every start is.
pub(crate) fn where_every_start_is(out: &mut String, n: usize) {
    let _ = writeln!(out, "Over {n} starts (more than {MANY_STARTS}: a line per method, not per start; summary.csv has every start).\n");
}

/// The gap of a summary line, +∞ when no seed reached the goal.
pub(crate) fn start_gap(s: &SummaryRow) -> f64 {
    if s.n_success == 0 {
        f64::INFINITY
    } else {
        s.optimality_gap
    }
}

/// The `count` largest values with their start index (#, from 1), largest
/// first, as "#36 (2.772, 4.534): 785.9%"; ties by start.
pub(crate) fn worst_starts(items: &[(usize, (f64, f64), f64)], count: usize, show: impl Fn(f64) -> String) -> String {
    let mut v: Vec<&(usize, (f64, f64), f64)> = items.iter().filter(|i| !i.2.is_nan()).collect();
    v.sort_by(|a, b| b.2.total_cmp(&a.2).then(a.0.cmp(&b.0)));
    v.iter()
        .take(count)
        .map(|(s, p, x)| format!("#{} {}: {}", s + 1, crate::format::point(p.0, p.1), show(*x)))
        .collect::<Vec<_>>()
        .join("; ")
}

/// The cells of the quantiles [`QS`] of `v` (that may hold +∞), shown by `show`.
fn quantile_cells(v: &[f64], show: &impl Fn(f64) -> String) -> String {
    QS.iter().map(|q| format!(" {} |", show(quantile_unbounded(v, *q)))).collect()
}

/// Table 5.1 over starts: per method, the starts every seed reached and
/// the run time over starts (median and 90% of the per-start medians, and
/// the slowest start); then how often each method placed first by cost.
pub(crate) fn table_5_1(out: &mut String, ctx: &Ctx, config: &str) {
    let (methods, lines) = ctx.table(config);
    where_every_start_is(out, lines.len());
    out.push_str(
        "| method | starts | every seed reached | some seed reached | median run time [s] | 90% run time [s] | slowest start [s] |\n\
         |:---|---:|---:|---:|---:|---:|:---|\n",
    );
    for (k, m) in methods.iter().enumerate() {
        let cells: Vec<&SummaryRow> = lines.iter().filter_map(|l| l.1[k]).collect();
        let all = cells.iter().filter(|s| s.n > 0 && s.n_success == s.n).count();
        let some = cells.iter().filter(|s| s.n_success > 0).count();
        let times: Vec<f64> = cells.iter().map(|s| s.plan_s_median).filter(|t| t.is_finite()).collect();
        let items: Vec<_> = cells.iter().map(|s| (s.start_index, (s.start_x, s.start_y), s.plan_s_median)).collect();
        let _ = writeln!(
            out,
            "| {} | {} | {all} | {some} | {} | {} | {} |",
            m.name(),
            cells.len(),
            sig4(quantile(&times, 0.5)),
            sig4(quantile(&times, 0.9)),
            worst_starts(&items, 1, sig4)
        );
    }
    out.push('\n');
    placings(out, &methods, &lines);
}

/// Per method, how often it was the cheapest by median `cost` over starts,
/// and its mean place (1 = cheapest, among the methods that reached that start).
fn placings(out: &mut String, methods: &[Method], lines: &[(usize, Vec<Option<&SummaryRow>>)]) {
    let mut first = vec![0usize; methods.len()];
    let mut place = vec![(0.0f64, 0usize); methods.len()];
    for (_, cells) in lines {
        let mut ranked: Vec<(usize, f64)> =
            cells.iter().enumerate().filter_map(|(k, c)| c.map(|s| (k, s.cost_median))).filter(|c| c.1.is_finite()).collect();
        ranked.sort_by(|a, b| a.1.total_cmp(&b.1));
        for (p, (k, _)) in ranked.iter().enumerate() {
            if p == 0 {
                first[*k] += 1;
            }
            place[*k].0 += (p + 1) as f64;
            place[*k].1 += 1;
        }
    }
    let mut order: Vec<usize> = (0..methods.len()).filter(|k| place[*k].1 > 0).collect();
    let mean = |k: usize| place[k].0 / place[k].1 as f64;
    order.sort_by(|a, b| mean(*a).total_cmp(&mean(*b)));
    let parts: Vec<String> =
        order.iter().map(|&k| format!("{} cheapest at {} starts (mean place {})", methods[k].name(), first[k], sig4(mean(k)))).collect();
    if !parts.is_empty() {
        let _ = writeln!(out, "Ranking by median `cost` over {} starts: {}.\n", lines.len(), parts.join("; "));
    }
}

/// The thesis-style native-cost table over starts: per method, the
/// quantiles over starts of the value the per-start table shows.
pub(crate) fn native_table(out: &mut String, ctx: &Ctx, config: &str) {
    let (methods, lines) = ctx.table(config);
    where_every_start_is(out, lines.len());
    out.push_str("| method | value | starts | 10% | 25% | median | 75% | 90% |\n|:---|:---|---:|---:|---:|---:|---:|---:|\n");
    for (k, m) in methods.iter().enumerate() {
        let (what, value) = super::native_of(*m);
        let v: Vec<f64> = lines.iter().filter_map(|l| l.1[k]).filter(|s| s.n_success > 0).map(value).filter(|x| x.is_finite()).collect();
        let _ = writeln!(out, "| {} | {what} | {} |{}", m.name(), v.len(), quantile_cells(&v, &sig4));
    }
    out.push('\n');
}

/// The optimality-gap table over starts: per method (not `optimal`), the
/// quantiles of the start gap (an unreached start counting as ∞) and the
/// worst starts.
pub(crate) fn gap_table(out: &mut String, ctx: &Ctx, config: &str) {
    let (methods, lines) = ctx.table(config);
    where_every_start_is(out, lines.len());
    out.push_str(
        "| method | starts | not reached | 10% | 25% | median gap | 75% | 90% | worst starts |\n\
         |:---|---:|---:|---:|---:|---:|---:|---:|:---|\n",
    );
    for (k, m) in methods.iter().enumerate().filter(|(_, m)| **m != Method::optimum()) {
        let cells: Vec<&SummaryRow> = lines.iter().filter_map(|l| l.1[k]).filter(|s| !start_gap(s).is_nan()).collect();
        let gaps: Vec<f64> = cells.iter().map(|s| start_gap(s)).collect();
        let items: Vec<_> = cells.iter().map(|s| (s.start_index, (s.start_x, s.start_y), start_gap(s))).collect();
        let _ = writeln!(
            out,
            "| {} | {} | {} |{} {} |",
            m.name(),
            gaps.len(),
            gaps.iter().filter(|g| g.is_infinite()).count(),
            quantile_cells(&gaps, &pct),
            worst_starts(&items, WORST, pct)
        );
    }
    out.push('\n');
}
