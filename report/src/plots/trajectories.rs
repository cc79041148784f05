//! `trajectories_<config>.svg`: every path of one configuration (thesis Fig. 5.2).

use super::svg::*;
use plotters::prelude::*;
use crate::ctx::Ctx;
use hapf_proto::job::Method;
use hapf_proto::workspace::Workspace;

/// Every path of one configuration (thesis Fig. 5.2).
pub(crate) fn plot(ctx: &Ctx, ws: &Workspace, config: &str, starts: &[usize], methods: &[Method]) -> Result<String, String> {
    let mut paths: Vec<(Method, Vec<(f64, f64)>)> = Vec::new();
    let mut starts_xy = Vec::new();
    let mut goal = None;
    for &s in starts {
        let anchor = methods.iter().find_map(|m| ctx.first_row(config, *m, s));
        let Some(anchor) = anchor else { continue };
        goal = Some((anchor.goal_x, anchor.goal_y));
        starts_xy.push((s, (anchor.start_x, anchor.start_y)));
        for &m in methods {
            if let Some(p) = ctx.first_row(config, m, s).and_then(|r| read_points(ctx.dir, r)) {
                paths.push((m, p));
            }
        }
    }
    let (layout, x, y) = equal_aspect(ws.bbox(), 190);
    let seed = ctx.rows.iter().filter(|r| r.config == config).map(|r| r.seed).min().unwrap_or(0);
    let title = format!("Paths, {config} (seed {seed}; {})", ctx.objective().short());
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
            entries.push((Swatch::Goal, format!("goal ({}, {})", crate::format::sig4(g.0), crate::format::sig4(g.1))));
        }
        entries.push((Swatch::Fill { color: (150, 150, 150) }, "obstacle".into()));
        Ok(legend_svg(layout.legend_origin(), "Method", &entries))
    })
}
