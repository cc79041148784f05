//! `map_<workspace>.svg`: the workspace with a grid, and the grid's image under q in the unit disk.

use super::svg::*;
use plotters::prelude::*;
use hapf_proto::workspace::Workspace;

/// The workspace with a grid, and the grid's image under q in the unit disk.
/// `boundary_panels` is the sweep's `[map] boundary_panels`, so the figure
/// shows the map the jobs used.
pub(crate) fn plot(ws: &Workspace, boundary_panels: usize) -> Result<String, String> {
    use hapf_worker::map::harmonic_map::HarmonicMap;
    use nalgebra::Vector2;
    let params = hapf_proto::job::MapParams { boundary_panels };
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
