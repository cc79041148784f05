//! "Claims vs measured": what the thesis claims, and what these rows show
//! (DESIGN.md section 11: measured and reported, never asserted). Also the
//! failures, the unreached starts, and the sweep sensitivity.

use super::{pct, sig4, Ctx};
use crate::axes::{axis_value, swept_axes};
use crate::format::axis_label;
use crate::output::{read_training, training_path};
use crate::stats::median;
use crate::summary::succeeded;
use hapf_proto::job::{Method, RunRow, Status};
use std::fmt::Write as _;
use std::path::Path;

/// Lemma 4 on the training CSVs: does mean V - V(p0) over the samples never
/// increase from one policy-iteration step to the next?
fn lemma4(out: &mut String, dir: &Path, ctx: &Ctx) {
    let mut runs: Vec<(String, u64)> =
        ctx.rows.iter().filter(|r| r.method == Method::Offline && ctx.hapf_configs.contains(&r.config)).map(|r| (r.config.clone(), r.seed)).collect();
    runs.sort();
    runs.dedup();
    out.push_str("- **Lemma 4 (V does not increase across policy iterations).** ");
    if runs.is_empty() {
        out.push_str("No offline training ran.\n");
        return;
    }
    let (mut monotone, mut read, mut lines) = (0, 0, Vec::new());
    for (config, seed) in &runs {
        let Ok(it) = read_training(&training_path(dir, config, *seed)) else { continue };
        read += 1;
        let v: Vec<f64> = it.iter().map(|i| i.mean_v).collect();
        let ups: Vec<(usize, f64)> =
            v.windows(2).enumerate().filter(|(_, w)| w[1] > w[0]).map(|(j, w)| (j + 1, w[1] - w[0])).collect();
        if ups.is_empty() {
            monotone += 1;
        } else {
            let worst = ups.iter().map(|u| u.1).fold(0.0, f64::max);
            lines.push(format!(
                "  - {config} seed {seed}: mean V rose at {} of {} steps (largest rise {}, at iteration {}); mean V {} → {}",
                ups.len(),
                v.len().saturating_sub(1),
                sig4(worst),
                ups.iter().find(|u| u.1 == worst).map_or(0, |u| u.0),
                sig4(v[0]),
                sig4(*v.last().unwrap_or(&f64::NAN))
            ));
        }
    }
    if read == 0 {
        out.push_str("No training CSV found; not measured.\n");
        return;
    }
    let verdict = if monotone == read { "holds in every training run" } else { "does not hold in every training run" };
    let _ = writeln!(
        out,
        "Measured on the mean of V(p) - V(p0) over the training samples (training/*.csv, column mean_v): \
         non-increasing at every step in {monotone} of {read} training runs, so the claim {verdict}."
    );
    for l in lines {
        let _ = writeln!(out, "{l}");
    }
}

/// `a` against `b` on the same (config, start, seed), by a cost column;
/// `b`'s row is the one [`Ctx::partner`] sets beside `a`'s.
fn versus(ctx: &Ctx, a: Method, b: Method, col: fn(&RunRow) -> f64) -> (usize, usize, f64) {
    let mut wins = 0;
    let mut ratios = Vec::new();
    for ra in ctx.rows.iter().filter(|r| r.method == a && succeeded(r)) {
        if let Some(rb) = ctx.partner(ra, b).filter(|r| succeeded(r)) {
            let (x, y) = (col(ra), col(rb));
            if x.is_finite() && y.is_finite() {
                ratios.push(x / y);
                wins += usize::from(x < y);
            }
        }
    }
    (wins, ratios.len(), median(&ratios))
}

fn versus_line(out: &mut String, ctx: &Ctx, a: Method, b: Method, col: fn(&RunRow) -> f64, colname: &str, claim: &str) {
    let (wins, n, ratio) = versus(ctx, a, b, col);
    if n == 0 {
        let _ = writeln!(out, "- **{claim}** Not measurable: no (config, start, seed) where both {} and {} reached the goal.", a.name(), b.name());
        return;
    }
    let holds = if wins == n {
        "holds on every pair"
    } else if 2 * wins > n {
        "holds on most pairs but not all"
    } else {
        "does not hold here"
    };
    let _ = writeln!(
        out,
        "- **{claim}** {} has the lower `{colname}` in {wins} of {n} paired runs (same config, start and seed); \
         median ratio {}/{} = {}: the claim {holds}.",
        a.name(),
        a.name(),
        b.name(),
        sig4(ratio)
    );
}

fn speed_and_safety(out: &mut String, ctx: &Ctx) {
    for m in Method::ALL.into_iter().filter(|m| !m.info().baseline) {
        let rows: Vec<&RunRow> = ctx.rows.iter().filter(|r| r.method == m && r.max_speed.is_finite()).collect();
        if rows.is_empty() {
            continue;
        }
        let worst = rows.iter().map(|r| r.max_speed / r.u_max).fold(f64::NEG_INFINITY, f64::max);
        let over = rows.iter().filter(|r| r.max_speed > r.u_max * (1.0 + 1e-9)).count();
        let _ = writeln!(
            out,
            "- **Speed bound |u| ≤ ū ({}).** max_speed exceeds ū in {over} of {} rows; the largest max_speed/ū is {}. \
             `cost_flown` uses the unclipped u(t); `cost` re-times the path within ū.",
            m.name(),
            rows.len(),
            sig4(worst)
        );
    }
    let hapf: Vec<&RunRow> =
        ctx.rows.iter().filter(|r| !r.method.info().baseline && r.status == Status::Ok && r.min_clearance.is_finite()).collect();
    if !hapf.is_empty() {
        let unsafe_rows = hapf.iter().filter(|r| r.min_clearance <= 0.0).count();
        let least = hapf.iter().map(|r| r.min_clearance).fold(f64::INFINITY, f64::min);
        let _ = writeln!(
            out,
            "- **Safety (the path never touches an obstacle).** min_clearance ≤ 0 in {unsafe_rows} of {} HAPF rows; \
             the smallest clearance is {} m.",
            hapf.len(),
            sig4(least)
        );
    }
}

fn rows_table(out: &mut String, rows: &[&RunRow], with_distance: bool) {
    out.push_str(if with_distance {
        "| config | method | # | seed | final distance [m] | reason |\n|:---|:---|:---:|---:|---:|:---|\n"
    } else {
        "| config | method | # | seed | status | reason |\n|:---|:---|:---:|---:|:---|:---|\n"
    });
    for r in rows {
        let mid = if with_distance { sig4(r.final_distance) } else { r.status.name().to_string() };
        let reason = r.reason.replace('|', "\\|").replace('\n', " ");
        let _ = writeln!(out, "| {} | {} | {} | {} | {mid} | {reason} |", r.config, r.method.name(), r.start_index + 1, r.seed);
    }
    out.push('\n');
}

/// The "claims vs measured" section, with failures and unreached starts.
pub(crate) fn section(out: &mut String, dir: &Path, ctx: &Ctx) {
    out.push_str("## Claims vs measured\n\n");
    lemma4(out, dir, ctx);
    let native: fn(&RunRow) -> f64 = |r| r.cost_native;
    let cost: fn(&RunRow) -> f64 = |r| r.cost;
    versus_line(out, ctx, Method::Offline, Method::Harmonic, native, "cost_native",
        "Training lowers the rollout's native cost (offline vs the untrained harmonic controller).");
    versus_line(out, ctx, Method::Offline, Method::Harmonic, cost, "cost", "Offline beats harmonic on the common cost.");
    versus_line(out, ctx, Method::Offline, Method::Online, cost, "cost", "Offline outperforms online (thesis chapter 5).");
    speed_and_safety(out, ctx);
    out.push('\n');
    let bad: Vec<&RunRow> = ctx.rows.iter().filter(|r| r.status != Status::Ok).collect();
    let _ = writeln!(out, "### Failed and timed-out rows\n");
    if bad.is_empty() {
        out.push_str("None.\n\n");
    } else {
        rows_table(out, &bad, false);
    }
    let unreached: Vec<&RunRow> = ctx.rows.iter().filter(|r| r.status == Status::Ok && !r.reached).collect();
    let _ = writeln!(out, "### Starts that did not reach the goal\n");
    if unreached.is_empty() {
        out.push_str("None: every row with status ok reached the goal.\n\n");
    } else {
        rows_table(out, &unreached, true);
    }
}

/// Best configuration per start, and the sensitivity of cost to each axis.
pub(crate) fn sweeps(out: &mut String, ctx: &Ctx) {
    let axes = swept_axes(ctx.rows);
    if axes.is_empty() {
        return;
    }
    out.push_str("## Sweep\n\n### Best configuration per start (lowest median cost)\n\n| # | best HAPF config | method | median cost | RRT* median cost |\n|:---:|:---|:---|---:|---:|\n");
    let mut starts: Vec<usize> = ctx.summary.iter().map(|s| s.start_index).collect();
    starts.sort();
    starts.dedup();
    for s in starts {
        let best = ctx
            .summary
            .iter()
            .filter(|l| l.start_index == s && !l.method.info().baseline && ctx.hapf_configs.contains(&l.config) && l.cost_median.is_finite())
            .min_by(|a, b| a.cost_median.total_cmp(&b.cost_median));
        let rrt: Vec<f64> = ctx
            .summary
            .iter()
            .filter(|l| l.start_index == s && l.method == Method::RrtStar && l.cost_median.is_finite())
            .map(|l| l.cost_median)
            .collect();
        let rrt_best = rrt.iter().copied().fold(f64::NAN, f64::min);
        if let Some(b) = best {
            let _ = writeln!(out, "| {} | {} | {} | {} | {} |", s + 1, b.config, b.method.name(), sig4(b.cost_median), sig4(rrt_best));
        }
    }
    out.push_str(
        "\n### Sensitivity of cost to each swept axis\n\nMedian `cost` over every succeeding row (all starts, seeds and \
         other axes) at each value; spread = (largest - smallest median) / smallest.\n\n",
    );
    let methods: Vec<Method> = Method::ALL.into_iter().filter(|m| ctx.rows.iter().any(|r| r.method == *m)).collect();
    for a in axes {
        let _ = writeln!(out, "#### {}\n", a.name);
        let used: Vec<Method> =
            methods.iter().copied().filter(|m| ctx.rows.iter().any(|r| r.method == *m && axis_value(a.name, r).is_finite())).collect();
        let mut head = format!("| {} |", a.name);
        for m in &used {
            let _ = write!(head, " {} |", m.name());
        }
        let _ = writeln!(out, "{head}\n|---:|{}", "---:|".repeat(used.len()));
        let mut per_method: Vec<Vec<f64>> = vec![Vec::new(); used.len()];
        for v in &a.values {
            let mut line = format!("| {} |", axis_label(*v));
            for (k, m) in used.iter().enumerate() {
                let c: Vec<f64> = ctx
                    .rows
                    .iter()
                    .filter(|r| r.method == *m && succeeded(r) && axis_value(a.name, r) == *v)
                    .map(|r| r.cost)
                    .collect();
                let med = median(&c);
                if med.is_finite() {
                    per_method[k].push(med);
                }
                let _ = write!(line, " {} |", sig4(med));
            }
            let _ = writeln!(out, "{line}");
        }
        let mut line = String::from("| spread |");
        for meds in &per_method {
            let (lo, hi) = meds.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| (l.min(*x), h.max(*x)));
            let _ = write!(line, " {} |", if meds.len() > 1 { pct(hi / lo - 1.0) } else { "—".into() });
        }
        let _ = writeln!(out, "{line}\n");
    }
}
