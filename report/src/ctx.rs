//! What the report and the plots read, indexed once: the rows of runs.csv,
//! the summary lines, the settings from the folder's sweep.toml copy, and
//! the one rule for which rows sit beside which.
//!
//! Pairing rule. A row *belongs to* a HAPF configuration when it carries a
//! HAPF axis value ([`is_configured`]); every other row is a *partner*
//! (rrt_star and optimal, and harmonic when it runs once per cost
//! configuration): it is shown beside every HAPF configuration scored by
//! the same functional (β, ρ, ū), matched by start, and by seed when its
//! method is seeded (`MethodInfo::seeded`). The same rule serves tables,
//! paired tests, claims and plots, so they always agree on the pairs.

use crate::axes::{cost_key, is_configured, problem_key, CostKey};
use crate::summary::SummaryRow;
use hapf_proto::job::{HapfParams, MapParams, Method, Objective, RunRow, Tau};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The settings of the sweep that the report needs, from the folder's
/// sweep.toml copy through the sweep parser (`output::read_sweep_copy`);
/// the parser's defaults (`*Params::DEFAULT`) when the copy is unreadable.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    pub name: Option<String>,
    /// `[map] boundary_panels`.
    pub boundary_panels: usize,
    /// `[hapf] tolerance`: training stops when the largest relative change of k is below it.
    pub tolerance: f64,
    /// `[hapf] max_iterations`: the iteration cap.
    pub max_iterations: usize,
    /// `[map] tau`, and whether the sweep file set it (false: the default).
    pub tau: (Tau, bool),
}

impl Settings {
    pub fn read(dir: &Path) -> Settings {
        let copy = crate::output::read_sweep_copy(dir).ok();
        let tau_set = copy.as_ref().is_some_and(|c| sets_tau(&c.1));
        Settings::of(copy.map(|c| c.0).as_ref(), tau_set)
    }

    fn of(sweep: Option<&hapf_proto::sweep::Sweep>, tau_set: bool) -> Settings {
        let hapf = sweep.map_or(HapfParams::DEFAULT, |s| s.settings.hapf.base);
        Settings {
            name: sweep.map(|s| s.name.clone()),
            boundary_panels: sweep.map_or(MapParams::DEFAULT.boundary_panels, |s| s.map.boundary_panels),
            tolerance: hapf.tolerance,
            max_iterations: hapf.max_iterations,
            tau: (sweep.map_or(MapParams::DEFAULT.tau, |s| s.map.tau), tau_set),
        }
    }
}

/// Whether sweep text sets `[map] tau` itself.
fn sets_tau(sweep_text: &str) -> bool {
    let table: Option<toml::Table> = toml::from_str(sweep_text).ok();
    table.as_ref().and_then(|t| t.get("map")).and_then(|m| m.get("tau")).is_some()
}

/// (method, problem, seed): the partner index key.
type ProblemSeed = (Method, (u64, u64, u64, usize), u64);

/// What the report and plots need, indexed.
pub struct Ctx<'a> {
    pub dir: &'a Path,
    pub rows: &'a [RunRow],
    pub summary: &'a [SummaryRow],
    pub settings: Settings,
    /// HAPF configurations, sorted.
    pub hapf_configs: Vec<String>,
    /// Summary lines by (config, start, method).
    by_group: BTreeMap<(&'a str, usize, Method), &'a SummaryRow>,
    /// Summary lines of partner methods by (problem, method).
    by_problem: BTreeMap<((u64, u64, u64, usize), Method), &'a SummaryRow>,
    /// Methods whose rows are partners (no HAPF axis).
    partners: BTreeSet<Method>,
    /// The cost parameters of each configuration.
    config_cost: BTreeMap<&'a str, CostKey>,
    /// Rows by (config, method), in runs.csv order.
    by_config: BTreeMap<(&'a str, Method), Vec<&'a RunRow>>,
    /// Partner rows by (method, problem, seed); the lowest seed's row first.
    by_problem_seed: BTreeMap<ProblemSeed, &'a RunRow>,
}

impl<'a> Ctx<'a> {
    /// The objective the rows were scored by (`[cost] objective`; a sweep
    /// has one, so the first row's).
    pub fn objective(&self) -> Objective {
        self.rows.first().map_or(Objective::Quadratic, |r| r.objective)
    }

    pub fn new(dir: &'a Path, rows: &'a [RunRow], summary: &'a [SummaryRow]) -> Ctx<'a> {
        let mut hapf_configs: Vec<String> = rows.iter().filter(|r| is_configured(r)).map(|r| r.config.clone()).collect();
        hapf_configs.sort();
        hapf_configs.dedup();
        let partners: BTreeSet<Method> = rows.iter().filter(|r| !is_configured(r)).map(|r| r.method).collect();
        let by_group = summary.iter().map(|s| ((s.config.as_str(), s.start_index, s.method), s)).collect();
        let by_problem = summary
            .iter()
            .filter(|s| partners.contains(&s.method))
            .map(|s| (((s.beta.to_bits(), s.rho.to_bits(), s.u_max.to_bits(), s.start_index), s.method), s))
            .collect();
        let mut config_cost = BTreeMap::new();
        let mut by_config: BTreeMap<(&str, Method), Vec<&RunRow>> = BTreeMap::new();
        let mut by_problem_seed = BTreeMap::new();
        for r in rows {
            config_cost.entry(r.config.as_str()).or_insert_with(|| cost_key(r));
            by_config.entry((r.config.as_str(), r.method)).or_default().push(r);
            if !is_configured(r) {
                by_problem_seed.entry((r.method, problem_key(r), r.seed)).or_insert(r);
            }
        }
        Ctx { dir, rows, summary, settings: Settings::read(dir), hapf_configs, by_group, by_problem, partners, config_cost, by_config, by_problem_seed }
    }

    /// The configurations a table is made for: every HAPF configuration, or
    /// the baseline configurations when no HAPF method ran.
    pub fn table_configs(&self) -> Vec<String> {
        if !self.hapf_configs.is_empty() {
            return self.hapf_configs.clone();
        }
        let mut c: Vec<String> = self.summary.iter().map(|s| s.config.clone()).collect();
        c.dedup();
        c
    }

    /// The methods whose own rows are in `config`, in registry order.
    pub fn own_methods(&self, config: &str) -> Vec<Method> {
        Method::ALL.into_iter().filter(|m| self.by_config.contains_key(&(config, *m))).collect()
    }

    /// Every method shown for `config`: its own, and the partners with rows
    /// on its cost parameters, in registry order.
    pub fn methods(&self, config: &str) -> Vec<Method> {
        Method::ALL.into_iter().filter(|m| !self.rows_in(config, *m).is_empty()).collect()
    }

    /// The methods under test in `config`: those that are not baselines.
    pub fn tested(&self, config: &str) -> Vec<Method> {
        self.methods(config).into_iter().filter(|m| !m.info().baseline).collect()
    }

    /// The starts of `config`, with their summary lines for every method in
    /// the table (in registry order).
    pub fn table(&self, config: &str) -> (Vec<Method>, Vec<(usize, Vec<Option<&'a SummaryRow>>)>) {
        let methods = self.methods(config);
        let mut starts: Vec<usize> = self.summary.iter().filter(|s| s.config == config).map(|s| s.start_index).collect();
        starts.sort();
        starts.dedup();
        let lines = starts.iter().map(|&s| (s, methods.iter().map(|&m| self.line(config, s, m)).collect())).collect();
        (methods, lines)
    }

    /// The summary line of `m` beside `config` at `start`.
    pub fn line(&self, config: &str, start: usize, m: Method) -> Option<&'a SummaryRow> {
        if let Some(s) = self.by_group.get(&(config, start, m)) {
            return Some(*s);
        }
        if !self.partners.contains(&m) {
            return None;
        }
        let (b, r, u) = *self.config_cost.get(config)?;
        self.by_problem.get(&((b, r, u, start), m)).copied()
    }

    /// The rows of `method` shown beside `config`: its own rows there, or
    /// the partner rows on the same cost parameters.
    pub fn rows_in(&self, config: &str, method: Method) -> Vec<&'a RunRow> {
        if let Some(own) = self.by_config.get(&(config, method)) {
            return own.clone();
        }
        if !self.partners.contains(&method) {
            return Vec::new();
        }
        let Some(key) = self.config_cost.get(config) else { return Vec::new() };
        self.rows.iter().filter(|r| r.method == method && !is_configured(r) && cost_key(r) == *key).collect()
    }

    /// The row of `method` beside `r`: same configuration (or, for a partner
    /// method, same problem), same start, and same seed when `method` is
    /// seeded (an unseeded method's one row otherwise).
    pub fn partner(&self, r: &RunRow, method: Method) -> Option<&'a RunRow> {
        let seeded = method.info().seeded;
        if let Some(own) = self.by_config.get(&(r.config.as_str(), method)) {
            return own.iter().copied().filter(|o| o.start_index == r.start_index && (!seeded || o.seed == r.seed)).min_by_key(|o| o.seed);
        }
        let key = problem_key(r);
        if seeded {
            return self.by_problem_seed.get(&(method, key, r.seed)).copied();
        }
        self.by_problem_seed.range((method, key, 0)..=(method, key, u64::MAX)).next().map(|(_, v)| *v)
    }

    /// The row of `method` beside `r` with `r`'s seed if there is one, else
    /// the lowest seed's (what a figure of one seed shows).
    pub fn partner_or_first(&self, r: &RunRow, method: Method) -> Option<&'a RunRow> {
        self.partner(r, method).or_else(|| {
            let key = problem_key(r);
            self.by_problem_seed.range((method, key, 0)..=(method, key, u64::MAX)).next().map(|(_, v)| *v)
        })
    }

    /// The configurations where `method` has rows of its own, sorted.
    pub fn own_configs(&self, method: Method) -> Vec<&'a str> {
        self.by_config.keys().filter(|k| k.1 == method).map(|k| k.0).collect()
    }

    /// One row of `method` in `config` (its axis values are the configuration's).
    pub fn config_row(&self, config: &str, method: Method) -> Option<&'a RunRow> {
        self.by_config.get(&(config, method)).and_then(|v| v.first().copied())
    }

    /// The row of `method` beside `config` from `start` with the lowest seed.
    pub fn first_row(&self, config: &str, method: Method, start: usize) -> Option<&'a RunRow> {
        self.rows_in(config, method).into_iter().filter(|r| r.start_index == start).min_by_key(|r| r.seed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_default_to_the_parsers_defaults_and_read_the_folders_copy() {
        let d = Settings::read(Path::new("/nonexistent"));
        assert_eq!((d.name, d.boundary_panels, d.tolerance, d.max_iterations), (None, MapParams::DEFAULT.boundary_panels, HapfParams::DEFAULT.tolerance, HapfParams::DEFAULT.max_iterations));
        let dir = std::env::temp_dir().join(format!("hapf-ctx-settings-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("workspace.toml"), "name = \"square\"\n[boundary]\npolygon = [[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]]\n").unwrap();
        // The copy's workspace key points into the user's folder, which the report never reads.
        let sweep = "name = \"s\"\nworkspace = \"elsewhere/ws.toml\"\ngoal = [1.0, 1.0]\nstarts = [[-4.0, 0.0]]\nmethods = [\"harmonic\"]\nseeds = [0]\n\
                     [cost]\nbeta = [1.0]\nrho = [1.0]\nu_max = [1.0]\n[map]\nboundary_panels = 120\n[hapf]\ntolerance = 0.5\nmax_iterations = 3\n";
        std::fs::write(dir.join("sweep.toml"), sweep).unwrap();
        let s = Settings::read(&dir);
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(s, Settings { name: Some("s".into()), boundary_panels: 120, tolerance: 0.5, max_iterations: 3, tau: (MapParams::DEFAULT.tau, false) });
        assert!(sets_tau("[map]\ntau = \"thesis\"\n") && !sets_tau("[map]\nboundary_panels = 3\n") && !sets_tau("tau = 1\n"));
    }
}
