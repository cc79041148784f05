//! The value-function basis: a G x G grid of Gaussian RBFs (DESIGN.md
//! section 5, thesis eqs. 3.47-3.48).
//!
//! V(p) ≈ wᵀφ(p) with φ_l(p) = exp(-((x-x_l)/μ_x)² - ((y-y_l)/μ_y)²). The
//! grid spans the workspace's bounding box grown by one spacing on each
//! side, so that a row of Gaussians sits outside the boundary (thesis
//! 3.3.2): Δ = (x_max - x_min)/(G - 3) per axis, and the widths come from
//! the overlap λ as μ = sqrt(-Δ²/(c ln λ)). c = 4 is the offline default,
//! c = 2 the thesis's (and the online default).
//!
//! The Gaussians are separable, so φ costs 2G exponentials, not G².
//! Basis index l = iy·G + ix (y outer).

use nalgebra::{DVector, Vector2};

/// Axis factors exp(-s²) below e^-69 ≈ 1e-30 are set to exactly 0. They
/// are far below rounding of any sum of φ, and without the cut the product
/// of two tiny factors underflows into subnormal numbers, which make the
/// training's QR several times slower.
const NEGLIGIBLE_EXPONENT: f64 = 69.0;

/// A built G x G Gaussian basis.
#[derive(Debug, Clone, PartialEq)]
pub struct RbfBasis {
    g: usize,
    xs: Vec<f64>,
    ys: Vec<f64>,
    mu_x: f64,
    mu_y: f64,
}

/// The per-axis factors of φ and of ∂φ at one point.
struct AxisFactors {
    ex: Vec<f64>,
    ey: Vec<f64>,
    dex: Vec<f64>,
    dey: Vec<f64>,
}

impl RbfBasis {
    /// Builds the basis over `bbox = [xmin, ymin, xmax, ymax]` with G
    /// centres per axis, overlap λ ∈ (0,1) and width factor c > 0.
    /// G < 4 leaves no spacing inside the box (Δ = extent/(G-3)), so it is
    /// an error, as are a degenerate box, λ outside (0,1) and c ≤ 0.
    pub fn new(bbox: [f64; 4], g: usize, overlap: f64, width_factor: f64) -> Result<RbfBasis, String> {
        if g < 4 {
            return Err(format!("basis grid {g} is too small: the spacing (x_max - x_min)/(G - 3) needs G >= 4"));
        }
        if !(overlap > 0.0 && overlap < 1.0) {
            return Err(format!("basis overlap {overlap} must be in (0, 1)"));
        }
        if !(width_factor > 0.0 && width_factor.is_finite()) {
            return Err(format!("basis width factor {width_factor} must be positive"));
        }
        let [x0, y0, x1, y1] = bbox;
        if !(x1 > x0 && y1 > y0 && bbox.iter().all(|v| v.is_finite())) {
            return Err(format!("basis bounding box {bbox:?} is empty or not finite"));
        }
        let axis = |lo: f64, hi: f64| {
            let d = (hi - lo) / (g as f64 - 3.0);
            let centres: Vec<f64> = (0..g).map(|i| lo - d + d * i as f64).collect();
            (centres, width(d, overlap, width_factor))
        };
        let (xs, mu_x) = axis(x0, x1);
        let (ys, mu_y) = axis(y0, y1);
        Ok(RbfBasis { g, xs, ys, mu_x, mu_y })
    }

    /// L = G².
    pub fn len(&self) -> usize {
        self.g * self.g
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The widths (μ_x, μ_y).
    pub fn widths(&self) -> (f64, f64) {
        (self.mu_x, self.mu_y)
    }

    /// The centre of basis function l.
    pub fn centre(&self, l: usize) -> Vector2<f64> {
        Vector2::new(self.xs[l % self.g], self.ys[l / self.g])
    }

    fn factors(&self, p: Vector2<f64>) -> AxisFactors {
        let gauss = |c: &[f64], v: f64, mu: f64| -> (Vec<f64>, Vec<f64>) {
            c.iter()
                .map(|ci| {
                    let s = (v - ci) / mu;
                    if s * s > NEGLIGIBLE_EXPONENT {
                        return (0.0, 0.0);
                    }
                    let e = (-s * s).exp();
                    (e, -2.0 * s / mu * e)
                })
                .unzip()
        };
        let (ex, dex) = gauss(&self.xs, p.x, self.mu_x);
        let (ey, dey) = gauss(&self.ys, p.y, self.mu_y);
        AxisFactors { ex, ey, dex, dey }
    }

    /// φ(p), length L.
    pub fn phi(&self, p: Vector2<f64>) -> DVector<f64> {
        let f = self.factors(p);
        DVector::from_fn(self.len(), |l, _| f.ey[l / self.g] * f.ex[l % self.g])
    }

    /// ∇φ(p) as its two columns (∂φ/∂x, ∂φ/∂y), each of length L; together
    /// the L x 2 matrix of DESIGN.md section 5.
    pub fn grad(&self, p: Vector2<f64>) -> (DVector<f64>, DVector<f64>) {
        let f = self.factors(p);
        let gx = DVector::from_fn(self.len(), |l, _| f.ey[l / self.g] * f.dex[l % self.g]);
        let gy = DVector::from_fn(self.len(), |l, _| f.dey[l / self.g] * f.ex[l % self.g]);
        (gx, gy)
    }

    /// Writes ∂φ/∂x and ∂φ/∂y into two slices of length L (no allocation
    /// beyond the 2G axis factors); used to fill training matrices.
    pub fn grad_into(&self, p: Vector2<f64>, gx: &mut [f64], gy: &mut [f64]) {
        let f = self.factors(p);
        for l in 0..self.len() {
            let (ix, iy) = (l % self.g, l / self.g);
            gx[l] = f.ey[iy] * f.dex[ix];
            gy[l] = f.dey[iy] * f.ex[ix];
        }
    }

    /// V(p) = wᵀφ(p).
    pub fn value(&self, w: &DVector<f64>, p: Vector2<f64>) -> f64 {
        let f = self.factors(p);
        let mut v = 0.0;
        for iy in 0..self.g {
            let row: f64 = (0..self.g).map(|ix| w[iy * self.g + ix] * f.ex[ix]).sum();
            v += f.ey[iy] * row;
        }
        v
    }

    /// ∇V(p) = ∇φ(p)ᵀ w.
    pub fn gradient(&self, w: &DVector<f64>, p: Vector2<f64>) -> Vector2<f64> {
        let f = self.factors(p);
        let (mut gx, mut gy) = (0.0, 0.0);
        for iy in 0..self.g {
            let (mut rx, mut ry) = (0.0, 0.0);
            for ix in 0..self.g {
                let wl = w[iy * self.g + ix];
                rx += wl * f.dex[ix];
                ry += wl * f.ex[ix];
            }
            gx += f.ey[iy] * rx;
            gy += f.dey[iy] * ry;
        }
        Vector2::new(gx, gy)
    }
}

/// μ = sqrt(-Δ²/(c ln λ)) (thesis eq. 3.48 has c = 2): a Gaussian's value at
/// its neighbour's centre, Δ away, is exp(-Δ²/μ²) = λ^c.
pub fn width(spacing: f64, overlap: f64, width_factor: f64) -> f64 {
    (-spacing * spacing / (width_factor * overlap.ln())).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn basis() -> RbfBasis {
        RbfBasis::new([-5.0, -4.0, 5.0, 6.0], 7, 0.5, 4.0).unwrap()
    }

    #[test]
    fn grid_spans_the_box_grown_by_one_spacing() {
        let b = basis();
        let d = 10.0 / 4.0;
        assert_eq!(b.len(), 49);
        assert!((b.centre(0) - Vector2::new(-5.0 - d, -4.0 - d)).norm() < 1e-12);
        assert!((b.centre(48) - Vector2::new(5.0 + d, 6.0 + d)).norm() < 1e-12);
        assert!((b.centre(1).x - b.centre(0).x - d).abs() < 1e-12);
        assert!((b.centre(7).y - b.centre(0).y - d).abs() < 1e-12);
        let (mx, my) = b.widths();
        assert!((mx - (-d * d / (4.0 * 0.5f64.ln())).sqrt()).abs() < 1e-12 && (mx - my).abs() < 1e-12);
        // With c = 4 the product at a neighbour's centre is exp(-Δ²/μ²) = λ^4.
        let phi = b.phi(b.centre(24));
        assert!((phi[24] - 1.0).abs() < 1e-15);
        assert!((phi[25] - 0.5f64.powi(4)).abs() < 1e-12);
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let b = RbfBasis::new([-5.0, -5.0, 5.0, 5.0], 15, 0.5, 2.0).unwrap();
        let w = DVector::from_fn(b.len(), |l, _| ((l * 37 % 11) as f64 - 5.0) * 0.3);
        let h = 1e-6;
        for p in [Vector2::new(0.3, -1.7), Vector2::new(-4.2, 4.9), Vector2::new(2.0, 2.0)] {
            let (gx, gy) = b.grad(p);
            let fd_x = (b.phi(p + Vector2::new(h, 0.0)) - b.phi(p - Vector2::new(h, 0.0))) / (2.0 * h);
            let fd_y = (b.phi(p + Vector2::new(0.0, h)) - b.phi(p - Vector2::new(0.0, h))) / (2.0 * h);
            assert!((&gx - fd_x).amax() < 1e-8 && (&gy - fd_y).amax() < 1e-8);
            let gv = b.gradient(&w, p);
            assert!((gv.x - gx.dot(&w)).abs() < 1e-12 && (gv.y - gy.dot(&w)).abs() < 1e-12);
            assert!((b.value(&w, p) - b.phi(p).dot(&w)).abs() < 1e-12);
            let (mut sx, mut sy) = (vec![0.0; b.len()], vec![0.0; b.len()]);
            b.grad_into(p, &mut sx, &mut sy);
            assert_eq!(DVector::from_vec(sx), gx);
            assert_eq!(DVector::from_vec(sy), gy);
        }
    }

    #[test]
    fn too_small_grid_and_bad_overlap_are_errors_not_panics() {
        let bb = [-1.0, -1.0, 1.0, 1.0];
        assert!(RbfBasis::new(bb, 3, 0.5, 4.0).unwrap_err().contains("G >= 4"));
        assert!(RbfBasis::new(bb, 0, 0.5, 4.0).is_err());
        assert!(RbfBasis::new(bb, 5, 1.0, 4.0).is_err());
        assert!(RbfBasis::new(bb, 5, 0.5, 0.0).is_err());
        assert!(RbfBasis::new([0.0, 0.0, 0.0, 1.0], 5, 0.5, 4.0).is_err());
    }
}
