//! Occupancy grids (the maps of `import movingai` and `import ros`) as hapf
//! workspaces: one workspace and one sweep for each free region that is
//! planned in.
//!
//! The grid is W x H cells, row 0 at the top. Cell (c, r) (column c, row r,
//! 0-based) is the square [c, c+1] x [H - r - 1, H - r], times the cell
//! size R, plus the map's origin; its centre is ((c + 0.5)·R, (H - r - 0.5)·R)
//! plus the origin. Free cells are open squares joined across shared edges
//! (4-connected); blocked cells are closed squares, so blocked cells that
//! touch by an edge or only by a corner are one obstacle, and the outside
//! of the map counts as blocked (an obstacle touching the map's border is
//! part of the outer boundary).
//!
//! A free component's boundary is traced on the cell-vertex lattice with
//! the component on the left: one counter-clockwise outer loop and one
//! clockwise loop round each blocked region fully enclosed by it (a hole,
//! which becomes an obstacle). At a pinch (a vertex whose four cells are
//! free, blocked, free, blocked round it) the loop turns towards the free
//! cell it came along, so the two blocked cells stay one obstacle and the
//! loop passes the vertex twice. Collinear runs are merged: a straight wall
//! is one edge, and every vertex left is a right-angle corner.
//!
//! hapf's workspaces need simple polygons, obstacles disjoint from each
//! other and strictly inside the boundary (`hapf_proto::workspace`), which a
//! loop through a pinch or an obstacle touching the boundary at a corner
//! is not. So the blocked set is grown by [`EPS`]·R: every corner v moves
//! to v + EPS·R·(n_in + n_out), n_in and n_out the unit normals of its two
//! edges pointing into the free side, which moves each edge EPS·R into the
//! free region (the exact offset of a rectilinear polygon). The two visits
//! of a pinch vertex then lie 2·√2·EPS·R apart, each inside its own free
//! cell. EPS = 1e-3 is far below the cell (the gap across a one-cell
//! corridor shrinks by 0.2 %) and far above rounding (coordinates up to
//! 10⁴ cells keep 10 digits below it). A shortest path bends round corners
//! of the grown set instead of the grid's: its length changes by at most
//! about 2·EPS·R a corner it passes (1 mm a corner with 0.5 m cells), and
//! it cannot squeeze through a pinch, which the closed-square model calls
//! blocked anyway.

use super::{sweep_tail, toml_float, Imported, METHODS};
use hapf_proto::geometry::Point;
use hapf_proto::InputError;

/// The growth of the blocked set, as a fraction of the cell size (see the module doc).
pub const EPS: f64 = 1e-3;

/// The `[map]` section of every sweep written here (see `render`).
const FEATURE_PANELS: &str = "\n# Panels sized by the local feature size: a grid map's walls have a corner every few cells.\n[map]\npanels = \"feature\"\n";

/// How many random starts a sweep without queries draws (seed 0) towards
/// its goal.
pub const RANDOM_STARTS: usize = 8;

/// An occupancy grid: W x H cells, row 0 at the top.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub width: usize,
    pub height: usize,
    /// Row-major, `blocked[r * width + c]`.
    pub blocked: Vec<bool>,
    /// The cell size R [m].
    pub resolution: f64,
    /// Where the grid's lower-left corner lies [m].
    pub origin: Point,
}

/// A query between two cells' centres; `line` is its line in the file
/// `Grid` queries come from, `note` a comment for the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct GridQuery {
    /// (column, row) of the start's and the goal's cells.
    pub start: (usize, usize),
    pub goal: (usize, usize),
    pub line: usize,
    pub note: String,
}

/// One free component's boundary, in metres: `outer` counter-clockwise,
/// each hole clockwise (as traced; validation orients obstacles itself).
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    pub outer: Vec<Point>,
    pub holes: Vec<Vec<Point>>,
}

/// The lattice directions +x, +y, -x, -y; a loop's free side is on its left, (d + 1) % 4.
const DIRS: [(i64, i64); 4] = [(1, 0), (0, 1), (-1, 0), (0, -1)];

impl Grid {
    /// The centre of cell (c, r) [m].
    pub fn centre(&self, (c, r): (usize, usize)) -> Point {
        let h = self.height as f64;
        [self.origin[0] + (c as f64 + 0.5) * self.resolution, self.origin[1] + (h - r as f64 - 0.5) * self.resolution]
    }

    pub fn is_blocked(&self, (c, r): (usize, usize)) -> bool {
        self.blocked[r * self.width + c]
    }

    /// The free components (4-connected): each cell's component, `None`
    /// for blocked cells, numbered in order of their first cell (row-major),
    /// and each component's cell count.
    pub fn components(&self) -> (Vec<Option<u32>>, Vec<usize>) {
        let (w, h) = (self.width, self.height);
        let mut label: Vec<Option<u32>> = vec![None; w * h];
        let mut sizes = Vec::new();
        let mut stack = Vec::new();
        for first in 0..w * h {
            if self.blocked[first] || label[first].is_some() {
                continue;
            }
            let k = sizes.len() as u32;
            let mut size = 0;
            label[first] = Some(k);
            stack.push(first);
            while let Some(i) = stack.pop() {
                size += 1;
                let (c, r) = (i % w, i / w);
                let nbrs = [(c > 0).then(|| i - 1), (c + 1 < w).then(|| i + 1), (r > 0).then(|| i - w), (r + 1 < h).then(|| i + w)];
                for j in nbrs.into_iter().flatten() {
                    if !self.blocked[j] && label[j].is_none() {
                        label[j] = Some(k);
                        stack.push(j);
                    }
                }
            }
            sizes.push(size);
        }
        (label, sizes)
    }

    /// The free cell of component `k` farthest from every blocked cell and
    /// from the map's outside (chessboard distance in cells), ties to the
    /// first in row-major order: the goal of a sweep without queries.
    pub fn deepest_cell(&self, label: &[Option<u32>], k: u32) -> (usize, usize) {
        let (w, h) = (self.width, self.height);
        let mut dist = vec![u32::MAX; w * h];
        let mut queue = std::collections::VecDeque::new();
        for i in 0..w * h {
            if self.blocked[i] {
                dist[i] = 0;
                queue.push_back(i);
            }
        }
        for i in 0..w * h {
            let (c, r) = (i % w, i / w);
            if !self.blocked[i] && (c == 0 || r == 0 || c + 1 == w || r + 1 == h) {
                dist[i] = 1;
                queue.push_back(i);
            }
        }
        while let Some(i) = queue.pop_front() {
            let (c, r) = ((i % w) as i64, (i / w) as i64);
            for (dc, dr) in [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)] {
                let (cc, rr) = (c + dc, r + dr);
                if cc < 0 || rr < 0 || cc >= w as i64 || rr >= h as i64 {
                    continue;
                }
                let j = rr as usize * w + cc as usize;
                if dist[j] == u32::MAX {
                    dist[j] = dist[i] + 1;
                    queue.push_back(j);
                }
            }
        }
        let best = (0..w * h).filter(|&i| label[i] == Some(k)).fold(None, |b: Option<usize>, i| match b {
            Some(j) if dist[j] >= dist[i] => Some(j),
            _ => Some(i),
        });
        let i = best.expect("component k has a cell");
        (i % w, i / w)
    }

    /// The boundary of free component `k` (see the module doc).
    pub fn region(&self, label: &[Option<u32>], k: u32) -> Region {
        let (w, h) = (self.width as i64, self.height as i64);
        // Cell (i, j) of the lattice frame (j counted from the bottom) is in k.
        let inside = |i: i64, j: i64| i >= 0 && j >= 0 && i < w && j < h && label[((h - 1 - j) * w + i) as usize] == Some(k);
        let vid = |x: i64, y: i64| (y * (w + 1) + x) as usize;
        // Each vertex's outgoing boundary edges, a bit per direction.
        let mut out = vec![0u8; ((w + 1) * (h + 1)) as usize];
        for j in 0..h {
            for i in 0..w {
                if !inside(i, j) {
                    continue;
                }
                if !inside(i, j - 1) {
                    out[vid(i, j)] |= 1;
                }
                if !inside(i + 1, j) {
                    out[vid(i + 1, j)] |= 2;
                }
                if !inside(i, j + 1) {
                    out[vid(i + 1, j + 1)] |= 4;
                }
                if !inside(i - 1, j) {
                    out[vid(i, j + 1)] |= 8;
                }
            }
        }
        let mut used = vec![0u8; out.len()];
        let mut loops: Vec<(i64, Vec<Point>)> = Vec::new();
        for y0 in 0..=h {
            for x0 in 0..=w {
                let v0 = vid(x0, y0);
                for d0 in 0..4 {
                    if out[v0] & !used[v0] & (1 << d0) == 0 {
                        continue;
                    }
                    // Follow the loop, turning left first (round the free
                    // cell just passed), recording the corners.
                    let mut corners: Vec<(i64, i64, usize, usize)> = Vec::new();
                    let (mut x, mut y, mut d) = (x0, y0, d0);
                    loop {
                        used[vid(x, y)] |= 1 << d;
                        x += DIRS[d].0;
                        y += DIRS[d].1;
                        let m = out[vid(x, y)];
                        let next = [(d + 1) % 4, d, (d + 3) % 4].into_iter().find(|&e| m & (1 << e) != 0).expect("a boundary loop continues");
                        if next != d {
                            corners.push((x, y, d, next));
                        }
                        if (x, y, next) == (x0, y0, d0) {
                            break;
                        }
                        d = next;
                    }
                    // Begin at the loop's first vertex, a corner (the lowest, then leftmost).
                    corners.rotate_right(1);
                    // Twice the signed area, exact on the lattice.
                    let n = corners.len();
                    let area2: i64 = (0..n).map(|a| corners[a].0 * corners[(a + 1) % n].1 - corners[(a + 1) % n].0 * corners[a].1).sum();
                    let e = EPS;
                    let pts = corners
                        .iter()
                        .map(|&(x, y, din, dout)| {
                            let (n1, n2) = (DIRS[(din + 1) % 4], DIRS[(dout + 1) % 4]);
                            let px = x as f64 + e * (n1.0 + n2.0) as f64;
                            let py = y as f64 + e * (n1.1 + n2.1) as f64;
                            [self.origin[0] + px * self.resolution, self.origin[1] + py * self.resolution]
                        })
                        .collect();
                    loops.push((area2, pts));
                }
            }
        }
        let outer = loops.iter().position(|(a, _)| *a > 0).expect("a free component has an outer loop");
        debug_assert_eq!(loops.iter().filter(|(a, _)| *a > 0).count(), 1, "one outer loop");
        let outer = loops.remove(outer).1;
        Region { outer, holes: loops.into_iter().map(|(_, p)| p).collect() }
    }
}

/// A polygon as TOML: `[[x, y], ...]`.
fn polygon(p: &[Point]) -> String {
    let v: Vec<String> = p.iter().map(|q| format!("[{}, {}]", toml_float(q[0]), toml_float(q[1]))).collect();
    format!("[{}]", v.join(", "))
}

/// The workspace text of `region`, named `name`, after the comment `from`.
pub fn render_workspace(region: &Region, name: &str, from: &str) -> String {
    let mut ws = format!(
        "{from}# The free cells' region with the blocked cells grown by {EPS} cells (see `coordinator import`'s docs):\n\
         # the outer loop, then one obstacle for each blocked region it encloses.\nname = \"{name}\"\n\n[boundary]\npolygon = {}\n",
        polygon(&region.outer)
    );
    for h in &region.holes {
        ws.push_str(&format!("\n[[obstacle]]\npolygon = {}\n", polygon(h)));
    }
    ws
}

/// The `[xmin, ymin, xmax, ymax]` of a polygon.
fn bbox(p: &[Point]) -> [f64; 4] {
    p.iter().fold([f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY], |b, q| [b[0].min(q[0]), b[1].min(q[1]), b[2].max(q[0]), b[3].max(q[1])])
}

/// The `[ceiling]` section of a map too wide for the ceiling's default
/// grids (0.01 m fine, 0.04 m coarse: the sweep refuses more than 20,000
/// cells a side, so beyond 200 m, e.g. a 512 x 512 MovingAI map at 1 m
/// cells): each grid at the next one-digit size (1, 2, 5 x 10^k) giving at
/// most 20,000 cells a side; empty when the defaults fit, so that smaller
/// maps import as before.
fn ceiling_grid(b: [f64; 4]) -> String {
    let extent = (b[2] - b[0]).max(b[3] - b[1]);
    let fit = |default: f64| -> Option<f64> {
        if extent / default <= 20000.0 {
            return None;
        }
        let need = extent / 20000.0;
        let e = need.log10().floor() as i32;
        let step = [1.0, 2.0, 5.0, 10.0].into_iter().map(|d| d * 10f64.powi(e)).find(|s| *s >= need * (1.0 + 1e-12)).unwrap_or(10f64.powi(e + 1));
        format!("{:.prec$}", step, prec = (-e).max(0) as usize).parse().ok()
    };
    let (fine, coarse) = (fit(0.01), fit(0.04));
    if fine.is_none() && coarse.is_none() {
        return String::new();
    }
    let mut s = format!("\n# The ceiling's default grids would exceed 20000 cells a side on this {extent} m map.\n[ceiling]\n");
    if let Some(r) = fine {
        s.push_str(&format!("resolution = {}\n", toml_float(r)));
    }
    if let Some(c) = coarse {
        s.push_str(&format!("coarse = {}\n", toml_float(c.max(fine.unwrap_or(0.0)))));
    }
    s
}

/// The workspace and sweep pairs of a grid, each `(folder, files)`, the
/// folder empty when there is one pair and `<name>_c<k>` when there are
/// several (k = 0, 1, ... in order of the components' first query).
///
/// With queries, one pair for each free component holding a query, its
/// sweep holding that component's queries in file order; a query whose
/// start and goal lie in different components is an error naming its line
/// of `qfile`. Without queries, one pair for the largest free component
/// (ties to the first), its sweep drawing [`RANDOM_STARTS`] random starts
/// (seed 0) towards the centre of [`Grid::deepest_cell`]. `from` is a
/// comment on the files' origin, for both texts.
pub fn render(grid: &Grid, queries: &[GridQuery], qfile: &str, name: &str, from: &str) -> Result<Vec<(String, Imported)>, InputError> {
    let (label, sizes) = grid.components();
    let w = grid.width;
    let comp = |cell: (usize, usize)| label[cell.1 * w + cell.0].expect("query cells are free (checked by the reader)");
    // The components planned in, each with its queries.
    let mut parts: Vec<(u32, Vec<&GridQuery>)> = Vec::new();
    for q in queries {
        let (a, b) = (comp(q.start), comp(q.goal));
        if a != b {
            return Err(InputError::new(
                qfile,
                format!("line {}", q.line),
                format!(
                    "start and goal are not connected: start cell ({}, {}) and goal cell ({}, {}) lie in different free regions of the map (4-connected free cells)",
                    q.start.0, q.start.1, q.goal.0, q.goal.1
                ),
            ));
        }
        match parts.iter_mut().find(|(k, _)| *k == a) {
            Some((_, qs)) => qs.push(q),
            None => parts.push((a, vec![q])),
        }
    }
    if queries.is_empty() {
        let Some(largest) = (0..sizes.len()).max_by(|&a, &b| sizes[a].cmp(&sizes[b]).then(b.cmp(&a))) else {
            return Err(InputError::new(qfile, "", "the map has no free cell"));
        };
        parts.push((largest as u32, Vec::new()));
    }
    let several = parts.len() > 1;
    let methods: Vec<String> = METHODS.iter().map(|m| format!("\"{m}\"")).collect();
    let r = grid.resolution;
    Ok(parts
        .iter()
        .enumerate()
        .map(|(i, (k, qs))| {
            let (folder, name) = if several { (format!("{name}_c{i}"), format!("{name}_c{i}")) } else { (String::new(), name.to_string()) };
            let region = grid.region(&label, *k);
            let ws = render_workspace(&region, &name, from);
            let mut sw = format!("{from}# Free component {k} of the map ({} cells).\n", sizes[*k as usize]);
            if qs.is_empty() {
                let cell = grid.deepest_cell(&label, *k);
                let g = grid.centre(cell);
                sw.push_str(&format!(
                    "# No queries: {RANDOM_STARTS} random starts towards the centre of cell ({}, {}), the free cell farthest from blocked ones.\n\
                     name = \"{name}\"\nworkspace = \"workspace.toml\"\ngoal = [{}, {}]\nmethods = [{}]\nseeds = [0]\n\n\
                     # A quarter cell, at most the 0.1 m default, so that starts fit in one-cell corridors.\n\
                     [random_starts]\ncount = {RANDOM_STARTS}\nseed = 0\nmin_clearance = {}\n\n",
                    cell.0,
                    cell.1,
                    toml_float(g[0]),
                    toml_float(g[1]),
                    methods.join(", "),
                    toml_float((0.25 * r).min(0.1))
                ));
            } else {
                sw.push_str(&format!(
                    "# {} queries, one row per query and method; start_index is the query's place in `queries`.\n\
                     name = \"{name}\"\nworkspace = \"workspace.toml\"\nmethods = [{}]\nseeds = [0]\nqueries = [\n",
                    qs.len(),
                    methods.join(", ")
                ));
                for q in qs {
                    let (s, g) = (grid.centre(q.start), grid.centre(q.goal));
                    sw.push_str(&format!("    [{}, {}, {}, {}],  # {}\n", toml_float(s[0]), toml_float(s[1]), toml_float(g[0]), toml_float(g[1]), q.note));
                }
                sw.push_str("]\n\n");
            }
            let b = bbox(&region.outer);
            sw.push_str(&sweep_tail(b));
            sw.push_str(&ceiling_grid(b));
            // A grid map's walls are rectilinear with a corner every few
            // cells, where uniform panels leave the map invalid near them
            // (DESIGN.md section 2): on MovingAI's den312d (81 x 65 cells of
            // 0.5 m, the 8 random starts written here) uniform panels lost
            // one start of harmonic, ceiling and roadmap to an invalid map,
            // feature panels reached 8 of 8 (ceiling +0.30% median).
            sw.push_str(FEATURE_PANELS);
            (folder, Imported { workspace: ws, sweep: sw })
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use hapf_proto::geometry::signed_area;
    use hapf_proto::workspace::{Obstacle, Workspace};

    /// A grid from rows of `.` (free) and `@` (blocked), cell size `r`.
    pub(crate) fn grid(rows: &[&str], r: f64) -> Grid {
        Grid {
            width: rows[0].len(),
            height: rows.len(),
            blocked: rows.iter().flat_map(|row| row.chars().map(|c| c == '@')).collect(),
            resolution: r,
            origin: [0.0, 0.0],
        }
    }

    fn workspace(g: &Grid, k: u32) -> Workspace {
        let (label, _) = g.components();
        Workspace::from_toml(&render_workspace(&g.region(&label, k), "t", ""), "workspace.toml").unwrap()
    }

    fn areas(ws: &Workspace) -> (f64, Vec<f64>) {
        let holes = ws.obstacles.iter().map(|o| match o {
            Obstacle::Polygon { vertices } => signed_area(vertices),
            _ => panic!("a disk"),
        });
        (signed_area(&ws.boundary), holes.collect())
    }

    #[test]
    fn a_room_is_four_corners_moved_eps_inside() {
        let g = grid(&["...", "...", "..."], 2.0);
        let ws = workspace(&g, 0);
        let e = EPS * 2.0;
        assert_eq!(ws.boundary, vec![[e, e], [6.0 - e, e], [6.0 - e, 6.0 - e], [e, 6.0 - e]]);
        assert!(ws.obstacles.is_empty());
    }

    #[test]
    fn a_hole_is_one_obstacle_and_the_areas_are_the_cell_counts() {
        // A 7 x 6 room round a 2-cell wall and an L of 3 cells; the blocked
        // cell in the corner belongs to the outer boundary.
        let g = grid(&["......@", ".@@....", ".......", "....@..", "...@@..", "......."], 0.5);
        let ws = workspace(&g, 0);
        let (outer, mut holes) = areas(&ws);
        holes.sort_by(f64::total_cmp);
        // In cells (area / R²): each edge moves EPS cells, so an area moves by
        // EPS times the loop's perimeter in cells, plus EPS² terms.
        let cell = 0.25;
        let near = |area: f64, cells: f64, perimeter: f64| (area / cell - cells).abs() <= EPS * perimeter * 1.01;
        assert!(near(outer, 41.0, 26.0), "outer {outer}");
        assert!(near(holes[0], 2.0, 6.0) && near(holes[1], 3.0, 8.0), "{holes:?}");
        assert!(!near(outer, 41.0, 0.0), "the offset moves the area");
        // The free area is the boundary's less the holes': the 36 free cells.
        assert!(near(outer - holes[0] - holes[1], 36.0, 26.0 + 6.0 + 8.0));
        // Collinear runs merged: the wall is 4 corners, the L 6, the outer loop 6.
        let mut sizes: Vec<usize> = ws.obstacles.iter().map(|o| if let Obstacle::Polygon { vertices } = o { vertices.len() } else { 0 }).collect();
        sizes.sort();
        assert_eq!((sizes, ws.boundary.len()), (vec![4, 6], 6));
    }

    #[test]
    fn a_pinch_gives_a_valid_workspace() {
        // Two blocked cells meeting at a corner inside a room, another pinch
        // against the border, and a blocked cell touching the hole pair diagonally.
        let g = grid(&["......", ".@....", "..@...", ".....@", "....@.", "......"], 1.0);
        let ws = workspace(&g, 0);
        assert_eq!(ws.obstacles.len(), 1, "the diagonal pair is one obstacle, the pair at the border part of the boundary: {:?}", ws.obstacles);
        assert!(!ws.is_free([2.0, 4.0]) && ws.is_free([1.5, 3.5]) && ws.is_free([2.5, 4.5]), "the pinch vertex is blocked, its free cells free");
        // A room with a pinch against its outer wall: a free cell cut off at a corner.
        let g = grid(&["....", ".@..", "@...", "...."], 1.0);
        let (label, sizes) = g.components();
        assert_eq!(sizes.len(), 1);
        let ws = workspace(&g, label[0].unwrap());
        assert_eq!(ws.obstacles.len(), 0, "the pair touches the border: it is part of the outer boundary");
        assert!(ws.is_free([0.5, 0.5]) && ws.is_free([1.5, 1.5]) && !ws.is_free([1.0, 2.0]));
    }

    #[test]
    fn disconnected_regions_with_queries_give_a_pair_each_and_crossing_queries_fail() {
        let g = grid(&["..@..", "..@..", "..@.."], 1.0);
        let q = |s: (usize, usize), t: (usize, usize), line| GridQuery { start: s, goal: t, line, note: format!("line {line}") };
        let parts = render(&g, &[q((0, 0), (1, 2), 2), q((4, 0), (3, 1), 3), q((0, 1), (1, 1), 4)], "s.scen", "m", "").unwrap();
        assert_eq!(parts.iter().map(|p| p.0.as_str()).collect::<Vec<_>>(), ["m_c0", "m_c1"]);
        assert_eq!(parts[0].1.sweep.matches("# line").count(), 2);
        assert!(parts[1].1.sweep.contains("[4.5, 2.5, 3.5, 1.5],  # line 3"), "{}", parts[1].1.sweep);
        for (_, f) in &parts {
            let ws = Workspace::from_toml(&f.workspace, "w").unwrap();
            assert!(ws.bbox()[2] - ws.bbox()[0] < 2.0);
        }
        let e = render(&g, &[q((0, 0), (4, 2), 7)], "s.scen", "m", "").unwrap_err().to_string();
        assert!(e.contains("s.scen: line 7: start and goal are not connected"), "{e}");
        // Without queries: the largest region, with random starts.
        let g = grid(&[".@...", ".@...", ".@..."], 1.0);
        let parts = render(&g, &[], "", "m", "").unwrap();
        assert_eq!(parts.len(), 1);
        assert_eq!(parts[0].0, "");
        assert!(parts[0].1.sweep.contains("goal = [3.5, 1.5]") && parts[0].1.sweep.contains("[random_starts]\ncount = 8"), "{}", parts[0].1.sweep);
    }

    #[test]
    fn a_cell_centre_is_x_plus_half_and_h_minus_y_minus_half_times_r() {
        let mut g = grid(&["....", "....", "...."], 0.25);
        assert_eq!(g.centre((0, 0)), [0.125, 2.5 * 0.25]);
        assert_eq!(g.centre((3, 2)), [3.5 * 0.25, 0.125]);
        g.origin = [-1.0, 2.0];
        assert_eq!(g.centre((1, 1)), [-1.0 + 1.5 * 0.25, 2.0 + 1.5 * 0.25]);
    }
}
