//! `map_<workspace>.svg`: the workspace with a grid, and the grid's image under q in the unit disk.

use super::svg::*;
use plotters::prelude::*;
use hapf_proto::workspace::Workspace;
use std::path::Path;

/// The workspace with a grid, and the grid's image under q in the unit disk,
/// from the picture a job of the sweep wrote (`map/`, see
/// `hapf_algorithms::map::picture`): the report draws from the folder alone and
/// builds no map. A folder without the picture (written before hapf kept
/// it, or a sweep of baselines only) gets no figure, and the report says why.
pub(crate) fn plot(dir: &Path, ws: &Workspace) -> Result<String, String> {
    let pic = crate::output::read_map_picture(dir).map_err(|e| e.to_string())?.ok_or_else(|| {
        "skipped: no job of this folder left map/grid.csv (a folder from before hapf kept the map picture, or a sweep without a method that builds the map)".to_string()
    })?;
    let b = ws.bbox();
    let grid: Vec<(bool, Vec<(f64, f64)>)> = pic.lines.iter().map(|(v, run)| (*v, run.iter().map(|s| (s[0], s[1])).collect())).collect();
    let images: Vec<(bool, Vec<(f64, f64)>)> = pic.lines.iter().map(|(v, run)| (*v, run.iter().map(|s| (s[2], s[3])).collect())).collect();
    let punctures: Vec<(f64, f64)> = pic.punctures.iter().map(|q| (q[0], q[1])).collect();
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
