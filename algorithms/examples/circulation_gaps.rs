//! Gaps of `ceiling` against J*, without the sweep wiring (issue 19): builds
//! the harmonic map, the `ceiling` policy at the given settings and rolls
//! out from each start; J* is `optimal`'s value, T(start) extrapolated from
//! 0.01 m and 0.02 m fast marching (`2 T_h - T_2h`, as the `optimal` rows'
//! `cost_native`), and the gap is cost / J* - 1, as in the summary.
//!
//! cargo run --release -p hapf-algorithms --example circulation_gaps -- \
//!     WORKSPACE.toml GX,GY (STARTS "x,y;x,y" | random:COUNT:SEED:MIN_CLEARANCE | corners:PER:SEED) \
//!     [res=0.01] [cap=1000] [circ=1000] [floor=0.05] [tik=1e-6] [corner=0.01] [band=0.2] [coarse=0.04] [opt=0.01]
//!
//! Prints one line per start (gap, clearance, its plan time: the start's
//! band critic and rollout, the rows' plan_s), then the median and worst
//! gap and the preparation time (the coarse solve, or the whole-grid
//! critic with band=0: the rows' train_s).

use hapf_proto::job::CeilingParams;
use hapf_proto::fixtures::UNIT_COST;
use hapf_proto::job::{MapParams, RolloutParams};
use hapf_proto::workspace::Workspace;
use hapf_algorithms::baselines::eikonal;
use hapf_algorithms::cost::Quadratic;
use hapf_algorithms::box_projection::ceiling::{CeilingPlan, CeilingPolicy};
use hapf_algorithms::field::controller::Controller;
use hapf_algorithms::field::rollout::{rollout, PolicyFlow};
use hapf_algorithms::map::harmonic_map::HarmonicMap;
use rayon::prelude::*;
use std::time::Instant;

fn pair(s: &str) -> [f64; 2] {
    let v: Vec<f64> = s.split(',').map(|x| x.trim().parse().expect("a number")).collect();
    [v[0], v[1]]
}

/// ṗ = u*(p) itself, outside any controller class (PURE=1): what the
/// critic alone would fly.
struct Pure<'a>(&'a CeilingPolicy);

impl hapf_algorithms::field::rollout::Flow for Pure<'_> {
    fn eval(&self, p: nalgebra::Vector2<f64>, _: &[f64], _: &mut [f64]) -> Option<(nalgebra::Vector2<f64>, f64)> {
        self.0.desired(p).map(|u| (u, 0.0))
    }
}

/// `per` seeded starts near every convex corner of the outer boundary:
/// at distances s and t, uniform in [0.03, 0.15] m, along its two edges
/// from the vertex (so within 0.15 m of both walls), where the class's
/// speed vanishes (the outer boundary maps to infinity in the plane).
fn corner_starts(ws: &Workspace, per: usize, seed: u64) -> Vec<[f64; 2]> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let b = &ws.boundary;
    let ccw = hapf_proto::geometry::signed_area(b) > 0.0;
    let n = b.len();
    let mut out = Vec::new();
    for i in 0..n {
        let (a, v, c) = (b[(i + n - 1) % n], b[i], b[(i + 1) % n]);
        let (e1, e2) = ([a[0] - v[0], a[1] - v[1]], [c[0] - v[0], c[1] - v[1]]);
        let turn = (v[0] - a[0]) * (c[1] - v[1]) - (v[1] - a[1]) * (c[0] - v[0]);
        if (turn > 0.0) != ccw {
            continue; // a re-entrant corner
        }
        let (l1, l2) = (e1[0].hypot(e1[1]), e2[0].hypot(e2[1]));
        for _ in 0..per {
            let (s, t) = (rng.random_range(0.03..0.15), rng.random_range(0.03..0.15));
            out.push([v[0] + s * e1[0] / l1 + t * e2[0] / l2, v[1] + s * e1[1] / l1 + t * e2[1] / l2]);
        }
    }
    out
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let ws = Workspace::load(std::path::Path::new(&args[0])).expect("the workspace loads");
    let goal = pair(&args[1]);
    let starts: Vec<[f64; 2]> = if let Some(r) = args[2].strip_prefix("random:") {
        let v: Vec<&str> = r.split(':').collect();
        hapf_proto::starts::random_starts(&ws, v[0].parse().unwrap(), v[1].parse().unwrap(), v[2].parse().unwrap()).unwrap()
    } else if let Some(r) = args[2].strip_prefix("corners:") {
        let v: Vec<&str> = r.split(':').collect();
        corner_starts(&ws, v[0].parse().unwrap(), v[1].parse().unwrap())
    } else {
        args[2].split(';').map(pair).collect()
    };
    let mut params = CeilingParams::DEFAULT;
    let mut opt = 0.01;
    for a in &args[3..] {
        let (k, v) = a.split_once('=').expect("key=value");
        let v: f64 = v.parse().expect("a number");
        match k {
            "res" => params.resolution = v,
            "cap" => params.k_cap = v,
            "circ" => params.circulation = v,
            "floor" => params.k_floor = v,
            "opt" => opt = v,
            "tik" => params.tikhonov = v,
            "corner" => params.corner_margin = v,
            "band" => params.band = v,
            "coarse" => params.coarse = v,
            _ => panic!("unknown setting {k}"),
        }
    }
    let cost = UNIT_COST;
    let q = Quadratic::new(&cost, goal);
    let (fine, coarse) = rayon::join(|| eikonal::solve(&ws, goal, &q, opt), || eikonal::solve(&ws, goal, &q, 2.0 * opt));
    let (fine, coarse) = (fine.expect("optimal solves"), coarse.expect("optimal solves"));
    let map = HarmonicMap::build(&ws, &MapParams::DEFAULT).expect("the map builds");
    let ctl = Controller::new(&map, goal, &cost, 1.0).expect("the controller builds").with_circulation(params.circulation > 0.0);
    let t = Instant::now();
    let plan = CeilingPlan::prepare(&ws, goal, &cost, &params).expect("ceiling prepares");
    let prep = t.elapsed().as_secs_f64();
    let rp = RolloutParams::DEFAULT;
    let pure = std::env::var("PURE").is_ok();
    let rows: Vec<(usize, f64, f64, String, f64)> = starts
        .par_iter()
        .enumerate()
        .map(|(i, &s)| {
            let t = Instant::now();
            let own = plan.policy_at(s).expect("the start's critic solves");
            let policy = own.policy();
            let r = if pure {
                rollout(&Pure(policy), &ws, s, goal, &cost, &rp)
            } else {
                rollout(&PolicyFlow { ctl: &ctl, policy }, &ws, s, goal, &cost, &rp)
            };
            let plan = t.elapsed().as_secs_f64();
            let j = 2.0 * fine.value_at(s).unwrap_or(f64::NAN) - coarse.value_at(s).unwrap_or(f64::NAN);
            let gap = if r.reached { r.cost / j - 1.0 } else { f64::NAN };
            (i, gap, r.min_clearance, if r.reached { String::new() } else { r.reason.clone() }, plan)
        })
        .collect();
    let mut gaps = Vec::new();
    let mut min_clear = f64::INFINITY;
    for (i, gap, clear, reason, plan) in &rows {
        println!("start {i:3} ({:8.4}, {:8.4}): gap {:+7.3}%  clearance {clear:.4}  plan {plan:.3} s {reason}", starts[*i][0], starts[*i][1], gap * 100.0);
        gaps.push(if gap.is_finite() { *gap } else { f64::INFINITY });
        min_clear = min_clear.min(*clear);
    }
    gaps.sort_by(f64::total_cmp);
    let unreached = gaps.iter().filter(|g| g.is_infinite()).count();
    println!(
        "{}: {} starts, median {:+.3}%, worst {:+.3}%, unreached {unreached}, min clearance {min_clear:.4}, prep {prep:.3} s ({params:?})",
        args[0],
        gaps.len(),
        gaps[gaps.len() / 2] * 100.0,
        gaps[gaps.len() - 1] * 100.0
    );
}
