//! `coordinator import ompl-circles OBSTACLES QUERIES --out DIR [--margin M]`:
//! OMPL's 2-D circles problem (`tests/resources/circle_obstacles.txt` and
//! `circle_queries.txt` of ompl/ompl, read by its `2DcirclesSetup.h`) as a
//! hapf workspace and a sweep of all its queries (DESIGN.md section 16).
//!
//! The formats, as OMPL's files have them (fields separated by tabs or
//! spaces; blank lines are skipped):
//! - obstacles: a line `units: meter`, a header line `x y r`, then one
//!   disk a line, `id x y r` (the id a whole number, r > 0);
//! - queries: `i start: x y` then `i goal: x y` for each query i, a start
//!   followed by its own goal.
//!
//! OMPL's Circles2D takes the disks' bounding box as the state space's
//! bounds; several disks touch it there, and a hapf workspace needs its
//! obstacles strictly inside the boundary, so the bounds are that box grown
//! by `margin` (1 m by default) on every side. The disks must be pairwise
//! disjoint (hapf's workspace rule; OMPL's file satisfies it, its narrowest
//! gap being 0.058 m), and every start and goal a point of the open free
//! space: outside every disk and inside the bounds.
//!
//! Every error names the file, the line and the field; nothing is parsed
//! leniently, so a file that reads here is the file OMPL reads.

use super::{lines, name_of, number, read, sweep_tail, toml_float, whole, Imported, METHODS};
use hapf_proto::geometry::{dist, Point};
use hapf_proto::methods::Method;
use hapf_proto::InputError;
use std::path::Path;

/// The bounds' default growth beyond the disks' bounding box [m].
pub const DEFAULT_MARGIN: f64 = 1.0;

/// One disk of the obstacles file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disk {
    pub id: u64,
    pub center: Point,
    pub radius: f64,
    /// Its line in the file (1-based).
    pub line: usize,
}

/// One query of the queries file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OmplQuery {
    pub id: u64,
    pub start: Point,
    pub goal: Point,
}

/// The problem read from the two files.
#[derive(Debug, Clone, PartialEq)]
pub struct Circles {
    pub disks: Vec<Disk>,
    /// `[xmin, ymin, xmax, ymax]`: the disks' bounding box grown by the margin.
    pub bounds: [f64; 4],
    pub queries: Vec<OmplQuery>,
}

/// Parses and checks the obstacles file's text (`file` names it): the
/// disks, pairwise disjoint, with distinct ids.
pub fn parse_obstacles(text: &str, file: &str) -> Result<Vec<Disk>, InputError> {
    let mut it = lines(text);
    let header = "must begin with the two header lines `units: meter` and `x y r` (OMPL's circle_obstacles.txt format)";
    match it.next() {
        Some((_, f)) if f == ["units:", "meter"] => {}
        Some((n, f)) if f.first() == Some(&"units:") => {
            return Err(InputError::new(file, format!("line {n}: units"), format!("`{}`: only `meter` is supported", f[1..].join(" "))))
        }
        Some((n, _)) => return Err(InputError::new(file, format!("line {n}"), header)),
        None => return Err(InputError::new(file, "", format!("is empty; it {header}"))),
    }
    match it.next() {
        Some((_, f)) if f == ["x", "y", "r"] => {}
        Some((n, _)) => return Err(InputError::new(file, format!("line {n}"), header)),
        None => return Err(InputError::new(file, "", format!("has no disks; it {header} and then one `id x y r` a line"))),
    }
    let mut disks: Vec<Disk> = Vec::new();
    for (n, f) in it {
        if f.len() != 4 {
            return Err(InputError::new(file, format!("line {n}"), format!("has {} fields, expected 4: `id x y r`", f.len())));
        }
        let id = whole(file, n, "id", f[0])?;
        let center = [number(file, n, "x", f[1])?, number(file, n, "y", f[2])?];
        let radius = number(file, n, "r", f[3])?;
        if radius <= 0.0 {
            return Err(InputError::new(file, format!("line {n}: r"), format!("must be a positive radius, got {radius}")));
        }
        if let Some(d) = disks.iter().find(|d| d.id == id) {
            return Err(InputError::new(file, format!("line {n}: id"), format!("disk {id} is already given on line {}", d.line)));
        }
        if let Some(d) = disks.iter().find(|d| dist(d.center, center) <= d.radius + radius) {
            return Err(InputError::new(
                file,
                format!("line {n}"),
                format!(
                    "disk {id} overlaps or touches disk {} (line {}): their centres are {:.6} m apart, their radii add to {}; hapf's obstacles must be pairwise disjoint",
                    d.id,
                    d.line,
                    dist(d.center, center),
                    d.radius + radius
                ),
            ));
        }
        disks.push(Disk { id, center, radius, line: n });
    }
    if disks.is_empty() {
        return Err(InputError::new(file, "", "has no disks after its two header lines"));
    }
    Ok(disks)
}

/// The disks' bounding box grown by `margin`; Err names the disks that
/// touch or cross it (all of those on the box with a margin <= 0).
pub fn bounds(disks: &[Disk], margin: f64, file: &str) -> Result<[f64; 4], InputError> {
    let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
    for d in disks {
        b = [b[0].min(d.center[0] - d.radius), b[1].min(d.center[1] - d.radius), b[2].max(d.center[0] + d.radius), b[3].max(d.center[1] + d.radius)];
    }
    let b = [b[0] - margin, b[1] - margin, b[2] + margin, b[3] + margin];
    let touching: Vec<String> = disks
        .iter()
        .filter(|d| {
            let c = d.center;
            c[0] - d.radius <= b[0]
                || c[1] - d.radius <= b[1]
                || c[0] + d.radius >= b[2]
                || c[1] + d.radius >= b[3]
        })
        .map(|d| d.id.to_string())
        .collect();
    if !touching.is_empty() {
        return Err(InputError::new(
            file,
            "--margin",
            format!(
                "with a margin of {margin} m the bounds [{}, {}] x [{}, {}] touch disks {}: a workspace's obstacles must lie strictly inside its boundary; give a margin > 0",
                b[0],
                b[2],
                b[1],
                b[3],
                touching.join(", ")
            ),
        ));
    }
    Ok(b)
}

/// Why `p` is not in the open free space of the disks within `bounds`.
fn not_free(p: Point, disks: &[Disk], b: [f64; 4]) -> Option<String> {
    if !(p[0] > b[0] && p[0] < b[2] && p[1] > b[1] && p[1] < b[3]) {
        return Some(format!("is off the bounds [{}, {}] x [{}, {}]", b[0], b[2], b[1], b[3]));
    }
    let d = disks.iter().find(|d| dist(p, d.center) <= d.radius)?;
    Some(format!("is inside disk {} (centre ({}, {}), radius {}, line {} of the obstacles file)", d.id, d.center[0], d.center[1], d.radius, d.line))
}

/// Parses and checks the queries file's text (`file` names it): each
/// `i start: x y` followed by `i goal: x y`, both points free.
pub fn parse_queries(text: &str, file: &str, disks: &[Disk], b: [f64; 4]) -> Result<Vec<OmplQuery>, InputError> {
    let mut out: Vec<OmplQuery> = Vec::new();
    // A start read, waiting for its goal: (line, id, point).
    let mut pending: Option<(usize, u64, Point)> = None;
    for (n, f) in lines(text) {
        if f.len() != 4 {
            return Err(InputError::new(file, format!("line {n}"), format!("has {} fields, expected 4: `i start: x y` or `i goal: x y`", f.len())));
        }
        let id = whole(file, n, "i", f[0])?;
        let p = [number(file, n, "x", f[2])?, number(file, n, "y", f[3])?];
        let kind = f[1].trim_end_matches(':');
        if kind != "start" && kind != "goal" || !f[1].ends_with(':') {
            return Err(InputError::new(file, format!("line {n}: kind"), format!("`{}` is neither `start:` nor `goal:`", f[1])));
        }
        if let Some(why) = not_free(p, disks, b) {
            return Err(InputError::new(file, format!("line {n}: {kind}"), format!("query {id}'s {kind} ({}, {}) {why}", p[0], p[1])));
        }
        match (kind, pending) {
            ("start", None) => pending = Some((n, id, p)),
            ("start", Some((l, i, _))) => {
                return Err(InputError::new(file, format!("line {l}"), format!("query {i}'s start has no goal: line {n} begins another start")))
            }
            ("goal", Some((_, i, start))) if i == id => {
                if out.iter().any(|q| q.id == id) {
                    return Err(InputError::new(file, format!("line {n}: i"), format!("query {id} is given twice")));
                }
                out.push(OmplQuery { id, start, goal: p });
                pending = None;
            }
            ("goal", Some((l, i, _))) => {
                return Err(InputError::new(file, format!("line {n}: i"), format!("a goal of query {id} after the start of query {i} (line {l}): each start is followed by its own goal")))
            }
            _ => return Err(InputError::new(file, format!("line {n}"), format!("the goal of query {id} has no start before it"))),
        }
    }
    if let Some((l, i, _)) = pending {
        return Err(InputError::new(file, format!("line {l}"), format!("query {i}'s start has no goal: the file ends")));
    }
    if out.is_empty() {
        return Err(InputError::new(file, "", "holds no query (`i start: x y` then `i goal: x y`)"));
    }
    Ok(out)
}

/// Reads and checks both files.
pub fn read_problem(obstacles: &Path, queries: &Path, margin: f64) -> Result<Circles, InputError> {
    if !margin.is_finite() {
        return Err(InputError::new("command line", "--margin", format!("must be a finite number of metres, got {margin}")));
    }
    let ofile = obstacles.display().to_string();
    let disks = parse_obstacles(&read(obstacles)?, &ofile)?;
    let bounds = bounds(&disks, margin, &ofile)?;
    let qfile = queries.display().to_string();
    let queries = parse_queries(&read(queries)?, &qfile, &disks, bounds)?;
    Ok(Circles { disks, bounds, queries })
}

/// The workspace and sweep texts of `c`, named `name`, with comments saying
/// where they came from.
pub fn render(c: &Circles, name: &str, obstacles: &Path, queries: &Path, margin: f64) -> Imported {
    let from = format!(
        "# Imported by `coordinator import ompl-circles` (OMPL's 2-D circles problem, ompl/ompl\n\
         # tests/resources, BSD licence) from\n#   {}\n#   {}\n\
         # The bounds are the disks' bounding box grown by {margin} m.\n",
        obstacles.display(),
        queries.display()
    );
    let [x0, y0, x1, y1] = c.bounds.map(toml_float);
    let mut ws = format!("{from}name = \"{name}\"\n\n[boundary]\npolygon = [[{x0}, {y0}], [{x1}, {y0}], [{x1}, {y1}], [{x0}, {y1}]]\n");
    for d in &c.disks {
        ws.push_str(&format!(
            "\n[[obstacle]]  # disk {}\ndisk = {{ center = [{}, {}], radius = {} }}\n",
            d.id,
            toml_float(d.center[0]),
            toml_float(d.center[1]),
            toml_float(d.radius)
        ));
    }
    debug_assert!(METHODS.iter().all(|m| Method::parse(m).is_some()));
    let methods: Vec<String> = METHODS.iter().map(|m| format!("\"{m}\"")).collect();
    let mut sw = format!(
        "{from}# {} queries, one row per query and method; start_index is the query's place in `queries` (OMPL's\n\
         # query i is queries[i] when its file numbers them 0, 1, ...). Each goal is a set of jobs. Add \"offline\",\n\
         # \"online\" or \"energy\" to `methods` (with [hapf]) for the trained fields: they train once per goal.\n\
         name = \"{name}\"\nworkspace = \"workspace.toml\"\nmethods = [{}]\nseeds = [0]\nqueries = [\n",
        c.queries.len(),
        methods.join(", ")
    );
    for q in &c.queries {
        sw.push_str(&format!(
            "    [{}, {}, {}, {}],  # OMPL query {}\n",
            toml_float(q.start[0]),
            toml_float(q.start[1]),
            toml_float(q.goal[0]),
            toml_float(q.goal[1]),
            q.id
        ));
    }
    sw.push_str("]\n\n");
    sw.push_str(&sweep_tail(c.bounds));
    Imported { workspace: ws, sweep: sw }
}

/// The command: reads both files and writes DIR. Bad input is exit 2 with
/// nothing written.
pub fn import(obstacles: &Path, queries: &Path, out: &Path, margin: f64) -> Result<(), hapf_proto::Error> {
    let c = read_problem(obstacles, queries, margin)?;
    let files = render(&c, &name_of(out), obstacles, queries, margin);
    super::write_folder(out, &files)
}

#[cfg(test)]
mod tests {
    use super::*;

    const OBST: &str = "units: meter\n\tx\ty\tr\n1\t0\t0\t1\n2\t3\t0\t1\n3\t1.5\t2\t0.5\n";

    fn disks() -> Vec<Disk> {
        parse_obstacles(OBST, "o.txt").unwrap()
    }

    /// Each text is refused with a message containing its fragment.
    fn each_fails_with(parse: impl Fn(&str) -> Result<(), InputError>, cases: &[(&str, &str)]) {
        for (text, want) in cases {
            let e = parse(text).unwrap_err().to_string();
            assert!(e.contains(want), "{text:?}: {e}");
        }
    }

    #[test]
    fn obstacles_parse_and_bad_lines_name_their_line_and_field() {
        let d = disks();
        assert_eq!(d.len(), 3);
        assert_eq!((d[2].id, d[2].center, d[2].radius, d[2].line), (3, [1.5, 2.0], 0.5, 5));
        each_fails_with(|text| parse_obstacles(text, "o.txt").map(|_| ()), &[
            ("units: meter\nx y r\n1 0 0\n", "o.txt: line 3: has 3 fields, expected 4"),
            ("units: meter\nx y r\n1 0 zero 1\n", "o.txt: line 3: y: `zero` is not a finite number"),
            ("units: meter\nx y r\n1 0 0 -1\n", "o.txt: line 3: r: must be a positive radius, got -1"),
            ("units: meter\nx y r\n1 0 0 1\n2 1.5 0 1\n", "o.txt: line 4: disk 2 overlaps or touches disk 1 (line 3)"),
            ("units: meter\nx y r\n1 0 0 1\n2 2 0 1\n", "disk 2 overlaps or touches disk 1"),
            ("units: meter\nx y r\n1 0 0 1\n1 5 0 1\n", "o.txt: line 4: id: disk 1 is already given on line 3"),
            ("units: feet\nx y r\n", "o.txt: line 1: units: `feet`: only `meter` is supported"),
            ("x y r\n1 0 0 1\n", "o.txt: line 1: must begin with the two header lines"),
            ("units: meter\nx y r\n", "has no disks"),
            ("units: meter\nx y r\n-1 0 0 1\n", "o.txt: line 3: id: `-1` is not a whole number"),
        ]);
    }

    #[test]
    fn the_bounds_are_the_grown_bounding_box_and_a_zero_margin_names_the_touching_disks() {
        let d = disks();
        assert_eq!(bounds(&d, 1.0, "o.txt").unwrap(), [-2.0, -2.0, 5.0, 3.5]);
        let e = bounds(&d, 0.0, "o.txt").unwrap_err().to_string();
        // Disk 1 touches the left and bottom, 2 the right and bottom, 3 the top.
        assert!(e.contains("--margin") && e.contains("touch disks 1, 2, 3"), "{e}");
        let e = bounds(&d[..2], 0.0, "o.txt").unwrap_err().to_string();
        assert!(e.contains("touch disks 1, 2:"), "{e}");
    }

    #[test]
    fn queries_pair_a_start_with_its_goal_and_must_be_free() {
        let d = disks();
        let b = bounds(&d, 1.0, "o.txt").unwrap();
        let q = parse_queries("0\tstart:\t1.5\t0\n0\tgoal:\t4.5\t3\n\n7 start: -1.5 1\n7 goal: 1.5 3.2\n", "q.txt", &d, b).unwrap();
        assert_eq!(q, vec![OmplQuery { id: 0, start: [1.5, 0.0], goal: [4.5, 3.0] }, OmplQuery { id: 7, start: [-1.5, 1.0], goal: [1.5, 3.2] }]);
        each_fails_with(|text| parse_queries(text, "q.txt", &d, b).map(|_| ()), &[
            ("0 start: 0.5 0\n0 goal: 4.5 3\n", "q.txt: line 1: start: query 0's start (0.5, 0) is inside disk 1"),
            ("0 start: 1.5 0\n0 goal: 1 0\n", "q.txt: line 2: goal: query 0's goal (1, 0) is inside disk 1"),
            ("0 start: 1.5 0\n0 goal: 6 0\n", "q.txt: line 2: goal: query 0's goal (6, 0) is off the bounds [-2, 5] x [-2, 3.5]"),
            ("0 start: 1.5 0\n0 goal: 5 0\n", "is off the bounds"),
            ("0 start: 1.5 0\n1 start: 1.5 1\n", "q.txt: line 1: query 0's start has no goal: line 2 begins another start"),
            ("0 start: 1.5 0\n", "q.txt: line 1: query 0's start has no goal: the file ends"),
            ("0 goal: 1.5 0\n", "q.txt: line 1: the goal of query 0 has no start before it"),
            ("0 start: 1.5 0\n1 goal: 1.5 1\n", "q.txt: line 2: i: a goal of query 1 after the start of query 0"),
            ("0 start: 1.5\n", "q.txt: line 1: has 3 fields, expected 4"),
            ("0 begin: 1.5 0\n", "q.txt: line 1: kind: `begin:` is neither"),
            ("0 start: 1.5 nan\n", "q.txt: line 1: y: `nan` is not a finite number"),
            ("", "holds no query"),
        ]);
    }

    #[test]
    fn the_rendered_workspace_and_sweep_hold_every_disk_and_query() {
        let d = disks();
        let b = bounds(&d, 1.0, "o.txt").unwrap();
        let queries = parse_queries("0 start: 1.5 0\n0 goal: 4.5 3\n1 start: -1.5 1\n1 goal: 4.5 3\n", "q.txt", &d, b).unwrap();
        let c = Circles { disks: d, bounds: b, queries };
        let files = render(&c, "circles", Path::new("o.txt"), Path::new("q.txt"), 1.0);
        let ws = hapf_proto::workspace::Workspace::from_toml(&files.workspace, "workspace.toml").unwrap();
        assert_eq!(ws.obstacles.len(), 3);
        assert_eq!(ws.bbox(), [-2.0, -2.0, 5.0, 3.5]);
        assert!(files.sweep.contains("[1.5, 0.0, 4.5, 3.0],  # OMPL query 0"), "{}", files.sweep);
        assert!(files.sweep.starts_with("# Imported by `coordinator import ompl-circles`") && files.sweep.contains("#   o.txt\n#   q.txt\n"), "{}", files.sweep);
        // resolution: 7 m / 2000 = 0.0035 -> 0.003.
        assert!(files.sweep.contains("resolution = 0.003\n"), "{}", files.sweep);
    }
}
