//! `[cost] objective = ["length"]` (DESIGN.md section 16) end to end on
//! the thesis square: every row says which objective scored it, `cost` is
//! the path's length in metres, and the planners that optimise length
//! come within 1% of the closed-form shortest path (tangents and an arc);
//! `optimal`, exact under length by default, equals it to 1e-9, and fast
//! marching, its opt-in cross-check, agrees within its grid error.

use hapf_proto::fixtures::{thesis_job_with, THESIS_GOAL, THESIS_STARTS};
use hapf_proto::geometry::{dist, Point};
use hapf_proto::job::{CeilingParams, Job, Method, Objective, OptimalParams, OptimalSolver, Planner, PrmParams, RrtParams, RunRow, Status};
use hapf_worker::harness;
use std::fs;
use std::path::Path;
use std::process::Command;

/// The shortest path from a to b around one disk (c, r) that blocks the
/// segment ab, when no other obstacle is in the way: two tangents and the
/// arc between their touching points,
///   L = √(|ac|² − r²) + √(|bc|² − r²) + r (∠acb − acos(r/|ac|) − acos(r/|bc|)),
/// written here independently of the planners.
fn around_disk(a: Point, b: Point, c: Point, r: f64) -> f64 {
    let (da, db) = (dist(a, c), dist(b, c));
    let (ca, cb) = ([a[0] - c[0], a[1] - c[1]], [b[0] - c[0], b[1] - c[1]]);
    // atan2, not acos of the cosine: at ∠acb = π (starts 1 and 3 aim
    // through the centre) acos loses half the digits (2e-8 rad).
    let angle = (ca[0] * cb[1] - ca[1] * cb[0]).abs().atan2(ca[0] * cb[0] + ca[1] * cb[1]);
    (da * da - r * r).sqrt() + (db * db - r * r).sqrt() + r * (angle - (r / da).acos() - (r / db).acos())
}

/// The thesis starts' shortest lengths to (1, 1): starts 0, 1 and 3 wrap
/// one disk each (the other disks are clear of the wrap, checked by the
/// planners' agreement below), start 2 is a free straight line.
fn shortest() -> [f64; 4] {
    let s = THESIS_STARTS;
    [
        around_disk(s[0], THESIS_GOAL, [-2.0, 0.5], 1.0),
        around_disk(s[1], THESIS_GOAL, [0.5, 2.5], 0.8),
        dist(s[2], THESIS_GOAL),
        around_disk(s[3], THESIS_GOAL, [2.5, -1.5], 1.0),
    ]
}

fn job(objective: Objective) -> Job {
    let mut j = thesis_job_with(vec![
        Planner::RrtStar(RrtParams { iterations: 20_000, ..RrtParams::DEFAULT }),
        Planner::PrmStar(PrmParams { milestones: 20_000 }),
        Planner::Optimal(OptimalParams { resolution: 0.01, ..OptimalParams::DEFAULT }),
        Planner::Ceiling(CeilingParams::DEFAULT),
        Planner::default_for(Method::Harmonic),
    ]);
    j.objective = objective;
    j.id = j.content_id().unwrap();
    j
}

fn rows(j: &Job) -> Vec<RunRow> {
    let rows = harness::run(j).rows;
    assert_eq!(rows.len(), 5 * THESIS_STARTS.len());
    rows
}

#[test]
fn under_length_cost_is_metres_and_the_optimisers_are_within_one_percent_of_the_closed_form() {
    let l_star = shortest();
    assert!((l_star[0] - 5.4367).abs() < 1e-4 && (l_star[2] - 5.0).abs() < 1e-15, "{l_star:?}");
    for r in rows(&job(Objective::Length)) {
        let what = format!("{} from start {}", r.method.name(), r.start_index);
        assert_eq!(r.objective, Objective::Length, "{what}");
        assert!(r.status == Status::Ok && r.reached, "{what}: {} {}", r.status.name(), r.reason);
        // A path's cost is its length; a rollout's is its trajectory closed
        // to the goal from where it stopped.
        let closed = r.path_length + if r.method == Method::Harmonic || r.method == Method::Ceiling { r.final_distance } else { 0.0 };
        if r.method == Method::Optimal {
            // The exact length; the polyline samples its arcs just outside
            // the disks, so it is a little longer.
            assert!(r.cost <= closed && closed <= r.cost * (1.0 + 1e-4), "{what}: cost {} against its polyline {closed}", r.cost);
        } else {
            assert!((r.cost - closed).abs() <= 1e-12 * closed, "{what}: cost {} against length {closed}", r.cost);
        }
        let l = l_star[r.start_index];
        assert!(r.cost >= l * (1.0 - 1e-9), "{what}: {} is shorter than the shortest path {l}", r.cost);
        let bound = match r.method {
            Method::Optimal => 1e-9,
            Method::RrtStar | Method::PrmStar | Method::Ceiling => 1e-2,
            // The untrained field optimises nothing: only that it flies.
            _ => f64::INFINITY,
        };
        assert!(r.cost <= l * (1.0 + bound), "{what}: {} against the shortest {l} (+{:.3}%)", r.cost, 100.0 * (r.cost / l - 1.0));
    }
}

#[test]
fn the_objective_changes_what_is_scored_and_quadratic_rows_say_so() {
    let (len, quad) = (rows(&job(Objective::Length)), rows(&job(Objective::Quadratic)));
    for (a, b) in len.iter().zip(&quad) {
        assert_eq!((a.method, a.start_index), (b.method, b.start_index));
        assert_eq!(b.objective, Objective::Quadratic);
        // Under J the cost is J_path, not the length (β = ρ = ū = 1: J is
        // tens, the lengths a few metres).
        assert!(b.cost > 2.0 * b.path_length, "{} from {}: J {} against length {}", b.method.name(), b.start_index, b.cost, b.path_length);
    }
}

#[test]
fn fast_marching_under_length_is_the_cross_check_within_its_grid_error() {
    let mut j = thesis_job_with(vec![Planner::Optimal(OptimalParams { resolution: 0.01, solver: OptimalSolver::FastMarching, ..OptimalParams::DEFAULT })]);
    j.objective = Objective::Length;
    j.id = j.content_id().unwrap();
    let l_star = shortest();
    for r in harness::run(&j).rows {
        let l = l_star[r.start_index];
        assert!(r.status == Status::Ok && r.reached, "{}", r.reason);
        // T(start) (extrapolated) and the descended path's length: within
        // 0.1% at 0.01 m (measured 0.00-0.04%), the path never shorter than
        // the exact optimum.
        assert!((r.cost_native / l - 1.0).abs() < 1e-3, "start {}: T {} against {l}", r.start_index, r.cost_native);
        // Its own estimate of that error, |T_h − T_2h|, bounds it: the
        // extrapolated J* is within grid_error of the exact length, up to
        // rounding (start 2 runs along a grid line, where both grids are
        // exact but for 3e-11 of accumulated rounding).
        assert!(r.grid_error > 0.0 && r.grid_error < 0.01 * l, "start {}: grid error {}", r.start_index, r.grid_error);
        assert!((r.cost_native - l).abs() <= r.grid_error + 1e-9 * l, "start {}: T {} is {} from {l}, beyond its grid error {}", r.start_index, r.cost_native, (r.cost_native - l).abs(), r.grid_error);
        assert!(r.cost >= l * (1.0 - 1e-9) && r.cost < l * 1.001, "start {}: path {} against {l}", r.start_index, r.cost);
    }
}

/// `coordinator plan` under length, then `export`: every output says what
/// `cost` is. report.md's first line names the objective, its gap section
/// calls J* exact with no grid error, summary.csv carries the optimum's
/// grid error (0), the anytime plot's cost axis is a length, and OMPL's
/// logs name it in the experiment (their first line is the library's).
#[test]
fn every_output_under_length_says_so() {
    let dir = std::env::temp_dir().join(format!("hapf-length-outputs-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    fs::write(dir.join("workspace.toml"), hapf_proto::fixtures::THESIS_SQUARE_TOML).unwrap();
    let sweep = "name = \"length outputs\"\nworkspace = \"workspace.toml\"\ngoal = [1.0, 1.0]\nstarts = [[-4.0, 0.0], [1.0, -4.0]]\n\
                 methods = [\"rrt_star\", \"optimal\"]\nseeds = [0]\n[cost]\nobjective = [\"length\"]\nbeta = [1.0]\nrho = [1.0]\nu_max = [1.0]\n\
                 [rrt_star]\niterations = 2000\n";
    fs::write(dir.join("sweep.toml"), sweep).unwrap();
    let run = |args: &[&Path]| {
        let o = Command::new(env!("CARGO_BIN_EXE_coordinator")).args(args).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let out = dir.join("out");
    run(&[Path::new("plan"), &dir.join("sweep.toml"), Path::new("--out"), &out]);
    let report = fs::read_to_string(out.join("report.md")).unwrap();
    assert_eq!(report.lines().next().unwrap(), "# hapf report: length outputs (cost = path length)");
    assert!(report.contains("| J* (exact) | grid error | gap |") && report.contains("J* is the exact shortest length"), "{report}");
    let summary = fs::read_to_string(out.join("summary.csv")).unwrap();
    let head: Vec<&str> = summary.lines().next().unwrap().split(',').collect();
    let (m, e) = (head.iter().position(|h| *h == "method").unwrap(), head.iter().position(|h| *h == "optimal_grid_error").unwrap());
    for line in summary.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells[e], "0", "{} has the exact optimum's grid error", cells[m]);
    }
    let anytime = fs::read_dir(out.join("plots")).unwrap().map(|e| e.unwrap().path()).find(|p| p.file_name().unwrap().to_string_lossy().starts_with("anytime_")).expect("an anytime plot");
    let svg = fs::read_to_string(anytime).unwrap();
    assert!(svg.contains("cost = path length [m]") && !svg.contains("J_path"), "the anytime plot's cost axis");
    let logs = dir.join("logs");
    run(&[Path::new("export"), &out, Path::new("--ompl-log"), &logs]);
    for log in fs::read_dir(&logs).unwrap() {
        let text = fs::read_to_string(log.unwrap().path()).unwrap();
        let experiment = text.lines().nth(1).unwrap();
        assert!(experiment.starts_with("Experiment length_outputs_length_start"), "{experiment}");
        assert!(text.lines().any(|l| l == "objective TEXT = length"), "{text}");
    }
    let _ = fs::remove_dir_all(&dir);
}
