//! The HAPF method end to end on the real harmonic map (DESIGN.md sections
//! 4-8): agreement of the untrained controller with independent values,
//! the safety claim on random starts, and that training does something.

use hapf_proto::fixtures::{thesis_job, thesis_workspace, THESIS_STARTS};
use hapf_proto::job::*;
use hapf_proto::workspace::Workspace;
use hapf_worker::run_job::run_job;

mod common;
use common::{nonconvex_ws, random_starts};


const STARTS: [[f64; 2]; 4] = THESIS_STARTS;

fn thesis_ws() -> Workspace {
    thesis_workspace()
}

/// A job with the defaults of the sweep file (DESIGN.md section 10).
fn job(ws: Workspace, goal: [f64; 2], starts: Vec<[f64; 2]>, methods: Vec<Method>) -> Job {
    let mut j = thesis_job(methods);
    j.config = "test".into();
    (j.workspace, j.goal) = (ws, goal);
    j.set_starts(starts);
    j.id = j.content_id().unwrap();
    j
}

fn rows_of(out: &[RunRow], m: Method) -> Vec<&RunRow> {
    let mut r: Vec<&RunRow> = out.iter().filter(|r| r.method == m).collect();
    r.sort_by_key(|r| r.start_index);
    r
}

/// Method `harmonic` on the thesis scenario (β = γ = ρ = 1, ū = 1, goal
/// tolerance 1e-2). Source: reference/thesis_scenario.md, "The untrained
/// harmonic controller, from an independent numpy implementation"
/// (about 2800 panels, RK45 with rtol 1e-6, atol 1e-9).
/// Columns: cost (re-timed), cost_native, path length, min clearance.
const REFERENCE: [[f64; 4]; 4] = [
    [84.776, 896.50, 6.9308, 0.4330],
    [22.640, 176.86, 4.3995, 0.4466],
    [56.840, 283.23, 5.4968, 0.7893],
    [96.431, 709.66, 7.5394, 0.5669],
];

#[test]
fn harmonic_rows_match_the_independent_reference() {
    let out = run_job(&job(thesis_ws(), [1.0, 1.0], STARTS.to_vec(), vec![Method::Harmonic]));
    let rows = rows_of(&out.rows, Method::Harmonic);
    assert_eq!(rows.len(), 4);
    for (r, [cost, native, length, clearance]) in rows.iter().zip(REFERENCE) {
        println!(
            "start ({}, {}): cost {:.4} (ref {cost}), native {:.3} (ref {native}), length {:.4} (ref {length}), clearance {:.4} (ref {clearance}), time {:.1} s, max speed {:.4}",
            r.start_x, r.start_y, r.cost, r.cost_native, r.path_length, r.min_clearance, r.sim_time, r.max_speed
        );
    }
    for (r, [cost, native, length, clearance]) in rows.iter().zip(REFERENCE) {
        assert!(r.reached, "{}", r.reason);
        assert!((r.cost - cost).abs() <= 0.005 * cost, "cost {} vs {cost}", r.cost);
        assert!((r.path_length - length).abs() <= 0.005 * length, "length {} vs {length}", r.path_length);
        assert!((r.cost_native - native).abs() <= 0.01 * native, "native {} vs {native}", r.cost_native);
        assert!((r.min_clearance - clearance).abs() <= 0.01, "clearance {} vs {clearance}", r.min_clearance);
    }
}

/// The thesis's safety claim (Proposition 2), checked: from 200 random
/// starts, no harmonic or offline rollout leaves the free space, and every
/// harmonic rollout reaches the goal (Proposition 3: almost every start).
/// The offline reach rate is measured and printed, with every stall.
///
/// Convergence is a claim about the limit t → ∞, and near the outer
/// boundary the controller is very slow (|u| vanishes like (1 - |q|²)³
/// there), so starts within a few tenths of a metre of the boundary take
/// up to about 10⁴ s. The test therefore uses a 10⁵ s time limit instead
/// of the default 3000 s, and prints how many harmonic rollouts needed more
/// than 3000 s.
fn check_safety(name: &str, ws: Workspace, goal: [f64; 2], seed: u64) {
    let starts = random_starts(&ws, 200, seed);
    let t = std::time::Instant::now();
    let mut j = job(ws, goal, starts, vec![Method::Harmonic, Method::Offline]);
    j.rollout.time_limit = 1e5;
    let out = run_job(&j);
    let harmonic = rows_of(&out.rows, Method::Harmonic);
    let offline = rows_of(&out.rows, Method::Offline);
    assert_eq!(harmonic.len(), 200);
    assert_eq!(offline.len(), 200);
    let reached = offline.iter().filter(|r| r.reached).count();
    println!("{name}: 200 starts in {:.1} s; offline reached {reached}/200", t.elapsed().as_secs_f64());
    for r in offline.iter().filter(|r| !r.reached) {
        println!("  offline from ({:.4}, {:.4}) did not reach the goal: {}", r.start_x, r.start_y, r.reason);
    }
    let slow: Vec<&&RunRow> = harmonic.iter().filter(|r| r.reached && r.sim_time > 3000.0).collect();
    let longest = harmonic.iter().map(|r| r.sim_time).fold(0.0, f64::max);
    println!("  harmonic: {} of 200 needed more than 3000 s (longest {longest:.0} s)", slow.len());
    let worst = |rows: &[&RunRow]| rows.iter().map(|r| r.min_clearance).fold(f64::INFINITY, f64::min);
    println!("  min clearance: harmonic {:.4}, offline {:.4}", worst(&harmonic), worst(&offline));
    for r in harmonic.iter().chain(&offline) {
        assert_eq!(r.status, Status::Ok, "{} from ({}, {}): {}", r.method.name(), r.start_x, r.start_y, r.reason);
        assert!(r.min_clearance > 0.0, "{} from ({}, {}) touched an obstacle: {}", r.method.name(), r.start_x, r.start_y, r.min_clearance);
    }
    for r in &harmonic {
        assert!(r.reached, "harmonic from ({}, {}): {}", r.start_x, r.start_y, r.reason);
    }
}

#[test]
fn random_starts_are_safe_on_the_thesis_workspace() {
    check_safety("thesis", thesis_ws(), [1.0, 1.0], 11);
}

#[test]
fn random_starts_are_safe_on_the_nonconvex_workspace() {
    // The goal sits in the left end of the U's floor, so starts in the
    // right arm must turn two re-entrant corners.
    check_safety("nonconvex", nonconvex_ws(), [1.5, 1.5], 12);
}

/// Policy iteration improves the fit of the sampled HJB equation: the
/// Bellman residual |Xw + y|/|y| after the final iteration is below that
/// of iteration 0 (the harmonic policy α·1). Also prints the training
/// record and the offline rows (Lemma 4 is measured, not asserted).
#[test]
fn training_lowers_the_bellman_residual_on_the_thesis_scenario() {
    let out = run_job(&job(thesis_ws(), [1.0, 1.0], STARTS.to_vec(), vec![Method::Harmonic, Method::Offline]));
    let it = &out.training;
    assert!(it.len() >= 2, "{it:?}");
    for r in it {
        println!(
            "iteration {:2}: residual {:.4}, condition {:.3e}, mean V-V0 {:.2}, min V-V0 {:.2}, policy change {:.3e}, |w| {:.3e}",
            r.iteration, r.residual, r.condition, r.mean_v, r.min_v, r.policy_change, r.weight_norm
        );
    }
    let monotone = it.windows(2).all(|w| w[1].mean_v <= w[0].mean_v);
    println!("Lemma 4 (mean V non-increasing over iterations): {}", if monotone { "held" } else { "did not hold" });
    for (h, o) in rows_of(&out.rows, Method::Harmonic).iter().zip(rows_of(&out.rows, Method::Offline)) {
        println!(
            "start ({}, {}): cost harmonic {:.3} offline {:.3}; native harmonic {:.2} offline {:.2}; max speed offline {:.3}",
            h.start_x, h.start_y, h.cost, o.cost, h.cost_native, o.cost_native, o.max_speed
        );
        assert!(o.reached && o.min_clearance > 0.0, "{}", o.reason);
        assert_eq!(o.iterations as usize, it.len());
    }
    assert!(it.last().unwrap().residual < it[0].residual);
    assert!(out.value.as_ref().is_some_and(|v| v.value.iter().any(|x| x.is_finite()) && v.value.iter().any(|x| x.is_nan())));
}

/// The same job gives the same rows, timing columns aside.
#[test]
fn hapf_rows_are_deterministic() {
    let j = job(thesis_ws(), [1.0, 1.0], STARTS[..2].to_vec(), vec![Method::Harmonic, Method::Offline, Method::Online]);
    let strip = |mut rows: Vec<RunRow>| {
        for r in &mut rows {
            r.train_s = 0.0;
            r.plan_s = 0.0;
        }
        rows
    };
    let (a, b) = (run_job(&j), run_job(&j));
    // Debug text, because empty cells are NaN and NaN != NaN.
    assert_eq!(format!("{:?}", strip(a.rows)), format!("{:?}", strip(b.rows)));
    assert_eq!(a.training, b.training);
    assert_eq!(a.trajectories, b.trajectories);
}

/// A numerical failure in training fails the rows that need it, with the
/// reason, and the other methods still run.
#[test]
fn training_failure_fails_only_the_rows_that_need_it() {
    let mut j = job(thesis_ws(), [1.0, 1.0], STARTS[..1].to_vec(), vec![Method::Harmonic, Method::Offline, Method::Online]);
    for p in &mut j.methods {
        // G = 3: no spacing, the basis cannot be built.
        if let Planner::Offline(h) = p {
            h.grid = 3;
        }
        if let Planner::Online(o) = p {
            o.hapf.grid = 3;
            o.law.init = OnlineInit::Offline;
        }
    }
    let out = run_job(&j);
    let by = |m| rows_of(&out.rows, m)[0].clone();
    assert_eq!(by(Method::Harmonic).status, Status::Ok);
    assert!(by(Method::Harmonic).reached);
    for m in [Method::Offline, Method::Online] {
        let r = by(m);
        assert_eq!(r.status, Status::Failed);
        assert!(r.reason.contains("G >= 4"), "{}", r.reason);
    }
    assert!(out.value.is_none() && out.training.is_empty());
}

