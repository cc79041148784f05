//! The sweep's axes as the report and plots read them from runs.csv rows:
//! which axes exist, which were swept, and the key that pairs rows of
//! different methods on the same problem. A leaf module (rows in, numbers
//! out), so that the report and the plots can both depend on it.

use hapf_proto::job::RunRow;
use hapf_proto::methods::{setting_columns, ColumnKind};

/// More distinct starts than this in a configuration make a sweep one of
/// "many starts" (random starts): the plots then draw the gap CDF and map
/// instead of one figure per start, and report.md summarises its per-start
/// tables over starts instead of listing every start. The thesis's sweeps
/// have four starts and keep the thesis layout.
pub const MANY_STARTS: usize = 8;

/// What an axis parameterises: a HAPF configuration (grid, overlap, γ,
/// samples, learning rate), a setting of a method alone in its jobs (the
/// gain box and barrier of `ceiling` and `energy`, PRM*'s milestones: its
/// rows carry their own configuration label), or the cost functional every
/// method shares (β, ρ, ū).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AxisKind {
    Hapf,
    Beyond,
    Cost,
}

/// One sweep axis and the values it took in the rows.
#[derive(Debug, Clone, PartialEq)]
pub struct SweptAxis {
    pub name: &'static str,
    pub values: Vec<f64>,
}

/// An axis: its name and its kind. Its value in a row is [`axis_value`].
pub type Axis = (&'static str, AxisKind);

/// The cost axes, which every row carries.
const COST_AXES: [&str; 3] = ["beta", "rho", "u_max"];

/// Every axis: the methods' setting columns (collected from their modules,
/// in runs.csv order), then the cost axes.
pub fn axes() -> Vec<Axis> {
    let mut out: Vec<Axis> = setting_columns()
        .iter()
        .map(|c| (c.name, if c.kind == ColumnKind::Hapf { AxisKind::Hapf } else { AxisKind::Beyond }))
        .collect();
    out.extend(COST_AXES.iter().map(|n| (*n, AxisKind::Cost)));
    out
}

/// The value of axis `name` in row `r` (NaN for an unknown name).
pub fn axis_value(name: &str, r: &RunRow) -> f64 {
    match name {
        "beta" => r.beta,
        "rho" => r.rho,
        "u_max" => r.u_max,
        setting => r.setting(setting),
    }
}

/// The axes that take more than one value among the rows of one method,
/// with every value they take (sorted). An axis whose value differs only
/// between methods (ceiling's default circulation W = 3·10⁷ beside energy's
/// 0) is a difference of defaults, not a sweep, and gets no main effect.
pub fn swept_axes(rows: &[RunRow]) -> Vec<SweptAxis> {
    let sorted = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    axes()
        .into_iter()
        .filter_map(|(name, _)| {
            let of = |m: Option<hapf_proto::job::Method>| {
                sorted(rows.iter().filter(|r| m.is_none_or(|m| r.method == m)).map(|r| axis_value(name, r)).filter(|x| x.is_finite()).collect())
            };
            let swept = hapf_proto::job::Method::ALL.iter().any(|m| of(Some(*m)).len() > 1);
            swept.then(|| SweptAxis { name, values: of(None) })
        })
        .collect()
}

/// Whether a row belongs to a HAPF configuration: it carries a value of
/// some HAPF axis. Rows that carry none (rrt_star, optimal, and harmonic
/// when it runs once per cost configuration) are partners, shown beside
/// every HAPF configuration with the same cost parameters.
pub fn is_configured(r: &RunRow) -> bool {
    setting_columns().iter().any(|c| c.kind == ColumnKind::Hapf && r.setting(c.name).is_finite())
}

/// The cost parameters (β, ρ, ū) as bits: equal exactly when two rows were
/// scored by the same functional.
pub type CostKey = (u64, u64, u64);

pub fn cost_key(r: &RunRow) -> CostKey {
    (r.beta.to_bits(), r.rho.to_bits(), r.u_max.to_bits())
}

/// The key that pairs rows of different methods on the same problem:
/// (β, ρ, ū) as bits, and the start.
pub fn problem_key(r: &RunRow) -> (u64, u64, u64, usize) {
    let (b, r0, u) = cost_key(r);
    (b, r0, u, r.start_index)
}

#[cfg(test)]
mod tests {
    use super::*;
    use hapf_proto::job::Method;

    fn row(method: Method) -> RunRow {
        let job = hapf_proto::fixtures::unit_square_job("j", "c", vec![method]);
        RunRow::template(&job, &job.methods[0].clone(), 0)
    }

    #[test]
    fn hapf_rows_are_configured_and_baseline_rows_are_partners() {
        assert!(is_configured(&row(Method::Offline)));
        assert!(!is_configured(&row(Method::RrtStar)));
        assert!(!is_configured(&row(Method::Optimal)));
        // A harmonic row without HAPF axes (one job per cost configuration) is a partner.
        assert!(!is_configured(&row(Method::Harmonic)));
    }

    #[test]
    fn the_gain_box_and_barrier_are_axes_of_ceiling_and_energy_rows_only() {
        use hapf_proto::job::{CeilingParams, Planner};
        let job = hapf_proto::fixtures::unit_square_job("j", "c", vec![Method::Ceiling]);
        let at = |k_cap: f64| RunRow::template(&job, &Planner::Ceiling(CeilingParams { k_cap, ..CeilingParams::DEFAULT }), 0);
        let (a, b) = (at(10.0), at(1000.0));
        assert_eq!((axis_value("k_floor", &a), axis_value("k_cap", &a)), (CeilingParams::DEFAULT.k_floor, 10.0));
        assert!(axis_value("barrier", &a).is_nan() && axis_value("k_cap", &row(Method::Offline)).is_nan());
        // A ceiling row stays a partner of the HAPF configurations.
        assert!(!is_configured(&a));
        let swept = swept_axes(&[a, b, row(Method::Energy)]);
        // k_floor and circulation differ only between ceiling's and
        // energy's defaults: no sweep.
        assert_eq!(swept.iter().map(|s| s.name).collect::<Vec<_>>(), ["k_cap"]);
        assert_eq!(swept[0].values, vec![10.0, hapf_proto::job::EnergyParams::DEFAULT.k_cap, 1000.0]);
    }

    #[test]
    fn only_axes_with_two_values_are_swept() {
        let mut a = row(Method::Offline);
        let mut b = a.clone();
        a.settings.insert("gamma".into(), 0.1);
        b.settings.insert("gamma".into(), 10.0);
        let s = swept_axes(&[a.clone(), b]);
        assert_eq!(s, vec![SweptAxis { name: "gamma", values: vec![0.1, 10.0] }]);
        assert_eq!(axis_value("gamma", &a), 0.1);
        assert!(axis_value("nope", &a).is_nan());
    }
}
