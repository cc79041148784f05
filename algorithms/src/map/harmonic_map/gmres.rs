//! Restarted GMRES(m) with right preconditioning (Saad, "Iterative Methods
//! for Sparse Linear Systems", 2nd ed., alg. 6.9 and section 9.3.2), in f64,
//! for the panel system when it is too large for a dense LU (DESIGN.md
//! section 16, "The map at scale").
//!
//! With right preconditioning, A M⁻¹ u = b and x = M⁻¹ u, the residual that
//! the Arnoldi process minimises is the true residual b - A x of the
//! operator as applied, so the stopping test ‖b - A x‖₂ ≤ tol ‖b‖₂ needs no
//! extra product. Orthogonalisation is modified Gram–Schmidt; the small
//! least-squares problem is kept triangular by Givens rotations.

/// What one solve did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Outcome {
    /// Products with A (= applications of M⁻¹).
    pub iterations: usize,
    /// ‖b - A x‖₂ / ‖b‖₂ as tracked by the rotations (the caller checks the
    /// true residual).
    pub relative_residual: f64,
}

/// Solves A x = b from x = 0. `apply(v, out)` sets out = A v, `precondition(v)`
/// overwrites v with M⁻¹ v. Stops at ‖r‖₂ ≤ `tol` ‖b‖₂ or after
/// `max_iterations` products, restarting every `restart` steps.
pub(super) fn solve(
    apply: impl Fn(&[f64], &mut [f64]),
    precondition: impl Fn(&mut [f64]),
    b: &[f64],
    tol: f64,
    restart: usize,
    max_iterations: usize,
) -> (Vec<f64>, Outcome) {
    let n = b.len();
    let mut x = vec![0.0; n];
    let b_norm = norm(b);
    if b_norm == 0.0 {
        return (x, Outcome { iterations: 0, relative_residual: 0.0 });
    }
    let mut r = b.to_vec();
    let mut iterations = 0;
    let mut rel = 1.0;
    let mut w = vec![0.0; n];
    let mut z = vec![0.0; n];
    while iterations < max_iterations {
        let beta = norm(&r);
        rel = beta / b_norm;
        if rel <= tol {
            break;
        }
        // Arnoldi basis V (restart + 1 vectors), Hessenberg H by columns.
        let mut basis: Vec<Vec<f64>> = vec![r.iter().map(|v| v / beta).collect()];
        let mut h: Vec<Vec<f64>> = Vec::with_capacity(restart);
        let (mut cs, mut sn): (Vec<f64>, Vec<f64>) = (Vec::with_capacity(restart), Vec::with_capacity(restart));
        let mut g = vec![beta];
        let mut k = 0;
        while k < restart && iterations < max_iterations {
            z.copy_from_slice(&basis[k]);
            precondition(&mut z);
            apply(&z, &mut w);
            iterations += 1;
            let mut col = vec![0.0; k + 2];
            for (i, v) in basis.iter().enumerate() {
                let hik = dot(&w, v);
                col[i] = hik;
                w.iter_mut().zip(v).for_each(|(wi, vi)| *wi -= hik * vi);
            }
            let h_next = norm(&w);
            col[k + 1] = h_next;
            // Apply the earlier rotations, then the new one that zeroes H[k+1][k].
            for i in 0..k {
                let (a, b2) = (col[i], col[i + 1]);
                col[i] = cs[i] * a + sn[i] * b2;
                col[i + 1] = -sn[i] * a + cs[i] * b2;
            }
            let rho = col[k].hypot(col[k + 1]);
            let (c, s) = if rho == 0.0 { (1.0, 0.0) } else { (col[k] / rho, col[k + 1] / rho) };
            col[k] = rho;
            col[k + 1] = 0.0;
            cs.push(c);
            sn.push(s);
            g.push(-s * g[k]);
            g[k] *= c;
            h.push(col);
            k += 1;
            rel = g[k].abs() / b_norm;
            if rel <= tol || h_next == 0.0 {
                break;
            }
            basis.push(w.iter().map(|v| v / h_next).collect());
        }
        // y = H⁻¹ g (upper triangular k x k), x += M⁻¹ (V y).
        let mut y = g[..k].to_vec();
        for i in (0..k).rev() {
            y[i] = (y[i] - (i + 1..k).map(|j| h[j][i] * y[j]).sum::<f64>()) / h[i][i];
        }
        z.iter_mut().for_each(|v| *v = 0.0);
        for (yi, v) in y.iter().zip(&basis) {
            z.iter_mut().zip(v).for_each(|(zi, vi)| *zi += yi * vi);
        }
        precondition(&mut z);
        x.iter_mut().zip(&z).for_each(|(xi, zi)| *xi += zi);
        // The true residual for the restart (rounding drifts from g).
        apply(&x, &mut w);
        r.iter_mut().zip(b.iter().zip(&w)).for_each(|(ri, (bi, wi))| *ri = bi - wi);
        rel = norm(&r) / b_norm;
        if rel <= tol {
            break;
        }
    }
    (x, Outcome { iterations, relative_residual: rel })
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A nonsymmetric, diagonally dominant test matrix.
    fn matrix(n: usize) -> Vec<Vec<f64>> {
        (0..n).map(|i| (0..n).map(|j| if i == j { 4.0 + i as f64 * 0.01 } else { 1.0 / (1.0 + (2 * i + j) as f64) }).collect()).collect()
    }

    fn product(a: &[Vec<f64>], v: &[f64], out: &mut [f64]) {
        for (o, row) in out.iter_mut().zip(a) {
            *o = dot(row, v);
        }
    }

    #[test]
    fn solves_a_nonsymmetric_system_across_restarts() {
        let n = 60;
        let a = matrix(n);
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        // Restart 5 forces several cycles; a Jacobi preconditioner.
        let (x, out) = solve(|v, o| product(&a, v, o), |v| v.iter_mut().enumerate().for_each(|(i, x)| *x /= a[i][i]), &b, 1e-12, 5, 500);
        let mut ax = vec![0.0; n];
        product(&a, &x, &mut ax);
        let res = norm(&ax.iter().zip(&b).map(|(p, q)| p - q).collect::<Vec<_>>()) / norm(&b);
        assert!(res <= 1e-12 && out.relative_residual <= 1e-12, "residual {res:e}, reported {:e}", out.relative_residual);
        assert!(out.iterations > 5, "one cycle cannot have been enough: {}", out.iterations);
    }

    #[test]
    fn exact_preconditioner_converges_in_one_step() {
        // M = A (diagonal): A M⁻¹ = I.
        let d: Vec<f64> = (1..=20).map(|i| i as f64).collect();
        let b = vec![1.0; 20];
        let (x, out) = solve(
            |v, o| o.iter_mut().zip(v.iter().zip(&d)).for_each(|(oi, (vi, di))| *oi = vi * di),
            |v| v.iter_mut().zip(&d).for_each(|(vi, di)| *vi /= di),
            &b,
            1e-14,
            10,
            10,
        );
        assert_eq!(out.iterations, 1);
        assert!(x.iter().zip(&d).all(|(xi, di)| (xi * di - 1.0).abs() < 1e-14));
    }
}
