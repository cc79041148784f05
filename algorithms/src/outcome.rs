//! What a method's `solve` gives for one start ([`Outcome`]), before the
//! harness scores it under the objective and makes its row.

use crate::field::rollout::Rollout;
use hapf_proto::geometry::Point;
use hapf_proto::job::Anytime;

/// What one start's solve produced.
pub struct Outcome {
    pub solution: Solution,
    /// The row's `iterations`, where the start has its own (RRT*'s samples);
    /// None takes the prepared one.
    pub iterations: Option<u64>,
    /// The method's own figure of the cost (`optimal`'s T(start)); NaN for
    /// none. A rollout's comes from the rollout.
    pub cost_native: f64,
    /// RRT*'s anytime curve and tree from this start.
    pub anytime: Option<Anytime>,
    /// The path's exact cost, where the method knows it better than the
    /// polyline it returns (the exact shortest path's arcs, sampled for
    /// plots and clearance): the row's `cost`.
    pub exact_cost: Option<f64>,
    /// The estimated error of `cost_native` where the method knows it
    /// (`optimal`: |T_h − T_2h| on the grid, 0 when exact): the row's
    /// `grid_error`; NaN for none.
    pub grid_error: f64,
}

/// A start's result, before scoring.
pub enum Solution {
    /// A closed-loop rollout, measured as flown.
    Flown(Rollout),
    /// A geometric path from the start, scored by the harness.
    Path(Vec<Point>),
    /// No path, for a reason that is no failure (a budget spent): an `ok`
    /// row with `reached` false.
    Unreached(String),
    /// A numerical failure or an unusable start: a `failed` row.
    Failed(String),
}

impl Outcome {
    pub fn of(solution: Solution) -> Outcome {
        Outcome { solution, iterations: None, cost_native: f64::NAN, anytime: None, exact_cost: None, grid_error: f64::NAN }
    }

    pub fn failed(reason: impl Into<String>) -> Outcome {
        Outcome::of(Solution::Failed(reason.into()))
    }
}
