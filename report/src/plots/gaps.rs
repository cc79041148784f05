//! Figures for sweeps with many starts (random starts: more than
//! [`MANY_STARTS`] distinct starts in a configuration), where a table per
//! start is no longer readable:
//! - `gap_cdf_<config>.svg`: the empirical CDF of the start gap (median cost
//!   over seeds / T(start) - 1, summary.csv's `optimality_gap`) per method:
//!   the share of all starts whose gap is at most x. Starts a method never
//!   reached count in the denominator, so its curve stops below 1.
//! - `gap_map_<config>.svg`: the start points over the workspace coloured by
//!   their gap, one panel per method, on one colour scale (unreached starts
//!   are hollow circles).
//!
//! Both put the gap on a log scale ([`LogGap`]): gaps of random starts span
//! four decades (0.1% to +790% on the U-room), and on a linear axis one
//! outlier squeezes every other start against zero. A gap is ≥ 0 up to the
//! fast-marching error of J* = T(start), so gaps below a floor (the largest
//! negative gap rounded up to a power of ten, at least 0.01%) are drawn at
//! the floor, and the axis label says so.
//!
//! Both write their numbers into `<metadata class="values">` (CSV), so
//! tests can check them against summary.csv.

use super::svg::*;
use crate::ctx::Ctx;
use hapf_proto::job::Method;
use hapf_proto::workspace::Workspace;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::fmt::Write as _;

pub use crate::axes::MANY_STARTS;

/// A log-scaled gap axis (see the module doc), in gap fractions: gaps
/// below `lo` are drawn at `lo`; `hi` is the decade at or above the
/// largest gap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LogGap {
    /// The floor: the fast-marching error (largest |negative gap|) rounded up
    /// to a power of ten, at least 1e-4 (0.01%), or the decade below the
    /// smallest gap when that is higher.
    pub lo: f64,
    pub hi: f64,
    /// Whether some gap lies below `lo` (then the label says they are drawn there).
    pub clamps: bool,
}

impl LogGap {
    /// The scale for these gaps (non-finite ones ignored); None when none is finite.
    pub fn new(gaps: impl IntoIterator<Item = f64>) -> Option<Self> {
        let g: Vec<f64> = gaps.into_iter().filter(|g| g.is_finite()).collect();
        let (min, max) = g.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| (l.min(x), h.max(x)));
        if !min.is_finite() {
            return None;
        }
        let decade = |x: f64, up: bool| {
            let e = x.log10();
            10f64.powi(if up { e.ceil() } else { e.floor() } as i32)
        };
        let error = if min < 0.0 { decade(-min, true) } else { 0.0 };
        let floor = error.max(1e-4);
        let lo = if min > floor { decade(min, false).max(floor) } else { floor };
        let hi = decade(max.max(lo), true).max(10.0 * lo);
        Some(LogGap { lo, hi, clamps: min < lo })
    }

    /// The axis coordinate of a gap: log10 of the gap, clamped at the floor.
    pub fn u(&self, gap: f64) -> f64 {
        gap.max(self.lo).log10()
    }

    /// Where a gap lies between the floor (0) and the top (1).
    pub fn t(&self, gap: f64) -> f64 {
        (self.u(gap) - self.lo.log10()) / (self.hi.log10() - self.lo.log10())
    }

    /// The ticks: every decade from `lo` to `hi`, with 2 and 5 between them
    /// when the axis spans fewer than three decades.
    pub fn ticks(&self) -> Vec<f64> {
        let (a, b) = (self.lo.log10().round() as i32, self.hi.log10().round() as i32);
        let mut t = Vec::new();
        for e in a..=b {
            t.push(decade_value(e));
            if b - a < 3 && e < b {
                t.extend([2.0, 5.0].map(|k| k * decade_value(e)));
            }
        }
        t
    }

    /// The axis description: what is plotted, and the floor when gaps lie below it.
    pub fn desc(&self) -> String {
        let mut d = String::from("gap = cost / J* - 1, log scale");
        if self.clamps {
            let _ = write!(d, "; gaps < {} (J*'s error) drawn at {0}", gap_label(self.lo));
        }
        d
    }
}

/// The error of a gap figure with no finite gap: the optimum did not run, or reached no start.
fn no_gap() -> String {
    format!("no finite optimality gap (did `{}` run?)", Method::optimum().name())
}

/// 10^e exactly as written in decimal (0.001, not 0.0010000000000000002).
fn decade_value(e: i32) -> f64 {
    format!("1e{e}").parse().unwrap_or(f64::NAN)
}

/// A gap tick label: 0.1%, 1%, 20%, 1000%.
pub(crate) fn gap_label(g: f64) -> String {
    format!("{}%", crate::format::axis_label(format!("{:.3e}", g * 100.0).parse().unwrap_or(f64::NAN)))
}

/// Per method shown beside `config` (not `optimal`, the yardstick): each
/// start's (x, y, gap), the gap +∞ when no seed reached the goal.
pub(crate) fn start_gaps(ctx: &Ctx, config: &str) -> Vec<(Method, Vec<(f64, f64, f64)>)> {
    let (methods, lines) = ctx.table(config);
    methods
        .iter()
        .enumerate()
        .filter(|(_, m)| **m != Method::optimum())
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

/// The ECDF of the gap per method (see the module doc), on a [`LogGap`] axis.
pub(crate) fn cdf_plot(ctx: &Ctx, config: &str) -> Result<String, String> {
    let series = start_gaps(ctx, config);
    let mut meta = String::from("method,gap,fraction\n");
    let mut curves: Vec<(Method, Vec<(f64, f64)>)> = Vec::new();
    for (m, pts) in &series {
        let n = pts.len() as f64;
        let mut g: Vec<f64> = pts.iter().map(|p| p.2).filter(|g| g.is_finite()).collect();
        g.sort_by(f64::total_cmp);
        let steps: Vec<(f64, f64)> = g.iter().enumerate().map(|(i, x)| (*x, (i + 1) as f64 / n)).collect();
        for (x, f) in &steps {
            let _ = writeln!(meta, "{},{x},{f}", m.name());
        }
        curves.push((*m, steps));
    }
    let scale = LogGap::new(curves.iter().flat_map(|c| c.1.iter().map(|p| p.0))).ok_or_else(no_gap)?;
    let (x0, x1) = (scale.u(scale.lo), scale.u(scale.hi));
    let (w, h) = (820u32, 460u32);
    render((w, h), |root| {
        let title = format!("Optimality gap over {} starts, {config} (empirical CDF; {})", series.first().map_or(0, |s| s.1.len()), ctx.objective().short());
        let left = titled_area(root, &title, 34, 160, 12)?;
        let mut chart = ChartBuilder::on(&left)
            .margin(12)
            .margin_right(24)
            .x_label_area_size(42)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, 0.0..1.02)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .x_desc(scale.desc())
            .y_desc("share of starts with gap ≤ x")
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(err)?;
        log_ticks(root, &mut chart, &scale, 0.0..1.02)?;
        for (m, steps) in &curves {
            let mut line = vec![(x0, 0.0)];
            let mut prev = 0.0;
            for &(x, f) in steps {
                line.push((scale.u(x), prev));
                line.push((scale.u(x), f));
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

/// The x ticks of a [`LogGap`] axis: a light grid line at each tick and its
/// label centred under a tick mark below the chart (the floor's label reads
/// "≤" when gaps were clamped to it).
fn log_ticks(root: &DrawingArea<SVGBackend, plotters::coord::Shift>, chart: &mut Chart, scale: &LogGap, y: std::ops::Range<f64>) -> Result<(), String> {
    let font = ("sans-serif", 14).into_font().color(&BLACK).pos(Pos::new(HPos::Center, VPos::Top));
    for t in scale.ticks() {
        let u = scale.u(t);
        let major = (u - u.round()).abs() < 1e-9;
        let grid = if major { RGBColor(200, 200, 200) } else { RGBColor(235, 235, 235) };
        chart.draw_series(std::iter::once(PathElement::new(vec![(u, y.start), (u, y.end)], grid.stroke_width(1)))).map_err(err)?;
        let (px, py) = chart.backend_coord(&(u, y.start));
        root.draw(&PathElement::new(vec![(px, py), (px, py + 5)], BLACK.stroke_width(1))).map_err(err)?;
        let label = if t == scale.lo && scale.clamps { format!("≤{}", gap_label(t)) } else { gap_label(t) };
        root.draw(&Text::new(label, (px, py + 8), font.clone())).map_err(err)?;
    }
    Ok(())
}

/// The start points coloured by gap, one panel per method (see the module doc).
pub(crate) fn map_plot(ctx: &Ctx, ws: &Workspace, config: &str) -> Result<String, String> {
    let series = start_gaps(ctx, config);
    let all: Vec<f64> = series.iter().flat_map(|s| s.1.iter().map(|p| p.2)).filter(|g| g.is_finite()).collect();
    if all.is_empty() {
        return Err(no_gap());
    }
    let scale = LogGap::new(all.iter().copied()).ok_or_else(no_gap)?;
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
                    let c = rgb(colormap(scale.t(p.2)));
                    chart.draw_series(std::iter::once(Circle::new((p.0, p.1), 4, c.filled()))).map_err(err)?;
                } else {
                    chart.draw_series(std::iter::once(Circle::new((p.0, p.1), 4, BLACK.stroke_width(1)))).map_err(err)?;
                }
            }
        }
        // One swatch a decade (and at 2 and 5 on a short axis), highest first.
        let mut entries: Vec<(Swatch, String)> = scale
            .ticks()
            .into_iter()
            .rev()
            .map(|t| {
                let label = if t == scale.lo && scale.clamps { format!("≤ {}", gap_label(t)) } else { gap_label(t) };
                (Swatch::Fill { color: colormap(scale.t(t)) }, label)
            })
            .collect();
        entries.push((Swatch::Fill { color: (255, 255, 255) }, "hollow: not reached".into()));
        let title = format!("Gap (log scale; {})", ctx.objective().short());
        Ok(format!("<metadata class=\"values\">\n{meta}</metadata>\n{}", legend_svg((pw * n + 8, layout.title_h + layout.margin), &title, &entries)))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_floor_is_the_fast_marching_error_rounded_up_to_a_decade() {
        // The U-room's numbers: most negative gap -0.043%, largest +786%.
        let s = LogGap::new([-4.272e-4, 0.02, 7.859, f64::INFINITY]).unwrap();
        assert_eq!((s.lo, s.hi, s.clamps), (1e-3, 10.0, true));
        assert_eq!(s.u(-4.272e-4), s.u(1e-3), "negative gaps are drawn at the floor");
        assert_eq!(s.desc(), "gap = cost / J* - 1, log scale; gaps < 0.1% (J*'s error) drawn at 0.1%");
        // No negative gap: the floor is 0.01%, or the decade below the smallest gap when higher.
        let s = LogGap::new([0.05, 0.3]).unwrap();
        assert_eq!((s.lo, s.hi, s.clamps), (0.01, 1.0, false));
        assert!(!s.desc().contains("drawn at"));
        let s = LogGap::new([1e-7, 0.3]).unwrap();
        assert_eq!((s.lo, s.clamps), (1e-4, true));
        assert!(LogGap::new([f64::NAN, f64::INFINITY]).is_none());
    }

    #[test]
    fn ticks_are_decades_labelled_as_written_and_positions_are_logarithmic() {
        let s = LogGap::new([-4.272e-4, 7.859]).unwrap();
        let labels: Vec<String> = s.ticks().into_iter().map(gap_label).collect();
        assert_eq!(labels, ["0.1%", "1%", "10%", "100%", "1000%"]);
        // A short axis gets 2 and 5 between its decades.
        let labels: Vec<String> = LogGap::new([0.05, 0.3]).unwrap().ticks().into_iter().map(gap_label).collect();
        assert_eq!(labels, ["1%", "2%", "5%", "10%", "20%", "50%", "100%"]);
        // t runs 0 to 1 from floor to top, equal steps per decade.
        assert_eq!((s.t(s.lo), s.t(s.hi)), (0.0, 1.0));
        assert!((s.t(0.01) - 0.25).abs() < 1e-12 && (s.t(0.1) - 0.5).abs() < 1e-12);
        assert!(s.t(0.03) < s.t(0.04));
    }
}
