//! "Where the gap comes from": per start, the optimality gaps of the
//! untrained field (`harmonic`), of the thesis's training (`offline`), of
//! training with the physical energy term (`energy`) and of the class
//! ceiling (`ceiling`: the same safe class u = P(p) k with the exact
//! critic, DESIGN.md section 13), and the share of the untrained gap each
//! trained method closes,
//!
//! `share = (gap_harmonic - gap_method) / (gap_harmonic - gap_ceiling)`,
//!
//! 1 when it reaches the ceiling, 0 when it adds nothing, negative when it
//! is worse than the untrained field. Each method is taken at its best
//! configuration (lowest median gap, as in the sweep summary). RRT*'s gap
//! and the time it needs to match each method's cost give the verdict:
//! per start, whether RRT*'s median time to match the method's cost (∞
//! when it never did) exceeds the method's median plan_s + train_s / n,
//! its preparation amortised over the n starts (issue 20's time-to-match).

use super::overview::ranking;
use super::paired::{time_to_match, Match};
use super::{pct, sig4, Ctx};
use crate::format::point;
use super::many::{self, MANY_STARTS};
use crate::stats::{median, quantile, quantile_unbounded};
use hapf_proto::job::Method;
use hapf_proto::methods::Role;
use std::fmt::Write as _;

/// The methods of the comparison, in column order, by their role in the
/// registry: the untrained field, the learned critics, the class ceiling.
fn columns() -> Vec<Method> {
    [Role::Untrained, Role::Learned, Role::Ceiling].into_iter().flat_map(Method::with_role).collect()
}

/// The section, when the untrained field and the ceiling both ran (else nothing).
pub(crate) fn section(out: &mut String, ctx: &Ctx) {
    let best: Vec<(Method, &str)> =
        columns().into_iter().filter_map(|m| ranking(ctx, m).first().map(|s| (m, s.config))).collect();
    let of_role = |role: Role| best.iter().find(|(b, _)| b.info().role == Some(role)).copied();
    let (Some((untrained, harmonic)), Some((top, ceiling))) = (of_role(Role::Untrained), of_role(Role::Ceiling)) else { return };
    let trained: Vec<(Method, &str)> = best.iter().copied().filter(|(m, _)| m.info().role == Some(Role::Learned)).collect();
    out.push_str("## Where the gap comes from\n\n");
    let _ = writeln!(
        out,
        "Optimality gap per start (median over seeds) of the untrained field, the trained fields and the class ceiling: \
         `ceiling` is the same safe class u = P(p)k, k in a box above zero, steered by the exact fast-marching critic, so \
         what separates a trained field from it is its critic and its improvement step, not the controller class. \
         Share closed = (gap harmonic − gap method) / (gap harmonic − gap ceiling). Configurations: {}.\n",
        best.iter().map(|(m, c)| format!("{} `{c}`", m.name())).collect::<Vec<_>>().join(", ")
    );
    let starts: Vec<usize> = {
        let mut v: Vec<usize> = ctx.summary.iter().filter(|s| s.config == ceiling && s.method == top).map(|s| s.start_index).collect();
        v.sort();
        v.dedup();
        v
    };
    let gap = |config: &str, m: Method, s: usize| ctx.line(config, s, m).filter(|l| l.n_success > 0).map_or(f64::NAN, |l| l.optimality_gap);
    // Per start: its point, the gap of each column and of RRT*, the share closed by each trained method.
    let mut per_start: Vec<(usize, (f64, f64), Vec<f64>, f64, Vec<f64>)> = Vec::new();
    for &s in &starts {
        let Some(line) = ctx.line(ceiling, s, top) else { continue };
        let gaps: Vec<f64> = best.iter().map(|(m, c)| gap(c, *m, s)).collect();
        let (h, best_gap) = (gap(harmonic, untrained, s), gap(ceiling, top, s));
        let share: Vec<f64> = trained.iter().map(|(m, c)| (h - gap(c, *m, s)) / (h - best_gap)).collect();
        per_start.push((s, (line.start_x, line.start_y), gaps, gap(ceiling, Method::reference(), s), share));
    }
    let shares: Vec<Vec<f64>> =
        (0..trained.len()).map(|k| per_start.iter().map(|p| p.4[k]).filter(|x| x.is_finite()).collect()).collect();
    if starts.len() > MANY_STARTS {
        over_starts(out, &best, &trained, &per_start);
    } else {
        let mut head = String::from("| start |");
        let mut rule = String::from("|:---|");
        for (m, _) in &best {
            let _ = write!(head, " {} |", m.name());
            rule.push_str("---:|");
        }
        for (m, _) in &trained {
            let _ = write!(head, " share closed by {} |", m.name());
            rule.push_str("---:|");
        }
        let _ = write!(head, " {} |", Method::reference().name());
        rule.push_str("---:|");
        let _ = writeln!(out, "{head}\n{rule}");
        for (_, p, gaps, rrt, share) in &per_start {
            let _ = write!(out, "| {} |", point(p.0, p.1));
            for g in gaps {
                let _ = write!(out, " {} |", pct(*g));
            }
            for x in share {
                let _ = write!(out, " {} |", share_text(*x));
            }
            let _ = writeln!(out, " {} |", pct(*rrt));
        }
        out.push('\n');
    }
    for (k, (m, _)) in trained.iter().enumerate() {
        let _ = writeln!(out, "- **{}** closes a median {} of the untrained gap over {} starts.", m.name(), share_text(median(&shares[k])), shares[k].len());
    }
    class_against_critic(out, ctx, top, ceiling, starts.len(), untrained);
    // The verdict against RRT*: how long RRT* needs to match each method.
    let rrt_name = Method::reference().display();
    for (m, c) in best.iter().filter(|(m, _)| *m != untrained) {
        let rows = ctx.rows_in(c, *m);
        let n_starts = starts.len().max(1) as f64;
        let (mut matched, mut total, mut times) = (0, 0, Vec::new());
        // Per start: RRT*'s time to match each seed's run (+∞ when it never
        // did) and the run's own time, its plan plus its amortised preparation.
        let mut race: std::collections::BTreeMap<usize, (Vec<f64>, Vec<f64>)> = Default::default();
        for r in rows.iter().filter(|r| r.reached && r.cost.is_finite()) {
            let Some(rrt) = ctx.partner(r, Method::reference()) else { continue };
            total += 1;
            let rrt_time = match time_to_match(ctx.dir, rrt, r.cost) {
                Some(Match::At(_, t)) => {
                    matched += 1;
                    times.push(t);
                    t
                }
                Some(Match::NotReached(_)) => f64::INFINITY,
                None => continue,
            };
            let own = r.plan_s + if r.train_s.is_finite() { r.train_s / n_starts } else { 0.0 };
            let entry = race.entry(r.start_index).or_default();
            entry.0.push(rrt_time);
            entry.1.push(own);
        }
        if total == 0 {
            continue;
        }
        let plan: Vec<f64> = rows.iter().map(|r| r.plan_s).filter(|x| x.is_finite()).collect();
        let train: Vec<f64> = rows.iter().map(|r| r.train_s).filter(|x| x.is_finite()).collect();
        let slower = race.values().filter(|(rrt, own)| quantile_unbounded(rrt, 0.5) > median(own)).count();
        let _ = writeln!(
            out,
            "- **{}** against {rrt_name}: {rrt_name} matched its cost in {matched} of {total} paired runs (median {} s when it did); {} plans in {} s a start, after {} s of preparation ({} s a start, amortised over {} starts). \
             Per start (medians over seeds), {rrt_name} took longer to match it than its plan plus amortised preparation on {slower} of {} starts.",
            m.name(),
            sig4(median(&times)),
            m.name(),
            sig4(median(&plan)),
            sig4(median(&train)),
            sig4(median(&train) / n_starts),
            starts.len(),
            race.len()
        );
    }
    out.push('\n');
}

/// "The class against the critic": when the ceiling also ran without
/// circulation (W = 0, the thesis class u = P k, DESIGN.md section 13)
/// beside its best configuration with circulation (W > 0, section 15), the
/// median and worst start gaps of each: what W = 0 leaves above the
/// circulation class is the class's share of the gap, and what the
/// circulation class leaves is the critic's (fast marching at its
/// resolution) and the gain box's. Nothing when either is missing.
fn class_against_critic(out: &mut String, ctx: &Ctx, top: Method, best: &str, starts: usize, untrained: Method) {
    let w = |config: &str| ctx.rows_in(config, top).first().map_or(f64::NAN, |r| r.setting("circulation"));
    let best_w = w(best);
    if !(best_w > 0.0) {
        return;
    }
    let ranked = ranking(ctx, top);
    let (Some(thesis), Some(with)) = (ranked.iter().find(|s| w(s.config) == 0.0), ranked.iter().find(|s| s.config == best)) else { return };
    let Some(harmonic) = ranking(ctx, untrained).into_iter().next() else { return };
    // The ranking's median and worst start gaps (∞ where a start went unreached).
    let stat = |s: &super::overview::Scored| -> (String, String) {
        let worst = if s.worst_gap.is_infinite() { "unreached".into() } else { pct(s.worst_gap) };
        (pct(s.median_gap), worst)
    };
    let thesis_config = thesis.config;
    let ((mh, wh), (m0, w0), (mw, ww)) = (stat(&harmonic), stat(thesis), stat(with));
    let _ = writeln!(
        out,
        "\n**The class against the critic.** The same exact critic without circulation (`{thesis_config}`, W = 0: the thesis class) and with it \
         (`{best}`, W = {}, DESIGN.md section 15), over the {} starts:\n\n\
         | controller | median gap | worst gap |\n|:---|---:|---:|\n\
         | untrained field ({}) | {mh} | {wh} |\n\
         | exact critic, thesis class (W = 0) | {m0} | {w0} |\n\
         | exact critic, with circulation (W = {}) | {mw} | {ww} |\n\n\
         What W = 0 leaves above the circulation class is the thesis class's own limit; what the circulation class leaves is the \
         critic's (fast marching at its resolution) and the gain box's.\n",
        super::sig4(best_w),
        starts,
        untrained.name(),
        super::sig4(best_w)
    );
}

/// The table over starts (many starts): per method, the quartiles and worst
/// of its start gaps, and of the share closed for the trained methods.
fn over_starts(
    out: &mut String,
    best: &[(Method, &str)],
    trained: &[(Method, &str)],
    per_start: &[(usize, (f64, f64), Vec<f64>, f64, Vec<f64>)],
) {
    many::where_every_start_is(out, per_start.len());
    out.push_str(
        "Quantiles over the starts each method reached (the unreached are in \"Starts that did not reach the goal\").\n\n\
         | method | 25% gap | median gap | 75% gap | worst starts | 25% share closed | median share closed | 75% share closed |\n\
         |:---|---:|---:|---:|:---|---:|---:|---:|\n",
    );
    // None is the reference planner's line.
    let columns = best.iter().map(|b| Some(b.0)).chain(std::iter::once(None));
    for (k, m) in columns.enumerate() {
        let gap_of = |p: &(usize, (f64, f64), Vec<f64>, f64, Vec<f64>)| if m.is_some() { p.2[k] } else { p.3 };
        let gaps: Vec<f64> = per_start.iter().map(gap_of).filter(|g| g.is_finite()).collect();
        let items: Vec<_> = per_start.iter().map(|p| (p.0, p.1, gap_of(p))).collect();
        let t = m.and_then(|m| trained.iter().position(|(t, _)| *t == m));
        let share: Vec<f64> = t.map_or(Vec::new(), |t| per_start.iter().map(|p| p.4[t]).filter(|x| x.is_finite()).collect());
        let q = |v: &[f64], q: f64, f: fn(f64) -> String| if v.is_empty() { "—".to_string() } else { f(quantile(v, q)) };
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            m.unwrap_or_else(Method::reference).name(),
            q(&gaps, 0.25, pct),
            q(&gaps, 0.5, pct),
            q(&gaps, 0.75, pct),
            many::worst_starts(&items, many::WORST, pct),
            q(&share, 0.25, share_text),
            q(&share, 0.5, share_text),
            q(&share, 0.75, share_text)
        );
    }
    out.push('\n');
}

fn share_text(x: f64) -> String {
    if x.is_finite() {
        format!("{:.0}%", 100.0 * x)
    } else {
        "—".into()
    }
}
