//! `energy`'s rows under other tunings, through the harness: the step and
//! selection caps (tests), and a measurement on random starts (ignored).

use hapf_algorithms::field::controller::Controller;
use hapf_algorithms::box_projection::energy::{prepare, train_energy_tuned, EnergySetup, Tuning};
use hapf_algorithms::map::harmonic_map::HarmonicMap;
use hapf_proto::job::{EnergyParams, HapfParams, Job, OptimalParams, Planner, Status};
use hapf_proto::workspace::Workspace;

/// The energy rows of `job` with `tuning`, through the harness.
fn run_tuned(job: &Job, hapf: &HapfParams, params: &EnergyParams, tuning: &Tuning) -> hapf_proto::job::JobResult {
    let s = hapf_proto::methods::energy::Settings { hapf: *hapf, energy: *params };
    hapf_worker::harness::run_prepared(job, &Planner::Energy(s), |problem, shared| prepare(problem, shared, hapf, params, tuning).map(|r| r.map(|p| hapf_algorithms::methods::PreparedPlanner::Energy(s, p))))
}


fn run(job: &Job, hapf: &HapfParams, params: &EnergyParams) -> hapf_proto::job::JobResult {
    run_tuned(job, hapf, params, &Tuning::DEFAULT)
}


/// Whatever the critic does, the step budget bounds the job: with a
/// budget far below what any start needs, every selection rollout and
/// every row ends at it, as an `ok` row with the budget's reason (not
/// a failure, not minutes of integration).
#[test]
fn an_energy_job_under_a_tiny_step_budget_ends_every_row_at_the_budget() {
    let hapf = HapfParams { grid: 6, samples: 300, ..HapfParams::DEFAULT };
    let mut job = hapf_proto::fixtures::thesis_job_with(vec![Planner::Energy(hapf_proto::methods::energy::Settings { hapf, energy: EnergyParams::DEFAULT })]);
    job.rollout.max_steps = 3;
    let out = run(&job, &hapf, &EnergyParams::DEFAULT);
    assert_eq!(out.rows.len(), job.starts.len());
    for r in &out.rows {
        assert!(r.status == Status::Ok && !r.reached, "{:?} {}", r.status, r.reason);
        assert!(r.reason.starts_with("step budget of 3 steps spent at ("), "{}", r.reason);
    }
    // Training ran every iteration (each scored under the budget).
    assert_eq!(out.training.len(), EnergyParams::DEFAULT.iterations);
}


/// The cap on selection steps stops training early, deterministically.
#[test]
fn the_selection_step_cap_stops_training_after_the_iteration_that_passes_it() {
    let hapf = HapfParams { grid: 6, samples: 300, ..HapfParams::DEFAULT };
    let job = hapf_proto::fixtures::thesis_job_with(vec![Planner::Energy(hapf_proto::methods::energy::Settings { hapf, energy: EnergyParams::DEFAULT })]);
    let tuning = Tuning { selection_steps: 1, ..Tuning::DEFAULT };
    let a = run_tuned(&job, &hapf, &EnergyParams::DEFAULT, &tuning);
    assert_eq!(a.training.len(), 1, "one iteration's selection rollouts pass a cap of one step");
    let b = run_tuned(&job, &hapf, &EnergyParams::DEFAULT, &tuning);
    let costs = |o: &hapf_proto::job::JobResult| o.rows.iter().map(|r| r.cost.to_bits()).collect::<Vec<_>>();
    assert_eq!(costs(&a), costs(&b));
}


/// The per-rollout selection cap binds on the selection rollouts only:
/// at 3 steps no selection start is reached (the kept policy is then
/// the first), at the default most are, and the job's own rows keep
/// the job's step budget either way.
#[test]
fn the_selection_rollout_cap_binds_on_selection_rollouts_not_on_the_rows() {
    let hapf = HapfParams { grid: 6, samples: 300, ..HapfParams::DEFAULT };
    let job = hapf_proto::fixtures::thesis_job_with(vec![Planner::Energy(hapf_proto::methods::energy::Settings { hapf, energy: EnergyParams::DEFAULT })]);
    let map = HarmonicMap::shared(&job.workspace, &job.map).unwrap();
    let map: &HarmonicMap = &map;
    let ctl = Controller::new(map, job.goal, &job.cost, HapfParams::DEFAULT.gamma).unwrap().with_tau(job.map.tau);
    let setup = EnergySetup { ws: &job.workspace, cost: &job.cost, rollout: &job.rollout, hapf: &hapf, params: &EnergyParams::DEFAULT };
    let tiny = train_energy_tuned(map, &ctl, &setup, 0, &Tuning { selection_rollout_steps: 3, ..Tuning::DEFAULT }).unwrap();
    assert_eq!((tiny.selection.0, tiny.kept_iteration), (0, 0), "{:?}", tiny.selection);
    let full = train_energy_tuned(map, &ctl, &setup, 0, &Tuning::DEFAULT).unwrap();
    assert!(full.selection.0 >= EnergyParams::DEFAULT.selection_starts / 2, "{:?}", full.selection);
    let rows = run_tuned(&job, &hapf, &EnergyParams::DEFAULT, &Tuning { selection_rollout_steps: 3, ..Tuning::DEFAULT }).rows;
    assert!(rows.iter().any(|r| r.reached), "the rows must not inherit the selection cap");
}


fn env_or(key: &str, default: &str) -> String {
    std::env::var(key).unwrap_or_else(|_| default.to_string())
}


/// A measurement, not a check (run by hand with --ignored --nocapture):
/// `energy` against `optimal` and `harmonic` on seeded random starts of
/// a workspace. MEASURE_WS (relative to the repository), MEASURE_GOAL
/// "x,y", MEASURE_COUNT, MEASURE_SEED, MEASURE_RES (optimal's spacing),
/// MEASURE_GRID (G).
#[test]
#[ignore]
fn measure_on_random_starts() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let ws = Workspace::load(&root.join(env_or("MEASURE_WS", "experiments/workspaces/cluttered.toml"))).unwrap();
    let goal: Vec<f64> = env_or("MEASURE_GOAL", "1.5,1.5").split(',').map(|v| v.parse().unwrap()).collect();
    let count: usize = env_or("MEASURE_COUNT", "12").parse().unwrap();
    let seed: u64 = env_or("MEASURE_SEED", "7").parse().unwrap();
    let res: f64 = env_or("MEASURE_RES", "0.02").parse().unwrap();
    let mut job: Job = hapf_proto::fixtures::thesis_job_with(vec![
        Planner::Optimal(OptimalParams { resolution: res, extrapolate: false, ..OptimalParams::DEFAULT }),
        Planner::Harmonic(Default::default()),
    ]);
    job.workspace = ws;
    job.goal = [goal[0], goal[1]];
    let starts = match std::env::var("MEASURE_STARTS") {
        // "x,y;x,y;...": given starts instead of random ones.
        Ok(list) => list
            .split(';')
            .map(|xy| {
                let v: Vec<f64> = xy.split(',').map(|c| c.parse().unwrap()).collect();
                [v[0], v[1]]
            })
            .collect(),
        Err(_) => hapf_proto::starts::random_starts(&job.workspace, count, seed, 0.2).unwrap(),
    };
    job.set_starts(starts);
    job.seed = env_or("MEASURE_JOBSEED", "0").parse().unwrap();
    let base = hapf_worker::run_job::run_job(&job);
    let mut tuning = Tuning::DEFAULT;
    for kv in env_or("MEASURE_TUNING", "").split(',').filter(|x| !x.is_empty()) {
        let (key, v) = kv.split_once('=').unwrap();
        match key {
            "boundary_share" => tuning.boundary_share = v.parse().unwrap(),
            "band" => tuning.band = v.parse().unwrap(),
            "on_policy" => tuning.on_policy = v.parse().unwrap(),
            "abandon" => tuning.abandon_factor = v.parse().unwrap(),
            "patience" => tuning.patience = v.parse().unwrap(),
            "selection_steps" => tuning.selection_steps = v.parse().unwrap(),
            "selection_rollout_steps" => tuning.selection_rollout_steps = v.parse().unwrap(),
            "stall_guard" => tuning.stall_guard = v.parse().unwrap(),
            "max_steps" => job.rollout.max_steps = v.parse().unwrap(),
            _ => panic!("unknown tuning key {key}"),
        }
    }
    let mut params = EnergyParams::DEFAULT;
    for kv in env_or("MEASURE_PARAMS", "").split(',').filter(|x| !x.is_empty()) {
        let (key, v) = kv.split_once('=').unwrap();
        match key {
            "k_cap" => params.k_cap = v.parse().unwrap(),
            "iterations" => params.iterations = v.parse().unwrap(),
            "selection_starts" => params.selection_starts = v.parse().unwrap(),
            "circulation" => params.circulation = v.parse().unwrap(),
            _ => panic!("unknown params key {key}"),
        }
    }
    println!("tuning {tuning:?} params {params:?} max_steps {}", job.rollout.max_steps);
    // CPU seconds of this process (every thread): under a loaded
    // machine the job's CPU time, not its wall time, is the figure.
    let cpu = || {
        // SAFETY: getrusage only writes the struct passed.
        let mut u: libc::rusage = unsafe { std::mem::zeroed() };
        unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) };
        let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
        tv(u.ru_utime) + tv(u.ru_stime)
    };
    let (t, c0) = (std::time::Instant::now(), cpu());
    // MEASURE_GRID: the basis grid G (default 15).
    let hapf = HapfParams { grid: env_or("MEASURE_GRID", "15").parse().unwrap(), ..HapfParams::DEFAULT };
    let out = run_tuned(&job, &hapf, &params, &tuning);
    let (wall, job_cpu) = (t.elapsed().as_secs_f64(), cpu() - c0);
    let cost_of = |m: hapf_proto::job::Method, s: usize| {
        base.rows.iter().find(|r| r.method == m && r.start_index == s).map(|r| (r.reached, r.cost)).unwrap()
    };
    let mut gaps = Vec::new();
    let mut unreached = 0;
    for r in &out.rows {
        let (_, opt) = cost_of(hapf_proto::job::Method::Optimal, r.start_index);
        let (hr, hc) = cost_of(hapf_proto::job::Method::Harmonic, r.start_index);
        let gap = 100.0 * (r.cost / opt - 1.0);
        println!(
            "start {:2} ({:.2}, {:.2}): energy {} {:.3} gap {:+.1}% | harmonic {} {:+.1}% | plan {:.2}s {}",
            r.start_index,
            job.starts[r.start_index][0],
            job.starts[r.start_index][1],
            r.reached as u8,
            r.cost,
            gap,
            hr as u8,
            100.0 * (hc / opt - 1.0),
            r.plan_s,
            r.reason
        );
        if r.reached && r.status == Status::Ok {
            gaps.push(gap);
        } else {
            unreached += 1;
        }
    }
    for it in &out.training {
        println!("  iteration {} residual {:.3} policy change {:.3} min V {:.2}", it.iteration, it.residual, it.policy_change, it.min_v);
    }
    gaps.sort_by(f64::total_cmp);
    let median = if gaps.is_empty() { f64::NAN } else { gaps[gaps.len() / 2] };
    println!(
        "SUMMARY reached {}/{} median gap {:.1}% max {:.1}% train {:.2}s job {:.2}s wall, {:.2}s CPU",
        gaps.len(),
        gaps.len() + unreached,
        median,
        gaps.last().copied().unwrap_or(f64::NAN),
        out.rows[0].train_s,
        wall,
        job_cpu
    );
}

