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

#[cfg(test)]
mod tests {
    use super::*;

    const WS: &str = r#"
name = "sq"
[boundary]
polygon = [[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]]
[[obstacle]]
disk = { center = [-2.0, 0.5], radius = 1.0 }
"#;

    fn sweep(methods: &str, grids: &str, seeds: &str) -> Sweep {
        let dir = std::env::temp_dir().join(format!("hapf-expand-{}-{}", std::process::id(), fastrand_name(methods, grids, seeds)));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("ws.toml"), WS).unwrap();
        let text = format!(
            "name = \"t\"\nworkspace = \"ws.toml\"\ngoal = [1.0, 1.0]\nstarts = [[-4.0, 0.0], [4.0, 4.0]]\nmethods = {methods}\nseeds = {seeds}\n\
             [cost]\nbeta = [1.0, 2.0]\nrho = [1.0]\nu_max = [1.0]\n[hapf]\ngrid = {grids}\noverlap = [0.3, 0.5]\ngamma = [1.0]\nsamples = [500]\n\
             [online]\nlearning_rate = [1.0, 10.0]\n"
        );
        Sweep::parse(&text, &dir.join("s.toml")).unwrap()
    }

    fn fastrand_name(a: &str, b: &str, c: &str) -> u64 {
        hapf_proto::job::fnv1a64(format!("{a}{b}{c}").as_bytes())
    }

    #[test]
    fn baselines_are_not_multiplied_by_hapf_axes() {
        let s = sweep(r#"["harmonic", "offline", "rrt_star", "optimal"]"#, "[6, 8]", "[0, 1, 2]");
        let jobs = expand(&s);
        let count = |m: Method| jobs.iter().filter(|j| j.methods.contains(&m)).count();
        // 2 betas; optimal has no seed; rrt_star one per seed; HAPF per grid x overlap x seed.
        assert_eq!(count(Method::Optimal), 2);
        assert_eq!(count(Method::RrtStar), 2 * 3);
        assert_eq!(count(Method::Offline), 2 * 3 * 2 * 2, "learning rate is no axis without online");
        assert!(jobs.iter().all(|j| j.methods.iter().all(|m| m.is_hapf()) == j.hapf.is_some()));
    }

    #[test]
    fn learning_rate_is_an_axis_only_for_online() {
        let s = sweep(r#"["online"]"#, "[6]", "[0]");
        assert_eq!(expand(&s).len(), 2 * 2 * 2);
    }

    #[test]
    fn ids_are_content_hashes_stable_across_expansions_and_unique() {
        let s = sweep(r#"["harmonic", "rrt_star"]"#, "[6, 8]", "[0, 1]");
        let a = expand(&s);
        let b = expand(&s);
        assert_eq!(a.iter().map(|j| &j.id).collect::<Vec<_>>(), b.iter().map(|j| &j.id).collect::<Vec<_>>());
        let mut ids: Vec<_> = a.iter().map(|j| j.id.clone()).collect();
        ids.dedup();
        assert_eq!(ids.len(), a.len());
        assert!(a.iter().all(|j| j.id == j.content_id() && j.id.len() == 16));
        // Adding a seed keeps every earlier job's id.
        let more = expand(&sweep(r#"["harmonic", "rrt_star"]"#, "[6, 8]", "[0, 1, 2]"));
        assert!(a.iter().all(|j| more.iter().any(|k| k.id == j.id)));
    }
}
