//! The workspace: one outer boundary (a simple polygon) and M obstacles
//! (disks or simple polygons), pairwise disjoint and strictly inside it
//! (DESIGN.md sections 2 and 10).
//!
//! [`Workspace::from_toml`] is the only way user text becomes a workspace,
//! and it validates everything, so the rest of hapf may assume: finite
//! coordinates, positive radii, simple polygons, the outer boundary oriented
//! counter-clockwise (the harmonic map needs it), obstacle polygons oriented
//! counter-clockwise too (the program's choice; the map does not care), and
//! obstacles disjoint from each other and from the boundary.

use crate::error::{from_toml, InputError};
use crate::geometry::{self as g, Point};
use serde::{Deserialize, Serialize};

/// One obstacle, in the workspace frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Obstacle {
    Disk { center: Point, radius: f64 },
    /// Counter-clockwise after validation.
    Polygon { vertices: Vec<Point> },
}

/// A validated workspace. Build it with [`Workspace::from_toml`] or
/// [`Workspace::new`]; both check every invariant listed in the module doc.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Workspace {
    pub name: String,
    /// Counter-clockwise.
    pub boundary: Vec<Point>,
    pub obstacles: Vec<Obstacle>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWorkspace {
    name: String,
    boundary: RawBoundary,
    #[serde(default)]
    obstacle: Vec<RawObstacle>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBoundary {
    polygon: Vec<Point>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObstacle {
    disk: Option<RawDisk>,
    polygon: Option<Vec<Point>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDisk {
    center: Point,
    radius: f64,
}

impl Obstacle {
    /// Distance from p to the obstacle's boundary, negative inside.
    pub fn signed_distance(&self, p: Point) -> f64 {
        match self {
            Obstacle::Disk { center, radius } => g::dist(p, *center) - radius,
            Obstacle::Polygon { vertices } => {
                let d = g::distance_to_polygon_boundary(p, vertices);
                if g::point_in_polygon(p, vertices) {
                    -d
                } else {
                    d
                }
            }
        }
    }

    /// A lower bound of its distance from a point p outside it, cheaper
    /// than [`Obstacle::signed_distance`]: how far p lies beyond its
    /// bounding box along x or y (≤ 0 when p is within the box's slabs).
    pub fn box_gap(&self, p: Point) -> f64 {
        match self {
            Obstacle::Disk { center: c, radius } => (p[0] - c[0]).abs().max((p[1] - c[1]).abs()) - radius,
            Obstacle::Polygon { vertices } => {
                let b = bbox_of(vertices);
                (b[0] - p[0]).max(p[0] - b[2]).max(b[1] - p[1]).max(p[1] - b[3])
            }
        }
    }

    /// Whether the closed segment ab touches the obstacle (exact).
    pub fn hits_segment(&self, a: Point, b: Point) -> bool {
        match self {
            Obstacle::Disk { center, radius } => g::segment_hits_disk(a, b, *center, *radius),
            Obstacle::Polygon { vertices } => g::segment_hits_polygon(a, b, vertices),
        }
    }

    /// False only when the closed segment ab certainly misses a disk: the
    /// centre lies farther than r + margin outside the segment's bounding
    /// box along x or y, so every point of ab is more than r away. The
    /// margin (1e-9 (r + |c|), far above the rounding of the exact test)
    /// makes it skip only disks the exact test would also clear, so
    /// [`Workspace::segment_is_free`] gives the same answer, faster on
    /// crowded maps (OMPL's 70 circles: most disks are skipped with four
    /// comparisons instead of a hypot). Polygons are always tested.
    pub fn may_meet_segment(&self, a: Point, b: Point) -> bool {
        match self {
            Obstacle::Disk { center: c, radius: r } => {
                let reach = r + 1e-9 * (r + c[0].abs() + c[1].abs());
                c[0] >= a[0].min(b[0]) - reach && c[0] <= a[0].max(b[0]) + reach && c[1] >= a[1].min(b[1]) - reach && c[1] <= a[1].max(b[1]) + reach
            }
            Obstacle::Polygon { .. } => true,
        }
    }

    /// Axis-aligned bounding box `[xmin, ymin, xmax, ymax]`.
    pub fn bbox(&self) -> [f64; 4] {
        match self {
            Obstacle::Disk { center, radius } => {
                [center[0] - radius, center[1] - radius, center[0] + radius, center[1] + radius]
            }
            Obstacle::Polygon { vertices } => bbox_of(vertices),
        }
    }
}

fn bbox_of(pts: &[Point]) -> [f64; 4] {
    let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
    for p in pts {
        b[0] = b[0].min(p[0]);
        b[1] = b[1].min(p[1]);
        b[2] = b[2].max(p[0]);
        b[3] = b[3].max(p[1]);
    }
    b
}

impl Workspace {
    /// Parses and validates a workspace file's text. `file` names the file
    /// in error messages.
    pub fn from_toml(text: &str, file: &str) -> Result<Self, InputError> {
        let raw: RawWorkspace = toml::from_str(text).map_err(|e| from_toml(file, &e))?;
        let mut obstacles = Vec::with_capacity(raw.obstacle.len());
        for (i, o) in raw.obstacle.into_iter().enumerate() {
            let field = format!("obstacle[{i}]");
            obstacles.push(match (o.disk, o.polygon) {
                (Some(d), None) => Obstacle::Disk { center: d.center, radius: d.radius },
                (None, Some(v)) => Obstacle::Polygon { vertices: v },
                (Some(_), Some(_)) => {
                    return Err(InputError::new(file, field, "has both `disk` and `polygon`; give exactly one"))
                }
                (None, None) => return Err(InputError::new(file, field, "needs `disk = {...}` or `polygon = [...]`")),
            });
        }
        Self::new(raw.name, raw.boundary.polygon, obstacles, file)
    }

    /// Reads, parses and validates a workspace file.
    pub fn load(path: &std::path::Path) -> Result<Self, InputError> {
        let file = path.display().to_string();
        if path.is_dir() {
            return Err(InputError::new(&file, "", "is a folder, not a workspace file"));
        }
        let text = std::fs::read_to_string(path).map_err(|e| InputError::new(&file, "", format!("cannot read: {e}")))?;
        Self::from_toml(&text, &file)
    }

    /// Validates and orients the parts of a workspace. Obstacle indices in
    /// messages are 0-based, in file order, as `obstacle[i]`.
    pub fn new(name: String, boundary: Vec<Point>, obstacles: Vec<Obstacle>, file: &str) -> Result<Self, InputError> {
        let err = |field: String, problem: String| InputError::new(file, field, problem);
        if name.trim().is_empty() {
            return Err(err("name".into(), "must not be empty".into()));
        }
        let boundary = checked_polygon(boundary, "boundary.polygon", file)?;
        let mut oriented = Vec::with_capacity(obstacles.len());
        // Each obstacle's bounding box, grown by a hair: two obstacles whose
        // boxes are apart cannot meet, so only the pairs whose boxes
        // overlap get the exact test (a 512 x 512 grid map has thousands of
        // obstacles; all pairs made its validation quadratic).
        let mut boxes: Vec<[f64; 4]> = Vec::with_capacity(obstacles.len());
        for (i, o) in obstacles.into_iter().enumerate() {
            let field = format!("obstacle[{i}]");
            let o = match o {
                Obstacle::Disk { center, radius } => {
                    if !(center[0].is_finite() && center[1].is_finite()) {
                        return Err(err(format!("{field}.disk.center"), "must be finite numbers".into()));
                    }
                    if !radius.is_finite() || radius <= 0.0 {
                        return Err(err(format!("{field}.disk.radius"), format!("must be a positive finite number, got {radius}")));
                    }
                    Obstacle::Disk { center, radius }
                }
                Obstacle::Polygon { vertices } => {
                    Obstacle::Polygon { vertices: checked_polygon(vertices, &format!("{field}.polygon"), file)? }
                }
            };
            check_inside_boundary(&o, &boundary).map_err(|p| err(field.clone(), p))?;
            let bb = grown_box(o.bbox());
            for (j, other) in oriented.iter().enumerate() {
                if boxes_meet(&bb, &boxes[j]) && overlaps(&o, other) {
                    return Err(err(field, format!("overlaps or touches obstacle[{j}]; obstacles must be pairwise disjoint")));
                }
            }
            boxes.push(bb);
            oriented.push(o);
        }
        Ok(Workspace { name, boundary, obstacles: oriented })
    }

    /// The image of the workspace under the similarity p -> λ p + t
    /// (λ > 0), validated like any other workspace.
    pub fn similar(&self, lambda: f64, t: Point) -> Result<Workspace, InputError> {
        let f = |p: Point| [lambda * p[0] + t[0], lambda * p[1] + t[1]];
        let obstacles = self
            .obstacles
            .iter()
            .map(|o| match o {
                Obstacle::Disk { center, radius } => Obstacle::Disk { center: f(*center), radius: lambda * radius },
                Obstacle::Polygon { vertices } => Obstacle::Polygon { vertices: vertices.iter().map(|&p| f(p)).collect() },
            })
            .collect();
        Workspace::new(self.name.clone(), self.boundary.iter().map(|&p| f(p)).collect(), obstacles, "similarity")
    }

    /// Axis-aligned bounding box of the outer boundary `[xmin, ymin, xmax, ymax]`.
    pub fn bbox(&self) -> [f64; 4] {
        bbox_of(&self.boundary)
    }

    /// Signed clearance of p: the distance to the nearest obstacle or to the
    /// outer boundary, negative when p is not in the free space.
    pub fn clearance(&self, p: Point) -> f64 {
        let mut c = g::distance_to_polygon_boundary(p, &self.boundary);
        if !g::point_in_polygon(p, &self.boundary) {
            c = -c;
        }
        for o in &self.obstacles {
            // An obstacle whose bounding box is farther from p along x or y
            // than c cannot lower it: skipped, the minimum unchanged (a
            // 512 x 512 grid map's thousands of polygons made every query
            // check cost a hypot per edge).
            if o.box_gap(p) > c.max(0.0) * (1.0 + 1e-12) {
                continue;
            }
            c = c.min(o.signed_distance(p));
        }
        c
    }

    /// Why p is not a finite point of the open free space, in words for
    /// an error message ("is off the bounds", "is inside obstacle[2]"),
    /// or None when it is one.
    pub fn why_not_free(&self, p: Point) -> Option<String> {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Some("is not finite".into());
        }
        if !g::point_in_polygon(p, &self.boundary) {
            return Some(format!("is off the bounds (outside the boundary of workspace `{}`)", self.name));
        }
        if let Some(i) = self.obstacles.iter().position(|o| o.signed_distance(p) < 0.0) {
            return Some(format!("is inside an obstacle (obstacle[{i}] of workspace `{}`)", self.name));
        }
        (self.clearance(p) <= 0.0).then(|| format!("lies on the boundary of an obstacle or of workspace `{}`", self.name))
    }

    /// Whether p is in the open free space.
    pub fn is_free(&self, p: Point) -> bool {
        self.clearance(p) > 0.0
    }

    /// Whether the closed segment ab lies in the open free space (exact:
    /// it touches no obstacle and crosses no boundary edge).
    pub fn segment_is_free(&self, a: Point, b: Point) -> bool {
        if !g::point_in_polygon(a, &self.boundary) {
            return false;
        }
        if g::edges(&self.boundary).any(|(c, d)| g::segments_intersect(a, b, c, d)) {
            return false;
        }
        !self.obstacles.iter().any(|o| o.may_meet_segment(a, b) && o.hits_segment(a, b))
    }

    /// The minimum clearance along a polyline, exact per segment: the distance
    /// from each segment to every obstacle and to the outer boundary. A segment
    /// that leaves the free space contributes min(0, clearance at points every
    /// 1e-3 m), so any collision shows as a value ≤ 0.
    pub fn path_clearance(&self, path: &[Point]) -> f64 {
        match path {
            [] => f64::NAN,
            [p] => self.clearance(*p),
            _ => path.windows(2).map(|w| self.segment_clearance(w[0], w[1])).fold(f64::INFINITY, f64::min),
        }
    }

    /// The distance from the free segment ab to the nearest obstacle or boundary
    /// edge (see [`Workspace::path_clearance`] for segments that are not free).
    pub fn segment_clearance(&self, a: Point, b: Point) -> f64 {
        if !self.segment_is_free(a, b) {
            // Only min(0, clearance) counts here, and an obstacle whose box
            // misses the segment's is > 0 away from all of it: the samples
            // test the few obstacles near the segment (the exact optimum on
            // a grid map touches corners, and sampling its 250 m at 1 mm
            // against 2,500 obstacles took 14 s a row), the same value.
            let reach = grown_box([a[0].min(b[0]), a[1].min(b[1]), a[0].max(b[0]), a[1].max(b[1])]);
            let near: Vec<&Obstacle> = self.obstacles.iter().filter(|o| boxes_meet(&grown_box(o.bbox()), &reach)).collect();
            let n = (g::dist(a, b) / 1e-3).ceil().max(1.0) as usize;
            let worst = (0..=n)
                .map(|k| {
                    let t = k as f64 / n as f64;
                    let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
                    // Inside the bounds the boundary's term is ≥ 0, so min(0, it) is 0.
                    let c = if g::point_in_polygon(p, &self.boundary) { 0.0 } else { -g::distance_to_polygon_boundary(p, &self.boundary) };
                    near.iter().fold(c, |c, o| c.min(o.signed_distance(p)))
                })
                .fold(f64::INFINITY, f64::min);
            return worst.min(0.0);
        }
        let to_edges = |poly: &[Point]| g::edges(poly).map(|(c, d)| g::segment_segment_distance(a, b, c, d)).fold(f64::INFINITY, f64::min);
        let mut c = to_edges(&self.boundary);
        for o in &self.obstacles {
            c = c.min(match o {
                Obstacle::Disk { center, radius } => g::point_segment_distance(*center, a, b) - radius,
                Obstacle::Polygon { vertices } => to_edges(vertices),
            });
        }
        c
    }
}

/// Checks a polygon's vertex list and returns it counter-clockwise.
fn checked_polygon(mut v: Vec<Point>, field: &str, file: &str) -> Result<Vec<Point>, InputError> {
    let err = |problem: String| InputError::new(file, field, problem);
    if v.len() > 1 && v.first() == v.last() {
        v.pop(); // a closing vertex repeated by the user
    }
    if v.len() < 3 {
        return Err(err(format!("needs at least 3 vertices, got {}", v.len())));
    }
    if let Some(i) = v.iter().position(|p| !(p[0].is_finite() && p[1].is_finite())) {
        return Err(err(format!("vertex {i} is not a finite point: {:?}", v[i])));
    }
    if let Some((i, j)) = g::self_intersection(&v) {
        return Err(err(format!("is not simple: edges {i} and {j} intersect")));
    }
    let area = g::signed_area(&v);
    if area == 0.0 || !area.is_finite() {
        return Err(err("has zero area".into()));
    }
    if area < 0.0 {
        v.reverse();
    }
    Ok(v)
}

fn check_inside_boundary(o: &Obstacle, boundary: &[Point]) -> Result<(), String> {
    match o {
        Obstacle::Disk { center, radius } => {
            if !g::point_in_polygon(*center, boundary) {
                return Err("disk centre is outside the outer boundary".into());
            }
            let d = g::distance_to_polygon_boundary(*center, boundary);
            if d <= *radius {
                return Err(format!("disk crosses or touches the outer boundary (centre is {d:.6} from it, radius {radius})"));
            }
        }
        Obstacle::Polygon { vertices } => {
            if let Some(i) = vertices.iter().position(|p| !g::point_in_polygon(*p, boundary)) {
                return Err(format!("polygon vertex {i} is outside the outer boundary"));
            }
            for (a, b) in g::edges(vertices) {
                if g::edges(boundary).any(|(c, d)| g::segments_intersect(a, b, c, d)) {
                    return Err("polygon crosses or touches the outer boundary".into());
                }
            }
        }
    }
    Ok(())
}

/// A bounding box grown by 1e-9 of its size and position, above the
/// rounding of a disk's centre ± r, so that boxes apart mean shapes apart.
fn grown_box(b: [f64; 4]) -> [f64; 4] {
    let m = 1e-9 * (b[0].abs() + b[1].abs() + b[2].abs() + b[3].abs() + 1.0);
    [b[0] - m, b[1] - m, b[2] + m, b[3] + m]
}

fn boxes_meet(a: &[f64; 4], b: &[f64; 4]) -> bool {
    a[0] <= b[2] && b[0] <= a[2] && a[1] <= b[3] && b[1] <= a[3]
}

fn overlaps(a: &Obstacle, b: &Obstacle) -> bool {
    use Obstacle::*;
    match (a, b) {
        (Disk { center: c1, radius: r1 }, Disk { center: c2, radius: r2 }) => g::dist(*c1, *c2) <= r1 + r2,
        (Disk { center, radius }, Polygon { vertices }) | (Polygon { vertices }, Disk { center, radius }) => {
            g::point_in_polygon(*center, vertices) || g::distance_to_polygon_boundary(*center, vertices) <= *radius
        }
        (Polygon { vertices: p }, Polygon { vertices: q }) => {
            g::point_in_polygon(p[0], q)
                || g::point_in_polygon(q[0], p)
                || g::edges(p).any(|(a, b)| g::edges(q).any(|(c, d)| g::segments_intersect(a, b, c, d)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_clearance_is_exact_for_a_disk_and_the_boundary() {
        let text = "name = \"t\"\n[boundary]\npolygon = [[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]]\n\
                    [[obstacle]]\ndisk = { center = [0.0, 0.0], radius = 1.0 }\n\
                    [[obstacle]]\npolygon = [[3.0, 2.0], [4.0, 2.0], [4.0, 3.0]]\n";
        let ws = Workspace::from_toml(text, "inline.toml").unwrap();
        assert!((ws.segment_clearance([-2.0, 1.5], [2.0, 1.5]) - 0.5).abs() < 1e-12);
        assert!((ws.segment_clearance([-4.5, -4.0], [-4.5, 4.0]) - 0.5).abs() < 1e-12);
        // (3, 2.5) is 0.5/√2 from the hypotenuse y = x - 1 of the triangle.
        assert!((ws.segment_clearance([2.0, 2.5], [3.0, 2.5]) - 0.5 / 2f64.sqrt()).abs() < 1e-12);
        assert!(ws.segment_clearance([-2.0, 0.5], [2.0, 0.5]) <= 0.0);
        assert!(ws.path_clearance(&[[-2.0, 2.0], [2.0, 2.0], [2.0, -2.0]]) > 0.99);
    }

    const THESIS: &str = r#"
name = "thesis-square"
[boundary]
polygon = [[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]]
[[obstacle]]
disk = { center = [-2.0, 0.5], radius = 1.0 }
[[obstacle]]
polygon = [[3.0, 2.0], [3.0, 3.0], [4.0, 2.0]]
"#;

    #[test]
    fn valid_file_parses_and_is_oriented_counter_clockwise() {
        let w = Workspace::from_toml(THESIS, "t.toml").unwrap();
        assert!(g::signed_area(&w.boundary) > 0.0);
        match &w.obstacles[1] {
            Obstacle::Polygon { vertices } => assert!(g::signed_area(vertices) > 0.0),
            _ => panic!("second obstacle should be a polygon"),
        }
        assert!(w.is_free([0.0, 0.0]));
        assert!(!w.is_free([-2.0, 0.5]));
        assert!(!w.is_free([6.0, 0.0]));
        assert!((w.clearance([0.0, -4.0]) - 1.0).abs() < 1e-12);
    }

    fn bad(text: &str) -> InputError {
        Workspace::from_toml(text, "bad.toml").unwrap_err()
    }

    #[test]
    fn bad_geometry_names_field_and_problem() {
        let e = bad(&THESIS.replace("radius = 1.0", "radius = -1.0"));
        assert_eq!(e.field, "obstacle[0].disk.radius");
        let e = bad(&THESIS.replace("radius = 1.0", "radius = 3.1"));
        assert!(e.problem.contains("boundary"), "{e}");
        let e = bad(&THESIS.replace("[-2.0, 0.5]", "[3.5, 2.5]"));
        assert!(e.problem.contains("overlaps"), "{e}");
        let e = bad(&THESIS.replace("[[3.0, 2.0], [3.0, 3.0], [4.0, 2.0]]", "[[3.0, 2.0], [4.0, 3.0], [4.0, 2.0], [3.0, 3.0]]"));
        assert!(e.problem.contains("not simple"), "{e}");
        let e = bad(&THESIS.replace("name =", "nmae ="));
        assert!(e.problem.contains("unknown field"), "{e}");
        let e = bad(&THESIS.replace("radius = 1.0", "radius = nan"));
        assert!(e.field.contains("radius"), "{e}");
    }

    #[test]
    fn exact_segment_check_sees_a_grazing_disk() {
        let w = Workspace::from_toml(THESIS, "t.toml").unwrap();
        // Tangent to the disk at (-2, 1.5): touching counts as a collision.
        assert!(!w.segment_is_free([-4.0, 1.5], [0.0, 1.5]));
        assert!(w.segment_is_free([-4.0, 1.5 + 1e-9], [0.0, 1.5 + 1e-9]));
    }

    proptest::proptest! {
        /// The bounding-box filter never skips a disk the exact test hits
        /// (so `segment_is_free` is unchanged by it), including segments
        /// that graze the disk and degenerate ones; and it does skip far disks.
        #[test]
        fn the_disk_filter_skips_only_disks_the_segment_misses(
            cx in -50.0f64..50.0, cy in -50.0f64..50.0, r in 0.01f64..5.0,
            ax in -60.0f64..60.0, ay in -60.0f64..60.0, len in 0.0f64..30.0, th in 0.0f64..std::f64::consts::TAU,
            graze in proptest::bool::ANY,
        ) {
            let a = [ax, ay];
            // Half the cases: the segment ends exactly r from the centre along x or y.
            let a = if graze { [cx - r, cy + 0.5 * r * th.sin()] } else { a };
            let b = [a[0] + len * th.cos(), a[1] + len * th.sin()];
            let disk = Obstacle::Disk { center: [cx, cy], radius: r };
            if disk.hits_segment(a, b) {
                proptest::prop_assert!(disk.may_meet_segment(a, b), "skipped a disk the segment hits: {a:?} {b:?}");
            }
            if g::point_segment_distance([cx, cy], a, b) > r + len + 1.0 {
                let far = [a[0].min(b[0]) - cx, cx - a[0].max(b[0]), a[1].min(b[1]) - cy, cy - a[1].max(b[1])].iter().any(|d| *d > r + 1e-6);
                proptest::prop_assert_eq!(disk.may_meet_segment(a, b), !far);
            }
        }
    }

    /// `clearance` skips obstacles by their boxes: it must equal the plain
    /// minimum over every obstacle, bit for bit, at points near and far,
    /// inside obstacles and out, on a field of many disks and squares.
    #[test]
    fn clearance_with_the_box_skip_is_the_plain_minimum_bit_for_bit() {
        let mut text = String::from("name = \"many\"\n[boundary]\npolygon = [[0.0, 0.0], [40.0, 0.0], [40.0, 40.0], [0.0, 40.0]]\n");
        for i in 0..12 {
            for j in 0..12 {
                let (x, y) = (2.0 + 3.0 * i as f64, 2.0 + 3.0 * j as f64);
                if (i + j) % 2 == 0 {
                    text += &format!("[[obstacle]]\ndisk = {{ center = [{x}, {y}], radius = 0.7 }}\n");
                } else {
                    text += &format!("[[obstacle]]\npolygon = [[{x}, {y}], [{}, {y}], [{}, {}], [{x}, {}]]\n", x + 1.3, x + 1.3, y + 0.9, y + 0.9);
                }
            }
        }
        let ws = Workspace::from_toml(&text, "many.toml").unwrap();
        let plain = |p: Point| {
            let mut c = g::distance_to_polygon_boundary(p, &ws.boundary);
            if !g::point_in_polygon(p, &ws.boundary) {
                c = -c;
            }
            ws.obstacles.iter().fold(c, |c, o| c.min(o.signed_distance(p)))
        };
        let mut x = 0.123_f64;
        for k in 0..20_000 {
            // A deterministic scatter over the square and a little beyond.
            x = (x * 9301.0 + 49297.0) % 233280.0;
            let p = [-1.0 + 42.0 * x / 233280.0, -1.0 + 42.0 * ((k as f64 * 0.618_033_988_7) % 1.0)];
            assert_eq!(ws.clearance(p).to_bits(), plain(p).to_bits(), "at {p:?}");
        }
    }

    /// A segment that is not free gets min(0, the sampled clearance): with
    /// only the obstacles near it sampled, the same value bit for bit as
    /// sampling `clearance` itself, for segments grazing, crossing and
    /// inside obstacles.
    #[test]
    fn a_blocked_segment_clearance_is_the_plain_sampled_minimum_bit_for_bit() {
        let mut text = String::from("name = \"rows\"\n[boundary]\npolygon = [[0.0, 0.0], [20.0, 0.0], [20.0, 20.0], [0.0, 20.0]]\n");
        for i in 0..6 {
            for j in 0..6 {
                let (x, y) = (1.0 + 3.0 * i as f64, 1.0 + 3.0 * j as f64);
                if (i + j) % 3 == 0 {
                    text += &format!("[[obstacle]]\ndisk = {{ center = [{}, {}], radius = 0.8 }}\n", x + 1.0, y + 1.0);
                } else {
                    text += &format!("[[obstacle]]\npolygon = [[{x}, {y}], [{}, {y}], [{}, {}], [{x}, {}]]\n", x + 2.0, x + 2.0, y + 2.0, y + 2.0);
                }
            }
        }
        let ws = Workspace::from_toml(&text, "rows.toml").unwrap();
        let plain = |a: Point, b: Point| {
            let n = (g::dist(a, b) / 1e-3).ceil().max(1.0) as usize;
            (0..=n).map(|k| {
                let t = k as f64 / n as f64;
                ws.clearance([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])])
            }).fold(f64::INFINITY, f64::min).min(0.0)
        };
        // Along a row of squares' edges (touching), across them, from inside one, and off the bounds.
        let segments = [([0.5, 2.0], [19.5, 2.0]), ([0.5, 0.5], [19.5, 19.0]), ([4.5, 4.5], [8.2, 5.1]), ([19.0, 10.0], [21.0, 10.5]), ([2.0, 0.5], [2.0, 19.5])];
        for (a, b) in segments {
            assert!(!ws.segment_is_free(a, b), "{a:?} {b:?} is meant to be blocked");
            assert_eq!(ws.segment_clearance(a, b).to_bits(), plain(a, b).to_bits(), "{a:?} -> {b:?}");
        }
    }
}
