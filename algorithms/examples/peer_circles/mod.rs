//! OMPL's circles problem for the peer benchmarks under length
//! (experiments/peers/bench_length.sh, issue 30), shared by `rrt_bench` and
//! `prm_bench`: the workspace as `coordinator import ompl-circles` wrote it
//! (experiments/workspaces/ompl_circles.toml, bounds the disks' bounding box
//! grown by 1 m) and the queries read from OMPL's own file
//! (tests/fixtures/ompl_circles/circle_queries.txt: `i start: x y`, then
//! `i goal: x y`), query i the i-th pair, as the import and the OMPL side
//! (ompl_circles_problem.h) number them.

use hapf_proto::geometry::Point;
use hapf_proto::workspace::Workspace;
use std::path::Path;

/// One query: start and goal.
pub struct CirclesQuery {
    pub start: Point,
    pub goal: Point,
}

/// The workspace TOML and the query file, or a message for the usage line.
pub fn load(workspace: &str, queries: &str) -> Result<(Workspace, Vec<CirclesQuery>), String> {
    let ws = Workspace::load(Path::new(workspace)).map_err(|e| format!("{e}"))?;
    let text = std::fs::read_to_string(queries).map_err(|e| format!("cannot read {queries}: {e}"))?;
    let mut out = Vec::new();
    let mut start = None;
    for line in text.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        let [_, kind, x, y] = f.as_slice() else { continue };
        let (Ok(x), Ok(y)) = (x.parse::<f64>(), y.parse::<f64>()) else { continue };
        match *kind {
            "start:" => start = Some([x, y]),
            "goal:" => {
                if let Some(s) = start.take() {
                    out.push(CirclesQuery { start: s, goal: [x, y] });
                }
            }
            _ => {}
        }
    }
    if out.is_empty() {
        return Err(format!("no queries in {queries}"));
    }
    Ok((ws, out))
}
