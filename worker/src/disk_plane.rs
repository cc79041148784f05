//! The disk-to-plane map v(q) = q/(1-|q|²) and the composite f = v∘q
//! (DESIGN.md section 3). STUB: interface fixed, bodies to be written.

use crate::harmonic_map::HarmonicMap;
use nalgebra::{Matrix2, Vector2};

/// v(q) = q / (1 - |q|²).
pub fn v(_q: Vector2<f64>) -> Vector2<f64> {
    unimplemented!()
}

/// J_v⁻¹(q) = ((1-|q|²)/(1+|q|²)) ((1+|q|²) I - 2 q qᵀ), thesis eq. 3.19.
pub fn jv_inv(_q: Vector2<f64>) -> Matrix2<f64> {
    unimplemented!()
}

/// f(p) = v(q(p)) and J_f⁻¹(p) = J_q⁻¹ J_v⁻¹, or None where |q| ≥ 1 or J_q
/// is singular (at or beyond the boundary).
pub fn f_and_jf_inv(_map: &HarmonicMap, _p: Vector2<f64>) -> Option<(Vector2<f64>, Matrix2<f64>)> {
    unimplemented!()
}
