//! `sweep_<axis>.svg`: a swept axis against the methods' outcome.

use super::svg::*;
use plotters::prelude::*;
use crate::axes::{axis_value, SweptAxis};
use crate::format::axis_label;
use crate::stats::{bootstrap_ci, median};
use crate::summary::succeeded;
use hapf_proto::job::{Method, RunRow};

/// Median cost and a 95% bootstrap CI of the median against one swept axis.
pub(crate) fn plot(rows: &[RunRow], axis: &SweptAxis) -> Result<String, String> {
    let mut methods: Vec<Method> = rows.iter().filter(|r| axis_value(axis.name, r).is_finite()).map(|r| r.method).collect();
    methods.sort();
    methods.dedup();
    let mut series: Vec<(Method, Vec<(f64, f64, f64, f64)>)> = Vec::new();
    for (k, m) in methods.iter().enumerate() {
        let off = (k as f64 - (methods.len() as f64 - 1.0) / 2.0) * 0.06;
        let pts = axis
            .values
            .iter()
            .enumerate()
            .filter_map(|(i, v)| {
                let mut c: Vec<f64> = rows
                    .iter()
                    .filter(|r| r.method == *m && succeeded(r) && axis_value(axis.name, r) == *v)
                    .map(|r| r.cost)
                    .collect();
                c.sort_by(f64::total_cmp);
                let (lo, hi) = bootstrap_ci(&c, median, 2000, 0.05, 0x5eed ^ i as u64);
                let med = median(&c);
                med.is_finite().then_some((i as f64 + off, med, lo, hi))
            })
            .collect();
        series.push((*m, pts));
    }
    let all = series.iter().flat_map(|s| s.1.iter()).flat_map(|p| [p.2, p.3]);
    let (c0, c1) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), c| (l.min(c), h.max(c)));
    if !c0.is_finite() {
        return Err("no succeeding rows on this axis".into());
    }
    let pad = 0.08 * (c1 - c0).max(1e-9 * c1.abs().max(1.0));
    let (w, h) = (820u32, 460u32);
    let n = axis.values.len();
    let values = axis.values.clone();
    render((w, h), |root| {
        let title = format!("Cost against {} (median, 95% bootstrap CI of the median)", axis.name);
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
            .y_desc("cost J_path")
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
        Ok(legend_svg((w - 152, 46), "Method", &entries))
    })
}
