//! Safety of the circulation class (issue 19, docs/circulation_safety.md).
//!
//! - The radial-dominance lemma, checked numerically near every puncture of
//!   two workspaces (the thesis square and the cluttered room): in the plane
//!   below the lemma's radius d_i*, and at real frames of the panel map near
//!   every obstacle, against the worst (k, w) of the box.
//! - Safety at scale: seeded random starts flown by `ceiling` at its default
//!   (circulation on), every one reached with clearance > 0. CI runs 40
//!   starts; the 1,000-start runs on three workspaces are #[ignore] and run by
//!   experiments/circulation_safety_at_scale.sh.
//!
//! Measured (2026-12-17, defaults K = W = 3·10⁷, δ = 1e-6, 0.01 m critic,
//! corner margin 0.01 m, the wall correction): thesis 1000 of 1000
//! reached, min clearance 0.011 m; forest 1000 of 1000, min clearance
//! 0.0058 m; nonconvex 1000 of 1000, min clearance 0.012 m. At K = W =
//! 30000 the U-room had 999: from (9.9364, 7.9432), 0.06 m from the
//! boundary corner (10, 8), where the class's speed vanishes, the capped
//! field slid along the walls for 15 s into the re-entrant corner (7, 3),
//! where the panel map is invalid. Before the wall correction (u*'s
//! component into a wall removed within 2h of it), the forest lost 4
//! starts at the sides of two disks where the staircased critic's u*
//! points into the disk; with K = W = 1000 and no corner margin the forest
//! had 1000 and the U-room 998 (the same start and one more, both at its
//! re-entrant corners).

use hapf_proto::job::CeilingParams;
use hapf_proto::fixtures::{thesis_workspace, UNIT_COST};
use hapf_proto::job::{MapParams, Method, Planner, Status};
use hapf_proto::workspace::Workspace;
use hapf_algorithms::field::controller::{basis_vectors, vortex_vectors, Controller, PlaneMap, Tau};
use hapf_algorithms::map::harmonic_map::HarmonicMap;
use hapf_worker::run_job::run_job;
use nalgebra::{Matrix2xX, Vector2};

/// A file shipped under experiments/.
fn experiments(rel: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments").join(rel)
}

fn nonconvex_ws() -> Workspace {
    Workspace::load(&experiments("workspaces/nonconvex.toml")).unwrap()
}

/// `count` seeded starts with clearance > 0.05, uniform in the workspace
/// (as tests/common's helper).
fn random_starts(ws: &Workspace, count: usize, seed: u64) -> Vec<[f64; 2]> {
    hapf_algorithms::thesis::samples::uniform(ws, count, 0.05, seed, &|_| true).unwrap().iter().map(|p| [p.x, p.y]).collect()
}

const EPS: f64 = 0.05;
const K: f64 = CeilingParams::DEFAULT.k_cap;
const W: f64 = CeilingParams::DEFAULT.circulation;

fn cluttered_ws() -> Workspace {
    Workspace::load(&experiments("workspaces/cluttered.toml")).unwrap()
}

/// The radial coefficients (about V_i, direction e) of the plane velocity
/// J_f u = -[Σ_l k_l (gA)_l + Σ_j w_j τ r_j], divided by τ, at plane point f:
/// (a, b) with e·J_f u/τ = a·k + b·w.
fn radial_coefficients(f: Vector2<f64>, images: &[Vector2<f64>], e: Vector2<f64>) -> (Vec<f64>, Vec<f64>) {
    let tau: f64 = images.iter().map(|v| (f - v).norm_squared().tanh()).product();
    let thesis = Tau::thesis(images.len());
    let g = basis_vectors(f, images, &thesis);
    let r = vortex_vectors(f, images, &thesis);
    let a = (0..images.len()).map(|l| -e.dot(&(if l == 0 { g[0] } else { g[0] + g[l] })) / tau).collect();
    let b = r.iter().map(|rj| -e.dot(rj) / tau).collect();
    (a, b)
}

/// min over the box (α = 1) of a·k + b·w: a linear function, so the
/// minimum is at a vertex chosen coordinate by coordinate.
fn worst_case(a: &[f64], b: &[f64]) -> f64 {
    a.iter().map(|&al| (al * EPS).min(al * K)).sum::<f64>() - b.iter().map(|bj| bj.abs() * W).sum::<f64>()
}

/// δ_i and the lemma's B_i (α = 1) and d_i*.
fn lemma_bounds(images: &[Vector2<f64>], i: usize) -> (f64, f64, f64) {
    let m = (images.len() - 1) as f64;
    let delta = (0..images.len()).filter(|&j| j != i).map(|j| (images[i] - images[j]).norm()).fold(f64::INFINITY, f64::min);
    let b = 2.0 * m / delta * (2.0 * K + W);
    (delta, b, EPS * delta / (2.0 * m * (2.0 * K + W)))
}

fn check_radial_dominance(ws: &Workspace, goal: [f64; 2]) {
    // The default map: disks as exact circles. Part 2 needs a map valid
    // within 0.02 m of every obstacle, which a disk cut into panels is not
    // (`disks = "panels"`, 5 cm panels): 5 mm from the cluttered room's
    // disks det J_q ≤ 0 on 13% of the circle, near the polygon's vertices,
    // under uniform and feature panels alike. Feature panels turn that
    // polygon by half a side, which put a grid point 5.2 mm from disk 8 at
    // a vertex (det J_q 1e-7; under uniform panels 2e-3 at a mid-side), so
    // this test failed under feature panels with disks as panels (issue 28,
    // 070d122), with dense LU and GMRES alike.
    let map = HarmonicMap::build(ws, &MapParams::DEFAULT).unwrap();
    let ctl = Controller::new(&map, goal, &UNIT_COST, 1.0).unwrap().with_circulation(true);
    let images = ctl.images().to_vec();
    // 1. In the plane, below d_i*: the worst (k, w) still pushes away from V_i,
    //    and by at least the lemma's bound ε/d - B_i.
    for i in 1..images.len() {
        let (_, bi, dstar) = lemma_bounds(&images, i);
        for s in 0..12 {
            let d_want = dstar * 10f64.powf(-4.0 + 4.0 * s as f64 / 11.0) * 0.999;
            for t in 0..72 {
                let th = t as f64 * std::f64::consts::TAU / 72.0;
                // The offset as represented in floating point, and its own length.
                let f = images[i] + Vector2::new(th.cos(), th.sin()) * d_want;
                let d = (f - images[i]).norm();
                let e = (f - images[i]) / d;
                let (a, b) = radial_coefficients(f, &images, e);
                let worst = worst_case(&a, &b);
                assert!(worst > 0.0, "puncture {i}: the worst radial velocity at d = {d:e} < d* = {dstar:e} is {worst:e}");
                assert!(worst >= (EPS / d - bi) * (1.0 - 1e-6), "puncture {i}: {worst:e} below the lemma's bound {:e}", EPS / d - bi);
                // The vortex of V_i itself has no radial part.
                assert!(b[i].abs() <= 1e-6 * a[i].abs(), "puncture {i}: radial part {:e} of its own vortex", b[i]);
            }
        }
    }
    // 2. Real frames of the panel map near every obstacle (0 < clearance <
    //    0.02 m): mapped to the plane, the worst radial velocity about the
    //    nearest puncture obeys the lemma's inequality e·J_f u ≥ τα(ε/d - B_i).
    let mut near = vec![0usize; images.len()];
    let bb = ws.bbox();
    let (nx, ny) = (700, 700);
    for iy in 0..ny {
        for ix in 0..nx {
            let p = [bb[0] + (bb[2] - bb[0]) * (ix as f64 + 0.5) / nx as f64, bb[1] + (bb[3] - bb[1]) * (iy as f64 + 0.5) / ny as f64];
            let c = ws.clearance(p);
            if !(c > 0.0 && c < 0.02) {
                continue;
            }
            let pv = Vector2::new(p[0], p[1]);
            let (Some(fr), Some((f, jinv))) = (ctl.frame(pv), map.f_and_jf_inv(pv)) else { continue };
            let Some(jf) = jinv.try_inverse() else { continue };
            let (i, d) = (1..images.len()).map(|i| (i, (f - images[i]).norm())).min_by(|x, y| x.1.total_cmp(&y.1)).unwrap();
            let (delta, bi, _) = lemma_bounds(&images, i);
            if d > delta / 2.0 {
                continue;
            }
            near[i] += 1;
            let e = (f - images[i]) / d;
            let tau: f64 = images.iter().map(|v| (f - v).norm_squared().tanh()).product();
            let plane: Matrix2xX<f64> = jf * &fr.pm;
            let n = fr.k_len;
            let a: Vec<f64> = (0..n).map(|l| e.dot(&plane.column(l)) / (tau * fr.alpha)).collect();
            let b: Vec<f64> = (0..n).map(|j| e.dot(&plane.column(n + j)) / (tau * fr.alpha)).collect();
            let worst = worst_case(&a, &b);
            let bound = EPS / d - bi;
            assert!(worst >= bound - 1e-6 * (EPS / d + bi), "p = {p:?} near puncture {i}: {worst:e} < ε/d - B_i = {bound:e}");
        }
    }
    for (i, cnt) in near.iter().enumerate().skip(1) {
        assert!(*cnt > 0, "no frame near puncture {i} was checked");
    }
}

#[test]
fn radial_dominance_holds_near_every_puncture_of_the_thesis_square() {
    check_radial_dominance(&thesis_workspace(), [1.0, 1.0]);
}

#[test]
fn radial_dominance_holds_near_every_puncture_of_the_cluttered_room() {
    check_radial_dominance(&cluttered_ws(), [1.5, 1.5]);
}

/// `ceiling` at its defaults (circulation on) from `count` seeded random
/// starts: every one reached with clearance > 0; failures are listed with
/// their reasons before the assertion.
fn ceiling_at_scale(name: &str, ws: Workspace, goal: [f64; 2], count: usize, seed: u64) {
    assert!(CeilingParams::DEFAULT.circulation > 0.0);
    let mut job = hapf_proto::fixtures::thesis_job_with(vec![Planner::Ceiling(CeilingParams::DEFAULT)]);
    job.set_starts(random_starts(&ws, count, seed));
    (job.workspace, job.goal) = (ws, goal);
    job.id = job.content_id().unwrap();
    let out = run_job(&job);
    assert_eq!(out.rows.len(), count);
    let bad: Vec<_> = out.rows.iter().filter(|r| !(r.reached && r.status == Status::Ok && r.min_clearance > 0.0)).collect();
    println!("{name}: ceiling reached the goal with clearance > 0 from {} of {count} starts", count - bad.len());
    for r in &bad {
        println!("  from ({:.4}, {:.4}): clearance {:.5}, {}", r.start_x, r.start_y, r.min_clearance, r.reason);
    }
    let min = out.rows.iter().map(|r| r.min_clearance).fold(f64::INFINITY, f64::min);
    println!("{name}: minimum clearance {min:.5}");
    assert!(out.rows.iter().all(|r| r.method == Method::Ceiling));
    assert!(bad.is_empty(), "{} of {count} starts failed (listed above)", bad.len());
}

#[test]
fn ceiling_with_circulation_reaches_40_cluttered_starts_safely() {
    ceiling_at_scale("cluttered", cluttered_ws(), [1.5, 1.5], 40, 3101);
}

#[test]
#[ignore = "1,000 rollouts: run by experiments/circulation_safety_at_scale.sh"]
fn ceiling_with_circulation_reaches_1000_thesis_starts_safely() {
    ceiling_at_scale("thesis", thesis_workspace(), [1.0, 1.0], 1000, 3001);
}

#[test]
#[ignore = "1,000 rollouts: run by experiments/circulation_safety_at_scale.sh"]
fn ceiling_with_circulation_reaches_1000_nonconvex_starts_safely() {
    ceiling_at_scale("nonconvex", nonconvex_ws(), [1.5, 1.5], 1000, 3002);
}

#[test]
#[ignore = "1,000 rollouts: run by experiments/circulation_safety_at_scale.sh"]
fn ceiling_with_circulation_reaches_1000_forest_starts_safely() {
    let ws = Workspace::load(&experiments("workspaces/forest.toml")).unwrap();
    ceiling_at_scale("forest", ws, [1.0, 1.0], 1000, 3003);
}
