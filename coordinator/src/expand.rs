//! Sweep expansion: the Cartesian product of a sweep's axes, as jobs.
//!
//! A job is one configuration and one seed (train once, then every method
//! from every start). Methods that do not depend on the HAPF axes are not
//! recomputed once per grid size or λ:
//! - HAPF jobs (harmonic, offline, online): one per (β, ρ, ū, G, λ, γ, N,
//!   learning rate, seed); the learning-rate axis only multiplies jobs when
//!   `online` is requested;
//! - `rrt_star` jobs: one per (β, ρ, ū, seed);
//! - `optimal` jobs: one per (β, ρ, ū), since fast marching has no seed
//!   (its rows carry the first seed).
//!
//! Job ids are content hashes ([`Job::content_id`]), so they are stable
//! across runs, orders and shards. The list is sorted by id.

use hapf_proto::job::{CostParams, HapfParams, Job, Method, OnlineParams};
use hapf_proto::sweep::Sweep;

/// `1` for 1.0, `0.5` for 0.5: short, and lossless (Rust's shortest form).
fn num(x: f64) -> String {
    format!("{x}")
}

/// The readable name of the cost part of a configuration.
pub fn cost_config(c: &CostParams) -> String {
    format!("b{}_r{}_u{}", num(c.beta), num(c.rho), num(c.u_max))
}

/// The readable name of a HAPF configuration.
pub fn hapf_config(c: &CostParams, h: &HapfParams, online: Option<&OnlineParams>) -> String {
    let mut s = format!("g{}_l{}_gam{}_n{}", h.grid, num(h.overlap), num(h.gamma), h.samples);
    if let Some(o) = online {
        s.push_str(&format!("_a{}", num(o.learning_rate)));
    }
    format!("{s}_{}", cost_config(c))
}

/// Expands a validated sweep into its jobs, sorted by id.
pub fn expand(sweep: &Sweep) -> Vec<Job> {
    let hapf_methods: Vec<Method> = sweep.methods.iter().copied().filter(|m| m.is_hapf()).collect();
    let wants_online = hapf_methods.contains(&Method::Online);
    let base = |config: String, methods: Vec<Method>, seed: u64, cost: CostParams| Job {
        id: String::new(),
        config,
        workspace: sweep.workspace.clone(),
        goal: sweep.goal,
        starts: sweep.starts.clone(),
        methods,
        seed,
        cost,
        map: sweep.map,
        rollout: sweep.rollout,
        hapf: None,
        online: None,
        rrt: None,
        optimal: None,
    };
    let mut jobs = Vec::new();
    for cost in sweep.cost_params() {
        if sweep.methods.contains(&Method::Optimal) {
            let mut j = base(cost_config(&cost), vec![Method::Optimal], sweep.seeds[0], cost);
            j.optimal = Some(sweep.optimal);
            jobs.push(j);
        }
        for &seed in &sweep.seeds {
            if sweep.methods.contains(&Method::RrtStar) {
                let mut j = base(cost_config(&cost), vec![Method::RrtStar], seed, cost);
                j.rrt = Some(sweep.rrt);
                jobs.push(j);
            }
            if hapf_methods.is_empty() {
                continue;
            }
            let rates: Vec<Option<f64>> =
                if wants_online { sweep.learning_rate.iter().map(|a| Some(*a)).collect() } else { vec![None] };
            for &grid in &sweep.grid {
                for &overlap in &sweep.overlap {
                    for &gamma in &sweep.gamma {
                        for &samples in &sweep.samples {
                            for rate in &rates {
                                let hapf = HapfParams { grid, overlap, gamma, samples, ..sweep.hapf };
                                let online = rate.map(|learning_rate| OnlineParams { learning_rate, ..sweep.online });
                                let config = hapf_config(&cost, &hapf, online.as_ref());
                                let mut j = base(config, hapf_methods.clone(), seed, cost);
                                j.hapf = Some(hapf);
                                j.online = online;
                                jobs.push(j);
                            }
                        }
                    }
                }
            }
        }
    }
    for j in &mut jobs {
        j.id = j.content_id();
    }
    jobs.sort_by(|a, b| a.id.cmp(&b.id));
    jobs.dedup_by(|a, b| a.id == b.id);
    jobs
}

/// The number of rows a job will produce: one per (method, start).
pub fn expected_rows(job: &Job) -> usize {
    job.methods.len() * job.starts.len()
}
