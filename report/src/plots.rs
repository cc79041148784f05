//! SVG plots of a sweep (the thesis's figures and more), drawn with
//! plotters' SVG backend only: text is written as SVG `<text>` elements, so
//! no font file is needed to make them (a viewer picks a sans-serif font).
//!
//! Files in DIR/plots, all from DIR alone:
//! - `trajectories_<config>.svg`: the workspace to scale, obstacles, goal,
//!   and each method's path from each start (lowest seed; thesis Fig. 5.2);
//! - `value_<config>.svg`: heat map of the trained V(p) - V(p0) with the
//!   direction of u (Fig. 5.1);
//! - `rrt_tree_<config>_<start>.svg`: the RRT* tree and its path (Fig. 5.3),
//!   lowest seed, first 8 starts: the only rows whose tree is kept ([`crate::kept::Kept`]);
//! - `anytime_<config>_<start>.svg`: RRT*'s best cost against wall time, and
//!   each HAPF method's (plan_s, cost) as a marked point;
//! - `sweep_<axis>.svg`: the optimality gap (median, 95% bootstrap CI over
//!   starts and configurations) against each swept axis, per method (only
//!   for axes with > 1 value);
//! - with many starts (more than 8, as random starts give):
//!   `gap_cdf_<config>.svg` (ECDF of the gap per method) and
//!   `gap_map_<config>.svg` (the starts coloured by gap, a panel per method);
//! - `map_<workspace>.svg`: the workspace and its image under the harmonic
//!   map q in the unit disk, with a grid pushed through q, from the picture
//!   one job of the sweep wrote (DIR/map/; the report builds no map).
//!
//! Workspace plots have equal aspect (the data ranges are padded so that a
//! metre is the same number of pixels on both axes) and axes in metres.
//! Legends are drawn as an SVG group `<g class="legend">` beside the chart,
//! so that they never cover a path. Method colours and dashes are the
//! registry's (`MethodInfo::color`, `dash`). Figures choose their rows
//! through [`Ctx`], the same pairing the report uses.

mod anytime;
mod gaps;
mod map;
mod svg;
mod sweep;
mod trajectories;
mod tree;
mod value;

pub use svg::{method_color, FREE_SPACE};

use crate::ctx::Ctx;
use hapf_proto::job::{Method, RunRow};
use hapf_proto::workspace::Workspace;

/// One plot file and whether it was drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotOutcome {
    /// File name inside DIR/plots.
    pub file: String,
    /// Why it was not drawn, if it was not.
    pub error: Option<String>,
}

/// Writes every plot into DIR/plots and says which were drawn: the
/// per-configuration figures for `figures` (the configurations the report
/// details), the trees, the sweep figures and the map. Without a workspace
/// only the anytime and sweep plots can be drawn.
pub fn write_plots(ctx: &Ctx, ws: Option<&Workspace>, figures: &[String]) -> Vec<PlotOutcome> {
    let dir = ctx.dir;
    let mut out = Vec::new();
    let mut save = |file: String, svg: Result<String, String>| {
        let error = svg.and_then(|s| crate::output::write_atomic(&dir.join("plots").join(&file), s.as_bytes()).map_err(err)).err();
        out.push(PlotOutcome { file, error });
    };
    for config in figures {
        let (methods, lines) = ctx.table(config);
        let starts: Vec<usize> = lines.iter().map(|l| l.0).collect();
        if let Some(ws) = ws {
            save(format!("trajectories_{config}.svg"), trajectories::plot(ctx, ws, config, &starts, &methods));
            if let Some(svg) = value::plot(ctx, ws, config) {
                save(format!("value_{config}.svg"), svg);
            }
        }
        if starts.len() > gaps::MANY_STARTS {
            save(format!("gap_cdf_{config}.svg"), gaps::cdf_plot(ctx, config));
            if let Some(ws) = ws {
                save(format!("gap_map_{config}.svg"), gaps::map_plot(ctx, ws, config));
            }
        }
        // Per-start figures for at most MANY_STARTS starts (random starts give hundreds).
        for &s in starts.iter().take(gaps::MANY_STARTS) {
            let anchor = methods.iter().find_map(|m| ctx.first_row(config, *m, s));
            let Some(anchor) = anchor else { continue };
            let Some(rrt) = ctx.partner_or_first(anchor, Method::reference()) else { continue };
            let tested: Vec<&RunRow> =
                methods.iter().filter(|m| !m.info().baseline).filter_map(|m| ctx.first_row(config, *m, s)).collect();
            let optimal = ctx.partner_or_first(anchor, Method::optimum());
            if let Some(svg) = anytime::plot(dir, rrt, &tested, optimal, config) {
                save(format!("anytime_{config}_{s}.svg"), svg);
            }
        }
    }
    // One tree figure per RRT* configuration and start (lowest seed), for
    // at most MANY_STARTS starts of each: the rows whose tree was kept.
    if let Some(ws) = ws {
        for r in tree::drawn_rows(ctx.rows) {
            if let Some(svg) = tree::plot(dir, ws, r) {
                save(format!("rrt_tree_{}_{}.svg", r.config, r.start_index), svg);
            }
        }
    }
    for axis in crate::axes::swept_axes(ctx.rows) {
        save(format!("sweep_{}.svg", axis.name), sweep::plot(ctx, &axis));
    }
    if let Some(ws) = ws {
        save(format!("map_{}.svg", ws.name), map::plot(dir, ws));
    }
    out
}

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}
