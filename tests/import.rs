//! `coordinator import ompl-circles` on OMPL's own files
//! (tests/fixtures/ompl_circles/): the workspace holds every disk inside
//! bounds grown by the margin, the sweep every query in file order, the
//! shipped experiments/ompl_circles.toml is that output, and the output
//! runs. Bad files are in the bad-input corpus (tests/bad_inputs/import_*).

mod common;

use hapf_proto::job::{Method, Status};
use hapf_proto::workspace::Obstacle;
use hapf_proto::sweep::Sweep;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

const COORDINATOR: &str = env!("CARGO_BIN_EXE_coordinator");

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/ompl_circles").join(name)
}

fn import(out: &Path, margin: &str) -> std::process::Output {
    Command::new(COORDINATOR)
        .args(["import", "ompl-circles"])
        .arg(fixture("circle_obstacles.txt"))
        .arg(fixture("circle_queries.txt"))
        .arg("--out")
        .arg(out)
        .args(["--margin", margin])
        .output()
        .unwrap()
}

/// The file's data lines split into fields (after `skip` header lines).
fn fields(name: &str, skip: usize) -> Vec<Vec<String>> {
    let text = fs::read_to_string(fixture(name)).unwrap();
    text.lines().skip(skip).filter(|l| !l.trim().is_empty()).map(|l| l.split_whitespace().map(String::from).collect()).collect()
}

/// An empty scratch folder `hapf-<name>-<pid>`.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hapf-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_import_holds_every_disk_and_query_and_is_the_shipped_experiment() {
    let dir = scratch("import");
    let out = dir.join("ompl_circles");
    let o = import(&out, "1");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let sweep = Sweep::load(&out.join("sweep.toml")).unwrap();
    let ws = &sweep.workspace;

    // Every disk, as the file gives it, and the bounds 1 m beyond them
    // (OMPL's own box is [2, 66] x [-4.6, 62]).
    let disks = fields("circle_obstacles.txt", 2);
    assert_eq!(ws.obstacles.len(), 70);
    for (d, o) in disks.iter().zip(&ws.obstacles) {
        let n = |i: usize| d[i].parse::<f64>().unwrap();
        assert_eq!(o, &Obstacle::Disk { center: [n(1), n(2)], radius: n(3) }, "disk {}", d[0]);
    }
    assert_eq!(ws.bbox(), [2.0 - 1.0, -4.6 - 1.0, 66.0 + 1.0, 62.0 + 1.0]);

    // Every query in file order: start_index i is OMPL's query i.
    let lines = fields("circle_queries.txt", 0);
    assert_eq!(sweep.queries.len(), 100);
    for (i, q) in sweep.queries.iter().enumerate() {
        let (s, g) = (&lines[2 * i], &lines[2 * i + 1]);
        assert_eq!((s[0].as_str(), s[1].as_str(), g[0].as_str(), g[1].as_str()), (i.to_string().as_str(), "start:", i.to_string().as_str(), "goal:"));
        let p = |l: &Vec<String>| [l[2].parse::<f64>().unwrap(), l[3].parse::<f64>().unwrap()];
        assert_eq!((q.start, q.goal), (p(s), p(g)), "query {i}");
    }
    assert_eq!(sweep.goals().len(), 100, "OMPL's 100 goals are distinct: a set of jobs each");
    // Every job of the default sweep fits the host's default memory limit.
    let jobs = hapf_coordinator::expand::expand(&sweep).unwrap();
    hapf_proto::resources::check_sweep(&sweep.file, sweep.service.max_job_memory, &jobs).unwrap();

    // The shipped experiment is this output, its workspace moved under workspaces/.
    let shipped = Sweep::load(&common::experiments("ompl_circles.toml")).unwrap();
    assert_eq!((shipped.queries == sweep.queries, &shipped.workspace.obstacles, shipped.workspace.bbox()), (true, &ws.obstacles, ws.bbox()));
    assert_eq!(shipped.methods, sweep.methods);
    let few = Sweep::load(&common::experiments("ompl_circles_few.toml")).unwrap();
    assert_eq!(few.queries, sweep.queries[..4]);

    // An import never overwrites: the same --out again is refused, unchanged.
    let before = fs::read(out.join("sweep.toml")).unwrap();
    let again = import(&out, "1");
    assert_eq!(again.status.code(), Some(2));
    assert_eq!(fs::read(out.join("sweep.toml")).unwrap(), before);
    let _ = fs::remove_dir_all(&dir);
}

/// Plans the baselines on the first two queries (lines holding `marker`)
/// of the imported sweep in `out`, at the small budgets of `tail` (a
/// `[cost]` and the baselines' sections), and returns the rows.
fn plan_baselines(out: &Path, res: &Path, marker: &str, tail: &str) -> Vec<hapf_proto::job::RunRow> {
    let text = fs::read_to_string(out.join("sweep.toml")).unwrap();
    let baselines: Vec<String> = Method::baselines().map(|m| format!("\"{}\"", m.name())).collect();
    let head: Vec<String> = text
        .split("queries = [")
        .next()
        .unwrap()
        .lines()
        .map(|l| if l.starts_with("methods = ") { format!("methods = [{}]", baselines.join(", ")) } else { l.to_string() })
        .collect();
    let queries: Vec<&str> = text.lines().filter(|l| l.contains(marker)).take(2).collect();
    let small = format!("{}\nqueries = [\n{}\n]\n{tail}", head.join("\n"), queries.join("\n"));
    fs::write(out.join("small.toml"), small).unwrap();
    let o = Command::new(COORDINATOR).arg("plan").arg(out.join("small.toml")).arg("--out").arg(res).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = hapf_report::output::read_runs(&res.join("runs.csv"), false).unwrap();
    assert_eq!(rows.len(), 2 * baselines.len());
    rows
}

#[test]
fn the_imported_sweep_runs() {
    let dir = scratch("import-run");
    let out = dir.join("circles");
    assert!(import(&out, "2").status.success());
    // Two of its queries, with the baselines at small budgets (no map to build).
    let tail = "[cost]\nbeta = [1.0]\nrho = [1.0]\nu_max = [1.0]\n[rrt_star]\niterations = 3000\n[prm_star]\nmilestones = [3000]\n[optimal]\nresolution = 0.1\n";
    let rows = plan_baselines(&out, &dir.join("res"), "# OMPL query", tail);
    let sweep = Sweep::load(&out.join("sweep.toml")).unwrap();
    for r in &rows {
        let q = sweep.queries[r.start_index];
        assert_eq!(([r.start_x, r.start_y], [r.goal_x, r.goal_y]), (q.start, q.goal));
        assert_eq!(r.status, Status::Ok, "{} {}: {}", r.method.name(), r.start_index, r.reason);
        if r.method == Method::Optimal {
            assert!(r.reached && r.cost.is_finite(), "the optimum reaches query {}", r.start_index);
        }
    }
    assert!(fs::read_to_string(dir.join("res/report.md")).unwrap().contains("prm_star"));
    let _ = fs::remove_dir_all(&dir);
}

/// `coordinator import ARGS... --out OUT` on the grid fixtures (tests/fixtures/<format>/).
fn import_grid(format: &str, files: &[&str], extra: &[&str], out: &Path) -> std::process::Output {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures").join(format);
    let mut cmd = Command::new(COORDINATOR);
    cmd.args(["import", format]);
    for (i, f) in files.iter().enumerate() {
        if i > 0 {
            cmd.arg("--scen");
        }
        cmd.arg(dir.join(f));
    }
    cmd.args(extra).arg("--out").arg(out).output().unwrap()
}

#[test]
fn a_movingai_map_with_scenarios_imports_and_plans() {
    let dir = scratch("import-movingai");
    let out = dir.join("tiny");
    let o = import_grid("movingai", &["tiny.map", "tiny.scen"], &["--resolution", "0.5"], &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("sweep.toml"));
    let sweep = Sweep::load(&out.join("sweep.toml")).unwrap();
    // The scenarios in file order, between cell centres ((x + 0.5)·R, (H - y - 0.5)·R), H = 10, R = 0.5.
    let c = |x: f64, y: f64| [(x + 0.5) * 0.5, (10.0 - y - 0.5) * 0.5];
    let want: Vec<_> = [((0.0, 0.0), (11.0, 0.0)), ((0.0, 9.0), (11.0, 4.0)), ((5.0, 5.0), (3.0, 6.0))].iter().map(|&(s, g)| (c(s.0, s.1), c(g.0, g.1))).collect();
    assert_eq!(sweep.queries.iter().map(|q| (q.start, q.goal)).collect::<Vec<_>>(), want);
    // Four obstacles: the 2 x 2 block, the T group and the two diagonal pairs
    // (the 2 x 2 block in the corner is part of the boundary).
    let ws = &sweep.workspace;
    assert_eq!(ws.obstacles.len(), 4);
    let e = 0.5 * hapf_coordinator::import::occupancy::EPS;
    assert_eq!(ws.bbox(), [e, e, 6.0 - e, 5.0 - e]);

    // The baselines on two of its queries, at small budgets.
    let tail = "[cost]\nbeta = [1.0]\nrho = [1.0]\nu_max = [1.0]\n[rrt_star]\niterations = 2000\n[prm_star]\nmilestones = [1000]\n[optimal]\nresolution = 0.02\n";
    let rows = plan_baselines(&out, &dir.join("res"), "# scen line", tail);
    for r in &rows {
        assert_eq!(r.status, Status::Ok, "{} {}: {}", r.method.name(), r.start_index, r.reason);
        if r.method == Method::Optimal {
            assert!(r.reached && r.cost.is_finite(), "the optimum reaches query {}", r.start_index);
        }
    }
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn a_ros_map_imports_its_largest_free_region_with_random_starts() {
    let dir = scratch("import-ros");
    let out = dir.join("room");
    let o = import_grid("ros", &["room.yaml"], &[], &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let sweep = Sweep::load(&out.join("sweep.toml")).unwrap();
    let ws = &sweep.workspace;
    // The 8 x 6 free pixels inside the walls, 0.5 m each, from the origin (-3, -2.5):
    // columns 2..10 are x in [-2, 2], rows 2..8 of 10 are y in [-1.5, 1.5].
    let e = 0.5 * hapf_coordinator::import::occupancy::EPS;
    let b = ws.bbox();
    for (got, want) in b.iter().zip([-2.0 + e, -1.5 + e, 2.0 - e, 1.5 - e]) {
        assert!((got - want).abs() < 1e-12, "{b:?}");
    }
    assert_eq!((ws.boundary.len(), ws.obstacles.len()), (4, 1), "the room and the 2 x 2 block in it");
    assert_eq!(sweep.queries.len(), hapf_coordinator::import::occupancy::RANDOM_STARTS);
    assert!(sweep.queries.iter().all(|q| q.goal == sweep.queries[0].goal && ws.is_free(q.start)));
    let _ = fs::remove_dir_all(&dir);
}

/// The map of [`a_ros_map_written_here_round_trips_in_world_coordinates`]:
/// 12 x 9 pixels, free (254) but for an occupied 3 x 2 block (0) at
/// columns 4..7, rows 3..5, and an unknown 2 x 1 block (180: p = 0.29,
/// between the thresholds) at columns 8..10, row 6; row 0 is the top.
const ROS_W: usize = 12;
const ROS_H: usize = 9;
const ROS_BLOCKS: [[usize; 4]; 2] = [[4, 3, 7, 5], [8, 6, 10, 7]];

fn ros_pixel(c: usize, r: usize) -> u8 {
    match ROS_BLOCKS.iter().position(|b| (b[0]..b[2]).contains(&c) && (b[1]..b[3]).contains(&r)) {
        Some(0) => 0,
        Some(_) => 180,
        None => 254,
    }
}

/// Writes `<name>.pgm` (binary P5) and `<name>.yaml` with the origin and
/// resolution given, as map_server's map_saver does; returns the YAML path.
fn write_ros_map(dir: &Path, name: &str, origin: [f64; 2], resolution: f64) -> PathBuf {
    let mut pgm = format!("P5\n# written by tests/import.rs\n{ROS_W} {ROS_H}\n255\n").into_bytes();
    pgm.extend((0..ROS_H).flat_map(|r| (0..ROS_W).map(move |c| ros_pixel(c, r))));
    fs::write(dir.join(format!("{name}.pgm")), pgm).unwrap();
    let yaml = format!(
        "image: {name}.pgm\nresolution: {resolution}\norigin: [{}, {}, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
        origin[0], origin[1]
    );
    let path = dir.join(format!("{name}.yaml"));
    fs::write(&path, yaml).unwrap();
    path
}

/// The world rectangle of pixel block [c0, r0, c1, r1) (columns, rows
/// from the top): x from the origin right, y from the origin up, the
/// image's bottom row at the origin.
fn world_rect(b: [usize; 4], origin: [f64; 2], res: f64) -> [f64; 4] {
    [origin[0] + b[0] as f64 * res, origin[1] + (ROS_H - b[3]) as f64 * res, origin[0] + b[2] as f64 * res, origin[1] + (ROS_H - b[1]) as f64 * res]
}

/// Whether p is strictly inside rect r shrunk by `by`.
fn inside(p: [f64; 2], r: [f64; 4], by: f64) -> bool {
    p[0] > r[0] + by && p[0] < r[2] - by && p[1] > r[1] + by && p[1] < r[3] - by
}

/// A map_server pair written here, imported at two origins, planned under
/// length: the workspace, the starts and every path stand where `origin`
/// and `resolution` put the pixels (checked against the pixels, not the
/// importer's polygons), no path point enters a blocked pixel (occupied
/// or unknown), and moving the origin moves everything by it and keeps
/// every exact optimum's length.
#[test]
fn a_ros_map_written_here_round_trips_in_world_coordinates() {
    let dir = scratch("import-ros-roundtrip");
    let res = 0.25;
    let origins = [[-3.2, 1.7], [10.05, -4.4]];
    let mut planned = Vec::new();
    for (k, origin) in origins.iter().enumerate() {
        let yaml = write_ros_map(&dir, &format!("map{k}"), *origin, res);
        let out = dir.join(format!("ws{k}"));
        let o = Command::new(COORDINATOR).args(["import", "ros"]).arg(&yaml).arg("--out").arg(&out).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let sweep = Sweep::load(&out.join("sweep.toml")).unwrap();
        let ws = &sweep.workspace;
        // The image's border pixels are free: the outer boundary is the
        // image's world rectangle, less EPS cells (beyond the map is
        // blocked, and blocked cells grow by EPS).
        let grow = hapf_coordinator::import::occupancy::EPS * res;
        let image = world_rect([0, 0, ROS_W, ROS_H], *origin, res);
        for (got, want) in ws.bbox().iter().zip([image[0] + grow, image[1] + grow, image[2] - grow, image[3] - grow]) {
            assert!((got - want).abs() < 1e-9, "bbox {:?} against the image at {origin:?}: {image:?}", ws.bbox());
        }
        // One obstacle per blocked block, its pixels grown by EPS cells.
        assert_eq!(ws.obstacles.len(), ROS_BLOCKS.len());
        for b in ROS_BLOCKS {
            let want = world_rect(b, *origin, res);
            let want = [want[0] - grow, want[1] - grow, want[2] + grow, want[3] + grow];
            assert!(
                ws.obstacles.iter().any(|o| o.bbox().iter().zip(want).all(|(g, w)| (g - w).abs() < 1e-9)),
                "no obstacle at the pixels {b:?} = {want:?}"
            );
        }
        // Plan the baselines that optimise length on the sweep's own starts.
        let text = fs::read_to_string(out.join("sweep.toml")).unwrap();
        let text = text
            .lines()
            .map(|l| if l.starts_with("methods = ") { "methods = [\"rrt_star\", \"optimal\"]".to_string() } else { l.to_string() })
            .collect::<Vec<_>>()
            .join("\n")
            .replace("[cost]\n", "[cost]\nobjective = [\"length\"]\n")
            + "\n[rrt_star]\niterations = 1500\n";
        fs::write(out.join("length.toml"), text).unwrap();
        let o = Command::new(COORDINATOR).arg("plan").arg(out.join("length.toml")).arg("--out").arg(out.join("res")).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let mut rows = hapf_report::output::read_runs(&out.join("res/runs.csv"), false).unwrap();
        rows.sort_by_key(|r| (r.method, r.start_index));
        assert_eq!(rows.len(), 2 * hapf_coordinator::import::occupancy::RANDOM_STARTS);
        let mut paths = Vec::new();
        for r in &rows {
            let what = format!("{} from start {} at origin {origin:?}", r.method.name(), r.start_index);
            assert!(r.status == Status::Ok && r.reached, "{what}: {}", r.reason);
            let traj = hapf_report::output::read_trajectory(&hapf_report::output::trajectory_path(&out.join("res"), &r.job, r.method, r.start_index), r.method, r.start_index).unwrap();
            let pts: Vec<[f64; 2]> = traj.points.iter().map(|p| [p[1], p[2]]).collect();
            // Every point of the path, sampled every millimetre, lies in
            // the image and in no blocked pixel (the exact optimum may
            // touch a pixel's corner: `grow` is its clearance there).
            for w in pts.windows(2) {
                let n = (hapf_proto::geometry::dist(w[0], w[1]) / 1e-3).ceil().max(1.0) as usize;
                for i in 0..=n {
                    let t = i as f64 / n as f64;
                    let p = [w[0][0] + t * (w[1][0] - w[0][0]), w[0][1] + t * (w[1][1] - w[0][1])];
                    assert!(inside(p, image, -1e-9), "{what}: {p:?} is off the image {image:?}");
                    for b in ROS_BLOCKS {
                        assert!(!inside(p, world_rect(b, *origin, res), 0.0), "{what}: {p:?} is in the blocked pixels {b:?}");
                    }
                }
            }
            assert!(r.cost >= hapf_proto::geometry::dist(pts[0], *pts.last().unwrap()) * (1.0 - 1e-12), "{what}: shorter than the straight line");
            paths.push((r.method, r.start_index, r.cost, pts));
        }
        planned.push(paths);
    }
    // The second origin moves everything by the offset; the exact optima keep their lengths.
    let d = [origins[1][0] - origins[0][0], origins[1][1] - origins[0][1]];
    for (a, b) in planned[0].iter().zip(&planned[1]) {
        assert_eq!((a.0, a.1), (b.0, b.1));
        let (sa, sb) = (a.3[0], b.3[0]);
        assert!((sb[0] - sa[0] - d[0]).abs() < 1e-9 && (sb[1] - sa[1] - d[1]).abs() < 1e-9, "start {} moved by {:?}", a.1, [sb[0] - sa[0], sb[1] - sa[1]]);
        if a.0 == Method::Optimal {
            assert!((a.2 - b.2).abs() < 1e-9 * a.2, "start {}: exact length {} at one origin, {} at the other", a.1, a.2, b.2);
            assert_eq!(a.3.len(), b.3.len());
            for (p, q) in a.3.iter().zip(&b.3) {
                assert!((q[0] - p[0] - d[0]).abs() < 1e-9 && (q[1] - p[1] - d[1]).abs() < 1e-9, "start {}: path point {p:?} against {q:?}", a.1);
            }
        }
    }
    let _ = fs::remove_dir_all(&dir);
}
