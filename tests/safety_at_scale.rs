//! Safety at scale (issue 7): 1,000 seeded random starts, half on the
//! thesis workspace and half on the non-convex one, with the trained
//! `offline` policy at the sweep defaults and the default 3000 s limit.
//! Every trajectory must keep min_clearance > 0 (the thesis's safety
//! claim, Proposition 2, which holds for any k > 0). Reaching the goal is
//! not asserted for the trained field: every start that fails to reach it
//! is listed with its reason (a stall names a false equilibrium of the
//! field; a time limit names a slow field), not hidden.

use hapf_proto::fixtures::{thesis_job, thesis_workspace};
use hapf_proto::job::{Method, Status};
use hapf_proto::workspace::Workspace;
use hapf_worker::run_job::run_job;

mod common;
use common::{nonconvex_ws, random_starts};

fn check(name: &str, ws: Workspace, goal: [f64; 2], seed: u64) {
    let starts = random_starts(&ws, 500, seed);
    let mut job = thesis_job(vec![Method::Offline]);
    (job.workspace, job.goal) = (ws, goal);
    job.set_starts(starts);
    job.id = job.content_id().unwrap();
    let out = run_job(&job);
    assert_eq!(out.rows.len(), 500);
    let unreached: Vec<_> = out.rows.iter().filter(|r| !r.reached).collect();
    println!("{name}: offline reached the goal from {} of 500 starts", 500 - unreached.len());
    for r in &unreached {
        println!("  from ({:.4}, {:.4}): {}", r.start_x, r.start_y, r.reason);
    }
    for r in &out.rows {
        assert_eq!(r.status, Status::Ok, "from ({}, {}): {}", r.start_x, r.start_y, r.reason);
        assert!(r.min_clearance > 0.0, "from ({}, {}) the path touched an obstacle (clearance {})", r.start_x, r.start_y, r.min_clearance);
        assert!(r.reached || !r.reason.is_empty(), "an unreached row must say why");
    }
}

#[test]
fn offline_trajectories_keep_positive_clearance_from_500_thesis_starts() {
    check("thesis", thesis_workspace(), [1.0, 1.0], 1001);
}

#[test]
fn offline_trajectories_keep_positive_clearance_from_500_nonconvex_starts() {
    check("nonconvex", nonconvex_ws(), [1.5, 1.5], 1002);
}
