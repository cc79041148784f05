//! `anytime_<config>_<start>.svg`: RRT*'s best cost against wall time, with each HAPF method's (plan_s, cost).

use super::svg::*;
use plotters::prelude::*;
use crate::output::read_anytime;
use crate::summary::succeeded;
use hapf_proto::job::{Method, RunRow};
use std::path::Path;

/// RRT*'s best cost against wall time, with each HAPF method's (plan_s, cost).
pub(crate) fn plot(dir: &Path, rrt: &RunRow, hapf: &[&RunRow], optimal: Option<&RunRow>, config: &str) -> Option<Result<String, String>> {
    let a = read_anytime(dir, &rrt.job, rrt.start_index).ok()?;
    let curve: Vec<(f64, f64)> = a.checkpoints.iter().filter(|c| c.2.is_finite() && c.1 > 0.0).map(|c| (c.1, c.2)).collect();
    let marks: Vec<(Method, f64, f64)> =
        hapf.iter().filter(|r| succeeded(r) && r.plan_s > 0.0).map(|r| (r.method, r.plan_s, r.cost)).collect();
    let opt = optimal.filter(|r| succeeded(r)).map(|r| r.cost);
    if curve.is_empty() && marks.is_empty() {
        return None;
    }
    let ts = curve.iter().map(|c| c.0).chain(marks.iter().map(|m| m.1));
    let (t0, t1) = ts.fold((f64::INFINITY, 0.0f64), |(l, h), t| (l.min(t), h.max(t)));
    let cs = curve.iter().map(|c| c.1).chain(marks.iter().map(|m| m.2)).chain(opt);
    let (c0, c1) = cs.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), c| (l.min(c), h.max(c)));
    let cpad = 0.08 * (c1 - c0).max(1e-9 * c1.abs().max(1.0));
    let (t0, t1) = (t0 / 2.0, (t1 * 2.0).max(t0 * 4.0));
    let (w, h) = (860u32, 480u32);
    let title = format!("Anytime {} vs HAPF, {config}, start {} (seed {}; {})", rrt.method.display(), rrt.start_index + 1, rrt.seed, rrt.objective.short());
    Some(render((w, h), |root| {
        let left = titled_area(root, &title, 34, 190, 12)?;
        let mut chart = ChartBuilder::on(&left)
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(64)
            .build_cartesian_2d((t0..t1).log_scale(), (c0 - cpad)..(c1 + cpad))
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("wall time [s] (log)")
            .y_desc(rrt.objective.axis())
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(err)?;
        let red = rgb(method_color(rrt.method));
        // The best cost is a step function of time.
        let mut steps = Vec::new();
        for (k, c) in curve.iter().enumerate() {
            if k > 0 {
                steps.push((c.0, curve[k - 1].1));
            }
            steps.push(*c);
        }
        if let Some(last) = curve.last() {
            steps.push((t1, last.1));
        }
        chart.draw_series(LineSeries::new(steps, red.stroke_width(2))).map_err(err)?;
        if let Some(c) = opt {
            let s = rgb(method_color(Method::optimum())).stroke_width(1);
            chart.draw_series(DashedLineSeries::new(vec![(t0, c), (t1, c)], 6, 4, s)).map_err(err)?;
        }
        for (m, t, c) in &marks {
            let col = rgb(method_color(*m));
            chart.draw_series(DashedLineSeries::new(vec![(t0, *c), (t1, *c)], 2, 4, col.stroke_width(1))).map_err(err)?;
            chart.draw_series(std::iter::once(Circle::new((*t, *c), 6, col.filled()))).map_err(err)?;
        }
        let mut entries = vec![(method_swatch(rrt.method), format!("{} best cost", rrt.method.display()))];
        for (m, _, _) in &marks {
            entries.push((Swatch::Marker { color: method_color(*m) }, format!("{} (plan_s, cost)", m.name())));
        }
        if opt.is_some() {
            entries.push((Swatch::Line { color: method_color(Method::optimum()), dash: Some((6, 4)), width: 1 }, format!("{} cost", Method::optimum().display())));
        }
        Ok(legend_svg((w - 182, 46), "", &entries))
    }))
}
