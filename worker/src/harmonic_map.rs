//! The harmonic map q: W -> punctured unit disk, by the panel method
//! (DESIGN.md section 2). STUB: interface fixed, bodies to be written.

use hapf_proto::job::MapParams;
use hapf_proto::workspace::Workspace;
use nalgebra::{Matrix2, Vector2};

/// Why a map could not be built.
#[derive(Debug, Clone, PartialEq)]
pub struct MapError(pub String);

impl std::fmt::Display for MapError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "harmonic map: {}", self.0)
    }
}
impl std::error::Error for MapError {}

/// A built harmonic map of one workspace.
#[derive(Debug, Clone)]
pub struct HarmonicMap {}

impl HarmonicMap {
    /// Builds the map: panels, the (N+M)x(N+M) system, one factorisation.
    pub fn build(_ws: &Workspace, _params: &MapParams) -> Result<HarmonicMap, MapError> {
        unimplemented!("harmonic map")
    }

    /// q(p) and J_q(p) = ∂q/∂p at a point p of the workspace frame.
    pub fn eval(&self, _p: Vector2<f64>) -> (Vector2<f64>, Matrix2<f64>) {
        unimplemented!("harmonic map")
    }

    /// q(p) alone.
    pub fn q(&self, p: Vector2<f64>) -> Vector2<f64> {
        self.eval(p).0
    }

    /// The computed punctures Q_k, one per obstacle, in obstacle order.
    pub fn punctures(&self) -> &[Vector2<f64>] {
        unimplemented!("harmonic map")
    }

    /// The longest panel length, in workspace units.
    pub fn panel_length(&self) -> f64 {
        unimplemented!("harmonic map")
    }

    /// q⁻¹(target) by damped Newton, or None when it does not converge to a
    /// point of W.
    pub fn inverse(&self, _target: Vector2<f64>) -> Option<Vector2<f64>> {
        unimplemented!("harmonic map")
    }
}
