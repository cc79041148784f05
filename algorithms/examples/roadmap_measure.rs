//! Measures method `roadmap` (and `harmonic` beside it) from a set of starts
//! of one workspace, against the fast-marching value T at 0.02 m: the
//! measurement behind `RoadmapParams::DEFAULT` (issue 20; the sweep wiring
//! is the lead's).
//!
//! `roadmap_measure WORKSPACE.toml GOAL_X GOAL_Y STARTS SEED [MIN_CLEARANCE]`
//! with STARTS a count of seeded random starts (`hapf_proto::starts`), or
//! `thesis` for the four thesis starts. Settings from the environment:
//! N, KNN, FIT, EPS, K, DELTA, EXACT, W (defaults: `RoadmapParams::DEFAULT`),
//! SEEDJOB (the training seed, 0). Prints one line per start, then the
//! median gap, how many reached, the least clearance, and timings.

use hapf_proto::job::{CostParams, HapfParams, MapParams, RolloutParams};
use hapf_proto::workspace::Workspace;
use hapf_algorithms::box_projection::ceiling::FmmCritic;
use hapf_algorithms::field::controller::{Controller, Harmonic};
use hapf_algorithms::box_projection::roadmap::{RoadmapParams, RoadmapPolicy};
use hapf_algorithms::field::rollout::{rollout, PolicyFlow};
use hapf_algorithms::map::harmonic_map::HarmonicMap;
use nalgebra::Vector2;
use rayon::prelude::*;
use std::time::Instant;

fn env<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// This thread's CPU time [s] (the plan and training times, unaffected by other load).
fn thread_cpu() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + 1e-9 * ts.tv_nsec as f64
}

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let ws = Workspace::load(std::path::Path::new(&a[0])).unwrap();
    let goal = [a[1].parse().unwrap(), a[2].parse().unwrap()];
    let starts = if a[3] == "thesis" {
        hapf_proto::fixtures::THESIS_STARTS.to_vec()
    } else {
        let clearance = a.get(5).map_or(0.2, |c| c.parse().unwrap());
        hapf_proto::starts::random_starts(&ws, a[3].parse().unwrap(), a[4].parse().unwrap(), clearance).unwrap()
    };
    let d = RoadmapParams::DEFAULT;
    let params = RoadmapParams {
        samples: env("N", d.samples),
        neighbours: env("KNN", d.neighbours),
        fit: env("FIT", d.fit),
        k_floor: env("EPS", d.k_floor),
        k_cap: env("K", d.k_cap),
        tikhonov: env("DELTA", d.tikhonov),
        exact_radius: env("EXACT", d.exact_radius),
        margin: d.margin,
        circulation: env("W", d.circulation),
    };
    let cost = CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 };
    let rp = RolloutParams { time_limit: env("TLIM", 600.0), ..RolloutParams::DEFAULT };
    let map = HarmonicMap::shared(&ws, &MapParams::DEFAULT).unwrap();
    let ctl = Controller::new(&*map, goal, &cost, HapfParams::DEFAULT.gamma).unwrap().with_circulation(params.circulation > 0.0);
    let t = Instant::now();
    let reference = FmmCritic::solve(&ws, goal, &cost, 0.02).unwrap();
    let fmm_s = t.elapsed().as_secs_f64();
    let (t, c) = (Instant::now(), thread_cpu());
    let policy = RoadmapPolicy::train(&ws, goal, &cost, env("SEEDJOB", 0), &params).unwrap();
    let (train_s, train_cpu) = (t.elapsed().as_secs_f64(), thread_cpu() - c);
    // V on the samples against the fast-marching T (where T is defined).
    let (xs, vs) = policy.critic.samples();
    let mut verr: Vec<f64> = xs.iter().zip(vs).filter_map(|(x, v)| reference.value(Vector2::new(x[0], x[1])).filter(|t| *t > 1.0).map(|t| v / t - 1.0)).collect();
    verr.sort_by(|a, b| a.total_cmp(b));
    let q = |f: f64| 100.0 * verr[((verr.len() - 1) as f64 * f) as usize];
    println!("V on {} samples vs T - 1: 10% {:+.2}%, median {:+.2}%, 90% {:+.2}%, 99% {:+.2}%, worst {:+.2}%", verr.len(), q(0.1), q(0.5), q(0.9), q(0.99), q(1.0));
    let with_harmonic = env("HARMONIC", 1) == 1;
    let rows: Vec<_> = starts
        .par_iter()
        .map(|&s| {
            let jstar = reference.value(Vector2::new(s[0], s[1])).unwrap_or(f64::NAN);
            let c = thread_cpu();
            let r = rollout(&PolicyFlow { ctl: &ctl, policy: &policy }, &ws, s, goal, &cost, &rp);
            let plan_s = thread_cpu() - c;
            let h = with_harmonic.then(|| rollout(&PolicyFlow { ctl: &ctl, policy: &Harmonic }, &ws, s, goal, &cost, &rp));
            (s, jstar, r, plan_s, h)
        })
        .collect();
    let mut gaps = Vec::new();
    let (mut reached, mut worse, mut least) = (0, 0, f64::INFINITY);
    for (s, jstar, r, plan_s, h) in &rows {
        let gap = r.cost / jstar - 1.0;
        let hgap = h.as_ref().map_or(f64::NAN, |h| if h.reached { h.cost / jstar - 1.0 } else { f64::INFINITY });
        if r.reached {
            reached += 1;
            gaps.push(gap);
        } else {
            gaps.push(f64::INFINITY);
        }
        if r.reached && hgap.is_finite() && gap > hgap {
            worse += 1;
        }
        least = least.min(r.min_clearance);
        println!(
            "({:7.3},{:7.3}) J*={:8.3} roadmap {:>9} clear {:.4} plan {:.4}s cpu, {} evals | harmonic {:>9} {} evals {}",
            s[0], s[1], jstar,
            if r.reached { format!("{:+.2}%", 100.0 * gap) } else { "FAIL".into() },
            r.min_clearance, plan_s, r.rhs_evals,
            if hgap.is_finite() { format!("{:+.2}%", 100.0 * hgap) } else { "-".into() },
            h.as_ref().map_or(0, |h| h.rhs_evals),
            if r.reached { String::new() } else { r.reason.clone() }
        );
    }
    let mean = gaps.iter().sum::<f64>() / gaps.len() as f64;
    gaps.sort_by(|a, b| a.total_cmp(b));
    let median = gaps[gaps.len() / 2];
    let plan: f64 = rows.iter().map(|r| r.3).sum();
    let evals: u64 = rows.iter().map(|r| r.2.rhs_evals).sum();
    println!(
        "SUMMARY {params:?}: median {:+.2}%, mean {:+.2}%, worst {:+.2}%, reached {reached}/{}, worse than harmonic {worse}, least clearance {least:.4}, train {train_s:.3}s ({train_cpu:.3}s cpu), plan {:.4}s cpu a start ({:.0} evals, {:.1} µs an eval), fmm {fmm_s:.2}s",
        100.0 * median,
        100.0 * mean,
        100.0 * gaps[gaps.len() - 1],
        rows.len(),
        plan / rows.len() as f64,
        evals as f64 / rows.len() as f64,
        1e6 * plan / evals as f64
    );
}
