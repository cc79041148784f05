//! The training note under each configuration's table: how long training
//! took, and whether it met its tolerance or ended at the iteration cap.
//!
//! Convergence is read from the training CSVs (training/<config>_seed<s>.csv,
//! one line per policy-iteration step): training met its tolerance when the
//! last step's `policy_change` (the largest relative change of k over the
//! samples, DESIGN.md section 6) is below `[hapf] tolerance`; otherwise it
//! stopped at `[hapf] max_iterations` (ARCHITECTURE.md: "it rarely is ...
//! training usually ends at the cap, and the report says so").

use super::{sig4, Ctx};
use crate::output::{read_training, training_path};
use crate::stats::median;
use std::fmt::Write as _;

/// Per seed of `config` with a training CSV: (seed, steps, last policy_change).
pub(crate) fn convergence(ctx: &Ctx, config: &str) -> Vec<(u64, usize, f64)> {
    let mut seeds: Vec<u64> = ctx.rows.iter().filter(|r| r.config == config).map(|r| r.seed).collect();
    seeds.sort();
    seeds.dedup();
    seeds
        .into_iter()
        .filter_map(|seed| {
            let it = read_training(&training_path(ctx.dir, config, seed)).ok()?;
            let last = it.last()?;
            Some((seed, it.len(), last.policy_change))
        })
        .collect()
}

/// Whether a last policy change meets the tolerance (NaN does not).
pub(crate) fn met(change: f64, tolerance: f64) -> bool {
    change < tolerance
}

pub(crate) fn note(out: &mut String, ctx: &Ctx, config: &str) {
    // Every method shown beside the configuration with a preparation of its
    // own: training, fast marching for `ceiling`, PRM*'s roadmap.
    let notes: Vec<String> = ctx
        .methods(config)
        .into_iter()
        .filter_map(|m| {
            let t: Vec<f64> = ctx.rows_in(config, m).iter().map(|r| r.train_s).filter(|x| x.is_finite()).collect();
            (!t.is_empty()).then(|| format!("{} {} s", m.name(), sig4(median(&t))))
        })
        .collect();
    if !notes.is_empty() {
        let _ = writeln!(out, "Training time (median train_s over seeds, not included in run time): {}.\n", notes.join(", "));
    }
    // The tolerance and the cap are `[hapf]`'s, the stopping rule of the
    // thesis group's policy iteration; `energy` runs a fixed number of
    // iterations and keeps the best by rollouts, so the sentence would
    // misstate its training.
    let thesis = ctx.own_methods(config).iter().any(|m| m.info().group == hapf_proto::methods::Group::Thesis);
    let runs = convergence(ctx, config);
    if runs.is_empty() || !thesis {
        return;
    }
    let tol = ctx.settings.tolerance;
    let (ok, capped): (Vec<_>, Vec<_>) = runs.iter().partition(|r| met(r.2, tol));
    let seeds = |v: &[&(u64, usize, f64)]| {
        let list = v.iter().map(|r| r.0.to_string()).collect::<Vec<_>>().join(", ");
        format!("{} {list}", if v.len() == 1 { "seed" } else { "seeds" })
    };
    let mut line = format!(
        "Training convergence (training/*.csv): the last policy change (largest relative change of k) is below the \
         tolerance {} in {} of {} seeds",
        tol,
        ok.len(),
        runs.len()
    );
    if !ok.is_empty() {
        let _ = write!(line, " (met: {})", seeds(&ok));
    }
    if !capped.is_empty() {
        let change: Vec<f64> = capped.iter().map(|r| r.2).collect();
        let _ = write!(
            line,
            "; it ended at the iteration cap ({} iterations) without meeting it for {} \
             (median last policy change {})",
            ctx.settings.max_iterations,
            seeds(&capped),
            sig4(median(&change))
        );
    }
    let _ = writeln!(out, "{line}.\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_change_below_the_tolerance_meets_it_and_nan_does_not() {
        assert!(met(9e-4, 1e-3));
        assert!(!met(1e-3, 1e-3));
        assert!(!met(f64::NAN, 1e-3));
    }
}
