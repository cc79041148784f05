//! `value_<config>.svg`: the trained V(p) - V(p0) as a heat map with the direction of u (thesis Fig. 5.1).

use super::svg::*;
use plotters::prelude::*;
use crate::ctx::Ctx;
use crate::output::{read_value, value_path};
use hapf_proto::job::Method;
use hapf_proto::workspace::Workspace;

/// The trained V(p) - V(p0) as a heat map with the direction of u (Fig. 5.1).
pub(crate) fn plot(ctx: &Ctx, ws: &Workspace, config: &str) -> Option<Result<String, String>> {
    let seed = ctx.rows_in(config, Method::Offline).iter().map(|r| r.seed).min()?;
    let v = read_value(&value_path(ctx.dir, config, seed)).ok()?;
    let goal = ctx.rows.iter().find(|r| r.config == config).map(|r| (r.goal_x, r.goal_y));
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
            (Swatch::Fill { color: colormap(1.0) }, format!("V ≥ {}", crate::format::sig4(hi))),
            (Swatch::Fill { color: colormap(0.5) }, crate::format::sig4(0.5 * (lo + hi))),
            (Swatch::Fill { color: colormap(0.0) }, format!("V ≤ {}", crate::format::sig4(lo))),
            (Swatch::Line { color: (255, 255, 255), dash: None, width: 1 }, "direction of u".into()),
            (Swatch::Fill { color: (150, 150, 150) }, "obstacle".into()),
        ];
        Ok(legend_svg(layout.legend_origin(), "V(p) - V(p0)", &entries))
    }))
}
