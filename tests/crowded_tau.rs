//! The field's τ on a crowded room (issue 28, DESIGN.md section 16,
//! docs/tau_scaled.md): 40 disks in a 10 m square
//! (experiments/workspaces/crowded40.toml), whose obstacle images crowd the
//! plane. The untrained field `harmonic` k = α·1 flies the same flow lines
//! under either τ (τ is a common positive factor, so it only retimes them),
//! but the thesis's τ crushes its speed below the stall speed from most
//! starts, and the scaled τ keeps it moving.

use hapf_proto::job::{CostParams, MapParams, RolloutParams, Tau};
use hapf_proto::workspace::Workspace;
use hapf_algorithms::field::controller::{Controller, Harmonic};
use hapf_algorithms::field::rollout::{rollout, PolicyFlow, Rollout};
use hapf_algorithms::map::harmonic_map::HarmonicMap;

mod common;
use common::experiments;

const GOAL: [f64; 2] = [4.0, 4.0];
const COST: CostParams = CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 };

/// Eight seeded random starts (`[random_starts] count = 8, seed = 1,
/// min_clearance = 0.2`), written out so that the test does not depend on
/// the draw.
const STARTS: [[f64; 2]; 8] = [
    [-0.9751433633515205, -4.196162910702181],
    [0.9656018093485486, -2.806754195162],
    [-2.1630940869626247, 2.106102236811087],
    [-4.005404771688905, -2.360824318658037],
    [-0.4654027534465772, -2.1977127472603764],
    [-4.510803157945052, -3.148704764302044],
    [0.2552497128171467, -2.318675285630354],
    [-4.115835152985965, -3.995454110854144],
];

fn fly(map: &HarmonicMap, ws: &Workspace, tau: Tau) -> Vec<Rollout> {
    let ctl = Controller::new(map, GOAL, &COST, 1.0).unwrap().with_tau(tau);
    STARTS.iter().map(|&s| rollout(&PolicyFlow { ctl: &ctl, policy: &Harmonic }, ws, s, GOAL, &COST, &RolloutParams::DEFAULT)).collect()
}

#[test]
fn the_scaled_tau_keeps_the_harmonic_field_moving_on_the_same_flow_lines() {
    let ws = Workspace::load(&experiments("workspaces/crowded40.toml")).unwrap();
    let map = HarmonicMap::build(&ws, &MapParams::DEFAULT).unwrap();
    let thesis = fly(&map, &ws, Tau::Thesis);
    let scaled = fly(&map, &ws, Tau::Scaled);
    let reached = |r: &[Rollout]| r.iter().filter(|r| r.reached).count();
    // Measured: the thesis's τ 2 of 8 (three stalls below 1e-6 m/s, three
    // time limits), the scaled τ 8 of 8 (6 of 8 without its far-field
    // factor: two crawled along the outer boundary, where f runs to
    // infinity, at 6e-3 and 1e-4 m/s).
    assert!(reached(&thesis) <= 3, "thesis τ reached {} of 8", reached(&thesis));
    assert!(reached(&scaled) >= 7, "scaled τ reached {} of 8: {:?}", reached(&scaled), scaled.iter().map(|r| &r.reason).collect::<Vec<_>>());
    let mut both = 0;
    for (i, (a, b)) in thesis.iter().zip(&scaled).enumerate() {
        assert!(a.min_clearance > 0.0 && b.min_clearance > 0.0, "start {i} touched a wall");
        if a.reached {
            // A thesis arrival is a scaled arrival, along the same curve.
            assert!(b.reached, "start {i}: reached under the thesis's τ only");
            assert!((a.path_length / b.path_length - 1.0).abs() < 1e-4, "start {i}: lengths {} and {}", a.path_length, b.path_length);
            assert!((a.cost / b.cost - 1.0).abs() < 1e-4, "start {i}: J_path {} and {}", a.cost, b.cost);
            both += 1;
        }
    }
    assert!(both >= 1);
    // Where the scaled τ reached, it is never slower to arrive than the thesis's.
    for (a, b) in thesis.iter().zip(&scaled).filter(|(a, _)| a.reached) {
        assert!(b.sim_time <= a.sim_time * 1.001, "{} s against {} s", b.sim_time, a.sim_time);
    }
}
