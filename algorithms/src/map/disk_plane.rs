//! The disk-to-plane map v(q) = q/(1-|q|²) and the composite f = v∘q
//! (DESIGN.md section 3). v sends the open unit disk onto the plane, so the
//! outer boundary goes to infinity and obstacle k to the point V_k = v(Q_k).

// `!(x < 1.0)` is meant: it is true for NaN too, which must be refused.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::map::harmonic_map::HarmonicMap;
use nalgebra::{Matrix2, Vector2};

/// v(q) = q / (1 - |q|²), DESIGN.md section 3. Only meaningful for |q| < 1.
pub fn v(q: Vector2<f64>) -> Vector2<f64> {
    q / (1.0 - q.norm_squared())
}

/// J_v(q) = I/(1-|q|²) + 2 q qᵀ/(1-|q|²)², DESIGN.md section 3.
pub fn jv(q: Vector2<f64>) -> Matrix2<f64> {
    let s = 1.0 - q.norm_squared();
    Matrix2::identity() / s + q * q.transpose() * (2.0 / (s * s))
}

/// J_v⁻¹(q) = ((1-|q|²)/(1+|q|²)) ((1+|q|²) I - 2 q qᵀ), thesis eq. 3.19.
pub fn jv_inv(q: Vector2<f64>) -> Matrix2<f64> {
    let r2 = q.norm_squared();
    (Matrix2::identity() * (1.0 + r2) - q * q.transpose() * 2.0) * ((1.0 - r2) / (1.0 + r2))
}

/// f(p) = v(q(p)) and J_f⁻¹(p) = J_q⁻¹(p) J_v⁻¹(q(p)), DESIGN.md section 3.
///
/// None where p is not in the open free space W, where |q| ≥ 1 (the
/// discrete map can slightly exceed 1 within about a panel length of the
/// outer boundary, DESIGN.md section 2 "Validity"), or where det J_q ≤ 0 or
/// is not finite (the map is singular or folds there, at a boundary).
pub fn f_and_jf_inv(map: &HarmonicMap, p: Vector2<f64>) -> Option<(Vector2<f64>, Matrix2<f64>)> {
    if !map.workspace().is_free([p.x, p.y]) {
        return None;
    }
    let (q, jq) = map.eval(p);
    if !(q.norm_squared() < 1.0) {
        return None;
    }
    let det = jq.determinant();
    if !(det > 0.0 && det.is_finite()) {
        return None;
    }
    let jq_inv = jq.try_inverse()?;
    Some((v(q), jq_inv * jv_inv(q)))
}

#[cfg(test)]
mod tests {
    use super::*;

    const POINTS: [[f64; 2]; 5] = [[0.0, 0.0], [0.3, -0.2], [-0.7, 0.5], [0.05, 0.95], [-0.99, 0.0]];

    #[test]
    fn jv_inverse_is_the_inverse_of_jv() {
        for [x, y] in POINTS {
            let q = Vector2::new(x, y);
            let prod = jv_inv(q) * jv(q);
            assert!((prod - Matrix2::identity()).norm() < 1e-10, "q={q:?}: {prod}");
            let direct = jv(q).try_inverse().unwrap();
            assert!((direct - jv_inv(q)).norm() <= 1e-12 * direct.norm().max(1.0));
        }
    }

    #[test]
    fn jv_matches_finite_differences_of_v() {
        let h = 1e-7;
        for [x, y] in POINTS {
            let q = Vector2::new(x, y);
            let mut fd = Matrix2::zeros();
            for k in 0..2 {
                let mut e = Vector2::zeros();
                e[k] = h;
                fd.set_column(k, &((v(q + e) - v(q - e)) / (2.0 * h)));
            }
            let rel = (fd - jv(q)).norm() / jv(q).norm();
            assert!(rel < 1e-6, "q={q:?}: relative error {rel}");
            // And J_v⁻¹ times the finite-difference J_v is the identity.
            assert!((jv_inv(q) * fd - Matrix2::identity()).norm() < 1e-6);
        }
    }

    fn small_map() -> HarmonicMap {
        use hapf_proto::workspace::{Obstacle, Workspace};
        let ws = Workspace::new(
            "square".into(),
            vec![[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]],
            vec![Obstacle::Disk { center: [1.5, 2.0], radius: 0.5 }],
            "test",
        )
        .unwrap();
        HarmonicMap::build(&ws, &hapf_proto::job::MapParams::uniform(200)).unwrap()
    }

    #[test]
    fn jf_inverse_inverts_finite_differences_of_f() {
        let map = small_map();
        let f = |p: Vector2<f64>| v(map.q(p));
        let h = 1e-6;
        for [x, y] in [[3.0, 3.0], [0.5, 0.5], [2.6, 2.0], [3.5, 1.0]] {
            let p = Vector2::new(x, y);
            let (fp, jf_inv) = f_and_jf_inv(&map, p).unwrap();
            assert!((fp - f(p)).norm() < 1e-12);
            let mut fd = Matrix2::zeros();
            for k in 0..2 {
                let mut e = Vector2::zeros();
                e[k] = h;
                fd.set_column(k, &((f(p + e) - f(p - e)) / (2.0 * h)));
            }
            assert!((jf_inv * fd - Matrix2::identity()).norm() < 1e-6, "p={p:?}");
        }
    }

    #[test]
    fn f_is_refused_off_the_free_space() {
        let map = small_map();
        for [x, y] in [[1.5, 2.0], [1.5, 2.45], [-0.1, 2.0], [5.0, 5.0], [2.0, 0.0]] {
            assert!(f_and_jf_inv(&map, Vector2::new(x, y)).is_none(), "({x}, {y})");
        }
    }

    #[test]
    fn v_sends_the_disk_onto_the_plane() {
        assert_eq!(v(Vector2::zeros()), Vector2::zeros());
        let q = Vector2::new(0.6, 0.0);
        assert!((v(q).x - 0.6 / 0.64).abs() < 1e-15);
        assert!(v(Vector2::new(0.0, 0.999_999)).y > 1e5);
    }
}
