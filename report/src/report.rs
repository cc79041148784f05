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
//! With many starts (more than [`crate::axes::MANY_STARTS`] in a
//! configuration, as random starts give) the per-start tables of the
//! detailed configurations show one line per method over starts instead
//! (report/many.rs), so report.md does not grow with the starts; four starts
//! keep the thesis layout.
//!
//! Ranking is by `cost`, the common functional J_path of DESIGN.md section 8;
//! `cost_native` (the thesis's ∫(Q+W)dt) is shown in a thesis-style table of
//! its own, because the thesis compared it against RRT*'s quadratic cost.

mod claims;
mod failures;
mod gap_sources;
mod many;
mod overview;
mod paired;
mod training;

pub use crate::format::{pct, sig4};
use crate::ctx::Ctx;
use crate::format::point;
use crate::output::{read_runs, write_atomic};
use crate::summary::{summarize, summary_csv_bytes, SummaryRow};
use crate::axes::{cost_key, is_configured};
use hapf_proto::job::{Method, Objective, RunRow, Tau};
use hapf_proto::workspace::Workspace;
use hapf_proto::Error;
use std::fmt::Write as _;
use std::path::Path;

/// [`write_reports_with`] with no `--detail` configurations.
pub fn write_reports(dir: &Path) -> Result<(), Error> {
    write_reports_with(dir, &[])
}

/// Reads DIR/runs.csv and its side files and (re)writes DIR/summary.csv,
/// DIR/report.md and DIR/plots/*.svg. `detail` names configurations to
/// detail besides the best of each method (`--detail CONFIG`). A missing or
/// unreadable runs.csv is an input error; a failed write an I/O error; a
/// missing side file only leaves its plot or figure out (the report says so).
pub fn write_reports_with(dir: &Path, detail: &[String]) -> Result<(), Error> {
    let runs = dir.join("runs.csv");
    let mut rows = read_runs(&runs, true)?;
    // runs.csv is sorted when hapf writes it; sort anyway, so that nothing
    // below can depend on the order rows arrived in (merge = unsharded).
    crate::output::sort_rows(&mut rows);
    let summary = summarize(&rows);
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |error: std::io::Error| Error::write(&path, error)
    };
    let sum_path = dir.join("summary.csv");
    let bytes = summary_csv_bytes(&summary).map_err(io(&sum_path))?;
    write_atomic(&sum_path, &bytes).map_err(io(&sum_path))?;
    let ws = load_workspace(dir);
    let ctx = Ctx::new(dir, &rows, &summary);
    let (detail, unknown) = overview::detail_configs(&ctx, detail);
    let plots = crate::plots::write_plots(&ctx, ws.as_ref(), &detail);
    let text = render(&ctx, &plots, &detail, &unknown);
    let rep = dir.join("report.md");
    write_atomic(&rep, text.as_bytes()).map_err(io(&rep))
}

/// The workspace copy in DIR (the user's file, copied by plan and run).
/// None when absent or invalid (then the report says the plots are missing).
pub fn load_workspace(dir: &Path) -> Option<Workspace> {
    let path = dir.join("workspace.toml");
    let text = std::fs::read_to_string(&path).ok()?;
    Workspace::from_toml(&text, &path.display().to_string()).ok()
}

/// What the thesis-style native table shows for a method, from its
/// registry entry: its own functional ∫(Q+W)dt for a method under test,
/// the common `cost` for a sampling baseline (which has no functional of
/// its own; the thesis compared against RRT*'s quadratic cost), and
/// T(start) for the optimum.
pub(crate) fn native_of(m: Method) -> (&'static str, fn(&SummaryRow) -> f64) {
    let i = m.info();
    if i.optimum {
        ("T(start)", |s| s.cost_native_median)
    } else if i.baseline {
        ("cost", |s| s.cost_median)
    } else {
        ("cost_native", |s| s.cost_native_median)
    }
}

/// A cost cell: the median over succeeding seeds, with (k/n) when not all succeeded.
fn cost_cell(s: Option<&SummaryRow>, native: bool) -> String {
    let Some(s) = s else { return "".into() };
    let v = if native { native_of(s.method).1(s) } else { s.cost_median };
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
/// cost of each method, the run time (median plan_s) of each method; with
/// many starts, the same summarised over starts ([`many`]).
fn table_5_1(out: &mut String, ctx: &Ctx, config: &str, native: bool) {
    if many::many_starts(ctx, config) {
        return if native { many::native_table(out, ctx, config) } else { many::table_5_1(out, ctx, config) };
    }
    let (methods, lines) = ctx.table(config);
    let mut head = String::from("| # | Start [m] | Goal [m] |");
    for m in &methods {
        let what = if native { native_of(*m).0 } else { "cost" };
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

/// The optimality-gap table: median cost against the `optimal` row's cost
/// (with many starts, its quantiles over starts and the worst starts).
fn gap_tables(out: &mut String, ctx: &Ctx) {
    out.push_str("## Optimality gap\n\n");
    if !ctx.summary.iter().any(|s| s.method == Method::optimum()) {
        let _ = write!(out, "The `{}` method did not run, so there is no optimality gap.\n\n", Method::optimum().name());
        return;
    }
    let exact = optimum_is_exact(ctx);
    let _ = write!(out, "{}\n\n", j_star_note(ctx.objective(), exact));
    let j_head = if exact { "J* (exact)" } else { "J* = T(start)" };
    for config in ctx.table_configs() {
        if many::many_starts(ctx, &config) {
            let _ = writeln!(out, "### {config}\n");
            many::gap_table(out, ctx, &config);
            continue;
        }
        let (methods, lines) = ctx.table(&config);
        let _ = writeln!(out, "### {config}\n\n| # | method | median cost | cost(optimal path) | {j_head} | grid error | gap |\n|:---:|:---|---:|---:|---:|---:|---:|");
        for (start, cells) in &lines {
            let opt = methods.iter().position(|m| *m == Method::optimum()).and_then(|i| cells[i]);
            for (m, c) in methods.iter().zip(cells) {
                let (Some(c), true) = (c, *m != Method::optimum()) else { continue };
                let t = opt.map_or(f64::NAN, optimal_t);
                let _ = writeln!(
                    out,
                    "| {} | {} | {} | {} | {} | {} | {} |",
                    start + 1,
                    m.name(),
                    sig4(c.cost_median),
                    sig4(opt.map_or(f64::NAN, |o| o.cost_median)),
                    sig4(t),
                    sig4(c.optimal_grid_error),
                    pct(c.optimality_gap)
                );
            }
        }
        out.push('\n');
    }
}

/// Whether every `optimal` row that found J* found it exactly (the
/// visibility graph under length: `grid_error` 0).
fn optimum_is_exact(ctx: &Ctx) -> bool {
    let mut opt = ctx.rows.iter().filter(|r| r.method == Method::optimum() && crate::summary::succeeded(r)).peekable();
    opt.peek().is_some() && opt.all(|r| r.grid_error == 0.0)
}

/// What J* is, by objective and solver, for the gap section.
fn j_star_note(objective: Objective, exact: bool) -> String {
    if exact {
        return "Gap = median(cost) / J* - 1, where J* is the exact shortest length from the start (the visibility graph \
                of DESIGN.md section 16: tangent segments and arcs, no grid error; its grid error is 0). \
                cost(optimal path) is that length too; its path touches obstacles at zero clearance, the infimum of \
                the free paths."
            .to_string();
    }
    let path_cost = match objective {
        Objective::Quadratic => "J_path of the path that descends T",
        Objective::Length => "the length of the path that descends T",
    };
    format!(
        "Gap = median(cost) / J* - 1, where J* = T(start) is the fast-marching value at the start (extrapolated to \
         grid spacing 0 when that is on): the best estimate of the optimum. Grid error = |T_h - T_2h| estimates the \
         fine grid's error, and so overstates the extrapolated J*'s (empty without `[optimal] extrapolate`): a gap \
         below grid error / J* is not resolved. cost(optimal path) is {path_cost}; it is feasible but keeps the grid's \
         error, so {} may beat it.",
        Method::reference().display()
    )
}

fn header(out: &mut String, ctx: &Ctx) {
    let name = ctx.settings.name.clone().unwrap_or_else(|| "sweep".into());
    let mut seeds: Vec<u64> = ctx.rows.iter().map(|r| r.seed).collect();
    seeds.sort();
    seeds.dedup();
    let methods: Vec<Method> = Method::ALL.into_iter().filter(|m| ctx.rows.iter().any(|r| r.method == *m)).collect();
    let ws: Vec<&str> = {
        let mut w: Vec<&str> = ctx.rows.iter().map(|r| r.workspace.as_str()).collect();
        w.sort();
        w.dedup();
        w
    };
    // The first line says which objective scored the rows (issue 30).
    let _ = writeln!(out, "# hapf report: {name} ({})\n", ctx.objective().short());
    let _ = writeln!(
        out,
        "{} rows from runs.csv; workspace {}; {} HAPF configuration(s); methods {}; seeds {:?}.\n",
        ctx.rows.len(),
        ws.join(", "),
        ctx.hapf_configs.len(),
        methods.iter().map(|m| m.name()).collect::<Vec<_>>().join(", "),
        seeds
    );
    let _ = writeln!(out, "{}\n", tau_line(ctx.settings.tau));
    let ranked_by = match ctx.objective() {
        Objective::Quadratic => "the common functional \
         J = ∫ (β|p-p0|² + ρ|u|²) dt with |u| ≤ ū, evaluated on each method's path with its optimal speed profile \
         (J_path, DESIGN.md section 8)",
        Objective::Length => "the objective of this sweep, `[cost] objective = [\"length\"]`: the Euclidean \
         length of each method's path in metres (DESIGN.md section 16). The sampling planners and `optimal` \
         minimise length (`optimal` exactly, on the visibility graph, unless `[optimal] solver` asks for fast \
         marching); the box-projection methods follow the minimum-time critic |∇T| = 1/ū; the thesis's \
         learned methods still train on J with the sweep's β, ρ, ū and are scored by the length they fly",
    };
    let _ = write!(
        out,
        "**How to read this report.** Methods are ranked by `cost`, {ranked_by}. `cost_native` is the thesis's own \
         functional ∫(Q+W)dt and is shown in a \
         thesis-style table only; it is not comparable across methods. Every number is rounded to 4 significant \
         digits; costs are medians over seeds of the rows that succeeded (status ok and goal reached), with (k/n) \
         when only k of n seeds did; run time is the median wall time `plan_s` of planning one start. \
         summary.csv holds the same statistics at full precision.\n\n",
    );
}

/// Which τ the harmonic field ran with (issue 28: every report says so).
fn tau_line((tau, set): (Tau, bool)) -> String {
    let formula = match tau {
        Tau::Thesis => "Π tanh |f − V_i|², thesis eq. 3.3",
        Tau::Scaled => "(1 + |f|²)^{3/2} Π tanh(|f − V_i|²/s_i²), s_i = min(1, δ_i/2), DESIGN.md §16",
    };
    let how = if set { "set by the sweep file" } else { "the default" };
    format!("Field speed factor τ: `[map] tau = \"{}\"` ({formula}; {how}).", tau.name())
}

/// The whole report text: the header, the sweep summary (more than one
/// configuration), then the detailed sections for the `detail`
/// configurations only (with their partners' rows), then the plot list.
fn render(full: &Ctx, plots: &[crate::plots::PlotOutcome], detail: &[String], unknown: &[String]) -> String {
    let mut out = String::new();
    header(&mut out, full);
    let multi = full.table_configs().len() > 1;
    if multi {
        overview::section(&mut out, full, detail, unknown);
    }
    gap_sources::section(&mut out, full);
    failures::section(&mut out, full.rows);
    let (rows, summary) = detail_subset(full, detail);
    let ctx = &Ctx::new(full.dir, &rows, &summary);
    let dir = ctx.dir;
    if multi {
        let _ = writeln!(out, "# Detailed results: {}
", detail.join(", "));
    }
    out.push_str("## Results in the layout of thesis Table 5.1 (ranked by `cost`)\n\n");
    for config in ctx.table_configs() {
        let _ = writeln!(out, "### {config}\n");
        table_5_1(&mut out, ctx, &config, false);
        training::note(&mut out, ctx, &config);
    }
    if !ctx.hapf_configs.is_empty() {
        let _ = write!(
            out,
            "## Thesis-style table: native cost\n\nAs the thesis compared them: the HAPF methods' `cost_native` \
             (∫(Q+W)dt) beside {}'s quadratic `cost`, and the eikonal T(start) for `{}`. Different \
             functionals: do not rank by this table.\n\n",
            Method::reference().display(),
            Method::optimum().name()
        );
        for config in &ctx.hapf_configs {
            let _ = writeln!(out, "### {config}\n");
            table_5_1(&mut out, ctx, config, true);
        }
    }
    gap_tables(&mut out, ctx);
    paired::section(&mut out, dir, ctx);
    claims::section(&mut out, dir, ctx);
    plots_section(&mut out, plots, ctx);
    out
}

/// The rows and summary lines of the `detail` configurations and of the
/// partner rows on their cost parameters.
fn detail_subset(ctx: &Ctx, detail: &[String]) -> (Vec<RunRow>, Vec<SummaryRow>) {
    let costs: Vec<_> = ctx.rows.iter().filter(|r| detail.contains(&r.config)).map(cost_key).collect();
    let rows: Vec<RunRow> = ctx
        .rows
        .iter()
        .filter(|r| detail.contains(&r.config) || (!is_configured(r) && costs.contains(&cost_key(r))))
        .cloned()
        .collect();
    let configs: std::collections::BTreeSet<&str> = rows.iter().map(|r| r.config.as_str()).collect();
    let summary = ctx.summary.iter().filter(|s| configs.contains(s.config.as_str())).cloned().collect();
    (rows, summary)
}

/// The plot list. The per-start figures (anytime, RRT* tree) of a
/// configuration with many starts go on one line per figure kind, linked by
/// start number, so that the list stays short.
fn plots_section(out: &mut String, plots: &[crate::plots::PlotOutcome], ctx: &Ctx) {
    out.push_str("## Plots\n\n");
    if plots.is_empty() {
        out.push_str("No plots were made (workspace.toml missing from DIR?).\n");
    }
    // Each entry: a plain line, or a group ((kind, config), links) in the place of its first figure.
    let mut entries: Vec<Result<String, ((&str, &str), Vec<String>)>> = Vec::new();
    for p in plots {
        let per_start = ["anytime_", "rrt_tree_"].into_iter().find_map(|kind| {
            let (config, start) = p.file.strip_prefix(kind)?.strip_suffix(".svg")?.rsplit_once('_')?;
            let start: usize = start.parse().ok()?;
            many::many_starts(ctx, config).then_some((kind.trim_end_matches('_'), config, start))
        });
        match (&p.error, per_start) {
            (None, Some((kind, config, start))) => {
                let link = format!("[#{}](plots/{})", start + 1, p.file);
                match entries.iter_mut().find_map(|e| e.as_mut().err().filter(|g| g.0 == (kind, config))) {
                    Some(g) => g.1.push(link),
                    None => entries.push(Err(((kind, config), vec![link]))),
                }
            }
            (None, None) => entries.push(Ok(format!("- [{}](plots/{})", p.file, p.file))),
            (Some(e), _) => entries.push(Ok(format!("- {}: not drawn ({e})", p.file))),
        }
    }
    for e in entries {
        let line = e.unwrap_or_else(|((kind, config), links)| format!("- {kind}_{config}_<start>.svg, by start: {}", links.join(", ")));
        let _ = writeln!(out, "{line}");
    }
}
