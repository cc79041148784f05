//! Dense LU factorisation with partial pivoting, `P A = L U`, by faer's
//! blocked, recursive kernel (cache-efficient, unlike nalgebra's unblocked
//! LU: about 4x faster at the map's N+M ≈ 1200). It runs sequentially
//! (`Par::Seq`): maps are built inside rayon tasks and worker processes
//! whose thread budget must not be oversubscribed.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::lu::partial_pivoting::{factor, solve};
use faer::perm::PermRef;
use faer::{Conj, MatMut, MatRef, Par};
use nalgebra::DMatrix;

/// faer's signature of a solve with packed factors (L, U, P, conj, rhs,
/// par, scratch), shared by the plain and the transposed solve.
type PackedSolve = fn(MatRef<'_, f64>, MatRef<'_, f64>, PermRef<'_, usize>, Conj, MatMut<'_, f64>, Par, &mut MemStack);

/// The packed factors of a nonsingular square matrix: the strict lower
/// triangle holds L (unit diagonal implied), the upper triangle holds U,
/// and `forward`/`inverse` the row permutation P and P⁻¹.
pub(super) struct Lu {
    packed: DMatrix<f64>,
    forward: Vec<usize>,
    inverse: Vec<usize>,
}

impl Lu {
    /// Factors `a` in place, `P A = L U`. None when a pivot of U is zero or
    /// not finite (A singular to working precision, or not finite itself).
    pub(super) fn factor(mut a: DMatrix<f64>) -> Option<Lu> {
        let n = a.nrows();
        if a.ncols() != n {
            return None;
        }
        let mut forward = vec![0usize; n];
        let mut inverse = vec![0usize; n];
        let scratch = factor::lu_in_place_scratch::<usize, f64>(n, n, Par::Seq, Default::default());
        factor::lu_in_place(
            MatMut::from_column_major_slice_mut(a.as_mut_slice(), n, n),
            &mut forward,
            &mut inverse,
            Par::Seq,
            MemStack::new(&mut MemBuffer::new(scratch)),
            Default::default(),
        );
        let pivots_ok = (0..n).all(|i| {
            let u = a[(i, i)];
            u != 0.0 && u.is_finite()
        });
        pivots_ok.then_some(Lu { packed: a, forward, inverse })
    }

    fn order(&self) -> usize {
        self.packed.nrows()
    }

    fn factors(&self) -> MatRef<'_, f64> {
        let n = self.order();
        MatRef::from_column_major_slice(self.packed.as_slice(), n, n)
    }

    fn permutation(&self) -> PermRef<'_, usize> {
        PermRef::new_checked(&self.forward, &self.inverse, self.order())
    }

    /// Overwrites the columns of `b` with A⁻¹ b: x = U⁻¹ L⁻¹ P b.
    pub(super) fn solve_in_place(&self, b: &mut DMatrix<f64>) {
        self.apply(b, solve::solve_in_place_scratch::<usize, f64>, solve::solve_in_place_with_conj);
    }

    /// Overwrites the columns of `b` with A⁻ᵀ b: Aᵀ = Uᵀ Lᵀ P, so
    /// z = P⁻¹ L⁻ᵀ U⁻ᵀ b.
    pub(super) fn solve_transpose_in_place(&self, b: &mut DMatrix<f64>) {
        self.apply(
            b,
            solve::solve_transpose_in_place_scratch::<usize, f64>,
            solve::solve_transpose_in_place_with_conj,
        );
    }

    /// Runs one of faer's two packed-LU solves on `b` (the packed matrix
    /// serves as both L and U: each triangular solve reads only its own
    /// triangle).
    fn apply(
        &self,
        b: &mut DMatrix<f64>,
        scratch: fn(usize, usize, Par) -> faer::dyn_stack::StackReq,
        kernel: PackedSolve,
    ) {
        let (n, k) = b.shape();
        assert_eq!(n, self.order(), "right-hand side has the wrong number of rows");
        let mut buffer = MemBuffer::new(scratch(n, k, Par::Seq));
        let rhs = MatMut::from_column_major_slice_mut(b.as_mut_slice(), n, k);
        let lu = self.factors();
        kernel(lu, lu, self.permutation(), Conj::No, rhs, Par::Seq, MemStack::new(&mut buffer));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A matrix whose leading entry is zero, so that the factorisation
    /// must pivot, and which is otherwise well conditioned.
    fn needs_pivoting(n: usize) -> DMatrix<f64> {
        DMatrix::from_fn(n, n, |i, j| if i == j { (i % 3) as f64 } else { 1.0 / (1.0 + (i + 2 * j) as f64) })
    }

    #[test]
    fn solves_with_the_matrix_and_its_transpose() {
        let a = needs_pivoting(9);
        let lu = Lu::factor(a.clone()).unwrap();
        let b = DMatrix::from_fn(9, 2, |i, j| (i as f64 - 3.0) * (j as f64 + 1.0));
        let mut x = b.clone();
        lu.solve_in_place(&mut x);
        assert!((&a * &x - &b).amax() < 1e-12 * b.amax() * x.amax().max(1.0), "A x = b fails");
        let mut z = b.clone();
        lu.solve_transpose_in_place(&mut z);
        assert!((a.transpose() * &z - &b).amax() < 1e-12 * b.amax() * z.amax().max(1.0), "Aᵀ z = b fails");
    }

    #[test]
    fn a_singular_or_non_finite_matrix_is_refused() {
        let mut a = needs_pivoting(6);
        let row = a.row(2).clone_owned();
        a.set_row(4, &row);
        assert!(Lu::factor(a).is_none(), "two equal rows: singular");
        let mut b = needs_pivoting(6);
        b[(3, 1)] = f64::NAN;
        assert!(Lu::factor(b).is_none(), "NaN entry");
        assert!(Lu::factor(DMatrix::zeros(3, 4)).is_none(), "not square");
    }
}
