//! The sweep's axes as the report and plots read them from runs.csv rows:
//! which axes exist, which were swept, and the key that pairs rows of
//! different methods on the same problem. A leaf module (rows in, numbers
//! out), so that the report and the plots can both depend on it.

use hapf_proto::job::RunRow;

/// More distinct starts than this in a configuration make a sweep one of
/// "many starts" (random starts): the plots then draw the gap CDF and map
/// instead of one figure per start, and report.md summarises its per-start
/// tables over starts instead of listing every start. The thesis's sweeps
/// have four starts and keep the thesis layout.
pub const MANY_STARTS: usize = 8;

/// What an axis parameterises: a HAPF configuration (grid, overlap, γ,
/// samples, learning rate), the gain box and barrier of the methods beyond
/// the thesis (ε, K, b: `ceiling` and `energy`, whose rows carry their own
/// configuration label), or the cost functional every method shares
/// (β, ρ, ū).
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

/// An axis: its name, its kind, and how to read it from a row (NaN when it
/// does not apply to the row's method).
pub type Axis = (&'static str, AxisKind, fn(&RunRow) -> f64);

/// Every axis, in the order of runs.csv's columns.
pub const AXES: [Axis; 11] = [
    ("grid", AxisKind::Hapf, |r| r.grid.map_or(f64::NAN, |g| g as f64)),
    ("overlap", AxisKind::Hapf, |r| r.overlap),
    ("gamma", AxisKind::Hapf, |r| r.gamma),
    ("samples", AxisKind::Hapf, |r| r.samples.map_or(f64::NAN, |n| n as f64)),
    ("learning_rate", AxisKind::Hapf, |r| r.learning_rate),
    ("k_floor", AxisKind::Beyond, |r| r.k_floor),
    ("k_cap", AxisKind::Beyond, |r| r.k_cap),
    ("barrier", AxisKind::Beyond, |r| r.barrier),
    ("beta", AxisKind::Cost, |r| r.beta),
    ("rho", AxisKind::Cost, |r| r.rho),
    ("u_max", AxisKind::Cost, |r| r.u_max),
];

/// The value of axis `name` in row `r` (NaN for an unknown name).
pub fn axis_value(name: &str, r: &RunRow) -> f64 {
    AXES.iter().find(|a| a.0 == name).map_or(f64::NAN, |a| (a.2)(r))
}

/// The axes with more than one value among the rows, values sorted.
pub fn swept_axes(rows: &[RunRow]) -> Vec<SweptAxis> {
    AXES.iter()
        .filter_map(|(name, _, get)| {
            let mut v: Vec<f64> = rows.iter().map(get).filter(|x| x.is_finite()).collect();
            v.sort_by(f64::total_cmp);
            v.dedup();
            (v.len() > 1).then_some(SweptAxis { name, values: v })
        })
        .collect()
}

/// Whether a row belongs to a HAPF configuration: it carries a value of
/// some HAPF axis. Rows that carry none (rrt_star, optimal, and harmonic
/// when it runs once per cost configuration) are partners, shown beside
/// every HAPF configuration with the same cost parameters.
pub fn is_configured(r: &RunRow) -> bool {
    AXES.iter().any(|(_, kind, get)| *kind == AxisKind::Hapf && get(r).is_finite())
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
        let mut h = row(Method::Harmonic);
        (h.grid, h.overlap, h.gamma, h.samples, h.learning_rate) = (None, f64::NAN, f64::NAN, None, f64::NAN);
        assert!(!is_configured(&h));
    }

    #[test]
    fn the_gain_box_and_barrier_are_axes_of_ceiling_and_energy_rows_only() {
        use hapf_proto::beyond::CeilingParams;
        use hapf_proto::job::Planner;
        let job = hapf_proto::fixtures::unit_square_job("j", "c", vec![Method::Ceiling]);
        let at = |k_cap: f64| RunRow::template(&job, &Planner::Ceiling(CeilingParams { k_cap, ..CeilingParams::DEFAULT }), 0);
        let (a, b) = (at(10.0), at(1000.0));
        assert_eq!((axis_value("k_floor", &a), axis_value("k_cap", &a)), (CeilingParams::DEFAULT.k_floor, 10.0));
        assert!(axis_value("barrier", &a).is_nan() && axis_value("k_cap", &row(Method::Offline)).is_nan());
        // A ceiling row stays a partner of the HAPF configurations.
        assert!(!is_configured(&a));
        let swept = swept_axes(&[a, b, row(Method::Energy)]);
        assert_eq!(swept.iter().map(|s| s.name).collect::<Vec<_>>(), ["k_floor", "k_cap"]);
        assert_eq!(swept[1].values, vec![10.0, 20.0, 1000.0]);
    }

    #[test]
    fn only_axes_with_two_values_are_swept() {
        let mut a = row(Method::Offline);
        let mut b = a.clone();
        (a.gamma, b.gamma) = (0.1, 10.0);
        let s = swept_axes(&[a.clone(), b]);
        assert_eq!(s, vec![SweptAxis { name: "gamma", values: vec![0.1, 10.0] }]);
        assert_eq!(axis_value("gamma", &a), 0.1);
        assert!(axis_value("nope", &a).is_nan());
    }
}
