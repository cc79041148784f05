//! Paired statistics of each HAPF method against RRT*: pairs by
//! (β, ρ, ū, start, seed), the Wilcoxon signed-rank test on the cost
//! differences, the median cost ratio, the win rate, and time-to-match from
//! RRT*'s anytime curve. Then one plain-language verdict per configuration.

use super::{pct, sig4, Ctx};
use crate::output::read_anytime;
use crate::stats::{median, wilcoxon_signed_rank, PMethod, Wilcoxon};
use crate::summary::succeeded;
use hapf_proto::job::{Method, RunRow};
use std::fmt::Write as _;
use std::path::Path;

/// A HAPF method against RRT* in one configuration, pooled over starts and seeds.
pub(crate) struct Paired {
    pub method: Method,
    /// Pairs where both rows succeeded.
    pub n: usize,
    /// Pairs where only one side succeeded.
    pub only_hapf: usize,
    pub only_rrt: usize,
    /// On d = cost(HAPF) - cost(RRT*).
    pub wilcoxon: Option<Wilcoxon>,
    /// median of cost(HAPF) / cost(RRT*).
    pub median_ratio: f64,
    /// Share of pairs where HAPF is cheaper; ties count one half.
    pub win_rate: f64,
    pub median_plan_hapf: f64,
    pub median_plan_rrt: f64,
}

/// Every (HAPF row, RRT* row) pair of `method` in `config`.
pub(crate) fn pairs<'a>(ctx: &Ctx<'a>, config: &str, method: Method) -> Vec<(&'a RunRow, &'a RunRow)> {
    ctx.rows_in(config, method).into_iter().filter_map(|h| ctx.partner(h, Method::reference()).map(|r| (h, r))).collect()
}

pub(crate) fn paired(ctx: &Ctx, config: &str, method: Method) -> Paired {
    let all = pairs(ctx, config, method);
    let both: Vec<_> = all.iter().filter(|(h, r)| succeeded(h) && succeeded(r)).collect();
    let d: Vec<f64> = both.iter().map(|(h, r)| h.cost - r.cost).collect();
    let ratios: Vec<f64> = both.iter().map(|(h, r)| h.cost / r.cost).collect();
    let wins: f64 = d.iter().map(|x| if *x < 0.0 { 1.0 } else if *x == 0.0 { 0.5 } else { 0.0 }).sum();
    let plan = |v: Vec<f64>| median(&v.into_iter().filter(|x| x.is_finite()).collect::<Vec<_>>());
    Paired {
        method,
        n: both.len(),
        only_hapf: all.iter().filter(|(h, r)| succeeded(h) && !succeeded(r)).count(),
        only_rrt: all.iter().filter(|(h, r)| !succeeded(h) && succeeded(r)).count(),
        wilcoxon: wilcoxon_signed_rank(&d),
        median_ratio: median(&ratios),
        win_rate: if d.is_empty() { f64::NAN } else { wins / d.len() as f64 },
        median_plan_hapf: plan(both.iter().map(|(h, _)| h.plan_s).collect()),
        median_plan_rrt: plan(both.iter().map(|(_, r)| r.plan_s).collect()),
    }
}

/// When RRT*'s best cost first fell to a target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Match {
    /// At this checkpoint: (iteration, wall seconds).
    At(u64, f64),
    /// Not within the budget: the last checkpoint's iteration.
    NotReached(u64),
}

/// The first anytime checkpoint of `rrt` with best cost ≤ `target`; None
/// when the curve was not recorded.
pub(crate) fn time_to_match(dir: &Path, rrt: &RunRow, target: f64) -> Option<Match> {
    let a = read_anytime(dir, &rrt.job, rrt.start_index).ok()?;
    let last = a.checkpoints.last()?.0;
    Some(match a.checkpoints.iter().find(|c| c.2 <= target) {
        Some(&(i, t, _)) => Match::At(i, t),
        None => Match::NotReached(last),
    })
}

fn p_text(w: &Option<Wilcoxon>) -> String {
    match w {
        Some(w) if w.n > 0 => format!("{}{}", sig4(w.p_value), if w.method == PMethod::Normal { " (normal)" } else { "" }),
        _ => "—".into(),
    }
}

fn stats_table(out: &mut String, stats: &[Paired]) {
    let rrt = Method::reference().display();
    let _ = write!(
        out,
        "| method | pairs | W+ | W- | p (two-sided) | median cost ratio vs {rrt} | win rate | only HAPF reached | only {rrt} reached | median plan_s HAPF | median plan_s {rrt} |\n\
         |:---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for s in stats {
        let (wp, wm) = s.wilcoxon.map_or((f64::NAN, f64::NAN), |w| (w.w_plus, w.w_minus));
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            s.method.name(),
            s.n,
            sig4(wp),
            sig4(wm),
            p_text(&s.wilcoxon),
            sig4(s.median_ratio),
            pct(s.win_rate),
            s.only_hapf,
            s.only_rrt,
            sig4(s.median_plan_hapf),
            sig4(s.median_plan_rrt)
        );
    }
    out.push('\n');
}

/// Time-to-match per start: how long RRT* needed to reach each HAPF run's
/// cost; with many starts, per method over starts and seeds ([`super::many`]).
fn match_table(out: &mut String, dir: &Path, ctx: &Ctx, config: &str, methods: &[Method]) -> Vec<(Method, usize, usize)> {
    let many = super::many::many_starts(ctx, config);
    let rrt = Method::reference().display();
    let _ = write!(
        out,
        "Time-to-match: for each seed, the first {rrt} anytime checkpoint whose best cost is at most the HAPF run's \
         cost (medians over the seeds where it happened).\n\n",
    );
    if many {
        super::many::where_every_start_is(out, ctx.table(config).1.len());
        let _ = write!(
            out,
            "| method | runs | {rrt} matched | median iterations to match | median time to match [s] | starts {rrt} never matched |\n\
             |:---|---:|---:|---:|---:|:---|\n",
        );
    } else {
        let _ = write!(
            out,
            "| # | method | median cost HAPF | median cost {rrt} (final) | {rrt} matched | median iterations to match | median time to match [s] |\n\
             |:---:|:---|---:|---:|:---|---:|---:|\n",
        );
    }
    let mut totals = Vec::new();
    for &m in methods {
        let ps = pairs(ctx, config, m);
        let mut starts: Vec<usize> = ps.iter().map(|(h, _)| h.start_index).collect();
        starts.dedup();
        let (mut matched_all, mut n_all) = (0, 0);
        let (mut all_hits, mut never): (Vec<(u64, f64)>, Vec<usize>) = (Vec::new(), Vec::new());
        for s in starts {
            let these: Vec<_> = ps.iter().filter(|(h, r)| h.start_index == s && succeeded(h) && r.status == hapf_proto::job::Status::Ok).collect();
            let matches: Vec<(Option<Match>, &RunRow, &RunRow)> =
                these.iter().map(|(h, r)| (time_to_match(dir, r, h.cost), *h, *r)).collect();
            let known: Vec<_> = matches.iter().filter_map(|(m, _, _)| *m).collect();
            let hits: Vec<(u64, f64)> =
                known.iter().filter_map(|m| if let Match::At(i, t) = m { Some((*i, *t)) } else { None }).collect();
            let budget = known.iter().find_map(|m| if let Match::NotReached(b) = m { Some(*b) } else { None });
            matched_all += hits.len();
            n_all += known.len();
            if many {
                if !known.is_empty() && hits.is_empty() {
                    never.push(s);
                }
                all_hits.extend(&hits);
                continue;
            }
            let matched = if known.is_empty() {
                "no anytime curve".to_string()
            } else if hits.is_empty() {
                format!("not reached within budget ({} iterations) in {}/{}", budget.unwrap_or(0), known.len(), known.len())
            } else {
                format!("{}/{}", hits.len(), known.len())
            };
            let hc: Vec<f64> = these.iter().map(|(h, _)| h.cost).collect();
            let rc: Vec<f64> = these.iter().map(|(_, r)| r.cost).filter(|x| x.is_finite()).collect();
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} | {} | {} |",
                s + 1,
                m.name(),
                sig4(median(&hc)),
                sig4(median(&rc)),
                matched,
                sig4(median(&hits.iter().map(|h| h.0 as f64).collect::<Vec<_>>())),
                sig4(median(&hits.iter().map(|h| h.1).collect::<Vec<_>>())),
            );
        }
        if many {
            let _ = writeln!(
                out,
                "| {} | {n_all} | {matched_all} | {} | {} | {} |",
                m.name(),
                sig4(median(&all_hits.iter().map(|h| h.0 as f64).collect::<Vec<_>>())),
                sig4(median(&all_hits.iter().map(|h| h.1).collect::<Vec<_>>())),
                if n_all == 0 { "no anytime curve".into() } else { start_list(&never) }
            );
        }
        totals.push((m, matched_all, n_all));
    }
    out.push('\n');
    totals
}

/// Start indices (#, from 1), at most [`super::many::WORST`] named and the rest counted.
fn start_list(starts: &[usize]) -> String {
    if starts.is_empty() {
        return "none".into();
    }
    let named: Vec<String> = starts.iter().take(super::many::WORST).map(|s| format!("#{}", s + 1)).collect();
    let rest = starts.len().saturating_sub(super::many::WORST);
    let more = if rest > 0 { format!(" and {rest} more") } else { String::new() };
    format!("{}{more}", named.join(", "))
}

/// The plain-language verdict sentence for one method.
fn verdict(s: &Paired, matched: Option<(usize, usize)>) -> String {
    let name = s.method.name();
    let rrt = Method::reference().display();
    if s.n == 0 {
        return format!("{name}: no start and seed where both {name} and {rrt} reached the goal, so no comparison is possible.");
    }
    let Some(w) = s.wilcoxon else { return format!("{name}: no valid pairs.") };
    let diff = s.median_ratio - 1.0;
    let how = if diff > 0.0 { "costlier" } else { "cheaper" };
    let mut v = format!(
        "{name} is {} {how} than {rrt} at median (cost ratio {}, p = {}, n = {}, {name} cheaper in {} of pairs)",
        pct(diff.abs()),
        sig4(s.median_ratio),
        sig4(w.p_value),
        s.n,
        pct(s.win_rate)
    );
    let claim = s.method.info().role != Some(hapf_proto::methods::Role::Untrained);
    let significant = w.p_value < 0.05;
    let _ = match (claim, significant, diff < 0.0) {
        (true, true, true) => write!(v, ": the thesis's claim that it beats {rrt} on cost reproduces here"),
        (true, true, false) => write!(v, ": the thesis's claim that it beats {rrt} does not reproduce here; {rrt} is significantly cheaper"),
        (true, false, _) => write!(v, ": the difference is not significant at the 5% level, so the thesis's claim that it beats {rrt} is not supported here"),
        (false, true, true) => write!(v, ": even the untrained controller is significantly cheaper than {rrt}"),
        (false, true, false) => write!(v, ": the untrained controller is significantly costlier than {rrt}"),
        (false, false, _) => write!(v, ": the untrained controller and {rrt} do not differ significantly at the 5% level"),
    };
    if s.n < 6 && !significant {
        v.push_str(" (with fewer than 6 pairs no two-sided p below 0.05 is possible)");
    }
    v.push('.');
    if s.only_hapf + s.only_rrt > 0 {
        let _ = write!(v, " Only {name} reached the goal in {} pairs, only {rrt} in {}.", s.only_hapf, s.only_rrt);
    }
    if s.median_plan_hapf.is_finite() && s.median_plan_rrt.is_finite() {
        let faster = if s.median_plan_hapf < s.median_plan_rrt { "faster" } else { "slower" };
        let _ = write!(
            v,
            " Its median planning time is {} s against {rrt}'s {} s ({faster}; training excluded).",
            sig4(s.median_plan_hapf),
            sig4(s.median_plan_rrt)
        );
    }
    if let Some((k, n)) = matched.filter(|(_, n)| *n > 0) {
        let _ = write!(v, " {rrt} reached {name}'s cost within its budget in {k} of {n} runs.");
    }
    v
}

/// The "paired statistics against RRT*" section.
pub(crate) fn section(out: &mut String, dir: &Path, ctx: &Ctx) {
    let (rrt, rrt_name) = (Method::reference().display(), Method::reference().name());
    let _ = write!(out, "## Paired statistics against {rrt}\n\n");
    if !ctx.rows.iter().any(|r| r.method == Method::reference()) || ctx.hapf_configs.is_empty() {
        let _ = write!(out, "Needs both a HAPF method and {rrt_name} in the sweep; not available here.\n\n");
        return;
    }
    let _ = write!(
        out,
        "Each HAPF run is paired with the {rrt} run on the same start, seed and cost parameters (β, ρ, ū); pairs \
         where both reached the goal enter the statistics, pooled over starts. Wilcoxon signed-rank test, two-sided, \
         on d = cost(HAPF) - cost({rrt}): zero differences dropped (Wilcoxon's method), average ranks for ties, exact \
         (conditional on the ranks) for up to 50 pairs, otherwise the normal approximation with tie and continuity \
         corrections, marked (normal). Win rate: share of pairs where HAPF is cheaper, ties counted one half.\n\n",
    );
    for config in &ctx.hapf_configs {
        let methods = ctx.tested(config);
        let stats: Vec<Paired> = methods.iter().map(|&m| paired(ctx, config, m)).collect();
        let _ = writeln!(out, "### {config}\n");
        stats_table(out, &stats);
        let totals = match_table(out, dir, ctx, config, &methods);
        let verdicts: Vec<String> = stats
            .iter()
            .map(|s| verdict(s, totals.iter().find(|t| t.0 == s.method).map(|t| (t.1, t.2))))
            .collect();
        let _ = writeln!(out, "**Verdict.** {}\n", verdicts.join(" "));
    }
}
