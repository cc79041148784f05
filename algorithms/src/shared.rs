//! What the methods of one job share ([`Shared`]): the settings of how to
//! solve, the harmonic map built once from them, and each `[hapf]`
//! configuration's offline training, so that `offline` trains it once and
//! `online` started from the offline weights takes it (the thesis group
//! through the same interface as every other method).

use crate::field::controller::Controller;
use crate::thesis::training::{train_offline, value_field, Trained};
use crate::map::harmonic_map::HarmonicMap;
use crate::problem::Problem;
use hapf_proto::job::{HapfParams, Job, MapParams, RolloutParams, TrainingIter, ValueField};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

/// The offline training of one `[hapf]` configuration (DESIGN.md sections
/// 5-6), with its wall time and the value field drawn from it.
pub struct OfflineTraining {
    pub trained: Trained,
    pub train_s: f64,
    pub value: ValueField,
}

/// What the methods of one job share: the settings of how to solve (the
/// map's, the rollouts', the seed), the harmonic map built from them, and
/// each configuration's offline training.
pub struct Shared {
    pub map_params: MapParams,
    pub rollout: RolloutParams,
    pub seed: u64,
    map: OnceLock<Result<Arc<HarmonicMap>, String>>,
    #[allow(clippy::type_complexity)]
    offline: Mutex<Vec<(HapfParams, Arc<OnceLock<Result<Arc<OfflineTraining>, String>>>)>>,
}

impl Shared {
    pub fn of_job(job: &Job) -> Shared {
        Shared { map_params: job.map, rollout: job.rollout, seed: job.seed, map: OnceLock::new(), offline: Mutex::new(Vec::new()) }
    }

    /// The controller of the problem on `map`: weight γ (it enters
    /// `offline`'s policy improvement and every row's `cost_native`,
    /// ∫ Q + γW), the vortex columns R beside P when `circulation`
    /// (DESIGN.md section 15), and τ of the job's `[map] tau` (section 16).
    pub fn controller<'m>(&self, map: &'m HarmonicMap, problem: &Problem, gamma: f64, circulation: bool) -> Result<Controller<'m>, String> {
        Ok(Controller::new(map, problem.goal, &problem.cost(), gamma)?.with_circulation(circulation).with_tau(self.map_params.tau))
    }

    /// The harmonic map of the problem's workspace at the job's map
    /// settings (the process keeps the last one built,
    /// [`HarmonicMap::shared`]); a failed build is every caller's reason.
    pub fn map(&self, problem: &Problem) -> Result<Arc<HarmonicMap>, String> {
        self.map.get_or_init(|| HarmonicMap::shared(problem.workspace, &self.map_params).map_err(|e| e.to_string())).clone()
    }

    /// The offline training of `hapf`, run on first use and kept. An error
    /// is the map's or the controller's as they give it, or the training's
    /// as "offline training failed: …".
    pub fn offline(&self, problem: &Problem, hapf: &HapfParams) -> Result<Arc<OfflineTraining>, String> {
        let cell = {
            let mut kept = self.offline.lock().unwrap_or_else(|e| e.into_inner());
            match kept.iter().find(|(h, _)| h == hapf) {
                Some((_, c)) => Arc::clone(c),
                None => {
                    let c = Arc::new(OnceLock::new());
                    kept.push((*hapf, Arc::clone(&c)));
                    c
                }
            }
        };
        cell.get_or_init(|| {
            let map = self.map(problem)?;
            let ctl = self.controller(&map, problem, hapf.gamma, false)?;
            let t = Instant::now();
            let trained = train_offline(problem.workspace, self.seed, hapf, &map, &ctl).map_err(|e| format!("offline training failed: {e}"))?;
            let train_s = t.elapsed().as_secs_f64();
            let value = value_field(problem.workspace, &ctl, &trained);
            Ok(Arc::new(OfflineTraining { trained, train_s, value }))
        })
        .clone()
    }

    /// The training records and value field of every offline training that
    /// ran and succeeded, for the job's side files.
    pub fn offline_side(&self) -> (Vec<TrainingIter>, Option<ValueField>) {
        let kept = self.offline.lock().unwrap_or_else(|e| e.into_inner());
        let mut training = Vec::new();
        let mut value = None;
        for (_, cell) in kept.iter() {
            if let Some(Ok(t)) = cell.get() {
                training.extend(t.trained.iterations.iter().cloned());
                value = Some(t.value.clone());
            }
        }
        (training, value)
    }
}
