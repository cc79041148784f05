//! Sweep expansion: the Cartesian product of a sweep's axes, as jobs.
//!
//! A job is one configuration, one seed and one goal (train once, then
//! every method from every start of that goal): the sweep's queries are
//! grouped by goal ([`Sweep::goals`], first appearance first), each job
//! holding its goal's starts and their indices in the sweep's list, which
//! its rows carry as `start_index`. A sweep of one goal has one group, its
//! starts indexed 0..n. Methods that do not depend on the HAPF axes are not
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

use hapf_proto::job::Job;
use hapf_proto::sweep::Sweep;

pub use hapf_proto::job::cost_config;

/// Expands a validated sweep into its jobs, sorted by id: for every goal
/// and cost configuration, the registry's job plans
/// ([`hapf_proto::methods::Sections::job_plans`]), once per seed or, for a
/// method without a seed, once with the first seed. Fails only if a job
/// cannot be encoded for its id.
pub fn expand(sweep: &Sweep) -> Result<Vec<Job>, String> {
    let plans = sweep.settings.job_plans(&sweep.methods);
    let mut jobs = Vec::new();
    for group in sweep.goals() {
        for cost in sweep.cost_params() {
            for plan in &plans {
                let seeds = if plan.seeded { &sweep.seeds[..] } else { &sweep.seeds[..1] };
                let config = if plan.label.is_empty() { cost_config(&cost) } else { format!("{}_{}", plan.label, cost_config(&cost)) };
                for &seed in seeds {
                    jobs.push(Job {
                        id: String::new(),
                        config: config.clone(),
                        workspace: sweep.workspace.clone(),
                        goal: group.goal,
                        starts: group.starts.clone(),
                        start_indices: group.indices.clone(),
                        methods: plan.planners.clone(),
                        seed,
                        cost,
                        objective: sweep.objective,
                        map: sweep.map,
                        rollout: sweep.rollout,
                    });
                }
            }
        }
    }
    for j in &mut jobs {
        j.id = j.content_id()?;
    }
    jobs.sort_by(|a, b| a.id.cmp(&b.id));
    jobs.dedup_by(|a, b| a.id == b.id);
    Ok(jobs)
}

/// The number of rows a job will produce: one per (method, start).
pub fn expected_rows(job: &Job) -> usize {
    job.methods.len() * job.starts.len()
}

#[cfg(test)]
mod tests {
    use super::*;
    use hapf_proto::job::Method;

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
        let jobs = expand(&s).unwrap();
        let count = |m: Method| jobs.iter().filter(|j| j.method_tags().contains(&m)).count();
        // 2 betas; optimal has no seed; rrt_star and harmonic one per seed;
        // offline per grid x overlap x seed.
        assert_eq!(count(Method::Optimal), 2);
        assert_eq!(count(Method::RrtStar), 2 * 3);
        assert_eq!(count(Method::Harmonic), 2 * 3, "harmonic once per cost configuration and seed");
        assert_eq!(count(Method::Offline), 2 * 3 * 2 * 2, "learning rate is no axis without online");
        assert!(jobs.iter().all(|j| j.methods.len() == 1), "each method alone in its jobs here");
        assert!(jobs.iter().filter(|j| j.method_tags() == [Method::Harmonic]).all(|j| j.config == "b1_r1_u1" || j.config == "b2_r1_u1"));
    }

    #[test]
    fn queries_make_one_set_of_jobs_per_goal_holding_its_starts_by_query_index() {
        let dir = std::env::temp_dir().join(format!("hapf-expand-queries-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("ws.toml"), WS).unwrap();
        let text = "name = \"q\"\nworkspace = \"ws.toml\"\n\
                    queries = [[-4.0, 0.0, 1.0, 1.0], [4.0, 4.0, 3.0, -3.0], [0.0, 4.0, 1.0, 1.0], [4.0, -4.0, 3.0, -3.0], [-4.0, -4.0, 0.0, 3.0]]\n\
                    methods = [\"harmonic\", \"rrt_star\", \"optimal\"]\nseeds = [0, 1]\n[cost]\nbeta = [1.0]\nrho = [1.0]\nu_max = [1.0]\n";
        let s = Sweep::parse(text, &dir.join("s.toml")).unwrap();
        let jobs = expand(&s).unwrap();
        // 3 goals x (harmonic and rrt_star per seed, optimal once).
        assert_eq!(jobs.len(), 3 * (2 + 2 + 1));
        let of_goal = |g: [f64; 2]| jobs.iter().filter(move |j| j.goal == g);
        for (goal, starts, indices) in [
            ([1.0, 1.0], vec![[-4.0, 0.0], [0.0, 4.0]], vec![0, 2]),
            ([3.0, -3.0], vec![[4.0, 4.0], [4.0, -4.0]], vec![1, 3]),
            ([0.0, 3.0], vec![[-4.0, -4.0]], vec![4]),
        ] {
            assert_eq!(of_goal(goal).count(), 5);
            assert!(of_goal(goal).all(|j| j.starts == starts && j.start_indices == indices && j.validate().is_ok()), "{goal:?}");
        }
        // The rows of a goal's job carry the queries' indices.
        let j = of_goal([3.0, -3.0]).next().unwrap();
        let rows: Vec<_> = (0..j.starts.len()).map(|at| hapf_proto::job::RunRow::template(j, &j.methods[0], at)).collect();
        assert_eq!(rows.iter().map(|r| (r.start_index, r.start_x, r.goal_x)).collect::<Vec<_>>(), vec![(1, 4.0, 3.0), (3, 4.0, 3.0)]);
        // A sweep of one goal keeps 0..n.
        let one = sweep(r#"["rrt_star"]"#, "[6]", "[0]");
        assert!(expand(&one).unwrap().iter().all(|j| j.start_indices == [0, 1]));
    }

    #[test]
    fn learning_rate_is_an_axis_only_for_online() {
        let s = sweep(r#"["online"]"#, "[6]", "[0]");
        assert_eq!(expand(&s).unwrap().len(), 2 * 2 * 2);
    }

    #[test]
    fn ids_are_content_hashes_stable_across_expansions_and_unique() {
        let s = sweep(r#"["harmonic", "rrt_star"]"#, "[6, 8]", "[0, 1]");
        let a = expand(&s).unwrap();
        let b = expand(&s).unwrap();
        assert_eq!(a.iter().map(|j| &j.id).collect::<Vec<_>>(), b.iter().map(|j| &j.id).collect::<Vec<_>>());
        let mut ids: Vec<_> = a.iter().map(|j| j.id.clone()).collect();
        ids.dedup();
        assert_eq!(ids.len(), a.len());
        assert!(a.iter().all(|j| j.content_id().as_ref() == Ok(&j.id) && j.id.len() == 16));
        // Adding a seed keeps every earlier job's id.
        let more = expand(&sweep(r#"["harmonic", "rrt_star"]"#, "[6, 8]", "[0, 1, 2]")).unwrap();
        assert!(a.iter().all(|j| more.iter().any(|k| k.id == j.id)));
    }
}
