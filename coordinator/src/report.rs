//! report.md, summary.csv and plots/: everything a researcher reads at the
//! end of a sweep, derived from DIR alone (runs.csv and the side files).
//!
//! [`write_reports`] is the one entry point, used identically by `plan`,
//! `run` and `merge`: it reads runs.csv, never the jobs' memory, so a merge
//! of shards gives the same report as the unsharded run. Every output file
//! is written atomically.
//!
//! Rounding: every number in report.md is shown with 4 significant digits
//! by [`sig4`] (summary.csv keeps full precision). Medians are over seeds;
//! a cost is shown only from rows that succeeded (status ok, reached,
//! finite cost), with `(k/n)` when some seeds did not.
//!
//! Ranking is by `cost`, the common functional J_path of DESIGN.md section 8;
//! `cost_native` (the thesis's ∫(Q+W)dt) is shown in a thesis-style table of
//! its own, because the thesis compared it against RRT*'s quadratic cost.

mod claims;
pub use claims::{axis_value, swept_axes, SweptAxis};
mod paired;

use crate::output::{read_runs, write_atomic};
use crate::summary::{problem_key, summarize, summary_csv_bytes, SummaryRow};
use hapf_proto::job::{Method, RunRow};
use hapf_proto::workspace::Workspace;
use hapf_proto::InputError;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Reads DIR/runs.csv and its side files and (re)writes DIR/summary.csv,
/// DIR/report.md and DIR/plots/*.svg. A missing or unreadable runs.csv is
/// an error; a missing side file only leaves its plot or figure out (the
/// report says so).
pub fn write_reports(dir: &Path) -> Result<(), InputError> {
    let runs = dir.join("runs.csv");
    let mut rows = read_runs(&runs, true)?;
    // runs.csv is sorted when hapf writes it; sort anyway, so that nothing
    // below can depend on the order rows arrived in (merge = unsharded).
    crate::output::sort_rows(&mut rows);
    let summary = summarize(&rows);
    let io = |file: &Path, e: std::io::Error| InputError::new(file.display().to_string(), "", format!("cannot write: {e}"));
    let sum_path = dir.join("summary.csv");
    let bytes = summary_csv_bytes(&summary).map_err(|e| io(&sum_path, e))?;
    write_atomic(&sum_path, &bytes).map_err(|e| io(&sum_path, e))?;
    let ws = load_workspace(dir);
    let plots = crate::plots::write_plots(dir, &rows, ws.as_ref());
    let text = render(dir, &rows, &summary, &plots);
    let rep = dir.join("report.md");
    write_atomic(&rep, text.as_bytes()).map_err(|e| io(&rep, e))
}

/// The workspace copy in DIR (the user's file, copied by plan and run).
/// None when absent or invalid (then the report says the plots are missing).
pub fn load_workspace(dir: &Path) -> Option<Workspace> {
    let path = dir.join("workspace.toml");
    let text = std::fs::read_to_string(&path).ok()?;
    Workspace::from_toml(&text, &path.display().to_string()).ok()
}

/// The sweep's name from DIR/sweep.toml, if any.
fn sweep_name(dir: &Path) -> Option<String> {
    let text = std::fs::read_to_string(dir.join("sweep.toml")).ok()?;
    let t: toml::Table = toml::from_str(&text).ok()?;
    t.get("name").and_then(|v| v.as_str()).map(str::to_string)
}

/// A number with 4 significant digits: fixed notation for 1e-3 ≤ |x| < 1e6,
/// scientific otherwise; NaN is "—" and infinities "∞"/"-∞". The one
/// rounding used everywhere in report.md.
pub fn sig4(x: f64) -> String {
    if x.is_nan() {
        return "—".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "∞".into() } else { "-∞".into() };
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if !(1e-3..1e6).contains(&a) {
        return format!("{x:.3e}");
    }
    // Round first, so that 9.9996 becomes 10.00 and not 10.000.
    let mag = a.log10().floor() as i32;
    let rounded = {
        let scale = 10f64.powi(3 - mag);
        (x * scale).round() / scale
    };
    let mag = rounded.abs().log10().floor() as i32;
    let decimals = (3 - mag).max(0) as usize;
    format!("{rounded:.decimals$}")
}

/// A fraction as a percentage with 4 significant digits.
pub fn pct(x: f64) -> String {
    if x.is_finite() {
        format!("{}%", sig4(100.0 * x))
    } else {
        sig4(x)
    }
}

/// A point as the thesis writes it: (-4, 0); non-integers with 4 significant digits.
fn point(x: f64, y: f64) -> String {
    format!("({}, {})", crate::plots::axis_label(x), crate::plots::axis_label(y))
}

/// What the report needs, indexed.
pub(crate) struct Ctx<'a> {
    pub rows: &'a [RunRow],
    pub summary: &'a [SummaryRow],
    /// HAPF configurations, sorted.
    pub hapf_configs: Vec<String>,
    /// Summary lines by (config, start, method).
    by_group: BTreeMap<(&'a str, usize, Method), &'a SummaryRow>,
    /// Summary lines of rrt_star and optimal by (problem, method).
    by_problem: BTreeMap<((u64, u64, u64, usize), Method), &'a SummaryRow>,
}

impl<'a> Ctx<'a> {
    pub fn new(rows: &'a [RunRow], summary: &'a [SummaryRow]) -> Ctx<'a> {
        let mut hapf_configs: Vec<String> =
            rows.iter().filter(|r| r.method.is_hapf()).map(|r| r.config.clone()).collect();
        hapf_configs.sort();
        hapf_configs.dedup();
        let by_group = summary.iter().map(|s| ((s.config.as_str(), s.start_index, s.method), s)).collect();
        let by_problem = summary
            .iter()
            .filter(|s| !s.method.is_hapf())
            .map(|s| (((s.beta.to_bits(), s.rho.to_bits(), s.u_max.to_bits(), s.start_index), s.method), s))
            .collect();
        Ctx { rows, summary, hapf_configs, by_group, by_problem }
    }

    /// The configurations a table is made for: every HAPF configuration, or
    /// the baseline configurations when no HAPF method ran.
    pub fn table_configs(&self) -> Vec<String> {
        if !self.hapf_configs.is_empty() {
            return self.hapf_configs.clone();
        }
        let mut c: Vec<String> = self.summary.iter().map(|s| s.config.clone()).collect();
        c.dedup();
        c
    }

    /// The HAPF methods that ran in `config`, in Method order.
    pub fn hapf_methods(&self, config: &str) -> Vec<Method> {
        let mut m: Vec<Method> =
            self.summary.iter().filter(|s| s.config == config && s.method.is_hapf()).map(|s| s.method).collect();
        m.sort();
        m.dedup();
        m
    }

    /// The starts of `config`, with their summary lines for every method in
    /// the table (HAPF methods of the config, then rrt_star and optimal of
    /// the same cost parameters).
    pub fn table(&self, config: &str) -> (Vec<Method>, Vec<(usize, Vec<Option<&'a SummaryRow>>)>) {
        let mut methods = self.hapf_methods(config);
        let mut starts: Vec<&SummaryRow> = self.summary.iter().filter(|s| s.config == config).collect();
        starts.dedup_by_key(|s| s.start_index);
        for m in [Method::RrtStar, Method::Optimal] {
            let present = starts.iter().any(|s| self.line(config, s.start_index, m, s).is_some());
            if present && !methods.contains(&m) {
                methods.push(m);
            }
        }
        let lines = starts
            .iter()
            .map(|s| (s.start_index, methods.iter().map(|&m| self.line(config, s.start_index, m, s)).collect()))
            .collect();
        (methods, lines)
    }

    fn line(&self, config: &str, start: usize, m: Method, any: &SummaryRow) -> Option<&'a SummaryRow> {
        if let Some(s) = self.by_group.get(&(config, start, m)) {
            return Some(*s);
        }
        if m.is_hapf() {
            return None;
        }
        let key = (any.beta.to_bits(), any.rho.to_bits(), any.u_max.to_bits(), start);
        self.by_problem.get(&(key, m)).copied()
    }

    /// The rows of `method` in `config`.
    pub fn rows_of(&self, config: &str, method: Method) -> Vec<&'a RunRow> {
        self.rows.iter().filter(|r| r.config == config && r.method == method).collect()
    }

    /// The row of `method` on the same problem and seed as `r` (for the baselines).
    pub fn partner(&self, r: &RunRow, method: Method) -> Option<&'a RunRow> {
        let key = problem_key(r);
        let seed_matters = method != Method::Optimal;
        self.rows
            .iter()
            .find(|o| o.method == method && problem_key(o) == key && (!seed_matters || o.seed == r.seed))
    }
}

/// A cost cell: the median over succeeding seeds, with (k/n) when not all succeeded.
fn cost_cell(s: Option<&SummaryRow>, native: bool) -> String {
    let Some(s) = s else { return "".into() };
    let v = match (native, s.method) {
        (false, _) | (true, Method::RrtStar) => s.cost_median,
        (true, _) => s.cost_native_median,
    };
    if s.n_success == s.n {
        sig4(v)
    } else {
        format!("{} ({}/{})", sig4(v), s.n_success, s.n)
    }
}

/// T(start) of an optimal summary line: its cost_native median.
fn optimal_t(s: &SummaryRow) -> f64 {
    s.cost_native_median
}

fn time_cell(s: Option<&SummaryRow>) -> String {
    s.map(|s| sig4(s.plan_s_median)).unwrap_or_default()
}

/// The thesis Table 5.1 layout for one configuration: #, start, goal, the
/// cost of each method, the run time (median plan_s) of each method.
fn table_5_1(out: &mut String, ctx: &Ctx, config: &str, native: bool) {
    let (methods, lines) = ctx.table(config);
    let mut head = String::from("| # | Start [m] | Goal [m] |");
    for m in &methods {
        let what = match (native, m) {
            (true, Method::RrtStar) => "cost".to_string(),
            (true, Method::Optimal) => "T(start)".to_string(),
            (true, _) => "cost_native".to_string(),
            (false, _) => "cost".to_string(),
        };
        let _ = write!(head, " {what} {} |", m.name());
    }
    if !native {
        for m in &methods {
            let _ = write!(head, " run time {} [s] |", m.name());
        }
    }
    let cols = methods.len() * if native { 1 } else { 2 } + 3;
    let _ = writeln!(out, "{head}\n|{}", ":---:|".repeat(cols));
    for (start, cells) in &lines {
        let any = cells.iter().flatten().next();
        let (s, g) = any.map_or((String::new(), String::new()), |s| (point(s.start_x, s.start_y), point(s.goal_x, s.goal_y)));
        let mut line = format!("| {} | {s} | {g} |", start + 1);
        for c in cells {
            let _ = write!(line, " {} |", cost_cell(*c, native));
        }
        if !native {
            for c in cells {
                let _ = write!(line, " {} |", time_cell(*c));
            }
        }
        let _ = writeln!(out, "{line}");
    }
    out.push('\n');
    if !native {
        ranking(out, &lines);
    }
}

/// Per start, the methods ordered by median `cost` (cheapest first).
fn ranking(out: &mut String, lines: &[(usize, Vec<Option<&SummaryRow>>)]) {
    let mut parts = Vec::new();
    for (start, cells) in lines {
        let mut ranked: Vec<&SummaryRow> = cells.iter().flatten().copied().filter(|s| s.cost_median.is_finite()).collect();
        ranked.sort_by(|a, b| a.cost_median.total_cmp(&b.cost_median));
        if !ranked.is_empty() {
            let names: Vec<&str> = ranked.iter().map(|s| s.method.name()).collect();
            parts.push(format!("start {}: {}", start + 1, names.join(" < ")));
        }
    }
    if !parts.is_empty() {
        let _ = writeln!(out, "Ranking by median `cost`: {}.\n", parts.join("; "));
    }
}

fn training_note(out: &mut String, ctx: &Ctx, config: &str) {
    let notes: Vec<String> = ctx
        .hapf_methods(config)
        .into_iter()
        .filter_map(|m| {
            let t: Vec<f64> = ctx.rows_of(config, m).iter().map(|r| r.train_s).filter(|x| x.is_finite()).collect();
            (!t.is_empty()).then(|| format!("{} {} s", m.name(), sig4(crate::stats::median(&t))))
        })
        .collect();
    if !notes.is_empty() {
        let _ = writeln!(out, "Training time (median train_s over seeds, not included in run time): {}.\n", notes.join(", "));
    }
}

/// The optimality-gap table: median cost against the `optimal` row's cost.
fn gap_tables(out: &mut String, ctx: &Ctx) {
    out.push_str("## Optimality gap\n\n");
    if !ctx.summary.iter().any(|s| s.method == Method::Optimal) {
        out.push_str("The `optimal` method did not run, so there is no optimality gap.\n\n");
        return;
    }
    out.push_str(
        "Gap = median(cost) / J* - 1, where J* = T(start) is the fast-marching value at the start (extrapolated to \
         grid spacing 0 when that is on): the best estimate of the optimum. cost(optimal path) is J_path of the \
         path that descends T; it is feasible but keeps the grid's error, so RRT* may beat it.\n\n",
    );
    for config in ctx.table_configs() {
        let (methods, lines) = ctx.table(&config);
        let _ = writeln!(out, "### {config}\n\n| # | method | median cost | cost(optimal path) | J* = T(start) | gap |\n|:---:|:---|---:|---:|---:|---:|");
        for (start, cells) in &lines {
            let opt = methods.iter().position(|m| *m == Method::Optimal).and_then(|i| cells[i]);
            for (m, c) in methods.iter().zip(cells) {
                let (Some(c), true) = (c, *m != Method::Optimal) else { continue };
                let t = opt.map_or(f64::NAN, optimal_t);
                let _ = writeln!(
                    out,
                    "| {} | {} | {} | {} | {} | {} |",
                    start + 1,
                    m.name(),
                    sig4(c.cost_median),
                    sig4(opt.map_or(f64::NAN, |o| o.cost_median)),
                    sig4(t),
                    pct(c.optimality_gap)
                );
            }
        }
        out.push('\n');
    }
}

fn header(out: &mut String, dir: &Path, ctx: &Ctx) {
    let name = sweep_name(dir).unwrap_or_else(|| "sweep".into());
    let mut seeds: Vec<u64> = ctx.rows.iter().map(|r| r.seed).collect();
    seeds.sort();
    seeds.dedup();
    let mut methods: Vec<Method> = ctx.rows.iter().map(|r| r.method).collect();
    methods.sort();
    methods.dedup();
    let ws: Vec<&str> = {
        let mut w: Vec<&str> = ctx.rows.iter().map(|r| r.workspace.as_str()).collect();
        w.sort();
        w.dedup();
        w
    };
    let _ = writeln!(out, "# hapf report: {name}\n");
    let _ = writeln!(
        out,
        "{} rows from runs.csv; workspace {}; {} HAPF configuration(s); methods {}; seeds {:?}.\n",
        ctx.rows.len(),
        ws.join(", "),
        ctx.hapf_configs.len(),
        methods.iter().map(|m| m.name()).collect::<Vec<_>>().join(", "),
        seeds
    );
    out.push_str(
        "**How to read this report.** Methods are ranked by `cost`, the common functional \
         J = ∫ (β|p-p0|² + ρ|u|²) dt with |u| ≤ ū, evaluated on each method's path with its optimal speed profile \
         (J_path, DESIGN.md section 8). `cost_native` is the thesis's own functional ∫(Q+W)dt and is shown in a \
         thesis-style table only; it is not comparable across methods. Every number is rounded to 4 significant \
         digits; costs are medians over seeds of the rows that succeeded (status ok and goal reached), with (k/n) \
         when only k of n seeds did; run time is the median wall time `plan_s` of planning one start. \
         summary.csv holds the same statistics at full precision.\n\n",
    );
}

/// The whole report text.
fn render(dir: &Path, rows: &[RunRow], summary: &[SummaryRow], plots: &[crate::plots::PlotOutcome]) -> String {
    let ctx = Ctx::new(rows, summary);
    let mut out = String::new();
    header(&mut out, dir, &ctx);
    out.push_str("## Results in the layout of thesis Table 5.1 (ranked by `cost`)\n\n");
    for config in ctx.table_configs() {
        let _ = writeln!(out, "### {config}\n");
        table_5_1(&mut out, &ctx, &config, false);
        training_note(&mut out, &ctx, &config);
    }
    if ctx.summary.iter().any(|s| s.method.is_hapf()) {
        out.push_str(
            "## Thesis-style table: native cost\n\nAs the thesis compared them: the HAPF methods' `cost_native` \
             (∫(Q+W)dt) beside RRT*'s quadratic `cost`, and the eikonal T(start) for `optimal`. Different \
             functionals: do not rank by this table.\n\n",
        );
        for config in &ctx.hapf_configs {
            let _ = writeln!(out, "### {config}\n");
            table_5_1(&mut out, &ctx, config, true);
        }
    }
    gap_tables(&mut out, &ctx);
    paired::section(&mut out, dir, &ctx);
    claims::section(&mut out, dir, &ctx);
    claims::sweeps(&mut out, &ctx);
    plots_section(&mut out, plots);
    out
}

fn plots_section(out: &mut String, plots: &[crate::plots::PlotOutcome]) {
    out.push_str("## Plots\n\n");
    if plots.is_empty() {
        out.push_str("No plots were made (workspace.toml missing from DIR?).\n");
    }
    for p in plots {
        match &p.error {
            None => {
                let _ = writeln!(out, "- [{}](plots/{})", p.file, p.file);
            }
            Some(e) => {
                let _ = writeln!(out, "- {}: not drawn ({e})", p.file);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sig4_rounds_to_four_significant_digits() {
        assert_eq!(sig4(576.0), "576.0");
        assert_eq!(sig4(1234.56), "1235");
        assert_eq!(sig4(0.0390625), "0.03906");
        assert_eq!(sig4(9.99961), "10.00");
        assert_eq!(sig4(-3.14159), "-3.142");
        assert_eq!(sig4(123456.0), "123500");
        assert_eq!(sig4(2.5e-5), "2.500e-5");
        assert_eq!(sig4(f64::NAN), "—");
        assert_eq!(sig4(0.0), "0");
        assert_eq!(pct(0.2345), "23.45%");
    }
}
