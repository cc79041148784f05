//! The methods hapf compares: one module per method, behind one trait.
//!
//! Why one module per method: a method is known to the sweep file (its
//! `[section]`, validated), to expansion (its axes, whether it has a seed,
//! which methods share a job), to runs.csv (its setting columns), to the
//! memory check (its phases) and to the report (name, colour, dash,
//! baseline). All of that for one method lives in its module here
//! (`methods/<name>.rs`, implementing [`MethodSpec`]); what it runs lives in
//! the algorithms crate's `methods/<name>.rs`, implementing its planning
//! trait (`Plan`). The list of methods is written once, in the [`methods!`] line at
//! the end of this file; the enums [`Method`] and [`Planner`] and every
//! dispatch are generated from it, so a method left out of either crate is
//! a compile error, never a silent default.
//!
//! The model is OMPL's: the problem (`hapf_algorithms::problem::Problem`,
//! built from a job), the validity checker ([`crate::workspace::Workspace`]),
//! the objective (the common functional, [`crate::job::CostParams`]) and the
//! planner are separate types, and a planner is one entry behind one
//! interface (`hapf_algorithms::methods::Plan`): a [`Planner`]
//! value is a method together with its settings, so a job can never name a
//! method without them.

use crate::error::{Checker, InputError};
use crate::resources::phases::{JobSizes, Phase};
use serde::{de::DeserializeOwned, Deserialize, Serialize};

pub mod hapf;

/// Which methods share a job. Methods of one group with equal job plans
/// (label and seeding) run in one job, so that what they share is computed
/// once: the thesis group shares the harmonic map, the controller and the
/// offline training.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// `offline`, `online`: one job per HAPF configuration and seed, so that
    /// `online` can start from the offline weights without training twice.
    Thesis,
    /// A method alone in its jobs.
    Alone,
}

/// What the rest of the program needs to know of a method, apart from its
/// settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MethodInfo {
    /// The name in sweep files, runs.csv, file names and the report's
    /// tables (`rrt_star`).
    pub name: &'static str,
    /// The name the report's prose, headings, figure titles and legends
    /// print (`RRT*`, `PRM*`); the sweep name for a method the literature
    /// has no other name for.
    pub display: &'static str,
    /// One line for `--help`, the README and the report.
    pub summary: &'static str,
    /// Plot colour (RGB).
    pub color: (u8, u8, u8),
    /// Plot dash pattern (on, off) in pixels; None is a solid line.
    pub dash: Option<(u32, u32)>,
    /// A reference the report compares against (RRT*, PRM*, the optimum),
    /// not a method under test.
    pub baseline: bool,
    /// The yardstick of every gap (the optimum): exactly one method.
    pub optimum: bool,
    /// The planner every method under test is paired with (the signed-rank
    /// tests, time-to-match, the anytime figure): exactly one method, RRT*,
    /// the thesis's baseline. It must be [`MethodInfo::anytime`]:
    /// time-to-match reads its curve.
    pub reference: bool,
    /// Whether its rows carry an anytime curve (`anytime/<job>_<start>.csv`:
    /// best cost by iteration and wall time) and a search tree
    /// (`trees/<job>_<start>.csv`, drawn for the rows `crate::job::JobResult`
    /// and the coordinator's `kept` rule pick). A result may carry curves
    /// only from a job with such a method.
    pub anytime: bool,
    /// Whether its rows depend on the seed (random samples or draws). A
    /// method without a seed runs once, and its rows carry the first seed.
    pub seeded: bool,
    /// Whether its rows depend on the start's index in the sweep, not only
    /// on the start's point: RRT* draws one random stream per start index
    /// (`hapf_algorithms::baselines::rrt_rng`), so a job cut down to one start
    /// (Python's `plan`) must keep the start's index
    /// ([`crate::job::Job::start_indices`]) to give the sweep's row. Only a
    /// seeded method can be.
    pub start_indexed: bool,
    /// Which methods it shares a job with.
    pub group: Group,
    /// What its policy is, for the report's "where the gap comes from":
    /// the untrained thesis field, a trained (learned) critic, or the class
    /// ceiling (the exact critic); None for planners that are no policy.
    pub role: Option<Role>,
}

/// The part a policy plays in the report's decomposition of the gap.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// k = α·1: the gap every trained method starts from.
    Untrained,
    /// A critic learned from samples.
    Learned,
    /// The exact critic: the best the safe class can do.
    Ceiling,
}

/// What a setting column parameterises: a HAPF configuration (grid,
/// overlap, γ, samples, learning rate: rows that carry one are shown per
/// configuration), or a setting of a method alone in its jobs (whose rows
/// carry their own configuration label and stay partners of every HAPF
/// configuration). The cost columns (β, ρ, ū) are every row's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnKind {
    /// A setting of a HAPF configuration (`[hapf]`, `[online]`).
    Hapf,
    /// A setting of a method alone in its jobs (its own section).
    Own,
}

/// One runs.csv setting column a method writes: its name, kind and type.
/// Columns of the same name written by several methods are one column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Column {
    /// The runs.csv header cell.
    pub name: &'static str,
    /// What it parameterises.
    pub kind: ColumnKind,
    /// Whether its values are counts (whole numbers: grid cells, samples,
    /// milestones), so that a reader types the column as integers (empty
    /// for the methods without it); otherwise a real number.
    pub count: bool,
}

/// One job's worth of planners before the cost configuration and the seed
/// are chosen: the axis part of the configuration name ("" for none), and
/// whether it runs once per seed.
#[derive(Debug, Clone, PartialEq)]
pub struct JobPlan {
    pub label: String,
    pub seeded: bool,
    pub planners: Vec<Planner>,
}

/// What section validation needs to know of the rest of the sweep.
pub struct SectionContext<'a> {
    pub check: Checker<'a>,
    pub methods: &'a [Method],
    /// The workspace's larger side [m].
    pub extent: f64,
    /// The validated `[hapf]` section, which several methods train on.
    pub hapf: &'a hapf::Section,
}

/// One method, proto side: its registry entry, its settings and sweep
/// section, its columns, its job expansion and its resource estimate.
///
/// The design choice: a method's knowledge is pulled together by type, not
/// spread over tables, so adding one is a module and one line in
/// [`methods!`]. Each function says what its result means to the caller.
pub trait MethodSpec {
    /// What travels in a job: the method's settings for one configuration.
    type Settings: Copy + PartialEq + std::fmt::Debug + Serialize + DeserializeOwned;
    /// The validated sweep section (axes as lists): `()` for none.
    type Section: Clone + PartialEq + std::fmt::Debug;
    /// The section as written, with serde's `deny_unknown_fields` and every
    /// field defaulted.
    type Raw: DeserializeOwned + Default;
    const INFO: MethodInfo;
    /// The name of its own sweep section, if it has one.
    const SECTION: Option<&'static str>;
    /// Its runs.csv setting columns, in order.
    const COLUMNS: &'static [Column];
    /// Validates its section; an error names the file, the field and the problem.
    fn validate(raw: &Self::Raw, ctx: &SectionContext) -> Result<Self::Section, InputError>;
    /// The values of [`Self::COLUMNS`] for these settings, in order.
    fn values(s: &Self::Settings) -> Vec<f64>;
    /// Its job plans, given every validated section and the requested
    /// methods (the thesis group's plans depend on whether `online` runs).
    fn plans(sections: &Sections, requested: &[Method]) -> Vec<(String, Self::Settings)>;
    /// The phases of one job of these settings (resources.rs sums and maxes them).
    fn phases(job: &JobSizes, s: &Self::Settings) -> Vec<Phase>;
}

/// One section's table as its raw struct; an error names the section.
fn section<T: DeserializeOwned + Default>(file: &str, name: &str, v: Option<toml::Value>) -> Result<T, InputError> {
    match v {
        None => Ok(T::default()),
        Some(v) => v.try_into().map_err(|e: toml::de::Error| InputError::new(file, format!("[{name}]"), e.message().to_string())),
    }
}

/// Refuses a grid of more than 20,000 cells a side at `resolution` for
/// `method` (the fast-marching solvers' sizes).
pub fn check_grid(ctx: &SectionContext, method: Method, field: &str, resolution: f64) -> Result<(), InputError> {
    if ctx.methods.contains(&method) && ctx.extent / resolution > 20000.0 {
        return Err(ctx.check.err(field, format!("{} gives more than 20000 cells a side on a workspace {} wide", resolution, ctx.extent)));
    }
    Ok(())
}

/// `1` for 1.0, `0.5` for 0.5: short, and lossless (Rust's shortest form).
pub fn num(x: f64) -> String {
    format!("{x}")
}

/// Generates, from the one list of methods, the [`Method`] tag, the
/// [`Planner`] (a method with its settings), the validated [`Sections`] and
/// every dispatch over them, and re-exports the list as the macro
/// `with_methods!` for the worker, which builds its own dispatch from it.
macro_rules! methods {
    ($($variant:ident => $module:ident),* $(,)?) => {
        $(pub mod $module;)*

        /// The planning methods hapf compares: a tag, as it appears in
        /// runs.csv. The settings travel in [`Planner`].
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
        pub enum Method { $($variant),* }

        /// A method with its settings: what a job asks a worker to run.
        #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
        pub enum Planner { $($variant(<$module::Spec as MethodSpec>::Settings)),* }

        /// Every validated method section of a sweep file, one field per
        /// method (`()` where a method has none), and `[hapf]`.
        #[derive(Debug, Clone, PartialEq)]
        pub struct Sections {
            pub hapf: hapf::Section,
            $(pub $module: <$module::Spec as MethodSpec>::Section,)*
        }

        impl Method {
            /// Every method, in the order of runs.csv, tables and legends.
            pub const ALL: [Method; [$(stringify!($variant)),*].len()] = [$(Method::$variant),*];

            /// Its registry entry.
            pub fn info(self) -> &'static MethodInfo {
                match self { $(Method::$variant => &<$module::Spec as MethodSpec>::INFO),* }
            }

            /// Its runs.csv setting columns.
            pub fn columns(self) -> &'static [Column] {
                match self { $(Method::$variant => <$module::Spec as MethodSpec>::COLUMNS),* }
            }
        }

        impl Planner {
            pub fn method(&self) -> Method {
                match self { $(Planner::$variant(_) => Method::$variant),* }
            }

            /// (column, value) of its setting columns.
            pub fn setting_values(&self) -> Vec<(&'static str, f64)> {
                let (cols, vals) = match self {
                    $(Planner::$variant(s) => (<$module::Spec as MethodSpec>::COLUMNS, <$module::Spec as MethodSpec>::values(s))),*
                };
                cols.iter().map(|c| c.name).zip(vals).collect()
            }

            /// The phases of one job of this planner.
            pub fn phases(&self, job: &JobSizes) -> Vec<Phase> {
                match self { $(Planner::$variant(s) => <$module::Spec as MethodSpec>::phases(job, s)),* }
            }
        }

        /// The names of the method sections, `[hapf]` first.
        pub const SECTIONS: &[&str] = &{
            const ALL: [Option<&str>; [$(stringify!($variant)),*].len()] = [$(<$module::Spec as MethodSpec>::SECTION),*];
            const N: usize = { let mut n = 1; let mut i = 0; while i < ALL.len() { if ALL[i].is_some() { n += 1; } i += 1; } n };
            let mut out = ["hapf"; N];
            let (mut i, mut j) = (0, 1);
            while i < ALL.len() { if let Some(s) = ALL[i] { out[j] = s; j += 1; } i += 1; }
            out
        };

        impl Sections {
            /// Takes the method sections out of a sweep file's remaining
            /// top-level keys and validates them; any key left over is not
            /// a field of a sweep file.
            pub fn from_table(file: &str, mut rest: toml::Table, ctx: &SweepContext) -> Result<Sections, InputError> {
                let raw_hapf: hapf::Raw = section(file, "hapf", rest.remove("hapf"))?;
                $(let $module: <$module::Spec as MethodSpec>::Raw = match <$module::Spec as MethodSpec>::SECTION {
                    Some(name) => section(file, name, rest.remove(name))?,
                    None => Default::default(),
                };)*
                if let Some(k) = rest.keys().next() {
                    return Err(InputError::new(file, k.as_str(), format!("unknown field `{k}` (method sections: {})", SECTIONS.join(", "))));
                }
                let hapf = hapf::validate(&raw_hapf, ctx)?;
                let sc = SectionContext { check: ctx.check, methods: ctx.methods, extent: ctx.extent, hapf: &hapf };
                $(let $module = <$module::Spec as MethodSpec>::validate(&$module, &sc)?;)*
                Ok(Sections { hapf, $($module),* })
            }

            /// Every section at its default.
            pub fn defaults() -> Sections {
                let file = "defaults";
                let hapf = hapf::Section::default();
                let sc = SectionContext { check: Checker { file }, methods: &[], extent: 1.0, hapf: &hapf };
                let out = Sections {
                    hapf: hapf.clone(),
                    $($module: <$module::Spec as MethodSpec>::validate(&Default::default(), &sc).expect("the defaults are valid")),*
                };
                out
            }

            /// The plans of the requested methods, each method's in its own
            /// module: methods of the thesis group with the same label
            /// share one job; every other method gets its own.
            pub fn job_plans(&self, requested: &[Method]) -> Vec<JobPlan> {
                let mut plans: Vec<JobPlan> = Vec::new();
                $(if requested.contains(&Method::$variant) {
                    let info = <$module::Spec as MethodSpec>::INFO;
                    for (label, s) in <$module::Spec as MethodSpec>::plans(self, requested) {
                        let planner = Planner::$variant(s);
                        let shared = (info.group == Group::Thesis).then(|| plans.iter_mut().find(|p| p.label == label && p.planners.iter().all(|q| q.method().info().group == Group::Thesis))).flatten();
                        match shared {
                            Some(p) => p.planners.push(planner),
                            None => plans.push(JobPlan { label, seeded: info.seeded, planners: vec![planner] }),
                        }
                    }
                })*
                plans
            }
        }

        /// Calls `$callback! { Variant => module, ... }` with the one list
        /// of methods, so that another crate (the worker) builds its own
        /// dispatch from it: a method without a worker module there is a
        /// compile error.
        #[macro_export]
        macro_rules! with_methods {
            ($callback:ident) => { $callback! { $($variant => $module),* } };
        }
    };
}

/// What the sweep tells section validation.
pub struct SweepContext<'a> {
    pub check: Checker<'a>,
    pub methods: &'a [Method],
    /// The workspace's larger side [m].
    pub extent: f64,
}

impl Method {
    /// Its name in sweep files and runs.csv ([`MethodInfo::name`]).
    pub fn name(self) -> &'static str {
        self.info().name
    }

    /// Its name in the report's prose and the figures ([`MethodInfo::display`]).
    pub fn display(self) -> &'static str {
        self.info().display
    }

    pub fn parse(s: &str) -> Option<Method> {
        Method::ALL.iter().copied().find(|m| m.name() == s)
    }

    /// "harmonic, offline, ...": the known names, for error messages and help.
    pub fn known_names() -> String {
        Method::ALL.iter().map(|m| m.name()).collect::<Vec<_>>().join(", ")
    }

    /// The baselines the report compares against, in registry order.
    pub fn baselines() -> impl Iterator<Item = Method> {
        Method::ALL.iter().copied().filter(|m| m.info().baseline)
    }

    /// The planner methods under test are paired with.
    pub fn reference() -> Method {
        Method::ALL.iter().copied().find(|m| m.info().reference).expect("one method is the reference")
    }

    /// The yardstick of every gap.
    pub fn optimum() -> Method {
        Method::ALL.iter().copied().find(|m| m.info().optimum).expect("one method is the optimum")
    }

    /// The methods with a role in the report's decomposition of the gap.
    pub fn with_role(role: Role) -> impl Iterator<Item = Method> {
        Method::ALL.iter().copied().filter(move |m| m.info().role == Some(role))
    }
}

impl Planner {
    /// The planner of `method` with every setting at its default.
    pub fn default_for(method: Method) -> Planner {
        Sections::defaults().job_plans(&[method]).remove(0).planners.remove(0)
    }
}

/// Every setting column of runs.csv, collected from the methods in
/// registry order, each name once.
pub fn setting_columns() -> Vec<Column> {
    let mut out: Vec<Column> = Vec::new();
    for m in Method::ALL {
        for c in m.columns() {
            if !out.iter().any(|o| o.name == c.name) {
                out.push(*c);
            }
        }
    }
    out
}

methods! {
    Harmonic => harmonic,
    Offline => offline,
    Online => online,
    Ceiling => ceiling,
    Energy => energy,
    Roadmap => roadmap,
    RrtStar => rrt_star,
    PrmStar => prm_star,
    Optimal => optimal,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registry_names_are_unique_and_parse_back() {
        for m in Method::ALL {
            assert_eq!(Method::parse(m.name()), Some(m));
        }
        let mut names: Vec<_> = Method::ALL.iter().map(|m| m.name()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), Method::ALL.len());
        assert_eq!(Method::parse("astar"), None);
        assert_eq!(Method::ALL.iter().filter(|m| m.info().optimum).count(), 1);
        assert_eq!(Method::ALL.iter().filter(|m| m.info().reference).count(), 1);
    }

    #[test]
    fn the_reference_is_anytime_and_start_indexed_methods_are_seeded() {
        assert!(Method::reference().info().anytime, "time-to-match reads the reference's anytime curve");
        for m in Method::ALL {
            assert!(!m.info().start_indexed || m.info().seeded, "{}: a stream per start index needs a seed", m.name());
            assert!(!m.display().is_empty(), "{}", m.name());
        }
    }

    #[test]
    fn every_method_has_a_default_planner_of_its_own_kind() {
        for m in Method::ALL {
            let p = Planner::default_for(m);
            assert_eq!(p.method(), m);
            assert_eq!(p.setting_values().len(), m.columns().len(), "{}", m.name());
        }
    }

    #[test]
    fn setting_columns_are_collected_once_each() {
        let cols: Vec<_> = setting_columns().iter().map(|c| c.name).collect();
        let mut d = cols.clone();
        d.sort();
        d.dedup();
        assert_eq!(d.len(), cols.len());
        assert!(cols.starts_with(&["grid", "overlap", "gamma", "samples", "learning_rate", "k_floor", "k_cap"]), "{cols:?}");
    }

    #[test]
    fn thesis_methods_share_one_job_per_configuration_and_baselines_get_their_own() {
        let mut s = Sections::defaults();
        s.hapf.grid = vec![6, 8];
        s.hapf.overlap = vec![0.3, 0.5];
        s.hapf.samples = vec![500];
        s.online.learning_rate = vec![1.0, 10.0];
        let plans = s.job_plans(&[Method::Harmonic, Method::Offline, Method::Online, Method::RrtStar, Method::Optimal]);
        assert_eq!(plans.len(), 1 + 2 * 2 * 2 + 2, "offline and online share a job per configuration and learning rate");
        assert_eq!(plans[0].planners[0].method(), Method::Harmonic);
        assert!(plans[1..9].iter().all(|p| p.planners.len() == 2 && p.seeded));
        assert_eq!(plans[1].label, "g6_l0.3_gam1_n500_a1");
        let alone: Vec<_> = plans[9..].iter().map(|p| (p.planners[0].method(), p.label.as_str(), p.seeded)).collect();
        assert_eq!(alone, [(Method::RrtStar, "", true), (Method::Optimal, "", false)], "optimal has no seed");
        let no_online = s.job_plans(&[Method::Offline]);
        assert_eq!((no_online.len(), no_online[0].label.as_str()), (4, "g6_l0.3_gam1_n500"), "the learning rate is no axis without online");
        let online = s.job_plans(&[Method::Online]);
        assert_eq!(online.len(), 2 * 2 * 2);
        assert_eq!(online[1].label, "g6_l0.3_gam1_n500_a10");
        assert!(matches!(online[1].planners[0], Planner::Online(o) if o.law.learning_rate == 10.0));
    }
}
