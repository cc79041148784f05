//! summary.csv: one line per (configuration, start, method), aggregated
//! over seeds from runs.csv alone, so `plan`, `run` and `merge` agree.
//!
//! - A row *succeeds* when its status is ok, it reached the goal and its
//!   `cost` is finite. Cost statistics are over succeeding rows only; the
//!   timing medians are over every row with a finite timing.
//! - The 95% CI is the percentile bootstrap of the mean
//!   ([`crate::stats::bootstrap_mean_ci`], 2000 resamples), seeded by
//!   [`bootstrap_seed`] from the group's name, so it never depends on the
//!   order rows arrived in.
//! - The optimality gap is median(cost) / J* - 1, where J* is the eikonal
//!   value T(start) of the `optimal` row with the same (β, ρ, ū) and start
//!   (its `cost_native`, extrapolated to spacing 0 when that is on): the
//!   best estimate of the true optimum. The descended path's own `cost` is
//!   a feasible upper bound that keeps the grid's error, and RRT* can beat
//!   it; the report shows both. Where T is missing, the path's cost serves.
//! - Numbers are written losslessly (Rust's shortest round-trip form, as in
//!   runs.csv); NaN is an empty cell. The report rounds to 4 significant
//!   digits for display.

use crate::axes::problem_key;
use crate::output::fmt_f64;
use crate::stats::{bootstrap_mean_ci, mean, median, sd, BOOTSTRAP_RESAMPLES};
use hapf_proto::job::{fnv1a64, Method, RunRow, Status};
use std::collections::BTreeMap;

/// The summary.csv columns, in order.
pub const SUMMARY_COLUMNS: [&str; 25] = [
    "config",
    "workspace",
    "method",
    "start_index",
    "start_x",
    "start_y",
    "goal_x",
    "goal_y",
    "beta",
    "rho",
    "u_max",
    "n",
    "n_success",
    "success_rate",
    "cost_mean",
    "cost_median",
    "cost_sd",
    "cost_ci_lo",
    "cost_ci_hi",
    "cost_native_median",
    "train_s_median",
    "plan_s_median",
    "optimal_cost",
    "optimality_gap",
    "optimal_grid_error",
];

/// One line of summary.csv.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    pub config: String,
    pub workspace: String,
    pub method: Method,
    pub start_index: usize,
    pub start_x: f64,
    pub start_y: f64,
    pub goal_x: f64,
    pub goal_y: f64,
    pub beta: f64,
    pub rho: f64,
    pub u_max: f64,
    /// Rows (seeds) in the group.
    pub n: usize,
    /// Rows that succeeded (status ok, reached, finite cost).
    pub n_success: usize,
    pub success_rate: f64,
    pub cost_mean: f64,
    pub cost_median: f64,
    pub cost_sd: f64,
    pub cost_ci_lo: f64,
    pub cost_ci_hi: f64,
    pub cost_native_median: f64,
    pub train_s_median: f64,
    pub plan_s_median: f64,
    /// J* of the matching `optimal` row (its T(start)), NaN when optimal did not run.
    pub optimal_cost: f64,
    /// cost_median / optimal_cost - 1.
    pub optimality_gap: f64,
    /// The matching `optimal` row's estimate of the error of its J*
    /// (runs.csv's `grid_error`: |T_h − T_2h| for fast marching, 0 when
    /// exact), NaN when it has none.
    pub optimal_grid_error: f64,
}

/// Whether a row counts in the cost statistics.
pub fn succeeded(r: &RunRow) -> bool {
    r.status == Status::Ok && r.reached && r.cost.is_finite()
}

/// The bootstrap seed of a group: FNV-1a of `config|start|method`.
pub fn bootstrap_seed(config: &str, start_index: usize, method: Method) -> u64 {
    fnv1a64(format!("{config}|{start_index}|{}", method.name()).as_bytes())
}

/// A problem's J* and its estimated error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JStar {
    /// The `optimal` row's T(start) or exact length (`cost_native`), or its
    /// path's `cost` where that is missing.
    pub value: f64,
    /// Its `grid_error` (NaN where the row has none).
    pub grid_error: f64,
}

/// J* for each problem, from the first succeeding `optimal` row.
pub fn optimal_costs(rows: &[RunRow]) -> BTreeMap<(u64, u64, u64, usize), JStar> {
    let mut m = BTreeMap::new();
    for r in rows.iter().filter(|r| r.method == Method::optimum() && succeeded(r)) {
        let value = if r.cost_native.is_finite() { r.cost_native } else { r.cost };
        m.entry(problem_key(r)).or_insert(JStar { value, grid_error: r.grid_error });
    }
    m
}

/// Groups rows by (config, start, method), in that order.
pub fn groups(rows: &[RunRow]) -> BTreeMap<(String, usize, Method), Vec<&RunRow>> {
    let mut g: BTreeMap<(String, usize, Method), Vec<&RunRow>> = BTreeMap::new();
    for r in rows {
        g.entry((r.config.clone(), r.start_index, r.method)).or_default().push(r);
    }
    g
}

fn finite(v: impl Iterator<Item = f64>) -> Vec<f64> {
    v.filter(|x| x.is_finite()).collect()
}

/// Aggregates runs.csv rows into summary lines, sorted by (config, start, method).
pub fn summarize(rows: &[RunRow]) -> Vec<SummaryRow> {
    let opt = optimal_costs(rows);
    groups(rows)
        .into_iter()
        .map(|((config, start_index, method), g)| {
            let first = g[0];
            let ok: Vec<&RunRow> = g.iter().copied().filter(|r| succeeded(r)).collect();
            // Sorted, so that the bootstrap and the sums never depend on row order.
            let mut costs: Vec<f64> = ok.iter().map(|r| r.cost).collect();
            costs.sort_by(f64::total_cmp);
            let (lo, hi) = bootstrap_mean_ci(&costs, BOOTSTRAP_RESAMPLES, 0.05, bootstrap_seed(&config, start_index, method));
            let cost_median = median(&costs);
            let j_star = opt.get(&problem_key(first)).copied().unwrap_or(JStar { value: f64::NAN, grid_error: f64::NAN });
            let optimal_cost = j_star.value;
            SummaryRow {
                workspace: first.workspace.clone(),
                method,
                start_index,
                start_x: first.start_x,
                start_y: first.start_y,
                goal_x: first.goal_x,
                goal_y: first.goal_y,
                beta: first.beta,
                rho: first.rho,
                u_max: first.u_max,
                n: g.len(),
                n_success: ok.len(),
                success_rate: ok.len() as f64 / g.len() as f64,
                cost_mean: mean(&costs),
                cost_median,
                cost_sd: sd(&costs),
                cost_ci_lo: lo,
                cost_ci_hi: hi,
                cost_native_median: median(&finite(ok.iter().map(|r| r.cost_native))),
                train_s_median: median(&finite(g.iter().map(|r| r.train_s))),
                plan_s_median: median(&finite(g.iter().map(|r| r.plan_s))),
                optimal_cost,
                optimality_gap: cost_median / optimal_cost - 1.0,
                optimal_grid_error: j_star.grid_error,
                config,
            }
        })
        .collect()
}

/// The summary.csv text.
pub fn summary_csv_bytes(lines: &[SummaryRow]) -> std::io::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(SUMMARY_COLUMNS)?;
    for s in lines {
        let f = fmt_f64;
        w.write_record([
            s.config.clone(),
            s.workspace.clone(),
            s.method.name().to_string(),
            s.start_index.to_string(),
            f(s.start_x),
            f(s.start_y),
            f(s.goal_x),
            f(s.goal_y),
            f(s.beta),
            f(s.rho),
            f(s.u_max),
            s.n.to_string(),
            s.n_success.to_string(),
            f(s.success_rate),
            f(s.cost_mean),
            f(s.cost_median),
            f(s.cost_sd),
            f(s.cost_ci_lo),
            f(s.cost_ci_hi),
            f(s.cost_native_median),
            f(s.train_s_median),
            f(s.plan_s_median),
            f(s.optimal_cost),
            f(s.optimality_gap),
            f(s.optimal_grid_error),
        ])?;
    }
    w.into_inner().map_err(|e| std::io::Error::other(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(method: Method, start: usize, seed: u64, cost: f64) -> RunRow {
        let mut job = hapf_proto::fixtures::unit_square_job(&format!("j{seed}"), "c", vec![method]);
        (job.seed, job.goal) = (seed, [1.0, 1.0]);
        job.set_starts(vec![[0.0, 0.0]; start + 1]);
        let mut r = RunRow::template(&job, &job.methods[0].clone(), start);
        (r.workspace, r.reached, r.cost, r.plan_s) = ("w".into(), true, cost, 0.5);
        r
    }

    #[test]
    fn unreached_rows_count_in_n_but_not_in_cost() {
        let mut bad = row(Method::Offline, 0, 2, 1000.0);
        bad.reached = false;
        let rows = vec![row(Method::Offline, 0, 0, 10.0), row(Method::Offline, 0, 1, 12.0), bad, row(Method::Optimal, 0, 0, 8.0)];
        let s = summarize(&rows);
        assert_eq!(s.len(), 2);
        let off = &s[0];
        assert_eq!((off.method, off.n, off.n_success), (Method::Offline, 3, 2));
        assert!((off.success_rate - 2.0 / 3.0).abs() < 1e-15);
        assert_eq!((off.cost_mean, off.cost_median, off.optimal_cost), (11.0, 11.0, 8.0));
        assert!((off.optimality_gap - 0.375).abs() < 1e-15);
        assert_eq!(s[1].optimality_gap, 0.0);
        assert!(off.cost_ci_lo >= 10.0 && off.cost_ci_hi <= 12.0);
    }

    #[test]
    fn summary_does_not_depend_on_row_order() {
        let rows: Vec<RunRow> = (0..6).map(|s| row(Method::RrtStar, (s % 2) as usize, s, 5.0 + s as f64)).collect();
        let mut rev = rows.clone();
        rev.reverse();
        // Compared as CSV bytes: NaN fields make SummaryRow's == false.
        assert_eq!(summary_csv_bytes(&summarize(&rows)).unwrap(), summary_csv_bytes(&summarize(&rev)).unwrap());
    }
}
