//! The HAPF method end to end on the real harmonic map (DESIGN.md sections
//! 4-8): agreement of the untrained controller with independent values,
//! the safety claim on random starts, and that training does something.

use hapf_proto::job::*;
use hapf_proto::workspace::Workspace;
use hapf_worker::hapf_job::run_hapf;

const THESIS: &str = r#"
name = "thesis-square"
[boundary]
polygon = [[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]]
[[obstacle]]
disk = { center = [-2.0, 0.5], radius = 1.0 }
[[obstacle]]
disk = { center = [0.5, 2.5], radius = 0.8 }
[[obstacle]]
disk = { center = [2.5, -1.5], radius = 1.0 }
"#;

const STARTS: [[f64; 2]; 4] = [[-4.0, 0.0], [0.0, 4.0], [1.0, -4.0], [4.0, -4.0]];

fn thesis_ws() -> Workspace {
    Workspace::from_toml(THESIS, "thesis.toml").unwrap()
}

/// A job with the defaults of the sweep file (DESIGN.md section 10).
fn job(ws: Workspace, goal: [f64; 2], starts: Vec<[f64; 2]>, methods: Vec<Method>) -> Job {
    let mut j = Job {
        id: String::new(),
        config: "test".into(),
        workspace: ws,
        goal,
        starts,
        methods,
        seed: 0,
        cost: CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 },
        map: MapParams { boundary_panels: 800 },
        rollout: RolloutParams { goal_tolerance: 1e-2, time_limit: 3000.0, stall_speed: 1e-6, stall_time: 10.0, rtol: 1e-6, atol: 1e-9 },
        hapf: Some(HapfParams {
            grid: 15,
            overlap: 0.5,
            gamma: 1.0,
            samples: 2000,
            width_factor: 4.0,
            sampling: Sampling::Uniform,
            margin: 0.1,
            max_iterations: 15,
            tolerance: 1e-3,
            ridge: 1e-10,
        }),
        online: Some(OnlineParams { learning_rate: 10.0, width_factor: 2.0, init: OnlineInit::Zero }),
        rrt: None,
        optimal: None,
    };
    j.id = j.content_id();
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
    let out = run_hapf(&job(thesis_ws(), [1.0, 1.0], STARTS.to_vec(), vec![Method::Harmonic]));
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
