//! Figures for sweeps with many starts (random starts: more than
//! [`MANY_STARTS`] distinct starts in a configuration), where a table per
//! start is no longer readable:
//! - `gap_cdf_<config>.svg`: the empirical CDF of the start gap (median cost
//!   over seeds / T(start) - 1, summary.csv's `optimality_gap`) per method:
//!   the share of all starts whose gap is at most x. Starts a method never
//!   reached count in the denominator, so its curve stops below 1.
//! - `gap_map_<config>.svg`: the start points over the workspace coloured by
//!   their gap, one panel per method, on one colour scale (0 to the 95th
//!   percentile of all gaps shown; unreached starts are hollow circles).
//!
//! Both write their numbers into `<metadata class="values">` (CSV), so
//! tests can check them against summary.csv.

use super::svg::*;
use crate::ctx::Ctx;
use crate::format::pct;
use crate::stats::quantile;
use hapf_proto::job::Method;
use hapf_proto::workspace::Workspace;
use plotters::prelude::*;
use std::fmt::Write as _;

/// More distinct starts than this make a sweep one of "many starts".
pub const MANY_STARTS: usize = 8;

/// Per method shown beside `config` (not `optimal`, the yardstick): each
/// start's (x, y, gap), the gap +∞ when no seed reached the goal.
pub(crate) fn start_gaps(ctx: &Ctx, config: &str) -> Vec<(Method, Vec<(f64, f64, f64)>)> {
    let (methods, lines) = ctx.table(config);
    methods
        .iter()
        .enumerate()
        .filter(|(_, m)| **m != Method::Optimal)
        .map(|(k, m)| {
            let pts = lines
                .iter()
                .filter_map(|(_, cells)| cells[k])
                .map(|s| (s.start_x, s.start_y, if s.n_success == 0 { f64::INFINITY } else { s.optimality_gap }))
                .filter(|p| !p.2.is_nan())
                .collect();
            (*m, pts)
        })
        .filter(|(_, p): &(Method, Vec<_>)| !p.is_empty())
        .collect()
}

/// The ECDF of the gap per method (see the module doc).
pub(crate) fn cdf_plot(ctx: &Ctx, config: &str) -> Result<String, String> {
    let series = start_gaps(ctx, config);
    let mut meta = String::from("method,gap,fraction\n");
    let mut curves: Vec<(Method, Vec<(f64, f64)>)> = Vec::new();
    for (m, pts) in &series {
        let n = pts.len() as f64;
        let mut g: Vec<f64> = pts.iter().map(|p| p.2).filter(|g| g.is_finite()).collect();
        g.sort_by(f64::total_cmp);
        let steps: Vec<(f64, f64)> = g.iter().enumerate().map(|(i, x)| (100.0 * x, (i + 1) as f64 / n)).collect();
        for (x, (_, f)) in g.iter().zip(&steps) {
            let _ = writeln!(meta, "{},{x},{f}", m.name());
        }
        curves.push((*m, steps));
    }
    let xs = curves.iter().flat_map(|c| c.1.iter().map(|p| p.0));
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| (l.min(x), h.max(x)));
    if !x0.is_finite() {
        return Err("no finite optimality gap (did `optimal` run?)".into());
    }
    let pad = 0.05 * (x1 - x0).max(1.0);
    let (x0, x1) = ((x0 - pad).min(0.0), x1 + pad);
    let (w, h) = (820u32, 460u32);
    render((w, h), |root| {
        let title = format!("Optimality gap over {} starts, {config} (empirical CDF)", series.first().map_or(0, |s| s.1.len()));
        let left = titled_area(root, &title, 34, 160, 12)?;
        let mut chart = ChartBuilder::on(&left)
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, 0.0..1.02)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("gap = cost / T(start) - 1 [%]")
            .y_desc("share of starts with gap ≤ x")
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(err)?;
        for (m, steps) in &curves {
            let mut line = vec![(x0, 0.0)];
            let mut prev = 0.0;
            for &(x, f) in steps {
                line.push((x, prev));
                line.push((x, f));
                prev = f;
            }
            line.push((x1, prev));
            let style = rgb(method_color(*m)).stroke_width(2);
            match method_dash(*m) {
                Some((a, b)) => chart.draw_series(DashedLineSeries::new(line, a, b, style)).map(|_| ()).map_err(err)?,
                None => chart.draw_series(LineSeries::new(line, style)).map(|_| ()).map_err(err)?,
            }
        }
        let entries: Vec<(Swatch, String)> = curves.iter().map(|(m, _)| (method_swatch(*m), m.name().to_string())).collect();
        Ok(format!("<metadata class=\"values\">\n{meta}</metadata>\n{}", legend_svg((w - 152, 46), "Method", &entries)))
    })
}

/// The start points coloured by gap, one panel per method (see the module doc).
pub(crate) fn map_plot(ctx: &Ctx, ws: &Workspace, config: &str) -> Result<String, String> {
    let series = start_gaps(ctx, config);
    let all: Vec<f64> = series.iter().flat_map(|s| s.1.iter().map(|p| p.2)).filter(|g| g.is_finite()).collect();
    if all.is_empty() {
        return Err("no finite optimality gap (did `optimal` run?)".into());
    }
    let top = quantile(&all, 0.95).max(1e-12);
    let goal = ctx.rows.iter().find(|r| r.config == config).map(|r| (r.goal_x, r.goal_y));
    let (layout, x, y) = equal_aspect(ws.bbox(), 0);
    let (pw, ph) = layout.size();
    let legend_w = 190;
    let n = series.len() as u32;
    let mut meta = String::from("method,x,y,gap\n");
    for (m, pts) in &series {
        for p in pts {
            let _ = writeln!(meta, "{},{},{},{}", m.name(), p.0, p.1, p.2);
        }
    }
    render((pw * n + legend_w, ph), |root| {
        let mut rest = root.clone();
        for (m, pts) in &series {
            let (panel, r) = rest.split_horizontally(pw);
            rest = r;
            let mut chart = workspace_chart(&panel, &layout, x.clone(), y.clone(), &format!("{}: gap of each start", m.name()), METRES)?;
            draw_workspace(&mut chart, ws, goal)?;
            for p in pts {
                if p.2.is_finite() {
                    let c = rgb(colormap(p.2 / top));
                    chart.draw_series(std::iter::once(Circle::new((p.0, p.1), 4, c.filled()))).map_err(err)?;
                } else {
                    chart.draw_series(std::iter::once(Circle::new((p.0, p.1), 4, BLACK.stroke_width(1)))).map_err(err)?;
                }
            }
        }
        let entries = vec![
            (Swatch::Fill { color: colormap(1.0) }, format!("gap ≥ {}", pct(top))),
            (Swatch::Fill { color: colormap(0.5) }, pct(0.5 * top)),
            (Swatch::Fill { color: colormap(0.0) }, "gap 0".to_string()),
            (Swatch::Fill { color: (255, 255, 255) }, "hollow: not reached".into()),
        ];
        let title = "Gap".to_string();
        Ok(format!("<metadata class=\"values\">\n{meta}</metadata>\n{}", legend_svg((pw * n + 8, layout.title_h + layout.margin), &title, &entries)))
    })
}
