//! `rrt_tree_<config>_<start>.svg`: the RRT* tree and its path from one start (thesis Fig. 5.3).
//!
//! A 20000-iteration tree has ~17000 edges; one SVG element per edge made
//! the figure 1.7 MB. The tree is drawn as one `<path class="tree">`: edge
//! ends rounded to whole pixels (the SVG backend rounds everything else to
//! pixels too), edges shorter than a pixel and duplicate edges dropped,
//! edges chained end to start so that a chain costs one relative `l dx dy`
//! per edge, and a straight run of collinear steps merged into one. What a
//! reader can see is unchanged; the best path is drawn on top as before.
//!
//! Which rows keep their tree is decided once, by the rule the figure
//! draws by ([`drawn`], in `crate::kept`): the journal of `run` and `plan`
//! writes a tree file only for those rows ([`crate::kept::Kept`]), so the
//! trees on disk are exactly the trees the figures read.

use super::svg::*;
use plotters::prelude::*;
use crate::output::read_tree;
use crate::kept::{drawn, TreeKey};
use hapf_proto::job::RunRow;
use hapf_proto::workspace::Workspace;
use std::fmt::Write as _;
use std::path::Path;

/// [`drawn`] among the rows of runs.csv that carry a tree (the anytime
/// method's, [`hapf_proto::methods::MethodInfo::anytime`]: RRT*'s).
pub(crate) fn drawn_rows<'a>(rows: &'a [RunRow]) -> Vec<&'a RunRow> {
    let key = |r: &&RunRow| TreeKey { config: r.config.clone(), start: r.start_index, seed: r.seed, job: r.job.clone() };
    drawn(rows.iter().filter(|r| r.method.info().anytime), key)
}

/// The RRT* tree and its path from one start (Fig. 5.3); None when the row
/// kept no tree.
pub(crate) fn plot(dir: &Path, ws: &Workspace, rrt: &RunRow) -> Option<Result<String, String>> {
    let tree = read_tree(dir, &rrt.job, rrt.start_index).ok()?;
    let path = read_points(dir, rrt);
    let (layout, x, y) = equal_aspect(ws.bbox(), 170);
    let title = format!("{} tree, {}, start {} (seed {})", rrt.method.display(), rrt.config, rrt.start_index + 1, rrt.seed);
    let (x0, y0) = (x.start, y.start);
    let mut tree_d = String::new();
    let svg = render(layout.size(), |root| {
        let mut chart = workspace_chart(root, &layout, x, y, &title, METRES)?;
        draw_workspace(&mut chart, ws, Some((rrt.goal_x, rrt.goal_y)))?;
        let px: Vec<[(i32, i32); 2]> =
            tree.iter().map(|[p, q]| [chart.backend_coord(&(p[0], p[1])), chart.backend_coord(&(q[0], q[1]))]).collect();
        tree_d = tree_path_data(&px);
        // A placeholder where the tree goes, so it lies under the path (replaced below).
        let at = (x0, y0);
        chart.draw_series(std::iter::once(Text::new(MARK, at, ("sans-serif", 1)))).map_err(err)?;
        if let Some(p) = &path {
            draw_path(&mut chart, rrt.method, p)?;
        }
        chart.draw_series(std::iter::once(Circle::new((rrt.start_x, rrt.start_y), 5, BLACK.filled()))).map_err(err)?;
        let entries = vec![
            (Swatch::Line { color: (120, 140, 200), dash: None, width: 1 }, format!("tree ({} edges)", tree.len())),
            (method_swatch(rrt.method), "best path".into()),
            (Swatch::Marker { color: (0, 0, 0) }, "start".into()),
        ];
        Ok(legend_svg(layout.legend_origin(), rrt.method.display(), &entries))
    });
    Some(svg.and_then(|s| {
        let (a, b) = marker_span(&s).ok_or("the tree placeholder was not drawn")?;
        let tree = format!("<path class=\"tree\" fill=\"none\" stroke=\"{}\" stroke-width=\"1\" d=\"{tree_d}\"/>", hex(TREE));
        Ok(format!("{}{tree}{}", &s[..a], &s[b..]))
    }))
}

const MARK: &str = "hapf-tree-placeholder";
const TREE: (u8, u8, u8) = (120, 140, 200);

/// The byte span of the `<text>` element holding [`MARK`].
fn marker_span(s: &str) -> Option<(usize, usize)> {
    let m = s.find(MARK)?;
    let a = s[..m].rfind("<text")?;
    let b = m + s[m..].find("</text>")? + "</text>".len();
    Some((a, b))
}

/// SVG path data for edges in pixels: sub-pixel and duplicate edges
/// dropped, edges chained (`M` at a chain's start, then relative `l`), and
/// collinear steps in one direction merged.
pub(crate) fn tree_path_data(edges: &[[(i32, i32); 2]]) -> String {
    use std::collections::{BTreeMap, BTreeSet};
    let mut seen = BTreeSet::new();
    let mut kept: Vec<[(i32, i32); 2]> = Vec::new();
    for &[p, q] in edges {
        let key = if p <= q { (p, q) } else { (q, p) };
        if p != q && seen.insert(key) {
            kept.push([p, q]);
        }
    }
    // Outgoing edges of each pixel, in input order.
    let mut out: BTreeMap<(i32, i32), Vec<usize>> = BTreeMap::new();
    for (i, e) in kept.iter().enumerate() {
        out.entry(e[0]).or_default().push(i);
    }
    let mut used = vec![false; kept.len()];
    let mut d = String::new();
    for start in 0..kept.len() {
        if used[start] {
            continue;
        }
        let mut at = kept[start][0];
        let _ = write!(d, "M{} {}", at.0, at.1);
        let mut next = Some(start);
        let mut pending: Option<(i32, i32)> = None;
        while let Some(i) = next {
            used[i] = true;
            let to = kept[i][1];
            let step = (to.0 - at.0, to.1 - at.1);
            pending = match pending {
                // Same direction as the pending run: extend it.
                Some(p) if p.0 * step.1 == p.1 * step.0 && p.0 * step.0 + p.1 * step.1 > 0 => Some((p.0 + step.0, p.1 + step.1)),
                Some(p) => {
                    let _ = write!(d, "l{} {}", p.0, p.1);
                    Some(step)
                }
                None => Some(step),
            };
            at = to;
            next = out.get(&at).and_then(|v| v.iter().copied().find(|j| !used[*j]));
        }
        if let Some(p) = pending {
            let _ = write!(d, "l{} {}", p.0, p.1);
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::axes::MANY_STARTS;
    use hapf_proto::job::{Job, Method};

    /// The segments a path's data draws, by replaying it.
    fn segments(d: &str) -> Vec<((i32, i32), (i32, i32))> {
        let mut segs = Vec::new();
        let mut at = (0, 0);
        for cmd in d.replace('M', "|M").replace('l', "|l").split('|') {
            let Some(op) = cmd.chars().next() else { continue };
            let nums: Vec<i32> = cmd[1..].split(' ').filter(|t| !t.is_empty()).map(|t| t.parse().unwrap()).collect();
            match op {
                'M' => at = (nums[0], nums[1]),
                _ => {
                    let to = (at.0 + nums[0], at.1 + nums[1]);
                    segs.push((at, to));
                    at = to;
                }
            }
        }
        segs
    }

    /// Whether pixel point `c` lies on segment a-b.
    fn on(c: (i32, i32), a: (i32, i32), b: (i32, i32)) -> bool {
        let cross = (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0);
        cross == 0 && c.0 >= a.0.min(b.0) && c.0 <= a.0.max(b.0) && c.1 >= a.1.min(b.1) && c.1 <= a.1.max(b.1)
    }

    /// RRT* jobs of configurations `configs`, seeds `seeds` (given in a
    /// shuffled order) and `starts` starts each, with ids that do not sort
    /// like their seeds.
    fn rrt_jobs(configs: &[&str], seeds: &[u64], starts: usize) -> Vec<Job> {
        let mut jobs = Vec::new();
        for c in configs {
            for &seed in seeds {
                let id = format!("{:016x}", hapf_proto::job::fnv1a64(format!("{c}{seed}").as_bytes()));
                let mut j = hapf_proto::fixtures::unit_square_job(&id, c, vec![Method::RrtStar, Method::Optimal]);
                j.seed = seed;
                j.set_starts((0..starts).map(|k| [0.1 + 0.01 * k as f64, 0.1]).collect());
                jobs.push(j);
            }
        }
        jobs
    }

    /// The rows the jobs give (the order of runs.csv does not matter to the rule).
    fn rows_of(jobs: &[Job]) -> Vec<RunRow> {
        let mut rows: Vec<RunRow> = jobs.iter().flat_map(|j| j.methods.iter().flat_map(move |p| (0..j.starts.len()).map(move |s| RunRow::template(j, p, s)))).collect();
        crate::output::sort_rows(&mut rows);
        rows
    }

    #[test]
    fn the_kept_trees_are_the_first_seeds_rows_the_figure_draws() {
        let jobs = rrt_jobs(&["a", "b"], &[7, 3, 5], MANY_STARTS + 3);
        let kept = crate::kept::Kept::of_jobs(&jobs);
        let rows = rows_of(&jobs);
        let drawn = drawn_rows(&rows);
        // Brute force: every RRT* row is kept iff it is the lowest seed of
        // its configuration and start and that start is among the first
        // MANY_STARTS; the rule from the jobs and the figure's from the rows agree.
        for r in rows.iter().filter(|r| r.method == Method::RrtStar) {
            let want = r.seed == 3 && r.start_index < MANY_STARTS;
            assert_eq!(kept.keeps_tree(&r.job, r.start_index), want, "{} seed {} start {}", r.config, r.seed, r.start_index);
            assert_eq!(drawn.iter().any(|d| std::ptr::eq(*d, r)), want);
        }
        assert_eq!(drawn.len(), 2 * MANY_STARTS);
        // And they are the rows Ctx::first_row picks (the row a figure of one seed shows).
        let summary = crate::summary::summarize(&rows);
        let ctx = crate::ctx::Ctx::new(Path::new("/nonexistent"), &rows, &summary);
        for d in &drawn {
            assert!(std::ptr::eq(ctx.first_row(&d.config, Method::RrtStar, d.start_index).unwrap(), *d));
        }
    }

    #[test]
    fn equal_seeds_are_broken_by_the_lowest_job_id() {
        let k = |job: &str| TreeKey { config: "c".into(), start: 0, seed: 1, job: job.into() };
        assert_eq!(drawn(["b", "a", "c"], |j| k(j)), vec!["a"]);
        let k2 = |(seed, job): &(u64, &str)| TreeKey { config: "c".into(), start: 0, seed: *seed, job: (*job).into() };
        assert_eq!(drawn([(2, "a"), (1, "z")], k2), vec![(1, "z")], "the seed comes first");
    }

    #[test]
    fn every_visible_edge_is_drawn_and_nothing_else() {
        // A chain with a collinear run, a branch, a duplicate, a reversed duplicate and a sub-pixel edge.
        let e = [
            [(0, 0), (2, 0)],
            [(2, 0), (4, 0)],
            [(4, 0), (4, 3)],
            [(2, 0), (2, 5)],
            [(2, 0), (4, 0)],
            [(4, 0), (2, 0)],
            [(7, 7), (7, 7)],
        ];
        let d = tree_path_data(&e);
        let segs = segments(&d);
        // Every edge longer than a pixel is covered by a drawn segment...
        for [p, q] in e.iter().filter(|[p, q]| p != q) {
            assert!(segs.iter().any(|(a, b)| on(*p, *a, *b) && on(*q, *a, *b)), "{p:?}-{q:?} not drawn by {d}");
        }
        // ...every drawn segment lies on edges, and the collinear run is one segment.
        assert_eq!(segs.len(), 3, "{d}");
        assert!(segs.iter().all(|(a, b)| e.iter().any(|[p, q]| on(*a, *p, *q)) && e.iter().any(|[p, q]| on(*b, *p, *q))));
        assert!(d.starts_with("M0 0l4 0"), "{d}");
    }
}
