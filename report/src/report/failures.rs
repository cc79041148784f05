//! "Why runs ended without the goal": when any row of the sweep is
//! unreached or not `ok`, per method how many rows ended so and why, the
//! reasons grouped by what they say (the texts the rollouts write in
//! algorithms/src/field/rollout.rs, the baselines in algorithms/src/baselines/, and
//! the service when it gives a job up). A text no group knows counts as
//! "other", so a new reason shows up rather than vanishing.
//!
//! A row is counted when it did not reach the goal or its status is not
//! `ok` (a reached row's remark, such as a path touching an obstacle, is no
//! ending). Rows are counted, not starts: seeds and configurations add up.

use hapf_proto::job::{Method, RunRow, Status};
use std::fmt::Write as _;

/// One kind of ending: its name in the table, what it means, and the
/// leading words (or, with a leading `*`, words anywhere) of the reasons
/// that are of it. The first group that matches takes the row.
struct Kind {
    name: &'static str,
    meaning: &'static str,
    says: &'static [&'static str],
}

/// The kinds, in the order the table shows them. A row whose status is
/// `timeout` is "job timeout" whatever its text; a `failed` row that no
/// failure kind matches is "failed (other)", an `ok` one "other".
const KINDS: &[Kind] = &[
    Kind { name: "stalled", meaning: "|u| stayed below the stall speed (a false equilibrium of the field)", says: &["stalled at"] },
    Kind { name: "circling", meaning: "the path moved less than 1% of its arc over the stall time", says: &["circling at"] },
    Kind { name: "time limit", meaning: "the simulated time limit passed first", says: &["time limit at"] },
    Kind { name: "step budget", meaning: "[rollout] max_steps integrator steps spent", says: &["step budget of"] },
    Kind { name: "wall budget", meaning: "[rollout] wall_limit_s spent (machine-dependent)", says: &["wall budget of"] },
    Kind { name: "left the free space", meaning: "the path crossed an obstacle or the boundary", says: &["left the free space"] },
    Kind { name: "cost cap", meaning: "abandoned when its cost passed the cap it was given", says: &["abandoned at"] },
    Kind {
        name: "integrator / invalid map",
        meaning: "the integrator could not step on: the map is invalid there or the dynamics are not finite",
        says: &["the integrator could not", "at the start"],
    },
    Kind { name: "no path (sampling)", meaning: "RRT* found no path within its iterations", says: &["no path to the goal within"] },
    Kind { name: "no roadmap connection", meaning: "PRM*: no free edge from the start to the roadmap's reaching part", says: &["no free edge from the start"] },
    Kind { name: "start not free", meaning: "the start is not in the free space", says: &["start ("] },
    Kind { name: "out of memory", meaning: "a worker's allocation failed under its address-space cap", says: &["out of memory"] },
    Kind { name: "panic", meaning: "the job panicked (a bug)", says: &["the job panicked"] },
    Kind { name: "worker lost", meaning: "the job's workers kept dying, going silent or sending bad results", says: &["*attempts; gave up"] },
    Kind {
        name: "preparation failed",
        meaning: "training, the critic, the roadmap or the fast-marching solve failed",
        says: &["*failed to prepare", "*training failed", "*training did not run", "the PRM* roadmap failed", "fast marching failed"],
    },
];

const TIMEOUT: &str = "job timeout";
const FAILED_OTHER: &str = "failed (other)";
const OTHER: &str = "other";

/// Whether a row ended without the goal.
pub(crate) fn ended(r: &RunRow) -> bool {
    !r.reached || r.status != Status::Ok
}

/// The kind a row's ending is of (the table's column name).
pub(crate) fn kind_of(r: &RunRow) -> &'static str {
    if r.status == Status::Timeout {
        return TIMEOUT;
    }
    let text = r.reason.trim();
    let says = |w: &str| match w.strip_prefix('*') {
        Some(anywhere) => text.contains(anywhere),
        None => text.starts_with(w),
    };
    match KINDS.iter().find(|k| k.says.iter().any(|w| says(w))) {
        Some(k) => k.name,
        None if r.status == Status::Failed => FAILED_OTHER,
        None => OTHER,
    }
}

/// Every column the table may have, in order.
fn all_kinds() -> impl Iterator<Item = (&'static str, &'static str)> {
    KINDS
        .iter()
        .map(|k| (k.name, k.meaning))
        .chain([(TIMEOUT, "the job overran [service] job_timeout_s on every retry"), (FAILED_OTHER, "a failed row with another reason"), (OTHER, "an unreached row with another reason")])
}

/// The section, or nothing when every row reached the goal.
pub(crate) fn section(out: &mut String, rows: &[RunRow]) {
    let ended_rows: Vec<&RunRow> = rows.iter().filter(|r| ended(r)).collect();
    if ended_rows.is_empty() {
        return;
    }
    let kinds: Vec<(&str, &str)> = all_kinds().filter(|(k, _)| ended_rows.iter().any(|r| kind_of(r) == *k)).collect();
    let _ = writeln!(
        out,
        "## Why runs ended without the goal\n\n{} of {} rows did not reach the goal or did not end `ok`: per method, by the kind \
         of their `reason` (runs.csv has the whole text).\n",
        ended_rows.len(),
        rows.len()
    );
    let _ = write!(out, "| method | rows | ended |");
    for (k, _) in &kinds {
        let _ = write!(out, " {k} |");
    }
    let _ = write!(out, "\n|:---|---:|---:|");
    for _ in &kinds {
        out.push_str("---:|");
    }
    out.push('\n');
    for m in Method::ALL {
        let mine: Vec<&RunRow> = rows.iter().filter(|r| r.method == m).collect();
        let gone: Vec<&&RunRow> = mine.iter().filter(|r| ended(r)).collect();
        if gone.is_empty() {
            continue;
        }
        let _ = write!(out, "| {} | {} | {} |", m.name(), mine.len(), gone.len());
        for (k, _) in &kinds {
            let n = gone.iter().filter(|r| kind_of(r) == *k).count();
            let _ = write!(out, " {} |", if n == 0 { "·".to_string() } else { n.to_string() });
        }
        out.push('\n');
    }
    out.push('\n');
    for (k, meaning) in &kinds {
        let example = ended_rows.iter().find(|r| kind_of(r) == *k).map(|r| r.reason.as_str()).unwrap_or("");
        let example = if example.chars().count() > 160 { format!("{}…", example.chars().take(160).collect::<String>()) } else { example.to_string() };
        let _ = writeln!(out, "- **{k}**: {meaning}; e.g. \"{example}\"");
    }
    out.push('\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(status: Status, reached: bool, reason: &str) -> RunRow {
        let job = hapf_proto::fixtures::unit_square_job("j", "c", vec![Method::Harmonic]);
        let mut r = RunRow::template(&job, &job.methods[0], 0);
        (r.status, r.reached, r.reason) = (status, reached, reason.into());
        r
    }

    #[test]
    fn each_reason_text_the_worker_writes_falls_in_its_kind() {
        for (status, reason, kind) in [
            (Status::Ok, "stalled at (1, 2), 0.5 m from the goal: |u| < 1e-6 m/s for 10 s", "stalled"),
            (Status::Ok, "circling at (1, 2), 0.5 m from the goal: it moved", "circling"),
            (Status::Ok, "time limit at (1, 2) after 3000 s", "time limit"),
            (Status::Ok, "step budget of 3 steps spent at (1, 2)", "step budget"),
            (Status::Ok, "wall budget of 60 s spent at (1, 2)", "wall budget"),
            (Status::Failed, "the integrator could not step on near (1, 2) at t = 0.1 s", "integrator / invalid map"),
            (Status::Failed, "at the start (1, 2): the map is not valid", "integrator / invalid map"),
            (Status::Ok, "no path to the goal within 100 iterations (50 vertices)", "no path (sampling)"),
            (Status::Ok, "no free edge from the start to the 30 nearest roadmap points", "no roadmap connection"),
            (Status::Failed, "offline training failed: singular", "preparation failed"),
            (Status::Failed, "ceiling failed to prepare: no grid", "preparation failed"),
            (Status::Failed, "fast marching failed: too big", "preparation failed"),
            (Status::Failed, "the job panicked: index out of bounds", "panic"),
            (Status::Failed, "out of memory: job estimate 1 GB", "out of memory"),
            (Status::Failed, "worker died (signal 9) on 3 attempts; gave up", "worker lost"),
            (Status::Timeout, "timed out after 3600 s on 3 attempts; gave up", "job timeout"),
            (Status::Failed, "something new", "failed (other)"),
            (Status::Ok, "something new", "other"),
            (Status::Ok, "", "other"),
        ] {
            assert_eq!(kind_of(&row(status, false, reason)), kind, "{reason}");
        }
        // A reached ok row with a remark did not end.
        assert!(!ended(&row(Status::Ok, true, "the path touches an obstacle or the boundary")));
        assert!(ended(&row(Status::Failed, true, "")));
    }
}
