//! "Claims vs measured": what the thesis claims, and what these rows show
//! (DESIGN.md section 11: measured and reported, never asserted). Also the
//! failures and the unreached starts.

use super::{sig4, Ctx};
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

/// Rows a failure table lists before it counts the rest (runs.csv has them
/// all): with hundreds of random starts a failing method would otherwise
/// add a line per start.
const LISTED_ROWS: usize = 20;

fn rows_table(out: &mut String, rows: &[&RunRow], with_distance: bool) {
    out.push_str(if with_distance {
        "| config | method | # | seed | final distance [m] | reason |\n|:---|:---|:---:|---:|---:|:---|\n"
    } else {
        "| config | method | # | seed | status | reason |\n|:---|:---|:---:|---:|:---|:---|\n"
    });
    for r in rows.iter().take(LISTED_ROWS) {
        let mid = if with_distance { sig4(r.final_distance) } else { r.status.name().to_string() };
        let reason = r.reason.replace('|', "\\|").replace('\n', " ");
        let _ = writeln!(out, "| {} | {} | {} | {} | {mid} | {reason} |", r.config, r.method.name(), r.start_index + 1, r.seed);
    }
    if rows.len() > LISTED_ROWS {
        let mut per: std::collections::BTreeMap<(&str, &str), usize> = std::collections::BTreeMap::new();
        for r in &rows[LISTED_ROWS..] {
            *per.entry((r.config.as_str(), r.method.name())).or_default() += 1;
        }
        let counts: Vec<String> = per.iter().map(|((c, m), n)| format!("{n} of {m} in {c}")).collect();
        let _ = writeln!(out, "\n… and {} more rows ({}); runs.csv has them all (columns status, reached, reason).", rows.len() - LISTED_ROWS, counts.join(", "));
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
