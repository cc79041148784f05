//! The `coordinator` binary: see `coordinator --help`.
//!
//! The root package depends on every crate; the coordinator crate does not
//! depend on the worker crate (the algorithms), so what it needs of it is
//! passed in here: `plan`'s in-process job runner and `probe`'s map.

use hapf_coordinator::cli::Backend;
use hapf_coordinator::probe::ProbeMap;
use hapf_proto::job::MapParams;
use hapf_proto::workspace::Workspace;
use hapf_algorithms::map::harmonic_map::{HarmonicMap, Vector2};

/// The worker crate's map, as `probe` reads it.
struct Probed(HarmonicMap);

impl ProbeMap for Probed {
    fn eval(&self, p: [f64; 2]) -> ([f64; 2], [[f64; 2]; 2]) {
        let (q, j) = self.0.eval(Vector2::new(p[0], p[1]));
        ([q.x, q.y], [[j[(0, 0)], j[(0, 1)]], [j[(1, 0)], j[(1, 1)]]])
    }

    fn punctures(&self) -> Vec<[f64; 2]> {
        self.0.punctures().iter().map(|q| [q.x, q.y]).collect()
    }
}

fn build_map(ws: &Workspace, params: &MapParams) -> Result<Box<dyn ProbeMap>, String> {
    let map = HarmonicMap::build(ws, params).map_err(|e| e.to_string())?;
    Ok(Box::new(Probed(map)))
}

fn main() {
    let backend = Backend { run_job: hapf_worker::run_job::run_job_guarded, build_map };
    std::process::exit(hapf_coordinator::cli::main(&backend));
}
