//! `rrt_tree_<config>_<start>.svg`: the RRT* tree and its path from one start (thesis Fig. 5.3).

use super::svg::*;
use plotters::prelude::*;
use crate::output::read_anytime;
use hapf_proto::job::{Method, RunRow};
use hapf_proto::workspace::Workspace;
use std::path::Path;

/// The RRT* tree and its path from one start (Fig. 5.3).
pub(crate) fn plot(dir: &Path, ws: &Workspace, rrt: &RunRow) -> Option<Result<String, String>> {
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
