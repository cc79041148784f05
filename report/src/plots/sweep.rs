//! `sweep_<axis>.svg`: the optimality gap against one swept axis, one line
//! per method: at each axis value, the median and a 95% percentile-bootstrap
//! CI of the median (2000 resamples) of the start gaps (summary.csv's
//! `optimality_gap` = median cost over seeds / T(start) - 1) of every
//! configuration with that value, so across starts and the other axes. Gaps,
//! not costs: costs differ several-fold between starts (16 to 96 on the
//! thesis scenario), so pooled costs mostly show which starts were drawn.
//!
//! The plotted numbers are also written into the SVG as
//! `<metadata class="values">` (CSV: method,value,median,lo,hi,n), so a test
//! can check them against summary.csv.

use super::svg::*;
use crate::axes::{axis_value, SweptAxis};
use crate::ctx::Ctx;
use crate::format::axis_label;
use crate::stats::{bootstrap_ci, median};
use hapf_proto::job::Method;
use plotters::prelude::*;
use std::fmt::Write as _;

/// The start gaps of `m` at each value of `axis`: the summary lines of `m`
/// shown beside each configuration whose rows take that value (each line
/// once, however many configurations it is shown beside).
pub(crate) fn gaps(ctx: &Ctx, axis: &SweptAxis, m: Method) -> Vec<Vec<f64>> {
    let configs = ctx.table_configs();
    axis.values
        .iter()
        .map(|v| {
            let mut seen = std::collections::BTreeSet::new();
            let mut g = Vec::new();
            for c in &configs {
                let has = ctx.own_methods(c).iter().any(|o| ctx.config_row(c, *o).is_some_and(|r| axis_value(axis.name, r) == *v));
                if !has {
                    continue;
                }
                let (_, lines) = ctx.table(c);
                for (start, _) in lines {
                    if let Some(l) = ctx.line(c, start, m).filter(|l| l.optimality_gap.is_finite()) {
                        if seen.insert((l.config.as_str(), l.start_index)) {
                            g.push(l.optimality_gap);
                        }
                    }
                }
            }
            g.sort_by(f64::total_cmp);
            g
        })
        .collect()
}

/// The gap against one swept axis (see the module doc).
pub(crate) fn plot(ctx: &Ctx, axis: &SweptAxis) -> Result<String, String> {
    // The optimum is the yardstick the gap is measured against.
    let methods: Vec<Method> = Method::ALL.into_iter().filter(|m| *m != Method::optimum()).collect();
    let mut series: Vec<(Method, Vec<(f64, f64, f64, f64)>)> = Vec::new();
    let mut meta = String::from("method,value,median,lo,hi,n\n");
    for m in methods {
        let per_value = gaps(ctx, axis, m);
        if per_value.iter().all(|g| g.is_empty()) {
            continue;
        }
        series.push((m, Vec::new()));
        for (i, g) in per_value.iter().enumerate() {
            let (lo, hi) = bootstrap_ci(g, median, 2000, 0.05, 0x5eed ^ i as u64);
            let med = median(g);
            if med.is_finite() {
                let _ = writeln!(meta, "{},{},{med},{lo},{hi},{}", m.name(), axis.values[i], g.len());
                if let Some(s) = series.last_mut() {
                    s.1.push((i as f64, 100.0 * med, 100.0 * lo, 100.0 * hi));
                }
            }
        }
    }
    let k = series.len() as f64;
    for (j, s) in series.iter_mut().enumerate() {
        let off = (j as f64 - (k - 1.0) / 2.0) * 0.06;
        for p in &mut s.1 {
            p.0 += off;
        }
    }
    let all = series.iter().flat_map(|s| s.1.iter()).flat_map(|p| [p.2, p.3]);
    let (c0, c1) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), c| (l.min(c), h.max(c)));
    if !c0.is_finite() {
        return Err(format!("no finite optimality gap on this axis (did `{}` run?)", Method::optimum().name()));
    }
    let pad = 0.08 * (c1 - c0).max(1e-9 * c1.abs().max(1.0));
    let (w, h) = (820u32, 460u32);
    let n = axis.values.len();
    let values = axis.values.clone();
    render((w, h), |root| {
        let title = format!("Optimality gap against {} (median over starts and configurations, 95% bootstrap CI; {})", axis.name, ctx.objective().short());
        let left = titled_area(root, &title, 34, 160, 12)?;
        let mut chart = ChartBuilder::on(&left)
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(64)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), (c0 - pad)..(c1 + pad))
            .map_err(err)?;
        let fmt = |x: &f64| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < values.len() {
                axis_label(values[i as usize])
            } else {
                String::new()
            }
        };
        chart
            .configure_mesh()
            .x_labels(n.max(2) * 2 + 1)
            .x_label_formatter(&fmt)
            .x_desc(axis.name)
            .y_desc("gap = cost / J* - 1 [%]")
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(err)?;
        for (m, pts) in &series {
            let col = rgb(method_color(*m));
            chart.draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), col.stroke_width(2))).map_err(err)?;
            for p in pts {
                chart.draw_series(std::iter::once(PathElement::new(vec![(p.0, p.2), (p.0, p.3)], col.stroke_width(2)))).map_err(err)?;
                chart.draw_series(std::iter::once(Circle::new((p.0, p.1), 4, col.filled()))).map_err(err)?;
            }
        }
        let entries: Vec<(Swatch, String)> =
            series.iter().map(|(m, _)| (Swatch::Line { color: method_color(*m), dash: None, width: 2 }, m.name().to_string())).collect();
        Ok(format!("<metadata class=\"values\">\n{meta}</metadata>\n{}", legend_svg((w - 152, 46), "Method", &entries)))
    })
}
