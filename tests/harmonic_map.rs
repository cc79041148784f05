//! The harmonic map on the shipped workspace files (issue 2, "What it must
//! show"): J_q against finite differences, det J_q > 0, boundary values,
//! similarity invariance, and `coordinator probe` through its library entry.

use hapf_coordinator::probe::HEADER;
use hapf_proto::job::MapParams;
use hapf_proto::workspace::{Obstacle, Workspace};
use hapf_algorithms::map::harmonic_map::{HarmonicMap, Matrix2, Vector2};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const WORKSPACES: [&str; 2] = ["thesis_square.toml", "nonconvex.toml"];

fn workspace_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/workspaces").join(name)
}

/// Each shipped workspace and its default map (what `plan`, `run` and `probe` build), built once.
fn maps() -> &'static [(Workspace, HarmonicMap)] {
    static MAPS: OnceLock<Vec<(Workspace, HarmonicMap)>> = OnceLock::new();
    MAPS.get_or_init(|| {
        WORKSPACES
            .iter()
            .map(|name| {
                let ws = Workspace::load(&workspace_path(name)).expect("shipped workspace is valid");
                let map = HarmonicMap::build(&ws, &MapParams::DEFAULT)
                    .expect("map builds");
                (ws, map)
            })
            .collect()
    })
}

/// Points of a side x side grid over the bounding box with clearance ≥ c.
fn grid(ws: &Workspace, side: usize, c: f64) -> Vec<Vector2<f64>> {
    let [x0, y0, x1, y1] = ws.bbox();
    (0..side * side)
        .map(|i| {
            let (ix, iy) = (i % side, i / side);
            Vector2::new(
                x0 + (x1 - x0) * (ix as f64 + 0.5) / side as f64,
                y0 + (y1 - y0) * (iy as f64 + 0.5) / side as f64,
            )
        })
        .filter(|p| ws.clearance([p.x, p.y]) >= c)
        .collect()
}

fn central_differences(map: &HarmonicMap, p: Vector2<f64>, h: f64) -> Matrix2<f64> {
    let mut fd = Matrix2::zeros();
    for k in 0..2 {
        let mut e = Vector2::zeros();
        e[k] = h;
        fd.set_column(k, &((map.q(p + e) - map.q(p - e)) / (2.0 * h)));
    }
    fd
}

#[test]
fn jacobian_matches_finite_differences() {
    for (ws, map) in maps() {
        let pts = grid(ws, 60, 3.0 * map.panel_length());
        assert!(pts.len() > 1000, "{}: only {} grid points", ws.name, pts.len());
        let mut worst = 0.0f64;
        for p in pts {
            let (_, j) = map.eval(p);
            let rel = (central_differences(map, p, 1e-5) - j).norm() / j.norm();
            worst = worst.max(rel);
            assert!(rel < 1e-6, "{}: p={p:?}: relative error {rel:e}", ws.name);
        }
        eprintln!("{}: max relative FD error of J_q {worst:.2e}", ws.name);
    }
}

#[test]
fn jacobian_determinant_is_positive_inside() {
    for (ws, map) in maps() {
        let mut min_det = f64::INFINITY;
        for p in grid(ws, 60, 3.0 * map.panel_length()) {
            let det = map.eval(p).1.determinant();
            min_det = min_det.min(det);
            assert!(det > 0.0, "{}: p={p:?}: det J_q = {det}", ws.name);
        }
        eprintln!("{}: min det J_q on the grid {min_det:.3e}", ws.name);
    }
}

/// Points at distance d from a polygon's edges, on the side given by
/// `side` (+1: left of each edge, which is inside for a counter-clockwise
/// polygon; -1: outside), `per_edge` of them per edge, not at the vertices.
fn offset_points(poly: &[[f64; 2]], d: f64, side: f64, per_edge: usize) -> Vec<Vector2<f64>> {
    let n = poly.len();
    let mut out = Vec::new();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = dx.hypot(dy);
        let normal = [-dy / len * side, dx / len * side];
        for s in 0..per_edge {
            let t = (s as f64 + 0.5) / per_edge as f64;
            out.push(Vector2::new(a[0] + t * dx + d * normal[0], a[1] + t * dy + d * normal[1]));
        }
    }
    out
}

/// "Just inside" and "just outside" are 0.1 mm and 1 mm. Not 1 cm: near a
/// re-entrant corner of W (interior angle α > π) the exact map moves like
/// r^(π/α), so 1 cm from the U-room's corners |q| is already 0.97 and
/// |q - Q_k| 0.03, in the exact map as well as in this one.
const JUST: [f64; 2] = [1e-4, 1e-3];

#[test]
fn points_just_inside_the_outer_boundary_map_near_the_unit_circle() {
    for (ws, map) in maps() {
        let mut range = (f64::INFINITY, 0.0f64);
        for d in JUST {
            for p in offset_points(&ws.boundary, d, 1.0, 400) {
                if ws.clearance([p.x, p.y]) < 0.5 * d {
                    continue; // next to a re-entrant corner's other edge
                }
                let r = map.q(p).norm();
                range = (range.0.min(r), range.1.max(r));
                assert!((r - 1.0).abs() < 1e-2, "{}: p={p:?} at {d} from the wall: |q| = {r}", ws.name);
            }
        }
        eprintln!("{}: |q| within 1e-2 of the outer wall: [{:.6}, {:.6}]", ws.name, range.0, range.1);
    }
}

#[test]
fn points_just_outside_obstacle_k_map_near_its_puncture() {
    for (ws, map) in maps() {
        for (k, o) in ws.obstacles.iter().enumerate() {
            for d in JUST {
                let pts = match o {
                    Obstacle::Polygon { vertices } => offset_points(vertices, d, -1.0, 100),
                    Obstacle::Disk { center, radius } => (0..400)
                        .map(|i| {
                            let phi = 2.0 * std::f64::consts::PI * (i as f64 + 0.5) / 400.0;
                            Vector2::new(center[0] + (radius + d) * phi.cos(), center[1] + (radius + d) * phi.sin())
                        })
                        .collect(),
                };
                let qk = map.punctures()[k];
                let worst = pts.iter().map(|p| (map.q(*p) - qk).norm()).fold(0.0, f64::max);
                assert!(worst < 1e-2, "{}: obstacle {k}, {d} m out: max |q - Q_k| = {worst}", ws.name);
                assert!(qk.norm() < 1.0);
            }
        }
    }
}

#[test]
fn map_is_invariant_under_translation_and_scaling() {
    let (ws, map) = &maps()[1];
    let (lambda, t) = (0.37, [12.0, -3.5]);
    let moved = ws.similar(lambda, t).unwrap();
    let other = HarmonicMap::build(&moved, &MapParams::DEFAULT).unwrap();
    for (a, b) in map.punctures().iter().zip(other.punctures()) {
        assert!((a - b).norm() < 1e-9, "punctures {a:?} vs {b:?}");
    }
    for p in grid(ws, 12, 0.2) {
        let tp = Vector2::new(lambda * p.x + t[0], lambda * p.y + t[1]);
        let ((q, j), (q2, j2)) = (map.eval(p), other.eval(tp));
        assert!((q - q2).norm() < 1e-9, "p={p:?}");
        // J' = J / λ, since q'(λp + t) = q(p).
        assert!((j - j2 * lambda).norm() < 1e-8 * j.norm(), "p={p:?}");
    }
}

/// A fresh temporary folder for one test.
fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hapf-test-{test}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `coordinator probe WS --points P [--punctures F]`: its exit status, stdout and stderr.
fn probe_cmd(ws: &Path, points: &Path, punctures: Option<&Path>) -> (Option<i32>, Vec<u8>, Vec<u8>) {
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_coordinator"));
    cmd.arg("probe").arg(ws).arg("--points").arg(points);
    if let Some(p) = punctures {
        cmd.arg("--punctures").arg(p);
    }
    let o = cmd.output().expect("coordinator runs");
    (o.status.code(), o.stdout, o.stderr)
}

fn run_probe(ws: &Path, points: &Path, punctures: Option<&Path>) -> (Vec<u8>, Vec<u8>) {
    let (code, out, err) = probe_cmd(ws, points, punctures);
    assert_eq!(code, Some(0), "probe succeeds: {}", String::from_utf8_lossy(&err));
    (out, err)
}

#[test]
fn a_sweep_without_a_map_section_builds_probes_map() {
    // plan and run build the map at the sweep's [map]; probe (and Python's
    // HarmonicMap) at MapParams::DEFAULT. A sweep that says nothing about
    // the map must give the very same parameters, so that their outputs
    // agree bit for bit (issue 28: feature panels and the solver by size
    // are the default everywhere).
    let smoke = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/smoke.toml");
    assert!(!std::fs::read_to_string(&smoke).unwrap().contains("[map]"));
    let sweep = hapf_proto::sweep::Sweep::load(&smoke).unwrap();
    assert_eq!(sweep.map, MapParams::DEFAULT);
    assert_eq!(
        (MapParams::DEFAULT.panels, MapParams::DEFAULT.solver),
        (hapf_proto::job::PanelRule::Feature, hapf_proto::job::MapSolver::Auto)
    );
}

#[test]
fn probing_twice_is_byte_identical_and_marks_outside_points() {
    let dir = temp_dir("probe");
    let points = dir.join("points.csv");
    let mut csv = String::from("x,y\n");
    for iy in 0..21 {
        for ix in 0..21 {
            csv.push_str(&format!("{},{}\n", -6.0 + 0.6 * ix as f64, -6.0 + 0.6 * iy as f64));
        }
    }
    std::fs::write(&points, &csv).unwrap();
    let ws_path = workspace_path("thesis_square.toml");
    let (out1, err1) = run_probe(&ws_path, &points, None);
    let (out2, err2) = run_probe(&ws_path, &points, None);
    assert_eq!(out1, out2);
    assert_eq!(err1, err2);
    let punct = dir.join("punctures.csv");
    let (out3, err3) = run_probe(&ws_path, &points, Some(&punct));
    assert_eq!(out1, out3);
    assert!(err3.is_empty());
    assert_eq!(std::fs::read(&punct).unwrap(), err1);

    // The rows: header, one per point, inside = 0 with empty columns.
    let (ws, map) = &maps()[0];
    let mut rdr = csv::ReaderBuilder::new().has_headers(true).from_reader(out1.as_slice());
    assert_eq!(rdr.headers().unwrap().iter().collect::<Vec<_>>().join(","), HEADER);
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 21 * 21);
    let (mut inside, mut outside) = (0, 0);
    for r in &rows {
        let num = |i: usize| r[i].parse::<f64>().unwrap();
        let p = [num(0), num(1)];
        if ws.is_free(p) {
            assert_eq!(&r[2], "1");
            let (q, j) = map.eval(Vector2::new(p[0], p[1]));
            assert_eq!(
                [num(3), num(4), num(5), num(6), num(7), num(8)],
                [q.x, q.y, j[(0, 0)], j[(0, 1)], j[(1, 0)], j[(1, 1)]]
            );
            inside += 1;
        } else {
            assert_eq!(&r[2], "0");
            assert!((3..9).all(|i| r[i].is_empty()));
            outside += 1;
        }
    }
    assert!(inside > 200 && outside > 50);
    // One `k,Qx,Qy` line per obstacle, equal to the map's punctures.
    let lines: Vec<String> = String::from_utf8(err1).unwrap().lines().map(String::from).collect();
    assert_eq!(lines.len(), ws.obstacles.len());
    for (k, line) in lines.iter().enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f[0], k.to_string());
        assert_eq!(
            [f[1].parse::<f64>().unwrap(), f[2].parse::<f64>().unwrap()],
            [map.punctures()[k].x, map.punctures()[k].y]
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn probe_rejects_a_bad_points_row_naming_the_file_and_line() {
    let dir = temp_dir("probe-bad");
    let points = dir.join("bad.csv");
    std::fs::write(&points, "x,y\n0,0\n1,two\n").unwrap();
    let ws = workspace_path("thesis_square.toml");
    let (code, out, err) = probe_cmd(&ws, &points, None);
    let err = String::from_utf8_lossy(&err).to_string();
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("bad.csv: line 3: "), "{err}");
    assert!(out.is_empty(), "nothing is written before the input is known to be good");
    std::fs::write(&points, "0,0\n1,2,3\n").unwrap();
    let (code, _, err) = probe_cmd(&ws, &points, None);
    assert!(code == Some(2) && String::from_utf8_lossy(&err).contains("bad.csv: line 2: "), "{}", String::from_utf8_lossy(&err));
    let (code, _, err) = probe_cmd(&dir.join("missing.toml"), &points, None);
    assert!(code == Some(2) && String::from_utf8_lossy(&err).contains("missing.toml"), "{}", String::from_utf8_lossy(&err));
    let _ = std::fs::remove_dir_all(&dir);
}
