//! SVG plots of a sweep (the thesis's figures and more), drawn with
//! plotters' SVG backend only: text is written as SVG `<text>` elements, so
//! no font file is needed to make them (a viewer picks a sans-serif font).
//!
//! Files in DIR/plots, all from DIR alone:
//! - `trajectories_<config>.svg`: the workspace to scale, obstacles, goal,
//!   and each method's path from each start (lowest seed; thesis Fig. 5.2);
//! - `value_<config>.svg`: heat map of the trained V(p) - V(p0) with the
//!   direction of u (Fig. 5.1);
//! - `rrt_tree_<config>_<start>.svg`: the RRT* tree and its path (Fig. 5.3);
//! - `anytime_<config>_<start>.svg`: RRT*'s best cost against wall time, and
//!   each HAPF method's (plan_s, cost) as a marked point;
//! - `sweep_<axis>.svg`: median cost with a 95% bootstrap CI of the median
//!   against each swept axis, per method (only for axes with > 1 value);
//! - `map_<workspace>.svg`: the workspace and its image under the harmonic
//!   map q in the unit disk, with a grid pushed through q.
//!
//! Workspace plots have equal aspect (the data ranges are padded so that a
//! metre is the same number of pixels on both axes) and axes in metres.
//! Legends are drawn as an SVG group `<g class="legend">` beside the chart,
//! so that they never cover a path. Method colours are [`method_color`].

use crate::output::{read_anytime, read_trajectory, read_value, trajectory_path, value_path};
use crate::report::{axis_value, swept_axes, SweptAxis};
use crate::stats::{bootstrap_ci, median};
use crate::summary::{problem_key, succeeded};
use hapf_proto::job::{Method, RunRow};
use hapf_proto::workspace::{Obstacle, Workspace};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::ops::Range;
use std::path::Path;

/// One plot file and whether it was drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotOutcome {
    /// File name inside DIR/plots.
    pub file: String,
    /// Why it was not drawn, if it was not.
    pub error: Option<String>,
}

/// The colour of a method's paths and points, as (r, g, b).
pub fn method_color(m: Method) -> (u8, u8, u8) {
    match m {
        Method::Harmonic => (31, 119, 180),
        Method::Offline => (255, 127, 14),
        Method::Online => (44, 160, 44),
        Method::RrtStar => (214, 39, 40),
        Method::Optimal => (148, 103, 189),
    }
}

/// The colour the free space is filled with (tests find the workspace by it).
pub const FREE_SPACE: (u8, u8, u8) = (250, 250, 242);
const OBSTACLE: RGBColor = RGBColor(150, 150, 150);

fn rgb(c: (u8, u8, u8)) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

fn hex(c: (u8, u8, u8)) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// Dash pattern of a method's path: (dash, gap) in pixels, None for solid.
fn method_dash(m: Method) -> Option<(u32, u32)> {
    match m {
        Method::Harmonic => Some((3, 3)),
        Method::Offline => Some((9, 5)),
        _ => None,
    }
}

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Axis descriptions of workspace plots.
const METRES: (&str, &str) = ("x [m]", "y [m]");

type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Pixel layout of a workspace figure: title band, chart (with its axis
/// label areas) and a legend column on the right.
#[derive(Debug, Clone, Copy)]
struct Layout {
    title_h: u32,
    margin: u32,
    x_label: u32,
    y_label: u32,
    plot_w: u32,
    plot_h: u32,
    legend_w: u32,
}

impl Layout {
    fn chart_w(&self) -> u32 {
        self.plot_w + 2 * self.margin + self.y_label
    }
    fn size(&self) -> (u32, u32) {
        (self.chart_w() + self.legend_w, self.title_h + self.plot_h + 2 * self.margin + self.x_label)
    }
    /// Where the legend group starts, in pixels.
    fn legend_origin(&self) -> (u32, u32) {
        (self.chart_w() + 8, self.title_h + self.margin)
    }
}

/// A layout whose plot area has the aspect of `bbox`, and the data ranges
/// padded (5%) and widened on one axis so that x and y share one scale.
fn equal_aspect(bbox: [f64; 4], legend_w: u32) -> (Layout, Range<f64>, Range<f64>) {
    let pad = 0.05 * (bbox[2] - bbox[0]).max(bbox[3] - bbox[1]);
    let (mut x, mut y) = ((bbox[0] - pad)..(bbox[2] + pad), (bbox[1] - pad)..(bbox[3] + pad));
    let plot_w = 560u32;
    let aspect = ((y.end - y.start) / (x.end - x.start)).clamp(0.4, 1.6);
    let plot_h = (plot_w as f64 * aspect).round() as u32;
    let want = plot_h as f64 / plot_w as f64;
    let (dx, dy) = (x.end - x.start, y.end - y.start);
    if dy / dx < want {
        let grow = (want * dx - dy) / 2.0;
        y = (y.start - grow)..(y.end + grow);
    } else {
        let grow = (dy / want - dx) / 2.0;
        x = (x.start - grow)..(x.end + grow);
    }
    (Layout { title_h: 40, margin: 12, x_label: 42, y_label: 54, plot_w, plot_h, legend_w }, x, y)
}

/// A legend entry: what it looks like and what it says.
enum Swatch {
    Line { color: (u8, u8, u8), dash: Option<(u32, u32)>, width: u32 },
    Marker { color: (u8, u8, u8) },
    Fill { color: (u8, u8, u8) },
    /// A circle with a cross: the goal.
    Goal,
}

/// The legend as an SVG group, appended to the figure after plotters has
/// drawn it. Tests skip `<g class="legend">` when checking data positions.
fn legend_svg(origin: (u32, u32), title: &str, entries: &[(Swatch, String)]) -> String {
    let (x, mut y) = (origin.0 as i64, origin.1 as i64 + 4);
    let mut s = String::from("<g class=\"legend\">\n");
    if !title.is_empty() {
        let _ = writeln!(s, "<text x=\"{x}\" y=\"{}\" font-family=\"sans-serif\" font-size=\"13\" font-weight=\"bold\">{}</text>", y + 10, xml_escape(title));
        y += 22;
    }
    for (sw, label) in entries {
        match sw {
            Swatch::Line { color, dash, width } => {
                let d = dash.map(|(a, b)| format!(" stroke-dasharray=\"{a},{b}\"")).unwrap_or_default();
                let _ = writeln!(s, "<line x1=\"{x}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"{}\" stroke-width=\"{width}\"{d}/>", x + 30, hex(*color));
            }
            Swatch::Marker { color } => {
                let _ = writeln!(s, "<circle cx=\"{}\" cy=\"{y}\" r=\"4\" fill=\"{}\"/>", x + 15, hex(*color));
            }
            Swatch::Goal => {
                let (cx, r) = (x + 15, 6);
                let _ = writeln!(s, "<circle cx=\"{cx}\" cy=\"{y}\" r=\"{r}\" fill=\"none\" stroke=\"#000000\" stroke-width=\"2\"/>");
                let _ = writeln!(s, "<path d=\"M{} {} L{} {} M{} {} L{} {}\" stroke=\"#000000\" stroke-width=\"2\"/>", cx - 3, y - 3, cx + 3, y + 3, cx - 3, y + 3, cx + 3, y - 3);
            }
            Swatch::Fill { color } => {
                let _ = writeln!(s, "<rect x=\"{x}\" y=\"{}\" width=\"30\" height=\"12\" fill=\"{}\" stroke=\"#000000\" stroke-width=\"0.5\"/>", y - 6, hex(*color));
            }
        }
        let _ = writeln!(s, "<text x=\"{}\" y=\"{}\" font-family=\"sans-serif\" font-size=\"12\">{}</text>", x + 38, y + 4, xml_escape(label));
        y += 20;
    }
    s.push_str("</g>\n");
    s
}

fn xml_escape(t: &str) -> String {
    t.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// Renders a figure of `size` with `draw`, then inserts `extra` (raw SVG)
/// before the closing tag.
fn render(size: (u32, u32), draw: impl FnOnce(&DrawingArea<SVGBackend, plotters::coord::Shift>) -> Result<String, String>) -> Result<String, String> {
    let mut buf = String::new();
    let extra;
    {
        let root = SVGBackend::with_string(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        extra = draw(&root)?;
        root.present().map_err(err)?;
    }
    match buf.rfind("</svg>") {
        Some(i) => buf.insert_str(i, &extra),
        None => return Err("plotters wrote no closing </svg>".into()),
    }
    Ok(buf)
}

/// Draws `title` in a strip `title_h` high across the top of `root` and
/// returns the area below it, less `legend_w` on the right for the legend.
fn titled_area<'b>(
    root: &DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    title: &str,
    title_h: u32,
    legend_w: u32,
    left_margin: i32,
) -> Result<DrawingArea<SVGBackend<'b>, plotters::coord::Shift>, String> {
    let (top, rest) = root.split_vertically(title_h);
    top.draw_text(title, &("sans-serif", 21).into_font().color(&BLACK), (left_margin, 9)).map_err(err)?;
    let w = rest.dim_in_pixel().0;
    Ok(rest.split_horizontally(w.saturating_sub(legend_w)).0)
}

/// A titled chart in metres on the left part of `root`, per `layout`.
fn workspace_chart<'a, 'b>(
    root: &'a DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    layout: &Layout,
    x: Range<f64>,
    y: Range<f64>,
    title: &str,
    desc: (&str, &str),
) -> Result<Chart<'a, 'b>, String> {
    let left = titled_area(root, title, layout.title_h, layout.legend_w, layout.margin as i32)?;
    let mut chart = ChartBuilder::on(&left)
        .margin(layout.margin)
        .x_label_area_size(layout.x_label)
        .y_label_area_size(layout.y_label)
        .build_cartesian_2d(x, y)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(desc.0)
        .y_desc(desc.1)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()
        .map_err(err)?;
    Ok(chart)
}

/// Points of an obstacle's outline (a disk as a 96-gon), in metres.
fn outline(o: &Obstacle) -> Vec<(f64, f64)> {
    match o {
        Obstacle::Disk { center, radius } => (0..96)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 96.0;
                (center[0] + radius * t.cos(), center[1] + radius * t.sin())
            })
            .collect(),
        Obstacle::Polygon { vertices } => vertices.iter().map(|p| (p[0], p[1])).collect(),
    }
}

fn closed(mut v: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    if let Some(&f) = v.first() {
        v.push(f);
    }
    v
}

/// The free space (filled [`FREE_SPACE`]), the obstacles (grey), the outer
/// boundary (black) and, if given, the goal (a black cross in a circle).
fn draw_workspace(chart: &mut Chart, ws: &Workspace, goal: Option<(f64, f64)>) -> Result<(), String> {
    let boundary: Vec<(f64, f64)> = ws.boundary.iter().map(|p| (p[0], p[1])).collect();
    chart.draw_series(std::iter::once(Polygon::new(boundary.clone(), rgb(FREE_SPACE).filled()))).map_err(err)?;
    for o in &ws.obstacles {
        chart.draw_series(std::iter::once(Polygon::new(outline(o), OBSTACLE.filled()))).map_err(err)?;
        chart.draw_series(std::iter::once(PathElement::new(closed(outline(o)), BLACK.stroke_width(1)))).map_err(err)?;
    }
    chart.draw_series(std::iter::once(PathElement::new(closed(boundary), BLACK.stroke_width(2)))).map_err(err)?;
    if let Some(g) = goal {
        chart.draw_series(std::iter::once(Circle::new(g, 7, BLACK.stroke_width(2)))).map_err(err)?;
        chart.draw_series(std::iter::once(Cross::new(g, 4, BLACK.stroke_width(2)))).map_err(err)?;
    }
    Ok(())
}

/// A path in a method's style; RRT* paths also get a dot at every vertex
/// (the thesis's star points).
fn draw_path(chart: &mut Chart, m: Method, pts: &[(f64, f64)]) -> Result<(), String> {
    let style = rgb(method_color(m)).stroke_width(2);
    match method_dash(m) {
        Some((a, b)) => {
            chart.draw_series(DashedLineSeries::new(pts.iter().copied(), a, b, style)).map_err(err)?;
        }
        None => {
            chart.draw_series(LineSeries::new(pts.iter().copied(), style)).map_err(err)?;
        }
    }
    if m == Method::RrtStar {
        chart.draw_series(pts.iter().map(|p| Circle::new(*p, 2, rgb(method_color(m)).filled()))).map_err(err)?;
    }
    Ok(())
}

fn method_swatch(m: Method) -> Swatch {
    Swatch::Line { color: method_color(m), dash: method_dash(m), width: 2 }
}

/// The row of `method` in `config` from `start` with the lowest seed.
fn first_row<'a>(rows: &'a [RunRow], config: &str, method: Method, start: usize) -> Option<&'a RunRow> {
    rows.iter().filter(|r| r.config == config && r.method == method && r.start_index == start).min_by_key(|r| r.seed)
}

/// The baseline row (rrt_star or optimal) solving the same problem as
/// `like`, same seed when there is one, else the lowest seed.
fn baseline_row<'a>(rows: &'a [RunRow], like: &RunRow, method: Method) -> Option<&'a RunRow> {
    let same: Vec<&RunRow> = rows.iter().filter(|r| r.method == method && problem_key(r) == problem_key(like)).collect();
    same.iter().find(|r| r.seed == like.seed).or_else(|| same.iter().min_by_key(|r| r.seed)).copied()
}

fn read_points(dir: &Path, r: &RunRow) -> Option<Vec<(f64, f64)>> {
    let t = read_trajectory(&trajectory_path(dir, &r.job, r.method, r.start_index), r.method, r.start_index).ok()?;
    let pts: Vec<(f64, f64)> = t.points.iter().filter(|p| p[1].is_finite() && p[2].is_finite()).map(|p| (p[1], p[2])).collect();
    (!pts.is_empty()).then_some(pts)
}

/// The configurations figures are made for, with the starts and methods in each.
fn figure_configs(rows: &[RunRow]) -> Vec<(String, Vec<usize>, Vec<Method>)> {
    let hapf = rows.iter().any(|r| r.method.is_hapf());
    let mut configs: Vec<String> = rows.iter().filter(|r| r.method.is_hapf() || !hapf).map(|r| r.config.clone()).collect();
    configs.sort();
    configs.dedup();
    configs
        .into_iter()
        .map(|c| {
            let mine: Vec<&RunRow> = rows.iter().filter(|r| r.config == c).collect();
            let mut starts: Vec<usize> = mine.iter().map(|r| r.start_index).collect();
            starts.sort();
            starts.dedup();
            let mut methods: Vec<Method> = mine.iter().map(|r| r.method).collect();
            for m in [Method::RrtStar, Method::Optimal] {
                if mine.iter().any(|r| baseline_row(rows, r, m).is_some()) {
                    methods.push(m);
                }
            }
            methods.sort();
            methods.dedup();
            (c, starts, methods)
        })
        .collect()
}

/// Every path of one configuration (thesis Fig. 5.2).
fn trajectories(dir: &Path, rows: &[RunRow], ws: &Workspace, config: &str, starts: &[usize], methods: &[Method]) -> Result<String, String> {
    let mut paths: Vec<(Method, Vec<(f64, f64)>)> = Vec::new();
    let mut starts_xy = Vec::new();
    let mut goal = None;
    for &s in starts {
        let anchor = methods.iter().find_map(|m| first_row(rows, config, *m, s));
        let Some(anchor) = anchor else { continue };
        goal = Some((anchor.goal_x, anchor.goal_y));
        starts_xy.push((s, (anchor.start_x, anchor.start_y)));
        for &m in methods {
            let r = if m.is_hapf() || anchor.method == m { first_row(rows, config, m, s) } else { baseline_row(rows, anchor, m) };
            if let Some(p) = r.and_then(|r| read_points(dir, r)) {
                paths.push((m, p));
            }
        }
    }
    let (layout, x, y) = equal_aspect(ws.bbox(), 190);
    let seed = rows.iter().filter(|r| r.config == config).map(|r| r.seed).min().unwrap_or(0);
    let title = format!("Paths, {config} (seed {seed})");
    render(layout.size(), |root| {
        let mut chart = workspace_chart(root, &layout, x, y, &title, METRES)?;
        draw_workspace(&mut chart, ws, goal)?;
        for (m, p) in &paths {
            draw_path(&mut chart, *m, p)?;
        }
        for (s, p) in &starts_xy {
            chart.draw_series(std::iter::once(Circle::new(*p, 5, BLACK.filled()))).map_err(err)?;
            chart
                .draw_series(std::iter::once(EmptyElement::at(*p) + Text::new(format!("{}", s + 1), (7, -20), ("sans-serif", 18).into_font())))
                .map_err(err)?;
        }
        let mut entries: Vec<(Swatch, String)> = methods
            .iter()
            .filter(|m| paths.iter().any(|p| p.0 == **m))
            .map(|m| (method_swatch(*m), m.name().to_string()))
            .collect();
        entries.push((Swatch::Marker { color: (0, 0, 0) }, "start (number)".into()));
        if let Some(g) = goal {
            entries.push((Swatch::Goal, format!("goal ({}, {})", crate::report::sig4(g.0), crate::report::sig4(g.1))));
        }
        entries.push((Swatch::Fill { color: (150, 150, 150) }, "obstacle".into()));
        Ok(legend_svg(layout.legend_origin(), "Method", &entries))
    })
}

/// A viridis-like colour map on [0, 1].
fn colormap(t: f64) -> (u8, u8, u8) {
    const STOPS: [(f64, f64, f64); 5] =
        [(68.0, 1.0, 84.0), (59.0, 82.0, 139.0), (33.0, 145.0, 140.0), (94.0, 201.0, 98.0), (253.0, 231.0, 37.0)];
    let t = t.clamp(0.0, 1.0) * 4.0;
    let i = (t.floor() as usize).min(3);
    let f = t - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: f64, q: f64| (p + f * (q - p)).round() as u8;
    (mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The trained V(p) - V(p0) as a heat map with the direction of u (Fig. 5.1).
fn value_plot(dir: &Path, rows: &[RunRow], ws: &Workspace, config: &str) -> Option<Result<String, String>> {
    let seed = rows.iter().filter(|r| r.config == config && r.method == Method::Offline).map(|r| r.seed).min()?;
    let v = read_value(&value_path(dir, config, seed)).ok()?;
    let goal = rows.iter().find(|r| r.config == config).map(|r| (r.goal_x, r.goal_y));
    let finite: Vec<f64> = v.value.iter().copied().filter(|x| x.is_finite()).collect();
    // The trained V grows steeply in a thin ring along the outer boundary;
    // a scale up to the 90th percentile keeps the interior readable (values
    // above it take the top colour, and the legend says so).
    let (lo, hi) = (crate::stats::quantile(&finite, 0.02), crate::stats::quantile(&finite, 0.90));
    let (layout, x, y) = equal_aspect(ws.bbox(), 190);
    let bb = ws.bbox();
    let title = format!("Trained value V(p) - V(p0) and direction of u, {config} (seed {seed})");
    Some(render(layout.size(), |root| {
        let mut chart = workspace_chart(root, &layout, x, y, &title, METRES)?;
        draw_workspace(&mut chart, ws, None)?;
        let (nx, ny) = (v.nx.max(2), v.ny.max(2));
        let dx = (v.bbox[2] - v.bbox[0]) / (nx - 1) as f64;
        let dy = (v.bbox[3] - v.bbox[1]) / (ny - 1) as f64;
        let at = |i: usize, j: usize| (v.bbox[0] + dx * i as f64, v.bbox[1] + dy * j as f64);
        let cells = (0..v.ny).flat_map(|j| (0..v.nx).map(move |i| (i, j))).filter_map(|(i, j)| {
            let val = *v.value.get(j * v.nx + i)?;
            val.is_finite().then(|| {
                let (cx, cy) = at(i, j);
                let c = colormap((val - lo) / (hi - lo).max(1e-300));
                // Cells are centred on the nodes; clip them to the workspace's box.
                let (x0, x1) = ((cx - dx / 2.0).max(bb[0]), (cx + dx / 2.0).min(bb[2]));
                let (y0, y1) = ((cy - dy / 2.0).max(bb[1]), (cy + dy / 2.0).min(bb[3]));
                Rectangle::new([(x0, y0), (x1, y1)], rgb(c).filled())
            })
        });
        chart.draw_series(cells).map_err(err)?;
        for o in &ws.obstacles {
            chart.draw_series(std::iter::once(Polygon::new(outline(o), OBSTACLE.filled()))).map_err(err)?;
        }
        // About 22 arrows across, each of fixed length: the direction of u.
        let step = (v.nx / 22).max(1);
        let len = 0.8 * dx * step as f64;
        for j in (step / 2..v.ny).step_by(step) {
            for i in (step / 2..v.nx).step_by(step) {
                let (Some(val), Some(u)) = (v.value.get(j * v.nx + i), v.velocity.get(j * v.nx + i)) else { continue };
                let n = (u[0] * u[0] + u[1] * u[1]).sqrt();
                if !val.is_finite() || !(n > 0.0) {
                    continue;
                }
                let (px, py) = at(i, j);
                let (ex, ey) = (u[0] / n * len, u[1] / n * len);
                let tip = (px + ex / 2.0, py + ey / 2.0);
                let tail = (px - ex / 2.0, py - ey / 2.0);
                let head = |s: f64| (tip.0 - 0.35 * (ex * 0.87 - s * ey * 0.5), tip.1 - 0.35 * (ey * 0.87 + s * ex * 0.5));
                let style = WHITE.stroke_width(1);
                chart.draw_series(std::iter::once(PathElement::new(vec![tail, tip], style))).map_err(err)?;
                chart.draw_series(std::iter::once(PathElement::new(vec![head(1.0), tip, head(-1.0)], style))).map_err(err)?;
            }
        }
        if let Some(g) = goal {
            chart.draw_series(std::iter::once(Circle::new(g, 7, RED.stroke_width(2)))).map_err(err)?;
        }
        let entries = vec![
            (Swatch::Fill { color: colormap(1.0) }, format!("V ≥ {}", crate::report::sig4(hi))),
            (Swatch::Fill { color: colormap(0.5) }, crate::report::sig4(0.5 * (lo + hi))),
            (Swatch::Fill { color: colormap(0.0) }, format!("V ≤ {}", crate::report::sig4(lo))),
            (Swatch::Line { color: (255, 255, 255), dash: None, width: 1 }, "direction of u".into()),
            (Swatch::Fill { color: (150, 150, 150) }, "obstacle".into()),
        ];
        Ok(legend_svg(layout.legend_origin(), "V(p) - V(p0)", &entries))
    }))
}

/// The RRT* tree and its path from one start (Fig. 5.3).
fn tree_plot(dir: &Path, ws: &Workspace, rrt: &RunRow) -> Option<Result<String, String>> {
    let a = read_anytime(dir, &rrt.job, rrt.start_index).ok()?;
    let path = read_points(dir, rrt);
    let (layout, x, y) = equal_aspect(ws.bbox(), 170);
    let title = format!("RRT* tree, {}, start {} (seed {})", rrt.config, rrt.start_index + 1, rrt.seed);
    Some(render(layout.size(), |root| {
        let mut chart = workspace_chart(root, &layout, x, y, &title, METRES)?;
        draw_workspace(&mut chart, ws, Some((rrt.goal_x, rrt.goal_y)))?;
        let edge = RGBColor(120, 140, 200).stroke_width(1);
        chart.draw_series(a.tree.iter().map(|[p, q]| PathElement::new(vec![(p[0], p[1]), (q[0], q[1])], edge))).map_err(err)?;
        if let Some(p) = &path {
            draw_path(&mut chart, Method::RrtStar, p)?;
        }
        chart.draw_series(std::iter::once(Circle::new((rrt.start_x, rrt.start_y), 5, BLACK.filled()))).map_err(err)?;
        let entries = vec![
            (Swatch::Line { color: (120, 140, 200), dash: None, width: 1 }, format!("tree ({} edges)", a.tree.len())),
            (method_swatch(Method::RrtStar), "best path".into()),
            (Swatch::Marker { color: (0, 0, 0) }, "start".into()),
        ];
        Ok(legend_svg(layout.legend_origin(), "RRT*", &entries))
    }))
}

/// RRT*'s best cost against wall time, with each HAPF method's (plan_s, cost).
fn anytime_plot(dir: &Path, rrt: &RunRow, hapf: &[&RunRow], optimal: Option<&RunRow>, config: &str) -> Option<Result<String, String>> {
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
    let title = format!("Anytime RRT* vs HAPF, {config}, start {} (seed {})", rrt.start_index + 1, rrt.seed);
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
            .y_desc("cost J_path")
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(err)?;
        let red = rgb(method_color(Method::RrtStar));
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
            let s = rgb(method_color(Method::Optimal)).stroke_width(1);
            chart.draw_series(DashedLineSeries::new(vec![(t0, c), (t1, c)], 6, 4, s)).map_err(err)?;
        }
        for (m, t, c) in &marks {
            let col = rgb(method_color(*m));
            chart.draw_series(DashedLineSeries::new(vec![(t0, *c), (t1, *c)], 2, 4, col.stroke_width(1))).map_err(err)?;
            chart.draw_series(std::iter::once(Circle::new((*t, *c), 6, col.filled()))).map_err(err)?;
        }
        let mut entries = vec![(method_swatch(Method::RrtStar), "RRT* best cost".to_string())];
        for (m, _, _) in &marks {
            entries.push((Swatch::Marker { color: method_color(*m) }, format!("{} (plan_s, cost)", m.name())));
        }
        if opt.is_some() {
            entries.push((Swatch::Line { color: method_color(Method::Optimal), dash: Some((6, 4)), width: 1 }, "optimal cost".into()));
        }
        Ok(legend_svg((w - 182, 46), "", &entries))
    }))
}

/// An axis value as a label: integers without decimals, else 4 significant digits.
pub fn axis_label(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{v}")
    } else {
        crate::report::sig4(v)
    }
}

/// Median cost and a 95% bootstrap CI of the median against one swept axis.
fn sweep_plot(rows: &[RunRow], axis: &SweptAxis) -> Result<String, String> {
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

/// The workspace with a grid, and the grid's image under q in the unit disk.
fn map_plot(ws: &Workspace) -> Result<String, String> {
    use hapf_worker::map::harmonic_map::HarmonicMap;
    use nalgebra::Vector2;
    let params = hapf_proto::job::MapParams { boundary_panels: 800 };
    let map = HarmonicMap::build(ws, &params).map_err(|e| e.to_string())?;
    let b = ws.bbox();
    let lines = 16;
    let mut grid: Vec<(bool, Vec<(f64, f64)>)> = Vec::new();
    for k in 1..lines {
        for vertical in [true, false] {
            let f = k as f64 / lines as f64;
            let mut run = Vec::new();
            // The SVG backend rounds to whole pixels, so steps of a pixel
            // or two would show as jitter: 60 samples a line is smooth.
            for s in 0..=60 {
                let g = s as f64 / 60.0;
                let p = if vertical {
                    [b[0] + f * (b[2] - b[0]), b[1] + g * (b[3] - b[1])]
                } else {
                    [b[0] + g * (b[2] - b[0]), b[1] + f * (b[3] - b[1])]
                };
                if ws.clearance(p) > 1e-3 {
                    run.push((p[0], p[1]));
                } else if run.len() > 1 {
                    grid.push((vertical, std::mem::take(&mut run)));
                } else {
                    run.clear();
                }
            }
            if run.len() > 1 {
                grid.push((vertical, run));
            }
        }
    }
    let images: Vec<_> = grid
        .iter()
        .map(|(v, run)| (*v, run.iter().map(|p| map.q(Vector2::new(p.0, p.1))).map(|q| (q[0], q[1])).collect::<Vec<_>>()))
        .collect();
    let punctures: Vec<(f64, f64)> = map.punctures().iter().map(|q| (q[0], q[1])).collect();
    let (layout, x, y) = equal_aspect(b, 0);
    let disk = [-1.0, -1.0, 1.0, 1.0];
    let (layout2, x2, y2) = equal_aspect(disk, 210);
    let (w1, h1) = layout.size();
    let (w2, h2) = layout2.size();
    let colors = [(31u8, 119u8, 180u8), (214u8, 39u8, 40u8)];
    render((w1 + w2, h1.max(h2)), |root| {
        let (a, bb) = root.split_horizontally(w1);
        let mut c1 = workspace_chart(&a, &layout, x, y, &format!("Workspace {} and a grid", ws.name), METRES)?;
        draw_workspace(&mut c1, ws, None)?;
        for (v, run) in &grid {
            c1.draw_series(LineSeries::new(run.iter().copied(), rgb(colors[usize::from(*v)]).stroke_width(1))).map_err(err)?;
        }
        let mut c2 = workspace_chart(&bb, &layout2, x2, y2, "Its image under q in the unit disk", ("q1", "q2"))?;
        let circle: Vec<(f64, f64)> = (0..=200).map(|k| k as f64 / 200.0 * std::f64::consts::TAU).map(|t| (t.cos(), t.sin())).collect();
        c2.draw_series(std::iter::once(Polygon::new(circle.clone(), rgb(FREE_SPACE).filled()))).map_err(err)?;
        c2.draw_series(std::iter::once(PathElement::new(circle, BLACK.stroke_width(2)))).map_err(err)?;
        for (v, run) in &images {
            c2.draw_series(LineSeries::new(run.iter().copied(), rgb(colors[usize::from(*v)]).stroke_width(1))).map_err(err)?;
        }
        c2.draw_series(punctures.iter().map(|p| Circle::new(*p, 4, BLACK.filled()))).map_err(err)?;
        let o = layout2.legend_origin();
        let entries = vec![
            (Swatch::Line { color: colors[1], dash: None, width: 1 }, "x = const".into()),
            (Swatch::Line { color: colors[0], dash: None, width: 1 }, "y = const".into()),
            (Swatch::Marker { color: (0, 0, 0) }, "punctures q(obstacle)".into()),
        ];
        Ok(legend_svg((o.0 + w1, o.1), "Grid lines", &entries))
    })
}

/// Writes every plot into DIR/plots and says which were drawn. Without a
/// workspace only the anytime and sweep plots can be drawn.
pub fn write_plots(dir: &Path, rows: &[RunRow], ws: Option<&Workspace>) -> Vec<PlotOutcome> {
    let mut out = Vec::new();
    let mut save = |file: String, svg: Result<String, String>| {
        let error = svg.and_then(|s| crate::output::write_atomic(&dir.join("plots").join(&file), s.as_bytes()).map_err(err)).err();
        out.push(PlotOutcome { file, error });
    };
    for (config, starts, methods) in figure_configs(rows) {
        if let Some(ws) = ws {
            save(format!("trajectories_{config}.svg"), trajectories(dir, rows, ws, &config, &starts, &methods));
            if let Some(svg) = value_plot(dir, rows, ws, &config) {
                save(format!("value_{config}.svg"), svg);
            }
        }
        for &s in &starts {
            let anchor = methods.iter().find_map(|m| first_row(rows, &config, *m, s));
            let Some(anchor) = anchor else { continue };
            let Some(rrt) = baseline_row(rows, anchor, Method::RrtStar) else { continue };
            let hapf: Vec<&RunRow> =
                methods.iter().filter(|m| m.is_hapf()).filter_map(|m| first_row(rows, &config, *m, s)).collect();
            let optimal = baseline_row(rows, anchor, Method::Optimal);
            if let Some(svg) = anytime_plot(dir, rrt, &hapf, optimal, &config) {
                save(format!("anytime_{config}_{s}.svg"), svg);
            }
        }
    }
    // One tree figure per RRT* configuration and start (lowest seed).
    if let Some(ws) = ws {
        let mut keys: Vec<(String, usize)> =
            rows.iter().filter(|r| r.method == Method::RrtStar).map(|r| (r.config.clone(), r.start_index)).collect();
        keys.sort();
        keys.dedup();
        for (config, s) in keys {
            if let Some(svg) = first_row(rows, &config, Method::RrtStar, s).and_then(|r| tree_plot(dir, ws, r)) {
                save(format!("rrt_tree_{config}_{s}.svg"), svg);
            }
        }
    }
    for axis in swept_axes(rows) {
        save(format!("sweep_{}.svg", axis.name), sweep_plot(rows, &axis));
    }
    if let Some(ws) = ws {
        save(format!("map_{}.svg", ws.name), map_plot(ws));
    }
    out
}
