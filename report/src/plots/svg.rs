//! The SVG helpers every figure shares: colours and dashes (from the
//! method registry), the equal-aspect layout of workspace figures, the
//! legend group, the title strip, and drawing the workspace and a path.
//! plotters' SVG backend only: text is SVG `<text>`, so no font file is needed.

use crate::output::{read_trajectory, trajectory_path};
use hapf_proto::job::{Method, RunRow};
use hapf_proto::workspace::{Obstacle, Workspace};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::ops::Range;
use std::path::Path;

/// The colour of a method's paths and points, as (r, g, b): the registry's.
pub fn method_color(m: Method) -> (u8, u8, u8) {
    m.info().color
}

/// The colour the free space is filled with (tests find the workspace by it).
pub const FREE_SPACE: (u8, u8, u8) = (250, 250, 242);
pub(crate) const OBSTACLE: RGBColor = RGBColor(150, 150, 150);

pub(crate) fn rgb(c: (u8, u8, u8)) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

pub(crate) fn hex(c: (u8, u8, u8)) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}


/// Dash pattern of a method's path: (dash, gap) in pixels, None for solid (the registry's).
pub(crate) fn method_dash(m: Method) -> Option<(u32, u32)> {
    m.info().dash
}

pub(crate) fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Axis descriptions of workspace plots.
pub(crate) const METRES: (&str, &str) = ("x [m]", "y [m]");

pub(crate) type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Pixel layout of a workspace figure: title band, chart (with its axis
/// label areas) and a legend column on the right.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Layout {
    pub title_h: u32,
    pub margin: u32,
    pub x_label: u32,
    pub y_label: u32,
    pub plot_w: u32,
    pub plot_h: u32,
    pub legend_w: u32,
}

impl Layout {
    pub fn chart_w(&self) -> u32 {
        self.plot_w + 2 * self.margin + self.y_label
    }
    pub fn size(&self) -> (u32, u32) {
        (self.chart_w() + self.legend_w, self.title_h + self.plot_h + 2 * self.margin + self.x_label)
    }
    /// Where the legend group starts, in pixels.
    pub fn legend_origin(&self) -> (u32, u32) {
        (self.chart_w() + 8, self.title_h + self.margin)
    }
}

/// A layout whose plot area has the aspect of `bbox`, and the data ranges
/// padded (5%) and widened on one axis so that x and y share one scale.
pub(crate) fn equal_aspect(bbox: [f64; 4], legend_w: u32) -> (Layout, Range<f64>, Range<f64>) {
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
pub(crate) enum Swatch {
    Line { color: (u8, u8, u8), dash: Option<(u32, u32)>, width: u32 },
    Marker { color: (u8, u8, u8) },
    Fill { color: (u8, u8, u8) },
    /// A circle with a cross: the goal.
    Goal,
}

/// The legend as an SVG group, appended to the figure after plotters has
/// drawn it. Tests skip `<g class="legend">` when checking data positions.
pub(crate) fn legend_svg(origin: (u32, u32), title: &str, entries: &[(Swatch, String)]) -> String {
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

pub(crate) fn xml_escape(t: &str) -> String {
    t.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// Renders a figure of `size` with `draw`, then inserts `extra` (raw SVG)
/// before the closing tag.
pub(crate) fn render(size: (u32, u32), draw: impl FnOnce(&DrawingArea<SVGBackend, plotters::coord::Shift>) -> Result<String, String>) -> Result<String, String> {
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
pub(crate) fn titled_area<'b>(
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
pub(crate) fn workspace_chart<'a, 'b>(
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
pub(crate) fn outline(o: &Obstacle) -> Vec<(f64, f64)> {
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

pub(crate) fn closed(mut v: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    if let Some(&f) = v.first() {
        v.push(f);
    }
    v
}

/// The free space (filled [`FREE_SPACE`]), the obstacles (grey), the outer
/// boundary (black) and, if given, the goal (a black cross in a circle).
pub(crate) fn draw_workspace(chart: &mut Chart, ws: &Workspace, goal: Option<(f64, f64)>) -> Result<(), String> {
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
pub(crate) fn draw_path(chart: &mut Chart, m: Method, pts: &[(f64, f64)]) -> Result<(), String> {
    let style = rgb(method_color(m)).stroke_width(2);
    match method_dash(m) {
        Some((a, b)) => {
            chart.draw_series(DashedLineSeries::new(pts.iter().copied(), a, b, style)).map_err(err)?;
        }
        None => {
            chart.draw_series(LineSeries::new(pts.iter().copied(), style)).map_err(err)?;
        }
    }
    // A sampling planner's path is a polyline through its samples: mark them.
    if m.info().baseline && m.info().seeded {
        chart.draw_series(pts.iter().map(|p| Circle::new(*p, 2, rgb(method_color(m)).filled()))).map_err(err)?;
    }
    Ok(())
}

pub(crate) fn method_swatch(m: Method) -> Swatch {
    Swatch::Line { color: method_color(m), dash: method_dash(m), width: 2 }
}


pub(crate) fn read_points(dir: &Path, r: &RunRow) -> Option<Vec<(f64, f64)>> {
    let t = read_trajectory(&trajectory_path(dir, &r.job, r.method, r.start_index), r.method, r.start_index).ok()?;
    let pts: Vec<(f64, f64)> = t.points.iter().filter(|p| p[1].is_finite() && p[2].is_finite()).map(|p| (p[1], p[2])).collect();
    (!pts.is_empty()).then_some(pts)
}


/// A viridis-like colour map on [0, 1].
pub(crate) fn colormap(t: f64) -> (u8, u8, u8) {
    const STOPS: [(f64, f64, f64); 5] =
        [(68.0, 1.0, 84.0), (59.0, 82.0, 139.0), (33.0, 145.0, 140.0), (94.0, 201.0, 98.0), (253.0, 231.0, 37.0)];
    let t = t.clamp(0.0, 1.0) * 4.0;
    let i = (t.floor() as usize).min(3);
    let f = t - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: f64, q: f64| (p + f * (q - p)).round() as u8;
    (mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}
